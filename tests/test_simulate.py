"""The exact solver: modal closed form, augmented exponential and the batched engine."""

import math

import mpmath
import numpy as np
import pytest

from resvib import LinearModel, ResvibError
from resvib.motion import trapezoidal, trapezoidal_batch
from resvib.notation import profile_from_notation
from resvib.signals import input_signals
from resvib.solvers import exact, simulate
from resvib.solvers.exact import _expm_states
from resvib.solvers.modal import ModalSolver
from resvib.solvers.phi_functions import phi


def test_phi_functions_match_their_definition():
    z = np.array([1e-9, 1e-3 + 2e-3j, 0.7j, -0.99, 1.01, 5 - 3j, -20.0])
    mpmath.mp.dps = 50
    for k in range(1, 5):
        want = [complex((mpmath.exp(mpmath.mpc(v)) - sum(mpmath.mpc(v) ** i / math.factorial(i)
                                                         for i in range(k))) / mpmath.mpc(v) ** k)
                for v in z]
        np.testing.assert_allclose(phi(k, z), want, rtol=1e-13)


def test_modal_and_expm_paths_agree_to_1e_10(thesis_model):
    profile = profile_from_notation("[*,0,t1h,2]", 0.05, thesis_model.half_periods())
    times = np.arange(0, 6.0005, 0.0013)  # breaks fall between samples
    modal = exact(thesis_model, {"z": profile}, times)
    signals = input_signals(thesis_model, {"z": profile})
    states = _expm_states(thesis_model, signals, times, np.zeros(8))
    scale = np.abs(states).max(axis=0)
    assert np.all(np.abs(modal.q - states[:, :4]) <= 1e-10 * scale[:4])
    assert np.all(np.abs(modal.qd - states[:, 4:]) <= 1e-10 * scale[4:])


def test_exact_is_independent_of_the_grid(thesis_model):
    profile = trapezoidal(0.05, t_con=0.3, t_dec=0.7, t_move=2.0)
    fine = simulate(thesis_model, {"z": profile}, 4.0, 0.0005)
    coarse = simulate(thesis_model, {"z": profile}, 4.0, 0.002)
    np.testing.assert_allclose(coarse.q, fine.q[::4], rtol=0, atol=1e-14)


def test_response_reaches_the_travel_and_rests(thesis_model):
    profile = trapezoidal(0.05, t_con=0.0, t_dec=2 * thesis_model.half_periods()[0], t_move=2.0)
    response = simulate(thesis_model, {"z": profile}, 200.0, 0.05)
    assert response.output("x4")[-1] == pytest.approx(0.05, abs=1e-8)
    np.testing.assert_allclose(response.inputs[-1], 0.05)


def test_defective_model_falls_back_to_the_exponential():
    free = LinearModel([[1.0]], [[0.0]], [[0.0]], B0=[[1.0]], input_names=("f",))
    with pytest.raises(ResvibError, match="condition"):
        ModalSolver(free)
    profile = trapezoidal(1.0, t_acc=0.5, t_con=0.0, t_dec=0.5)  # force = position signal
    response = simulate(free, {"f": profile}, 1.0, 0.25)
    # q'' = f(t): at t = 0.5, f = a t^2/2 with a = 4: q = a t^4/24
    assert response.q[2, 0] == pytest.approx(4 * 0.5**4 / 24, rel=1e-12)


def test_batched_states_equal_single_runs(thesis_model):
    solver = ModalSolver(thesis_model)
    t_dec = np.array([0.2, 0.48, 0.9, 1.3])
    batch = trapezoidal_batch(0.05, 2.0 - t_dec, 0.0, t_dec)
    times = np.linspace(0, 5, 501)
    states = solver.states(batch, times)
    for b, td in enumerate(t_dec):
        single = exact(thesis_model, {"z": trapezoidal(0.05, t_con=0, t_dec=td, t_move=2.0)}, times)
        np.testing.assert_allclose(states[b, :, :4], single.q, atol=1e-13)


def test_closed_form_rms_equals_the_integral_of_the_history(thesis_model):
    solver = ModalSolver(thesis_model)
    td = thesis_model.half_periods()[0]
    batch = trapezoidal_batch(0.05, 2 - td, 0.0, td)
    rms_d, rms_a = solver.residual_rms(batch, 4.0, np.eye(4)[3])
    profile = trapezoidal(0.05, t_con=0, t_dec=td, t_move=2.0)
    response = simulate(thesis_model, {"z": profile}, 6.0, 1e-4)
    window = response.time >= 2.0
    y = response.output("x4")[window] - 0.05
    a = response.output_acceleration("x4")[window]
    t = response.time[window]
    assert rms_d[0] == pytest.approx(np.sqrt(np.trapezoid(y**2, t) / 4), rel=1e-7)
    assert rms_a[0] == pytest.approx(np.sqrt(np.trapezoid(a**2, t) / 4), rel=1e-6)


def test_bad_simulation_input(thesis_model):
    with pytest.raises(ResvibError, match="method = 'euler'"):
        simulate(thesis_model, {}, 1.0, 0.1, method="euler")
    with pytest.raises(ResvibError, match="input = 'y'"):
        simulate(thesis_model, {"y": 1.0}, 1.0, 0.1)
    with pytest.raises(ResvibError, match="dt = -0.1"):
        simulate(thesis_model, {}, 1.0, -0.1)
    with pytest.raises(ResvibError, match="takes no options"):
        simulate(thesis_model, {}, 1.0, 0.1, gamma=0.1)


def test_separable_hold_path_equals_the_general_path(thesis_model):
    solver = ModalSolver(thesis_model)
    batch = trapezoidal_batch(0.05, [0.5, 0.9, 1.2], [0.0, 0.4, 0.1], [0.3, 0.6, 1.1])
    times = np.linspace(0, 6, 1201)
    shared = solver.states(batch, times)  # 1-D times: hold path after each t_m
    general = solver.states(batch, np.tile(times, (3, 1)))  # per-case times: general path
    np.testing.assert_allclose(shared, general, rtol=0, atol=1e-13)
