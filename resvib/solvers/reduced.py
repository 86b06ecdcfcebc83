"""The reduced time-varying solver: M(t), C(t), K(t) and f(t) on a basis over the path.

A machine moving along a commanded path has matrices that change with the commanded
state only (:mod:`resvib.solvers.varying`), smoothly between the breaks of the motion.
:func:`newmark_reduced` projects them onto a fixed basis V (n x r), q = V p,

    V^T M V p'' + V^T C V p' + V^T K V p = V^T f,

evaluates the system only at anchors (a few per piece of the path between two breaks,
both ends included with their one-sided limits), interpolates the small projected
matrices, the projected load and the outputs' linear maps with a cubic spline in time
on each piece (exact for the cubic dependence of a trapezoid's rates and loads on time,
fourth order otherwise) and steps p with the Newmark rule of
:func:`resvib.solvers.varying.newmark_varying` (average acceleration, the grid split at
the breaks, q'' re-equilibrated with the right limits there). The full system is
evaluated at the anchors instead of at every step, and each step solves r equations
instead of n.

:func:`path_basis` is the basis: not modes followed by index (the frozen modes of a
robot veer along a path), but the span of the lowest modes at several states along the
path and of the static response to the load there, made M-orthonormal at the last state.
Its columns come in groups (the static vectors, then mode 1 of every state, mode 2 of
every state, ...), so that the leading columns are the basis of fewer modes: stepping a
smaller leading basis beside the whole one (``sizes``) is the convergence check in the
number of basis vectors, at the cost of the small steps only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse
from scipy.interpolate import make_interp_spline

from ..errors import ResvibError, check_count, check_memory, check_positive
from ..matrices import symmetric_factor
from ..modes import dense_modes, shift_invert_modes
from .newmark import newmark_coefficients, newmark_update
from .varying import TimeVaryingSystem, split_grid

__all__ = ["PathBasis", "ReducedResponse", "ReducedRun", "newmark_reduced", "path_basis"]

#: Up to this many coordinates the modes come from a dense eigensolver.
_DENSE = 300

#: A candidate vector whose part outside the basis so far is below this fraction of its
#: M-norm adds nothing new and is dropped.
_DEPENDENT = 1e-8


@dataclass(frozen=True)
class PathBasis:
    """An M-orthonormal basis over a path (:func:`path_basis`).

    Attributes
    ----------
    vectors : ndarray, shape (n, r)
        The basis, M-orthonormal at the last state sampled (SI coordinates per unit
        modal coordinate).
    groups : tuple of int
        Columns after each group: the static vectors, then modes 1 ... k of every state,
        for k = 1 ... ``modes`` (the last entry is r).
    frequencies : ndarray, shape (states, modes)
        The undamped frequencies of the modes taken at each state, Hz.
    """

    vectors: np.ndarray
    groups: tuple[int, ...]
    frequencies: np.ndarray

    @property
    def size(self) -> int:
        """Number of basis vectors r."""
        return int(self.vectors.shape[1])


@dataclass(frozen=True, eq=False)
class ReducedResponse:
    """One reduced run (:func:`newmark_reduced`) on the leading ``size`` basis vectors.

    Attributes
    ----------
    time : ndarray, shape (N,)
        The grid, split at the breaks, s.
    p, pd, pdd : ndarray, shape (N, size)
        Modal coordinates and their rates (q = V[:, :size] p), SI.
    outputs : ndarray, shape (N, k)
        The outputs at every sample (zero columns without ``outputs``), SI.
    on_grid, at_break : ndarray of bool, shape (N,)
        As in :class:`~resvib.solvers.varying.SteppedResponse`.
    size : int
        Basis vectors used.
    factorizations : int
        Effective stiffness matrices (size x size) inverted: one a step where the system
        moves, one a step length where it is at rest.
    """

    time: np.ndarray
    p: np.ndarray
    pd: np.ndarray
    pdd: np.ndarray
    outputs: np.ndarray
    on_grid: np.ndarray
    at_break: np.ndarray
    size: int
    factorizations: int


def _symmetric(matrix):
    return 0.5 * (matrix + matrix.T)


def _lowest_modes(stiffness, mass, count: int):
    """The ``count`` lowest (omega^2 in 1/s^2, shapes) of (K_sym, M_sym) by the house's
    eigensolvers (:func:`resvib.modes.dense_modes` up to :data:`_DENSE` coordinates,
    :func:`resvib.modes.shift_invert_modes` above), and the solve b -> K_sym^-1 b."""
    k, m = _symmetric(stiffness), _symmetric(mass)
    if k.shape[0] <= _DENSE:
        k, m = (x.toarray() if scipy.sparse.issparse(x) else np.asarray(x) for x in (k, m))
        values, vectors = dense_modes(k, m)
        return values[:count], vectors[:, :count], lambda b: np.linalg.solve(k, b)
    try:
        lu, negative = symmetric_factor(scipy.sparse.csc_matrix(k))
    except RuntimeError:  # singular: the modal analysis shifts; no K^-1 for the statics
        lu, negative = None, None
    values, vectors = shift_invert_modes(k, m, count,
                                         stiffness_factor=lu if negative == 0 else None)
    return values, vectors, None if lu is None else lu.solve


def path_basis(system: TimeVaryingSystem, times: Sequence[float], modes: int, *,
               loads: bool = True) -> PathBasis:
    """The basis of :func:`newmark_reduced` over states along a path.

    At every time of ``times`` (right limits) the lowest ``modes`` undamped modes of the
    symmetric parts of K and M and, with ``loads``, the static response K^-1 f to the
    load there; Gram-Schmidt (twice) in the mass matrix of the last time, in the order
    static vectors, mode 1 of every time, mode 2 of every time, ..., a vector that adds
    less than 1e-8 of its norm dropped.

    Parameters
    ----------
    system : TimeVaryingSystem
        ``n_dof``, ``matrices(time, side)`` and ``load(time, side)`` (SI).
    times : sequence of float
        Where along the run the states are sampled, s.
    modes : int
        Modes taken at each time (>= 1).
    loads : bool
        Add the static responses to the loads.

    Returns
    -------
    PathBasis
    """
    modes = check_count("modes", modes)
    times = [float(t) for t in times]
    if not times:
        raise ResvibError("times = []: sample at least one state along the path")
    n = int(system.n_dof)
    if modes > n:
        raise ResvibError(f"modes = {modes}: the system has {n} coordinates")
    statics, shapes, frequencies = [], [], []
    solved: dict = {}  # the same matrices (a system held constant) are solved once
    for t in times:
        mass, _, stiffness = system.matrices(t, 1)
        key = (id(mass), id(stiffness))
        if key not in solved:
            solved = {key: _lowest_modes(stiffness, mass, modes)}
        values, vectors, solve = solved[key]
        shapes.append(vectors)
        frequencies.append(np.sqrt(np.abs(values)) * np.sign(values) / (2 * np.pi))
        if loads:
            f = np.asarray(system.load(t, 1), dtype=float)
            if np.any(f):
                try:
                    if solve is None:
                        raise np.linalg.LinAlgError("singular")
                    statics.append(np.asarray(solve(f)).ravel())
                except np.linalg.LinAlgError:
                    raise ResvibError(f"K at t = {t:g} s is singular (a rigid-body mode): "
                                      "the static response to the load needs K^-1; give "
                                      "loads=False") from None
    weight = _symmetric(mass)  # the mass matrix of the last time (the loop's last)
    groups_in = [statics] + [[s[:, i] for s in shapes] for i in range(modes)]
    basis = np.zeros((n, sum(len(g) for g in groups_in)))
    size, groups = 0, []
    for group in groups_in:
        for x in group:
            norm0 = float(np.sqrt(abs(x @ (weight @ x))))
            if norm0 == 0.0:
                continue
            x = x / norm0
            for _ in range(2):  # twice is enough (Kahan-Parlett)
                x = x - basis[:, :size] @ (basis[:, :size].T @ (weight @ x))
            norm = float(np.sqrt(abs(x @ (weight @ x))))
            if norm > _DEPENDENT:
                basis[:, size] = x / norm
                size += 1
        groups.append(size)
    return PathBasis(basis[:, :size].copy(), tuple(groups), np.array(frequencies))


def _pieces(times: np.ndarray, at_break: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) sample indices of the pieces between breaks (both ends shared)."""
    edges = [0, *np.flatnonzero(at_break[1:-1]) + 1, times.size - 1]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


