"""One stability verdict for every loop: continuous poles or discrete multipliers.

A continuous loop is asymptotically stable when every pole lies left of
-:data:`TOLERANCE` x max(1, max|p|) (1/s); a sampled loop when the spectral radius of its
one-step map is below 1 - :data:`TOLERANCE`. A *neutral* pole (|p| below the same relative
tolerance, e.g. a free integrator whose motor speed may settle at a non-zero value) is
reported and, where the caller allows it, left out of the verdict. Imports NumPy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TOLERANCE", "Stability", "continuous_stability", "discrete_stability"]

#: Relative tolerance of every stability verdict (dimensionless).
TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class Stability:
    """Stability of a loop.

    Attributes
    ----------
    kind : {"continuous", "discrete"}
        Poles (1/s) or multipliers of a one-step map (dimensionless).
    eigenvalues : ndarray
        The poles (1/s) or multipliers (dimensionless).
    stable : bool
        Asymptotically stable (neutral poles excepted where allowed).
    worst : complex
        The pole of largest real part, or the multiplier of largest modulus (neutral
        poles left out where allowed), 1/s or dimensionless.
    margin : float
        Spectral abscissa max Re p (1/s) or spectral radius max |mu|.
    neutral : bool
        A pole at 0 (continuous) was found and allowed.
    dt : float or None
        Step of a discrete loop, s.
    worst_mode : int or None
        The plant mode (1-based) whose open-loop eigenvalue lies nearest ``worst``
        (within 0.1), 0 for a pole of the controller; None where not identified.
    """

    kind: str
    eigenvalues: np.ndarray
    stable: bool
    worst: complex
    margin: float
    neutral: bool = False
    dt: float | None = None
    worst_mode: int | None = None

    @property
    def equivalent_pole(self) -> complex:
        """The s-plane pole of ``worst``: itself (continuous) or log(mu)/dt (aliased), 1/s."""
        if self.kind == "continuous":
            return self.worst
        mu = self.worst
        return complex(np.log(mu) / self.dt) if mu != 0 else complex(-math.inf, 0.0)

    def to_dict(self) -> dict:
        """``{"kind", "stable", "margin", "worst": [re, im], "worst_pole": [re, im], ...}``.

        Returns
        -------
        dict
            ``kind``, ``stable``, ``margin``, ``worst`` and ``worst_pole`` (1/s, the
            s-plane equivalent of a multiplier), ``neutral``, and ``dt`` (s) and
            ``worst_mode`` where known.
        """
        pole = self.equivalent_pole
        out = {"kind": self.kind, "stable": self.stable, "margin": self.margin,
               "worst": [self.worst.real, self.worst.imag],
               "worst_pole": [pole.real, pole.imag], "neutral": self.neutral}
        if self.dt is not None:
            out["dt"] = self.dt
        if self.worst_mode is not None:
            out["worst_mode"] = self.worst_mode
        return out

    def __str__(self) -> str:
        verdict = "stable" if self.stable else "NOT stable"
        if self.kind == "continuous":
            return (f"{verdict}: spectral abscissa {self.margin:.6g} 1/s, worst pole "
                    f"{self.worst.real:.6g}{self.worst.imag:+.6g}j 1/s")
        return (f"{verdict}: spectral radius {self.margin:.6g} at dt = {self.dt:g} s, worst "
                f"multiplier {self.worst.real:.6g}{self.worst.imag:+.6g}j")


def continuous_stability(poles, allow_neutral: bool = False) -> Stability:
    """The verdict on continuous poles (1/s).

    Parameters
    ----------
    poles : array_like of complex
        Closed-loop poles, 1/s.
    allow_neutral : bool
        Leave poles at 0 out of the verdict (a free integrator), reporting them.

    Returns
    -------
    Stability
    """
    poles = np.asarray(poles, dtype=complex).reshape(-1)
    if poles.size == 0:
        return Stability("continuous", poles, True, 0j, -math.inf)
    scale = max(1.0, float(np.max(np.abs(poles))))
    zero = np.abs(poles) < TOLERANCE * scale
    moving = poles[~zero] if allow_neutral else poles
    neutral = bool(allow_neutral and np.any(zero))
    if moving.size == 0:
        return Stability("continuous", poles, True, 0j, 0.0, neutral)
    worst = complex(moving[int(np.argmax(moving.real))])
    return Stability("continuous", poles, bool(worst.real < -TOLERANCE * scale), worst,
                     float(worst.real), neutral)


def discrete_stability(multipliers, dt: float, worst_mode: int | None = None) -> Stability:
    """The verdict on the eigenvalues of a one-step map at step ``dt`` (s).

    Parameters
    ----------
    multipliers : array_like of complex
        Eigenvalues mu of the one-step map, dimensionless.
    dt : float
        The step, s.
    worst_mode : int, optional
        The plant mode nearest the worst multiplier, where known.

    Returns
    -------
    Stability
        Stable when max |mu| < 1 - :data:`TOLERANCE`.
    """
    multipliers = np.asarray(multipliers, dtype=complex).reshape(-1)
    index = int(np.argmax(np.abs(multipliers)))
    worst = complex(multipliers[index])
    radius = abs(worst)
    return Stability("discrete", multipliers, bool(radius < 1.0 - TOLERANCE), worst,
                     float(radius), dt=float(dt), worst_mode=worst_mode)
