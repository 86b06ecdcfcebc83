"""Multi-axis designs (issue 20, items 4 and 5): per-joint limits, ``--sync``, the rigid row
as Ruckig plans it, the optimal row over per-joint S-curves, and the robot claim: a move of
Ruckig's time-synchronised duration that is at least 1.2x quieter in the +-10 % worst case.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from resvib.cli import main
from resvib.design import (
    SYNCHRONIZATIONS,
    Limits,
    ModalResidual,
    design,
    quietest_multiaxis,
    synchronised_move,
)
from resvib.errors import ResvibError
from resvib.io import load_system
from resvib.motion import SCurveProfile

from .test_time_optimal import assert_same_motion, ruckig_plan

START, STOP = (0.0, -30.0, -30.0), (60.0, 30.0, 50.0)  # the Table 4.4 move, degrees
TRAVEL = [math.radians(b - a) for a, b in zip(START, STOP, strict=True)]
ROBOT = (3.0, 10.0, 200.0)  # v rad/s, a rad/s^2, j rad/s^3
ERRORS = np.linspace(-0.1, 0.1, 41)  # the worst case: 41 points, every mode scaled


@pytest.fixture(scope="module")
def setup():
    """The thesis robot frozen at its stop pose (20 modes: the residuals of the moves
    below equal those of 80 modes to 1e-15 relative, measured)."""
    return load_system("thesis-robot").motion_setup(pose=np.radians(STOP), modes=20)


def run(capsys, *args):
    status = main(list(args))
    out = capsys.readouterr()
    return status, out.out, out.err


def within(profile, v, a, j):
    """Whether a profile keeps its joint's limits (to 1e-9)."""
    peak_a = max(abs(float(profile.max_acceleration)), abs(float(profile.max_deceleration)))
    ok = abs(float(profile.v_max)) <= v * (1 + 1e-9) and peak_a <= a * (1 + 1e-9)
    return ok and (j is None or not isinstance(profile, SCurveProfile)
                   or profile.jerk <= j * (1 + 1e-9))


# ------------------------------------------------------------------ per-joint limits
def test_limits_per_joint_and_one_timing():
    limits = Limits((3.0, 3.0, 4.0), 10.0, [200.0])
    assert limits.per_axis and limits.jerk == 200.0
    assert [a.v_max for a in limits.axes(3)] == [3.0, 3.0, 4.0]
    # one timing on the largest travel: the tightest of v_i D / |d_i|
    one = limits.one_timing([1.0, -1.0, 2.0])
    assert (one.v_max, one.a_max, one.jerk) == (4.0, 10.0, 200.0)
    assert Limits(3.0, 10.0).one_timing([1.0, 2.0]) == Limits(3.0, 10.0)
    with pytest.raises(ResvibError, match=r"v_max = \(3.0, 3.0, 4.0\): give one value"):
        limits.axes(2)
    with pytest.raises(ResvibError, match="a_max"):
        Limits(1.0, (1.0, -2.0))
    with pytest.raises(ResvibError, match="per-input limits"):
        from resvib.design import shortest_move

        shortest_move(None, limits)


def test_phase_design_with_per_joint_limits_keeps_every_joints_limits(setup):
    v, a, j = (3.0, 2.0, 4.0), (10.0, 5.0, 10.0), (200.0, 100.0, 300.0)
    result = design(setup, TRAVEL, Limits(v, a, j), methods=["rigid", "zv"], modes=20)
    rigid = result.row("rigid").profile  # the first joint's, the others scaled
    for d, vi, ai, ji in zip(TRAVEL, v, a, j, strict=True):
        ratio = d / TRAVEL[0]
        scaled = SCurveProfile(d, rigid.t_acc, rigid.t_con, rigid.t_dec, rigid.t_jerk_acc,
                               rigid.t_jerk_dec)
        assert within(scaled, vi, ai, ji) and scaled.v_max == pytest.approx(
            ratio * rigid.v_max)
    assert result.inputs["v_max"] == list(v) and result.inputs["synchronization"] == "phase"
    assert "3,2,4 rad/s" in str(result)


