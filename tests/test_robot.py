"""The thesis robot (chapter 4) end to end: the model file, poses, multi-axis moves, CLI."""

import json
import math

import numpy as np
import pytest

from resvib import design
from resvib.cli import main
from resvib.errors import ResvibError
from resvib.io import frame_from_table, load_system, parse_system
from resvib.signals import time_grid
from resvib.solvers import simulate
from resvib.systems.frame3d import Section3D
from resvib.thesis import robot_results as rr

STOP = np.radians([60.0, 30.0, 50.0])
START = np.radians([0.0, -30.0, -30.0])


@pytest.fixture(scope="module")
def robot():
    """The built-in thesis robot on a 0.1 m mesh (f1 converged to 1e-8 already)."""
    return frame_from_table(rr.robot_table(), "thesis_robot.toml", element_size=0.1)


def run(capsys, *args):
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


# ---------------------------------------------------------------- sections
def test_section_shapes_match_the_closed_forms():
    tube = Section3D.tube("t", 1.0, 1.0, 1.0, 0.15, 0.1325)
    assert tube.area * 1e4 == pytest.approx(155.31, abs=0.01)  # Table 4.1
    assert tube.iy * 1e8 == pytest.approx(15553, rel=1e-4)
    assert tube.torsion == pytest.approx(2 * tube.iy) and tube.polar == tube.torsion
    rect = Section3D.rectangle("r", 1.0, 1.0, 1.0, 0.048, 0.0875)
    assert (rect.iy * 1e8, rect.iz * 1e8) == pytest.approx((267.97, 80.64), abs=0.01)
    # Roark: a square's J = 0.1406 a^4 (the series value 0.1406)
    square = Section3D.rectangle("s", 1.0, 1.0, 1.0, 0.1, 0.1)
    assert square.torsion == pytest.approx(0.1406e-4, rel=2e-3)
    box = Section3D.box("b", 1.0, 1.0, 1.0, 0.0854, 0.12, 0.01)
    assert box.area * 1e4 == pytest.approx(37.08, abs=1e-6)
    assert (box.iz * 1e8, box.iy * 1e8) == pytest.approx((389.73, 684.76), abs=0.01)
    # thin-walled limit: Bredt J -> 4 A_m^2 t / perimeter
    thin = Section3D.box("thin", 1.0, 1.0, 1.0, 1.0, 1.0, 1e-4)
    assert thin.torsion == pytest.approx(4 * (1 - 1e-4) ** 4 * 1e-4 / (4 * (1 - 1e-4)))
    for build, message in ((lambda: Section3D.tube("t", 1, 1, 1, 0.1, 0.2), "inner_radius"),
                           (lambda: Section3D.box("b", 1, 1, 1, 0.1, 0.1, 0.06), "wall")):
        with pytest.raises(ResvibError, match=message):
            build()


# ---------------------------------------------------------------- the model file
def test_builtin_robot_loads_with_its_topology(robot):
    frame = load_system("thesis-robot")
    assert frame.name == "thesis robot" and len(frame.joints) == 3
    assert frame.joint_order() == (0, 1, 2)
    assert [m.section.name for m in frame.members][:4] == ["member-11", "member-12",
                                                           "member-13", "member-2"]
    assert sum(m for m, _ in frame.masses.values()) == pytest.approx(
        sum(rr.pub.TABLE_4_3["motor_masses"]))
    # the mesh does not matter at this level: 25 mm and 0.1 m agree to 1e-7
    np.testing.assert_allclose(frame.natural_frequencies(3, STOP),
                               robot.natural_frequencies(3, STOP), rtol=1e-7)


def test_f1_is_independent_of_axis_one_and_rises_from_stop_to_start(robot):
    at_stop = robot.natural_frequencies(4, STOP)
    for theta1 in (0.0, -2.0, 3.0):
        np.testing.assert_allclose(robot.natural_frequencies(4, [theta1, *STOP[1:]]), at_stop,
                                   rtol=1e-8)
    # the thesis: the move goes "from rigid to flexible position"
    assert robot.natural_frequencies(1, START)[0] > 1.3 * at_stop[0]


def test_sensor_direction_is_a2_cross_bc_at_any_pose(robot):
    for pose in (STOP, START, [0.3, -0.7, 1.1]):
        posed = robot.posed(pose)
        nodes = posed.nodes
        bc = np.subtract(nodes["C"], nodes["B"])
        expected = np.cross(posed.joints[1].axis, bc / np.linalg.norm(bc))
        (node, direction, kind), = posed.outputs["sensor"]
        assert node == "S" and kind == "translation"
        np.testing.assert_allclose(direction, expected, atol=1e-12)


