"""Figures an engineer accepts and the time histories as CSV (issue 13, item 7).

The figures are judged by what they draw (axis limits, the band's data, legend and label
texts), never by pixels; the CSV files by reading them back against the result objects.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import resvib
from resvib.cli import main
from resvib.control import step_response
from resvib.control.placement import impulse_response
from resvib.io import load_system
from resvib.plot import plt

PROFILE = "[*,0,2t1h,2]"
MOVE = ("move", "thesis-chain", "--distance", "0.05", "--profile", PROFILE)
STEP = ("step", "thesis-chain", "--pid", "0.5,3,0.2", "--t-end", "10")
IMPULSE = ("impulse", "thesis-cantilever", "--pid", "8,0.5,0.5", "--at", "0.168",
           "--gamma", "0.0185")


def _read(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="", encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    return rows[0], np.array(rows[1:], dtype=float)


def _run(capsys, *args) -> tuple[int, str]:
    status = main(list(args))
    return status, capsys.readouterr().err


def _span(patch) -> tuple[float, float]:
    """The y extent (data units) of an axhspan, a Polygon or a Rectangle by version."""
    y = patch.get_path().transformed(patch.get_patch_transform()).vertices[:, 1]
    return float(y.min()), float(y.max())


def _legend(ax) -> list[str]:
    return [text.get_text() for text in ax.get_legend().get_texts()]


# ---------------------------------------------------------------- CSV round trips
def test_move_csv_round_trips(capsys, tmp_path, thesis_chain):
    path = tmp_path / "move.csv"
    status, _ = _run(capsys, *MOVE, "--csv", str(path))
    assert status == 0
    header, data = _read(path)
    assert header == ["t_s", "x1_m", "x2_m", "x3_m", "x4_m", "x4_acc_m_s2", "z_command_m",
                      "z_command_velocity_m_s", "z_command_acceleration_m_s2"]
    result = resvib.move(thesis_chain, 0.05, PROFILE, history=True)
    response = result.response
    np.testing.assert_array_equal(data[:, 0], response.time)
    for j, name in enumerate(("x1", "x2", "x3", "x4"), start=1):
        np.testing.assert_array_equal(data[:, j], response.output(name))
    np.testing.assert_array_equal(data[:, 5], result.output_acceleration())
    profile = result.profile  # the commanded input beside the outputs
    for j, kinematics in enumerate((profile.position, profile.velocity, profile.acceleration),
                                   start=6):
        np.testing.assert_allclose(data[:, j], kinematics(response.time), rtol=1e-15,
                                   atol=1e-17)
    assert result.history()[0] == header


def test_move_csv_of_a_link_names_rad_and_m(capsys, tmp_path):
    path = tmp_path / "link.csv"
    status, _ = _run(capsys, "move", "thesis-steel-link", "--angle", "30", "--profile",
                     "[*,0,t1h,1]", "--residual", "0.5", "--csv", str(path))
    assert status == 0
    header, data = _read(path)
    assert header == ["t_s", "root_rz_rad", "tip_y_m", "sensor_m", "sensor_acc_m_s2",
                      "theta_command_rad", "theta_command_velocity_rad_s",
                      "theta_command_acceleration_rad_s2"]
    assert data.shape[1] == 8 and np.all(np.isfinite(data))


def test_step_csv_round_trips(capsys, tmp_path, thesis_chain):
    path = tmp_path / "step.csv"
    status, _ = _run(capsys, *STEP, "--csv", str(path))
    assert status == 0
    header, data = _read(path)
    assert header == ["t_s", "x4_m"]
    result = step_response(thesis_chain, (0.5, 3, 0.2), t_end=10)
    np.testing.assert_array_equal(data[:, 0], result.time)
    np.testing.assert_array_equal(data[:, 1], result.output)


def test_impulse_csv_round_trips(capsys, tmp_path, thesis_beam):
    path = tmp_path / "impulse.csv"
    status, _ = _run(capsys, *IMPULSE, "--csv", str(path))
    assert status == 0
    header, data = _read(path)
    assert header == ["t_s", "y_tip_m", "u_N"]
    on = impulse_response(thesis_beam, (8, 0.5, 0.5), 0.168, gamma=0.0185)
    np.testing.assert_array_equal(data, np.column_stack([on.time, on.tip, on.control]))


@pytest.mark.parametrize("command", [MOVE, STEP, IMPULSE])
@pytest.mark.parametrize(("target", "message"), [
    ("missing/a.csv", "the folder 'missing' does not exist"),
    ("folder", "is a folder; a file is needed"),
    ("", "give a file name"),
])
def test_csv_path_errors(capsys, tmp_path, monkeypatch, command, target, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder").mkdir()
    status, err = _run(capsys, *command, "--csv", target)
    assert status == 2
    assert err.startswith("resvib: error: --csv") and message in err
    assert err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder"]
    assert not any((tmp_path / "folder").iterdir())


@pytest.mark.parametrize("method", ["analytic", "newmark"])
def test_an_unstable_step_is_one_answer_in_every_form(capsys, tmp_path, method):
    """An unstable loop's step response is a valid answer that says "unstable": exit 0 as
    text, as JSON and with --csv/--plot alike; the files hold the growing response up to
    where it first exceeds GROWTH_LIMIT, and the text and the figure say where."""
    import json

    from resvib.control.step import GROWTH_LIMIT

    unstable = ("step", "thesis-chain", "--pid", "1,100,0", "--method", method)
    status = main(list(unstable))
    out, err = capsys.readouterr()
    assert status == 0 and err == ""
    assert "stable              no" in out and "UNSTABLE" in out and "cut at t =" in out
    status = main([*unstable, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert status == 0 and data["stable"] is False
    assert all(data[key] is None for key in ("RiseTime", "SettlingTime", "Peak", "rms"))
    csv_path, png_path = tmp_path / "step.csv", tmp_path / "step.png"
    status = main([*unstable, "--csv", str(csv_path), "--plot", str(png_path)])
    out, err = capsys.readouterr()
    assert status == 0 and err == "" and "UNSTABLE" in out
    header, data = _read(csv_path)
    assert header == ["t_s", "x4_m"] and np.all(np.isfinite(data))
    assert np.max(np.abs(data[:, 1])) <= GROWTH_LIMIT  # cut where it leaves the limit,
    assert data[-1, 0] < 60.0 and np.max(np.abs(data[:, 1])) > GROWTH_LIMIT / 20  # < t_end
    assert png_path.stat().st_size > 0
    result = step_response(load_system("thesis-chain"), (1, 100, 0), method=method)
    ax = result.plot()
    try:
        assert "UNSTABLE" in ax.get_title() and not ax.patches  # no settling band
        assert any(f"cut at t = {result.cut_at:.6g} s" in text for text in _legend(ax))
    finally:
        plt.close(ax.figure)


def test_dt_with_the_exact_method_sets_the_csv_grid(capsys, tmp_path):
    path = tmp_path / "move.csv"
    status, _ = _run(capsys, *MOVE, "--dt", "0.01", "--csv", str(path))
    assert status == 0
    _, data = _read(path)
    np.testing.assert_allclose(np.diff(data[:, 0]), 0.01, rtol=1e-9)


def test_pose_updated_move_csv(capsys, tmp_path):
    path = tmp_path / "robot.csv"
    status, _ = _run(capsys, "move", "thesis-robot", "--from", "0,0,0", "--to", "2,1,1",
                     "--profile", "[*,0,2t1h,0.3]", "--residual", "0.05",
                     "--pose-model", "updated", "--dt", "0.005", "--csv", str(path))
    assert status == 0
    header, data = _read(path)
    assert header == ["t_s", "updated_m", "updated_acc_m_s2", "frozen_m", "frozen_acc_m_s2"]
    assert data.shape[1] == 5 and np.all(np.isfinite(data))


# ---------------------------------------------------------------- step figure
def test_step_figure_zooms_to_the_action_with_reference_and_band(thesis_chain):
    result = step_response(thesis_chain, (0.5, 3, 0.2), t_end=60)
    t_s = result.metrics.SettlingTime
    ax = result.plot()
    try:
        assert ax.get_xlim() == pytest.approx((0.0, 1.5 * t_s))
        assert 1.5 * t_s < 5.0 < 60.0  # the flat tail is not shown
        final = result.metrics.SteadyStateValue
        assert result.band() == pytest.approx((0.98 * final, 1.02 * final))
        (band,) = ax.patches
        assert _span(band) == pytest.approx(result.band())
        reference = [line for line in ax.lines if line.get_label().startswith("reference")]
        assert np.all(np.asarray(reference[0].get_ydata()) == 1.0)
        marker = [line for line in ax.lines if line.get_label().startswith("settling")]
        assert np.all(np.asarray(marker[0].get_xdata()) == t_s)
        labels = _legend(ax)
        assert labels[0].startswith("x4 (m)")
        assert any("±2 % band about the final value" in text for text in labels)
        assert f"settling time t_s = {t_s:.4g} s" in labels
        assert ax.get_ylabel() == "x4 (m)" and ax.get_xlabel() == "time (s)"
    finally:
        plt.close(ax.figure)


def test_unsettled_step_is_marked_and_shows_the_whole_window(thesis_chain):
    result = step_response(thesis_chain, (0.5, 3, 0.2), t_end=1.0)
    assert result.stable and not result.settled
    ax = result.plot()
    try:
        assert ax.get_xlim() == pytest.approx((0.0, 1.0))
        assert "not settled within the 1 s window" in _legend(ax)
        assert "not settled within the 1 s window" in ax.get_title()
        assert not [line for line in ax.lines if line.get_label().startswith("settling")]
    finally:
        plt.close(ax.figure)


def test_step_figure_in_thesis_conventions_draws_their_final_value(thesis_chain):
    result = step_response(thesis_chain, (0.5, 3, 0.2), t_end=30, conventions="thesis")
    low, high = result.band()
    assert (low + high) / 2 == pytest.approx(result.metrics.SteadyStateValue)
    assert high - low == pytest.approx(0.04 * abs(result.metrics.SteadyStateValue))


def test_step_cli_plot_writes_the_zoomed_figure(capsys, tmp_path):
    path = tmp_path / "step.png"
    status, _ = _run(capsys, *STEP, "--plot", str(path))
    assert status == 0 and path.stat().st_size > 0


# ---------------------------------------------------------------- other figures
def test_impulse_figure_marks_settled_and_unsettled(thesis_beam):
    on = impulse_response(thesis_beam, (8, 0.5, 0.5), 0.168, gamma=0.0185)
    off = impulse_response(thesis_beam, (0, 0, 0), 0.168, gamma=0.0185)
    ax = off.plot(label="control off", band=False)
    on.plot(ax, label="control on")
    try:
        ax.legend()
        labels = _legend(ax)
        assert labels[0] == "control off: not settled within the 3 s window"
        assert labels[1] == f"control on: t_s = {on.settling_time:.4g} s"
        (band,) = ax.patches
        limit = on.band * on.peak
        assert _span(band) == pytest.approx((-limit, limit))
        assert ax.get_ylabel() == "tip displacement y_tip (m)"
    finally:
        plt.close(ax.figure)


def test_output_units_follow_the_coordinates(thesis_beam, thesis_model):
    beam = thesis_beam.linear_model()
    assert beam.output_unit("tip_rz") == "rad" and beam.output_unit("tip_y") == "m"
    assert thesis_model.output_unit() == "m"
    link = load_system("thesis-steel-link").linear_model()
    assert link.output_unit("root_rz") == "rad" and link.output_unit("sensor") == "m"
    mixed = resvib.LinearModel(np.eye(2), np.zeros((2, 2)), np.eye(2),
                               output_matrix=[[1.0, 1.0]], output_names=("sum",),
                               coordinate_names=("a_y", "a_rz"))
    assert mixed.output_unit("sum") == ""


def test_move_figure_names_output_units_and_t_m(thesis_chain):
    result = resvib.move(thesis_chain, 0.05, PROFILE, history=True)
    axes = result.plot()
    try:
        assert axes[0].get_ylabel() == "x4 (m)" and axes[1].get_ylabel() == "x4'' (m/s²)"
        labels = _legend(axes[0])
        assert labels[0] == "x4, exact solution"
        assert labels[1].startswith("end of the move t_m = 2 s")
    finally:
        plt.close(axes[0].figure)


def test_sweep_figure_names_the_output(thesis_chain, tmp_path):
    from resvib.plot import plot_spectrum

    result = resvib.sweep(thesis_chain, 0.05, "[*,0,T,2]", "t_dec", np.linspace(0.2, 1.5, 5))
    assert result.output_label() == ("x4", "m")
    axes = result.plot()
    try:
        assert axes[0].get_ylabel() == "residual RMS of x4 - rest (m)"
        assert axes[1].get_ylabel() == "residual RMS of x4'' (m/s²)"
        assert axes[1].get_xlabel() == "t_dec (s)"
    finally:
        plt.close(axes[0].figure)
    plot_spectrum(tmp_path / "s.png", [result], ["case"], 0.48, "title")
    assert (tmp_path / "s.png").stat().st_size > 0


def test_design_figure_names_the_output_unit(thesis_chain):
    from resvib.design import Limits, design

    result = design(thesis_chain, 0.05, Limits(0.1, 0.5), methods=["rigid", "rule"])
    assert result.output_unit == "m"
    axes = result.plot()
    try:
        assert axes[1].get_ylabel() == "residual RMS of x4 - rest (m)"
        assert any("band of the worst-case RMS" in text for text in _legend(axes[1]))
        assert axes[0].get_ylabel() == "velocity of z (m/s)"
    finally:
        plt.close(axes[0].figure)


# ---------------------------------------------------------------- one plot signature
def _plotting_classes() -> list[type]:
    import importlib
    import inspect
    import pkgutil

    found = {}
    for info in pkgutil.walk_packages(resvib.__path__, "resvib."):
        if info.name.startswith("resvib.thesis"):
            continue
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__ == info.name and callable(getattr(cls, "plot", None)):
                found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return [found[name] for name in sorted(found)]


def test_every_result_that_draws_has_plot_ax_none_path_none():
    """python-control's TimeResponseData.plot(ax=None), with a file: ax first, then path
    by keyword only (``plot(ax=None, *, path=None)``), both None by default, for every
    result class that draws."""
    import inspect

    classes = _plotting_classes()
    assert len(classes) >= 10
    for cls in classes:
        parameters = list(inspect.signature(cls.plot).parameters.values())[1:3]
        assert [(p.name, p.default) for p in parameters] == [("ax", None), ("path", None)], cls
        ax, path = parameters
        assert ax.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD, cls
        assert path.kind is inspect.Parameter.KEYWORD_ONLY, cls


def _results(thesis_chain, thesis_beam):
    """One of every result that draws (small and fast), by class name."""
    from resvib import design
    from resvib.control import PID, SampledLoop
    from resvib.control.placement import placement_sweep
    from resvib.design import Limits, ModalResidual, pose_updated_move, residual_map, robustness
    from resvib.design import design as design_moves
    from resvib.measure.readers import recording_from_arrays
    from resvib.measure.residual import measured_residual
    from resvib.response import TimeHistory

    robot = load_system("thesis-robot")
    time = np.linspace(0.0, 1.0, 101)
    recording = recording_from_arrays(time, {"a": np.sin(20 * time), "b": time}, units="m")
    stop = np.radians([2.0, 1.0, 1.0])
    move = design.move(thesis_chain, 0.05, PROFILE, history=True)
    engine = ModalResidual(design.motion_setup(thesis_chain), 0.05)
    return {
        "Response": move.response, "MoveResult": move,
        "LoopResponse": SampledLoop(thesis_chain.linear_model(), PID(0.5, 3, 0.2), dt=1e-3,
                                    sensor="average").run(2.0),
        "SweepResult": design.sweep(thesis_chain, 0.05, "[*,0,T,2]", "t_dec", "t1h:3t1h:5"),
        "FrequencyMap": design.frequency_map(robot, np.zeros(3), {1: np.radians([0, 10])}),
        "StepResult": step_response(thesis_chain, (0.5, 3, 0.2), t_end=5),
        "ImpulseResponse": impulse_response(thesis_beam, (8, 0.5, 0.5), 0.168),
        "PlacementSweep": placement_sweep(thesis_beam, (8, 0.5, 0.5), [0.15, 0.2], t_end=1),
        "RobustnessCurve": robustness(thesis_chain, 0.05, PROFILE, [-0.1, 0.0, 0.1]),
        "ResidualMap": residual_map(engine, 2.0, np.linspace(0.3, 1.5, 5),
                                    np.linspace(0.3, 1.5, 5)),
        "DesignResult": design_moves(thesis_chain, 0.05, Limits(0.1, 0.2),
                                     methods=["rigid", "zv"]),
        "PoseUpdatedMove": pose_updated_move(robot, np.zeros(3), stop, "[*,0,2t1h,0.3]",
                                             t_res=0.05, dt=0.005),
        "ModalResult": thesis_chain.linear_model().modes(),
        "TimeHistory": TimeHistory(np.linspace(0.0, 1.0, 11), {"a": np.zeros(11),
                                                                "b": np.ones(11)},
                                   {"a": "m"}, title="two signals"),
        "Identification": _identification(),
        "MoveIdentification": _move_identification(),
        "Recording": recording,
        "MeasuredResidual": measured_residual(recording, 0.2, window=0.5),
    }


def _identification():
    from pathlib import Path

    from resvib.measure.frf import read_frfs
    from resvib.measure.identify import identify_frf

    data = Path(__file__).parent / "data"
    frf = read_frfs([data / f"meas_point_{i}.txt" for i in (1, 2, 3)], unit="(m/s^2)/N",
                    frequency_axis=(0, 1))
    return identify_frf(frf, band=(10, 1000), order=30)


def _move_identification():
    from pathlib import Path

    from resvib.measure.gains import identify_move
    from resvib.measure.readers import read_recording

    record = Path(__file__).parents[1] / "examples" / "recordings" / "chain_2t1h.csv"
    return identify_move(read_recording(record), 0.05, "[*,0,2t1h,2]", band=(0.3, 10))


def test_every_result_that_draws_writes_its_file(thesis_chain, thesis_beam, tmp_path,
                                                 monkeypatch):
    """``plot(path=...)`` writes the figure and returns what it drew on; a file name given
    as ``ax`` is the path (``Response.plot("x.svg")``, handed to the one writer, which
    the first call has shown writing); a bad path is one ResvibError."""
    import resvib.plot

    results = _results(thesis_chain, thesis_beam)
    assert set(results) == {cls.__name__ for cls in _plotting_classes()}
    written = []
    real_save = resvib.plot.save
    for name, result in results.items():
        path = tmp_path / f"{name}.png"
        drawn = result.plot(path=path)
        assert path.stat().st_size > 1000, name
        assert drawn is not None, name
        first = tmp_path / f"{name}-positional.svg"
        # the result draws its figure again; the writer's layout and rasterising, which
        # the first call has shown, are left out
        monkeypatch.setattr(resvib.plot, "save", lambda fig, p, close=True, name=name: (
            written.append((name, p)), plt.close(fig) if close else None))
        result.plot(str(first))
        monkeypatch.setattr(resvib.plot, "save", real_save)
        assert written[-1] == (name, first), name
        with pytest.raises(resvib.ResvibError, match="unknown plot format 'xyz'"):
            result.plot(path=tmp_path / "figure.xyz")
    count = len(results)
    assert sorted(p.suffix for p in tmp_path.iterdir()) == [".png"] * count
    real_save(plt.figure(), tmp_path / "one.svg")  # the writer's SVG, once
    assert (tmp_path / "one.svg").read_text().startswith("<?xml")
    plt.close("all")


def test_a_plot_on_the_callers_axes_leaves_the_figure_open(thesis_chain, tmp_path):
    result = resvib.move(thesis_chain, 0.05, PROFILE, history=True)
    fig, ax = plt.subplots()
    try:
        assert result.response.plot(ax, path=tmp_path / "mine.png") is ax
        assert plt.fignum_exists(fig.number) and (tmp_path / "mine.png").exists()
    finally:
        plt.close(fig)
