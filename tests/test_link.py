"""The rotating flexible link (thesis 2.6 and chapter 3) and its P control after the move."""

import dataclasses
import math
import tomllib
from importlib import resources

import numpy as np
import pytest

from resvib.calibrate import calibrate, calibrate_parameter
from resvib.control.after_move import (
    PControl,
    closed_loop,
    controlled_history,
    controlled_moves,
    gain_sweep,
    thesis_scheme,
)
from resvib.design import move, moves, sweep
from resvib.errors import ResvibError
from resvib.io import laminate_from_document, laminate_from_table, link_from_table
from resvib.metrics import residual_metrics, window_rms
from resvib.motion import trapezoidal, trapezoidal_batch
from resvib.solvers import simulate
from resvib.solvers.modal import ModalSolver, window_energy
from resvib.systems.beam import Beam, eigenvalue_parameters
from resvib.systems.laminate import Laminate, Ply
from resvib.systems.link import BUILTIN_LINKS, Link, Payload

STEEL = dict(length=0.5, width=0.02, thickness=0.0032, density=7800, youngs_modulus=200e9)
RIGHT = math.pi / 2  # a 90 degree move, rad
GLASS = Ply(E1=23.8e9, E2=22.9e9, nu12=0.16, G12=3.4e9, thickness=0.25e-3, density=1780)


def steel_link(elements: int = 40, **changes) -> Link:
    options = dict(STEEL, elements=elements, joint_stiffness=16000.0,
                   payloads=(Payload(0.485, 0.62),), sensor_position=0.43, sensor_mass=0.054,
                   rayleigh=(0.0, 3.8e-4))
    options.update(changes)
    return Link(**options)


def builtin(name: str) -> Link:
    file = BUILTIN_LINKS[name]
    text = (resources.files("resvib") / "models" / file).read_text(encoding="utf-8")
    return link_from_table(tomllib.loads(text)["link"], file)


# ------------------------------------------------------------------- the model
def test_stiff_joint_without_payload_matches_the_clamped_beam():
    beam_length, width, thickness = 0.5, 0.02, 0.0032
    link = Link(beam_length, width, thickness, 7800, 200e9, elements=60,
                joint_stiffness=math.inf)
    beta = eigenvalue_parameters("clamped", "free", 3)
    analytic = beta**2 / beam_length**2 * math.sqrt(
        200e9 * width * thickness**3 / 12 / (7800 * width * thickness)) / (2 * math.pi)
    np.testing.assert_allclose(link.natural_frequencies(3), analytic, rtol=2e-5)
    # a finite but very stiff motor joint converges to the clamped root
    stiff = dataclasses.replace(link, joint_stiffness=1e12)
    np.testing.assert_allclose(stiff.natural_frequencies(3), analytic, rtol=2e-5)
    # the flexible joint lowers every frequency
    assert np.all(dataclasses.replace(link, joint_stiffness=100.0).natural_frequencies(3)
                  < analytic)


def test_thesis_steel_link_frequencies_and_dof_count():
    link = builtin("thesis-steel-link")
    assert link.linear_model().n_dof == 301  # 100 elements: 3 ne + 1
    f = link.natural_frequencies(2)
    assert f[0] == pytest.approx(3.1666, abs=1e-4)  # Table 2.11: 3.166
    assert f[1] == pytest.approx(48.26, abs=0.01)   # Table 2.11: 48.250


def test_input_matrix_is_the_rigid_rotation_inertia():
    link = steel_link(elements=20)
    model = link.linear_model()
    r = link.rigid_rotation()
    # B2 = -M r; r^T M r is the rigid inertia about O (consistent mass: exact)
    np.testing.assert_allclose(model.B2[:, 0], -model.M @ r)
    assert r @ model.M @ r == pytest.approx(link.rigid_inertia(), rel=1e-12)
    # a rigid rotation strains only the motor spring: K r = K_m e_root
    expected = np.zeros(model.n_dof)
    expected[model.coordinate_names.index("n1_rz")] = 16000.0
    np.testing.assert_allclose(model.K @ r, expected, atol=1e-6 * 16000)
    assert not np.any(model.B1)
    assert link.mean_radius == pytest.approx(np.mean(link.node_positions()))


