"""The reduced time-varying solver (resvib.solvers.reduced) against the full one.

A chain whose stiffness changes smoothly along a run and whose load jumps at the breaks
of a trapezoidal move: on a complete basis the reduced run is the full Newmark run up to
the interpolation of its matrices, which converges at fourth order in the anchor spacing
(and is exact where the matrices are constant); on fewer modes it converges with the basis.
The robot's reduced pose-updated move agrees with the full one and reports its checks.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from resvib import ResvibError, ResvibWarning
from resvib.design import pose_updated
from resvib.design.pose_updated import pose_updated_move
from resvib.solvers.reduced import newmark_reduced, path_basis
from resvib.solvers.varying import newmark_varying
from tests.test_frame3d_motion import STOP, THESIS_TRAVEL, coarse_robot

N = 12
BREAKS = (0.3, 0.7)


class _Chain:
    """n masses in a chain, the springs stiffened along the run, pushed at its base."""

    n_dof = N

    def __init__(self, varying: bool = True) -> None:
        self.varying = varying
        k = 4.0e4 * (1.0 + 0.1 * np.arange(N))
        stiffness = np.diag(k + np.append(k[1:], 0.0))
        stiffness -= np.diag(k[1:], 1) + np.diag(k[1:], -1)
        self.k0, self.m0 = stiffness, np.diag(1.0 + 0.05 * np.arange(N))
        self.calls = 0

    def _scale(self, t: float) -> float:
        return 1.0 + 0.3 * np.sin(2.0 * t) * self.varying

    def matrices(self, t: float, side: int):
        self.calls += 1
        k = self._scale(t) * self.k0
        return self.m0, 2e-4 * k, k

    def load(self, t: float, side: int) -> np.ndarray:
        before = t < BREAKS[0] or (t == BREAKS[0] and side < 0)
        moving = t < BREAKS[1] or (t == BREAKS[1] and side < 0)
        acceleration = 1.0 if before else (-0.75 if moving else 0.0)
        return -acceleration * np.diag(self.m0)


def _outputs(t: float, side: int):
    last = np.eye(N)[-1]
    return np.zeros(1), np.array([[last], [0 * last], [0 * last]])


def _full(system, times):
    return newmark_varying(system, times, breaks=list(BREAKS))


def _reduced(system, basis, times, step, sizes=None):
    return newmark_reduced(system, basis, times, breaks=list(BREAKS), anchor_step=step,
                           outputs=_outputs, sizes=sizes)


TIMES = np.linspace(0.0, 1.2, 481)


def test_a_complete_basis_converges_to_the_full_run_at_fourth_order_in_the_anchors():
    system = _Chain()
    full = _full(system, TIMES)
    basis = path_basis(system, [0.0, 0.5, 1.0], N).vectors
    assert basis.shape == (N, N)
    errors = []
    for step in (0.05, 0.025, 0.0125):  # a piece has 7 anchors at least
        run = _reduced(system, basis, TIMES, step)
        whole = run.responses[0]
        np.testing.assert_array_equal(whole.time, full.time)
        q = whole.p @ basis.T
        errors.append(np.max(np.abs(q - full.q)) / np.max(np.abs(full.q)))
        # the outputs are the rows' interpolation: here exactly q of the last mass
        np.testing.assert_allclose(whole.outputs[:, 0], q[:, -1], rtol=0, atol=1e-15)
    assert errors[0] < 1e-5
    assert errors[0] / errors[1] > 8 and errors[1] / errors[2] > 8  # 2^4 = 16
    assert run.anchors < 0.2 * system.calls  # the full run evaluated every step


def test_constant_matrices_and_a_jumping_load_are_the_full_run_to_round_off():
    system = _Chain(varying=False)
    full = _full(system, TIMES)
    basis = path_basis(system, [0.0], N).vectors
    run = _reduced(system, basis, TIMES, 0.2)
    q = run.responses[0].p @ basis.T
    assert np.max(np.abs(q - full.q)) < 1e-10 * np.max(np.abs(full.q))
    qdd = run.responses[0].pdd @ basis.T  # the right limits at the breaks, re-equilibrated
    assert np.max(np.abs(qdd - full.qdd)) < 1e-9 * np.max(np.abs(full.qdd))
    # every piece is constant here (the load jumps only at the breaks): three evaluations
    # each (its ends and middle), no more
    assert run.anchors == 3 * 3


def test_the_basis_converges_with_its_modes_and_its_leading_columns_are_a_smaller_basis():
    system = _Chain()
    full = _full(system, TIMES)
    basis = path_basis(system, [0.0, 0.6, 1.2], 6)
    # K(t) = s(t) K0 and f along diag(M): the static responses are one vector
    assert basis.groups[0] == 1 and basis.groups[-1] == basis.size <= 1 + 18
    assert np.all(np.diff(basis.frequencies[:, :6], axis=1) > 0)
    v = basis.vectors
    np.testing.assert_allclose(v.T @ system.m0 @ v, np.eye(basis.size), atol=1e-12)
    sizes = [basis.groups[k] for k in (1, 3, 6)]
    run = _reduced(system, v, TIMES, 0.025, sizes=sizes)
    errors = [np.max(np.abs(r.p @ v[:, :r.size].T - full.q)) for r in run.responses]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3 * np.max(np.abs(full.q))


def test_bad_arguments_are_refused_by_name():
    system = _Chain()
    basis = path_basis(system, [0.0], 3).vectors
    with pytest.raises(ResvibError, match="basis has 11 rows"):
        newmark_reduced(system, basis[:-1], TIMES, breaks=[], anchor_step=0.1)
    with pytest.raises(ResvibError, match="sizes = .*at most the basis"):
        newmark_reduced(system, basis, TIMES, breaks=[], anchor_step=0.1, sizes=[99])
    with pytest.raises(ResvibError, match="anchor_step"):
        newmark_reduced(system, basis, TIMES, breaks=[], anchor_step=0.0)
    with pytest.raises(ResvibError, match="modes = 13: the system has 12"):
        path_basis(system, [0.0], 13)
    with pytest.raises(ResvibError, match="times = \\[\\]"):
        path_basis(system, [], 3)


def test_the_reduced_robot_move_agrees_with_the_full_one_and_reports_its_checks(monkeypatch):
    frame = coarse_robot()
    start = STOP - THESIS_TRAVEL / 6
    options = {"t_res": 0.3, "dt": 0.005}
    full = pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.5]", solution="full",
                             **options)
    reduced = pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.5]", **options)
    for a, b in ((reduced.updated, full.updated), (reduced.frozen, full.frozen)):
        assert abs(a.rms_acceleration / b.rms_acceleration - 1) < 2e-3
        np.testing.assert_array_equal(a.time, b.time)
    check = reduced.checks[0]
    assert check.basis_change < 1e-3 and check.anchor_change < 1e-2
    out = reduced.to_dict()
    assert out["solution"] == "reduced" and full.to_dict()["solution"] == "full"
    assert out["updated"]["reduced"]["basis_vectors"] == check.size > check.half
    assert reduced.updated.check is check and full.updated.check is None
    assert "reduced: " in str(reduced) and "full solution" in str(full)
    with pytest.raises(ResvibError, match="update_every/split_breaks"):
        pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.5]", update_every=2, **options)
    with pytest.raises(ResvibError, match="solution = 'fast'"):
        pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.5]", solution="fast", **options)
    monkeypatch.setattr(pose_updated, "REDUCED_WARNING", 1e-300)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.5]", **options)
    assert any(issubclass(w.category, ResvibWarning) and "updated-full" in str(w.message)
               for w in caught)
