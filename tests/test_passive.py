"""Passive control: metrics, sweeps, the thesis tables and the move/sweep commands."""

import json

import numpy as np
import pytest

from resvib import Chain, ResvibError
from resvib.cli import main
from resvib.design import half_period_multiple, sweep
from resvib.metrics import reduction, residual_metrics, thesis_sample_reading
from resvib.notation import parse_range, profile_arrays, profile_from_notation
from resvib.solvers import simulate

from . import golden


def test_window_rms_of_a_sampled_response_matches_the_closed_form(thesis_model):
    profile = profile_from_notation("[*,t1h,2t1h,4]", 0.05, thesis_model.half_periods())
    response = simulate(thesis_model, {"z": profile}, 8.0, 5e-4)
    metrics = residual_metrics(response, 4.0, 4.0)
    result = sweep(thesis_model, 0.05, "[*,t1h,T,4]", "t_dec", [profile.t_dec])
    assert metrics.rms_displacement == pytest.approx(result.rms_displacement[0], rel=1e-6)
    assert metrics.rms_acceleration == pytest.approx(result.rms_acceleration[0], rel=1e-5)
    assert metrics.rest == pytest.approx(0.05)


def test_two_half_periods_cancel_better_than_one(thesis_model):
    """The thesis' t_dec = 2 t_1h rule: a whole first-mode period cancels the ringing."""
    t1h = half_period_multiple(thesis_model, 1)
    result = sweep(thesis_model, 0.05, "[*,0,T,2]", "t_dec", [t1h, 2 * t1h, 3 * t1h])
    rms = result.rms_displacement
    assert rms[1] < 0.15 * min(rms[0], rms[2])  # measured: 0.083 and 0.100
    assert reduction(rms[1], rms[0]) > 90


def test_sweep_is_a_vectorised_copy_of_single_moves(thesis_model):
    values = np.linspace(0.3, 1.5, 7)
    result = sweep(thesis_model, 0.05, "[*,t1h,T,4]", "t_dec", values)
    for value, rms in zip(values, result.rms_displacement, strict=True):
        profile = profile_from_notation(f"[*,t1h,{float(value)!r},4]", 0.05,
                                        thesis_model.half_periods())
        single = residual_metrics(simulate(thesis_model, {"z": profile}, 8.0, 2e-4), 4.0, 4.0)
        assert rms == pytest.approx(single.rms_displacement, rel=1e-5)


def test_sample_reading_is_one_sample_after_the_move(thesis_model):
    profile = profile_from_notation("[*,0,t1h,2]", 0.05, thesis_model.half_periods())
    response = simulate(thesis_model, {"z": profile}, 6.0, 1e-3)
    displacement, acceleration = thesis_sample_reading(response, 2.0)
    assert displacement == pytest.approx(abs(response.output()[2001] - 0.05))
    assert acceleration == pytest.approx(abs(response.output_acceleration()[2001]))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("t_dec=1:2",), "must look like t_dec=START:STOP:N"),
        (("t_zz=1:2:3",), "'t_zz' is not one of"),
        (("t_dec=1:2:1",), "N = 1 must be at least 2"),
    ],
)
def test_bad_ranges(args, message):
    with pytest.raises(ResvibError, match=message):
        parse_range(*args)


def test_bad_sweep_profiles(thesis_model):
    halves = thesis_model.half_periods()
    with pytest.raises(ResvibError, match="exactly one entry must be T"):
        profile_arrays("[*,0,0.5,2]", "t_dec", np.array([1.0]), halves)
    with pytest.raises(ResvibError, match="the T in --profile"):
        profile_arrays("[*,T,0.5,2]", "t_dec", np.array([1.0]), halves)
    with pytest.raises(ResvibError, match="t_acc must be positive: it is -1 s for t_dec = 3"):
        profile_arrays("[*,0,T,2]", "t_dec", np.array([1.0, 3.0]), halves)


def test_table_2_1_reading_reproduces_the_published_samples():
    rep = golden.reproduction("table-2.1")
    cells = {(c.row, c.column): c for c in rep.cells}
    for case, value in [("Case1_a", 0.0078), ("Case1_b", 2.6462e-4), ("Case2_b", 0.0085),
                        ("Case4_d", 0.0085)]:
        cell = cells[(case, "RMS (m)")]
        assert cell.published == value and cell.reading_matches
        # the window RMS is a different quantity, and resvib reports it as computed
        assert abs(cell.computed - cell.thesis_reading) > 0.05 * cell.thesis_reading
    assert cells[("Case1_c", "RMS (m/s^2)")].thesis_reading == pytest.approx(0.3081, abs=1e-4)


