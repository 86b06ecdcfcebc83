"""A machine from a recording of a known move (resvib.measure.gains.identify_move and
``resvib identify RECORDING --distance D --profile NOTATION``): modes from the ring-down,
gains from the whole record, and a quiet move designed from the identified model that is
quiet on the machine itself."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from resvib.cli import main
from resvib.design import move
from resvib.errors import ResvibError
from resvib.io import load_system, parse_system
from resvib.measure.gains import identify_move, move_duration
from resvib.measure.readers import read_recording
from resvib.systems.modal import ModalSystem

ROOT = Path(__file__).resolve().parents[1]
#: The thesis chain's 2t1h move recorded by examples/recordings/make_recordings.py (exact
#: solution, x4's absolute acceleration in mm/s^2 at 250 Hz, gravity, 0.5 mm/s^2 noise).
RECORDING = ROOT / "examples" / "recordings" / "chain_2t1h.csv"
PROFILE = "[*,0,2t1h,2]"
BAND = (0.3, 10.0)


@pytest.fixture(scope="module")
def truth():
    return ModalSystem.from_model(load_system("thesis-chain").linear_model(), outputs=["x4"],
                                  order=2)


@pytest.fixture(scope="module")
def identified():
    return identify_move(read_recording(RECORDING), 0.05, PROFILE, band=BAND)


def test_the_modes_and_gains_of_a_recorded_move_are_the_chains(truth, identified):
    fit = identified.fit
    # modes carrying >= 15 % of the ring-down: the chain's first three (the fourth carries
    # 0.7 % of the first's gain and is below the noise)
    gains = np.array([m.gains[0] for m in truth.modes])
    carried = np.flatnonzero(np.abs(gains) >= 0.1 * np.abs(gains[0]))
    assert fit.frequencies_hz.size == carried.size
    np.testing.assert_allclose(fit.frequencies_hz, truth.frequencies_hz[carried], rtol=2e-3)
    np.testing.assert_allclose(fit.damping_ratios, truth.damping_ratios[carried], rtol=0.15)
    # the diagonal modal model leaves out the chain's non-proportional damping coupling
    # (kappa = 0.015, tests/test_modal_model.py), so the gains are this model's to ~2 kappa
    np.testing.assert_allclose(fit.gains, gains[carried], rtol=0.03)
    assert fit.relative_residual < 0.05 and fit.condition < 10


def test_the_identified_model_designs_a_move_that_is_quiet_on_the_chain(identified,
                                                                       tmp_path):
    model = parse_system(identified.modal_toml(command="test"), str(tmp_path / "m.toml"))
    chain = load_system("thesis-chain")
    # the zero-residual deceleration of the identified mode 1, moved on the chain itself
    t1h = float(model.modal_analysis().half_periods_s[0])
    designed = f"[*,0,{2 * t1h!r},2]"
    quiet, rigid = move(chain, 0.05, designed), move(chain, 0.05, "[*,0,0.1,2]")
    assert quiet.rms_acceleration < 0.2 * rigid.rms_acceleration
    # and the identified model predicts the chain's residual of both moves
    for profile, on_chain in ((designed, quiet), ("[*,0,0.1,2]", rigid)):
        predicted = move(model, 0.05, profile)
        assert predicted.rms_acceleration == pytest.approx(on_chain.rms_acceleration,
                                                           rel=0.1)


def test_the_two_commands_from_a_recording_to_a_design(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = main(["identify", str(RECORDING), "--distance", "0.05", "--profile", PROFILE,
                   "--band", "0.3:10", "--out", "machine.toml", "--json"])
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert data["inputs"]["distance"] == 0.05 and data["inputs"]["profile"] == PROFILE
    assert "distance" not in data and len(data["gain_fit"]["gains"]) == len(data["modes"])
    status = main(["design", "machine.toml", "--distance", "0.05", "--vmax", "0.1",
                   "--amax", "0.2", "--method", "rigid,zero", "--json"])
    assert status == 0
    rows = {r["method"]: r for r in json.loads(capsys.readouterr().out)["results"]}
    assert rows["zero"]["rms_displacement"] < 0.05 * rows["rigid"]["rms_displacement"]


def test_a_move_whose_duration_needs_the_modes_is_refused():
    assert move_duration("[*,0,2t1h,2]") == 2.0
    assert move_duration("[0.1,0.5,0.1,*]") == pytest.approx(0.7)
    with pytest.raises(ResvibError, match="depends on the modes' half periods"):
        move_duration("[t1h,0,t1h,*]")


@pytest.mark.parametrize(("argv", "message"), [
    (["--distance", "0.05"], "--distance and --profile: give both"),
    (["--t-start", "1"], "--t-start/--channel: go with a recorded move"),
    (["--distance", "0.05", "--profile", PROFILE, "--channel", "x9", "--band", "0.3:10"],
     "channel = 'x9': no such channel"),
    (["--distance", "0.05", "--profile", "[*,0,2t1h,6.9]", "--band", "0.3:10"],
     "too late in the record"),
])
def test_bad_move_options_are_one_line(capsys, argv, message):
    assert main(["identify", str(RECORDING), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
