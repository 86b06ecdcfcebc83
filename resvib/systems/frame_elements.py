"""The elements of a planar frame: sections, element matrices, the stations of a member.

A :class:`Section` is the material and cross-section of an element, a
:class:`FrameElement` an element between two nodes; :func:`element_matrices` gives an
element's global stiffness and consistent mass (eq. 2.51: the SymPy-derived local
matrices of :mod:`resvib.generated.beam` turned by :func:`transformation`, eq. 2.52) and
:func:`member_stations` the nodes of a member of equal elements with extra stations
(where masses and sensors sit; the spatial frame's members use it too). The builder that
assembles them is :class:`resvib.systems.frame.PlanarFrame`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_count, check_finite, check_memory, check_positive
from ..generated import beam as generated

__all__ = ["FrameElement", "Section", "check_strip", "element_matrices", "member_stations",
           "transformation"]


def check_strip(strip, keys: Iterable[str]) -> None:
    """Check a uniform strip (a beam, a link) once: its dimensions and its element count.

    Each of ``keys`` must be a positive number and ``elements`` a count; the dense M, C, K
    of ``3 (elements + 1)`` DOF must fit in memory. The checked values replace the given
    ones on the (frozen) dataclass.

    Parameters
    ----------
    strip : dataclass instance
        The beam or link being built, with the attributes ``keys`` and ``elements``.
    keys : iterable of str
        Its positive dimensions and material constants (SI: m, kg/m^3, Pa).

    Raises
    ------
    ResvibError
        Naming the first value that breaks its rule, or the memory the matrices need.
    """
    for key in keys:
        object.__setattr__(strip, key, check_positive(key, getattr(strip, key)))
    elements = check_count("elements", strip.elements)
    object.__setattr__(strip, "elements", elements)
    dofs = 3 * (elements + 1)  # dense M, C, K of at most this size
    check_memory(3 * 8.0 * dofs**2, f"elements = {elements}: dense matrices of {dofs} DOF")


@dataclass(frozen=True)
class Section:
    """Material and cross-section of a frame element.

    Parameters
    ----------
    youngs_modulus : float
        E > 0, Pa.
    density : float
        rho > 0, kg/m^3.
    area : float
        A > 0, m^2.
    second_moment : float
        I > 0, second moment of area about the bending axis (z), m^4.
    """

    youngs_modulus: float
    density: float
    area: float
    second_moment: float

    def __post_init__(self) -> None:
        for name in ("youngs_modulus", "density", "area", "second_moment"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))

    @classmethod
    def rectangle(
        cls, youngs_modulus: float, density: float, width: float, thickness: float
    ) -> Section:
        """A solid rectangle b x h bending about its width: A = b h, I = b h^3 / 12.

        Parameters
        ----------
        youngs_modulus, density : float
            Pa and kg/m^3.
        width : float
            b > 0, m (along z, out of the bending plane).
        thickness : float
            h > 0, m (in the bending plane).

        Returns
        -------
        Section
        """
        b = check_positive("width", width)
        h = check_positive("thickness", thickness)
        return cls(youngs_modulus, density, b * h, b * h**3 / 12.0)

    @property
    def mass_per_length(self) -> float:
        """rho A, kg/m."""
        return self.density * self.area

    @property
    def bending_stiffness(self) -> float:
        """E I, N m^2."""
        return self.youngs_modulus * self.second_moment


@dataclass(frozen=True)
class FrameElement:
    """An element from node ``start`` to node ``end`` (local x from start to end).

    Parameters
    ----------
    start, end : int
        Node indices.
    section : Section
        Its cross-section and material.
    """

    start: int
    end: int
    section: Section


def transformation(angle: float) -> np.ndarray:
    """T of eq. 2.52 for an element at ``angle`` (rad, from global x): d_local = T d_global.

    Parameters
    ----------
    angle : float
        rad, from global x.

    Returns
    -------
    ndarray, shape (6, 6)
        Dimensionless rotation.
    """
    c, s = math.cos(angle), math.sin(angle)
    block = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.zeros((6, 6))
    t[:3, :3] = block
    t[3:, 3:] = block
    return t


def element_matrices(
    start: Sequence[float], end: Sequence[float], section: Section
) -> tuple[np.ndarray, np.ndarray]:
    """Global stiffness and consistent mass (6 x 6) of one element, eq. 2.51.

    Parameters
    ----------
    start, end : (x, y)
        Node coordinates, m.
    section : Section

    Returns
    -------
    (K, M) : ndarray
        In the global DOFs (x1, y1, rz1, x2, y2, rz2), SI (N/m, kg and their
        rotational counterparts).
    """
    dx, dy = float(end[0]) - float(start[0]), float(end[1]) - float(start[1])
    length = math.hypot(dx, dy)
    if not length > 0.0:
        raise ResvibError(f"element from {tuple(start)} to {tuple(end)}: length must be > 0")
    k_local, m_local = generated.planar_matrices(
        section.youngs_modulus, section.area, section.second_moment, section.density, length
    )
    t = transformation(math.atan2(dy, dx))
    k = t.T @ np.array(k_local, dtype=float) @ t
    m = t.T @ np.array(m_local, dtype=float) @ t
    return 0.5 * (k + k.T), 0.5 * (m + m.T)


def member_stations(length: float, elements: int, stations: Iterable[float] = ()) -> np.ndarray:
    """Sorted node positions 0 ... length (m): equal divisions plus ``stations``.

    A station closer than 1e-9 length to a division point is merged with it.

    Parameters
    ----------
    length : float
        m.
    elements : int
        Equal divisions.
    stations : iterable of float
        Extra positions, m.

    Returns
    -------
    ndarray
        m.
    """
    length = check_positive("length", length)
    points = list(np.linspace(0.0, length, check_count("elements", elements) + 1))
    tolerance = 1e-9 * length
    for s in stations:
        s = check_finite("station", s)
        if not -tolerance <= s <= length + tolerance:
            raise ResvibError(f"station = {s}: must lie on the member, 0 ... {length} m")
        if min(abs(s - p) for p in points) > tolerance:
            points.append(s)
    return np.array(sorted(points))
