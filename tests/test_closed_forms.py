"""The fast closed forms of the modal solver equal its reference (phi-function) path.

The jump form (quasi-static polynomial plus a free decay that jumps at the breaks), the
shared e^(lambda t) tables and the window energy as one quadratic form per case are checked
against the phi-function propagation and the full-eigensystem window energy on random
chains and random damped models with every kind of input (B0, B1, B2), pieces of degree
up to three, inputs held before the motion and initial states.
"""

import numpy as np
import pytest

from resvib import Chain, LinearModel
from resvib.design import sweep, sweep_histories
from resvib.metrics import residual_metrics
from resvib.motion import trapezoidal, trapezoidal_batch
from resvib.signals import PiecewiseBatch
from resvib.solvers import simulate
from resvib.solvers.modal import JUMP_LIMIT, ModalSolver, modal_solver, window_energy
from resvib.solvers.phi_functions import exp_table


def _random_chain(rng, n):
    return Chain(rng.uniform(0.5, 2, n), rng.uniform(0.05, 1.5, n),
                 rng.uniform(50, 900, n)).linear_model()


def _random_damped(rng, n):
    """Full M, C, K and all three input matrices (a base motion and a force at once)."""
    def spd(scale):
        a = rng.standard_normal((n, n))
        return scale * (a @ a.T / n + np.eye(n))
    m, k = spd(1.0), spd(300.0)
    c = 0.02 * m + 0.003 * k + spd(0.05)
    b = rng.standard_normal((n, 3))
    return LinearModel(m, c, k, B0=b[:, :1], B1=0.1 * b[:, 1:2], B2=0.01 * b[:, 2:],
                       input_names=("w",))


def _random_batch(rng, cases, pieces, degree, hold=True, before=True):
    lengths = rng.uniform(0.02, 0.8, (cases, pieces))
    lengths[:, rng.integers(pieces)] = 0.0  # a zero-length piece in every case
    breaks = np.concatenate([rng.uniform(0, 0.3, (cases, 1)), lengths], axis=1).cumsum(axis=1)
    coefficients = rng.standard_normal((cases, pieces, degree + 1)) * 0.05
    if hold:
        coefficients[:, -1, 1:] = 0.0
    start = rng.standard_normal(cases) * 0.01 if before else np.zeros(cases)
    return PiecewiseBatch(breaks, coefficients, start)


def _reference_rms(solver, batch, window, row):
    """The reference: phi-function propagation, then the full-eigensystem window energy."""
    _, starts, _ = solver._segments(batch, solver._initial(None), 0.0)
    state = np.real(starts[:, -1] @ solver.vec.T)
    deviation = state - solver.rest_state(batch.coefficients[:, -1, 0])
    n = solver.model.n_dof
    rows = np.vstack([np.concatenate([row, np.zeros(n)]), row @ solver.a[n:, :]])
    return np.sqrt(window_energy(solver.a, deviation, rows, window) / window)


MODELS = [("chain", 4, 0), ("chain", 7, 1), ("damped", 3, 2), ("damped", 5, 3)]


@pytest.mark.parametrize(("kind", "n", "seed"), MODELS)
def test_window_energy_rms_equals_the_reference_path(kind, n, seed):
    rng = np.random.default_rng(seed)
    model = (_random_chain if kind == "chain" else _random_damped)(rng, n)
    solver = ModalSolver(model)
    row = rng.standard_normal(n)
    for degree in (1, 2, 3):
        batch = _random_batch(rng, 40, 4, degree, before=False)
        fast = solver.residual_rms(batch, 2.5, row)
        reference = _reference_rms(solver, batch, 2.5, row)
        np.testing.assert_allclose(fast, reference, rtol=1e-12, atol=0)


@pytest.mark.parametrize(("kind", "n", "seed"), MODELS)
def test_histories_and_end_states_equal_the_reference_path(kind, n, seed):
    rng = np.random.default_rng(10 + seed)
    model = (_random_chain if kind == "chain" else _random_damped)(rng, n)
    solver = ModalSolver(model)
    times = np.linspace(0.0, 4.0, 801)
    rows = rng.standard_normal((3, 2 * n))
    initial = rng.standard_normal(2 * n) * 0.01
    for degree in (0, 2, 3):
        batch = _random_batch(rng, 12, 3, degree, hold=degree != 3)
        for state in (None, initial):
            reference = solver._phi_states(batch, times, solver._initial(state), 0.0) @ rows.T
            fast = solver.outputs(batch, times, rows, state)
            scale = np.max(np.abs(reference), axis=1, keepdims=True)
            assert np.all(np.abs(fast - reference) <= 1e-12 * scale)
            _, starts, _ = solver._segments(batch, solver._initial(state), 0.0)
            end = np.real(starts[:, -1] @ solver.vec.T)
            np.testing.assert_allclose(solver.motion_end_state(batch, state), end, rtol=0,
                                       atol=1e-12 * np.max(np.abs(end)))


def test_states_on_a_grid_that_starts_late_and_steps_unevenly(thesis_model):
    solver = ModalSolver(thesis_model)
    batch = trapezoidal_batch(0.05, [0.5, 0.9], [0.0, 0.4], [0.3, 0.6], start=[0.7, 0.2])
    times = np.sort(np.random.default_rng(3).uniform(0.1, 5.0, 700))
    fast = solver.states(batch, times, t0=0.05)
    reference = solver._phi_states(batch, times, solver._initial(None), 0.05)
    np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-14)


