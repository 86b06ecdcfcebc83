"""Tests of resvib.solvers.stepping: RK4, Newmark and CVODES against the exact solution."""

from __future__ import annotations

import numpy as np
import pytest

from resvib.errors import ResvibError
from resvib.model import LinearModel
from resvib.motion import cycloidal, trapezoidal
from resvib.notation import profile_from_notation
from resvib.signals import time_grid
from resvib.solvers import simulate, stepping
from resvib.systems.chain import Chain

THESIS_DT = 0.0088  # s, thesis section 2.3.2
D0 = 0.05  # m


@pytest.fixture(scope="module")
def chain(thesis_model) -> LinearModel:
    return thesis_model


@pytest.fixture(scope="module")
def thesis_case(chain):
    """Profile [*,0,t1h,2] over 6 s at the thesis step, with the exact response."""
    profile = profile_from_notation("[*,0,t1h,2]", distance=D0, half_periods=chain.half_periods())
    exact = simulate(chain, {"z": profile}, 6.0, THESIS_DT, method="exact")
    return profile, exact


def _x4_error(response, reference) -> float:
    return float(np.max(np.abs(response.output("x4") - reference.output("x4"))))


def _observed_orders(errors: list[float]) -> np.ndarray:
    errors = np.asarray(errors)
    return np.log2(errors[:-1] / errors[1:])


# ---------------------------------------------------------------- thesis case
@pytest.mark.parametrize(
    ("method", "bound", "acceleration_bound"),
    [
        ("rk4", 1e-7, 1.2e-4),  # measured 2.90e-8 m and 3.85e-5 m/s^2
        ("newmark", 1.5e-4, 1.5e-2),  # measured 4.65e-5 m and 4.39e-3 m/s^2
    ],
)
def test_thesis_step_against_exact(chain, thesis_case, method, bound, acceleration_bound):
    profile, exact = thesis_case
    response = simulate(chain, {"z": profile}, 6.0, THESIS_DT, method=method)
    assert response.method == method
    assert _x4_error(response, exact) < bound
    # q'' from the equation of motion, consistent with the exact one
    assert np.max(np.abs(response.qdd - exact.qdd)) < acceleration_bound
    np.testing.assert_array_equal(response.inputs, exact.inputs)


def test_cvodes_thesis_case(chain, thesis_case):
    profile, exact = thesis_case
    response = simulate(chain, {"z": profile}, 6.0, THESIS_DT, method="cvodes")
    peak = np.max(np.abs(exact.output("x4")))
    # measured 1.6e-9 of the peak
    assert _x4_error(response, exact) < 1e-7 * peak
    np.testing.assert_allclose(response.qd, exact.qd, rtol=0, atol=1e-7 * np.abs(exact.qd).max())


def test_all_four_methods_agree(chain, thesis_case):
    profile, exact = thesis_case
    responses = {
        m: simulate(chain, {"z": profile}, 6.0, THESIS_DT, method=m)
        for m in ("rk4", "newmark", "cvodes")
    }
    scale = np.max(np.abs(exact.q))
    for method, response in responses.items():
        np.testing.assert_array_equal(response.time, exact.time)
        assert response.q.shape == response.qd.shape == response.qdd.shape == exact.q.shape
        assert response.inputs.shape == (exact.time.size, 1)
        np.testing.assert_allclose(response.q, exact.q, rtol=0, atol=2e-3 * scale, err_msg=method)
    # after the 2 s motion the end mass oscillates about d0 (by up to 7.8 mm)
    residual = responses["cvodes"].output()[exact.time > 2.0]
    assert abs(np.mean(residual) - D0) < 0.01 * D0


# ---------------------------------------------------------- convergence orders
# Breaks at 0, 0.75, 1.0 and 1.5 s: multiples of every step 2^-6 ... 2^-9 s, exactly.
STEPS = [2.0**-k for k in range(6, 10)]


@pytest.mark.parametrize(
    ("method", "low", "high"),
    [("rk4", 3.7, 4.3), ("newmark", 1.8, 2.2)],  # measured 4.000 and 1.993-1.9997
)
def test_convergence_order_trapezoidal(chain, method, low, high):
    profile = trapezoidal(D0, 0.75, 0.25, 0.5)
    errors = []
    for dt in STEPS:
        exact = simulate(chain, {"z": profile}, 4.0, dt)
        errors.append(_x4_error(simulate(chain, {"z": profile}, 4.0, dt, method=method), exact))
    orders = _observed_orders(errors)
    assert np.all((orders > low) & (orders < high)), (errors, orders)


@pytest.mark.parametrize(
    ("method", "low", "high"),
    [("rk4", 3.7, 4.3), ("newmark", 1.8, 2.2)],  # measured 3.99-4.00 and 2.000-2.002
)
def test_convergence_order_cycloidal(chain, method, low, high):
    """The cycloid (not polynomial) with the tight-tolerance CVODES run as reference."""
    profile = cycloidal(D0, 1.5)
    errors = []
    for dt in STEPS:
        times = time_grid(4.0, dt)
        reference = stepping.cvodes(chain, {"z": profile}, times, rtol=1e-12, atol=1e-14)
        errors.append(_x4_error(stepping.INTEGRATORS[method](chain, {"z": profile}, times),
                                reference))
    orders = _observed_orders(errors)
    assert np.all((orders > low) & (orders < high)), (errors, orders)


