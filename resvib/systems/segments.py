"""Member interiors condensed onto their ends: exact coordinates for fine frame meshes.

A *segment* is a straight run of Euler-Bernoulli elements of one section and one
orientation between two *end* nodes, its other nodes carrying nothing that adds
stiffness or a constraint (lumped masses, forces and outputs may sit there). Hermite
elements are nodally exact for such a run's statics, so the static field of its end DOFs
(cubic bending, linear axial and twist: ``generated.beam.*_static_shape``) is what the
mesh reproduces at every interior node. Writing each interior node's DOFs relative to it,

    u_k = N(xi_k) [u_a; u_b] + w_k,

is an exact change of coordinates (``u = G c``, G square, unit diagonal) in which the
stiffness is block-diagonal: the ends carry the stiffness of *one* element of the whole
length L, the interior the stiffness of the clamped-clamped mesh, and there are no cross
terms (derive/beam.py proves both). Both blocks are written down, never computed as
G^T K G, so that a motion strain-free over the segment stays strain-free to round-off of
E I / L^3 instead of E I / h^3 (h the element length): on the 1 mm mesh of a 0.3 m member
the entries differ by 10^7. Masses, loads and outputs transform as G^T M G, G^T f, C G.

A builder finds its segments with :func:`find_segments` and prepares a
:class:`Condensation` once; per pose it builds G and the condensed stiffness from its own
element formulas. Nodes are numbered d DOFs each (d = 3 planar, 6 spatial) in the global
axes, and a condensed vector c keeps that layout: end nodes hold their displacements,
interior nodes their w.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse

__all__ = ["Condensation", "Segment", "find_segments"]

_PARALLEL = 1e-9  # sine of the angle below which two elements continue one another


@dataclass(frozen=True, eq=False)
class Segment:
    """A straight uniform run of elements from end node ``nodes[0]`` to ``nodes[-1]``.

    Attributes
    ----------
    nodes : ndarray of int
        Its nodes from one end to the other (two for a single element).
    elements : ndarray of int
        Its elements in the same order.
    positions : ndarray
        xi of every node: distance from ``nodes[0]`` over the length, dimensionless.
    length : float
        m.
    """

    nodes: np.ndarray
    elements: np.ndarray
    positions: np.ndarray
    length: float

    @property
    def interior(self) -> np.ndarray:
        """The nodes strictly between the ends (node indices, dimensionless)."""
        return self.nodes[1:-1]


def find_segments(starts: np.ndarray, ends: np.ndarray, xyz: np.ndarray, keys: np.ndarray,
                  keep: np.ndarray) -> tuple[Segment, ...]:
    """The segments of a mesh: maximal straight runs of elements with equal ``keys``.

    A node is an end if ``keep`` says so (supports, joints, springs), if it is not on
    exactly two elements, or if its two elements differ in key or direction.

    Parameters
    ----------
    starts, ends : ndarray of int, shape (E,)
        Element end nodes.
    xyz : ndarray, shape (N, 2) or (N, 3)
        Node positions, m.
    keys : ndarray of int, shape (E,)
        Elements with equal keys have equal section and orientation.
    keep : ndarray of bool, shape (N,)
        Nodes that must be segment ends.

    Returns
    -------
    tuple of Segment
        Every element in exactly one segment.
    """
    starts, ends = np.asarray(starts, dtype=int), np.asarray(ends, dtype=int)
    xyz = np.asarray(xyz, dtype=float)
    n, count = len(xyz), len(starts)
    node_of = np.concatenate([starts, ends])  # every (node, element, far end) incidence
    element_of = np.tile(np.arange(count), 2)
    far_of = np.concatenate([ends, starts])
    order = np.argsort(node_of, kind="stable")
    node_of, element_of, far_of = node_of[order], element_of[order], far_of[order]
    first = np.searchsorted(node_of, np.arange(n + 1))  # node p: incidences first[p]:first[p+1]
    degree = np.diff(first)
    is_end = np.array(keep, dtype=bool) | (degree != 2)
    inner = np.flatnonzero(degree == 2)
    e, f = element_of[first[inner]], element_of[first[inner] + 1]
    d = xyz[far_of[first[inner]]] - xyz[inner]  # to the far ends of the two elements
    g = xyz[far_of[first[inner] + 1]] - xyz[inner]
    cross = (np.linalg.norm(np.cross(d, g), axis=1) if xyz.shape[1] == 3
             else np.abs(d[:, 0] * g[:, 1] - d[:, 1] * g[:, 0]))
    straight = (np.einsum("ij,ij->i", d, g) < 0.0) & (
        cross <= _PARALLEL * np.linalg.norm(d, axis=1) * np.linalg.norm(g, axis=1))
    is_end[inner[(keys[e] != keys[f]) | ~straight]] = True
    incident = [element_of[first[p]:first[p + 1]].tolist() for p in range(n)]
    segments: list[Segment] = []
    used = np.zeros(len(starts), dtype=bool)

    def walk(a: int, e: int) -> None:
        nodes, elements = [a], []
        node = a
        while True:
            used[e] = True
            elements.append(e)
            node = int(ends[e] if starts[e] == node else starts[e])
            nodes.append(node)
            if is_end[node]:
                break
            e = next(f for f in incident[node] if f != e)
        points = xyz[nodes]
        chord = points[-1] - points[0]
        length = float(np.linalg.norm(chord))
        positions = (points - points[0]) @ chord / length**2
        positions[0], positions[-1] = 0.0, 1.0
        segments.append(Segment(np.array(nodes), np.array(elements), positions, length))

    for a in np.flatnonzero(is_end).tolist():
        for e in incident[a]:
            if not used[e]:
                walk(a, e)
    for e in np.flatnonzero(~used).tolist():  # a closed ring without an end: one by one
        is_end[starts[e]] = is_end[ends[e]] = True
        walk(int(starts[e]), e)
    return tuple(segments)


class Condensation:
    """The change of coordinates u = G c of a mesh's segments, prepared once.

    Everything that depends only on the segments (the interior nodes, the static shapes
    at their xi, the places of every entry) is computed here; :meth:`expansion` and
    :meth:`stiffness` then take what a pose changes (the segments' axes, the element
    matrices in global axes).

    Parameters
    ----------
    segments : tuple of Segment
    element_dofs : ndarray of int, shape (E, 2d)
        The global DOFs of every element (start node's, then end node's).
    shape : callable
        ``shape(xi, L)``: the local static shape, nested (d x 2d) lists of scalars and
        arrays (``generated.beam.planar_static_shape`` or ``frame3d_static_shape``).
    count : int
        Number of nodes N.
    """

    def __init__(self, segments: tuple[Segment, ...], element_dofs: np.ndarray,
                 shape: Callable[[np.ndarray, np.ndarray], list], count: int) -> None:
        self.segments = segments
        dofs = element_dofs.shape[1] // 2
        self.dofs, self.size = dofs, dofs * count
        self.interior = np.zeros(count, dtype=bool)
        for seg in segments:
            self.interior[seg.interior] = True
        self.long = [i for i, seg in enumerate(segments) if seg.interior.size]
        eye = np.arange(dofs)
        rows, cols, local, owner = [], [], [], []
        for i in self.long:
            seg = segments[i]
            xi = seg.positions[1:-1]
            block = np.empty((2 * dofs, dofs, xi.size))  # (column, row, node)
            for r, row in enumerate(shape(xi, np.full(xi.size, seg.length))):
                for c, value in enumerate(row):
                    block[c, r] = value
            local.append(np.moveaxis(block, 2, 0).transpose(0, 2, 1))  # (k, d, 2d)
            row_index = dofs * seg.interior[:, None] + eye  # (k, d)
            col_index = np.concatenate([dofs * seg.nodes[0] + eye, dofs * seg.nodes[-1] + eye])
            rows.append(np.repeat(row_index, 2 * dofs, axis=1).ravel())
            cols.append(np.tile(col_index, (seg.interior.size, dofs)).ravel())
            owner.append(np.full(seg.interior.size, len(owner)))
        self._local = np.concatenate(local) if local else np.zeros((0, dofs, 2 * dofs))
        self._path = None  # expansion's einsum contraction order
        self._owner = np.concatenate(owner) if owner else np.zeros(0, dtype=int)
        self._g_rows = np.concatenate([np.arange(self.size)] + rows)
        self._g_cols = np.concatenate([np.arange(self.size)] + cols)
        # the stiffness: elements' entries between interior DOFs, whole single elements
        inner = np.repeat(self.interior, dofs)[element_dofs]  # (E, 2d)
        single = np.zeros(len(element_dofs), dtype=bool)
        for seg in segments:
            if seg.elements.size == 1:
                single[seg.elements] = True
        self._mask = (inner[:, :, None] & inner[:, None, :]) | single[:, None, None]
        shape3 = (len(element_dofs), 2 * dofs, 2 * dofs)
        where = [np.concatenate([dofs * segments[i].nodes[0] + eye,
                                 dofs * segments[i].nodes[-1] + eye]) for i in self.long]
        self._k_rows = np.concatenate(
            [np.broadcast_to(element_dofs[:, :, None], shape3)[self._mask]]
            + [np.repeat(w, 2 * dofs) for w in where])
        self._k_cols = np.concatenate(
            [np.broadcast_to(element_dofs[:, None, :], shape3)[self._mask]]
            + [np.tile(w, 2 * dofs) for w in where])

    def expansion(self, rotations: np.ndarray) -> scipy.sparse.csr_matrix:
        """G of u = G c: interior rows N(xi) on their segment's ends, identity elsewhere.

        Parameters
        ----------
        rotations : ndarray, shape (S, d, d)
            Dimensionless, per segment: global node DOFs -> the segment's local ones.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (d N, d N)
            Dimensionless and m, 1/m (translations per rotation and back).
        """
        d = self.dofs
        rot = np.asarray(rotations, dtype=float)[self.long][self._owner]  # per interior node
        ends = np.zeros((len(rot), 2 * d, 2 * d))
        ends[:, :d, :d] = ends[:, d:, d:] = rot
        if self._path is None:  # the contraction order (greedy), found once: same shapes
            self._path = np.einsum_path("kji,kjl,klm->kim", rot, self._local, ends,
                                        optimize="greedy")[0]
        blocks = np.einsum("kji,kjl,klm->kim", rot, self._local, ends, optimize=self._path)
        g = scipy.sparse.csr_matrix((np.concatenate([np.ones(self.size), blocks.ravel()]),
                                     (self._g_rows, self._g_cols)), shape=(self.size,) * 2)
        g.eliminate_zeros()
        return g

    def stiffness(self, element_blocks: np.ndarray,
                  end_blocks: np.ndarray) -> scipy.sparse.csr_matrix:
        """The stiffness in condensed coordinates c, written down block by block.

        A segment of one element keeps that element's stiffness; a longer one carries its
        end block (one element of its whole length) on its two ends and its elements'
        entries between interior DOFs; entries between an end and the interior vanish (the
        static shapes carry no interior force) and are not formed.

        Parameters
        ----------
        element_blocks : ndarray, shape (E, 2d, 2d)
            Element stiffness in global axes, SI.
        end_blocks : ndarray, shape (len(long), 2d, 2d)
            The stiffness of one element of each segment with interior nodes (in the order
            of ``long``), global axes, SI; DOFs ``nodes[0]`` then ``nodes[-1]``.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (d N, d N)
            SI (N/m, N, N m/rad).
        """
        values = np.concatenate([np.asarray(element_blocks)[self._mask],
                                 np.asarray(end_blocks, dtype=float).ravel()])
        k = scipy.sparse.csr_matrix((values, (self._k_rows, self._k_cols)),
                                    shape=(self.size,) * 2)
        k.eliminate_zeros()
        return k