FRAME_TOML = """
[frame]
name = "arm"
nodes = {{ G = [0, 0, 0], O = [0, 0, 0], A = [0, 0, 0.5], A2 = [0, 0, 0.5], B = [0.4, 0, 0.5] }}
[[frame.sections]]
name = "arm"
youngs_modulus = 210e9
shear_modulus = 80e9
density = 7850
{section}
[[frame.members]]
from = "O"
to = "A"
section = "arm"
elements = 4
[[frame.members]]
from = "A2"
to = "B"
section = "arm"
element_size = 0.1
[[frame.supports]]
node = "G"
[[frame.joints]]
base = "G"
moving = "O"
axis = [0, 0, 1]
stiffness = 1e4
[[frame.joints]]
base = "A"
moving = "A2"
axis = [0, 1, 0]
stiffness = {stiffness}
[[frame.masses]]
node = "B"
mass = 2.0
inertia = [0.01, 0.01, 0.01]
[frame.sensor]
node = "B"
direction = [0, 0, 1]
[frame.damping]
mass = 0.0
stiffness = 0.001
{extra}
"""
BOX = 'shape = "box"\ndimensions = [0.04, 0.06, 0.004]'


def frame_text(section=BOX, stiffness="5e3", extra=""):
    return FRAME_TOML.format(section=section, stiffness=stiffness, extra=extra)


def test_frame_file_builds_the_described_frame():
    frame = parse_system(frame_text(), "arm.toml")
    assert frame.name == "arm" and len(frame.members) == 2
    assert [len(m.nodes) - 1 for m in frame.members] == [4, 4]
    assert frame.rayleigh == (0.0, 0.001)
    explicit = Section3D.box("arm", 210e9, 80e9, 7850, 0.04, 0.06, 0.004)
    values = "\n".join(f"{k} = {getattr(explicit, k)!r}" for k in
                       ("area", "iy", "iz", "torsion", "polar"))
    same = parse_system(frame_text(section=values), "arm.toml")
    np.testing.assert_allclose(same.natural_frequencies(4), frame.natural_frequencies(4),
                               rtol=1e-12)
    welded = parse_system(frame_text(stiffness='"inf"'), "arm.toml")
    assert len(welded.linear_model().coordinate_names) == \
        len(frame.linear_model().coordinate_names) - 1


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (dict(extra="colour = 1"), r"unknown key 'colour' in \[frame.damping\] \(allowed"),
        (dict(section='shape = "tube"\ndimensions = [0.1]'),
         r"\[frame.sections #1\] dimensions = \[0.1\]: a tube needs 2 numbers"),
        (dict(section='shape = "oval"\ndimensions = [0.1, 0.05]'),
         r"shape = 'oval': must be one of tube, rectangle, box"),
        (dict(section="area = 1e-3"), r"needs area, iy, iz and torsion \(missing: iy, iz"),
        (dict(section=BOX + "\narea = 1e-3"), r"give dimensions \(m\) and none of area"),
        (dict(stiffness='"soft"'), r"\[frame.joints #2\] stiffness = 'soft'"),
        (dict(stiffness="-1"), r"\[frame.joints #2\] stiffness = -1: must be >= 0"),
        (dict(extra="[[frame.outputs]]\nname = \"x\"\nnode = \"Q\"\ndirection = [1, 0, 0]"),
         r"\[frame.outputs #1\] node = 'Q': no such node"),
    ],
)
def test_frame_file_errors_name_the_table_key_and_rule(edit, message):
    with pytest.raises(ResvibError, match=message):
        parse_system(frame_text(**edit), "arm.toml")


def test_frame_file_geometry_errors():
    text = frame_text().replace("A2 = [0, 0, 0.5]", "A2 = [0, 0, 0.6]")
    with pytest.raises(ResvibError, match=r"arm.toml: \[frame.joints #2\] joint 'A'-'A2'"):
        parse_system(text, "arm.toml")
    text = frame_text().replace("[[frame.supports]]\nnode = \"G\"\n", "")
    with pytest.raises(ResvibError, match="no supports"):
        parse_system(text, "arm.toml")
    text = frame_text().replace('to = "B"', 'to = "A2"')
    with pytest.raises(ResvibError, match="the end nodes coincide"):
        parse_system(text, "arm.toml")


