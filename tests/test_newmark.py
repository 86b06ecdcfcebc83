"""Newmark in incremental form: order, equivalence with the total form, round-off against
the same scheme in extended precision, accelerations on request, sparse and reordered
models, and the sparse structural checks of large dense models."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse

from resvib import Beam, Chain, LinearModel
from resvib.errors import ResvibError
from resvib.signals import PiecewisePolynomial, forcing, input_signals, time_grid
from resvib.solvers import newmark as newmark_module
from resvib.solvers import simulate
from resvib.solvers.common import factor_spd
from resvib.solvers.newmark import newmark, newmark_coefficients, newmark_update

LONG = np.longdouble


def bump(duration: float) -> PiecewisePolynomial:
    """A smooth 1 N force pulse 16 s^2 (1 - s)^2, s = t/duration, then zero."""
    c = [0.0, 0.0, 16.0 / duration**2, -32.0 / duration**3, 16.0 / duration**4]
    return PiecewisePolynomial([0.0, duration, 2 * duration], [c, [0.0] * 5])


def extended_newmark(model: LinearModel, inputs, times) -> np.ndarray:
    """The recursion (N1) with every operation in np.longdouble: q at every sample.

    Solves are refined from a float64 factor with longdouble residuals until they hold
    to extended precision, so this separates round-off from discretisation.
    """
    a0, a1, a2, a3, a4, a5, a6, a7 = (LONG(c) for c in
                                      newmark_coefficients(float(times[1] - times[0])))
    mass, damping, stiffness = (np.asarray(m, dtype=LONG) for m in (model.M, model.C, model.K))
    effective = a0 * mass + a1 * damping + stiffness
    factors = {id(mass): factor_spd(np.asarray(mass, float)),
               id(effective): factor_spd(np.asarray(effective, float))}

    def solve(matrix, b):
        factor = factors[id(matrix)]
        x = factor(np.asarray(b, float)).astype(LONG)
        for _ in range(4):
            x += factor(np.asarray(b - matrix @ x, float)).astype(LONG)
        return x

    u = forcing(model, input_signals(model, inputs), times).astype(LONG)
    n = model.n_dof
    q, v = np.zeros(n, LONG), np.zeros(n, LONG)
    a = solve(mass, u[0])
    out = np.zeros((times.size, n), LONG)
    for k in range(1, times.size):
        w = a2 * v + a3 * a
        dq = solve(effective, u[k] - stiffness @ q + mass @ w + damping @ (a4 * v + a5 * a))
        a_next = a0 * dq - w
        v = v + a6 * a + a7 * a_next
        q, a = q + dq, a_next
        out[k] = q
    return out


def total_form(model: LinearModel, inputs, times) -> np.ndarray:
    """The previous (total) form of the same scheme: q at every sample."""
    coefficients = newmark_coefficients(float(times[1] - times[0]))
    a0, a1 = coefficients[:2]
    solve = factor_spd(a0 * model.M + a1 * model.C + model.K)
    u = forcing(model, input_signals(model, inputs), times)
    q, qd = np.zeros(model.n_dof), np.zeros(model.n_dof)
    qdd = np.linalg.solve(model.M, u[0])
    out = np.zeros((times.size, model.n_dof))
    for k in range(1, times.size):
        q, qd, qdd = newmark_update(coefficients, solve, model.M, model.C, q, qd, qdd, u[k])
        out[k] = q
    return out


def thesis_chain() -> LinearModel:
    return Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200]).linear_model()


def test_second_order_convergence():
    model = thesis_chain()
    # a smooth 5 cm base move 10 s^3 - 15 s^4 + 6 s^5 over 1 s (z, z', z'' continuous)
    inputs = {"z": PiecewisePolynomial([0.0, 1.0, 2.0], [[0.0, 0.0, 0.0, 0.5, -0.75, 0.3],
                                                         [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]])}
    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        times = time_grid(2.0, dt)
        exact = simulate(model, inputs, 2.0, dt, method="exact").output()
        errors.append(np.max(np.abs(newmark(model, inputs, times).output() - exact)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.05), (errors, orders)


def test_incremental_form_equals_total_form_on_a_well_conditioned_model():
    model = thesis_chain()
    profile = PiecewisePolynomial([0.0, 0.5, 1.0], [[0.0, 0.0, 0.2], [0.05, 0.2, -0.2]])
    times = time_grid(4.0, 1e-3)
    q = newmark(model, {"z": profile}, times).q
    reference = total_form(model, {"z": profile}, times)
    # 4000 steps: the two forms' round-off (the total form's grows) stays ~1e-11
    assert np.max(np.abs(q - reference)) <= 1e-10 * np.max(np.abs(reference))
    # newmark_update's incremental form is the same step
    coefficients = newmark_coefficients(1e-3)
    solve = factor_spd(coefficients[0] * model.M + coefficients[1] * model.C + model.K)
    u = forcing(model, input_signals(model, {"z": profile}), times)
    state = (np.zeros(4), np.zeros(4), np.linalg.solve(model.M, u[0]))
    for k in range(1, 200):
        state = newmark_update(coefficients, solve, model.M, model.C, *state, u[k],
                               stiffness=model.K)
    assert np.allclose(state[0], q[199], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(("elements", "dt", "steps"), [(8, 1e-6, 4000), (4, 5e-7, 3000)])
def test_agrees_with_extended_precision_on_an_ill_conditioned_beam(elements, dt, steps):
    """Axial DOFs far stiffer than bending and a0 = 4/dt^2 >> K/M of the low modes: the
    total form drifts; the incremental form (banded with its corrections at 8 elements,
    dense at 4) stays at the extended-precision history."""
    model = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, elements).linear_model()
    inputs = {"F_tip": bump(1e-3 if elements == 8 else 5e-4)}
    times = time_grid(steps * dt, dt)
    row = model.output_matrix[model.output_index("tip_y")]
    reference = np.asarray(extended_newmark(model, inputs, times) @ row.astype(LONG), float)
    scale = np.max(np.abs(reference))
    error = np.max(np.abs(newmark(model, inputs, times).output("tip_y") - reference)) / scale
    drift = np.max(np.abs(total_form(model, inputs, times) @ row - reference)) / scale
    assert error < 2e-11, error
    assert drift > 100 * error, (drift, error)


def test_accelerations_on_request_are_the_equation_of_motion():
    beam = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, 30, rayleigh=(0.5, 1e-5))
    model = beam.linear_model()
    inputs = {"F_tip": bump(2e-3)}
    times = time_grid(0.05, 1e-4)
    response = newmark(model, inputs, times)
    assert "qdd" not in response.__dict__  # not computed until asked
    tip = response.output_acceleration("tip_y")
    assert "qdd" not in response.__dict__  # one output without forming q''
    u = forcing(model, input_signals(model, inputs), times)
    expected = np.linalg.solve(model.M, (u - response.qd @ model.C.T
                                         - response.q @ model.K.T).T).T
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(response.qdd - expected)) <= 1e-9 * scale
    row = model.output_matrix[model.output_index("tip_y")]
    assert np.max(np.abs(tip - expected @ row)) <= 1e-9 * np.max(np.abs(expected @ row))
    # and the scheme's own accelerations, stepped with newmark_update
    coefficients = newmark_coefficients(1e-4)
    solve = factor_spd(coefficients[0] * model.M + coefficients[1] * model.C + model.K)
    state = (np.zeros(model.n_dof), np.zeros(model.n_dof), np.linalg.solve(model.M, u[0]))
    for k in range(1, 100):
        state = newmark_update(coefficients, solve, model.M, model.C, *state, u[k],
                               stiffness=model.K)
    assert np.allclose(state[2], response.qdd[99], rtol=0, atol=1e-8 * scale)


def test_sparse_and_reordered_models_give_the_same_history():
    model = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, 40).linear_model()
    inputs = {"F_tip": bump(1e-3)}
    times = time_grid(0.02, 1e-4)
    dense = newmark(model, inputs, times)
    sparse = LinearModel(*(scipy.sparse.csr_matrix(m) for m in (model.M, model.C, model.K)),
                         B0=model.B0, input_names=model.input_names,
                         output_matrix=model.output_matrix, output_names=model.output_names)
    assert sparse.is_sparse
    np.testing.assert_allclose(newmark(sparse, inputs, times).q, dense.q, rtol=0,
                               atol=1e-12 * np.max(np.abs(dense.q)))
    # a scrambled numbering is wide; the factor reorders it (reverse Cuthill-McKee)
    order = np.random.default_rng(1).permutation(model.n_dof)
    scrambled = LinearModel(*(scipy.sparse.csr_matrix(m[order][:, order])
                              for m in (model.M, model.C, model.K)),
                            B0=model.B0[order], input_names=model.input_names)
    factor = factor_spd(scrambled.K + scrambled.M)
    assert factor.kind == "banded" and factor.perm is not None
    q = newmark(scrambled, inputs, times).q
    np.testing.assert_allclose(q[:, np.argsort(order)], dense.q, rtol=0,
                               atol=1e-12 * np.max(np.abs(dense.q)))


def test_without_extended_precision_the_step_is_plain_incremental(monkeypatch):
    model = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, 20).linear_model()
    inputs = {"F_tip": bump(1e-3)}
    times = time_grid(0.05, 1e-4)
    corrected = newmark(model, inputs, times).q
    monkeypatch.setattr(newmark_module, "EXTENDED", False)
    fresh = LinearModel(model.M, model.C, model.K, B0=model.B0, input_names=model.input_names)
    plain = newmark(fresh, inputs, times).q
    assert np.max(np.abs(plain - corrected)) <= 1e-9 * np.max(np.abs(corrected))


def test_large_dense_models_get_the_sparse_structural_checks():
    n = 600
    diagonal = np.full(n, 2.0)
    stiffness = np.diag(diagonal) - np.diag(np.ones(n - 1), 1) - np.diag(np.ones(n - 1), -1)
    model = LinearModel(np.eye(n), np.zeros((n, n)), stiffness)
    assert "sparse_mck" in model._cache
    skew = stiffness.copy()
    skew[0, 1] += 1e-3
    with pytest.raises(ResvibError, match="K is not symmetric"):
        LinearModel(np.eye(n), np.zeros((n, n)), skew)
    mass = np.eye(n)
    mass[5, 5] = -1.0
    with pytest.raises(ResvibError, match="M is not positive definite"):
        LinearModel(mass, np.zeros((n, n)), stiffness)