def test_rigid_body_part_reaches_the_commanded_angle():
    link = steel_link(elements=20, rayleigh=(0.0, 2e-2))
    result = move(link, RIGHT, "[*,0,0.2,1]")
    assert result.profile.position(result.profile.t_move) == pytest.approx(math.pi / 2)
    model = link.linear_model()
    response = simulate(model, link.inputs(result.profile), 6.0, 2e-3, method="newmark")
    tip = response.output("tip_y")
    root = response.output("root_rz")
    # absolute tip angle theta + root deflection + slope: the elastic part dies out, the
    # link comes to rest at the commanded angle (no gravity: no static deflection)
    peak = np.max(np.abs(tip))
    assert peak > 1e-3
    assert abs(tip[-1]) < 1e-3 * peak and abs(root[-1]) < 1e-3 * np.max(np.abs(root))
    assert response.inputs[-1, 0] == pytest.approx(math.pi / 2)


def test_sensor_signal_vanishes_for_a_rigid_link():
    flexible = steel_link(elements=20)
    values = []
    for factor in (1.0, 1e2, 1e4):
        link = dataclasses.replace(flexible, youngs_modulus=200e9 * factor,
                                   joint_stiffness=16000.0 * factor)
        values.append(move(link, RIGHT, "[*,0,0.1,1]"))
    acc = [v.rms_acceleration for v in values]
    disp = [v.rms_displacement for v in values]
    assert acc[0] > acc[1] > acc[2] and acc[2] < 0.02 * acc[0]
    assert disp[2] < 2e-4 * disp[0]  # quasi-static deflection ~ 1/stiffness
    # during the move the absolute signal of a stiff link is the rigid x_s theta''
    stiff = dataclasses.replace(flexible, youngs_modulus=200e13, joint_stiffness=1.6e9)
    result = move(stiff, RIGHT, "[*,0,0.5,2]", history=True)
    response, signal = result.response, result.output_acceleration()
    mid = (response.time > 0.5) & (response.time < 1.4)
    rigid = 0.43 * result.profile.acceleration(response.time[mid])
    np.testing.assert_allclose(signal[mid], rigid, atol=0.01 * np.max(np.abs(rigid)))
    np.testing.assert_allclose(stiff.sensor_acceleration(response, result.profile), signal)


def test_closed_form_rms_agrees_with_time_stepping_of_the_full_model():
    link = steel_link(elements=30)
    result = move(link, RIGHT, "[0.1,*,0.1,1]")
    response = simulate(link.linear_model(), link.inputs(result.profile), 5.0, 5e-4,
                        method="newmark")
    metrics = residual_metrics(response, 1.0, 4.0, "sensor")
    assert metrics.rms_acceleration == pytest.approx(result.rms_acceleration, rel=2e-3)
    assert metrics.rms_displacement == pytest.approx(result.rms_displacement, rel=2e-3)
    # and the modal model converges with few modes
    few = move(link, RIGHT, "[0.1,*,0.1,1]", modes=3)
    assert few.rms_acceleration == pytest.approx(result.rms_acceleration, rel=1e-4)


def test_window_energy_matches_quadrature():
    a = np.array([[0.0, 1.0], [-40.0, -0.3]])
    x0 = np.array([[0.01, 0.2], [-0.3, 0.0]])
    rows = np.array([[1.0, 0.0], [0.0, 1.0]])
    t = np.linspace(0.0, 2.0, 20001)
    lam, vec = np.linalg.eig(a)
    states = np.real(np.einsum("ij,tj,jb->tbi", vec, np.exp(np.outer(t, lam)),
                               np.linalg.solve(vec, x0.T)))
    expected = np.trapezoid(states**2, t, axis=0).T  # (rows, batch)
    np.testing.assert_allclose(window_energy(a, x0, rows, 2.0), expected, rtol=1e-6)


def test_timing_frequency_is_an_explicit_input():
    link = Link(0.4, 0.02, 0.002, 1780, 22.75e9, elements=20, joint_stiffness=16000,
                sensor_position=0.32, sensor_mass=0.054, rayleigh=(0, 4e-4))
    own = move(link, RIGHT, "[*,2t1h,t1h,2]")
    timed = move(link, RIGHT, "[*,2t1h,t1h,2]", timing_frequency=3.2386)
    assert timed.omega_max == pytest.approx(1.3607, abs=5e-5)  # Table 3.4
    assert own.timing_frequency == pytest.approx(link.timing_frequency())
    assert own.omega_max != pytest.approx(timed.omega_max, abs=1e-5)
    data = timed.to_dict()
    assert "v_max" not in data and data["timing_frequency_hz"] == 3.2386
    assert data["omega_max"] == pytest.approx(timed.omega_max)
    with pytest.raises(ResvibError, match="timing_frequency"):
        move(link, RIGHT, "[*,0,t1h,2]", timing_frequency=-1.0)


