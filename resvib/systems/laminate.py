"""Classical lamination theory (CLT) for laminated composite beams (thesis chapter 3).

Plies are orthotropic layers (E1, E2, nu12, G12) at an angle theta to the beam
axis. The laminate's A, B, D matrices follow from the transformed reduced
stiffnesses Q-bar of every ply. A beam cut from the laminate has two classical
bending-stiffness limits per unit width:

- narrow beam: EI/b = 1/d11, with d = the bending block of [[A, B], [B, D]]^-1
  (the other curvatures and the in-plane strains are free);
- plate (wide beam): EI/b = D11 (the transverse curvature is suppressed).

The effective Young's modulus of a beam of thickness h is E = 12 (EI/b) / h^3.
SI units throughout (Pa, m).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_finite, check_positive

__all__ = ["Laminate", "Ply", "STIFFNESS_MODELS", "reduced_stiffness", "transformed_stiffness"]

#: Beam stiffness models of a laminate: narrow beam b/d11, plate D11 b (both per CLT).
STIFFNESS_MODELS = ("narrow", "plate")


@dataclass(frozen=True)
class Ply:
    """One orthotropic ply.

    Parameters
    ----------
    E1, E2 : float
        Young's moduli along and across the fibres, Pa.
    nu12 : float
        Major Poisson ratio, dimensionless.
    G12 : float
        In-plane shear modulus, Pa.
    thickness : float
        Ply thickness, m.
    angle : float
        Fibre angle to the beam axis, degrees (converted once, here at the edge).
    density : float
        Mass density, kg/m^3 (0 if unknown).
    """

    E1: float
    E2: float
    nu12: float
    G12: float
    thickness: float
    angle: float = 0.0
    density: float = 0.0

    def __post_init__(self) -> None:
        for name in ("E1", "E2", "G12", "thickness"):
            check_positive(name, getattr(self, name))
        check_finite("angle", self.angle)
        if self.density < 0:
            raise ResvibError(f"density = {self.density}: must not be negative")
        nu21 = self.nu12 * self.E2 / self.E1
        if not (check_finite("nu12", self.nu12) >= 0 and self.nu12 * nu21 < 1):
            raise ResvibError(f"nu12 = {self.nu12}: needs 0 <= nu12 and nu12 nu21 < 1")


def reduced_stiffness(ply: Ply) -> np.ndarray:
    """Q of a ply in its material axes (plane stress), 3x3 [11, 22, 66], Pa.

    Parameters
    ----------
    ply : Ply

    Returns
    -------
    ndarray, shape (3, 3)
        Pa.
    """
    nu21 = ply.nu12 * ply.E2 / ply.E1
    denominator = 1.0 - ply.nu12 * nu21
    q11, q22 = ply.E1 / denominator, ply.E2 / denominator
    q12 = ply.nu12 * ply.E2 / denominator
    return np.array([[q11, q12, 0.0], [q12, q22, 0.0], [0.0, 0.0, ply.G12]])


def transformed_stiffness(ply: Ply) -> np.ndarray:
    """Q-bar of a ply rotated by its angle into the beam axes, 3x3, Pa.

    Parameters
    ----------
    ply : Ply

    Returns
    -------
    ndarray, shape (3, 3)
        Pa.
    """
    q = reduced_stiffness(ply)
    c, s = np.cos(np.radians(ply.angle)), np.sin(np.radians(ply.angle))
    # stress transformation T and the engineering-strain Reuter correction
    t = np.array([[c * c, s * s, 2 * c * s], [s * s, c * c, -2 * c * s],
                  [-c * s, c * s, c * c - s * s]])
    reuter = np.diag([1.0, 1.0, 2.0])
    return np.linalg.solve(t, q @ reuter @ t @ np.linalg.inv(reuter))


@dataclass(frozen=True)
class Laminate:
    """A stack of plies, listed from the bottom (z = -h/2) to the top.

    Parameters
    ----------
    plies : tuple of Ply
        Bottom to top.
    """

    plies: tuple[Ply, ...]

    def __post_init__(self) -> None:
        if not self.plies:
            raise ResvibError("plies = []: a laminate needs at least one ply")
        object.__setattr__(self, "plies", tuple(self.plies))

    @classmethod
    def from_angles(cls, angles: Sequence[float], ply: Ply) -> Laminate:
        """Identical plies at the given angles (degrees), bottom to top.

        Parameters
        ----------
        angles : sequence of float
            Fibre angles, degrees (°), bottom to top.
        ply : Ply
            The ply (its own angle is replaced).

        Returns
        -------
        Laminate
        """
        return cls(tuple(Ply(ply.E1, ply.E2, ply.nu12, ply.G12, ply.thickness, a, ply.density)
                         for a in angles))

    @property
    def thickness(self) -> float:
        """Total thickness h, m."""
        return float(sum(p.thickness for p in self.plies))

    @property
    def density(self) -> float:
        """Thickness-averaged density, kg/m^3."""
        return float(sum(p.density * p.thickness for p in self.plies) / self.thickness)

    def abd(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A (N/m), B (N), D (N m) of the laminate.

        Returns
        -------
        A, B, D : ndarray, shape (3, 3)
            N/m, N and N m.
        """
        z = np.concatenate([[0.0], np.cumsum([p.thickness for p in self.plies])])
        z -= self.thickness / 2
        a = np.zeros((3, 3))
        b = np.zeros((3, 3))
        d = np.zeros((3, 3))
        for ply, lo, hi in zip(self.plies, z[:-1], z[1:], strict=True):
            qbar = transformed_stiffness(ply)
            a += qbar * (hi - lo)
            b += qbar * (hi**2 - lo**2) / 2
            d += qbar * (hi**3 - lo**3) / 3
        return a, b, d

    def bending_stiffness_per_width(self, model: str = "narrow") -> float:
        """EI/b of a beam along x, N m: ``"narrow"`` (1/d11) or ``"plate"`` (D11).

        Parameters
        ----------
        model : {"narrow", "plate"}
            The beam model.

        Returns
        -------
        float
            N m.
        """
        a, b, d = self.abd()
        if model == "plate":
            return float(d[0, 0])
        if model == "narrow":
            compliance = np.linalg.inv(np.block([[a, b], [b, d]]))
            return float(1.0 / compliance[3, 3])
        raise ResvibError(f"model = {model!r}: must be 'narrow' or 'plate'")

    def effective_modulus(self, model: str = "narrow") -> float:
        """E_eff = 12 (EI/b) / h^3 of a beam cut from the laminate, Pa.

        Parameters
        ----------
        model : {"narrow", "plate"}
            See :meth:`bending_stiffness_per_width`.

        Returns
        -------
        float
            Pa.
        """
        return 12.0 * self.bending_stiffness_per_width(model) / self.thickness**3

    def membrane_modulus(self) -> float:
        """In-plane (membrane) effective modulus E_x = 1/(h a11) of a laminate strip, Pa.

        ``a = A^-1`` (the in-plane compliance); this is the modulus of a strip bending
        about its strong axis, where the laminate bends in its own plane.

        Returns
        -------
        float
            Pa.
        """
        a, _, _ = self.abd()
        return float(1.0 / (self.thickness * np.linalg.inv(a)[0, 0]))

    def to_dict(self) -> dict:
        """The ``resvib laminate --json`` schema: A, B, D and the beam stiffnesses (SI).

        Keys: ``thickness`` (m), ``density`` (kg/m^3), ``extensional_stiffness`` A (N/m),
        ``coupling_stiffness`` B (N), ``bending_stiffness`` D (N m) as 3x3 lists,
        ``bending_stiffness_per_width`` {narrow, plate} (N m), ``effective_modulus``
        {narrow, plate, membrane} (Pa), ``plies`` (``angle_deg`` and ``thickness`` in m,
        bottom to top).

        Returns
        -------
        dict
        """
        a, b, d = self.abd()
        return {
            "thickness": self.thickness, "density": self.density,
            "extensional_stiffness": a.tolist(), "coupling_stiffness": b.tolist(),
            "bending_stiffness": d.tolist(),
            "bending_stiffness_per_width": {m: self.bending_stiffness_per_width(m)
                                            for m in STIFFNESS_MODELS},
            "effective_modulus": {**{m: self.effective_modulus(m) for m in STIFFNESS_MODELS},
                                  "membrane": self.membrane_modulus()},
            "plies": [{"angle_deg": p.angle, "thickness": p.thickness} for p in self.plies],
        }