# ------------------------------------------------------------------ the rigid row
@pytest.mark.parametrize("synchronization", ["time", "none"])
def test_rigid_row_is_ruckigs_trajectory(setup, synchronization):
    v, a, j = (3.0, 3.0, 4.0), (10.0, 6.0, 10.0), (200.0, 50.0, 300.0)
    result = design(setup, TRAVEL, Limits(v, a, j), methods=["rigid"],
                    synchronization=synchronization)
    row = result.row("rigid")
    trajectory = ruckig_plan(TRAVEL, v, a, j, {"time": "Time", "none": "No"}[synchronization])
    assert row.move.t_move == pytest.approx(trajectory.duration, rel=1e-9)
    for axis, profile in enumerate(row.move.profiles):
        assert_same_motion(profile, trajectory, axis=axis, scale=max(map(abs, TRAVEL)))
    # judged as the engine judges the move's own signals (each joint held after its end)
    engine = ModalResidual(setup, TRAVEL)
    np.testing.assert_allclose(row.rms_worst, engine.curve(row.move.signals(), ERRORS)[
        "rms_displacement"].max(), rtol=1e-12)
    data = row.to_dict()
    assert [axis["input"] for axis in data["axes"]] == list(setup.inputs)
    assert data["t_move"] == pytest.approx(trajectory.duration, rel=1e-9)


def test_an_axis_that_ends_early_is_judged_at_the_moves_end(setup):
    """Without synchronisation the joints end apart: the closed form equals a simulation."""
    move = synchronised_move(TRAVEL, *ROBOT, "none", setup.inputs)
    assert len({round(p.t_move, 9) for p in move.profiles}) > 1
    from resvib.design import verify

    check = verify(setup, TRAVEL, move, t_res=1.0, dt=2e-4)
    assert abs(check["exact_difference"]) < 2e-3  # sampled at dt: its own error


# ------------------------------------------------------------------ the optimal row
@pytest.mark.parametrize("j", [(200.0, 100.0, 300.0), None])
def test_quietest_multiaxis_keeps_each_joints_limits_and_the_time(setup, j):
    """With a jerk limit per joint, and without one (the slowest joint keeps its
    trapezoid, the others take S-curves: their jerk ramps are free smoothing)."""
    engine = ModalResidual(setup, TRAVEL)
    v, a = (3.0, 2.5, 4.0), 10.0
    seed = synchronised_move(TRAVEL, v, a, j, "time", setup.inputs)
    move = quietest_multiaxis(engine, Limits(v, a, j), (1,), 0.1, seed.t_move, [seed],
                              ERRORS)
    assert move.t_move == pytest.approx(seed.t_move, rel=1e-8)
    for profile, limits in zip(move.profiles, Limits(v, a, j).axes(3), strict=True):
        assert within(profile, limits.v_max, limits.a_max, limits.jerk)
        assert profile.t_move <= seed.t_move * (1 + 1e-8)
    ours = engine.curve(move.signals(), ERRORS, modes=[1])["rms_displacement"].max()
    theirs = engine.curve(seed.signals(), ERRORS, modes=[1])["rms_displacement"].max()
    assert ours <= theirs * (1 + 1e-12)  # never louder than its seed
    with pytest.raises(ResvibError, match="shorter than the slowest"):
        quietest_multiaxis(engine, Limits(v, a, j), (1,), 0.1, 0.9 * seed.t_move, [seed],
                           ERRORS)