def test_sweep_and_batch_agree_with_single_moves():
    link = steel_link(elements=20)
    values = np.array([0.1, 0.2, 0.3])
    spectrum = sweep(link, RIGHT, "[*,0,T,1]", "t_dec", values)
    single = [move(link, RIGHT, f"[*,0,{v},1]").rms_acceleration for v in values]
    np.testing.assert_allclose(spectrum.rms_acceleration, single, rtol=1e-10)
    batch = trapezoidal_batch(math.pi / 2, 1 - values, 0.0, values)
    model = link.motion_setup().model
    solver = ModalSolver(model, "theta")
    row = model.output_matrix[model.output_index("sensor")]
    np.testing.assert_allclose(solver.residual_rms(batch, 4.0, row)[1], single, rtol=1e-10)


def test_gravity_option_gives_the_cantilever_static_deflection():
    link = Link(0.5, 0.02, 0.0032, 7800, 200e9, elements=20, joint_stiffness=math.inf,
                axial=False, gravity=True)
    model = link.linear_model()
    q = np.linalg.solve(model.K, model.B0[:, model.input_index("gravity_transverse")] * -9.81)
    w = 7800 * 0.02 * 0.0032 * 9.81
    ei = 200e9 * 0.02 * 0.0032**3 / 12
    tip = model.output_matrix[model.output_index("tip_y")] @ q
    assert tip == pytest.approx(-w * 0.5**4 / (8 * ei), rel=1e-12)  # FE: exact at nodes
    assert "gravity_transverse" not in steel_link().input_names


def test_centrifugal_effect_is_small_and_quadratic():
    link = steel_link(elements=20)
    shift = link.centrifugal_frequency_shift(math.pi)
    assert 0 < shift < 0.01
    assert link.centrifugal_frequency_shift(math.pi / 2) == pytest.approx(shift / 4, rel=0.01)


# ------------------------------------------------------------ laminates, files
def test_unidirectional_laminate_link_has_the_ply_modulus():
    uni = Ply(140e9, 10e9, 0.3, 5e9, 0.25e-3, density=1600)
    link = Link.from_laminate(Laminate.from_angles([0] * 8, uni), 0.02, 0.4, elements=10)
    assert link.youngs_modulus == pytest.approx(140e9, rel=1e-12)
    assert link.thickness == pytest.approx(2e-3) and link.density == pytest.approx(1600)
    assert link.stiffness_model == "narrow"


def test_laminate_tables():
    ply = {"E1": 23.8e9, "E2": 22.9e9, "nu12": 0.16, "G12": 3.4e9, "thickness": 0.25e-3,
           "density": 1780}
    a = laminate_from_table({"angles": [45, -45, -45, 45], "ply": ply})
    b = laminate_from_table({"plies": [dict(ply, angle=x) for x in (45, -45, -45, 45)]})
    assert a == b and a.thickness == pytest.approx(1e-3)
    summary = a.to_dict()
    assert summary["effective_modulus"]["narrow"] < summary["effective_modulus"]["plate"]
    np.testing.assert_allclose(summary["coupling_stiffness"], 0.0, atol=1e-6)
    with pytest.raises(ResvibError, match="unknown key 'E3'"):
        laminate_from_table({"angles": [0], "ply": dict(ply, E3=1.0)}, "plies.toml")
    with pytest.raises(ResvibError, match="either"):
        laminate_from_table({"angles": [0]}, "plies.toml")


def test_builtin_model_files():
    for name in BUILTIN_LINKS:
        link = builtin(name)
        assert link.linear_model().output_names[-1] == "sensor"
    steel = builtin("thesis-steel-link")
    assert steel.sensor_position == pytest.approx(0.43) and steel.payloads[0].mass == 0.62
    for name, f1 in (("composite-0-90", 3.2386), ("composite-45-45", 2.5608)):
        link = builtin(name)
        assert link.stiffness_model == "calibrated"
        assert link.natural_frequencies(1)[0] == pytest.approx(f1, rel=1e-8)


