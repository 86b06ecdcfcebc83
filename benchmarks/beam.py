"""Beam benchmark: Newmark on the thesis cantilever at 300 and 3,000 DOF, 10,000 steps.

The identical problem for every engine: the 0.504 m aluminium strip (thesis Table 2.6)
clamped at x = 0, 100 or 1000 elastic beam elements with axial and bending DOFs and
consistent mass, from rest, a smooth 1 N tip force bump 16 s^2 (1 - s)^2 (s = t/1 ms)
that is zero at t = 0 (so every engine's initial acceleration is zero), Newmark
average acceleration (gamma = 0 here; OpenSees beta = 1/4, gamma = 1/2), dt = 0.1 ms.

Timed in the same run, each against resvib's :func:`~resvib.solvers.newmark.newmark`
(q and q' of every DOF at every step recorded):

* the **minimal NumPy/SciPy loop** of the same recursion that a user would write:
  effective stiffness factored once (``scipy.linalg.cholesky_banded``), each step one
  ``cho_solve_banded`` and two CSR products, the same arrays stored;
* **OpenSeesPy** (``elasticBeamColumn`` with ``-cMass``, ``BandSPD``,
  ``algorithm('Linear', '-factorOnce')``, ``integrator('Newmark', 0.5, 0.25)``, one
  ``analyze`` call, a recorder on the tip) when importable (``pip install
  resvib[bench]``; it needs the system BLAS/LAPACK);
* the **bound**: LAPACK ``dpbtrs`` alone, 10,000 times (the banded solve every step
  must do; the products and updates add about as many flops again).

Agreement: each history against the same discrete scheme solved in extended precision
(:func:`extended_newmark`: every operation in ``np.longdouble``, each solve refined from
the float64 factor), which separates round-off from discretisation; the scheme's
time-discretisation error against the exact (modal closed-form, 96 modes) response of
the same mesh; and the space-discretisation error as the difference of that exact
response from the one of a 2,000-element mesh.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import scipy.linalg
import scipy.sparse
from scipy.linalg.lapack import dpbtrf, dpbtrs

from resvib import Beam
from resvib.signals import PiecewisePolynomial, time_grid
from resvib.solvers import simulate
from resvib.solvers.common import bandwidth, model_csr
from resvib.solvers.newmark import newmark, newmark_coefficients

from .timing import best_of, record

__all__ = ["BEAMS", "PULSE", "TipLoad", "extended_newmark", "main", "minimal_newmark",
           "opensees_newmark"]

STEPS = 10_000
DT = 1e-4  # s
ELEMENTS = (100, 1000)
#: The mesh of the converged exact response: twice the finest mesh, kept sparse.
FINE = 2000
BEAMS = {e: Beam(68e9, 2800, 0.504, 0.0254, 0.0008, e, name=f"cantilever {e} elements")
         for e in ELEMENTS}
_T = 1e-3
#: 1 N peak smooth tip bump over the first millisecond, zero at t = 0, then free vibration
PULSE = PiecewisePolynomial([0.0, _T, 2 * _T], [[0.0, 0.0, 16 / _T**2, -32 / _T**3,
                                                 16 / _T**4], [0.0] * 5])


def _tip(model):
    return model.output_matrix[model.output_index("tip_y")]


def _band(matrix, width: int, dtype=float) -> np.ndarray:
    band = np.zeros((width + 1, matrix.shape[0]), dtype=dtype)
    for k in range(width + 1):
        band[width - k, k:] = matrix.diagonal(k)
    return band


class TipLoad:
    """u(t_k) = force[k] * (the F_tip column), indexable by the sample k."""

    def __init__(self, model, force) -> None:
        self.column = np.asarray(model.B0[:, model.input_index("F_tip")], dtype=float)
        self.force = np.asarray(force, dtype=float)

    def __getitem__(self, k: int) -> np.ndarray:
        return self.force[k] * self.column


def minimal_newmark(model, loads, times, gamma: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The same recursion as a user would write it with NumPy and SciPy: (q, q') histories.

    ``loads[k]`` is u(t_k), shape (n,) (an (N, n) array or :class:`TipLoad`).
    """
    a0, a1, a2, a3, a4, a5, a6, a7 = newmark_coefficients(float(times[1] - times[0]), gamma)
    mass, damping, stiffness, _ = model_csr(model)
    damped = damping.nnz > 0
    width = bandwidth(mass, damping, stiffness)
    factor = scipy.linalg.cholesky_banded(_band(a0 * mass + a1 * damping + stiffness, width))
    n = model.n_dof
    q, v = np.zeros((times.size, n)), np.zeros((times.size, n))
    q_n, v_n = np.zeros(n), np.zeros(n)
    a_n = scipy.linalg.cho_solve_banded((scipy.linalg.cholesky_banded(_band(mass, width)),
                                         False), loads[0])
    for k in range(1, times.size):
        w = a2 * v_n + a3 * a_n
        rhs = loads[k] - stiffness @ q_n + mass @ w
        if damped:
            rhs += damping @ (a4 * v_n + a5 * a_n)
        dq = scipy.linalg.cho_solve_banded((factor, False), rhs, check_finite=False)
        a_next = a0 * dq - w
        v_n = v_n + a6 * a_n + a7 * a_next
        q_n, a_n = q_n + dq, a_next
        q[k], v[k] = q_n, v_n
    return q, v