@pytest.fixture(scope="module")
def inertial_chain(chain) -> LinearModel:
    """The chain on a base of prescribed acceleration a: M q'' + C q' + K q = -M 1 a."""
    return LinearModel(chain.M, chain.C, chain.K, B2=-chain.M @ np.ones((4, 1)),
                       input_names=("a",))


def test_rk4_order_with_forcing_jumps_on_grid(inertial_chain):
    """u jumps at grid points (w'' of a trapezoid): RK4 must keep fourth order."""
    profile = trapezoidal(D0, 0.5, 0.25, 0.75)
    errors = []
    for dt in STEPS[:3]:
        exact = simulate(inertial_chain, {"a": profile}, 3.0, dt)
        response = simulate(inertial_chain, {"a": profile}, 3.0, dt, method="rk4")
        errors.append(float(np.max(np.abs(response.q - exact.q))))
    orders = _observed_orders(errors)
    assert np.all((orders > 3.7) & (orders < 4.3)), (errors, orders)  # measured 4.00


def test_cvodes_honours_jumps_between_grid_points(inertial_chain):
    profile = trapezoidal(D0, 0.523, 0.131, 0.607)  # breaks off the 0.01 s grid
    exact = simulate(inertial_chain, {"a": profile}, 3.0, 0.01)
    response = simulate(inertial_chain, {"a": profile}, 3.0, 0.01, method="cvodes")
    # measured 2.7e-9 of the peak
    assert np.max(np.abs(response.q - exact.q)) < 1e-7 * np.max(np.abs(exact.q))


def test_cycloid_all_integrators_agree(chain):
    profile = cycloidal(D0, 1.2, start=0.1)
    times = time_grid(3.0, 0.005)
    results = {m: f(chain, {"z": profile}, times) for m, f in stepping.INTEGRATORS.items()}
    scale = np.max(np.abs(results["cvodes"].q))
    np.testing.assert_allclose(results["rk4"].q, results["cvodes"].q, atol=1e-7 * scale)
    np.testing.assert_allclose(results["newmark"].q, results["cvodes"].q, atol=1e-3 * scale)
    np.testing.assert_allclose(results["cvodes"].inputs[:, 0], profile.position(times))


# --------------------------------------------------------------- Newmark
def _energy(model: LinearModel, response) -> np.ndarray:
    kinetic = np.einsum("ti,ij,tj->t", response.qd, model.M, response.qd)
    potential = np.einsum("ti,ij,tj->t", response.q, model.K, response.q)
    return 0.5 * (kinetic + potential)


def test_newmark_gamma_is_dissipative(chain):
    undamped = chain.with_damping(np.zeros((4, 4)))
    times = time_grid(5.0, 0.02)
    x0 = [0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0]
    conservative = stepping.newmark(undamped, None, times, x0)
    damped = stepping.newmark(undamped, None, times, x0, gamma=0.1)
    energy0, energy1 = _energy(undamped, conservative), _energy(undamped, damped)
    # average acceleration conserves the energy of a free undamped system
    np.testing.assert_allclose(energy0, energy0[0], rtol=1e-10)
    assert energy1[-1] < 0.9 * energy1[0]
    assert np.all(np.diff(energy1) <= 1e-15 * energy1[0])
    late = times > 4.0
    assert np.max(np.abs(damped.output()[late])) < np.max(np.abs(conservative.output()[late]))


def test_newmark_banded_matches_exact():
    """A 40-mass chain (bandwidth 1) goes through the banded Cholesky path."""
    model = Chain([1.0] * 40, [0.5] * 40, [400.0] * 40).linear_model()
    assert stepping._bandwidth(model.M, model.C, model.K) == 1
    profile = trapezoidal(D0, 0.5, 0.5, 0.5)
    exact = simulate(model, {"z": profile}, 2.0, 0.002)
    response = simulate(model, {"z": profile}, 2.0, 0.002, method="newmark")
    assert np.max(np.abs(response.q - exact.q)) < 3e-6  # measured 8.4e-7 m (over 3 s)


def test_newmark_coefficients_average_acceleration():
    a = stepping.newmark_coefficients(0.1)
    np.testing.assert_allclose(a, [400.0, 20.0, 40.0, 1.0, 1.0, 0.0, 0.05, 0.05])
    # gamma = 0.1: alpha = 1.21/4 = 0.3025, delta = 0.6 (eq. 2.38)
    alpha, delta, h = 0.3025, 0.6, 0.1
    expected = [1 / (alpha * h**2), delta / (alpha * h), 1 / (alpha * h), 1 / (2 * alpha) - 1,
                delta / alpha - 1, h / 2 * (delta / alpha - 2), h * (1 - delta), delta * h]
    np.testing.assert_allclose(stepping.newmark_coefficients(h, gamma=0.1), expected)


