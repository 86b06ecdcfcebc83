"""Exports of a design row (issue 20 item 1): round trips of the JSON description, of the
setpoint table through a drive's interpolator, and of the firmware shaper sections."""

from __future__ import annotations

import json

import numpy as np
import pytest

from resvib.cli import main
from resvib.design import Limits, ModalResidual, design, motion_setup, shaper
from resvib.design import exporters as ex
from resvib.errors import ResvibError
from resvib.io import load_system

METHODS = ["rigid", "rule", "zero", "zv", "zvd", "ei"]


@pytest.fixture(scope="module")
def chain():
    return load_system("thesis-chain")


@pytest.fixture(scope="module", params=[None, 2.0], ids=["trapezoid", "s-curve"])
def table(request, chain):
    return design(chain, 0.05, Limits(0.05, 0.2, request.param), methods=METHODS)


@pytest.fixture(scope="module")
def engine(chain):
    return ModalResidual(motion_setup(chain), 0.05, 4.0)


def _rms(engine, profile):
    return float(engine.curve(engine.signal(profile)[1], [0.0])["rms_displacement"][0])


@pytest.mark.parametrize("method", METHODS)
def test_the_json_rebuilds_the_row_and_its_residual(table, engine, method):
    row = table.row(method)
    text = ex.export_text(table, ".json", method)
    profile, inputs, data = ex.read_move(json.loads(text))
    assert inputs == [("z", 0.05)] and data["method"] == method
    assert type(profile) is type(row.profile)
    assert abs(_rms(engine, profile) - row.rms_displacement) <= 1e-9 * row.rms_displacement
    t = np.linspace(0.0, float(row.profile.t_move) + 0.1, 777)
    assert np.array_equal(profile.position(t), row.profile.position(t))


@pytest.mark.parametrize("rate", [1000.0, 4000.0])
@pytest.mark.parametrize("method", METHODS)
def test_the_setpoint_table_replayed_keeps_the_residual(table, engine, method, rate):
    row = table.row(method)
    header, rows = ex.setpoint_table(table, method, rate)
    assert header == ["t_s", "z_position_m", "z_velocity_m_s", "z_acceleration_m_s2",
                      "z_jerk_m_s3"]
    data = np.array([[np.nan if v is None else v for v in r] for r in rows])
    t = data[:, 0]
    assert np.allclose(np.diff(t), 1.0 / rate) and t[-1] >= float(row.profile.t_move) - 1e-12
    # sampled exactly from the piecewise polynomial
    assert np.array_equal(data[:, 1], row.profile.position(t))
    assert np.array_equal(data[:, 3], row.profile.acceleration(t))
    for kind in ex.REPLAY_KINDS:
        replayed = ex.replay(t, data[:, 1], data[:, 2], data[:, 3], kind)
        error = abs(_rms(engine, replayed) / row.rms_displacement - 1.0)
        assert error < 0.01, (kind, error)


def test_the_jerk_is_blank_only_where_it_is_impulsive(chain):
    trapezoid = design(chain, 0.05, Limits(0.05, 0.2), methods=["rigid"])
    _, rows = ex.setpoint_table(trapezoid, rate=1000.0)
    blank = [r[0] for r in rows if r[4] is None]
    # a jump at 0, 0.25 (acc -> 0), 1.0 (0 -> dec) and 1.25 (dec -> 0)
    assert np.allclose(blank, [0.0, 0.25, 1.0, 1.25])
    scurve = design(chain, 0.05, Limits(0.05, 0.2, 2.0), methods=["rigid"])
    _, rows = ex.setpoint_table(scurve, rate=1000.0)
    assert all(r[4] is not None for r in rows)
    assert max(abs(r[4]) for r in rows) == pytest.approx(2.0, rel=1e-6)  # the planner's


@pytest.mark.parametrize("name", ["zv", "zvd", "mzv"])
def test_klipper_closed_forms_equal_resvibs(name):
    for zeta in (0.0, 0.05, 0.1):
        ours, theirs = shaper(name, 37.5, zeta), ex.klipper_shaper(name, 37.5, zeta)
        assert np.allclose(ours.times, theirs.times, rtol=0, atol=1e-15)
        assert np.allclose(ours.amplitudes, theirs.amplitudes, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["ei", "2hump-ei", "3hump-ei"])