def test_table_2_2_typo_and_reductions():
    rep = golden.reproduction("table-2.2")
    a = next(c for c in rep.cells if c.row == "Case5_a" and c.column == "RMS (m)")
    assert a.thesis_reading == pytest.approx(0.0026, abs=5e-5) and not a.reading_matches
    assert any("86.71, 72.17, 79.32" in note for note in rep.notes)


def test_move_and_sweep_commands(thesis_model, capsys, tmp_path):
    status = main(["move", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,2t1h,2]",
                   "--json"])
    data = json.loads(capsys.readouterr().out)
    assert status == 0
    assert list(data) == ["inputs", "t_acc", "t_con", "t_dec", "t_move", "v_max",
                          "timing_frequency_hz", "t_1h", "rms_displacement",
                          "rms_acceleration", "output"]  # each input once: in inputs
    assert data["inputs"] == {"command": "move", "model": "thesis-chain",
                              "profile": "[*,0,2t1h,2]", "distance": 0.05, "t_res": 4.0,
                              "method": "exact"}
    assert data["t_dec"] == pytest.approx(2 * thesis_model.half_periods()[0])
    csv_file, png = tmp_path / "s.csv", tmp_path / "s.png"
    status = main(["sweep", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,T,2]",
                   "--vary", "t_dec=0.2:1.5:14", "--json", "--csv", str(csv_file),
                   "--plot", str(png)])
    data = json.loads(capsys.readouterr().out)
    assert status == 0 and data["parameter"] == "t_dec" and len(data["values"]) == 14
    assert len(csv_file.read_text().splitlines()) == 15 and png.stat().st_size > 1000
    i = int(np.argmin(data["rms_displacement"]))
    assert data["values"][i] == pytest.approx(2 * thesis_model.half_periods()[0], abs=0.1)


def test_move_errors_write_no_plot(capsys, tmp_path):
    png = tmp_path / "m.png"
    status = main(["move", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,5,2]",
                   "--plot", str(png)])
    err = capsys.readouterr().err
    assert status == 2 and "resvib: error:" in err and not png.exists()


def test_calibrate_a_spring_to_a_measured_frequency():
    from resvib.calibrate import calibrate

    def build(k1):
        return Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [k1, 400, 200, 200]).linear_model()

    result = calibrate(build, 100.0, 1.0)
    assert result.frequency_hz == pytest.approx(1.0, rel=1e-9)
    assert build(result.value).modes().natural_frequencies_hz[0] == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ResvibError, match="cannot be reached"):
        calibrate(build, 100.0, 50.0)  # mode 1 of this chain stays below ~1.6 Hz


def test_a_grid_of_times_takes_half_periods_as_the_notation_does(thesis_model):
    """``0.5t1h:4t1h:50`` is 50 values from 0.5 t_1h to 4 t_1h, both included, equal to the
    same grid in seconds; the notation's other spellings (``t_1h``, ``2T2H``) too."""
    from resvib.notation import Grid, parse_grid, parse_grid_spec, parse_range_spec

    halves = thesis_model.half_periods()
    name, values = parse_range("t_dec=0.5t1h:4t1h:50", halves)
    assert name == "t_dec"
    np.testing.assert_array_equal(values, np.linspace(0.5 * halves[0], 4 * halves[0], 50))
    assert parse_range_spec("t_dec=0.5t1h:4t1h:50", halves)[1] == Grid(
        0.5 * halves[0], 4 * halves[0], 50)
    np.testing.assert_array_equal(parse_grid("t_1h:2T2H:3", half_periods=halves),
                                  np.linspace(halves[0], 2 * halves[1], 3))
    assert parse_grid_spec("0.1:t1h:4", half_periods=halves).stop == halves[0]
    with pytest.raises(ResvibError, match="refers to t9h but only 4 half period"):
        parse_range("t_dec=t9h:1:3", halves)
    with pytest.raises(ResvibError, match="START and STOP must be numbers$"):
        parse_grid("t1h:1:3")  # a grid of something else (angles, errors): numbers only


def test_sweep_over_half_periods_on_the_command_line_and_in_python(thesis_model, capsys):
    halves = thesis_model.half_periods()
    seconds = f"t_dec={float(0.5 * halves[0])!r}:{float(4 * halves[0])!r}:8"
    runs = []
    for vary in ("t_dec=0.5t1h:4t1h:8", seconds):
        assert main(["sweep", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,T,2]",
                     "--vary", vary, "--json"]) == 0
        runs.append(json.loads(capsys.readouterr().out))
    assert runs[0]["values"] == runs[1]["values"]
    assert runs[0]["rms_displacement"] == runs[1]["rms_displacement"]
    chain = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200])
    spectrum = sweep(chain, 0.05, "[*,0,T,2]", "t_dec", "0.5t1h:4t1h:8")
    np.testing.assert_array_equal(spectrum.values, runs[0]["values"])