def test_a_stiff_model_uses_unseparated_exponentials_and_agrees():
    """|Re(lambda)| t beyond e^600: the shared basis would overflow, each piece's own is used."""
    model = LinearModel(np.eye(2), np.array([[900.0, -1], [-1, 2.0]]),
                        np.array([[4e4, -1e4], [-1e4, 2e4]]), B0=np.array([[4e4], [0.0]]),
                        input_names=("z",))
    solver = ModalSolver(model)
    assert float(np.max(-solver.lam.real)) * 6.0 > 600.0
    batch = trapezoidal_batch(0.01, [0.2, 0.5], [0.1, 0.0], [0.3, 0.2])
    times = np.linspace(0.0, 6.0, 3001)
    fast = solver.states(batch, times)
    reference = solver._phi_states(batch, times, solver._initial(None), 0.0)
    np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-12 * np.max(np.abs(reference)))


def test_cases_with_large_jumps_take_the_phi_path_and_agree():
    """A slow mode and violent 1 ms ramps: the jump form would cancel digits there."""
    model = LinearModel(np.eye(2), np.diag([0.01, 0.5]), np.diag([0.25, 400.0]),
                        B0=np.array([[0.25], [400.0]]), input_names=("z",))
    solver = ModalSolver(model)
    batch = trapezoidal_batch(0.05, [1e-3, 1.0], [0.0, 0.5], [1e-3, 1.0])
    _, _, _, redo = solver._free_decay(batch, solver._initial(None), 0.0)
    assert redo.tolist() == [True, False]  # with JUMP_LIMIT = 32 the first is redone
    assert JUMP_LIMIT == 32.0
    row = np.array([0.0, 1.0])
    fast = solver.residual_rms(batch, 3.0, row)
    np.testing.assert_allclose(fast, _reference_rms(solver, batch, 3.0, row), rtol=1e-12)
    times = np.linspace(0, 5, 501)
    reference = solver._phi_states(batch, times, solver._initial(None), 0.0)
    np.testing.assert_allclose(solver.states(batch, times), reference, rtol=0,
                               atol=1e-13 * np.max(np.abs(reference)))


def test_exp_table_equals_the_direct_exponentials():
    """To the rounding of the argument lambda tau itself (which the direct ones carry too)."""
    lam = np.array([-0.07 + 6.5j, -1.7 + 33j, -3.0, -200 + 1e3j])
    rng = np.random.default_rng(4)
    for tau in (np.arange(6001) * 1e-3, np.linspace(0.05, 1.95, 1000), np.full(50, 0.3),
                2.0 - np.linspace(0.05, 1.95, 999) + (2.0 - 1.9),  # rounded steps
                np.sort(rng.uniform(0, 2, 300)), np.array([0.1, 0.2])):
        argument = lam[:, None] * tau
        direct = np.exp(argument)
        bound = 64 * np.finfo(float).eps * (1 + np.abs(argument)) * np.abs(direct)
        assert np.all(np.abs(exp_table(lam, tau) - direct) <= bound)
    columns = np.stack([np.linspace(0.05, 1.95, 500), np.full(500, 0.7), np.arange(500) * 1e-3])
    argument = lam[:, None, None] * columns
    bound = 64 * np.finfo(float).eps * (1 + np.abs(argument)) * np.abs(np.exp(argument))
    assert np.all(np.abs(exp_table(lam, columns) - np.exp(argument)) <= bound)


def test_sampled_rms_equals_the_window_energy_rms(thesis_model):
    """The closed-form window RMS against Simpson's rule on the exact response at 0.1 ms."""
    result = sweep(thesis_model, 0.05, "[*,0,T,2]", "t_dec", [0.3, 0.9591, 1.5])
    for i, t_dec in enumerate(result.values):
        profile = trapezoidal(0.05, 2.0 - t_dec, 0.0, t_dec)
        response = simulate(thesis_model, {"z": profile}, 6.0, 1e-4)
        t, y = response.time, response.output("x4") - 0.05
        inside = (t >= 2.0 - 1e-12) & (t <= 6.0 + 1e-12)
        ys = y[inside] ** 2
        simpson = 1e-4 / 3 * (ys[0] + ys[-1] + 4 * ys[1:-1:2].sum() + 2 * ys[2:-1:2].sum())
        np.testing.assert_allclose(result.rms_displacement[i], np.sqrt(simpson / 4.0),
                                   rtol=1e-9)
        metrics = residual_metrics(response, 2.0, 4.0, "x4")
        np.testing.assert_allclose(result.rms_displacement[i], metrics.rms_displacement,
                                   rtol=1e-6)


def test_sweep_histories_equal_single_exact_moves(thesis_model):
    values = np.linspace(0.2, 1.8, 7)
    times = np.arange(4001) * 1.5e-3
    histories = sweep_histories(thesis_model, 0.05, "[*,0,T,2]", "t_dec", values, times)
    for value, history in zip(values, histories, strict=True):
        profile = trapezoidal(0.05, 2.0 - value, 0.0, value)
        reference = ModalSolver(thesis_model)._phi_states(
            trapezoidal_batch(0.05, 2.0 - value, 0.0, value), times, np.zeros(4, complex), 0.0)
        np.testing.assert_allclose(history, reference[0, :, 3], rtol=0, atol=1e-15)
        single = simulate(thesis_model, {"z": profile}, 6.0, 1.5e-3).output("x4")
        np.testing.assert_allclose(history, single, rtol=0, atol=1e-15)


def test_the_solver_is_kept_with_its_model(thesis_model):
    assert modal_solver(thesis_model, "z") is modal_solver(thesis_model, "z")
    assert modal_solver(thesis_model, {"z": 1.0}) is modal_solver(thesis_model, {"z": 1.0})
    assert modal_solver(thesis_model, "z") is not modal_solver(thesis_model, {"z": 2.0})


