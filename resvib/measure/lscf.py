"""The least-squares complex-frequency method (LSCF): poles of a set of FRFs, order by order.

The FRFs ``H_o`` of a band ``[f1, f2]`` are fitted by a common-denominator model in the
z-domain (Guillaume, Verboven et al., 2003; the formulation of sdypy-ema and OpenModal)::

    H_o(w) ~ N_o(Z) / D(Z),   Z = exp(-i w dt),   dt = 1 / (2 f2),

with real polynomial coefficients, so that the band ``[0, f2]`` lies on the upper half of the
unit circle and the basis is nearly orthogonal whatever the order. The linear least-squares
problem ``min sum_o sum_k |N_o(Z_k) - H_o(w_k) D(Z_k)|^2`` has the normal matrices
``R = Re(G^H G)``, ``S_o = -Re(G^H diag(H_o) G)`` and ``T_o = Re(G^H diag|H_o|^2 G)`` (all
Toeplitz); eliminating the numerators leaves ``M = sum_o T_o - S_o^T R^-1 S_o`` for the
denominator, solved with its highest coefficient fixed to 1. The orders are nested: with
the Cholesky factor ``R = L L^T``, ``L``'s leading block is the factor of ``R``'s leading
block, so ``Q_o = L^-1 S_o`` is formed once and every order's ``M`` is a leading block of
``sum_o T_o`` minus a running sum of outer products of ``Q_o``'s rows. A continuous pole is
``p = -log(z_r) / dt`` for each root ``z_r`` of ``D``; its residue in each FRF comes from the
numerator (``N_o(z_r) / D'(z_r)``), the vector the stabilisation compares across orders.

Where the band is so narrow against ``f2`` that ``R`` loses rank at a high order, the orders
are cut where its Cholesky factor loses accuracy and a :class:`~resvib.errors.ResvibWarning`
says so, rather than returning poles of a singular system.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import ResvibError, ResvibWarning

__all__ = ["PoleSet", "lscf_poles"]

#: The reciprocal condition of ``R`` below which higher orders are not solved.
RCOND = 1e-10


@dataclass(frozen=True)
class PoleSet:
    """The poles of every model order, each with its vector (residues or mode shape).

    Attributes
    ----------
    orders : ndarray of int, shape (k,)
        The model orders (the number of complex-conjugate pole pairs the model can have).
    poles : list of ndarray of complex
        Per order, the poles with a positive imaginary part, rad/s (``-zeta w + i w_d``).
    vectors : list of ndarray of complex, shape (points, poles)
        Per order, each pole's vector: its residue in each FRF (or its mode shape at each
        channel), in the FRF's unit times rad/s.
    method : str
        The estimator (``"lscf"``, ``"era"``, ``"ssi-cov"``).
    band : (float, float)
        The band fitted, Hz.
    """

    orders: np.ndarray
    poles: list
    vectors: list
    method: str
    band: tuple[float, float]


def _toeplitz(c: np.ndarray, n: int) -> np.ndarray:
    """The Toeplitz matrix ``A[j, l] = c[j - l]`` for ``c`` indexed ``-n .. n``."""
    return scipy.linalg.toeplitz(c[n:], c[n::-1])


def lscf_poles(frequency, values, *, band: tuple[float, float], order: int) -> PoleSet:
    """The LSCF poles of a set of FRFs at every model order from 1 to ``order``.

    Parameters
    ----------
    frequency : ndarray, shape (n,)
        The frequency lines, Hz.
    values : ndarray of complex, shape (points, n)
        The FRFs, in any units (the poles do not depend on them).
    band : (float, float)
        The lines fitted, ``f1 <= f <= f2``, Hz (``f2`` maps to the half circle's end).
    order : int
        The highest model order: the denominator's degree is ``2 * order`` (sdypy-ema's
        ``pol_order_high``).

    Returns
    -------
    PoleSet
        Orders 1, 2, ... ``order`` (fewer where the basis lost rank, with a warning).

    Raises
    ------
    ResvibError
        If the band holds too few lines for the order.
    """
    f1, f2 = band
    inside = (frequency >= f1) & (frequency <= f2)
    lines = int(inside.sum())
    degree = 2 * order
    if lines < degree + 2:
        raise ResvibError(f"order = {order}: the band {f1:g}..{f2:g} Hz holds {lines} lines; "
                          f"an order of at most {(lines - 2) // 2} can be fitted")
    f = frequency[inside]
    h = values[:, inside]
    dt = 1.0 / (2.0 * f2)
    x = 2.0 * np.pi * f * dt
    shifts = np.arange(-degree, degree + 1)
    kernel = np.exp(1j * np.outer(x, shifts))                     # (lines, 2 degree + 1)
    r = _toeplitz(kernel.sum(axis=0).real, degree)
    t = _toeplitz(((h.real**2 + h.imag**2).sum(axis=0) @ kernel).real, degree)
    s = [_toeplitz(-(row @ kernel).real, degree) for row in h]
    low = np.linalg.cholesky(r)
    diagonal = np.abs(np.diag(low))
    usable = np.nonzero(diagonal**2 < RCOND * diagonal[0]**2)[0]
    top = degree if usable.size == 0 else int(usable[0]) - 1
    top -= top % 2
    if top < degree:
        warnings.warn(f"LSCF: the band {f1:g}..{f2:g} Hz is too narrow for the basis at "
                      f"orders above {top // 2} (R lost rank); order = {order} cut to "
                      f"{top // 2}", ResvibWarning, stacklevel=3)
        if top < 2:
            raise ResvibError(f"band = {f1:g}..{f2:g} Hz: too narrow for an LSCF fit; "
                              "widen it or start it lower")
    q = [scipy.linalg.solve_triangular(low[:top + 1, :top + 1], si[:top + 1, :top + 1],
                                       lower=True) for si in s]
    total_t = t[:top + 1, :top + 1]
    running = sum(np.outer(qo[0], qo[0]) for qo in q)
    orders, poles, vectors = [], [], []
    for d in range(2, top + 1, 2):
        for qo in q:
            running += np.outer(qo[d - 1], qo[d - 1]) + np.outer(qo[d], qo[d])
        m = total_t[:d + 1, :d + 1] - running[:d + 1, :d + 1]
        try:
            a = np.append(np.linalg.solve(m[:d, :d], -m[:d, d]), 1.0)
        except np.linalg.LinAlgError:
            continue
        roots = np.roots(a[::-1])
        roots = roots[np.abs(roots) > 0]
        p = -np.log(roots.astype(complex)) / dt
        keep = p.imag > 0
        p, z = p[keep], roots[keep]
        # numerators N_o = -R^-1 S_o a (leading blocks); residues N_o(z) / D'(z) -> in w
        numer = [-scipy.linalg.cho_solve((low[:d + 1, :d + 1], True), si[:d + 1, :d + 1] @ a)
                 for si in s]
        powers = z[None, :] ** np.arange(d + 1)[:, None]           # (d + 1, poles)
        dprime = (np.arange(1, d + 1) * a[1:]) @ powers[:-1]
        res = np.array([(n @ powers) for n in numer]) / dprime      # residue in z
        # near z_r, Z - z_r ~ -z_r dt (i w - p): the residue in i w is -res / (z_r dt)
        vectors.append(-res / (z * dt))
        orders.append(d // 2)
        poles.append(p)
    return PoleSet(np.array(orders, dtype=int), poles, vectors, "lscf", (float(f1), float(f2)))