def test_robot_ties_ruckig_and_is_1_2_times_quieter(setup):
    """The issue's case: v 3, a 10, j 200, 0,-30,-30 -> 60,30,50 deg, worst over 41 points
    in +-10 % with every mode scaled; Ruckig's time-synchronised move against the
    optimal row of per-joint S-curves in the same time."""
    result = design(setup, TRAVEL, Limits(*ROBOT), methods=["rigid", "optimal"],
                    synchronization="time")
    rigid, optimal = result.row("rigid"), result.row("optimal")
    assert rigid.move.t_move == pytest.approx(0.815, abs=5e-4)  # the Ruckig figure
    assert optimal.move.t_move <= rigid.move.t_move * (1 + 1e-8)  # a tie is the limit
    for profile in optimal.move.profiles:
        assert within(profile, *ROBOT)
    ratio = rigid.rms_worst / optimal.rms_worst
    assert ratio >= 1.2, f"Ruckig {rigid.rms_worst:.4e} m, optimal {optimal.rms_worst:.4e} m"
    # the one-timing optimal of today needs the rule's 0.823 s and is louder
    assert optimal.rms_worst < design(setup, TRAVEL, Limits(*ROBOT), methods=["optimal"]).row(
        "optimal").rms_worst
    # the rigid row is Ruckig's own trajectory (where ruckig is installed)
    try:
        import ruckig  # noqa: F401
    except ImportError:
        return
    trajectory = ruckig_plan(TRAVEL, *ROBOT)
    assert rigid.move.t_move == pytest.approx(trajectory.duration, rel=1e-9)
    for axis, profile in enumerate(rigid.move.profiles):
        assert_same_motion(profile, trajectory, axis=axis, scale=max(map(abs, TRAVEL)))