def extended_newmark(model, force, times, row) -> np.ndarray:
    """The tip history of the same scheme with every operation in ``np.longdouble``.

    Banded products by diagonals in longdouble; each solve starts from the float64
    banded Cholesky factor and is refined with longdouble residuals.
    """
    long = np.longdouble
    coefficients = [long(c) for c in newmark_coefficients(float(times[1] - times[0]))]
    a0, _, a2, a3, _, _, a6, a7 = coefficients
    mass, _, stiffness, _ = model_csr(model)
    width = bandwidth(mass, stiffness)
    n = model.n_dof
    m_d = [mass.diagonal(k).astype(long) for k in range(width + 1)]
    k_d = [stiffness.diagonal(k).astype(long) for k in range(width + 1)]
    e_d = [a0 * m + k for m, k in zip(m_d, k_d, strict=True)]
    factor, _ = dpbtrf(_band(a0 * mass + stiffness, width))
    mass_factor, _ = dpbtrf(_band(mass, width))

    def product(diagonals, x):
        y = diagonals[0] * x
        for k in range(1, width + 1):
            y[: n - k] += diagonals[k] * x[k:]
            y[k:] += diagonals[k] * x[: n - k]
        return y

    def solve(diagonals, chol, b):
        x = dpbtrs(chol, np.asarray(b, float))[0].astype(long)
        for _ in range(3):
            x += dpbtrs(chol, np.asarray(b - product(diagonals, x), float))[0].astype(long)
        return x

    load = np.asarray(model.B0[:, model.input_index("F_tip")], dtype=long)
    force = np.asarray(force, dtype=long)
    q, v = np.zeros(n, long), np.zeros(n, long)
    a = solve(m_d, mass_factor, force[0] * load)
    row = np.asarray(row, dtype=long)
    tip = np.zeros(times.size, dtype=long)
    for k in range(1, times.size):
        w = a2 * v + a3 * a
        dq = solve(e_d, factor, force[k] * load - product(k_d, q) + product(m_d, w))
        a_next = a0 * dq - w
        v = v + a6 * a + a7 * a_next
        q, a = q + dq, a_next
        tip[k] = row @ q
    return np.asarray(tip, dtype=float)


def opensees_newmark(beam: Beam, force, times) -> np.ndarray | None:
    """Tip displacement history from OpenSeesPy on the identical problem, or None.

    Not exercised where openseespy is missing (``pip install resvib[bench]``; it needs
    the system BLAS and LAPACK): elasticBeamColumn elements with consistent mass, the
    root fixed, the tip load from the same force samples (Path series), BandSPD,
    Linear with -factorOnce, Newmark 0.5/0.25, one analyze call, a tip recorder.
    """
    try:
        import openseespy.opensees as ops
    except Exception:  # noqa: BLE001 - missing package or missing BLAS/LAPACK libraries
        return None
    xs = beam.node_positions()
    dt = float(times[1] - times[0])
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i, x in enumerate(xs):
        ops.node(i + 1, float(x), 0.0)
    ops.fix(1, 1, 1, 1)
    ops.geomTransf("Linear", 1)
    for i in range(len(xs) - 1):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, beam.area, beam.youngs_modulus,
                    beam.second_moment, 1, "-mass", beam.density * beam.area, "-cMass")
    ops.timeSeries("Path", 1, "-dt", dt, "-values", *np.asarray(force, float).tolist())
    ops.pattern("Plain", 1, 1)
    ops.load(len(xs), 0.0, 1.0, 0.0)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandSPD")
    ops.algorithm("Linear", "-factorOnce")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "tip.out")
        ops.recorder("Node", "-file", path, "-precision", 17, "-node", len(xs), "-dof", 2,
                     "disp")
        ops.analyze(times.size - 1, dt)
        ops.wipe()  # flushes the recorder
        tip = np.loadtxt(path)
    return np.concatenate([[0.0], tip])


