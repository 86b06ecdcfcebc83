"""Multi-axis moves with per-axis limits and synchronisation (issue 20, items 0 and 4),
against Ruckig where it is installed, and their residual superposed by the engine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from resvib.design import ModalResidual, motion_setup
from resvib.design.synchronised import axis_limits, synchronised_move
from resvib.errors import ResvibError
from resvib.io import load_system
from resvib.motion import SCurveProfile

from .test_time_optimal import assert_same_motion, ruckig_plan

ROBOT_MOVE = [math.radians(v) for v in (60.0, 60.0, 80.0)]  # 0,-30,-30 -> 60,30,50 deg
CASES = [
    (ROBOT_MOVE, 3.0, 10.0, 200.0),
    (ROBOT_MOVE, (3.0, 3.0, 4.0), (10.0, 6.0, 10.0), (200.0, 50.0, 300.0)),
    ([0.4, -1.5, 0.0, 2.0], (1.0, 2.0, 0.5, 3.0), 4.0, (10.0, 100.0, 40.0, 7.0)),
    ([0.05, 0.3, -0.01], (0.2, 0.1, 0.3), (0.5, 1.0, 0.2), None),
]


@pytest.mark.parametrize("case", range(len(CASES)))
@pytest.mark.parametrize("synchronization", ["time", "phase", "none"])
def test_equals_ruckigs_trajectory(case, synchronization):
    distances, v, a, j = CASES[case]
    name = {"time": "Time", "phase": "Phase", "none": "No"}[synchronization]
    trajectory = ruckig_plan(distances, v, a, j, name)
    move = synchronised_move(distances, v, a, j, synchronization)
    assert move.t_move == pytest.approx(trajectory.duration, rel=1e-9)
    for axis, profile in enumerate(move.profiles):
        assert_same_motion(profile, trajectory, axis=axis, scale=max(map(abs, distances)))


def test_robot_time_synchronised_duration_and_limits():
    move = synchronised_move(ROBOT_MOVE, 3.0, 10.0, 200.0)
    assert move.synchronization == "time"
    assert move.t_move == pytest.approx(0.815, abs=5e-4)  # the Ruckig figure
    for p in move.profiles:
        assert isinstance(p, SCurveProfile) and p.t_move == pytest.approx(move.t_move)
        assert abs(p.v_max) <= 3.0 * (1 + 1e-12) and p.jerk <= 200 * (1 + 1e-9)
    # phase: the slowest axis' profile scaled; a limit it would break falls back to time
    assert synchronised_move(ROBOT_MOVE, 3.0, 10.0, 200.0, "phase").synchronization == "phase"
    assert synchronised_move([1.0, 1.0], (1.0, 3.0), (10.0, 2.0), None,
                             "phase").synchronization == "time"


def test_engine_superposes_each_inputs_profile():
    """Several inputs with their own profiles: the sum of one engine per input."""
    robot = load_system("thesis-robot")
    setup = motion_setup(robot)
    engine = ModalResidual(setup, ROBOT_MOVE)
    errors = np.linspace(-0.1, 0.1, 5)
    phase = synchronised_move(ROBOT_MOVE, 3.0, 10.0, 200.0, "phase", setup.inputs)
    # one timing for every axis: equals the engine's load-mix path
    _, signal = engine.signal(phase.profiles[0])
    np.testing.assert_allclose(engine.deviation(phase.signals(), 1 + errors),
                               engine.deviation(signal, 1 + errors), rtol=1e-9, atol=1e-12)
    time = synchronised_move(ROBOT_MOVE, 3.0, 10.0, 200.0, "time", setup.inputs)
    total = engine.deviation(time.signals(), 1 + errors)
    parts = sum(engine.deviation({name: s}, 1 + errors) for name, s in time.signals().items())
    np.testing.assert_allclose(total, parts, rtol=1e-12, atol=1e-15)
    rms = engine.curve(time.signals(), errors)["rms_displacement"]
    assert np.all(np.isfinite(rms)) and rms.max() > 0
    with pytest.raises(ResvibError, match="signals for"):
        engine.deviation({"nope": signal}, [1.0])


def test_bad_limits_and_synchronisation():
    assert axis_limits(3, 3.0, (1.0, 2.0, 3.0))[1] == (1.0, 2.0, 3.0)
    with pytest.raises(ResvibError, match="v_max = \\(1.0, 2.0\\): give one value"):
        axis_limits(3, (1.0, 2.0), 1.0)
    with pytest.raises(ResvibError, match="jerk"):
        axis_limits(2, 1.0, 1.0, (1.0, None))
    with pytest.raises(ResvibError, match="synchronization = 'sync'"):
        synchronised_move([1.0], 1.0, 1.0, synchronization="sync")
    with pytest.raises(ResvibError, match="no axis moves"):
        synchronised_move([0.0, 0.0], 1.0, 1.0)