# ---------------------------------------------------------------- multi-axis moves
def test_a_three_axis_move_is_the_sum_of_one_axis_moves(robot):
    """Linearity: the combined load column equals superposed single-joint responses."""
    posed = robot.posed(STOP)
    setup = posed.motion_setup(modes=12)
    travel = STOP - START
    notation = "[*,0,2t1h,1.5]"
    together = design.move(posed, travel, notation, t_res=1.0, history=True, dt=0.005,
                           modes=12)
    times = together.response.time
    alone = np.zeros_like(times)
    for name in setup.inputs:
        profile = together.profiles[name]
        alone += simulate(setup.model, {name: profile}, times[-1], 0.005).output("sensor")
    np.testing.assert_allclose(together.response.output("sensor"), alone, atol=1e-12,
                               rtol=1e-9)
    assert [p.distance for p in together.profiles.values()] == pytest.approx(travel)
    data = together.to_dict()
    assert [entry["angle_deg"] for entry in data["joints"]] == pytest.approx([60, 60, 80])
    assert data["timing_frequency_hz"] == pytest.approx(
        robot.natural_frequencies(1, STOP)[0], rel=1e-9)


def test_frozen_pose_closed_form_equals_time_stepping(robot):
    # CVODES integrates piece by piece; Newmark samples the load, and the jumps of the
    # joint accelerations between grid points cost it O(dt) in a residual that is 97 %
    # cancelled (7 % at dt = 0.25 ms on this coarse model)
    posed = robot.posed(STOP)
    exact = design.move(posed, STOP - START, "[*,0,2t1h,1.5]", t_res=1.0)
    cvodes = design.move(posed, STOP - START, "[*,0,2t1h,1.5]", t_res=1.0,
                         method="cvodes", dt=1e-3)
    assert cvodes.rms_acceleration == pytest.approx(exact.rms_acceleration, rel=1e-4)
    assert cvodes.rms_displacement == pytest.approx(exact.rms_displacement, rel=1e-5)


def test_even_multiples_of_t1h_cancel_the_first_mode(robot):
    results = design.moves(robot.posed(STOP), STOP - START,
                           [f"[*,0,{k}t1h,1.5]" for k in range(1, 7)], t_res=1.0)
    rms = np.array([r.rms_acceleration for r in results])
    assert np.all(rms[1::2] < 0.1 * rms[0])  # 2, 4, 6 t1h
    assert np.all(rms[2::2] > 3 * rms[1::2][:2])  # 3, 5 t1h ring more than 2, 4


def test_travel_must_match_the_joints(robot):
    with pytest.raises(ResvibError, match=r"travel = .*expected 3 value\(s\)"):
        design.move(robot.posed(STOP), 1.0, "[*,0,2t1h,1.5]")


def test_frequency_map_varies_one_or_two_joints(robot):
    grid = np.radians([-30.0, 0.0, 30.0])
    one = design.frequency_map(robot, STOP, {1: grid}, count=2)
    assert one.frequencies_hz.shape == (3, 2)
    np.testing.assert_allclose(one.f1[2], robot.natural_frequencies(1, STOP)[0], rtol=1e-9)
    two = design.frequency_map(robot, STOP, {1: grid, 2: grid[:2]})
    assert two.f1.shape == (3, 2)
    header, rows = two.rows()
    assert header == ["theta2_deg", "theta3_deg", "f1_hz"] and len(rows) == 6
    assert rows[5][:2] == pytest.approx([30.0, 0.0])
    with pytest.raises(ResvibError, match="joint = 5"):
        design.frequency_map(robot, STOP, {4: grid})