# ------------------------------------------------------------------ the command line
def test_cli_per_joint_limits_and_sync(capsys):
    base = ["design", "thesis-robot", "--from", "0,-30,-30", "--to", "60,30,50", "--amax",
            "10", "--jerk", "200"]
    status, out, err = run(capsys, *base, "--vmax", "3,3", "--method", "rigid")
    assert status == 2 and "--vmax = '3,3'" in err and "count must equal the joints" in err
    status, out, err = run(capsys, *base, "--vmax", "3,0,3", "--method", "rigid")
    assert status == 2 and "--vmax" in err
    status, out, err = run(capsys, *base, "--vmax", "3", "--sync", "both")
    assert status == 2 and "--sync = 'both'" in err
    status, out, _ = run(capsys, *base, "--vmax", "3,3,4", "--sync", "none", "--method",
                         "rigid", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["v_max"] == [3.0, 3.0, 4.0] and data["synchronization"] == "none"
    axes = data["results"][0]["axes"]
    move = synchronised_move(TRAVEL, (3.0, 3.0, 4.0), 10.0, 200.0, "none")
    assert [a["t_move"] for a in axes] == pytest.approx([p.t_move for p in move.profiles])
    status, out, err = run(capsys, "design", "thesis-chain", "--distance", "0.1", "--vmax",
                           "1", "--amax", "5", "--sync", "time")
    assert status == 2 and "--sync = 'time'" in err


def test_sync_help_names_the_librarys_synchronisations(capsys):
    with pytest.raises(SystemExit):
        main(["design", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "time|phase|none" in text and all(name in text for name in SYNCHRONIZATIONS)


# ------------------------------------------------------------------ along the path
def test_path_band_is_f1_along_the_move(capsys):
    from resvib.design import path_band

    robot = load_system("thesis-robot")
    found = path_band(robot, np.radians(START), np.radians(STOP), points=5)
    assert found.f1[0] == pytest.approx(7.61, abs=5e-3)  # the figures
    assert found.f1[-1] == pytest.approx(5.48, abs=5e-3)
    assert found.low == 0.0 and found.band == pytest.approx(found.f1[0] / found.f1[-1] - 1)
    assert found.spread == pytest.approx((7.61 - 5.476) / (7.61 + 5.476), abs=1e-3)
    with pytest.raises(ResvibError, match="points = 1"):
        path_band(robot, np.radians(START), np.radians(STOP), points=1)
    status, out, _ = run(capsys, "design", "thesis-robot", "--from", "0,-30,-30", "--to",
                         "60,30,50", "--vmax", "3", "--amax", "10", "--method", "rigid",
                         "--band", "path", "--json")
    data = json.loads(out)
    assert status == 0 and data["band"] == pytest.approx(data["path_band"]["band"])
    assert data["path_band"]["f1_start_hz"] == pytest.approx(7.61, abs=5e-3)
    status, _, err = run(capsys, "design", "thesis-chain", "--distance", "0.1", "--vmax", "1",
                         "--amax", "5", "--band", "path")
    assert status == 2 and "--band path" in err
    status, _, err = run(capsys, "design", "thesis-chain", "--distance", "0.1", "--vmax", "1",
                         "--amax", "5", "--pose-check")
    assert status == 2 and "--pose-check" in err


def test_pose_updated_check_of_a_per_joint_move(setup):
    """Stepped frozen, the per-joint move's residual is the closed form's; carried along
    the path, another (one short window, a coarse step: seconds)."""
    from resvib.design import pose_updated_check

    robot = load_system("thesis-robot")
    move = synchronised_move(TRAVEL, *ROBOT, "time", setup.inputs)
    check = pose_updated_check(robot, np.radians(START), np.radians(STOP), move, t_res=0.3,
                               dt=0.005)
    closed = ModalResidual(setup, TRAVEL, 0.3).curve(move.signals(), [0.0])[
        "rms_displacement"][0]
    assert check["frozen_rms"] == pytest.approx(closed, rel=0.05)  # Newmark at 5 ms
    assert check["pose_updated_rms"] > 0 and abs(check["ratio"] - 1) > 1e-3
    # one timing for every joint, given as the first joint's profile: the same as per joint
    phase = synchronised_move(TRAVEL, *ROBOT, "phase", setup.inputs)
    one = pose_updated_check(robot, np.radians(START), np.radians(STOP), phase.profiles[0],
                             t_res=0.05, dt=0.01)
    each = pose_updated_check(robot, np.radians(START), np.radians(STOP), phase, t_res=0.05,
                              dt=0.01)
    assert one["pose_updated_rms"] == pytest.approx(each["pose_updated_rms"], rel=1e-9)


def test_a_per_joint_row_exports_each_joints_own_setpoints(setup, tmp_path):
    """Without synchronisation each joint has its own profile: the setpoint table samples
    each from its own (held after its end), and a profile file of it is refused."""
    from resvib.design import describe, export, read_move, setpoint_table

    result = design(setup, TRAVEL, Limits(*ROBOT), methods=["rigid"], synchronization="none")
    row = result.row("rigid")
    header, rows = setpoint_table(result, "rigid", rate=1000.0)
    table = np.array([[np.nan if v is None else v for v in r] for r in rows])
    assert table[-1, 0] >= row.move.t_move > table[-2, 0]
    for axis, (name, profile) in enumerate(zip(row.move.inputs, row.move.profiles,
                                               strict=True)):
        position = table[:, 1 + 4 * axis]
        assert header[1 + 4 * axis].startswith(f"{name}_position")
        inside = table[:, 0] <= profile.t_move
        np.testing.assert_allclose(position[inside],
                                   profile.as_piecewise()(table[inside, 0]), rtol=0,
                                   atol=1e-12)
        np.testing.assert_allclose(position[~inside], profile.distance, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(table[~inside, 2 + 4 * axis], 0.0)
    data = describe(result, "rigid")
    assert data["synchronization"] == "none" and data["t_move"] == row.move.t_move
    assert [one["profile"]["distance"] for one in data["inputs"]] == pytest.approx(TRAVEL)
    path = export(result, tmp_path / "move.json", "rigid")
    with pytest.raises(ResvibError, match="per-joint move"):
        read_move(path)
