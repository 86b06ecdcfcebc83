"""Tests of resvib.control: the sampled loop, the continuous loop, metrics, tuning, LQR."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from resvib import metrics as mt
from resvib.control import (
    PID,
    SampledLoop,
    StateFeedback,
    analytic_step,
    closed_loop_statespace,
    pid_loop,
    step_reference,
    step_response,
)
from resvib.control.lqr import lqr_benchmark
from resvib.control.tuning import tune_pid
from resvib.errors import ResvibError
from resvib.model import LinearModel
from resvib.response import Response
from resvib.systems.chain import Chain
from resvib.thesis import control_results
from resvib.thesis.chain_results import thesis_chain

THESIS_GAINS = (0.5, 3.0, 0.2)
#: the tuned gains are section-2.4-tuning's, computed once per process (tests/conftest.py
#: runs this file beside the reproductions under xdist)
SHARES_REPRODUCTIONS = True


@pytest.fixture(scope="module")
def chain(thesis_chain) -> Chain:
    return thesis_chain


@pytest.fixture(scope="module")
def undamped(undamped_chain) -> Chain:
    return undamped_chain


@pytest.fixture(scope="module")
def force_model() -> LinearModel:
    """A 3-DOF damped model driven by a force on mass 2 (not a chain, no B1)."""
    m = np.diag([1.0, 2.0, 1.5])
    k = np.array([[300.0, -100, 0], [-100, 250, -150], [0, -150, 150]])
    c = 0.01 * k + 0.2 * m
    b0 = np.array([[0.0], [1.0], [0.0]])
    return LinearModel(m, c, k, B0=b0, input_names=("f",),
                       coordinate_names=("y1", "y2", "y3"))


# ------------------------------------------------------------ Newmark with PID
def _loop(system, gains, dt=None, *, derivative="error", feedforward=0.0, **options):
    model = system if isinstance(system, LinearModel) else system.linear_model()
    return SampledLoop(model, PID(*gains, derivative=derivative, feedforward=feedforward), dt,
                       **options)


def _max_error(model, gains, dt, derivative="error", **options):
    analytic = analytic_step(model, PID(*gains, derivative=derivative), t_end=4.0, dt=1e-4,
                             **options)
    loop_options = {k: v for k, v in options.items() if k != "output"}
    response = _loop(model, gains, dt, derivative=derivative, **loop_options).run(4.0)
    y = response.output(options.get("output"))
    return float(np.max(np.abs(y - np.interp(response.time, analytic.time, analytic.output))))


@pytest.mark.parametrize("input_derivatives", [True, False])
def test_newmark_pid_converges_to_analytic(chain, input_derivatives):
    # the one-step control delay and the 4-step pulse make the scheme first order:
    # measured max |x4 error| = 27.7 dt (physical) and 27.8 dt (thesis load) per m of step
    errors = [_max_error(chain, THESIS_GAINS, dt, input_derivatives=input_derivatives)
              for dt in (2e-3, 1e-3, 5e-4)]
    assert errors[-1] < 32 * 5e-4
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 0.9) & (orders < 1.1)), orders


def test_newmark_pid_converges_on_a_general_model(force_model):
    # force actuator on mass 2, sensor and output y3 (non-collocated): measured
    # max |y3 error| = 7.2 dt per unit step, first order
    options = {"sensor": "y3", "output": "y3", "actuator": "f"}
    errors = [_max_error(force_model, (50.0, 50.0, 2.0), dt, **options)
              for dt in (2e-3, 1e-3, 5e-4)]
    assert errors[-1] < 8 * 5e-4
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 0.9) & (orders < 1.1)), orders


def test_derivative_on_measurement_converges(chain):
    errors = [_max_error(chain, THESIS_GAINS, dt, derivative="measurement")
              for dt in (1e-3, 5e-4)]
    assert errors[1] < 0.003 and 1.8 < errors[0] / errors[1] < 2.2


def test_loop_response_is_a_response(chain):
    response = _loop(chain, THESIS_GAINS, 1e-3).run(1.0)
    assert isinstance(response, Response)
    assert response.method == "newmark-pid"
    np.testing.assert_array_equal(response.inputs[:, 0], response.actuator)
    np.testing.assert_allclose(response.sensor, response.q.mean(axis=1))
    # the error uses the previous step's sensor, as in Figure 2.13
    np.testing.assert_allclose(response.error[1:], response.reference[1:] - response.sensor[:-1])
    # q'' satisfies the equation of motion with the applied load u = B0 z + B1 z'
    model = chain.linear_model()
    z = response.actuator
    zdot = np.concatenate([[0.0], np.diff(z) / 1e-3])
    u = np.outer(z, model.B0[:, 0]) + np.outer(zdot, model.B1[:, 0])
    residual = response.qdd @ model.M.T + response.qd @ model.C.T + response.q @ model.K.T - u
    assert np.max(np.abs(residual[1:])) < 1e-6 * np.max(np.abs(u))


def test_map_equals_literal_stepping():
    # a large loop state runs the literal step with the factored effective stiffness; the
    # one-step map must reproduce it
    n = 70
    big = Chain([1.0] * n, [0.5] * n, [400.0] * n)
    loop = _loop(big, (0.5, 1.0, 0.05), 1e-3)
    assert loop.size > 200  # the run takes the literal step
    response = loop.run(0.3)
    phi, gamma = loop.one_step_map()
    x = np.zeros(phi.shape[0])
    for k in range(1, response.time.size):
        x = phi @ x + gamma * response.reference[k]
    np.testing.assert_allclose(x[:n], response.q[-1], rtol=1e-9, atol=1e-12)


def test_feedforward_one_is_open_loop(chain):
    from resvib.solvers import simulate

    model = chain.linear_model()
    closed = _loop(chain, (0, 0, 0), 1e-3, feedforward=1.0, input_derivatives=False).run(3.0)
    thesis_model = LinearModel(model.M, model.C, model.K, B0=model.B0, input_names=("z",))
    open_ = simulate(thesis_model, {"z": step_reference(1e-3)}, 3.0, 1e-3, method="newmark")
    np.testing.assert_allclose(closed.q, open_.q, atol=1e-10)


# ------------------------------------------------------------------ analytic
@pytest.mark.parametrize("gains", [(0.5, 3.0, 0.2), (0.5, 0.0, 0.2), (10.0, 5.0, 0.5),
                                   (0.05, 0.0, 0.0), (2.0, 1.0, 0.0)])
@pytest.mark.parametrize("sensor", ["average", "last", [0.1, 0.2, 0.3, 0.4]])
def test_analytic_poles_equal_closed_loop_eigenvalues(chain, gains, sensor):
    model = chain.linear_model()
    tf = chain.closed_loop_transfer_function(gains, feedback=sensor)
    roots = np.sort_complex(np.roots(np.asarray(tf.den[0][0], dtype=float)))
    system = closed_loop_statespace(model, gains, sensor=sensor)
    eig = np.sort_complex(np.linalg.eigvals(system.A))
    assert roots.size == eig.size
    np.testing.assert_allclose(roots, eig, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(np.sort_complex(pid_loop(model, gains, sensor=sensor).poles),
                               eig)


def test_statespace_step_equals_chain_transfer_function(chain):
    t = np.linspace(0.0, 5.0, 2001)
    tf = chain.closed_loop_transfer_function(THESIS_GAINS)
    system = closed_loop_statespace(chain.linear_model(), THESIS_GAINS)
    y_tf = np.asarray(control.step_response(tf, t).outputs).reshape(-1)
    y_ss = np.asarray(control.step_response(system, t).outputs)[0].reshape(-1)
    np.testing.assert_allclose(y_ss, y_tf, atol=1e-9)


def test_thesis_variant_statespace_matches_transfer_function(chain):
    # the thesis' Newmark load (k1 z only) is the chain with c1 removed from the input;
    # its poles are those of Chain.closed_loop(feedback_damping=False)
    _, den = chain.closed_loop(THESIS_GAINS, feedback_damping=False)
    eig = pid_loop(chain.linear_model(), THESIS_GAINS, input_derivatives=False).poles
    np.testing.assert_allclose(np.sort_complex(np.roots(den)), np.sort_complex(eig),
                               rtol=1e-8)


def test_discrete_eigenvalue_tends_to_continuous_pole(chain):
    worst = pid_loop(chain.linear_model(), THESIS_GAINS).stability.worst
    for dt, tolerance in ((1e-3, 0.15), (1e-4, 0.015)):
        equivalent = _loop(chain, THESIS_GAINS, dt).stability().equivalent_pole
        assert abs(equivalent.real - worst.real) < tolerance * abs(worst.real) + 0.01
        assert abs(abs(equivalent.imag) - abs(worst.imag)) < tolerance * abs(worst.imag)


# ------------------------------------------------------------------- metrics
STEP_INFO = ("RiseTime", "SettlingTime", "SettlingMin", "SettlingMax", "Overshoot",
             "Undershoot", "Peak", "PeakTime", "SteadyStateValue")


@pytest.mark.parametrize("num", [[25.0], [-5.0, 25.0]],
                         ids=["second order", "non-minimum phase (undershoot)"])
def test_python_control_conventions_match_step_info(num):
    """All nine of step_info's figures, on a response that overshoots and on one that
    starts the wrong way (a right-half-plane zero: undershoot)."""
    system = control.tf(num, [1.0, 3.0, 25.0])
    t = np.linspace(0.0, 8.0, 8001)
    y = np.asarray(control.step_response(system, t).outputs).reshape(-1)
    info = control.step_info(y, t, yfinal=1.0)
    m = mt.step_metrics(t, y, final_value=1.0)
    assert set(info) == set(STEP_INFO)
    for key in STEP_INFO:
        assert getattr(m, key) == pytest.approx(info[key], rel=1e-12, abs=1e-15), key
    assert (m.Undershoot > 5.0) == (num[0] < 0)


def test_step_result_gives_all_nine_step_info_figures_as_python_control(thesis_chain):
    """resvib step --json (StepResult.to_dict) against control.step_info on the same closed
    loop and time grid: every key present and equal (Peak, SettlingMin, ... included)."""
    from resvib.control.step import STEP_INFO as RESVIB_STEP_INFO
    from resvib.control.step import analytic_step

    assert RESVIB_STEP_INFO == STEP_INFO
    for gains in ((0.5, 3, 0.2), (10, 5, 0.5)):
        data = step_response(thesis_chain, gains).to_dict()
        step = analytic_step(thesis_chain, gains)
        info = control.step_info(step.system, T=step.time)
        assert list(data)[:9] == list(STEP_INFO)
        for key in STEP_INFO:
            assert data[key] is not None, key
            assert data[key] == pytest.approx(info[key], rel=1e-9, abs=1e-12), key


def test_thesis_overshoot_and_settling_conventions():
    t = np.linspace(0.0, 10.0, 1001)
    y = 0.5 * (1.0 - np.exp(-t) * np.cos(5 * t))  # final 0.5, peak below the step
    thesis = mt.step_metrics(t, y, conventions="thesis")
    assert thesis.Overshoot is None  # the thesis' "-": never above the unit step
    assert mt.step_metrics(t, y).Overshoot > 0  # relative to the final value
    # 'below': only excursions under 98 % of the final value count
    spike = np.where((t > 3.0) & (t < 3.2), 1.1, 1.0)
    assert mt.settling_time(t, spike, 1.0, side="below") == 0.0
    assert mt.settling_time(t, spike, 1.0, side="both") == pytest.approx(3.2)


# ----------------------------------------------------------------- stability
def test_unstable_gains_are_flagged(chain):
    summary = step_response(chain, (0.5, 20.0, 0.0), t_end=10.0).to_dict()
    assert summary["stable"] is False
    assert summary["SettlingTime"] is None and summary["Overshoot"] is None
    assert summary["worst_pole"][0] > 0.0
    assert max(re for re, _ in summary["poles"]) == pytest.approx(summary["worst_pole"][0])


def test_scheme_instability_is_flagged_although_the_continuous_loop_is_stable(chain):
    # large Kd: the one-step delay and the backward-difference c1 z' load make the
    # Newmark + PID scheme unstable at 1 ms although every continuous pole is stable
    gains = (0.5, 3.0, 5.0)
    assert step_response(chain, gains, t_end=10.0).stable is True
    summary = step_response(chain, gains, method="newmark", t_end=2.0, dt=1e-3).to_dict()
    assert summary["stable"] is False and summary["SettlingTime"] is None
    assert summary["spectral_radius"] > 1.05
    assert summary["worst_pole"][0] > 0.0
    response = _loop(chain, gains, 1e-3).run(1.0)
    assert np.max(np.abs(response.output())) > 1e6  # it really diverges


def test_marginal_undamped_p_control_is_not_stable(undamped):
    model = undamped.linear_model()
    continuous = pid_loop(model, (0.5, 0.0, 0.0), input_derivatives=False).stability
    discrete = _loop(undamped, (0.5, 0.0, 0.0), 1e-3, input_derivatives=False).stability()
    assert not continuous.stable and not discrete.stable
    assert discrete.margin > 1.0  # the control delay destabilises the scheme
    assert step_response(undamped, (0.5, 0.0, 0.0)).to_dict()["SettlingTime"] is None


def test_step_summary_keys_and_values(chain):
    summary = step_response(chain, THESIS_GAINS, t_end=20.0).to_dict()
    assert {"SettlingTime", "steady_state_error", "rms", "Overshoot", "RiseTime", "PeakTime",
            "stable", "poles"} <= set(summary)
    assert summary["stable"] is True
    assert summary["SettlingTime"] == pytest.approx(1.628, abs=2e-3)
    assert summary["Overshoot"] == pytest.approx(81.85, abs=0.05)  # % of the final value
    assert abs(summary["steady_state_error"]) < 1e-9
    thesis = step_response(chain, THESIS_GAINS, t_end=60.0, conventions="thesis",
                           input_derivatives=False).to_dict()
    newmark = step_response(chain, THESIS_GAINS, method="newmark", t_end=60.0,
                            conventions="thesis", input_derivatives=False).to_dict()
    assert newmark["SettlingTime"] == pytest.approx(1.63, rel=0.005)  # Table 2.4
    assert newmark["Overshoot"] == pytest.approx(82.80, rel=0.005)
    assert thesis["rms"] == pytest.approx(0.9973, rel=0.005)
    assert 0.99 < newmark["spectral_radius"] < 1.0


@pytest.mark.parametrize(("call", "word"), [
    (lambda c: step_response(c, (1.0, 2.0)), "gains"),
    (lambda c: step_response(c, (1.0, 2.0, "x")), "Kd"),
    (lambda c: step_response(c, THESIS_GAINS, sensor="middle"), "feedback"),
    (lambda c: step_response(c, THESIS_GAINS, method="euler"), "method"),
    (lambda c: step_response(c, THESIS_GAINS, t_end=-1.0), "t_end"),
    (lambda c: _loop(c, THESIS_GAINS, 0.0), "dt"),
    (lambda c: _loop(c, THESIS_GAINS, 1e-3, gamma=-0.1), "gamma"),
    (lambda c: _loop(c, THESIS_GAINS, 1e-3, derivative="rate"), "derivative"),
    (lambda c: _loop(c, THESIS_GAINS, 1e-3, actuator="f"), "input"),
    (lambda c: _loop(c, THESIS_GAINS, 1e-3).run(1.0, pulse_steps=0), "pulse_steps"),
    (lambda c: _loop(c, THESIS_GAINS, 1e-3, scheme="euler"), "scheme"),
    (lambda c: _loop(c, THESIS_GAINS, 1e-3, hold="zero"), "hold"),
    (lambda c: tune_pid(c, "speed"), "criterion"),
    (lambda c: tune_pid(c, "itae", max_overshoot=-5), "max_overshoot"),
    (lambda c: tune_pid(c, bounds=((0, 1), (2, 1), (0, 1))), r"bounds\[Ki\]"),
    (lambda c: mt.step_metrics([0, 1], [0, 1, 2]), "samples"),
    (lambda c: mt.step_metrics([0, 1], [0, 1], conventions="matlab"), "conventions"),
])
def test_bad_input_names_the_parameter(chain, call, word):
    with pytest.raises(ResvibError, match=word):
        call(chain)


# ---------------------------------------------------------------- tuning, LQR
def _simulated_itae(chain, gains, dt=1e-3, horizon=10.0):
    response = _loop(chain, gains, dt).run(horizon)
    return mt.itae(response.time, response.output())


def _tuned(chain, criterion):
    """tune_pid(chain, criterion) as section-2.4-tuning runs it: one run per process."""
    assert chain == thesis_chain(True)  # the same built-in chain the reproduction tunes
    return control_results.tuned_pid(criterion)


def test_tuned_pid_beats_the_thesis_gains_on_itae_in_simulation(chain):
    result = _tuned(chain, "itae")
    assert result.stable and min(result.gains) >= 0.0
    assert result.criterion_value < result.baseline["itae"]
    # verified by the Newmark + PID scheme that really runs (1 ms), not the tuner's model
    tuned, thesis = _simulated_itae(chain, result.gains), _simulated_itae(chain, THESIS_GAINS)
    assert tuned < 0.95 * thesis
    assert _loop(chain, result.gains, 1e-3).stability().stable
    assert set(result.to_dict()) == {"Kp", "Ki", "Kd", "criterion_value", "SettlingTime",
                                     "Overshoot"}


def _simulated_metrics(chain, gains, dt=5e-4):
    response = _loop(chain, gains, dt).run(20.0)
    return mt.step_metrics(response.time, response.output(), final_value=1.0)


def test_tuned_pid_beats_the_thesis_gains_on_settling_time_in_simulation(chain):
    result = _tuned(chain, "settling")
    assert result.criterion_value < result.baseline["SettlingTime"]  # 1.58 s against 1.628 s
    tuned, thesis = _simulated_metrics(chain, result.gains), _simulated_metrics(
        chain, THESIS_GAINS)
    assert tuned.SettlingTime < thesis.SettlingTime - 0.02


def test_tuned_pid_meets_an_overshoot_limit(chain):
    # a 6 s horizon (the result settles at 2.8 s) gives the very gains of the default 10 s
    # (measured) at 60 % of the cost: the NLP's path constraints are per 10 ms step
    result = tune_pid(chain, "settling", max_overshoot=20.0, horizon=6.0)
    assert result.Overshoot <= 20.0 and result.spectral_abscissa <= -0.5
    simulated = _simulated_metrics(chain, result.gains)
    assert simulated.Overshoot <= 20.5  # Newmark at 0.5 ms with the 4-step pulse
    assert simulated.SettlingTime == pytest.approx(result.SettlingTime, abs=0.05)
    # the thesis gains overshoot by 82 %: the limit costs settling time (2.8 s)
    assert result.baseline["Overshoot"] > 80.0
    assert math.isinf(result.baseline["settling"])


def test_lqr_benchmark(chain):
    result = lqr_benchmark(chain)
    assert np.all(result.poles.real < 0)
    assert result.metrics.SteadyStateValue == pytest.approx(1.0, abs=1e-9)
    assert result.metrics.SettlingTime < 1.5 and result.metrics.Overshoot < 1.0
    assert result.K.shape == (1, 9)
    assert result.peak_actuator == pytest.approx(np.max(np.abs(result.actuator)))
    assert math.isfinite(result.itae)


def test_state_feedback_on_the_sensor_equals_a_p_controller(chain):
    """z = Kr r - Kq . q with Kq = Kp w and Kr = Kp is the P law on the sensor s = w . q."""
    model = chain.linear_model()
    w = model.weights("average")
    p_loop = _loop(chain, (0.5, 0.0, 0.0), 1e-3)
    s_loop = SampledLoop(model, StateFeedback(0.5 * w, reference_gain=0.5), 1e-3)
    np.testing.assert_allclose(s_loop.run(5.0).q, p_loop.run(5.0).q, rtol=1e-12, atol=1e-15)
    assert s_loop.stability().margin == pytest.approx(p_loop.stability().margin, rel=1e-12)
    # with velocity gains the actuator signal is Kr r - Kq . q - Kv . q' of the previous sample
    law = StateFeedback(0.5 * w, [0.01, 0.0, 0.0, 0.02], 0.5)
    run = SampledLoop(model, law, 1e-3).run(2.0)
    expected = 0.5 * run.reference[1:] - run.q[:-1] @ law.position_gains \
        - run.qd[:-1] @ law.velocity_gains
    np.testing.assert_allclose(run.actuator[1:], expected, rtol=1e-12, atol=1e-15)
    with pytest.raises(ResvibError, match="one per coordinate"):
        StateFeedback([1.0, 2.0], [1.0])


@pytest.mark.parametrize("count", [1, 63, 64, 65, 5001])
def test_the_tuners_blocked_step_response_is_the_sample_by_sample_recursion(count):
    """The exact evaluator's response in blocks of samples (c A^r x_j + c x_r) is the
    recursion x_{k+1} = A x_k + b to round-off, whatever the count's remainder."""
    from resvib.control.tuning import _held_step

    rng = np.random.default_rng(count)
    q, _ = np.linalg.qr(rng.standard_normal((9, 9)))
    ad = q @ np.diag(rng.uniform(0.9, 0.9995, 9)) @ q.T  # stable, slow: long memory
    bd, c = rng.standard_normal(9), rng.standard_normal(9)
    x, loop = np.zeros(9), np.empty(count)
    for k in range(count):
        loop[k] = c @ x
        x = ad @ x + bd
    blocked = _held_step(ad, bd, c, count)
    assert blocked.shape == (count,)
    scale = np.max(np.abs(loop)) + np.abs(c) @ np.abs(bd)
    assert np.max(np.abs(blocked - loop)) <= 1e-12 * scale
