"""The parts of a spatial frame: sections, members, joints and the elements at a pose.

:class:`Section3D` is the material and cross-section of a member (with the tube,
rectangle and box constructors), :class:`Member3D` and :class:`Joint3D` describe what
:class:`~resvib.systems.frame3d.Frame3D` holds, :class:`Frame3DElements` the elements of
a frame at one pose for element-level post-processing (local end forces, the shear
energy a Timoshenko element would add), :func:`rotation_matrix` the finite rotation of a
pose (with :func:`skew` and :func:`cross`, the cross products of the moving frames),
:func:`row_combination` a few rows of a sparse map combined (a sensor's) and
:func:`stack_blocks` the array form of the generated element matrices
(:mod:`resvib.generated.beam`, SymPy-derived in the member's local triad: x from the start
node to the end node, y the normal part of the member's orientation, z = x cross y).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ResvibError, check_nonnegative, check_positive

if TYPE_CHECKING:
    import scipy.sparse

__all__ = ["DOFS3D", "Frame3DElements", "Joint3D", "Member3D", "Section3D", "cross",
           "rotation_matrix", "row_combination", "skew", "stack_blocks"]

#: DOF names of a node: translations (m) and rotations (rad) about the global axes.
DOFS3D = ("ux", "uy", "uz", "rx", "ry", "rz")


def rotation_matrix(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rodrigues' rotation by ``angle`` (rad, right-handed) about the unit ``axis``.

    Parameters
    ----------
    axis : (float, float, float)
        The axis, dimensionless (normalised).
    angle : float
        rad.

    Returns
    -------
    ndarray, shape (3, 3)
        Dimensionless rotation.
    """
    a = np.asarray(axis, dtype=float)
    cross = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    c, s = math.cos(angle), math.sin(angle)
    return c * np.eye(3) + s * cross + (1.0 - c) * np.outer(a, a)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]: the cross-product matrices of the last axis, [v] x = v cross x.

    Parameters
    ----------
    v : ndarray, shape (..., 3)
        Vectors (any unit).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        The matrices, in the unit of ``v``.
    """
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (np.cross without its per-call overhead).

    Parameters
    ----------
    a, b : ndarray, shape (..., 3)
        Vectors (any units).

    Returns
    -------
    ndarray, shape (..., 3)
        In the units of a times the units of b.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim == 1 and b.ndim == 1:
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def row_combination(matrix: scipy.sparse.csr_matrix, rows: np.ndarray,
                     vector: np.ndarray) -> np.ndarray:
    """sum_i vector[i] matrix[rows[i]]: ``matrix.T @ spread`` with ``spread`` zero but at
    ``rows``, from those rows of the CSR data alone.

    The rows are added in increasing order, each entry as data * vector[i]: the very sums
    of SciPy's transposed product (its other terms are zeros that change no sum), without
    building the transpose and a full-length product for a few rows (a sensor's three).

    Parameters
    ----------
    matrix : scipy.sparse.csr_matrix, shape (m, n)
        Any CSR matrix; one not in canonical form (sorted, no duplicate entries in a row:
        SciPy's flag, which the path's pattern matrices carry) takes the transposed
        product itself.
    rows : ndarray of int, shape (r,)
        Increasing row indices.
    vector : ndarray, shape (r,)
        Their weights (any unit).

    Returns
    -------
    ndarray, shape (n,)
        In the units of the matrix times those of the weights.
    """
    if not matrix.has_canonical_format:  # a row's duplicates would be lost below
        spread = np.zeros(matrix.shape[0])
        spread[rows] = vector
        return matrix.T @ spread
    out = np.zeros(matrix.shape[1])
    indptr, indices, data = matrix.indptr, matrix.indices, matrix.data
    for r, weight in zip(rows.tolist(), np.asarray(vector, dtype=float).tolist(), strict=True):
        lo, hi = indptr[r], indptr[r + 1]
        out[indices[lo:hi]] += data[lo:hi] * weight
    return out


def stack_blocks(nested, count: int) -> np.ndarray:
    """Nested lists (rows of columns) of scalars and length-``count`` arrays, as the
    generated element code returns them, stacked into one array (count, rows, columns).

    Parameters
    ----------
    nested : sequence of sequence of float or ndarray
        Entry (i, j): a scalar, or the values of ``count`` elements (SI units).
    count : int
        Number of elements.

    Returns
    -------
    ndarray, shape (count, rows, columns)
        The same values, element first (in the units of the entries).
    """
    rows, cols = len(nested), len(nested[0])
    out = np.empty((rows, cols, count))
    for i, row in enumerate(nested):
        for j, value in enumerate(row):
            out[i, j] = value
    return np.moveaxis(out, 2, 0)


@dataclass(frozen=True)
class Section3D:
    """Material and cross-section of a spatial member (SI units).

    Parameters
    ----------
    name : str
    youngs_modulus, shear_modulus : float
        E, G > 0, Pa.
    density : float
        rho > 0, kg/m^3 (may be tiny, e.g. the thesis' 1 kg/m^3 connector).
    area : float
        A > 0, m^2.
    iy, iz : float
        Second moments of area about the member's local y and z axes, m^4 (iz governs
        bending in the local x-y plane, iy in the x-z plane).
    torsion : float
        Torsion constant J > 0, m^4 (stiffness G J).
    polar : float, optional
        Ip > 0, m^4, for the torsional inertia rho Ip; default iy + iz.
    """

    name: str
    youngs_modulus: float
    shear_modulus: float
    density: float
    area: float
    iy: float
    iz: float
    torsion: float
    polar: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", str(self.name))
        keys = ("youngs_modulus", "shear_modulus", "density", "area", "iy", "iz", "torsion")
        for key in keys:
            object.__setattr__(self, key, check_positive(key, getattr(self, key)))
        polar = self.iy + self.iz if self.polar is None else self.polar
        object.__setattr__(self, "polar", check_positive("polar", polar))

    @property
    def mass_per_length(self) -> float:
        """rho A, kg/m."""
        return self.density * self.area

    @classmethod
    def tube(cls, name: str, youngs_modulus: float, shear_modulus: float, density: float,
             outer_radius: float, inner_radius: float) -> Section3D:
        """A circular tube: A = pi (R^2 - r^2), I = pi (R^4 - r^4)/4, J = Ip = 2 I.

        Parameters
        ----------
        name : str
        youngs_modulus, shear_modulus : float
            Pa.
        density : float
            kg/m^3.
        outer_radius, inner_radius : float
            R > r >= 0, m.

        Returns
        -------
        Section3D
        """
        big = check_positive("outer_radius", outer_radius)
        small = check_nonnegative("inner_radius", inner_radius)
        if not small < big:
            raise ResvibError(f"inner_radius = {inner_radius!r}: must be below outer_radius "
                              f"= {outer_radius!r} m")
        i = math.pi * (big**4 - small**4) / 4.0
        return cls(name, youngs_modulus, shear_modulus, density,
                   math.pi * (big**2 - small**2), i, i, 2.0 * i, 2.0 * i)

    @classmethod
    def rectangle(cls, name: str, youngs_modulus: float, shear_modulus: float,
                  density: float, width: float, height: float) -> Section3D:
        """A solid rectangle, ``width`` along the local y axis, ``height`` along z.

        iy = width height^3/12, iz = height width^3/12; the torsion constant is Roark's
        J = a b^3 (1/3 - 0.21 (b/a)(1 - b^4/(12 a^4))) with a >= b the sides (within 0.5 %).

        Parameters
        ----------
        name : str
        youngs_modulus, shear_modulus : float
            Pa.
        density : float
            kg/m^3.
        width, height : float
            m.

        Returns
        -------
        Section3D
        """
        b = check_positive("width", width)
        h = check_positive("height", height)
        long, short = max(b, h), min(b, h)
        torsion = long * short**3 * (1.0 / 3.0 - 0.21 * short / long
                                     * (1.0 - short**4 / (12.0 * long**4)))
        return cls(name, youngs_modulus, shear_modulus, density, b * h, b * h**3 / 12.0,
                   h * b**3 / 12.0, torsion)

    @classmethod
    def box(cls, name: str, youngs_modulus: float, shear_modulus: float, density: float,
            width: float, height: float, wall: float) -> Section3D:
        """A rectangular tube of outer ``width`` (local y) x ``height`` (local z), ``wall``.

        A and I are exact (outer minus inner rectangle); J is Bredt's thin-walled
        2 t (b - t)^2 (h - t)^2/(b + h - 2 t).

        Parameters
        ----------
        name : str
        youngs_modulus, shear_modulus : float
            Pa.
        density : float
            kg/m^3.
        width, height, wall : float
            m, with 2 wall < width and height.

        Returns
        -------
        Section3D
        """
        b, h = check_positive("width", width), check_positive("height", height)
        t = check_positive("wall", wall)
        if not 2.0 * t < min(b, h):
            raise ResvibError(f"wall = {wall!r}: must be below half the smaller side "
                              f"({min(b, h) / 2:.6g} m)")
        bi, hi = b - 2.0 * t, h - 2.0 * t
        torsion = 2.0 * t * (b - t) ** 2 * (h - t) ** 2 / (b + h - 2.0 * t)
        return cls(name, youngs_modulus, shear_modulus, density, b * h - bi * hi,
                   (b * h**3 - bi * hi**3) / 12.0, (h * b**3 - hi * bi**3) / 12.0, torsion)


@dataclass(frozen=True)
class Member3D:
    """A straight member: its nodes start to end and the unit local y axis (current pose).

    Parameters
    ----------
    start, end : str
        The end nodes.
    section : Section3D
        Its cross-section and material.
    nodes : tuple of str
        All its nodes, start to end.
    orientation : (float, float, float)
        Unit local y axis in global axes, dimensionless.
    """

    start: str
    end: str
    section: Section3D
    nodes: tuple[str, ...]
    orientation: tuple[float, float, float]


@dataclass(frozen=True)
class Joint3D:
    """A revolute joint: ``moving`` turns about the unit ``axis`` relative to ``base``.

    Parameters
    ----------
    base, moving : str
        The nodes (the supports' side and the turning side).
    axis : (float, float, float)
        Unit joint axis in global axes, dimensionless.
    stiffness : float
        K_m on the relative rotation, N m/rad (inf welds).
    """

    base: str
    moving: str
    axis: tuple[float, float, float]
    stiffness: float


@dataclass(frozen=True, eq=False)
class Frame3DElements:
    """The elements of a frame at one pose (:meth:`Frame3D.elements`), SI units.

    Attributes
    ----------
    starts, ends : ndarray of int, shape (E,)
        Node indices (``node_names`` order of :class:`Frame3DMatrices`) of each element.
    triads : ndarray, shape (E, 3, 3)
        Rows: the element's local x (along it), y and z axes, in global axes
        (dimensionless direction cosines).
    lengths : ndarray, shape (E,)
        m.
    shear_modulus, area : ndarray, shape (E,)
        Pa and m^2.
    stiffness : ndarray, shape (E, 12, 12)
        The local element stiffness (N/m, N, N m), DOFs ``DOFS3D`` at the start node then
        at the end node.
    """

    starts: np.ndarray
    ends: np.ndarray
    triads: np.ndarray
    lengths: np.ndarray
    shear_modulus: np.ndarray
    area: np.ndarray
    stiffness: np.ndarray

    def end_forces(self, nodal: np.ndarray) -> np.ndarray:
        """Local end forces K_e u_e of every element for a nodal field.

        Parameters
        ----------
        nodal : ndarray, shape (6 nodes,) or (6 nodes, k)
            The six global DOFs of every node (SI: m, rad), as
            ``Frame3DMatrices.transformation`` gives them.

        Returns
        -------
        ndarray, shape (E, 12) or (E, 12, k)
            N and N m in the local axes, start node then end node.
        """
        field = np.asarray(nodal, dtype=float)
        single = field.ndim == 1
        field = field.reshape(-1, 6, 1) if single else field.reshape(-1, 6, field.shape[-1])
        ends = np.stack([field[self.starts], field[self.ends]], axis=1)  # (E, 2, 6, k)
        blocks = ends.reshape(len(self.starts), 4, 3, -1)
        local = np.einsum("eij,eajk->eaik", self.triads, blocks).reshape(
            len(self.starts), 12, -1)
        forces = np.einsum("eij,ejk->eik", self.stiffness, local)
        return forces[..., 0] if single else forces

    def shear_energy(self, nodal: np.ndarray, shear_coefficient: float) -> float:
        """Strain energy of the transverse shear forces of a nodal field if the elements
        were shear-flexible (Timoshenko): sum L (V_y^2 + V_z^2) / (2 kappa G A).

        Euler-Bernoulli elements carry no shear strain; this is the energy their shear
        forces would store with the shear coefficient ``kappa`` (a first-order estimate of
        what Timoshenko elements add).

        Parameters
        ----------
        nodal : ndarray, shape (6 nodes,)
            The six global DOFs of every node (SI: m, rad).
        shear_coefficient : float
            kappa, dimensionless (5/6 for a solid rectangle, about 0.5 for a thin tube).

        Returns
        -------
        float
            J per unit field amplitude squared.
        """
        kappa = check_positive("shear_coefficient", shear_coefficient)
        forces = self.end_forces(nodal)
        shear = forces[:, 1] ** 2 + forces[:, 2] ** 2  # constant along a Hermite element
        return float(np.sum(self.lengths * shear / (2 * kappa * self.shear_modulus
                                                     * self.area)))