def test_klipper_fits_are_near_the_exact_designs(name):
    # within the 1.3e-3 in amplitude and 4.8 % of the period in time of resvib's
    # exact design, and leaving about the 5 % Klipper designs for at the design frequency
    for zeta, amplitude, time in ((0.0, 1.3e-3, 0.048), (0.05, 1.3e-3, 0.048),
                                  (0.1, 1.3e-3, 0.048)):
        ours = shaper(name, 10.0, zeta, 0.05)
        theirs = ex.klipper_shaper(ex.KLIPPER_SHAPERS[name], 10.0, zeta)
        assert np.max(np.abs(ours.amplitudes - theirs.amplitudes)) <= amplitude
        assert np.max(np.abs(ours.times - theirs.times)) * 10.0 <= time
        assert theirs.residual(10.0, zeta) < 0.06


def test_the_klipper_section_is_judged_and_warns_where_worse(chain, recwarn):
    result = design(chain, 0.05, Limits(0.05, 0.2), methods=["zv", "ei"])
    text = ex.klipper_section(result, "zv")
    assert "[input_shaper]\nshaper_type_x: zv\n" in text and "shaper_freq_y: 1.04204" in text
    result = design(chain, 0.05, Limits(0.05, 0.2), methods=["ei"], tolerance=0.02)
    with pytest.warns(UserWarning, match="Klipper's ei shaper leaves"):
        text = ex.klipper_section(result, "ei")
    assert "# warning:" in text


def test_refusals(chain):
    result = design(chain, 0.05, Limits(0.05, 0.2), methods=["rigid", "zvd"],
                    target_modes=[1])
    with pytest.raises(ResvibError, match="not shaped"):
        ex.export_text(result, ".cfg", "rigid")
    with pytest.raises(ResvibError, match="runs a ZV shaper"):
        ex.export_text(result, ".gcode", "zvd")
    with pytest.raises(ResvibError, match="names no format"):
        ex.export_text(result, ".txt", "zvd")
    two = design(chain, 0.05, Limits(0.05, 0.2), methods=["zv"], target_modes=[1, 2])
    with pytest.raises(ResvibError, match="several modes"):
        ex.export_text(two, ".cfg")
    with pytest.raises(ResvibError, match="version"):
        ex.read_move({"format": "resvib-move", "version": 99})


def test_the_cli_exports_and_move_reads_it_back(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    base = ["design", "thesis-chain", "--distance", "0.05", "--vmax", "0.05", "--amax", "0.2",
            "--jerk", "2", "--method", "zvd", "--json"]
    assert main([*base, "--export", "zvd.json", "--csv", "table.csv"]) == 0
    designed = json.loads(capsys.readouterr().out)["results"][0]
    assert main(["move", "thesis-chain", "--profile-file", "zvd.json", "--json",
                 "--csv", "move.csv"]) == 0
    moved = json.loads(capsys.readouterr().out)
    assert moved["rms_displacement"] == pytest.approx(designed["rms_displacement"], rel=1e-9)
    header = (tmp_path / "move.csv").read_text().splitlines()[0].split(",")
    assert header[-3:] == ["z_command_m", "z_command_velocity_m_s",
                           "z_command_acceleration_m_s2"]
    table = (tmp_path / "table.csv").read_text().splitlines()
    assert table[0].endswith("shaper,impulse_times_s,impulse_amplitudes")
    times = [float(v) for v in table[1].split(",")[-2].split()]
    assert np.allclose(times, designed["impulse_times"], rtol=0, atol=0)
    assert main([*base[:-3], "--method", "zv", "--export", "zv.gcode"]) == 0
    assert (tmp_path / "zv.gcode").read_text().splitlines()[1].startswith("M593 X Y F1.042")


def test_every_shaper_is_a_design_row_and_klipper_names_are_accepted(chain):
    result = design(chain, 0.05, Limits(0.05, 0.2),
                    methods=["MZV", "zvdd", "2hump_ei", "3hump-ei"])
    assert [row.method for row in result.rows] == ["mzv", "zvdd", "2hump-ei", "3hump-ei"]
    f1 = result.inputs["frequencies_hz"][0]
    for row in result.rows:
        assert row.shaper.name == row.method and row.shaper.frequency_hz == f1
        assert row.shaper.damping_ratio == result.inputs["damping_ratios"][0]
        assert row.residual_vibration < (0.06 if "ei" in row.method else 1e-9)
    with pytest.raises(ResvibError, match="a shaper"):
        design(chain, 0.05, Limits(0.05, 0.2), methods=["zz"])
    both = design(chain, 0.05, Limits(0.05, 0.2), methods=["all", "mzv"])
    assert [row.method for row in both.rows][-1] == "mzv" and len(both.rows) == 9