def test_link_table_errors_name_the_key():
    table = {"length": 0.5, "width": 0.02, "thickness": 0.003, "density": 7800,
             "youngs_modulus": 2e11, "elements": 10}
    assert link_from_table(table, "x.toml").joint_stiffness == math.inf
    with pytest.raises(ResvibError, match="x.toml: unknown key 'lenght'"):
        link_from_table(dict(table, lenght=1.0), "x.toml")
    with pytest.raises(ResvibError, match="exactly one of youngs_modulus"):
        link_from_table({k: v for k, v in table.items() if k != "youngs_modulus"}, "x.toml")
    with pytest.raises(ResvibError, match=r"x.toml: \[link.sensor\] position = 0.7"):
        link_from_table(dict(table, sensor={"position": 0.7}), "x.toml")
    with pytest.raises(ResvibError, match="payloads #1"):
        link_from_table(dict(table, payloads=[{"position": 0.4, "mas": 1.0}]), "x.toml")


def test_calibrate_any_scalar_parameter():
    link = steel_link(elements=20)
    calibrated, record = calibrate_parameter(link, "youngs_modulus", 3.0)
    assert calibrated.natural_frequencies(1)[0] == pytest.approx(3.0, rel=1e-8)
    assert calibrated.stiffness_model == "calibrated" and record.target_hz == 3.0
    stiff, _ = calibrate_parameter(link, "joint_stiffness", 3.1)
    assert stiff.natural_frequencies(1)[0] == pytest.approx(3.1, rel=1e-8)
    beam = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, elements=6)
    tuned, _ = calibrate_parameter(beam, "youngs_modulus", 2.6)
    assert tuned.bending_frequencies(1)[0] == pytest.approx(2.6, rel=1e-8)
    with pytest.raises(ResvibError, match="not a parameter"):
        calibrate_parameter(link, "colour", 3.0)
    # the same as design.calibrate by hand
    direct = calibrate(lambda e: dataclasses.replace(link, youngs_modulus=e).bending_only()
                       .linear_model(), 2e11, 3.0)
    assert direct.value == pytest.approx(calibrated.youngs_modulus, rel=1e-8)


# ------------------------------------------------------------------- control
@pytest.fixture(scope="module")
def thesis_link():
    return builtin("thesis-steel-link")


def test_zero_gain_leaves_the_vibration_alone(thesis_link):
    runs = controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"],
                            [PControl(0.0), PControl(0.0, "acceleration", "relative")])[0]
    for run in runs:
        assert run.rms_on == pytest.approx(run.rms_off, rel=1e-9)
        assert run.reduction == pytest.approx(0.0, abs=1e-6)


def test_fast_velocity_loop_converges_to_the_ideal_velocity_servo(thesis_link):
    ideal = controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"], [PControl(30.0)])[0][0]
    loops = [controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"],
                              [PControl(30.0, "velocity_loop", bandwidth_hz=f)])[0][0]
             for f in (1e4, 1e6)]
    errors = [abs(loop.rms_on - ideal.rms_on) for loop in loops]
    assert errors[1] < 0.05 * errors[0] and errors[1] < 1e-3 * ideal.rms_on
    assert loops[1].angle_change == pytest.approx(ideal.angle_change, rel=1e-3)


def test_slow_velocity_loop_is_an_acceleration_command(thesis_link):
    k = 0.156
    accel = controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"],
                             [PControl(30.0, "acceleration", "relative", "positive",
                                       acceleration_gain=k)])[0][0]
    slow = controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"],
                            [PControl(30.0, "velocity_loop", "relative", "positive",
                                      bandwidth_hz=k / (2 * math.pi) / 1e3)])[0][0]
    slow_scaled = controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"],
                                   [PControl(30.0e3, "velocity_loop", "relative", "positive",
                                             bandwidth_hz=k / (2 * math.pi) / 1e3)])[0][0]
    assert slow.reduction < 1.0  # a very slow loop barely acts ...
    assert slow_scaled.rms_on == pytest.approx(accel.rms_on, rel=1e-3)  # ... k = 2 pi f_v
    assert accel.stable and math.isinf(accel.angle_change) and accel.final_speed != 0


