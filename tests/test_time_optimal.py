"""The shortest and the stretched rest-to-rest moves in closed form (issue 20, item 0),
against Ruckig's time-optimal planner where it is installed."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from resvib.errors import ResvibError
from resvib.motion import SCurveProfile, TrapezoidalProfile
from resvib.motion.trapezoid import shortest_profile, shortest_times, stretched_times

# distances and limits: every case of which limits are reached (v and a, a only, v only,
# neither) and both signs
DISTANCES = (1e-4, 0.01, 0.05, 0.3, 1.0471975511965976, 2.0, -0.7, 25.0)
LIMITS = ((3.0, 10.0, 200.0), (0.05, 0.1, 0.5), (1.0, 0.5, 0.1), (0.5, 4.0, 1000.0),
          (2.0, 1.0, None), (0.1, 3.0, None))


def ruckig_plan(distances, v_max, a_max, jerk, synchronization="Time"):
    """Ruckig's trajectory of a rest-to-rest move from 0 (one limit per axis)."""
    ruckig = pytest.importorskip("ruckig")
    n = len(distances)
    data = ruckig.InputParameter(n)
    data.current_position = [0.0] * n
    data.target_position = [float(d) for d in distances]

    def each(value):
        return [math.inf if v is None else float(v) for v in np.broadcast_to(
            np.array(value, dtype=object), (n,))]
    data.max_velocity, data.max_acceleration, data.max_jerk = each(v_max), each(a_max), \
        each(jerk)
    data.synchronization = getattr(ruckig.Synchronization, synchronization)
    trajectory = ruckig.Trajectory(n)
    result = ruckig.Ruckig(n).calculate(data, trajectory)
    assert result in (ruckig.Result.Working, ruckig.Result.Finished)
    return trajectory


def _jerk(profile, t):
    return profile.as_piecewise().derivative(3)(t)


def assert_same_motion(profile, trajectory, axis=0, scale=1.0):
    """Position, velocity, acceleration (and jerk between breaks) equal Ruckig's."""
    times = np.linspace(0.0, 1.05 * trajectory.duration, 157)
    # the acceleration of a trapezoid jumps at its breaks: sample between them
    times = times[np.abs(times[:, None] - profile.breaks[None, :]).min(axis=1)
                  > 1e-9 * trajectory.duration]
    theirs = np.array([trajectory.at_time(float(t)) for t in times])  # (times, 3, axes)
    for k, ours in enumerate((profile.position(times), profile.velocity(times),
                              profile.acceleration(times))):
        np.testing.assert_allclose(ours, theirs[:, k, axis], rtol=0,
                                   atol=1e-9 * scale * max(1.0, np.abs(theirs[:, k, axis]).max()))
    phases = trajectory.profiles[0][axis]
    edges = np.concatenate([[0.0], np.cumsum(phases.t)])
    middles = 0.5 * (edges[1:] + edges[:-1])
    keep = np.array(phases.t) > 1e-9
    if isinstance(profile, SCurveProfile):
        np.testing.assert_allclose(_jerk(profile, middles[keep]), np.array(phases.j)[keep],
                                   rtol=1e-9, atol=1e-9 * max(abs(v) for v in phases.j))


@pytest.mark.parametrize(("v_max", "a_max", "jerk"), LIMITS)
def test_shortest_equals_ruckig(v_max, a_max, jerk):
    for distance in DISTANCES:
        trajectory = ruckig_plan([distance], v_max, a_max, jerk)
        profile = shortest_profile(distance, v_max, a_max, jerk)
        assert profile.t_move == pytest.approx(trajectory.duration, rel=1e-9, abs=0)
        assert_same_motion(profile, trajectory, scale=abs(distance))


@pytest.mark.parametrize(("v_max", "a_max", "jerk"), LIMITS)
def test_stretched_equals_ruckigs_time_synchronised_axis(v_max, a_max, jerk):
    """The second axis of a time-synchronised pair takes the first's (longer) time."""
    for long, ratio in itertools.product((0.05, 1.0, 25.0), (0.999, 0.7, 0.3, 0.05, 1e-3)):
        trajectory = ruckig_plan([long, ratio * long], v_max, a_max, jerk)
        profile = shortest_profile(ratio * long, v_max, a_max, jerk,
                                   t_move=trajectory.duration)
        assert profile.t_move == pytest.approx(trajectory.duration, rel=1e-12)
        assert_same_motion(profile, trajectory, axis=1, scale=long)


def test_cases_and_limits_met():
    # a and v reached, a only, v only, neither
    assert shortest_times(2.0, 3.0, 10.0, 200.0)[1] > 0
    t_acc, t_con, t_jerk = shortest_times(0.3, 3.0, 10.0, 200.0)
    assert t_con == 0 and t_acc > 2 * t_jerk
    t_acc, t_con, t_jerk = shortest_times(1.0, 0.5, 4.0, 10.0)
    assert t_con > 0 and t_acc == pytest.approx(2 * t_jerk)
    t_acc, t_con, t_jerk = shortest_times(1e-4, 3.0, 10.0, 200.0)
    assert t_con == 0 and t_acc == pytest.approx(2 * t_jerk)
    for (v, a, j), d in itertools.product(LIMITS, DISTANCES):
        p = shortest_profile(d, v, a, j)
        assert isinstance(p, TrapezoidalProfile if j is None else SCurveProfile)
        assert abs(p.v_max) <= v * (1 + 1e-12) and abs(p.max_acceleration) <= a * (1 + 1e-12)
        assert p.position(p.t_move) == pytest.approx(d, rel=1e-12)
        if j is not None:
            assert p.jerk <= j * (1 + 1e-9)
        # every longer time is reachable and keeps the limits
        for factor in (1.0, 1.01, 1.5, 4.0, 100.0):
            q = shortest_profile(d, v, a, j, t_move=factor * p.t_move)
            assert q.t_move == pytest.approx(factor * p.t_move, rel=1e-12)
            assert abs(q.v_max) <= v * (1 + 1e-12)
            assert abs(q.max_acceleration) <= a * (1 + 1e-12)
            assert q.position(q.t_move) == pytest.approx(d, rel=1e-12)
            if j is not None:
                assert q.jerk <= j * (1 + 1e-9)


def test_bad_input_names_the_parameter():
    with pytest.raises(ResvibError, match="distance = 0.0"):
        shortest_times(0.0, 1.0, 1.0)
    with pytest.raises(ResvibError, match="a_max"):
        shortest_times(1.0, 1.0, -1.0)
    with pytest.raises(ResvibError, match="jerk"):
        shortest_times(1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ResvibError, match="t_move = 0.5: shorter"):
        stretched_times(1.0, 0.5, 1.0, 1.0)
