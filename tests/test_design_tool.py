"""The motion-design tool: robustness in closed form, exact zeros, optimal moves, the CLI.

Every check here is physics that can fail: a closed form against an independent model or
a simulation, a zero at the design point, the published check values of the issue, a
design that must not be longer or louder than the thesis rule.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from resvib.cli import main
from resvib.design import (
    Limits,
    ModalResidual,
    check_errors,
    design,
    motion_setup,
    move,
    residual_energy,
    residual_map,
    robustness,
    ruckig_profile,
    rule_residual_ratio,
    shaper,
    shortest_move,
    trapezoid_spectrum,
    verify,
    zero_residual_move,
)
from resvib.errors import ResvibError
from resvib.io import load_system
from resvib.model import LinearModel
from resvib.motion import SCurveProfile, TrapezoidalProfile

D0 = 0.05  # m, the thesis chain's travel
CHAIN_LIMITS = Limits(0.05, 0.1)  # m/s, m/s^2: a drive faster than one period per ramp


@pytest.fixture(scope="module")
def chain():
    return load_system("thesis-chain")


@pytest.fixture(scope="module")
def engine(chain):
    return ModalResidual(motion_setup(chain), D0)


def run(capsys, *args):
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


# ------------------------------------------------------------------ robustness
def test_nominal_point_is_the_closed_form_move(chain):
    curve = robustness(chain, D0, "[*,0,2t1h,2]", [0.0])
    reference = move(chain, D0, "[*,0,2t1h,2]")
    assert curve.rms_displacement[0] == pytest.approx(reference.rms_displacement, rel=1e-12)
    assert curve.rms_acceleration[0] == pytest.approx(reference.rms_acceleration, rel=1e-12)


@pytest.mark.parametrize("error", [-0.25, 0.15])
def test_all_modes_scaled_equals_the_stiffened_model(chain, error):
    """s = 1 + e: M, s C, s^2 K, s^2 B0, s B1 is the machine whose frequencies are s times."""
    s = 1.0 + error
    model = chain.linear_model()
    scaled = LinearModel(model.M, s * model.C, s**2 * model.K, s**2 * model.B0, s * model.B1,
                         model.B2, model.input_names, model.output_matrix, model.output_names)
    times = "[1.0403,0.1,0.8597,2]"
    truth = move(scaled, D0, times)
    curve = robustness(chain, D0, times, [error])
    assert curve.rms_displacement[0] == pytest.approx(truth.rms_displacement, rel=1e-9)
    assert curve.rms_acceleration[0] == pytest.approx(truth.rms_acceleration, rel=1e-9)


def test_one_mode_scaled_equals_the_modal_model_with_that_mode_stiffened():
    link = load_system("thesis-steel-link")
    setup = motion_setup(link, modes=4)
    model = setup.model  # modal: M = I, K and C diagonal
    s, j = 1.08, 1
    k, c = np.array(model.K, float), np.array(model.C, float)
    b0, b1 = np.array(model.B0, float), np.array(model.B1, float)
    k[j, j] *= s**2
    c[j, j] *= s
    b0[j] *= s**2
    b1[j] *= s
    changed = LinearModel(model.M, c, k, b0, b1, model.B2, model.input_names,
                          model.output_matrix, model.output_names)
    angle = math.radians(90)
    profile = TrapezoidalProfile(angle, 0.3, 0.2, 0.3)
    truth = move(changed, angle, "[0.3,0.2,0.3,0.8]", input="theta", output="sensor")
    curve = robustness(link, angle, profile, [s - 1.0], mode=j + 1, modes=4)
    assert curve.rms_displacement[0] == pytest.approx(truth.rms_displacement, rel=1e-8)


def test_residual_vibration_of_a_shaped_move_is_the_product(engine, chain):
    """V of a shaped trapezoid = V of the shaper times V of the trapezoid, mode by mode."""
    f1, z1 = engine.frequency_hz(1), engine.damping_ratio(1)
    zvd = shaper("zvd", f1, z1)
    base = TrapezoidalProfile(D0, 0.5, 0.5, 0.5)
    errors = np.linspace(-0.3, 0.3, 13)
    plain = robustness(chain, D0, base, errors, mode=1).residual_vibration[:, 0]
    shaped = robustness(chain, D0, zvd.shape(base), errors, mode=1).residual_vibration[:, 0]
    np.testing.assert_allclose(shaped, plain * zvd.residual(f1 * (1 + errors), z1),
                               rtol=1e-9, atol=1e-13)
    assert shaped[6] < 1e-12  # the design point


def test_residual_vibration_is_the_spectrum_of_the_profile(engine):
    profile = TrapezoidalProfile(D0, 0.7, 0.2, 0.9)
    _, signal = engine.signal(profile)
    values = engine.curve(signal, [0.0])["residual_vibration"][0]
    for mode in (1, 2):
        lam = engine.eigenvalues[engine.first_index(mode)]
        assert values[mode - 1] == pytest.approx(abs(trapezoid_spectrum(lam, 0.7, 0.2, 0.9)),
                                                 rel=1e-9)


def test_insensitivity_band_of_a_zv_move_contains_the_zv_band(chain, engine):
    f1, z1 = engine.frequency_hz(1), engine.damping_ratio(1)
    base = TrapezoidalProfile(D0, 0.5, 0.5, 0.5)
    zv = shaper("zv", f1, z1).shape(base)
    low, high = robustness(chain, D0, zv, [0.0]).band
    plain = shaper("zv", f1, z1).insensitivity(0.05)
    assert high - low >= plain  # the trapezoid filters too: at least the shaper's width
    assert low < 0 < high


@pytest.mark.parametrize("bad", [-1.0, -1.5, float("nan")])
def test_frequency_errors_at_or_below_minus_100_percent_are_refused(bad):
    with pytest.raises(ResvibError, match="error"):
        check_errors([0.0, bad])


# ------------------------------------------------------------------ exact zeros, item 3
def test_rule_leaves_a_quarter_undamped_at_2_25_periods():
    assert rule_residual_ratio(0.0, 2.25) == pytest.approx(0.25, abs=0.005)


def test_rule_leaves_1_6_to_12_percent_at_5_percent_damping():
    values = rule_residual_ratio(0.05, [2.0, 2.25])
    assert values[0] == pytest.approx(0.016, abs=0.001)
    assert values[1] == pytest.approx(0.12, abs=0.005)
    ratios = rule_residual_ratio(0.05, np.linspace(2.0, 2.25, 11))
    assert np.all(np.diff(ratios) > 0)  # from 1.6 % rising to 12 % over the range


@pytest.mark.parametrize(("zeta", "t_move", "family"), [
    (0.0, 2.25, TrapezoidalProfile), (0.05, 2.25, TrapezoidalProfile),
    (0.05, 3.1, SCurveProfile)])
def test_zero_residual_move_is_exactly_zero(zeta, t_move, family):
    profile = zero_residual_move(1.0, zeta, 1.0, t_move)
    assert isinstance(profile, family)
    assert profile.t_move == pytest.approx(t_move, rel=1e-12)
    # an independent check: a base-excited oscillator in closed form, against the rule
    omega = 2 * math.pi
    oscillator = LinearModel([[1.0]], [[2 * zeta * omega]], [[omega**2]],
                             B0=[[omega**2]], B1=[[2 * zeta * omega]], input_names=["z"],
                             output_matrix=[[1.0]], output_names=["x"])
    rule = f"[*,0,{1 / math.sqrt(1 - zeta**2)!r},{t_move!r}]"
    exact = robustness(oscillator, 1.0, profile, [0.0]).rms_displacement[0]
    assert exact < 1e-9 * move(oscillator, 1.0, rule).rms_displacement


@pytest.mark.parametrize(("zeta", "t_move"), [(0.05, 0.3), (0.1, 2.25)])
def test_no_zero_residual_move_is_reported(zeta, t_move):
    with pytest.raises(ResvibError, match="exactly at rest"):
        zero_residual_move(1.0, zeta, 1.0, t_move)


def test_residual_map_marks_the_zeros(engine):
    zero = zero_residual_move(engine.frequency_hz(1), engine.damping_ratio(1), D0, 2.25)
    grid = residual_map(engine, 2.25, np.linspace(0.3, 1.5, 13), np.linspace(0.3, 1.5, 13))
    assert np.isnan(grid.rms_displacement[-1, -1])  # t_acc + t_dec > t_m
    assert np.nanmin(grid.rms_displacement) > 0
    assert grid.to_dict()["rms_displacement"][-1][-1] is None
    lam = engine.eigenvalues[engine.first_index(1)]
    assert abs(trapezoid_spectrum(lam, zero.t_acc, zero.t_con, zero.t_dec)) < 1e-10


# ------------------------------------------------------------------ the NLP, item 4
def test_energy_form_matches_the_modal_solver(engine):
    for x, family, factor in (([1.04, 0.0, 0.96], "trapezoid", 1.0),
                              ([0.6, 0.4, 0.6, 0.1, 0.1], "scurve", 0.8)):
        profile = (TrapezoidalProfile(D0, *x) if family == "trapezoid"
                   else SCurveProfile(D0, *x))
        _, signal = engine.signal(profile)
        rms = engine.curve(signal, [factor - 1.0])["rms_displacement"][0]
        energy = residual_energy(engine, x, family, range(1, 5), factor)
        assert math.sqrt(energy / engine.t_res) == pytest.approx(rms, rel=1e-9)


def test_shortest_moves_respect_the_limits_and_their_conditions(engine):
    rigid = shortest_move(engine, CHAIN_LIMITS)
    assert rigid.t_move == pytest.approx(1.5)  # bang-coast-bang: 0.5 + 0.5 + 0.5 s
    zero = shortest_move(engine, CHAIN_LIMITS, zero_modes=[1])
    bound = shortest_move(engine, CHAIN_LIMITS, residual_modes=[1, 2], max_residual=2e-4,
                          robust=0.1)
    # a looser bound than ``bound`` (1e-3, not a tighter 1e-4) shows the same ordering at a
    # fifth of the search's cost (measured 0.9 s against 5.3 s of CPU): quieter costs time
    # from both sides of 2e-4, and the limits hold for one more optimum
    looser = shortest_move(engine, CHAIN_LIMITS, residual_modes=[1, 2], max_residual=1e-3,
                           robust=0.1)
    for profile in (rigid, zero, bound, looser):
        assert abs(profile.v_max) <= CHAIN_LIMITS.v_max * (1 + 1e-12)
        assert max(profile.max_acceleration, profile.max_deceleration) <= \
            CHAIN_LIMITS.a_max * (1 + 1e-12)
    _, signal = engine.signal(zero)
    assert engine.curve(signal, [0.0], modes=[1])["rms_displacement"][0] < 1e-8 * 1e-3
    _, signal = engine.signal(bound)
    band = engine.curve(signal, np.linspace(-0.1, 0.1, 41), modes=[1, 2])["rms_displacement"]
    assert band.max() <= 2e-4 * (1 + 1e-6)
    assert rigid.t_move < looser.t_move <= bound.t_move  # quieter costs time


def test_jerk_limited_design_agrees_with_ruckig():
    pytest.importorskip("ruckig")
    chain = load_system("thesis-chain")
    engine = ModalResidual(motion_setup(chain), D0)
    for limits in (Limits(0.05, 0.1, 0.5), CHAIN_LIMITS):
        ours = shortest_move(engine, limits)
        theirs = ruckig_profile(D0, limits)
        assert ours.t_move == pytest.approx(theirs.t_move, rel=1e-6)


def test_no_feasible_design_is_reported(engine):
    with pytest.raises(ResvibError, match="no feasible design"):
        shortest_move(engine, CHAIN_LIMITS, residual_modes=[1], max_residual=1e-12,
                      robust=0.1, starts=2)


# ------------------------------------------------------------------ the table
@pytest.fixture(scope="module")
def chain_table(chain):
    return design(chain, D0, CHAIN_LIMITS, check=True)


def test_optimal_is_as_short_as_the_rule_and_quieter_within_10_percent(chain_table):
    rule, optimal = chain_table.row("rule"), chain_table.row("optimal")
    assert optimal.profile.t_move <= rule.profile.t_move * (1 + 1e-9)
    assert optimal.rms_worst < 0.5 * rule.rms_worst
    assert chain_table.band == 0.1


def test_every_designed_move_is_verified_by_simulation(chain_table):
    for row in chain_table.rows:
        v = row.verification
        assert abs(v["exact_difference"]) < 2e-3, row.method
        assert abs(v["newmark_difference"]) < 5e-3, row.method


def test_shaped_and_zero_rows_cancel_mode_1(chain_table):
    for name in ("zero", "zv", "zvd"):
        assert chain_table.row(name).residual_vibration < 1e-9
    # EI: a hump of height V = 5 % at f1 times the rigid trapezoid's own residual
    assert chain_table.row("ei").residual_vibration == pytest.approx(
        0.05 * chain_table.row("rigid").residual_vibration, rel=1e-6)
    rigid = chain_table.row("rigid").profile.t_move
    for name, periods in (("zv", 0.5), ("zvd", 1.0)):
        added = chain_table.row(name).added_time
        assert added == pytest.approx(periods / chain_table.inputs["frequencies_hz"][0]
                                      / math.sqrt(1 - chain_table.inputs["damping_ratios"][0]
                                                  ** 2), rel=1e-9)
        assert chain_table.row(name).profile.t_move == pytest.approx(rigid + added)


def test_robot_design_at_its_stop_pose():
    robot = load_system("thesis-robot").posed(np.radians([60, 30, 50]))
    table = design(robot, np.radians([60, 60, 80]), Limits(6.0, 20.0),
                   methods=["rigid", "rule", "optimal"])
    rule, optimal = table.row("rule"), table.row("optimal")
    assert optimal.profile.t_move <= rule.profile.t_move * (1 + 1e-9)
    assert optimal.rms_worst < 0.5 * rule.rms_worst
    # the rigid move is a triangle on the 80-degree joint, the one the limits bind
    assert table.to_dict()["results"][0]["v_max"] == pytest.approx(math.sqrt(20 * math.radians(80)))
    check = verify(motion_setup(robot), np.radians([60, 60, 80]), optimal.profile, dt=2e-4)
    assert abs(check["exact_difference"]) < 2e-3


# ------------------------------------------------------------------ the commands
def test_design_json_schema(capsys):
    status, out, _ = run(capsys, "design", "thesis-chain", "--distance", "0.05", "--vmax",
                         "0.05", "--amax", "0.1", "--method", "rigid,zv", "--json")
    assert status == 0
    data = json.loads(out)
    assert [row["method"] for row in data["results"]] == ["rigid", "zv"]
    for key in ("t_acc", "t_con", "t_dec", "t_move", "v_max", "a_max", "jerk",
                "impulse_times", "impulse_amplitudes", "rms_displacement", "rms_worst",
                "insensitivity", "added_time"):
        assert key in data["results"][0]
    assert data["inputs"]["model"] == "thesis-chain" and data["inputs"]["distance"] == 0.05
    echoed = {"model", "distance", "v_max", "a_max", "method", "tolerance", "t_res"}
    assert echoed <= set(data["inputs"]) and not echoed & set(data)  # each input once
    assert data["results"][1]["impulse_amplitudes"] == pytest.approx(
        shaper("zv", data["frequencies_hz"][0], data["damping_ratios"][0]).amplitudes)


def test_shaper_command(capsys):
    status, out, _ = run(capsys, "shaper", "zvd", "--frequency", "2", "--json")
    data = json.loads(out)
    assert status == 0 and data["times"] == [0.0, 0.25, 0.5]
    assert data["amplitudes"] == pytest.approx([0.25, 0.5, 0.25])


def test_robustness_command_takes_negative_ranges(capsys, tmp_path):
    status, out, _ = run(capsys, "robustness", "thesis-chain", "--distance", "0.05",
                         "--profile", "[*,0,2t1h,2]", "--errors", "-0.3:0.3:61", "--json",
                         "--plot", str(tmp_path / "r.png"))
    data = json.loads(out)
    assert status == 0 and len(data["errors"]) == 61 and data["errors"][0] == -0.3
    assert (tmp_path / "r.png").stat().st_size > 0


@pytest.mark.parametrize(("args", "message"), [
    (["shaper", "zv", "--frequency", "2", "--damping", "1.0"], "--damping = 1.0"),
    (["shaper", "ei", "--frequency", "2", "--tolerance", "1.5"], "--tolerance = 1.5"),
    (["design", "thesis-chain", "--distance", "0.05", "--vmax", "0", "--amax", "0.1"],
     "--vmax = 0.0"),
    (["design", "thesis-chain", "--distance", "0.05", "--vmax", "0.05", "--amax", "0.1",
      "--target-modes", "1,7"], "--target-modes = 7"),
    (["design", "thesis-chain", "--distance", "0.05", "--vmax", "-1", "--amax", "0.1"],
     "--vmax = -1.0"),
    (["design", "thesis-chain", "--distance", "0.05", "--vmax", "0.05", "--amax", "0.1",
      "--method", "optimal", "--max-time", "1.2"], "no feasible design"),
    (["design", "thesis-chain", "--distance", "0.05", "--vmax", "0.05", "--amax", "0.1",
      "--method", "optimal", "--max-residual", "1e-300"], "too small"),
    (["robustness", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,2t1h,2]",
      "--errors", "-1:0.3:5"], "frequency error = -1"),
    (["robustness", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,2t1h,2]",
      "--mode", "9"], "--mode = 9"),
    (["design", "thesis-robot", "--angle", "30", "--vmax", "1", "--amax", "1"], "--from"),
])
def test_design_errors_are_one_line(capsys, args, message):
    status, out, err = run(capsys, *args)
    assert status == 2 and out == ""
    assert err.startswith("resvib: error:") and message in err and err.count("\n") == 1


def test_two_modes_at_rest_need_an_s_curve(engine):
    """Four real conditions: a trapezoid (three times) cannot, an S-curve (five) can."""
    profile = shortest_move(engine, CHAIN_LIMITS, zero_modes=[1, 2])
    assert isinstance(profile, SCurveProfile)
    _, signal = engine.signal(profile)
    rigid = engine.curve(engine.signal(shortest_move(engine, CHAIN_LIMITS))[1], [0.0],
                         modes=[1, 2])["rms_displacement"][0]
    assert engine.curve(signal, [0.0], modes=[1, 2])["rms_displacement"][0] < 1e-8 * rigid


def test_a_method_without_a_design_is_listed_not_fatal(chain):
    table = design(chain, D0, CHAIN_LIMITS, methods=["rigid", "optimal"], max_time=1.2)
    assert [row.method for row in table.rows] == ["rigid"]
    assert "no feasible design" in table.inputs["unavailable"]["optimal"]
    assert "not available" in str(table)


def test_s_curve_profile():
    t = np.linspace(-0.5, 3.0, 3501)
    plain = SCurveProfile(0.05, 0.7, 0.3, 0.9)
    np.testing.assert_allclose(plain.position(t), TrapezoidalProfile(0.05, 0.7, 0.3, 0.9)
                               .position(t), atol=1e-15)
    smooth = SCurveProfile(0.05, 0.7, 0.3, 0.9, 0.2, 0.3)
    acceleration = smooth.acceleration(t)
    assert smooth.position(3.0) == pytest.approx(0.05, abs=1e-15)
    assert np.max(np.abs(np.diff(acceleration))) < 2 * smooth.jerk * (t[1] - t[0])  # no jump
    assert np.max(acceleration) == pytest.approx(smooth.max_acceleration, rel=1e-6)
    assert np.max(smooth.velocity(t)) == pytest.approx(smooth.v_max, rel=1e-9)
    with pytest.raises(ResvibError, match="t_jerk_acc"):
        SCurveProfile(0.05, 0.7, 0.3, 0.9, 0.4, 0.1)


def test_design_json_starts_with_the_command_inputs(capsys):
    status, out, _ = run(capsys, "design", "thesis-robot", "--from", "0,-30,-30", "--to",
                         "60,30,50", "--vmax", "6", "--amax", "20", "--method", "rigid",
                         "--json")
    data = json.loads(out)
    assert status == 0 and list(data)[:2] == ["inputs", "results"]
    assert data["inputs"]["command"] == "design" and data["inputs"]["v_max"] == 6.0
    assert data["inputs"]["to_deg"] == [60.0, 30.0, 50.0]
    assert data["driven_inputs"] == ["theta1", "theta2", "theta3"]
    assert data["angle_deg"] == pytest.approx([60.0, 60.0, 80.0])