# ---------------------------------------------------------------- CLI
def test_cli_modes_move_sweep_and_map(capsys, tmp_path):
    status, out, _ = run(capsys, "modes", "thesis-robot", "--pose", "60,30,50", "--count", "3",
                         "--json")
    data = json.loads(out)
    assert status == 0 and data["inputs"]["pose_deg"] == [60, 30, 50]
    assert len(data["natural_frequencies_hz"]) == 3
    status, out, _ = run(capsys, "move", "thesis-robot", "--from", "0,-30,-30", "--to",
                         "60,30,50", "--profile", "[*,0,2t1h,1.5]", "--residual", "1",
                         "--json")
    data = json.loads(out)
    assert status == 0 and data["inputs"]["from_deg"] == [0, -30, -30]
    assert data["inputs"]["to_deg"] == [60, 30, 50] and data["pose_model"] == "frozen"
    assert data["t_1h"] == pytest.approx(0.5 / data["timing_frequency_hz"])
    assert [d["angle_deg"] for d in data["joints"]] == pytest.approx([60, 60, 80])
    csv = tmp_path / "map.csv"
    status, out, _ = run(capsys, "map", "thesis-robot", "--pose", "60,30,50", "--joint",
                         "2=-30:60:4", "--csv", str(csv), "--json")
    data = json.loads(out)
    assert status == 0 and data["joints"] == [2] and len(data["frequencies_hz"]) == 4
    assert csv.read_text().splitlines()[0] == "theta2_deg,f1_hz"
    status, out, _ = run(capsys, "sweep", "thesis-robot", "--from", "-30,0,0", "--to",
                         "60,30,50", "--profile", "[*,0,T,1.5]", "--vary", "t_dec=0.1:0.3:3",
                         "--residual", "1", "--json")
    assert status == 0 and len(json.loads(out)["rms_acceleration"]) == 3


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("modes", "thesis-robot", "--pose", "60,30"), "--pose = '60,30': expected 3 angles"),
        (("modes", "thesis-chain", "--pose", "1"), "--pose: only for [frame] models"),
        (("move", "thesis-robot", "--angle", "90", "--profile", "[*,0,2t1h,1.5]"),
         "--angle: a [frame] model moves by --from and --to"),
        (("move", "thesis-robot", "--profile", "[*,0,2t1h,1.5]"), "give --to"),
        (("move", "thesis-chain", "--to", "1,2,3", "--profile", "[*,0,2t1h,1.5]"),
         "--to: only for [frame] models"),
        (("move", "thesis-robot", "--to", "60,x,50", "--profile", "[*,0,2t1h,1.5]"),
         "--to = '60,x,50': must be angles in degrees"),
        (("map", "thesis-robot", "--joint", "4=0:10:3"), "joint 4 is not one of 1..3"),
        (("map", "thesis-chain", "--joint", "1=0:10:3"), "map needs a [frame] model"),
        (("map", "thesis-robot", "--joint", "2=0:10"), "--joint = '2=0:10': must look like"),
    ],
)
def test_cli_robot_errors_are_one_line_and_exit_2(capsys, args, message):
    status, out, err = run(capsys, *args)
    assert status == 2 and out == ""
    assert err.startswith("resvib: error:") and message in err and err.count("\n") == 1


def test_negative_angle_lists_are_values_not_options(capsys):
    status, out, _ = run(capsys, "modes", "thesis-robot", "--pose", "-30,-10,5", "--count", "1",
                         "--json")
    assert status == 0 and json.loads(out)["inputs"]["pose_deg"] == [-30, -10, 5]


def test_time_grid_of_the_thesis_step_is_exact():
    # the thesis' 2.5 ms over t_m + t_res = 2.5 s: 1001 samples
    assert time_grid(2.5, 0.0025).size == 1001
    assert math.isclose(time_grid(2.5, 0.0025)[-1], 2.5)


def test_cli_pose_updated_move(capsys):
    status, out, _ = run(capsys, "move", "thesis-robot", "--from", "50,20,40", "--to",
                         "60,30,50", "--profile", "[*,0,t1h,0.4]", "--residual", "0.2",
                         "--pose-model", "updated", "--dt", "0.005", "--json")
    data = json.loads(out)
    assert status == 0 and data["inputs"]["pose_model"] == "updated"
    assert "pose_model" not in data  # each input once
    assert abs(data["relative_difference"]) < 0.05  # a 10 degree move: nearly frozen
    assert data["solution"] == "reduced" and data["updated"]["reduced"]["basis_vectors"] > 0
    status, out, _ = run(capsys, "move", "thesis-robot", "--from", "50,20,40", "--to",
                         "60,30,50", "--profile", "[*,0,t1h,0.4]", "--residual", "0.2",
                         "--pose-model", "updated-full", "--dt", "0.005", "--json")
    full = json.loads(out)
    assert status == 0 and full["solution"] == "full" and "reduced" not in full["updated"]
    assert full["inputs"]["pose_model"] == "updated-full"
    # the reduced solution is the full one to its convergence checks (here ~1e-4)
    assert data["updated"]["rms_acceleration"] == pytest.approx(
        full["updated"]["rms_acceleration"], rel=2e-3)
    status, out, _ = run(capsys, "move", "thesis-robot", "--from", "50,20,40", "--to",
                         "60,30,50", "--profile", "[*,0,t1h,0.4]", "--residual", "0.2",
                         "--pose-model", "updated", "--dt", "0.005")
    assert status == 0 and "reduced: " in out and "basis vectors" in out
    status, _, err = run(capsys, "move", "thesis-chain", "--distance", "0.05", "--profile",
                         "[*,0,2t1h,2]", "--pose-model", "updated")
    assert status == 2 and "--pose-model: only for [frame] models" in err
    status, _, err = run(capsys, "move", "thesis-robot", "--to", "60,30,50", "--profile",
                         "[*,0,2t1h,1.5]", "--pose-model", "updated", "--method", "rk4")
    assert status == 2 and "the pose-updated solution is its own Newmark" in err
