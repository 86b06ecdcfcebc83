"""Modal constants by least squares in the frequency domain (LSFD), and each pole's
uncertainty from the FRF's scatter around the fitted model.

Given the poles ``p_r`` (rad/s), every FRF is fitted, in its own unit, by the pole-residue
model of a receptance times ``(i w)^d`` (``d`` = 0 receptance, 1 mobility, 2 accelerance),
with a lower and an upper residual for the modes outside the band (as sdypy-ema's ``LSFD``)::

    H_o(w) = (i w)^d [ sum_r A_or / (i w - p_r) + conj(A_or) / (i w - conj(p_r))
                       - LR_o / w^2 + UR_o ]

``A_or`` is the modal constant (the receptance's residue, m/(N s) for a force input), one
complex number per point and mode; the fit is linear in it, solved on columns scaled to
unit norm. The uncertainty of each pole is the covariance of a local nonlinear
least-squares fit linearised at the solution: near the mode's peak (``lines`` lines either
side) the pole and the mode's residues are free, the other modes and a local complex
constant per FRF are the background. The FRF's scatter about the model is not uniform (it
grows at a resonance, where a few lines carry all the information), so the covariance is the
heteroscedasticity-consistent sandwich HC2 (MacKinnon and White, 1985: each squared residual
divided by one minus its leverage) rather than one residual variance for all lines. It says
how well the data pin the pole down; it does not measure a bias of the estimator (the
synthetic truths of the tests do).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ModalFit", "lsfd", "pole_uncertainty"]


@dataclass(frozen=True)
class ModalFit:
    """The LSFD fit of a set of FRFs.

    Attributes
    ----------
    constants : ndarray of complex, shape (points, modes)
        The modal constants ``A_or`` (the receptance's residue, its unit times rad/s
        divided by ``(rad/s)^d``).
    lower : ndarray of complex, shape (points,)
        The lower residuals ``LR_o``, in the units of the receptance times (rad/s)^2.
    upper : ndarray of complex, shape (points,)
        The upper residuals ``UR_o``, in the units of the receptance.
    synthesised : ndarray of complex, shape (points, n)
        The model at every line of the axis, in the units of the FRFs.
    """

    constants: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    synthesised: np.ndarray


def _basis(omega: np.ndarray, poles: np.ndarray, d: int) -> np.ndarray:
    """Complex columns (lines, 2 modes + 4): each mode's Re A and Im A, then LR, UR."""
    s = 1j * omega[:, None]
    one = 1 / (s - poles[None, :])
    two = 1 / (s - np.conj(poles)[None, :])
    safe = np.where(omega == 0, np.inf, omega)
    columns = [one + two, 1j * (one - two),
               (-1 / safe**2)[:, None], (-1j / safe**2)[:, None],
               np.ones_like(s), 1j * np.ones_like(s)]
    return np.hstack(columns) * (s**d)


def lsfd(frequency, values, poles, *, derivative_order: int,
         band: tuple[float, float]) -> ModalFit:
    """Modal constants and residuals of FRFs for given poles.

    Parameters
    ----------
    frequency : ndarray, shape (n,)
        The frequency lines, Hz.
    values : ndarray of complex, shape (points, n)
        The FRFs, in any units (the constants are in the same units times rad/s).
    poles : array_like of complex, shape (modes,)
        The poles, rad/s (positive imaginary parts).
    derivative_order : int
        0 receptance, 1 mobility, 2 accelerance.
    band : (float, float)
        The lines fitted, Hz (a line at 0 Hz is left out).

    Returns
    -------
    ModalFit
    """
    poles = np.asarray(poles, dtype=complex)
    m = poles.size
    omega = 2 * np.pi * np.asarray(frequency, dtype=float)
    inside = (frequency >= band[0]) & (frequency <= band[1]) & (omega > 0)
    full = _basis(omega, poles, derivative_order)
    a = full[inside]
    matrix = np.vstack([a.real, a.imag])
    scale = np.linalg.norm(matrix, axis=0)
    scale[scale == 0] = 1.0
    rhs = np.vstack([values[:, inside].real.T, values[:, inside].imag.T])
    coef = np.linalg.lstsq(matrix / scale, rhs, rcond=None)[0] / scale[:, None]
    synthesised = (full @ coef).T
    synthesised[:, omega == 0] = np.nan
    constants = (coef[:m] + 1j * coef[m:2 * m]).T
    return ModalFit(constants, coef[2 * m] + 1j * coef[2 * m + 1],
                    coef[2 * m + 2] + 1j * coef[2 * m + 3], synthesised)


