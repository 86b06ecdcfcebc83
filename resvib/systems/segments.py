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

The builders (:mod:`.frame3d`, :mod:`.frame`) find their segments with
:func:`find_segments`, build G with :func:`expansion` and the condensed stiffness with
:func:`condensed_stiffness`, passing their own element formulas; nodes are numbered d DOFs
each (d = 3 planar, 6 spatial) in the global axes, and a condensed vector c keeps that
layout: end nodes hold their displacements, interior nodes their w.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse

__all__ = ["Segment", "find_segments", "expansion", "condensed_stiffness", "interior_nodes"]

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


def interior_nodes(segments: tuple[Segment, ...], count: int) -> np.ndarray:
    """Mask (N,) of the nodes inside a segment (their condensed coordinates are w).

    Parameters
    ----------
    segments : tuple of Segment
    count : int
        Number of nodes N.

    Returns
    -------
    ndarray of bool
    """
    mask = np.zeros(count, dtype=bool)
    for s in segments:
        mask[s.interior] = True
    return mask


def expansion(segments: tuple[Segment, ...], rotations: np.ndarray,
              shape: Callable[[np.ndarray, np.ndarray], list], dofs: int,
              count: int) -> scipy.sparse.csr_matrix:
    """G of u = G c: interior rows N(xi) on their segment's ends, identity elsewhere.

    Parameters
    ----------
    segments : tuple of Segment
    rotations : ndarray, shape (S, d, d)
        Dimensionless, per segment: global node DOFs -> the segment's local ones.
    shape : callable
        ``shape(xi, L)``: the local static shape, nested (d x 2d) lists of scalars and
        arrays (``generated.beam.planar_static_shape`` or ``frame3d_static_shape``).
    dofs : int
        d, DOFs per node.
    count : int
        Number of nodes N.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (d N, d N)
        Dimensionless and m, 1/m (translations per rotation and back).
    """
    size = dofs * count
    rows, cols, vals = [np.arange(size)], [np.arange(size)], [np.ones(size)]
    eye = np.arange(dofs)
    for s, rot in zip(segments, rotations, strict=True):
        inner = s.interior
        if not inner.size:
            continue
        xi = s.positions[1:-1]
        local = np.empty((2 * dofs, dofs, xi.size))  # (column, row, node) then moved
        for i, row in enumerate(shape(xi, np.full(xi.size, s.length))):
            for j, value in enumerate(row):
                local[j, i] = value
        local = np.moveaxis(local, 2, 0).transpose(0, 2, 1)  # (k, d, 2d)
        ends = np.zeros((2 * dofs, 2 * dofs))
        ends[:dofs, :dofs] = ends[dofs:, dofs:] = rot
        block = np.einsum("ji,kjl,lm->kim", rot, local, ends, optimize=True)  # (k, d, 2d)
        row_index = dofs * inner[:, None] + eye  # (k, d)
        col_index = np.concatenate([dofs * s.nodes[0] + eye, dofs * s.nodes[-1] + eye])
        rows.append(np.repeat(row_index, 2 * dofs, axis=1).ravel())
        cols.append(np.tile(col_index, (inner.size, dofs)).ravel())
        vals.append(block.ravel())
    g = scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                        np.concatenate(cols))),
                                shape=(size, size))
    g.eliminate_zeros()
    return g


def condensed_stiffness(segments: tuple[Segment, ...], element_dofs: np.ndarray,
                        element_blocks: np.ndarray, end_blocks: dict[int, np.ndarray],
                        size: int) -> scipy.sparse.csr_matrix:
    """The stiffness in condensed coordinates c, written down block by block.

    A segment of one element keeps that element's stiffness; a longer one carries
    ``end_blocks[s]`` (one element of its whole length, global axes) on its two ends and
    its elements' entries between interior DOFs; entries between an end and the interior
    vanish (the static shapes carry no interior force) and are not formed.

    Parameters
    ----------
    segments : tuple of Segment
    element_dofs : ndarray of int, shape (E, 2d)
        The global DOFs of every element (start node's, then end node's).
    element_blocks : ndarray, shape (E, 2d, 2d)
        Element stiffness in global axes, SI.
    end_blocks : dict of int to ndarray, shape (2d, 2d)
        Segment index -> the stiffness of one element of its length in global axes (SI),
        for every segment with interior nodes; DOFs ordered ``nodes[0]`` then ``nodes[-1]``.
    size : int
        Number of DOFs, d N.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (d N, d N)
        SI (N/m, N, N m/rad).
    """
    dofs = element_dofs.shape[1] // 2
    interior = np.zeros(size // dofs, dtype=bool)
    for s in segments:
        interior[s.interior] = True
    inner_dof = np.repeat(interior, dofs)
    keep = inner_dof[element_dofs]  # (E, 2d)
    single = np.zeros(len(element_dofs), dtype=bool)
    for s in segments:
        if s.elements.size == 1:
            single[s.elements] = True
    mask = (keep[:, :, None] & keep[:, None, :]) | single[:, None, None]
    rows = np.broadcast_to(element_dofs[:, :, None], element_blocks.shape)[mask]
    cols = np.broadcast_to(element_dofs[:, None, :], element_blocks.shape)[mask]
    vals = [element_blocks[mask]]
    rows, cols = [rows], [cols]
    eye = np.arange(dofs)
    for index, block in end_blocks.items():
        s = segments[index]
        where = np.concatenate([dofs * s.nodes[0] + eye, dofs * s.nodes[-1] + eye])
        rows.append(np.repeat(where, 2 * dofs))
        cols.append(np.tile(where, 2 * dofs))
        vals.append(np.asarray(block, dtype=float).ravel())
    k = scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                        np.concatenate(cols))),
                                shape=(size, size))
    k.eliminate_zeros()
    return k
