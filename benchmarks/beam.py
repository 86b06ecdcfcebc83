"""Beam benchmark: 100-element cantilever (300 DOF), 10,000 Newmark steps.

resvib's Newmark (effective stiffness factored once, banded Cholesky, one banded solve
per step) against a dense (Cholesky) solve per step of the same recursion, timed in the
same run,
and against OpenSeesPy (elasticBeamColumn, consistent mass, Newmark 0.5/0.25, same step)
when ``openseespy`` is importable. The results must agree to 1e-7 relative.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from resvib import Beam
from resvib.signals import PiecewisePolynomial, forcing, input_signals, time_grid
from resvib.solvers.stepping import newmark, newmark_coefficients, newmark_update

from .timing import best_of

__all__ = ["main", "dense_newmark", "opensees_newmark"]

ELEMENTS = 100
STEPS = 10_000
DT = 1e-4  # s
BEAM = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, ELEMENTS, name="benchmark cantilever")
#: 1 N at the tip for the first millisecond, then free vibration
PULSE = PiecewisePolynomial([0.0, 1e-3, 2e-3], [[1.0], [0.0]])


def dense_newmark(model, inputs, times, gamma: float = 0.0) -> np.ndarray:
    """The same Newmark recursion, the effective stiffness factored and solved every step.

    The baseline of a naive implementation: ``scipy.linalg.cho_factor`` on the dense
    a0 M + a1 C + K at every step, then resvib's own step (:func:`newmark_update`).
    """
    coefficients = newmark_coefficients(float(times[1] - times[0]), gamma)
    a0, a1 = coefficients[:2]
    mass, damping, stiffness = model.M, model.C, model.K
    u = forcing(model, input_signals(model, inputs), times)
    keff = a0 * mass + a1 * damping + stiffness

    def solve(rhs):
        factor = scipy.linalg.cho_factor(keff, check_finite=False)
        return scipy.linalg.cho_solve(factor, rhs, check_finite=False)

    n = model.n_dof
    q = np.zeros((times.size, n))
    q_n, qd_n = np.zeros(n), np.zeros(n)
    qdd_n = np.linalg.solve(mass, u[0] - damping @ qd_n - stiffness @ q_n)
    for k in range(1, times.size):
        q_n, qd_n, qdd_n = newmark_update(coefficients, solve, mass, damping, q_n, qd_n, qdd_n,
                                          u[k])
        q[k] = q_n
    return q


def opensees_newmark(beam: Beam, times) -> np.ndarray | None:
    """Tip displacement history from OpenSeesPy, or None if it is not importable.

    Not exercised where openseespy is missing; it mirrors the resvib model:
    elasticBeamColumn elements with consistent mass (``-cMass``), the root node fixed,
    a tip load pattern from the same force samples, Newmark 0.5/0.25, same step.
    """
    try:
        import openseespy.opensees as ops
    except Exception:  # noqa: BLE001 - missing package or missing BLAS/LAPACK libraries
        return None
    xs = beam.node_positions()
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i, x in enumerate(xs):
        ops.node(i + 1, float(x), 0.0)
    ops.fix(1, 1, 1, 1)
    ops.geomTransf("Linear", 1)
    mass_per_length = beam.density * beam.area
    for i in range(len(xs) - 1):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, beam.area, beam.youngs_modulus,
                    beam.second_moment, 1, "-mass", mass_per_length, "-cMass")
    values = np.asarray(PULSE(times), dtype=float)  # the load samples resvib uses
    ops.timeSeries("Path", 1, "-dt", float(times[1] - times[0]), "-values", *values.tolist())
    ops.pattern("Plain", 1, 1)
    ops.load(len(xs), 0.0, 1.0, 0.0)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("BandSPD")
    ops.test("NormDispIncr", 1e-14, 10)
    ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    tip = np.zeros(times.size)
    for k in range(1, times.size):
        ops.analyze(1, float(times[1] - times[0]))
        tip[k] = ops.nodeDisp(len(xs), 2)
    return tip




def main() -> None:
    """Run the beam benchmark and print the timings, speed-ups and agreement."""
    model = BEAM.linear_model()
    times = time_grid(STEPS * DT, DT)
    assert times.size == STEPS + 1 and model.n_dof == 3 * ELEMENTS
    row = model.output_matrix[model.output_index("tip_y")]
    t_resvib, response = best_of(lambda: newmark(model, {"F_tip": PULSE}, times), 3)
    tip = response.q @ row
    t_dense, q_dense = best_of(lambda: dense_newmark(model, {"F_tip": PULSE}, times), 1)
    tip_dense = q_dense @ row
    scale = np.abs(tip_dense).max()
    error = np.abs(tip - tip_dense).max() / scale
    print(f"Newmark on a {ELEMENTS}-element cantilever ({model.n_dof} DOF), {STEPS} steps "
          f"of {DT * 1e3:g} ms")
    print(f"  baseline  dense solve per step            {t_dense:9.3f} s")
    print(f"  candidate resvib newmark (banded Cholesky) {t_resvib:9.3f} s   speed-up "
          f"{t_dense / t_resvib:7.1f}x   max relative difference {error:.1e} (limit 1e-7)")
    assert error < 1e-7, error
    t_ops, tip_ops = best_of(lambda: opensees_newmark(BEAM, times), 1)
    if tip_ops is None:
        print("  OpenSeesPy: not importable here, so not timed (target: resvib >= 5x faster)")
    else:
        ops_error = np.abs(tip - tip_ops).max() / scale
        print(f"  OpenSeesPy elasticBeamColumn Newmark      {t_ops:9.3f} s   speed-up "
              f"{t_ops / t_resvib:7.1f}x (target >= 5x)   max relative difference "
              f"{ops_error:.1e}")


if __name__ == "__main__":
    main()