# --------------------------------------------------------------- errors
@pytest.mark.parametrize("method", ["rk4", "newmark", "cvodes"])
def test_unknown_option_is_named(chain, method):
    with pytest.raises(ResvibError, match="bogus"):
        simulate(chain, None, 1.0, 0.01, method=method, bogus=1)


@pytest.mark.parametrize("gamma", [-0.01, float("nan")])
def test_newmark_rejects_bad_gamma(chain, gamma):
    with pytest.raises(ResvibError, match="gamma"):
        simulate(chain, None, 1.0, 0.01, method="newmark", gamma=gamma)


def test_negative_gamma_names_the_stability_rule(chain):
    with pytest.raises(ResvibError, match=r"alpha >= \(delta \+ 1/2\)\^2/4"):
        stepping.newmark(chain, None, time_grid(1.0, 0.01), gamma=-0.1)


@pytest.mark.parametrize("option", ["rtol", "atol"])
def test_cvodes_rejects_bad_tolerance(chain, option):
    with pytest.raises(ResvibError, match=option):
        stepping.cvodes(chain, None, time_grid(1.0, 0.01), **{option: -1.0})


@pytest.mark.parametrize("method", ["rk4", "newmark", "cvodes"])
@pytest.mark.parametrize(
    "times", [[0.0, 0.1, 0.3], [0.0], [0.0, -0.1, -0.2], [[0.0, 0.1]], [0.0, 0.1, np.inf]]
)
def test_bad_grid(chain, method, times):
    with pytest.raises(ResvibError, match="timepts"):
        stepping.INTEGRATORS[method](chain, None, times)


@pytest.mark.parametrize("method", ["rk4", "newmark", "cvodes"])
def test_bad_initial_state(chain, method):
    with pytest.raises(ResvibError, match="initial_state"):
        stepping.INTEGRATORS[method](chain, None, time_grid(1.0, 0.01), [0.0, 1.0])


def test_cvodes_rejects_an_input_it_cannot_express(chain):
    class Sine:
        def position(self, t):
            return np.sin(t)

        def velocity(self, t):
            return np.cos(t)

        def acceleration(self, t):
            return -np.sin(t)

    times = time_grid(1.0, 0.01)
    with pytest.raises(ResvibError, match="cvodes"):
        stepping.cvodes(chain, {"z": Sine()}, times)
    # the fixed-step methods sample it
    assert np.all(np.isfinite(stepping.rk4(chain, {"z": Sine()}, times).q))


def test_unknown_input_name(chain):
    with pytest.raises(ResvibError, match="nozzle"):
        stepping.rk4(chain, {"nozzle": 1.0}, time_grid(1.0, 0.01))


# --------------------------------------------------------------- initial state
@pytest.mark.parametrize(
    ("method", "bound"),
    [("rk4", 5e-9), ("newmark", 2e-5), ("cvodes", 1e-9)],  # measured 1.2e-9, 6.3e-6, 8.9e-11 m
)
def test_free_vibration_from_initial_state(chain, method, bound):
    x0 = np.array([0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.02])
    times = time_grid(2.0, 0.002)
    exact = simulate(chain, None, 2.0, 0.002, initial_state=x0)
    response = stepping.INTEGRATORS[method](chain, None, times, x0)
    np.testing.assert_array_equal(response.q[0], x0[:4])
    np.testing.assert_array_equal(response.qd[0], x0[4:])
    assert np.max(np.abs(response.q - exact.q)) < bound


def test_model_without_inputs():
    model = LinearModel([[2.0]], [[0.0]], [[8.0]])  # omega = 2 rad/s
    times = time_grid(1.0, 0.001)
    expected = 0.1 * np.cos(2.0 * times)
    # measured 2.4e-14, 6.1e-8 and 8.6e-11 m
    for method, bound in (("rk4", 1e-13), ("newmark", 2e-7), ("cvodes", 3e-10)):
        response = stepping.INTEGRATORS[method](model, None, times, [0.1, 0.0])
        assert response.inputs.shape == (times.size, 0)
        assert np.max(np.abs(response.q[:, 0] - expected)) < bound, method


def test_grid_may_start_late(chain):
    """A grid starting after t = 0 (and two samples only) is fine."""
    profile = trapezoidal(D0, 0.5, 0.0, 0.5)
    times = 0.3 + 0.001 * np.arange(2)
    x0 = simulate(chain, {"z": profile}, 0.3, 0.001)
    state = np.concatenate([x0.q[-1], x0.qd[-1]])
    exact = stepping.cvodes(chain, {"z": profile}, times, state)
    for method in ("rk4", "newmark"):
        response = stepping.INTEGRATORS[method](chain, {"z": profile}, times, state)
        np.testing.assert_allclose(response.q, exact.q, atol=1e-9)