def pole_uncertainty(frequency, values, poles, fit: ModalFit, *, derivative_order: int,
                     lines: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """One standard deviation of each pole's natural frequency and damping ratio.

    Parameters
    ----------
    frequency : ndarray, shape (n,)
        The frequency lines, Hz.
    values : ndarray of complex, shape (points, n)
        The FRFs, in any units (the constants are in the same units times rad/s).
    poles : array_like of complex, shape (modes,)
        The poles, rad/s.
    fit : ModalFit
        Their LSFD fit.
    derivative_order : int
        0 receptance, 1 mobility, 2 accelerance.
    lines : int
        The lines either side of each mode's natural frequency that the local fit uses.

    Returns
    -------
    frequency_std : ndarray, shape (modes,)
        Hz.
    damping_std : ndarray, shape (modes,)
        Dimensionless.
    """
    poles = np.asarray(poles, dtype=complex)
    omega_all = 2 * np.pi * np.asarray(frequency, dtype=float)
    points = values.shape[0]
    sf, sz = np.full(poles.size, np.nan), np.full(poles.size, np.nan)
    for r, p in enumerate(poles):
        centre = int(np.argmin(np.abs(omega_all - abs(p))))
        window = np.arange(max(centre - lines, 0), min(centre + lines + 1, omega_all.size))
        window = window[omega_all[window] > 0]
        w = omega_all[window]
        s = 1j * w
        k = s**derivative_order
        one, two = 1 / (s - p), 1 / (s - np.conj(p))
        columns = []
        for o in range(points):   # d/d Re p, d/d Im p summed over points; then residues
            a = fit.constants[o, r]
            columns.append((k * (a * one**2 + np.conj(a) * two**2),
                            k * (1j * a * one**2 - 1j * np.conj(a) * two**2)))
        dp_re = np.concatenate([c[0] for c in columns])
        dp_im = np.concatenate([c[1] for c in columns])
        blocks = [dp_re, dp_im]
        n = w.size
        for o in range(points):
            for column in (k * (one + two), k * 1j * (one - two), np.ones(n), 1j * np.ones(n)):
                full = np.zeros(points * n, dtype=complex)
                full[o * n:(o + 1) * n] = column
                blocks.append(full)
        jac = np.array(blocks).T
        jac = np.vstack([jac.real, jac.imag])
        residual = (values[:, window] - fit.synthesised[:, window]).ravel()
        dof = 2 * residual.size - jac.shape[1]
        if dof <= 0:
            continue
        # the sandwich covariance HC2: each squared residual over one minus its leverage
        res = np.concatenate([residual.real, residual.imag])
        scale = np.linalg.norm(jac, axis=0)
        scale[scale == 0] = 1.0
        js = jac / scale
        try:
            bread = np.linalg.pinv(js.T @ js)
        except np.linalg.LinAlgError:
            continue
        leverage = np.einsum("ij,jk,ik->i", js, bread, js)
        inflated = res / np.sqrt(np.maximum(1 - leverage, 1e-3))
        meat = (js * inflated[:, None]**2).T @ js
        cov = (bread @ meat @ bread)[:2, :2] / np.outer(scale[:2], scale[:2])
        a, b = p.real, p.imag
        mod = abs(p)
        grad_f = np.array([a, b]) / mod / (2 * np.pi)
        grad_z = np.array([-1 / mod + a * a / mod**3, a * b / mod**3])
        sf[r] = float(np.sqrt(max(grad_f @ cov @ grad_f, 0.0)))
        sz[r] = float(np.sqrt(max(grad_z @ cov @ grad_z, 0.0)))
    return sf, sz