def test_literal_velocity_feedback_is_unstable_beyond_one_over_mean_radius(thesis_link):
    limit = 1.0 / thesis_link.mean_radius
    below = closed_loop(thesis_link, PControl(0.9 * limit, "velocity", "relative")).stability
    above = closed_loop(thesis_link, PControl(1.1 * limit, "velocity", "relative")).stability
    assert below.stable and not above.stable
    # absolute sensing with the thesis' sign stays stable for the published gains
    for kp in (10, 30, 45, 90):
        assert closed_loop(thesis_link, PControl(kp)).stability.stable
    run = controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"],
                           [PControl(10.0, "velocity", "relative")])[0][0]
    assert not run.stable and math.isinf(run.rms_on)


def test_thesis_scheme_reproduces_the_continuous_loop_at_a_small_step(thesis_link):
    result = move(thesis_link, RIGHT, "[0.1,*,0.1,1]")
    control = PControl(30.0, "acceleration", "relative", "positive", acceleration_gain=0.156)
    continuous = controlled_moves(thesis_link, RIGHT, ["[0.1,*,0.1,1]"], [control])[0][0]
    scheme = thesis_scheme(thesis_link, control, result, dt=5e-4, gamma=0.0)
    assert scheme.rms == pytest.approx(continuous.rms_on, rel=0.01)
    assert scheme.spectral_radius == pytest.approx(1.0, abs=1e-9)  # neutral motor speed
    literal = thesis_scheme(thesis_link, PControl(10.0, "velocity", "relative"), result)
    assert literal.spectral_radius > 1 and math.isinf(literal.rms)
    with pytest.raises(ResvibError, match="thesis scheme"):
        thesis_scheme(thesis_link, PControl(10.0), result)


def test_closed_loop_response_integrates_to_the_window_rms(thesis_link):
    loop = closed_loop(thesis_link, PControl(30.0))
    result = move(thesis_link, RIGHT, "[*,0,0.1,1]", history=True)
    response = result.response
    state = np.concatenate([response.q[1000], response.qd[1000]])  # t = t_m = 1 s
    times = np.linspace(0.0, 4.0, 100001)
    signal = loop.free_response(state, times).output("sensor")
    run = gain_sweep(thesis_link, RIGHT, "[*,0,0.1,1]", [30.0])[0]
    assert window_rms(times, signal, 0.0, 4.0) == pytest.approx(run.rms_on, rel=2e-3)


def test_bad_controls_are_rejected():
    with pytest.raises(ResvibError, match="actuator"):
        PControl(1.0, actuator="torque")
    with pytest.raises(ResvibError, match="sensing"):
        PControl(1.0, sensing="tip")
    with pytest.raises(ResvibError, match="gain"):
        PControl(-1.0)


def test_batched_moves_match_trapezoidal_profiles():
    link = steel_link(elements=20)
    results = moves(link, math.pi / 4, ["[*,0,0.1,1]", "[0.1,*,0.1,1]"])
    assert results[1].profile.t_con == pytest.approx(0.8)
    assert results[0].profile.distance == pytest.approx(math.pi / 4)
    reference = trapezoidal(math.pi / 4, None, 0.0, 0.1, 1.0)
    assert results[0].profile.v_max == pytest.approx(reference.v_max)


def test_controlled_history_is_continuous_without_a_velocity_jump(thesis_link):
    result = move(thesis_link, RIGHT, "[*,0,0.1,1]")
    control = PControl(30.0, "acceleration", "relative", "positive", acceleration_gain=0.156)
    run = controlled_history(thesis_link, result, control, dt=1e-3)
    time, sensor = run.time, run.output("sensor")
    i = int(np.argmin(np.abs(time - result.profile.t_move)))
    assert time[-1] == pytest.approx(5.0)
    # theta'' = 0 on both sides of t_m: the sensor signal is continuous there
    assert abs(sensor[i + 1] - sensor[i]) < 0.05 * np.max(np.abs(sensor))
    assert window_rms(time, sensor, 1.0, 4.0) == pytest.approx(
        controlled_moves(thesis_link, RIGHT, ["[*,0,0.1,1]"], [control])[0][0].rms_on, rel=2e-3)


def test_laminate_of_a_link_file():
    text = (resources.files("resvib") / "models" / "composite_45_45.toml").read_text()
    laminate = laminate_from_document(tomllib.loads(text), "composite_45_45.toml")
    assert [p.angle for p in laminate.plies] == [45, -45, 45, -45, -45, 45, -45, 45]
    with pytest.raises(ResvibError, match="no \\[laminate\\]"):
        laminate_from_document({"chain": {}}, "x.toml")
