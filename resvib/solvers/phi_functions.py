"""The phi-functions phi_k(z) = sum_i z^i/(i+k)! and tables of exponentials e^(lambda t).

The building blocks of the closed forms of :mod:`resvib.solvers.modal` and
:mod:`resvib.solvers.sampled`: phi-functions evaluated stably near z = 0 and
:func:`exp_table`, the exponentials of a rate on a grid from two short tables. This room
imports NumPy only.
"""

from __future__ import annotations

import math
from math import factorial

import numpy as np

__all__ = ["EXP_RANGE", "exp_table", "phi", "phis"]

#: Largest |Re(lambda) t| of an exponential e^(lambda t) taken apart as a product of two
#: (e^600 ~ 1e260: the factors stay finite), dimensionless.
EXP_RANGE = 600.0


def phis(count: int, z: np.ndarray) -> list[np.ndarray]:
    """[phi_1(z), ..., phi_count(z)] with phi_k(z) = sum_{i>=0} z^i/(i+k)!, elementwise.

    For |z| >= 1 the recursion phi_k = (phi_{k-1} - 1/(k-1)!)/z from phi_0 = e^z is
    accurate; for |z| < 1 a Taylor series (24 terms) avoids its cancellation.

    Parameters
    ----------
    count : int
        The highest order.
    z : array_like
        Arguments (complex), dimensionless.

    Returns
    -------
    list of ndarray
        phi_1(z) ... phi_count(z), dimensionless, each of the shape of ``z``.
    """
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 1.0
    safe = np.where(small, 1.0, z)
    value = np.exp(z)
    out = []
    for k in range(1, count + 1):
        value = (value - 1.0 / factorial(k - 1)) / safe
        out.append(value)
    if np.any(small):
        zs = z[small]
        for k in range(1, count + 1):
            total = np.full_like(zs, 1.0 / factorial(k + 24))
            for i in range(23, -1, -1):
                total = total * zs + 1.0 / factorial(k + i)
            out[k - 1] = out[k - 1].copy()
            out[k - 1][small] = total
    return out


def phi(k: int, z: np.ndarray) -> np.ndarray:
    """phi_k(z) = sum_{i>=0} z^i/(i+k)! (phi_0 = exp), elementwise, stable near z = 0.

    Parameters
    ----------
    k : int
        The order, >= 0.
    z : array_like
        Arguments (complex), dimensionless.

    Returns
    -------
    ndarray of complex
        phi_k(z), dimensionless.
    """
    if k == 0:
        return np.exp(np.asarray(z, dtype=complex))
    return phis(k, z)[k - 1]


def exp_table(lam: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """e^(lam_j tau_i) for rates lam (m,) and times tau (N,) or columns of them (C, N).

    Where every column of tau steps evenly (a uniform time grid, a linspace of a swept
    time, a constant column) the table is the product of two short tables,
    e^(lam (tau_0 + q L h)) e^(lam r h) for i = q L + r (block powers, L ~ sqrt(N)), times
    1 + lam (tau_i - tau_0 - i h) for the rounding of tau: about 2 sqrt(N) m exponentials
    a column instead of N m, within a few ulp of the direct ones (to the rounding of the
    argument lam tau, which those carry too). Otherwise the exponentials are taken
    directly. The modes run along the first axis so that every elementwise loop runs
    along the long one.

    Parameters
    ----------
    lam : ndarray, shape (m,)
        Rates (complex), 1/s.
    tau : array_like, shape (N,) or (C, N)
        Times, s.

    Returns
    -------
    ndarray of complex, shape (m, N) or (m, C, N)
        Dimensionless.
    """
    lam = np.asarray(lam, dtype=complex)
    tau = np.asarray(tau, dtype=float)
    n = tau.shape[-1]
    scale = lam.reshape((-1,) + (1,) * tau.ndim)
    if n < 16:
        return np.exp(scale * tau)
    start = tau[..., :1]
    step = (tau[..., -1:] - start) / (n - 1)
    error = tau - (start + np.arange(n) * step)
    rate = float(np.abs(lam).max(initial=0.0))
    reach = float(np.abs(lam.real).max(initial=0.0)) * float(np.abs(tau).max())
    if not (rate * float(np.abs(error).max()) <= 1e-8 and reach < EXP_RANGE):
        return np.exp(scale * tau)
    block = math.isqrt(n - 1) + 1
    fine = np.exp(scale * (np.arange(block) * step))  # (m, ..., L)
    coarse = np.exp(scale * (start + np.arange(0, n, block) * step))  # (m, ..., Q)
    out = (coarse[..., :, None] * fine[..., None, :]).reshape(coarse.shape[:-1] + (-1,))
    out = out[..., :n]
    if error.any():  # out + out (lam error), in one temporary
        correction = scale * error
        np.multiply(out, correction, out=correction)
        correction += out
        return correction
    return np.ascontiguousarray(out)
