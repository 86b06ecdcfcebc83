"""Residual vibration measured from recordings (issue 19 item 6): the simulated truth of
resvib's exact solver, written as an accelerometer file, read back and measured."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from resvib.cli import main
from resvib.design import move
from resvib.errors import ResvibError
from resvib.io import load_system
from resvib.measure.readers import read_recording, recording_from_arrays
from resvib.measure.residual import measured_residual
from resvib.metrics import reduction

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "recordings"
GRAVITY = 9806.65  # mm/s^2


def _generator():
    spec = importlib.util.spec_from_file_location("make_recordings",
                                                  EXAMPLES / "make_recordings.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def chain_move():
    """The exact move [*,0,2t1h,2] of the thesis chain at 1 kHz, 2 s + a 5 s window."""
    result = move(load_system("thesis-chain"), 0.05, "[*,0,2t1h,2]", t_res=5.0, dt=1e-3,
                  history=True)
    header, rows = result.history()
    rows = np.asarray(rows)
    return result, rows[:, 0], rows[:, header.index("x4_acc_m_s2")], rows[:, header.index(
        "x4_m")]


def _write(path, time, mm_s2):
    lines = ["time [s],accel_z [mm/s^2]"] + [f"{t:.6f},{v:.6f}" for t, v in
                                            zip(time, mm_s2, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def test_noise_free_recording_gives_the_simulated_window_rms(chain_move, tmp_path):
    """With gravity added and removed as the rest, in mm/s^2 in the file: the measured RMS
    is the exact solver's window RMS less the rest's error squared, to the trapezoid's
    O(dt^2)."""
    result, time, acc, _ = chain_move
    path = tmp_path / "clean.csv"
    _write(path, time, acc * 1e3 + GRAVITY)
    got = measured_residual(read_recording(path), 2.0, window=5.0)
    assert got.quantity == "acceleration" and got.unit == "m/s^2"
    # the mean of five seconds of a decaying 1 Hz ring is a few % of its RMS; it moves
    # the RMS by the square of that (below 1e-3)
    assert got.rest == pytest.approx(GRAVITY * 1e-3, abs=0.05 * result.rms_acceleration)
    # the window's own mean as the rest lowers the mean square by its error squared
    shift = got.rest - GRAVITY * 1e-3
    assert got.rms**2 == pytest.approx(result.rms_acceleration**2 - shift**2, rel=1e-4)
    assert got.rms == pytest.approx(result.rms_acceleration, rel=2e-3)
    assert got.window_span == (2.0, 7.0) and got.rest_span == (2.0, 7.0)


def test_noisy_recording_within_the_tolerance_the_noise_gives(chain_move, tmp_path):
    """White noise of sigma adds sigma^2 to the mean square; the mean square of N samples
    scatters by sqrt(2 sigma^4 + 4 sigma^2 RMS^2) / sqrt(N): five of those bound it."""
    result, time, acc, _ = chain_move
    sigma = 2e-3  # m/s^2, about a tenth of the residual RMS
    truth = result.rms_acceleration
    for seed in (1, 2, 3):
        noisy = acc + sigma * np.random.default_rng(seed).standard_normal(time.size)
        path = tmp_path / f"noisy{seed}.csv"
        _write(path, time, noisy * 1e3 + GRAVITY)
        got = measured_residual(read_recording(path), 2.0, window=5.0)
        samples = got.samples
        spread = np.sqrt(2 * sigma**4 + 4 * sigma**2 * truth**2) / np.sqrt(samples)
        assert abs(got.rms**2 - (truth**2 + sigma**2)) < 5 * spread + 2e-3 * truth**2
        assert abs(got.rms - truth) > 0.1 * spread  # the noise is seen, not hidden


def test_a_displacement_channel_is_measured_as_displacement(chain_move):
    result, time, _, x4 = chain_move
    rec = recording_from_arrays(time, {"x4": x4}, units="m")
    got = measured_residual(rec, 2.0, window=5.0)
    assert got.quantity == "displacement" and got.unit == "m"
    assert got.rest == pytest.approx(0.05, abs=0.05 * result.rms_displacement)
    shift = got.rest - 0.05  # the rest position is the distance moved
    assert got.rms**2 == pytest.approx(result.rms_displacement**2 - shift**2, rel=1e-4)


def test_reduction_is_the_thesis_definition_against_the_baseline():
    good = read_recording(EXAMPLES / "chain_2t1h.csv")
    bad = read_recording(EXAMPLES / "chain_t1h.csv")
    got = measured_residual(good, 2.0, baseline=bad)
    alone = measured_residual(bad, 2.0)
    assert got.baseline.rms == alone.rms
    assert got.reduction == pytest.approx(float(reduction(got.rms, alone.rms)), rel=1e-12)
    assert got.reduction > 80
    assert "reduction" in str(got) and "baseline" in got.to_dict()


def test_the_example_recordings_are_what_their_script_writes():
    module = _generator()
    for name, (profile, seed) in module.MOVES.items():
        time, values, result = module.recording(profile, seed)
        rec = read_recording(EXAMPLES / name)
        np.testing.assert_allclose(rec.time, time, atol=1e-9)
        np.testing.assert_allclose(rec.channels["accel_z"] * 1e3, values, atol=1e-3)
        got = measured_residual(rec, 2.0, window=module.END - 2.0)  # the move's window
        sigma = module.NOISE * 1e-3
        truth = result.rms_acceleration
        spread = np.sqrt(2 * sigma**4 + 4 * sigma**2 * truth**2) / np.sqrt(got.samples)
        assert abs(got.rms**2 - truth**2 - sigma**2) < 5 * spread + 2e-3 * truth**2


def test_windows_and_rests_that_do_not_fit_are_refused():
    rec = read_recording(EXAMPLES / "chain_2t1h.csv")
    with pytest.raises(ResvibError, match=r"the residual window \[4, 8\] s ends after the "
                       r"record does \(7 s\)"):
        measured_residual(rec, 4.0)
    with pytest.raises(ResvibError, match=r"rest = 6 s: the span \[1, 7\] s starts before "
                       r"the move ends"):
        measured_residual(rec, 2.0, rest=6.0)
    with pytest.raises(ResvibError, match="t_start = -5 s lies outside the record"):
        measured_residual(rec, 2.0, t_start=-5.0)
    with pytest.raises(ResvibError, match="t_move = -1"):
        measured_residual(rec, -1.0)
    assert measured_residual(rec, 2.0, rest=1.0).rest_span == (6.0, 7.0)


def test_the_result_serialises_prints_draws_and_converts(tmp_path):
    got = measured_residual(read_recording(EXAMPLES / "chain_2t1h.csv"), 2.0,
                            baseline=read_recording(EXAMPLES / "chain_t1h.csv"))
    header, rows = got.history()
    assert header == ["t_s", "accel_z_m_s2"] and len(rows) == got.samples
    assert list(got.to_pandas().columns) == header
    json.dumps(got.to_dict())
    got.plot(path=tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 1000


# ------------------------------------------------------------------ the command
def test_the_command_prints_json_with_its_inputs_once(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    good, bad = EXAMPLES / "chain_2t1h.csv", EXAMPLES / "chain_t1h.csv"
    status = main(["residual", str(good), "--t-move", "2", "--baseline", str(bad), "--json",
                   "--csv", "w.csv", "--plot", "w.png"])
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert data["inputs"] == {"command": "residual", "recording": str(good), "t_move": 2.0,
                              "window": 4.0, "baseline": str(bad)}
    assert "t_move" not in data and "window" not in data
    assert data["baseline"]["source"] == str(bad)  # the computed baseline, not the path
    assert data["rms"] == pytest.approx(
        measured_residual(read_recording(good), 2.0).rms, rel=1e-12)
    assert (tmp_path / "w.csv").read_text().splitlines()[0] == "t_s,accel_z_m_s2"
    assert (tmp_path / "w.png").exists()


def test_a_bad_file_is_one_line_and_no_output(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.csv").write_text("time [s],a\n0,1\n1,2\n", encoding="utf-8")
    status = main(["residual", "bad.csv", "--t-move", "0.1", "--window", "0.5",
                   "--csv", "out.csv", "--plot", "out.png"])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("resvib: error: bad.csv: channel 'a': the file states no unit")
    assert not (tmp_path / "out.csv").exists() and not (tmp_path / "out.png").exists()
