"""A straight Euler-Bernoulli beam along x (thesis section 2.5, Table 2.6, Figure 2.23).

:class:`Beam` is the ``[beam]`` table of a model file: a rectangular strip of width b
and thickness h (A = b h, I = b h^3/12, bending in the x-y plane), divided into equal
elements, with a support at x = 0 (``"clamped"``: the cantilever; ``"pinned"``;
``"free"``) and one at x = L (``end_support``, default ``"free"``), lumped masses,
springs to ground and transverse force inputs at any position. It builds a
:class:`~resvib.systems.frame.PlanarFrame` and returns its
:class:`~resvib.model.LinearModel`.

A node is placed at every mass, spring and force position that is not already a
division point, splitting that element (so ``elements`` is the number of equal
divisions; the model may have a few more elements).

Model coordinates, node by node from x = 0 to x = L: ``n{k}_x`` (axial, m), ``n{k}_y``
(transverse, m), ``n{k}_rz`` (rotation, rad), the fixed DOFs of the supports left out.
With ``axial=False`` the axial DOFs are left out as well (for a straight beam they
decouple exactly from bending).

Inputs (transverse forces +y, N): ``F_tip`` at x = L (unless the end is supported),
then the named forces of the file and those of ``force_at``. Outputs (m, rad):
``y_<input>`` at every non-tip force, ``tip_x`` (with axial DOFs), ``tip_rz`` and
``tip_y`` last (the default output of a response).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import names
from ..errors import (
    ResvibError,
    check_finite,
    check_nonnegative,
    check_record,
)
from ..generated import beam as generated
from ..model import LinearModel
from .frame import PlanarFrame
from .frame_elements import Section, check_strip, member_stations

__all__ = ["LOADS", "SPRING_KINDS", "SUPPORTS", "Beam", "BeamMass", "BeamSpring",
           "eigenvalue_parameters"]

#: Supports of a beam end: fixed DOFs (x, y, rz) of the end node.
SUPPORTS = {"clamped": ("x", "y", "rz"), "pinned": ("x", "y"), "free": ()}
#: How a point force between nodes is put on the FE model.
LOADS = names.LOADS
#: Spring kinds: the DOF the spring acts on, and its unit.
SPRING_KINDS = {"translational": ("y", "N/m"), "rotational": ("rz", "N m/rad"),
                "axial": ("x", "N/m")}


@dataclass(frozen=True)
class BeamMass:
    """A lumped mass at ``position`` (m from x = 0): mass (kg, x and y), rotary inertia (kg m^2).

    Parameters
    ----------
    position : float
        m from x = 0.
    mass : float
        kg, acting in x and y.
    rotary_inertia : float
        kg m^2.
    """

    position: float
    mass: float = 0.0
    rotary_inertia: float = 0.0


@dataclass(frozen=True)
class BeamSpring:
    """A spring to ground at ``position`` (m from x = 0).

    ``kind = "translational"`` acts on the transverse displacement (N/m),
    ``"rotational"`` on the rotation (N m/rad), ``"axial"`` on the axial displacement (N/m).

    Parameters
    ----------
    position : float
        m from x = 0.
    stiffness : float
        N/m, or N m/rad for ``"rotational"``.
    kind : {"translational", "rotational", "axial"}
        The DOF the spring acts on (:data:`SPRING_KINDS`).
    """

    position: float
    stiffness: float
    kind: str = "translational"


def eigenvalue_parameters(support: str, end_support: str, count: int) -> np.ndarray:
    """First ``count`` elastic roots beta_n L of the Euler-Bernoulli frequency equation.

    omega_n = (beta_n L)^2 / L^2 sqrt(E I / (rho A)) (eq. 2.48, whose printed
    3.516, 22.03, 61.7 are (beta_n L)^2 of the cantilever). Rigid-body modes are not
    counted.

    Parameters
    ----------
    support, end_support : str
        Supports at x = 0 and x = L (``clamped``, ``pinned``, ``free``).
    count : int
        Number of roots.

    Returns
    -------
    ndarray
        beta_n L (dimensionless), ascending.
    """
    ends = tuple(sorted((support, end_support)))
    if ends == ("free", "free") or ends == ("clamped", "clamped"):
        def equation(b):
            return math.cos(b) - 1.0 / math.cosh(b)

        brackets = [(n * math.pi, (n + 1) * math.pi) for n in range(1, count + 1)]
    elif ends == ("clamped", "free"):
        def equation(b):
            return math.cos(b) + 1.0 / math.cosh(b)

        brackets = [(n * math.pi, (n + 1) * math.pi) for n in range(count)]
    elif ends in (("clamped", "pinned"), ("free", "pinned")):
        def equation(b):
            return math.sin(b) - math.cos(b) * math.tanh(b)

        brackets = [(n * math.pi, (n + 0.5) * math.pi) for n in range(1, count + 1)]
    elif ends == ("pinned", "pinned"):
        return np.pi * np.arange(1, count + 1, dtype=float)
    else:
        raise ResvibError(f"supports {support!r}, {end_support!r}: no closed form")
    import scipy.optimize  # here only: reading a model file needs no root finder

    return np.array([scipy.optimize.brentq(equation, a, b, xtol=1e-15, rtol=1e-15)
                     for a, b in brackets])


@dataclass(frozen=True)
class Beam:
    """A straight rectangular Euler-Bernoulli beam along x (the ``[beam]`` table).

    Parameters
    ----------
    youngs_modulus : float
        E > 0, Pa.
    density : float
        rho > 0, kg/m^3.
    length : float
        L > 0, m.
    width : float
        b > 0, m (out of the bending plane).
    thickness : float
        h > 0, m (in the bending plane); A = b h, I = b h^3 / 12.
    elements : int
        Number of equal elements, >= 1.
    support : {"clamped", "pinned", "free"}
        Support at x = 0 ("clamped" is the cantilever of Figure 2.22).
    end_support : {"free", "clamped", "pinned"}
        Support at x = L.
    masses : sequence of BeamMass or mappings
        Lumped masses (position m, mass kg, rotary_inertia kg m^2).
    springs : sequence of BeamSpring or mappings
        Springs to ground (position m, stiffness, kind).
    forces : mapping of name to position, or sequence of (name, position)
        Transverse force inputs (N) besides ``F_tip``.
    rayleigh : (a, b)
        Rayleigh damping C = a M + b K (eq. 2.57), a in 1/s, b in s; default (0, 0).
    name : str
        Label for reports.

    Examples
    --------
    The cantilever of Table 2.6 with a control force at Lc = 168 mm:

    >>> beam = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, elements=84)
    >>> model = beam.linear_model(force_at=0.168)
    >>> model.input_names, model.output_names
    (('F_tip', 'F_c'), ('y_F_c', 'tip_x', 'tip_rz', 'tip_y'))
    >>> [round(float(f), 3) for f in beam.bending_frequencies(3)]
    [2.507, 15.712, 43.995]
    """

    youngs_modulus: float
    density: float
    length: float
    width: float
    thickness: float
    elements: int
    support: str = "clamped"
    end_support: str = "free"
    masses: tuple[BeamMass, ...] = ()
    springs: tuple[BeamSpring, ...] = ()
    forces: tuple[tuple[str, float], ...] = ()
    rayleigh: tuple[float, float] = (0.0, 0.0)
    name: str = "beam"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        check_strip(self, ("youngs_modulus", "density", "length", "width", "thickness"))
        for key in ("support", "end_support"):
            value = getattr(self, key)
            if value not in SUPPORTS:
                raise ResvibError(
                    f"{key} = {value!r}: must be one of {', '.join(SUPPORTS)}"
                )
        masses = tuple(
            check_record(BeamMass, m, f"masses[{i}]")
            for i, m in enumerate(self.masses)
        )
        for i, m in enumerate(masses):
            self._check_position(f"masses[{i}].position", m.position)
            check_nonnegative(f"masses[{i}].mass", m.mass)
            check_nonnegative(f"masses[{i}].rotary_inertia", m.rotary_inertia)
        set_(self, "masses", masses)
        springs = tuple(
            check_record(BeamSpring, s, f"springs[{i}]")
            for i, s in enumerate(self.springs)
        )
        for i, s in enumerate(springs):
            self._check_position(f"springs[{i}].position", s.position)
            check_nonnegative(f"springs[{i}].stiffness", s.stiffness)
            if s.kind not in SPRING_KINDS:
                raise ResvibError(
                    f"springs[{i}].kind = {s.kind!r}: must be one of {', '.join(SPRING_KINDS)}"
                )
        set_(self, "springs", springs)
        forces = self.forces.items() if isinstance(self.forces, Mapping) else self.forces
        checked = []
        for i, item in enumerate(forces):
            try:
                label, position = item
            except (TypeError, ValueError):
                raise ResvibError(
                    f"forces[{i}] = {item!r}: must be (name, position)"
                ) from None
            checked.append((str(label), self._check_position(f"forces[{i}].position", position)))
        set_(self, "forces", tuple(checked))
        if len(self.rayleigh) != 2:
            raise ResvibError(f"rayleigh = {self.rayleigh!r}: must be (a, b)")
        set_(self, "rayleigh", (check_nonnegative("rayleigh[0]", self.rayleigh[0]),
                                check_nonnegative("rayleigh[1]", self.rayleigh[1])))
        set_(self, "name", str(self.name))

    def _check_position(self, label: str, position) -> float:
        x = check_finite(label, position)
        tolerance = 1e-9 * self.length
        if not -tolerance <= x <= self.length + tolerance:
            raise ResvibError(
                f"{label} = {position!r}: must lie on the beam, 0 ... {self.length} m"
            )
        return min(max(x, 0.0), self.length)

    # ----------------------------------------------------------------- properties
    @property
    def section(self) -> Section:
        """The rectangular section, A = b h and I = b h^3/12
        (:class:`~resvib.systems.frame_elements.Section`)."""
        return Section.rectangle(self.youngs_modulus, self.density, self.width, self.thickness)

    @property
    def area(self) -> float:
        """A = b h, m^2."""
        return self.width * self.thickness

    @property
    def second_moment(self) -> float:
        """I = b h^3 / 12, m^4."""
        return self.width * self.thickness**3 / 12.0

    # ------------------------------------------------------------------- building
    def _force_points(self, force_at) -> list[tuple[str, float]]:
        if force_at is None:
            extra: list[tuple[str, float]] = []
        elif isinstance(force_at, Mapping):
            extra = [(str(k), v) for k, v in force_at.items()]
        elif isinstance(force_at, (int, float, np.floating, np.integer)):
            extra = [("F_c", force_at)]
        else:
            values = list(force_at)
            extra = [(f"F_c{i + 1}", v) for i, v in enumerate(values)]
        extra = [(k, self._check_position(f"force_at[{k!r}]", v)) for k, v in extra]
        points = list(self.forces) + extra
        names = [k for k, _ in points]
        if "F_tip" in names or len(set(names)) != len(names):
            raise ResvibError(
                f"forces {names}: input names must be unique and not 'F_tip' (always the tip)"
            )
        return points

    def node_positions(self, force_at=None) -> np.ndarray:
        """x of every node (m), ascending: equal divisions plus mass, spring, force points.

        Parameters
        ----------
        force_at : float, sequence of float or mapping of name to float, optional
            Force positions, m (see :meth:`frame`).

        Returns
        -------
        ndarray
            m.
        """
        stations = [m.position for m in self.masses] + [s.position for s in self.springs]
        stations += [x for _, x in self._force_points(force_at)]
        return member_stations(self.length, self.elements, stations)

    def node_at(self, position: float, force_at=None) -> int:
        """Index of the node at ``position`` (m); error if there is none.

        Parameters
        ----------
        position : float
            m from x = 0.
        force_at : float, sequence of float or mapping of name to float, optional
            Force positions, m (see :meth:`frame`).

        Returns
        -------
        int

        Raises
        ------
        ResvibError
            If no node lies at ``position`` (to 1e-9 L).
        """
        xs = self.node_positions(force_at)
        k = int(np.argmin(np.abs(xs - position)))
        if abs(xs[k] - position) > 1e-9 * self.length:
            raise ResvibError(
                f"position = {position}: no node there (nearest {xs[k]} m); pass it as force_at"
            )
        return k

    def nearest_node_position(self, position: float) -> float:
        """The division point nearest ``position`` (m), e.g. to apply a load at a node.

        Parameters
        ----------
        position : float
            m from x = 0.

        Returns
        -------
        float
            m.
        """
        xs = member_stations(self.length, self.elements)
        return float(xs[int(np.argmin(np.abs(xs - position)))])

    def frame(self, force_at=None, axial: bool = True) -> PlanarFrame:
        """The beam as a :class:`~resvib.systems.frame.PlanarFrame` (nodes along x).

        Parameters
        ----------
        force_at : float, sequence of float or mapping of name to float, optional
            Extra transverse force inputs: a float is the input ``F_c`` at that
            position (m from x = 0), a sequence gives ``F_c1``, ``F_c2``, ..., a
            mapping names them. A node is placed at each.
        axial : bool
            Keep the axial DOFs (True) or fix them (False: bending only).

        Returns
        -------
        PlanarFrame
        """
        points = self._force_points(force_at)
        xs = self.node_positions(force_at)
        frame = PlanarFrame(self.name)
        nodes = [frame.add_node(float(x), 0.0) for x in xs]
        section = self.section
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            frame.add_element(a, b, section)
        root, tip = nodes[0], nodes[-1]
        if SUPPORTS[self.support]:
            frame.fix(root, SUPPORTS[self.support])
        if SUPPORTS[self.end_support]:
            frame.fix(tip, SUPPORTS[self.end_support])
        if not axial:
            for node in nodes:
                frame.fix(node, "x")

        def node(position: float) -> int:
            return int(np.argmin(np.abs(xs - position)))

        for m in self.masses:
            frame.add_mass(node(m.position), m.mass, m.rotary_inertia)
        for s in self.springs:
            dof = SPRING_KINDS[s.kind][0]
            if dof == "x" and not axial:
                continue
            frame.add_spring(node(s.position), dof, s.stiffness)
        fixed_at = {root: SUPPORTS[self.support], tip: SUPPORTS[self.end_support]}
        if "y" not in SUPPORTS[self.end_support]:
            frame.add_force("F_tip", tip, "y")
        for label, x in points:
            k = node(x)
            if "y" in fixed_at.get(k, ()):
                where = self.support if k == root else self.end_support
                raise ResvibError(
                    f"force {label!r} at {x} m: acts on the {where} support, where y is fixed"
                )
            frame.add_force(label, k, "y")
        for label, x in points:
            if node(x) != tip:
                frame.add_output(f"y_{label}", node(x), "y")
        if axial:
            frame.add_output("tip_x", tip, "x")
        frame.add_output("tip_rz", tip, "rz")
        frame.add_output("tip_y", tip, "y")
        frame.set_rayleigh(*self.rayleigh)
        return frame

    def linear_model(self, force_at=None, axial: bool = True) -> LinearModel:
        """The beam as a :class:`LinearModel` (see the module notes for names).

        Parameters
        ----------
        force_at : float, sequence of float or mapping of name to float, optional
            Extra transverse force inputs (see :meth:`frame`); e.g. ``force_at=0.168``
            adds the input ``F_c`` at x = 0.168 m and the output ``y_F_c``.
        axial : bool
            Keep the axial DOFs (default) or leave them out (bending only).

        Returns
        -------
        LinearModel
            M, C, K over the free DOFs; inputs ``F_tip`` and the forces (N); outputs
            ``y_*``, ``tip_x``, ``tip_rz``, ``tip_y`` (m, rad).
        """
        return self.frame(force_at, axial).linear_model()

    def bending_model(self) -> LinearModel:
        """The bending model, :meth:`linear_model` with ``axial=False`` (cached per beam).

        For a straight beam the axial DOFs decouple exactly from transverse forces and
        the tip displacement.

        Returns
        -------
        LinearModel
        """
        return _bending_model(self)

    def bending_frequencies(self, count: int = 3) -> np.ndarray:
        """The ``count`` lowest transverse natural frequencies (Hz), axial DOFs left out.

        Parameters
        ----------
        count : int
            Number of modes.

        Returns
        -------
        ndarray, shape (count,)
            Hz.
        """
        return self.bending_model().modes(count).natural_frequencies_hz

    def load_vectors(self, positions, load: str = "consistent",
                     label: str = "positions") -> np.ndarray:
        """Load vectors of a unit transverse force at each position, on the bending model.

        Parameters
        ----------
        positions : float or sequence of float
            x of the force, m (0 < x <= L).
        load : {"consistent", "node"}
            ``consistent``: the work-equivalent nodal forces and moments of a point force
            inside its element (the generated Hermite shape functions, exact nodal
            displacements for a static load); ``node``: a unit force on the y DOF of the
            nearest node.
        label : str
            Parameter name for error messages.

        Returns
        -------
        ndarray, shape (P, n)
            In the coordinates of :meth:`bending_model` (N, N m).

        Raises
        ------
        ResvibError
            For a position off the beam, an unknown load, or a force that acts only on
            fixed DOFs.
        """
        x = self.check_positions(positions, label)
        if load not in LOADS:
            raise ResvibError(f"load = {load!r}: must be one of {', '.join(LOADS)}")
        model = self.bending_model()
        names = {name: i for i, name in enumerate(model.coordinate_names)}
        nodes = self.node_positions()

        def index(node: int, dof: str) -> int:
            return names.get(f"n{node}_{dof}", -1)

        vectors = np.zeros((x.size, model.n_dof))
        for p, xp in enumerate(x):
            if load == "node":
                k = int(np.argmin(np.abs(nodes - xp)))
                entries = [(index(k, "y"), 1.0)]
            else:
                i = int(np.clip(np.searchsorted(nodes, xp, side="right") - 1, 0,
                                nodes.size - 2))
                h = nodes[i + 1] - nodes[i]
                f = generated.planar_point_loads(0.0, 1.0, (xp - nodes[i]) / h, h)
                entries = [(index(i, "y"), f[1]), (index(i, "rz"), f[2]),
                           (index(i + 1, "y"), f[4]), (index(i + 1, "rz"), f[5])]
            for j, value in entries:
                if j >= 0:
                    vectors[p, j] += value
            if not np.any(np.abs(vectors[p]) > 1e-12):
                where = label if x.size == 1 else f"{label}[{p}]"
                raise ResvibError(
                    f"{where} = {float(xp)!r}: the force acts on a support where y is fixed; "
                    f"it must act on the beam, 0 < x <= L = {self.length} m"
                )
        return vectors

    def applied_positions(self, positions, load: str = "consistent") -> np.ndarray:
        """Where a force at each position acts: x itself, or the nearest node, m.

        Parameters
        ----------
        positions : float or sequence of float
            m from x = 0.
        load : {"consistent", "node"}
            How the point force enters the FE model.

        Returns
        -------
        ndarray
            m.
        """
        x = self.check_positions(positions, "positions")
        if load == "consistent":
            return x
        nodes = self.node_positions()
        return nodes[np.argmin(np.abs(nodes[None, :] - x[:, None]), axis=1)]

    def check_positions(self, positions, label: str) -> np.ndarray:
        """Positions of forces on the beam as an array, m, or raise naming ``label``.

        Parameters
        ----------
        positions : float or sequence of float
            m from x = 0.
        label : str
            The parameter's name, for the message.

        Returns
        -------
        ndarray
            m.

        Raises
        ------
        ResvibError
            For a position that is not a finite number on the beam.
        """
        try:
            x = np.array(positions, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ResvibError(f"{label} = {positions!r}: must be numbers (m)") from None
        tolerance = 1e-9 * self.length
        for i, value in enumerate(x):
            if not math.isfinite(value) or not -tolerance <= value <= self.length + tolerance:
                where = label if x.size == 1 else f"{label}[{i}]"
                raise ResvibError(
                    f"{where} = {float(value)!r}: the control force must act on the beam, "
                    f"0 < x <= L = {self.length} m"
                )
        return np.clip(x, 0.0, self.length)

    def analytic_frequencies(self, count: int = 3) -> np.ndarray:
        """Euler-Bernoulli closed form omega_n = (beta_n L)^2 / L^2 sqrt(EI/(rho A)) (Hz).

        Only for a beam without masses and springs; rigid-body modes are not counted.

        Parameters
        ----------
        count : int
            Number of modes.

        Returns
        -------
        ndarray, shape (count,)
            Hz.

        Raises
        ------
        ResvibError
            For a beam with masses or springs.
        """
        if self.masses or self.springs:
            raise ResvibError("analytic_frequencies: only for a beam without masses and springs")
        beta = eigenvalue_parameters(self.support, self.end_support, count)
        scale = math.sqrt(self.youngs_modulus * self.second_moment / (self.density * self.area))
        return beta**2 / self.length**2 * scale / (2 * math.pi)


@functools.lru_cache(maxsize=32)
def _bending_model(beam: Beam) -> LinearModel:
    return beam.linear_model(axial=False)
