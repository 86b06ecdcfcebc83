"""Results as other libraries read them (issue 18, item 5): ``to_pandas()`` of every table
and time history is its CSV as a DataFrame; ``to_control()`` of every time response is
python-control's ``TimeResponseData`` of the same samples; the computations that returned
dicts return result objects."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import resvib
from resvib import ResvibError
from resvib.control import PID, SampledLoop, step_response
from resvib.control.after_move import PControl, closed_loop, controlled_history
from resvib.control.lqr import ControllerComparison
from resvib.control.placement import GridOptimum, impulse_response, placement_sweep
from resvib.response import TimeHistory

pandas = pytest.importorskip("pandas")

PROFILE = "[*,0,2t1h,2]"


@pytest.fixture(scope="module")
def beam():
    import dataclasses

    return dataclasses.replace(resvib.load_system("thesis-cantilever"), elements=6)


def _tables(thesis_chain, beam):
    """result -> (header, rows) its to_pandas must equal."""
    move = resvib.move(thesis_chain, 0.05, PROFILE, history=True)
    sweep = resvib.sweep(thesis_chain, 0.05, "[*,0,T,2]", "t_dec", "t1h:3t1h:4")
    step = step_response(thesis_chain, (0.5, 3, 0.2), t_end=3)
    pulse = impulse_response(beam, (8, 0.5, 0.5), 0.168, t_end=0.5)
    place = placement_sweep(beam, (8, 0.5, 0.5), [0.15, 0.2], t_end=0.5)
    modes = thesis_chain.linear_model().modes()
    from resvib.design import robustness

    curve = robustness(thesis_chain, 0.05, PROFILE, [-0.1, 0.0, 0.1])
    return {"MoveResult": (move, move.history()), "SweepResult": (sweep, sweep.rows()),
            "StepResult": (step, step.history()), "ImpulseResponse": (pulse, pulse.history()),
            "PlacementSweep": (place, place.table()), "ModalResult": (modes, modes.table()),
            "RobustnessCurve": (curve, curve.table())}


def test_to_pandas_is_the_csv_of_every_table_and_history(thesis_chain, beam):
    for name, (result, (header, rows)) in _tables(thesis_chain, beam).items():
        frame = result.to_pandas()
        assert list(frame.columns) == list(header), name
        assert frame.shape == (len(rows), len(header)), name
        expected = pandas.DataFrame(rows, columns=header)
        pandas.testing.assert_frame_equal(frame, expected, check_dtype=False, obj=name)


def test_response_views_carry_outputs_and_inputs_by_name(thesis_chain):
    response = resvib.move(thesis_chain, 0.05, PROFILE, history=True).response
    frame = response.to_pandas()
    assert list(frame.columns) == ["t_s", "x1_m", "x2_m", "x3_m", "x4_m", "z_m"]
    np.testing.assert_array_equal(frame["x4_m"].to_numpy(), response.output("x4"))
    data = response.to_control()
    assert list(data.output_labels) == ["x1", "x2", "x3", "x4"]
    assert list(data.input_labels) == ["z"]
    np.testing.assert_array_equal(data.time, response.time)
    np.testing.assert_array_equal(data.outputs[3], response.output("x4"))
    np.testing.assert_array_equal(np.ravel(data.inputs), response.inputs[:, 0])


def test_a_loop_response_adds_the_reference_and_the_sensor(thesis_chain):
    run = SampledLoop(thesis_chain.linear_model(), PID(0.5, 3, 0.2), 1e-3).run(1.0)
    frame = run.to_pandas()
    assert {"sensor", "reference", "z_m"} <= set(frame.columns)
    np.testing.assert_array_equal(frame["sensor"].to_numpy(), run.sensor)
    assert list(run.to_control().input_labels) == ["reference", "z"]


def test_step_to_control_is_the_history(thesis_chain):
    step = step_response(thesis_chain, (0.5, 3, 0.2), t_end=3)
    data = step.to_control()
    np.testing.assert_array_equal(data.time, step.time)
    np.testing.assert_array_equal(np.ravel(data.outputs), step.output)
    assert list(data.output_labels) == ["x4_m"]


def test_time_history_serialises_prints_draws_and_converts(tmp_path):
    history = TimeHistory(np.linspace(0.0, 1.0, 5), {"a": np.arange(5.0), "b": -np.arange(5.0)},
                          {"a": "m/s^2"}, title="demo")
    assert history.history()[0] == ["t_s", "a_m_s2", "b"]
    assert history.to_dict()["signals"]["b"] == [0.0, -1.0, -2.0, -3.0, -4.0]
    assert "demo: 5 samples on [0, 1] s; a (m/s^2), b" == str(history)
    assert list(history.to_pandas().columns) == ["t_s", "a_m_s2", "b"]
    assert list(history.to_control().output_labels) == ["a", "b"]
    assert len(history.plot(path=tmp_path / "h.png")) == 2
    with pytest.raises(ResvibError, match="'c': not a signal"):
        history.output("c")


def test_controlled_history_is_a_time_history():
    link = resvib.load_system("thesis-steel-link")
    result = resvib.move(link, np.radians(90), "[*,0,0.1,1]")
    run = controlled_history(link, result, PControl(5.0), dt=1e-2)
    assert isinstance(run, TimeHistory) and set(run.signals) == {"sensor", "speed",
                                                                  "deflection"}
    assert run.units["speed"] == "rad/s" and run.time[-1] == pytest.approx(5.0)
    free = closed_loop(link, PControl(5.0)).free_response(
        np.zeros(2 * link.motion_setup().model.n_dof), [0.0, 0.1])
    assert isinstance(free, TimeHistory) and "sensor" in free.signals


def test_a_placement_optimum_is_a_result():
    beam = resvib.load_system("thesis-cantilever")
    place = placement_sweep(beam, (8, 0.5, 0.5), [0.15, 0.197], gamma=0.0185, load="node")
    best = place.optimum("rms")
    assert isinstance(best, GridOptimum) and best.criterion == "rms"
    assert place.to_dict()["optimum_rms"] == best.to_dict()
    assert best.position in (0.15, 0.197) and str(best).startswith("position ")
    assert place.optimum("settling").tied == [0.15, 0.197]  # the same grid t_s


def test_a_controller_comparison_is_a_table():
    rows = [{"controller": "PID", "gains": [1.0, 2.0, 3.0], "ITAE": 1.5, "SettlingTime": 2.0,
             "Overshoot": 5.0, "RMS": 0.1, "PeakActuator": 4.0, "PeakActuatorNoKick": 3.0},
            {"controller": "LQR", "gains": None, "ITAE": 1.0, "SettlingTime": 1.0,
             "Overshoot": 0.0, "RMS": 0.2, "PeakActuator": 2.0, "PeakActuatorNoKick": 2.0}]
    comparison = ControllerComparison(rows)
    header, table = comparison.table()
    assert header[:4] == ["controller", "Kp", "Ki", "Kd"] and "SettlingTime_s" in header
    assert table[1][1:4] == [None, None, None]
    assert comparison.to_dict() == {"results": rows}
    assert comparison.to_pandas().shape == (2, len(header))
    assert str(comparison).splitlines()[1].startswith("LQR: ITAE 1")


def test_without_pandas_to_pandas_says_so(thesis_chain, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ResvibError, match="pip install pandas"):
        thesis_chain.linear_model().modes().to_pandas()


def test_the_views_import_their_libraries_only_when_asked():
    code = ("import sys, resvib.interop, resvib.response, resvib.modes; "
            "print('pandas' in sys.modules, 'control' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]