def exact_tip(model, times, modes: int) -> np.ndarray:
    """The exact (modal closed-form) tip history on the ``modes`` lowest modes."""
    projected, _ = model.modal(modes)
    return simulate(projected, {"F_tip": PULSE}, float(times[-1]), float(times[1] - times[0]),
                    method="exact").output("tip_y")



def _f1_error(model, beam: Beam) -> float:
    """f1 of the FE model against the analytic cantilever value, relative."""
    f1 = model.modes(4).natural_frequencies_hz
    analytic = beam.analytic_frequencies(1)[0]
    return float(f1[np.argmin(np.abs(f1 - analytic))] / analytic - 1.0)


def bound_seconds(model, steps: int) -> float:
    """Time of ``steps`` LAPACK dpbtrs solves with the effective stiffness (s)."""
    a0 = newmark_coefficients(DT)[0]
    mass, _, stiffness, _ = model_csr(model)
    width = bandwidth(mass, stiffness)
    factor, _ = dpbtrf(_band(a0 * mass + stiffness, width))
    x = np.zeros(model.n_dof)

    def solves():
        for _ in range(steps):
            dpbtrs(factor, x, overwrite_b=1)

    return best_of(solves, 3)[0]


def sparse_model(elements: int):
    """The cantilever's LinearModel kept sparse (the reference mesh is too big for dense)."""
    beam = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, elements)
    parts = beam.frame().assemble()
    from resvib import LinearModel

    return LinearModel(parts.M, parts.C, parts.K, B0=parts.B0.toarray(),
                       input_names=parts.input_names,
                       output_matrix=parts.output_matrix.toarray(),
                       output_names=parts.output_names, name=f"cantilever {elements} elements")


