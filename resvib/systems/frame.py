"""Planar Euler-Bernoulli frames (thesis sections 2.5-2.6, eq. 2.47-2.57).

A :class:`PlanarFrame` holds nodes (x, y), elements with their own material and
section, fixed DOFs, lumped masses and rotary inertias, springs to ground, rotational
springs joining coincident nodes (motor joints), Rayleigh damping and named inputs and
outputs. :meth:`PlanarFrame.assemble` returns sparse (``scipy.sparse``) M, C, K, B0 and
output matrices over the free DOFs; :meth:`PlanarFrame.linear_model` returns the
:class:`~resvib.model.LinearModel` on which modal analysis, the integrators, metrics
and control work unchanged.

Conventions
-----------
Every node has three DOFs in the global axes: ``"x"`` and ``"y"`` translations (m) and
the rotation ``"rz"`` about z (rad, counter-clockwise). Element matrices
(:mod:`resvib.systems.frame_elements`, with the sections and the stations of a member)
come from the SymPy-derived code in :mod:`resvib.generated.beam` in local axes (u along
the element from its start node to its end node, v perpendicular, th = dv/dx) and are
rotated by eq. 2.51-2.52: k_g = T^T k_l T, m_g = T^T m_l T, with d_l = T d_g (the thesis prints
d_g = T d_l and f_g = T f_l; with T orthogonal the consistent relations are
d_g = T^T d_l and f_g = T^T f_l).

DOF numbering: node by node in the order the nodes were added (x, y, rz each),
skipping fixed DOFs and DOFs that a joint shares with an earlier node; so a frame whose
nodes are added along its members has a small bandwidth and Newmark's banded
Cholesky path engages. ``ordering="rcm"`` renumbers the nodes by reverse Cuthill-McKee
for other topologies. Coordinate names are ``n{node}_{dof}`` (e.g. ``n3_y``).

Joints: :meth:`PlanarFrame.add_joint` makes a second node at the same point share the
first node's translations (exact DOF sharing, no penalty stiffness) and joins the two
rotations by a rotational spring k (N m/rad): k = inf shares the rotation too (a rigid
joint), k = 0 is a hinge.

Rayleigh damping: :func:`rayleigh_coefficients` gives (a, b) for two target ratios at two
frequencies, :func:`rayleigh_damping_ratios` the ratios that (a, b) give.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse

from ..errors import ResvibError, check_count, check_finite, check_nonnegative, check_positive
from ..generated import beam as generated
from ..model import LinearModel
from .frame_elements import FrameElement, Section, element_matrices, member_stations, transformation

__all__ = ["DOFS", "FrameMatrices", "PlanarFrame", "rayleigh_coefficients",
           "rayleigh_damping_ratios"]

#: DOF names of a planar-frame node: translations x, y (m), rotation rz (rad).
DOFS = ("x", "y", "rz")


def _dof(dof: str) -> int:
    if dof not in DOFS:
        raise ResvibError(f"dof = {dof!r}: must be one of {', '.join(DOFS)}")
    return DOFS.index(dof)


@dataclass(frozen=True)
class FrameMatrices:
    """Sparse matrices of an assembled frame over its free DOFs (SI units).

    Attributes
    ----------
    M, C, K : scipy.sparse.csr_matrix, shape (n, n)
        Mass, damping (Rayleigh) and stiffness.
    B0 : scipy.sparse.csr_matrix, shape (n, m)
        Input matrix: one column per named input (force N or moment N m per unit signal).
    output_matrix : scipy.sparse.csr_matrix, shape (p, n)
        One row per named output.
    input_names, output_names, coordinate_names : tuple of str
    """

    M: scipy.sparse.csr_matrix
    C: scipy.sparse.csr_matrix
    K: scipy.sparse.csr_matrix
    B0: scipy.sparse.csr_matrix
    output_matrix: scipy.sparse.csr_matrix
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    coordinate_names: tuple[str, ...]

    @property
    def n_dof(self) -> int:
        """Number of free DOFs."""
        return self.M.shape[0]

    @property
    def bandwidth(self) -> int:
        """Largest |i - j| of a non-zero entry of M, C or K."""
        total = abs(self.M) + abs(self.K) + abs(self.C)
        coo = total.tocoo()
        return int(np.max(np.abs(coo.row - coo.col))) if coo.nnz else 0


def rayleigh_coefficients(
    damping_ratios: Sequence[float], frequencies_hz: Sequence[float]
) -> tuple[float, float]:
    """(a, b) of C = a M + b K (eq. 2.57) giving two target damping ratios.

    zeta(omega) = a / (2 omega) + b omega / 2 is solved at the two frequencies.

    Parameters
    ----------
    damping_ratios : (zeta_1, zeta_2)
        Target damping ratios (dimensionless, >= 0).
    frequencies_hz : (f_1, f_2)
        Distinct frequencies, Hz, > 0.

    Returns
    -------
    (a, b) : float
        Mass coefficient a (1/s) and stiffness coefficient b (s).

    Raises
    ------
    ResvibError
        For bad targets, or targets that need a < 0 or b < 0 (not a passive damping).
    """
    if len(damping_ratios) != 2 or len(frequencies_hz) != 2:
        raise ResvibError(
            f"damping_ratios = {damping_ratios!r}, frequencies_hz = {frequencies_hz!r}: "
            "need two of each"
        )
    z1, z2 = (check_nonnegative(f"damping_ratios[{i}]", z) for i, z in enumerate(damping_ratios))
    f1, f2 = (check_positive(f"frequencies_hz[{i}]", f) for i, f in enumerate(frequencies_hz))
    if f1 == f2:
        raise ResvibError(f"frequencies_hz = {frequencies_hz!r}: the two must differ")
    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    a, b = np.linalg.solve([[0.5 / w1, 0.5 * w1], [0.5 / w2, 0.5 * w2]], [z1, z2])
    if a < 0 or b < 0:
        raise ResvibError(f"damping_ratios = {tuple(damping_ratios)!r} at "
                          f"{tuple(frequencies_hz)!r} Hz: give a = {a:.4g}, b = {b:.4g}; "
                          "Rayleigh damping needs both >= 0")
    return float(a), float(b)


def rayleigh_damping_ratios(a: float, b: float, frequencies_hz) -> np.ndarray:
    """zeta = a / (2 omega) + b omega / 2 of Rayleigh damping at ``frequencies_hz`` (Hz).

    Parameters
    ----------
    a : float
        1/s.
    b : float
        s.
    frequencies_hz : float or array_like
        Hz.

    Returns
    -------
    ndarray
        zeta, dimensionless.
    """
    omega = 2 * np.pi * np.asarray(frequencies_hz, dtype=float)
    with np.errstate(divide="ignore"):
        return a / (2 * omega) + b * omega / 2


class _UnionFind:
    def __init__(self, size: int) -> None:
        self.parent = list(range(size))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)  # the earlier DOF owns the class


class PlanarFrame:
    """A planar frame of Euler-Bernoulli elements, assembled sparse.

    Parameters
    ----------
    name : str
        Label of the LinearModel.

    Examples
    --------
    A cantilever of 10 elements with a tip force and a tip output:

    >>> frame = PlanarFrame("cantilever")
    >>> section = Section.rectangle(68e9, 2800, 0.0254, 0.0008)
    >>> nodes = frame.add_member(frame.add_node(0, 0), (0.504, 0), section, elements=10)
    >>> frame.fix(nodes[0])
    >>> frame.add_force("F", nodes[-1], "y")
    >>> frame.add_output("tip_y", nodes[-1], "y")
    >>> model = frame.linear_model()
    >>> round(float(model.modes(count=1).natural_frequencies_hz[0]), 3)
    2.507
    """

    def __init__(self, name: str = "frame") -> None:
        self.name = str(name)
        self._nodes: list[tuple[float, float]] = []
        self._elements: list[FrameElement] = []
        self._fixed: set[tuple[int, int]] = set()
        self._masses: dict[int, list[float]] = {}
        self._springs: list[tuple[int, int, float]] = []
        self._joints: list[tuple[int, int, float]] = []
        self._inputs: dict[str, dict[tuple[int, int], float]] = {}
        self._distributed: dict[str, list[tuple[int, float, float, bool]]] = {}
        self._outputs: dict[str, dict[tuple[int, int], float]] = {}
        self.rayleigh: tuple[float, float] = (0.0, 0.0)

    # ------------------------------------------------------------------ geometry
    @property
    def nodes(self) -> tuple[tuple[float, float], ...]:
        """Node coordinates (x, y), m, in node order."""
        return tuple(self._nodes)

    @property
    def elements(self) -> tuple[FrameElement, ...]:
        """The elements in the order they were added."""
        return tuple(self._elements)

    def add_node(self, x: float, y: float) -> int:
        """Add a node at (x, y) (m); return its index.

        Parameters
        ----------
        x, y : float
            Coordinates, m.

        Returns
        -------
        int
            The node's index.
        """
        self._nodes.append((check_finite("x", x), check_finite("y", y)))
        return len(self._nodes) - 1

    def find_node(self, x: float, y: float, tolerance: float = 1e-9) -> int:
        """Index of the first node within ``tolerance`` (m) of (x, y).

        Parameters
        ----------
        x, y : float
            Coordinates, m.
        tolerance : float
            Distance, m.

        Returns
        -------
        int

        Raises
        ------
        ResvibError
            If no node lies that close.
        """
        for i, (xi, yi) in enumerate(self._nodes):
            if math.hypot(xi - x, yi - y) <= tolerance:
                return i
        raise ResvibError(f"node at ({x}, {y}): no node within {tolerance} m")

    def _node(self, node: int, label: str = "node") -> int:
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)):
            raise ResvibError(f"{label} = {node!r}: must be a node index")
        if not 0 <= int(node) < len(self._nodes):
            raise ResvibError(
                f"{label} = {node}: no such node (the frame has {len(self._nodes)} nodes)"
            )
        return int(node)

    def add_element(self, start: int, end: int, section: Section) -> int:
        """Add an element from node ``start`` to node ``end``; return its index.

        Parameters
        ----------
        start, end : int
            Node indices.
        section : Section
            Its cross-section and material.

        Returns
        -------
        int
            The element's index.
        """
        start, end = self._node(start, "start"), self._node(end, "end")
        if not isinstance(section, Section):
            raise ResvibError(f"section = {section!r}: must be a Section")
        (x1, y1), (x2, y2) = self._nodes[start], self._nodes[end]
        if math.hypot(x2 - x1, y2 - y1) <= 0.0:
            raise ResvibError(
                f"element {start}-{end}: the nodes coincide at ({x1}, {y1}); "
                "an element needs a length > 0"
            )
        self._elements.append(FrameElement(start, end, section))
        return len(self._elements) - 1

    def add_member(
        self,
        start: int,
        end: int | Sequence[float],
        section: Section,
        elements: int = 1,
        stations: Iterable[float] = (),
    ) -> list[int]:
        """A straight member of ``elements`` equal elements, with extra nodes at ``stations``.

        Parameters
        ----------
        start : int
            Existing start node.
        end : int or (x, y)
            Existing end node, or the coordinates (m) of a new end node, which is then
            added after the interior nodes (numbering along the member).
        section : Section
        elements : int
            Number of equal divisions, >= 1.
        stations : iterable of float
            Distances from the start node (m, inside the member) where a node is placed
            as well (for a lumped mass, a spring or a force), splitting an element.

        Returns
        -------
        list of int
            The member's nodes from start to end.
        """
        start = self._node(start, "start")
        count = check_count("elements", elements)
        x0, y0 = self._nodes[start]
        if isinstance(end, (int, np.integer)) and not isinstance(end, bool):
            end_node: int | None = self._node(end, "end")
            x1, y1 = self._nodes[end_node]
        else:
            try:
                x1, y1 = (check_finite("end", v) for v in end)
            except (TypeError, ValueError):
                raise ResvibError(f"end = {end!r}: must be a node index or (x, y)") from None
            end_node = None
        length = math.hypot(x1 - x0, y1 - y0)
        if not length > 0.0:
            raise ResvibError(f"member from node {start}: end {end!r} is at the same point")
        points = member_stations(length, count, stations)
        nodes = [start]
        for s in points[1:-1]:
            nodes.append(self.add_node(x0 + (x1 - x0) * s / length, y0 + (y1 - y0) * s / length))
        nodes.append(self.add_node(x1, y1) if end_node is None else end_node)
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            self.add_element(a, b, section)
        return nodes

    # ------------------------------------------------------------ supports, masses
    def fix(self, node: int, dofs: str | Iterable[str] = "all") -> None:
        """Fix DOFs of ``node``: ``"all"`` (clamped), ``("x", "y")`` (pinned), or a subset.

        Parameters
        ----------
        node : int
            Node index.
        dofs : str or iterable of str
            ``"all"`` or DOF names among ``x``, ``y``, ``rz``.
        """
        node = self._node(node)
        names = DOFS if dofs == "all" else ((dofs,) if isinstance(dofs, str) else tuple(dofs))
        for name in names:
            self._fixed.add((node, _dof(name)))

    def add_mass(self, node: int, mass: float = 0.0, rotary_inertia: float = 0.0) -> None:
        """Lump a mass (kg, in x and y) and a rotary inertia (kg m^2, in rz) at ``node``.

        Parameters
        ----------
        node : int
            Node index.
        mass : float
            kg, in x and y.
        rotary_inertia : float
            kg m^2, in rz.
        """
        node = self._node(node)
        m = check_nonnegative("mass", mass)
        j = check_nonnegative("rotary_inertia", rotary_inertia)
        entry = self._masses.setdefault(node, [0.0, 0.0, 0.0])
        entry[0] += m
        entry[1] += m
        entry[2] += j

    def add_spring(self, node: int, dof: str, stiffness: float) -> None:
        """A spring from DOF ``dof`` of ``node`` to ground (N/m, or N m/rad for rz).

        Parameters
        ----------
        node : int
            Node index.
        dof : {"x", "y", "rz"}
            The DOF.
        stiffness : float
            N/m, or N m/rad for rz.
        """
        self._springs.append(
            (self._node(node), _dof(dof), check_nonnegative("stiffness", stiffness))
        )

    def add_joint(self, node_a: int, node_b: int, stiffness: float = math.inf) -> None:
        """Join coincident nodes: shared translations, a rotational spring k (N m/rad).

        ``stiffness = inf`` shares the rotation as well (rigid joint); 0 is a hinge.
        A motor joint (thesis Figure 2.26, eq. 2.56) is a joint between a fixed node
        and the first node of the link.

        Parameters
        ----------
        node_a, node_b : int
            Node indices (coincident).
        stiffness : float
            k, N m/rad (inf: rigid).
        """
        a, b = self._node(node_a, "node_a"), self._node(node_b, "node_b")
        if a == b:
            raise ResvibError(f"joint {a}-{b}: needs two different nodes")
        (xa, ya), (xb, yb) = self._nodes[a], self._nodes[b]
        scale = max(1.0, abs(xa), abs(ya))
        if math.hypot(xa - xb, ya - yb) > 1e-9 * scale:
            raise ResvibError(
                f"joint {a}-{b}: nodes at ({xa}, {ya}) and ({xb}, {yb}) must coincide"
            )
        k = float(stiffness)
        if not (k == math.inf or (math.isfinite(k) and k >= 0.0)):
            raise ResvibError(f"stiffness = {stiffness!r}: must be >= 0 or inf")
        self._joints.append((a, b, k))

    # ------------------------------------------------------------- inputs, outputs
    def add_force(self, name: str, node: int, dof: str, scale: float = 1.0) -> None:
        """Input ``name`` acting as a force (N, x or y) or moment (N m, rz) at ``node``.

        Calling again with the same name adds another point to the same input.

        Parameters
        ----------
        name : str
            The input's name.
        node : int
            Node index.
        dof : {"x", "y", "rz"}
            The DOF it acts on.
        scale : float
            Force per unit signal, N (N m for rz).
        """
        key = (self._node(node), _dof(dof))
        column = self._inputs.setdefault(str(name), {})
        column[key] = column.get(key, 0.0) + check_finite("scale", scale)

    def add_distributed_input(
        self,
        name: str,
        elements: Iterable[int],
        qx: float = 0.0,
        qy: float = 0.0,
        local: bool = True,
    ) -> None:
        """Input ``name`` as a uniform load (qx, qy) N/m per unit signal on ``elements``.

        The equivalent nodal loads come from the generated consistent load vector
        (eq. 2.50, with -q L^2/12 at the far node). ``local`` gives (qx, qy) along the
        element axes; otherwise along the global axes.

        Parameters
        ----------
        name : str
            The input's name.
        elements : iterable of int
            Element indices.
        qx, qy : float
            Load per unit signal, N/m.
        local : bool
            Along the element axes (True) or the global axes.
        """
        qx, qy = check_finite("qx", qx), check_finite("qy", qy)
        items = self._distributed.setdefault(str(name), [])
        for e in elements:
            if not 0 <= int(e) < len(self._elements):
                raise ResvibError(f"element = {e}: no such element")
            items.append((int(e), qx, qy, bool(local)))
        self._inputs.setdefault(str(name), {})

    def add_output(self, name: str, node: int, dof: str, scale: float = 1.0) -> None:
        """Output ``name`` = scale x DOF ``dof`` of ``node`` (m or rad); repeats add up.

        Parameters
        ----------
        name : str
            The output's name.
        node : int
            Node index.
        dof : {"x", "y", "rz"}
            The DOF.
        scale : float
            Weight, dimensionless.
        """
        key = (self._node(node), _dof(dof))
        row = self._outputs.setdefault(str(name), {})
        row[key] = row.get(key, 0.0) + check_finite("scale", scale)

    def set_rayleigh(self, a: float, b: float) -> None:
        """Rayleigh damping C = a M + b K (eq. 2.57): a in 1/s, b in s, both >= 0.

        Parameters
        ----------
        a : float
            1/s.
        b : float
            s.
        """
        self.rayleigh = (check_nonnegative("a", a), check_nonnegative("b", b))

    def set_damping_ratios(
        self, damping_ratios: Sequence[float], frequencies_hz: Sequence[float]
    ) -> tuple[float, float]:
        """Rayleigh damping with two target ratios at two frequencies; returns (a, b).

        Parameters
        ----------
        damping_ratios : sequence of float
            Two target ratios zeta, dimensionless.
        frequencies_hz : sequence of float
            The two frequencies, Hz.

        Returns
        -------
        a : float
            1/s.
        b : float
            s.
        """
        a, b = rayleigh_coefficients(damping_ratios, frequencies_hz)
        self.rayleigh = (a, b)
        return a, b

    # ------------------------------------------------------------------ numbering
    def dof_numbers(self, ordering: str = "nodes") -> np.ndarray:
        """Global DOF index of every (node, dof), shape (nodes, 3); -1 where fixed.

        Parameters
        ----------
        ordering : {"nodes", "rcm"}
            Node order as added, or reverse Cuthill-McKee of the node graph.

        Returns
        -------
        ndarray of int, shape (nodes, 3)
        """
        n_nodes = len(self._nodes)
        if n_nodes == 0:
            raise ResvibError("the frame has no nodes")
        sets = _UnionFind(3 * n_nodes)
        for a, b, k in self._joints:
            sets.union(3 * a, 3 * b)
            sets.union(3 * a + 1, 3 * b + 1)
            if k == math.inf:
                sets.union(3 * a + 2, 3 * b + 2)
        fixed_roots = {sets.find(3 * node + d) for node, d in self._fixed}
        order = self._node_order(ordering)
        numbers = -np.ones((n_nodes, 3), dtype=int)
        assigned: dict[int, int] = {}
        for node in order:
            for d in range(3):
                root = sets.find(3 * node + d)
                if root in fixed_roots:
                    continue
                if root not in assigned:
                    assigned[root] = len(assigned)
                numbers[node, d] = assigned[root]
        return numbers

    def _node_order(self, ordering: str) -> list[int]:
        n_nodes = len(self._nodes)
        if ordering == "nodes":
            return list(range(n_nodes))
        if ordering != "rcm":
            raise ResvibError(f"ordering = {ordering!r}: must be 'nodes' or 'rcm'")
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        rows, cols = [], []
        for e in self._elements:
            rows += [e.start, e.end]
            cols += [e.end, e.start]
        for a, b, _ in self._joints:
            rows += [a, b]
            cols += [b, a]
        graph = scipy.sparse.csr_matrix(
            (np.ones(len(rows)), (rows, cols)), shape=(n_nodes, n_nodes)
        )
        return [int(i) for i in reverse_cuthill_mckee(graph, symmetric_mode=True)]

    def _coordinate_names(self, numbers: np.ndarray) -> tuple[str, ...]:
        names = [""] * int(numbers.max() + 1) if numbers.size and numbers.max() >= 0 else []
        for node in range(numbers.shape[0]):
            for d in range(3):
                index = numbers[node, d]
                if index >= 0 and not names[index]:
                    names[index] = f"n{node}_{DOFS[d]}"
        return tuple(names)

    def dof_index(self, node: int, dof: str, ordering: str = "nodes") -> int:
        """Index in the model coordinates of DOF ``dof`` of ``node`` (error if fixed).

        Parameters
        ----------
        node : int
            Node index.
        dof : {"x", "y", "rz"}
            The DOF.
        ordering : {"nodes", "rcm"}
            See :meth:`dof_numbers`.

        Returns
        -------
        int
        """
        index = int(self.dof_numbers(ordering)[self._node(node), _dof(dof)])
        if index < 0:
            raise ResvibError(f"node {node} dof {dof!r}: is fixed (not a model coordinate)")
        return index

    # ------------------------------------------------------------------ assembly
    def assemble(self, ordering: str = "nodes") -> FrameMatrices:
        """Sparse M, C, K, B0 and output matrix over the free DOFs.

        Parameters
        ----------
        ordering : {"nodes", "rcm"}
            See :meth:`dof_numbers`.

        Returns
        -------
        FrameMatrices
            SI units.

        Raises
        ------
        ResvibError
            For a frame without elements, without free DOFs, or an input on a fixed DOF.
        """
        if not self._elements:
            raise ResvibError("the frame has no elements")
        numbers = self.dof_numbers(ordering)
        n = int(numbers.max()) + 1
        if n <= 0:
            raise ResvibError("every DOF of the frame is fixed: nothing to analyse")
        rows: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        k_values: list[np.ndarray] = []
        m_values: list[np.ndarray] = []
        for e in self._elements:
            k, m = element_matrices(self._nodes[e.start], self._nodes[e.end], e.section)
            index = np.concatenate([numbers[e.start], numbers[e.end]])
            keep = index >= 0
            idx = index[keep]
            r, c = np.meshgrid(idx, idx, indexing="ij")
            rows.append(r.ravel())
            cols.append(c.ravel())
            k_values.append(k[np.ix_(keep, keep)].ravel())
            m_values.append(m[np.ix_(keep, keep)].ravel())
        diag_k = np.zeros(n)
        diag_m = np.zeros(n)
        for node, (mx, my, jz) in self._masses.items():
            for d, value in enumerate((mx, my, jz)):
                if numbers[node, d] >= 0:
                    diag_m[numbers[node, d]] += value
        for node, d, k in self._springs:
            if numbers[node, d] >= 0:
                diag_k[numbers[node, d]] += k
        joint_rows, joint_cols, joint_values = [], [], []
        for a, b, k in self._joints:
            if k == math.inf or k == 0.0:
                continue
            ia, ib = numbers[a, 2], numbers[b, 2]
            for i, j, v in ((ia, ia, k), (ib, ib, k), (ia, ib, -k), (ib, ia, -k)):
                if i >= 0 and j >= 0:
                    joint_rows.append(i)
                    joint_cols.append(j)
                    joint_values.append(v)
        r = np.concatenate(rows + [np.arange(n), np.array(joint_rows, dtype=int)])
        c = np.concatenate(cols + [np.arange(n), np.array(joint_cols, dtype=int)])
        kv = np.concatenate(k_values + [diag_k, np.array(joint_values, dtype=float)])
        mv = np.concatenate(m_values + [diag_m, np.zeros(len(joint_values))])
        stiffness = scipy.sparse.csr_matrix((kv, (r, c)), shape=(n, n))
        mass = scipy.sparse.csr_matrix((mv, (r, c)), shape=(n, n))
        stiffness = ((stiffness + stiffness.T) * 0.5).tocsr()
        mass = ((mass + mass.T) * 0.5).tocsr()
        stiffness.eliminate_zeros()
        mass.eliminate_zeros()
        a, b = self.rayleigh
        damping = (a * mass + b * stiffness).tocsr()
        input_names = tuple(self._inputs)
        b0 = np.zeros((n, len(input_names)))
        for j, name in enumerate(input_names):
            for (node, d), scale in self._inputs[name].items():
                if numbers[node, d] < 0:
                    raise ResvibError(
                        f"input {name!r}: node {node} dof {DOFS[d]!r} is fixed; "
                        "a load there acts on the support only"
                    )
                b0[numbers[node, d], j] += scale
            for e, qx, qy, local in self._distributed.get(name, []):
                b0[:, j] += self._distributed_column(e, qx, qy, local, numbers, n)
        output_names = tuple(self._outputs)
        out = np.zeros((len(output_names), n))
        for i, name in enumerate(output_names):
            for (node, d), scale in self._outputs[name].items():
                if numbers[node, d] >= 0:
                    out[i, numbers[node, d]] += scale
        return FrameMatrices(
            mass, damping, stiffness, scipy.sparse.csr_matrix(b0), scipy.sparse.csr_matrix(out),
            input_names, output_names, self._coordinate_names(numbers),
        )

    def _distributed_column(self, e, qx, qy, local, numbers, n) -> np.ndarray:
        element = self._elements[e]
        (x1, y1), (x2, y2) = self._nodes[element.start], self._nodes[element.end]
        angle = math.atan2(y2 - y1, x2 - x1)
        length = math.hypot(x2 - x1, y2 - y1)
        if not local:  # global (qx, qy) into the element axes
            c, s = math.cos(angle), math.sin(angle)
            qx, qy = c * qx + s * qy, -s * qx + c * qy
        f_local = np.array(generated.planar_loads(qx, qy, length), dtype=float)
        f_global = transformation(angle).T @ f_local
        index = np.concatenate([numbers[element.start], numbers[element.end]])
        column = np.zeros(n)
        for i, value in zip(index, f_global, strict=True):
            if i >= 0:
                column[i] += value
        return column

    def linear_model(self, ordering: str = "nodes") -> LinearModel:
        """The frame as a :class:`LinearModel` (dense matrices, named inputs and outputs).

        Without outputs, every coordinate is an output (the LinearModel default).

        Parameters
        ----------
        ordering : {"nodes", "rcm"}
            See :meth:`dof_numbers`.

        Returns
        -------
        LinearModel
        """
        parts = self.assemble(ordering)
        outputs = parts.output_matrix.toarray() if parts.output_names else None
        return LinearModel(
            parts.M.toarray(), parts.C.toarray(), parts.K.toarray(), B0=parts.B0.toarray(),
            input_names=parts.input_names, output_matrix=outputs,
            output_names=parts.output_names, coordinate_names=parts.coordinate_names,
            name=self.name, input_units=tuple(self._input_unit(n) for n in parts.input_names),
        )

    def _input_unit(self, name: str) -> str:
        """An input's unit: N for point forces (x, y), N m for moments (rz), else ""."""
        kinds = {d == DOFS.index("rz") for _, d in self._inputs[name]}
        if self._distributed.get(name) or len(kinds) != 1:
            return ""
        return "N m" if kinds == {True} else "N"

    def total_mass(self) -> float:
        """Mass of all elements plus the lumped masses, kg.

        Returns
        -------
        float
            kg.
        """
        total = 0.0
        for e in self._elements:
            (x1, y1), (x2, y2) = self._nodes[e.start], self._nodes[e.end]
            total += e.section.mass_per_length * math.hypot(x2 - x1, y2 - y1)
        return total + sum(m[0] for m in self._masses.values())