@dataclass(frozen=True, eq=False)
class ReducedRun:
    """What :func:`newmark_reduced` returns.

    Attributes
    ----------
    responses : list of ReducedResponse
        One per basis size asked for, in that order.
    coarse : ReducedResponse
        The whole basis interpolated through every other anchor only: the check of the
        interpolation in time.
    anchors : int
        Evaluations of the full system (one per anchor; both sides at a break).
    """

    responses: list
    coarse: ReducedResponse
    anchors: int


def newmark_reduced(system: TimeVaryingSystem, basis: np.ndarray, timepts, *,
                    breaks: Sequence[float], anchor_step: float,
                    outputs: Callable | None = None, sizes: Sequence[int] | None = None,
                    gamma: float = 0.0) -> ReducedRun:
    """Newmark's method on the projection of a time-varying system (module notes).

    Parameters
    ----------
    system : TimeVaryingSystem
        ``n_dof``, ``matrices(time, side)`` and ``load(time, side)`` (SI), smooth in
        time between ``breaks``.
    basis : ndarray, shape (n, r)
        The basis V (:attr:`PathBasis.vectors`), SI coordinates per modal coordinate.
    timepts : array_like, shape (N,)
        Uniform increasing times, s.
    breaks : sequence of float
        Times where the matrices or the load jump (s): the grid is split there, each
        piece interpolated on its own.
    anchor_step : float
        Longest time between two anchors of a piece, s. A piece has at least seven
        (an odd number, so that every other one, the coarse check, is a cubic spline
        through four or more); a piece whose two ends and middle give the same
        projection is held constant (a machine at rest).
    outputs : callable, optional
        ``outputs(time, side) -> (offset, rows)``: the outputs as linear maps,
        y = offset + rows[0] q + rows[1] q' + rows[2] q'' with offset (k,) and rows
        (3, k, n), SI; interpolated as the matrices are.
    sizes : sequence of int, optional
        Leading basis sizes to step, each in 1 ... r (default r alone).
    gamma : float
        Newmark's amplitude decay factor (dimensionless), >= 0 (0: average acceleration).

    Returns
    -------
    ReducedRun
    """
    basis = np.asarray(basis, dtype=float)
    n, r = basis.shape
    if n != int(system.n_dof):
        raise ResvibError(f"basis has {n} rows: the system has {system.n_dof} coordinates")
    anchor_step = check_positive("anchor_step", anchor_step)
    sizes = [r] if sizes is None else [check_count("sizes", s) for s in sizes]
    if any(s > r for s in sizes):
        raise ResvibError(f"sizes = {sizes}: at most the basis' {r} vectors")
    times, on_grid, at_break = split_grid(timepts, list(breaks))
    count = 0

    def projected(t: float, side: int) -> np.ndarray:
        nonlocal count
        count += 1
        m, c, k = system.matrices(t, side)
        f = np.asarray(system.load(t, side), dtype=float)
        parts = [basis.T @ (x @ basis) for x in (m, c, k)] + [basis.T @ f]
        if outputs is not None:
            offset, rows = outputs(t, side)
            parts += [np.asarray(offset, dtype=float), np.asarray(rows) @ basis]
        return np.concatenate([np.ravel(x) for x in parts])

    fine, coarse = [], []  # per piece: the data at its samples (the ends one-sided)
    moving = 0  # samples of the pieces that move: the interpolated data held
    for first, last in _pieces(times, at_break):
        t0, t1 = float(times[first]), float(times[last])
        half = max(4, int(np.ceil((t1 - t0) / (2 * anchor_step) - 1e-9)) + 1)
        knots = np.linspace(t0, t1, 2 * half - 1)
        ends = projected(t0, 1), projected(t1, -1)
        middle = projected(float(knots[half - 1]), 1)
        if np.array_equal(ends[0], ends[1]) and np.array_equal(ends[0], middle):
            fine.append((first, last, ends[0][None]))  # nothing changes (at rest)
            coarse.append(fine[-1])
            continue
        moving += last - first + 1
        check_memory(16.0 * moving * ends[0].size, f"the reduced run's interpolated "
                     f"matrices, load and outputs: {moving} samples x {ends[0].size} values, "
                     "twice (the coarse check)")
        data = np.array([ends[0], *(middle if i == half - 1 else projected(float(t), 1)
                                    for i, t in enumerate(knots[1:-1], start=1)), ends[1]])
        for target, every in ((fine, 1), (coarse, 2)):
            spline = make_interp_spline(knots[::every], data[::every], k=3)
            values = spline(times[first:last + 1])
            values[0], values[-1] = data[0], data[-1]
            target.append((first, last, values))
    k_out = 0
    if outputs is not None:
        k_out = (fine[0][2].shape[1] - 3 * r * r - r) // (1 + 3 * r)
    responses = [_step(times, on_grid, at_break, fine, r, size, k_out, gamma)
                 for size in sizes]
    if all(a is b for a, b in zip(fine, coarse, strict=True)) and r in sizes:
        return ReducedRun(responses, responses[sizes.index(r)], count)  # all at rest
    return ReducedRun(responses, _step(times, on_grid, at_break, coarse, r, r, k_out, gamma),
                      count)