def bench_size(elements: int, times, force, fine: np.ndarray) -> np.ndarray:
    """Time and check one mesh against the bound, the baselines and the references."""
    beam = BEAMS[elements]
    model = beam.linear_model()
    n = model.n_dof
    row = _tip(model)
    t_setup, _ = best_of(lambda: newmark(model, {"F_tip": PULSE}, times[:2]), 1)
    # interleaved rounds, best of each: the machine is shared, its load drifts
    t_resvib = t_minimal = float("inf")
    for _ in range(3):
        seconds, response = best_of(lambda: newmark(model, {"F_tip": PULSE}, times), 1)
        t_resvib = min(t_resvib, seconds)
        seconds, (q_min, _) = best_of(
            lambda: minimal_newmark(model, TipLoad(model, force), times), 1)
        t_minimal = min(t_minimal, seconds)
    tip = response.output("tip_y")
    t_bound = bound_seconds(model, STEPS)
    reference = extended_newmark(model, force, times, row)
    scale = np.max(np.abs(reference))
    err_resvib = float(np.max(np.abs(tip - reference)) / scale)
    err_minimal = float(np.max(np.abs(q_min @ row - reference)) / scale)
    exact = exact_tip(model, times, 96)
    in_time = float(np.max(np.abs(reference - exact)) / scale)
    mesh = float(np.max(np.abs(exact - fine)) / scale)
    us = 1e6 / STEPS
    print(f"Newmark, {elements}-element cantilever ({n} DOF), {STEPS} steps of "
          f"{DT * 1e3:g} ms, identical problem (from rest, smooth 1 N tip bump)")
    print(f"  bound     LAPACK dpbtrs alone                {t_bound:8.3f} s "
          f"({t_bound * us:6.1f} us/step)")
    print(f"  baseline  minimal NumPy/SciPy loop           {t_minimal:8.3f} s "
          f"({t_minimal * us:6.1f} us/step)   vs extended precision {err_minimal:.1e}")
    print(f"  candidate resvib newmark                     {t_resvib:8.3f} s "
          f"({t_resvib * us:6.1f} us/step)   vs extended precision {err_resvib:.1e} "
          f"(limit 3e-8); set-up once per model and step {t_setup:.3f} s")
    print(f"  resvib: {t_minimal / t_resvib:5.2f}x the speed of the minimal loop (target >= "
          f"1/1.5), {t_resvib / t_bound:4.1f}x the time of the dpbtrs bound")
    print(f"  discretisation in time: the scheme's tip history vs the exact response of "
          f"this mesh (96 modes) {in_time:.1e} (modes of 0.1-1 kHz dephase at this dt)")
    f1 = _f1_error(model, beam)
    print(f"  discretisation in space: exact responses of this mesh and of {FINE} elements "
          f"differ {mesh:.1e}; f1 of this mesh / analytic - 1 = {f1:.1e}")
    record("beam", f"newmark {n} DOF vs minimal loop", baseline_s=t_minimal,
           candidate_s=t_resvib, ratio=t_minimal / t_resvib, target=">= 0.667",
           agreement={"resvib vs extended precision": err_resvib,
                      "minimal loop vs extended precision": err_minimal,
                      "limit": 3e-8},
           bound={"dpbtrs alone s": t_bound, "candidate / bound": t_resvib / t_bound},
           us_per_step=t_resvib * us, dof=n, setup_s=t_setup)
    record("beam", f"newmark {n} DOF discretisation", agreement={
        "Newmark vs exact time response of the mesh (96 modes)": in_time,
        f"exact response of the mesh vs of {FINE} elements (96 modes)": mesh,
        "f1 / analytic - 1": f1})
    assert err_resvib < 3e-8, err_resvib
    t_ops, tip_ops = best_of(lambda: opensees_newmark(beam, force, times), 1)
    if tip_ops is None:
        print("  OpenSeesPy: not importable here, so not timed (pip install resvib[bench]; "
              "target: resvib >= 5x faster at 300 DOF, >= 3x at 3,000)")
        record("beam", f"newmark {n} DOF vs OpenSeesPy", skipped="openseespy not importable")
        return t_resvib, None
    err_ops = float(np.max(np.abs(tip_ops - reference)) / scale)
    pair = float(np.max(np.abs(tip_ops - tip)) / scale)
    target = 5.0 if elements == 100 else 3.0
    ratio = t_ops / (t_resvib + t_setup)  # OpenSees' time includes its model and factor
    print(f"  baseline  OpenSeesPy factorOnce             {t_ops:8.3f} s "
          f"({t_ops * us:6.1f} us/step)   vs extended precision {err_ops:.1e}")
    print(f"  resvib (with its set-up) vs OpenSeesPy: {ratio:5.2f}x faster (target >= {target:g}x: "
          f"{'PASS' if ratio >= target else 'FAIL'}), histories differ {pair:.1e} "
          f"(= OpenSees' own round-off {err_ops:.1e}; limit max(1e-7, 3x that))")
    record("beam", f"newmark {n} DOF vs OpenSeesPy", baseline_s=t_ops,
           candidate_s=t_resvib + t_setup,
           ratio=ratio, target=f">= {target:g}",
           agreement={"resvib vs OpenSeesPy": pair,
                      "OpenSeesPy vs extended precision": err_ops,
                      "resvib vs extended precision": err_resvib},
           us_per_step_opensees=t_ops * us)
    assert pair < max(1e-7, 3 * err_ops), pair
    return t_resvib, t_ops


def main() -> None:
    """Run the beam benchmark at both sizes and print timings, ratios and agreements."""
    times = time_grid(STEPS * DT, DT)
    force = np.asarray(PULSE(times), dtype=float)
    fine_model = sparse_model(FINE)
    fine = exact_tip(fine_model, times, 96)
    f1 = _f1_error(fine_model, Beam(68e9, 2800, 0.504, 0.0254, 0.0008, FINE))
    print(f"mesh reference: {FINE} elements ({fine_model.n_dof} DOF, sparse), exact response on "
          f"96 modes; its f1 / analytic - 1 = {f1:.1e} (float64 assembly round-off grows "
          "with the mesh: the finer mesh is not the more accurate one for the low modes)")
    record("beam", "mesh reference", elements=FINE, f1_error=f1)
    timings = {e: bench_size(e, times, force, fine) for e in ELEMENTS}
    small, large = (timings[e] for e in ELEMENTS)
    if small[1] is not None and large[1] is not None:
        growth = large[0] / small[0], large[1] / small[1]
        print(f"  growth 300 -> 3,000 DOF: resvib {growth[0]:.1f}x, OpenSeesPy {growth[1]:.1f}x "
              "the time (10x the DOFs)")
        record("beam", "growth 300 -> 3000 DOF", resvib=growth[0], opensees=growth[1])


if __name__ == "__main__":
    main()