def _step(times, on_grid, at_break, pieces, r: int, size: int, k_out: int,
          gamma: float) -> ReducedResponse:
    """Step the leading ``size`` coordinates through the interpolated pieces."""
    rr, at = r * r, 3 * r * r + r

    def unpack(block):  # rows of data -> M, C, K (rows, size, size) and f (rows, size)
        m, c, k = (block[:, i * rr:(i + 1) * rr].reshape(-1, r, r)[:, :size, :size]
                   for i in range(3))
        return m, c, k, block[:, 3 * rr:3 * rr + size]

    def observe(block, span):  # the outputs at the samples ``span`` from rows of data
        rows = block[:, at + k_out:].reshape(-1, 3, k_out, r)[..., :size]
        return block[:, at:at + k_out] + sum(
            np.einsum("skr,sr->sk", rows[:, d], out[d][span]) for d in range(3))

    out = [np.zeros((times.size, size)) for _ in range(3)]
    y = np.zeros((times.size, k_out))
    p, pd = np.zeros(size), np.zeros(size)
    inverted = 0
    for index, (first, last, values) in enumerate(pieces):
        m, c, k, f = unpack(values)
        pdd = np.linalg.solve(m[0], f[0] - c[0] @ pd - k[0] @ p)  # right limits
        out[0][first], out[1][first], out[2][first] = p, pd, pdd
        # the step lengths (those at a break differ) and each step's Newmark constants
        lengths, which = np.unique(np.diff(times[first:last + 1]), return_inverse=True)
        coefficients = [newmark_coefficients(float(h), gamma) for h in lengths]
        a0, a1 = (np.array([c_[i] for c_ in coefficients])[:, None, None] for i in (0, 1))
        held = len(values) == 1  # at rest: one row for the whole piece, one inverse a length
        inverse = np.linalg.inv(a0 * m + a1 * c + k if held else
                                a0[which] * m[1:] + a1[which] * c[1:] + k[1:])
        inverted += inverse.shape[0]
        for step, length in enumerate(which):
            i, j = first + step + 1, 0 if held else step + 1
            p, pd, pdd = newmark_update(coefficients[length],
                                        inverse[length if held else step].__matmul__, m[j],
                                        c[j], p, pd, pdd, f[j])
            out[0][i], out[1][i], out[2][i] = p, pd, pdd
        if k_out:  # a break's sample is the next piece's first (re-equilibrated)
            stop = last + 1 if index == len(pieces) - 1 else last
            span = slice(first, stop)
            y[span] = observe(np.broadcast_to(values, (stop - first, values.shape[1]))
                              if held else values[:stop - first], span)
    return ReducedResponse(times, *out, y, on_grid, at_break, size, inverted)
