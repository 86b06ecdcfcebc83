"""The path of a spatial frame: the elastic frame carried along its joint angles.

The frozen-pose solution (:func:`resvib.design.move` on ``frame.posed(stop)``) solves the
linear model of the stop pose under the tangential inertia loads of the commanded
joint accelerations. Here the frame moves: linear elastic deformation rides on the
commanded rigid motion theta(t) (every joint a trapezoidal profile, one timing), and the
equations are re-evaluated along the path and stepped in time.

Formulation (floating frame of reference, linear in the elastic coordinates)
----------------------------------------------------------------------------
Every node rides on one rigid body of the mechanism (:class:`Frame3DMechanism`): the
commanded angles theta_j are the motor angles, the spring deflections phi_j of K_m stay
elastic coordinates. A node's six elastic DOFs u are measured in its body's frame (the
reference pose turned with the body: R_b, angular velocity Omega_b, components
w_b = R_b^T Omega_b). A point of an element's centreline is at x = X_b + R_b (p0 + S u),
S the element's shape functions (linear axial, Hermite bending). The kinetic energy of
that field, 1/2 int rho A |V + w x (p0 + S u) + S u'|^2, gives per body

    M0 u'' + 2 G(w) u' + (G(w') + Z(w)) u + K0 u + C0 u' = -int rho S^T a_r,

with the shape integrals G(w) = int rho A S^T [w] S (gyroscopic, skew) and
Z(w) = int rho A S^T [w]^2 S (centrifugal softening), built per element from the
SymPy-derived products int rho A n_a^T n_b (``generated.beam.frame3d_product_*``), and
the consistent load of the rigid acceleration field a_r, which is affine along every
element (``frame3d_linear_load``; its centripetal part is not a rigid field, so it is not
M0 times nodal values). Both are exact for the element's field, where the common
shortcut of rotating every nodal triplet (M W + W M, W M W) is not. The twist is a
rotation of the section about the member axis: its inertia rho Ip carries the rigid
angular acceleration e . w' and no rate coupling (as a rotation, a section inertia
rho Ip e e^T has none; its couplings with the bending rotations and the centrifugal
twisting moment belong to the bending rotary inertia, which the Euler-Bernoulli mass
leaves out). Lumped masses are exact (m [w], m [w]^2); a lumped inertia J uses the
rotation-vector expansion of its kinetic energy to second order: gyroscopic
J[w] + [w]J - [Jw], stiffness J[w'] - [Jw']/2 + [w]J[w] - S(w) with
S = (h w^T + w h^T)/2 - (h . w) I, h = J w, and load J w' + w x J w.

Joints: q_full = T(theta) q in the coordinates of :class:`Frame3D` (relative to the
joint frames, member interiors condensed onto their ends), but each node in its own
body's frame. Every body moves rigidly with z_j, the displacement of the moving node of
the joint j that carries it, so T = T_c + B Z(theta): T_c places each coordinate's own
DOF and B carries every z_j through its body (both constant in the bodies' frames), and
z_j = Q_j (E_j q + P_j z_parent) + R_m^T a_j phi_j with Q_j = R_m^T R_o (the moving
node's body against the base node's), E_j the base node's own coordinates and P_j the
rigid map from the parent joint's moving node to the base node; Z (6 rows per joint) is
re-evaluated along the path, parents first, with its time derivatives Z', Z'' (from the
bodies' angular velocities and accelerations): u' = T q' + T' q and u'' = T q'' + 2 T' q'
+ T'' q with T' = B Z', T'' = B Z'', so that the reduced equations are

    M = T^T M0 T,   C = T^T [(Gy + C0) T + 2 M0 T'] + b K_m,
    K = T^T [M0 T'' + (Gy + C0) T' + (G(w') + Z(w) + K0 [+ K_geo]) T] + K_m,
    f = -T^T int rho S^T a_r,

with Gy = 2 G(w) (plus the lumped inertias' gyroscopic matrix), Rayleigh C0 = a M0 +
b K0 acting on the rates relative to the body frames, and the motor spring K_m (and
b K_m) on phi. K0 B = 0 (a body's rigid motion is strain free), so T^T K0 T is the
frame's written-down stiffness at every pose and C0 T' is a M0 T'. M, C, K and f are
re-evaluated at theta(t) at every step (:meth:`FramePath.along`, a
:class:`~resvib.solvers.varying.ScheduledSystem`) and stepped with
:func:`resvib.solvers.varying.newmark_varying` (average acceleration, the grid split at
the profile breaks; the move and its results are :mod:`resvib.design.pose_updated`).
T must be exact at every step: holding or interpolating whole matrices turns a stale
rotation of a few mrad into spurious forces, so ``update_every = k`` holds only the rate
operators (those with G, Z, K_geo): evaluated every k steps and at the breaks, linear in
time between; the pose part (T^T M0 T from the constant T_c^T M0 T_c, T_c^T M0 B,
B^T M0 B and the small Z, and the frame-rate terms with T', T'') stays exact.

The terms, each switchable (``terms``), grouped by the rates they carry:

``centripetal``
    the theta_i' theta_j' part of the rigid inertia load (centripetal and Coriolis
    accelerations of the rigid motion, and the Euler term w x J w of lumped inertias);
``gyroscopic``
    the elastic-velocity coupling linear in theta': 2 G(w) T q', 2 M0 T' q' and
    C0 T' q (damping of the frames' relative rate);
``euler``
    the theta'' part of M0 T'' and of G(w') (the angular acceleration acting on the
    elastic displacement);
``centrifugal``
    the theta_i' theta_j' stiffness terms: Z(w) (softening), Gy T', the rest of
    M0 T'' and G(w');

``stiffening`` (an option) adds the geometric stiffness K_geo of the axial forces that
the centrifugal (``centripetal``) load alone would cause statically, K q_c = f_c,
N = EA/L (axial elongation of every element), re-evaluated with the matrices
(Przemieniecki's element without the axial u'^2 term, with the Wagner term N Ip/A on the
twist). The
tangential (theta'') load is always kept: it is the drive of the frozen-pose model too.
Gravity is not modelled (the thesis keeps it out of the vibration direction).

The sensor's absolute acceleration along its turning direction d (fixed to the body of
``turns_with``) is d . (rigid acceleration) + c . (u'' + 2 w x u' + w' x u + w x (w x u)),
c = R_node^T d, each part kept with the term it belongs to; after t_m every rate is zero
and a_R = c . u''. With every term off and the geometry held at the stop pose the run is
resvib's frozen-pose Newmark to round-off. ``tests/test_frame3d_motion.py`` checks the
equations against a Lagrangian built independently by quadrature (Jacobi's integral),
Southwell's rotating cantilever, a spinning shaft and a rotor's gyroscopics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..errors import ResvibError
from ..generated import beam as generated
from ..solvers.varying import ProfileSchedule, ScheduledSystem
from .frame3d import Frame3D
from .frame3d_mechanism import rigid_maps
from .frame3d_members import cross, rotation_matrix, row_combination, skew, stack_blocks

__all__ = ["TERMS", "FramePath"]

#: The loads and couplings of the rigid-body motion that a pose-updated run keeps by
#: default (see the module notes); ``stiffening`` is a separate option.
TERMS = ("centripetal", "gyroscopic", "euler", "centrifugal")


def _blockdiag(lam: np.ndarray, copies: int) -> np.ndarray:
    """(E, 3c, 3c) block-diagonal matrices of ``copies`` copies of lam (E, 3, 3)."""
    out = np.zeros((lam.shape[0], 3 * copies, 3 * copies))
    for c in range(copies):
        out[:, 3 * c:3 * c + 3, 3 * c:3 * c + 3] = lam
    return out


class _Pattern:
    """One CSR pattern holding several parts at fixed places: sums without re-indexing.

    Every part is given by its (rows, cols) index arrays; :meth:`matrix` adds values in
    those orders into the common pattern (the per-step matrices of a path have the same
    places at every step, only the values change).
    """

    def __init__(self, shape: tuple[int, int], parts: Sequence[tuple[np.ndarray, np.ndarray]]):
        keys = [np.asarray(r, dtype=np.int64) * shape[1] + np.asarray(c, dtype=np.int64)
                for r, c in parts]
        unique = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=np.int64)
        self.shape, self.size = shape, unique.size
        self.slots = [np.searchsorted(unique, k) for k in keys]
        self.indices = (unique % shape[1]).astype(np.int32)
        self.indptr = np.searchsorted(unique // shape[1], np.arange(shape[0] + 1)).astype(
            np.int32)

    def matrix(self, *terms: tuple[int, np.ndarray]) -> scipy.sparse.csr_matrix:
        """The sum of (part, values) terms, values in the part's index order."""
        data = np.zeros(self.size)
        for part, values in terms:
            np.add.at(data, self.slots[part], np.ravel(values))
        matrix = scipy.sparse.csr_matrix((data, self.indices, self.indptr), shape=self.shape)
        matrix.has_canonical_format = True  # unique sorted keys: so by construction
        return matrix


def _entries(matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    coo = scipy.sparse.coo_matrix(matrix)
    return coo.row, coo.col, coo.data


@dataclass(frozen=True, eq=False)
class _Kinematics:
    """Rigid motion of the bodies and nodes at one instant (global axes unless noted)."""

    rotation: np.ndarray        # (B, 3, 3) R_b
    omega: np.ndarray           # (B, 3) Omega_b, rad/s
    omega_dot: tuple            # (tangential, velocity) parts of Omega_b', (B, 3) each
    w: np.ndarray               # (B, 3) body components R^T Omega
    w_dot: tuple                # body components of the two parts of Omega'
    axes: np.ndarray            # (J, 3) current joint axes
    axes_dot: np.ndarray        # (J, 3)
    position: np.ndarray        # (N, 3) m
    acceleration: tuple         # (tangential, velocity) parts, (N, 3) m/s^2 each
    angles: tuple               # the joint angles (rad) it is at: all that T depends on


class FramePath:
    """A :class:`Frame3D` carried by commanded joint angles: its equations at any instant.

    The frame's current pose is the reference: ``angles`` are measured from it (rad) and
    every body's frame is the reference pose turned with the body (module notes).

    Parameters
    ----------
    frame : Frame3D
        The frame at the reference pose (for a move, its stop pose keeps the
        coordinates comparable with the frozen-pose model).
    terms : sequence of str
        The rigid-motion terms kept, a subset of :data:`TERMS`.
    stiffening : bool
        Add the geometric stiffness of the centrifugal axial forces.
    output : str, optional
        The judged output (default ``sensor``, or the last output).
    """

    def __init__(self, frame: Frame3D, terms: Sequence[str] = TERMS, stiffening: bool = False,
                 output: str | None = None) -> None:
        unknown = sorted(set(terms) - set(TERMS))
        if unknown:
            raise ResvibError(f"terms = {tuple(terms)!r}: unknown {', '.join(unknown)}; "
                              f"choose among {', '.join(TERMS)}")
        self.terms = tuple(t for t in TERMS if t in terms)
        self.stiffening = bool(stiffening)
        self.frame = frame
        mech = frame.mechanism()
        self.mechanism = mech
        self.n_joints = len(mech.joint_base)
        self.n_dof = mech.transformation.shape[1]
        if not mech.outputs:
            raise ResvibError(f"{frame.name}: add an output (the sensor) to judge the move")
        names = tuple(mech.outputs)
        self.output = output or ("sensor" if "sensor" in names else names[-1])
        if self.output not in mech.outputs:
            raise ResvibError(f"output = {output!r}: the frame has outputs {', '.join(names)}")
        self._prepare_elements()
        self._prepare_pattern()
        self._prepare_constraint()
        a, b = mech.rayleigh
        self._m0 = mech.mass_full
        # T = T_c + B Z(theta): the parts of T^T M0 T with the constant T_c and B are
        # computed once, those with the small Z (6 rows per joint) at every step; the
        # elastic stiffness T^T K0 T is the written-down one of the coordinates, the same
        # at every pose (the bodies' strain energy relative to their joint frames)
        tc, prop = self._tc, self._b
        self._m_cc = (tc.T @ self._m0 @ tc).tocsr()
        self._m_cb = np.asarray((tc.T @ (self._m0 @ prop)).todense())
        self._m_bb = np.asarray((prop.T @ (self._m0 @ prop)).todense())
        self._elastic = mech.stiffness.tocsr()
        n, cols = self.n_dof, self._zcols
        everything = np.arange(n)
        self._parts = {"mcc": _entries(self._m_cc), "elastic": _entries(self._elastic)}
        self._reduced = _Pattern((n, n), [
            self._parts["mcc"][:2], self._parts["elastic"][:2], (everything, everything),
            (np.repeat(everything, cols.size), np.tile(cols, n)),  # columns zcols
            (np.repeat(cols, n), np.tile(everything, cols.size)),  # rows zcols
            (np.repeat(cols, cols.size), np.tile(cols, cols.size))])  # both
        springs = np.zeros(self.n_dof)
        for j, column in mech.phi.items():
            springs[column] = mech.joint_stiffness[j]
        self._springs = scipy.sparse.diags(springs).tocsr()
        self._spring_values = springs
        self._cache: dict = {}
        self._held_placement = None  # (angles, T) of the last T built

    # ---------------------------------------------------------------- preparation
    def _prepare_elements(self) -> None:
        mech = self.mechanism
        lam, length = mech.element_axes, mech.element_length
        sec = mech.element_sections
        rho, area = sec["density"], sec["area"]
        count = len(length)
        local = {}
        for a, b in ("xx", "xy", "xz", "yy", "yz", "zz"):
            block = stack_blocks(getattr(generated, f"frame3d_product_{a}{b}")(rho, area, length),
                           count)
            local[a, b] = block
            local[b, a] = np.transpose(block, (0, 2, 1))
        i_local = np.stack([np.stack([local[a, b] for b in "xyz"], 1) for a in "xyz"], 1)
        lam12 = _blockdiag(lam, 4)
        turned = np.einsum("eji,eabjk,ekl->eabil", lam12, i_local, lam12, optimize=True)
        p = np.einsum("eam,ebn,eabij->emnij", lam, lam, turned, optimize=True)
        self._gyro = np.stack([p[:, 2, 1] - p[:, 1, 2], p[:, 0, 2] - p[:, 2, 0],
                               p[:, 1, 0] - p[:, 0, 1]], axis=1)  # (E, 3, 12, 12)
        eye = np.eye(3)
        trace = p[:, 0, 0] + p[:, 1, 1] + p[:, 2, 2]
        self._centrifugal = p - eye[None, :, :, None, None] * trace[:, None, None]
        load = stack_blocks(generated.frame3d_linear_load(rho, area, length), count)  # (E, 12, 6)
        self._linear_load = np.einsum("eji,ejk,ekl->eil", lam12, load, _blockdiag(lam, 2),
                                      optimize=True)
        self._twist_factor = rho * length / 2.0  # per end: (rho L / 2) * section terms
        kg = stack_blocks(generated.frame3d_geometric_stiffness(area, sec["polar"], length), count)
        self._geometric = np.einsum("eji,ejk,ekl->eil", lam12, kg, lam12, optimize=True)
        self._axial = sec["youngs_modulus"] * area / length
        self._element_body = mech.body[mech.element_nodes[:, 0]]
        self._lumped = np.flatnonzero(mech.lumped_mass > 0)
        self._inertial = np.flatnonzero(np.abs(mech.lumped_inertia).reshape(-1, 9).max(1) > 0)

    def _prepare_pattern(self) -> None:
        """One CSR pattern holding every element block and every node's 6 x 6 block."""
        mech = self.mechanism
        nodes = len(mech.xyz)
        ends = mech.element_nodes
        element_dofs = np.concatenate([6 * ends[:, :1] + np.arange(6),
                                       6 * ends[:, 1:] + np.arange(6)], axis=1)  # (E, 12)
        node_dofs = 6 * np.arange(nodes)[:, None] + np.arange(6)  # (N, 6)
        rows = np.concatenate([np.repeat(element_dofs, 12, axis=1).ravel(),
                               np.repeat(node_dofs, 6, axis=1).ravel()])
        cols = np.concatenate([np.tile(element_dofs, (1, 12)).ravel(),
                               np.tile(node_dofs, (1, 6)).ravel()])
        size = 6 * nodes
        keys = rows.astype(np.int64) * size + cols
        unique = np.unique(keys)
        self._positions = np.searchsorted(unique, keys)
        self._split = ends.shape[0] * 144
        pattern = scipy.sparse.csr_matrix(
            (np.ones(unique.size), (unique // size, unique % size)), shape=(size, size))
        pattern.sort_indices()
        self._pattern = pattern
        self._keys = unique
        self._element_dofs = element_dofs
        # sorted row-major keys are the canonical CSR order: a key's rank is its slot
        if not np.array_equal(pattern.indices, unique % size):
            raise ResvibError("internal: the CSR pattern is not in canonical order")

    def _matrix(self, data: np.ndarray) -> scipy.sparse.csr_matrix:
        p = self._pattern
        return scipy.sparse.csr_matrix((data, p.indices, p.indptr), shape=p.shape)

    def _assemble(self, element_blocks=None, node_blocks=None, matrix=True):
        """Sum element (E, 12, 12) and node (N, 6, 6) blocks into one sparse matrix."""
        parts, weights = [], []  # a sparse matrix, or its data vector (matrix=False)
        if element_blocks is not None:
            parts.append(self._positions[:self._split])
            weights.append(np.asarray(element_blocks).ravel())
        if node_blocks is not None:
            parts.append(self._positions[self._split:])
            weights.append(np.asarray(node_blocks).ravel())
        data = np.bincount(np.concatenate(parts), weights=np.concatenate(weights),
                           minlength=self._pattern.nnz)
        return self._matrix(data) if matrix else data

    def _prepare_constraint(self) -> None:
        """T = T_c + B Z(theta) and the recursion of Z over the joints, parents first.

        z_j, the displacement of joint j's moving node in its body's frame, is its base
        node's (its own coordinates E_j plus the rigid motion P_j z_parent of the base's
        body) turned by Q_j = R_m^T R_o, plus R_m^T a_j phi_j; B carries every z_j to the
        body's nodes (constant in the bodies' frames), T_c places the coordinates' own DOFs.
        """
        mech = self.mechanism
        self._tc, self._b = mech.placement.tocsr(), mech.propagation.tocsr()
        body, count = mech.body, len(mech.joint_moving)
        parent = np.array([mech.body_joint[body[b]] if body[b] > 0 else -1
                           for b in mech.joint_base], dtype=int)
        self._z_order = sorted(range(count), key=lambda j: body[mech.joint_moving[j]])
        rows = self._tc[(6 * mech.joint_base[:, None] + np.arange(6)).ravel()] \
            if count else self._tc[:0]
        used = set(rows.indices.tolist()) | set(mech.phi.values())
        self._zcols = np.array(sorted(used), dtype=int)
        where = {c: i for i, c in enumerate(self._zcols.tolist())}
        own = np.zeros((count, 6, self._zcols.size))
        dense = rows.toarray()[:, self._zcols] if count else np.zeros((0, 0))
        for j in range(count):
            own[j] = dense[6 * j:6 * j + 6]
        offsets = np.zeros((count, 6, 6))
        for j in range(count):
            if parent[j] >= 0:
                offsets[j] = rigid_maps((mech.xyz[mech.joint_base[j]]
                                           - mech.xyz[mech.joint_moving[parent[j]]])[None])[0]
        self._z_parent, self._z_own, self._z_offsets = parent, own, offsets
        self._z_phi = {j: where[c] for j, c in mech.phi.items()}
        self._t_bodies = (body[mech.joint_moving], body[mech.joint_base])
        self._t_shape = self._tc.shape
        # T_m = B Z lives in the rows B moves and the columns zcols: a dense block there
        self._b_rows = np.unique(self._b.tocoo().row)
        self._b_block = self._b[self._b_rows].tocsr()
        block = (np.repeat(self._b_rows, self._zcols.size),
                 np.tile(self._zcols, self._b_rows.size))
        tc = self._tc.tocoo()
        self._t_patterns = (_Pattern(self._t_shape, [(tc.row, tc.col), block]),
                            _Pattern(self._t_shape, [block]))
        self._tc_data = tc.data

    # ---------------------------------------------------------------- kinematics
    def _kinematics(self, angles, rates, accelerations) -> _Kinematics:
        key = (tuple(angles), tuple(rates), tuple(accelerations))
        if self._cache.get("key") == key:
            return self._cache["kinematics"]
        mech = self.mechanism
        count = len(mech.body_parent)
        rot = np.zeros((count, 3, 3))
        shift = np.zeros((count, 3))
        omega, vel = np.zeros((count, 3)), np.zeros((count, 3))
        om_t, om_v = np.zeros((count, 3)), np.zeros((count, 3))
        vd_t, vd_v = np.zeros((count, 3)), np.zeros((count, 3))
        rot[0] = np.eye(3)
        axes = np.zeros((self.n_joints, 3))
        axes_dot = np.zeros((self.n_joints, 3))
        for b in range(1, count):
            p, j = mech.body_parent[b], mech.body_joint[b]
            a0, p0 = mech.joint_axes[j], mech.xyz[mech.joint_base[j]]
            rj = rotation_matrix(a0, angles[j])
            rot[b] = rot[p] @ rj
            shift[b] = rot[p] @ (p0 - rj @ p0) + shift[p]
            a = rot[p] @ a0
            point = rot[p] @ p0 + shift[p]
            a_dot = cross(omega[p], a)
            point_dot = cross(omega[p], point) + vel[p]
            axes[j], axes_dot[j] = a, a_dot
            omega[b] = omega[p] + rates[j] * a
            vel[b] = vel[p] + rates[j] * cross(point, a)
            om_t[b] = om_t[p] + accelerations[j] * a
            om_v[b] = om_v[p] + rates[j] * a_dot
            vd_t[b] = vd_t[p] + accelerations[j] * cross(point, a)
            vd_v[b] = vd_v[p] + rates[j] * (cross(point_dot, a) + cross(point, a_dot))
        body = mech.body
        x = np.einsum("nij,nj->ni", rot[body], mech.xyz) + shift[body]
        v = cross(omega[body], x) + vel[body]
        acc_t = cross(om_t[body], x) + vd_t[body]
        acc_v = cross(om_v[body], x) + vd_v[body] + cross(omega[body], v)

        def local(vectors):
            return np.einsum("bji,bj->bi", rot, vectors)

        kin = _Kinematics(rot, omega, (om_t, om_v), local(omega), (local(om_t), local(om_v)),
                          axes, axes_dot, x, (acc_t, acc_v), key[0])
        self._cache = {"key": key, "kinematics": kin}
        return kin

    def _transformation(self, kin: _Kinematics):
        """T, T', the tangential and velocity parts of T'', and T_m (sparse, 6N x n)."""
        if self._cache.get("kinematics") is kin and "transformation" in self._cache:
            return self._cache["transformation"]
        out, z = self._build_transformation(kin)
        if self._cache.get("kinematics") is kin:
            self._cache["transformation"], self._cache["references"] = out, z
        self._last_references = (kin, z)
        return out

    def _placement(self, kin: _Kinematics):
        """T alone: it depends on the angles only (rotations and joint axes), so it is kept
        while they stay (a frozen pose's run builds it once, not at every step)."""
        if self._cache.get("kinematics") is kin and "transformation" in self._cache:
            return self._cache["transformation"][0]
        held = self._held_placement
        if held is not None and held[0] == kin.angles:
            return held[1]
        t = self._transformation(kin)[0]
        self._held_placement = (kin.angles, t)
        return t

    def _references(self, kin: _Kinematics) -> np.ndarray:
        """Z, Z', Z''_t, Z''_v at ``kin``: (4, 6J, nz) over the columns ``_zcols``."""
        self._transformation(kin)
        if self._cache.get("kinematics") is kin:
            return self._cache["references"]
        return self._last_references[1]

    def _build_transformation(self, kin: _Kinematics):
        rot, omega = kin.rotation, kin.omega
        om_t, om_v = kin.omega_dot
        bm, bo = self._t_bodies
        rm, ro = rot[bm], rot[bo]
        x = skew(omega[bo] - omega[bm])

        def turn(middle):  # R_m^T middle R_o, (J, 3, 3)
            return np.einsum("jki,jkl,jlm->jim", rm, middle, ro)

        # Q_j = R_m^T R_o and its derivatives: Q', the tangential and velocity parts of Q''
        blocks = (np.einsum("jki,jkl->jil", rm, ro), turn(x),
                  turn(skew(om_t[bo] - om_t[bm])),
                  turn(skew(om_v[bo] - om_v[bm]) + x @ skew(omega[bo])
                       - skew(omega[bm]) @ x))
        a, a_dot, wm = kin.axes, kin.axes_dot, omega[bm]
        vectors = (a, a_dot - cross(wm, a),  # R_m^T a_j and its derivatives (body frame)
                   cross(om_t[bo], a) - cross(om_t[bm], a),
                   cross(om_v[bo], a) + cross(omega[bo], a_dot) - 2.0 * cross(wm, a_dot)
                   - cross(om_v[bm], a) + cross(wm, cross(wm, a)))
        vectors = [np.einsum("jki,jk->ji", rm, v) for v in vectors]

        def apply(q, y):  # the 6 x 6 blockdiag(q, q) times y (6, k)
            return np.concatenate([q @ y[:3], q @ y[3:]])

        count = len(self._z_order)
        z = np.zeros((4, count, 6, self._zcols.size))  # Z, Z', Z''_t, Z''_v
        for j in self._z_order:  # parents first
            y = self._z_own[j].copy()
            up = np.zeros((4, 6, self._zcols.size))
            if self._z_parent[j] >= 0:
                up = np.einsum("ab,kbc->kac", self._z_offsets[j], z[:, self._z_parent[j]])
                y = y + up[0]
            q, q1, q2t, q2v = (b[j] for b in blocks)
            z[0, j] = apply(q, y)
            z[1, j] = apply(q1, y) + apply(q, up[1])
            z[2, j] = apply(q2t, y) + apply(q, up[2])
            z[3, j] = apply(q2v, y) + 2.0 * apply(q1, up[1]) + apply(q, up[3])
            if j in self._z_phi:
                for k in range(4):
                    z[k, j, 3:, self._z_phi[j]] += vectors[k][j]
        z = z.reshape(4, 6 * count, self._zcols.size)
        full, block = self._t_patterns
        values = [self._b_block @ z[k] for k in range(4)]  # (rows of B, nz) each
        transformation = full.matrix((0, self._tc_data), (1, values[0]))
        return (transformation, *(block.matrix((0, v)) for v in values[1:]),
                block.matrix((0, values[0]))), z

    # ---------------------------------------------------------------- operators
    def _rate_blocks(self, kin: _Kinematics, gyro: bool, euler: bool, centrifugal: bool):
        """Gy and the rate stiffness G(w') + Z(w) (+ lumped terms), as pattern data."""
        mech = self.mechanism
        eb = self._element_body
        w = kin.w
        wd = (kin.w_dot[0] if euler else 0.0) + (kin.w_dot[1] if centrifugal else 0.0)
        wd = np.broadcast_to(np.asarray(wd, dtype=float), w.shape)
        nodes = len(mech.xyz)
        node_g = np.zeros((nodes, 6, 6))
        node_k = np.zeros((nodes, 6, 6))
        body = mech.body
        for i in self._lumped:
            m = mech.lumped_mass[i]
            node_g[i, :3, :3] = 2.0 * m * skew(w[body[i]])
            node_k[i, :3, :3] = m * skew(wd[body[i]])
            if centrifugal:
                node_k[i, :3, :3] += m * skew(w[body[i]]) @ skew(w[body[i]])
        for i in self._inertial:
            j0, om, omd = mech.lumped_inertia[i], w[body[i]], wd[body[i]]
            h, s_om = j0 @ om, skew(w[body[i]])
            node_g[i, 3:, 3:] = j0 @ s_om + s_om @ j0 - skew(h)
            node_k[i, 3:, 3:] = j0 @ skew(omd) - 0.5 * skew(j0 @ omd)
            if centrifugal:
                sym = 0.5 * (np.outer(h, om) + np.outer(om, h)) - (h @ om) * np.eye(3)
                node_k[i, 3:, 3:] += s_om @ j0 @ s_om - sym
        gy = None
        if gyro or centrifugal:
            g_el = 2.0 * np.einsum("ek,ekij->eij", w[eb], self._gyro, optimize=True)
            gy = self._assemble(g_el, node_g, matrix=False)
        k_el = np.einsum("ek,ekij->eij", wd[eb], self._gyro, optimize=True)
        if centrifugal:
            k_el = k_el + np.einsum("em,en,emnij->eij", w[eb], w[eb], self._centrifugal,
                                    optimize=True)
        return gy, self._assemble(k_el, node_k, matrix=False)

    def _rigid_load(self, kin: _Kinematics, centripetal: bool, tangential: bool = True):
        """int rho S^T a_r (N, N m) over the full DOFs, in the bodies' frames."""
        mech = self.mechanism
        body, rot = mech.body, kin.rotation
        acc = np.zeros_like(kin.position)
        w_dot = np.zeros_like(kin.w)
        if tangential:
            acc, w_dot = acc + kin.acceleration[0], w_dot + kin.w_dot[0]
        if centripetal:
            acc, w_dot = acc + kin.acceleration[1], w_dot + kin.w_dot[1]
        local = np.einsum("nji,nj->ni", rot[body], acc)  # body components per node
        ends = mech.element_nodes
        f_el = np.einsum("eij,ej->ei", self._linear_load,
                         np.concatenate([local[ends[:, 0]], local[ends[:, 1]]], axis=1))
        lam, sec = mech.element_axes, mech.element_sections
        twist = sec["polar"] * np.einsum("ej,ej->e", lam[:, 0], w_dot[self._element_body])
        moment = (self._twist_factor * twist)[:, None] * lam[:, 0]
        f_el[:, 3:6] += moment
        f_el[:, 9:12] += moment
        full = np.bincount(self._element_dofs.ravel(), weights=f_el.ravel(),
                           minlength=6 * len(mech.xyz))
        for i in self._lumped:
            full[6 * i:6 * i + 3] += mech.lumped_mass[i] * local[i]
        for i in self._inertial:
            j0, om = mech.lumped_inertia[i], kin.w[body[i]]
            moment = j0 @ w_dot[body[i]] + (cross(om, j0 @ om) if centripetal else 0.0)
            full[6 * i + 3:6 * i + 6] += moment
        return full

    def _flags(self) -> tuple[bool, bool, bool]:
        return ("gyroscopic" in self.terms, "euler" in self.terms,
                "centrifugal" in self.terms)

    def _pose_matrices(self, kin: _Kinematics):
        """M, and the parts of C and K without the rate operators (exact, cheap).

        T^T M0 T from the constant T_c^T M0 T_c, T_c^T M0 B, B^T M0 B and the small Z; the
        frame-rate terms 2 M0 T', M0 T'', C0 T' through T' = B Z', T'' = B Z'' (K0 B = 0:
        a body's rigid motion is strain free, so C0 T' is a M0 T').
        """
        g, e, c = self._flags()
        z = self._references(kin)  # (4, 6J, nz)
        pattern, mcc, elastic = self._reduced, self._parts["mcc"][2], self._parts["elastic"][2]

        def left(dz):  # T^T M0 B dz, dz (6J, nz): (T_c^T M0 B + Z^T B^T M0 B) dz, 2 parts
            return [(3, self._m_cb @ dz), (5, z[0].T @ (self._m_bb @ dz))]

        def scaled(factor, terms):
            return [(part, factor * values) for part, values in terms]

        cross = self._m_cb @ z[0]  # T_c^T M0 B Z
        mass = [(0, mcc), (3, cross), (4, cross.T), (5, z[0].T @ self._m_bb @ z[0])]
        a, b = self.mechanism.rayleigh
        damping = scaled(a, mass) + [(1, b * elastic), (2, b * self._spring_values)]
        stiffness = [(1, elastic), (2, self._spring_values)]
        if g:
            frame_rate = left(z[1])
            damping += scaled(2.0, frame_rate)
            if a:
                stiffness += scaled(a, frame_rate)
        if e or c:
            stiffness += left((z[2] if e else 0.0) + (z[3] if c else 0.0))
        return pattern.matrix(*mass), pattern.matrix(*damping), pattern.matrix(*stiffness)

    def _rate_matrices(self, kin: _Kinematics):
        """T^T Gy T (C) and T^T [(G(w') + Z(w) [+ K_geo]) T + Gy T'] (K), or None."""
        g, e, c = self._flags()
        if not (g or e or c or self.stiffening):
            return None
        t, t1 = self._transformation(kin)[:2]
        gy, k_rate = self._rate_blocks(kin, g, e, c)
        tt = t.T.tocsr()
        if self.stiffening:
            k_rate = k_rate + self._geometric_stiffness(kin, t, tt)
        stiffness = tt @ (self._matrix(k_rate) @ t)
        damping = tt @ (self._matrix(gy) @ t) if g else 0.0 * stiffness
        if c:
            stiffness = stiffness + tt @ (self._matrix(gy) @ t1)
        return damping, stiffness

    def _geometric_stiffness(self, kin, t, tt) -> np.ndarray:
        """K_geo of the axial forces that the centrifugal load alone causes statically."""
        force = -(tt @ self._rigid_load(kin, centripetal=True, tangential=False))
        if not np.any(force):
            return np.zeros(self._keys.size)
        stiffness = (self._elastic + self._springs).tocsc()
        static = t @ scipy.sparse.linalg.spsolve(stiffness, force)
        ends = self.mechanism.element_nodes
        stretch = np.einsum("ej,ej->e", self.mechanism.element_axes[:, 0],
                            static.reshape(-1, 6)[ends[:, 1], :3]
                            - static.reshape(-1, 6)[ends[:, 0], :3])
        return self._assemble((self._axial * stretch)[:, None, None] * self._geometric,
                              matrix=False)

    def matrices(self, angles: Sequence[float], rates: Sequence[float],
                 accelerations: Sequence[float]):
        """Reduced M, C, K of the frame moving through ``angles`` (module notes).

        Parameters
        ----------
        angles : sequence of float
            Joint angles from the reference pose, rad.
        rates : sequence of float
            theta', rad/s.
        accelerations : sequence of float
            theta'', rad/s^2.

        Returns
        -------
        (M, C, K) : scipy.sparse.csr_matrix, shape (n, n)
            SI (kg, N s/m, N/m and their rotational counterparts).
        """
        kin = self._kinematics(*self._check(angles, rates, accelerations))
        mass, damping, stiffness = self._pose_matrices(kin)
        rate = self._rate_matrices(kin)
        if rate is not None:
            damping, stiffness = damping + rate[0], stiffness + rate[1]
        return mass, damping, stiffness

    def load(self, angles: Sequence[float], rates: Sequence[float],
             accelerations: Sequence[float]) -> np.ndarray:
        """The generalised load -T^T int rho S^T a_r of the rigid motion (module notes).

        Parameters
        ----------
        angles : sequence of float
            rad.
        rates : sequence of float
            rad/s.
        accelerations : sequence of float
            rad/s^2.

        Returns
        -------
        ndarray, shape (n,)
            N or N m.
        """
        angles, rates, accelerations = self._check(angles, rates, accelerations)
        kin = self._kinematics(angles, rates, accelerations)
        t = self._placement(kin)
        return -(t.T @ self._rigid_load(kin, "centripetal" in self.terms))

    def sensor(self, angles, rates, accelerations, q, qd, qdd) -> tuple[float, float]:
        """The judged output's elastic displacement and absolute acceleration.

        Parameters
        ----------
        angles, rates, accelerations : sequence of float
            rad, rad/s, rad/s^2.
        q, qd, qdd : ndarray, shape (n,)
            The reduced coordinates and their rates, SI.

        Returns
        -------
        displacement : float
            Elastic displacement along the turning direction, m (rad for a rotation).
        acceleration : float
            Absolute acceleration along it, m/s^2 (rad/s^2).
        """
        y, rigid, a_q, a_qd, a_qdd = self.sensor_rows(angles, rates, accelerations)
        return float(y @ q), float(rigid + a_q @ q + a_qd @ qd + a_qdd @ qdd)

    def sensor_rows(self, angles, rates, accelerations):
        """The judged output as linear maps of (q, q', q''): y = Y q and a_R = a_rigid +
        A_q q + A_qd q' + A_qdd q'' at the state (the module notes' sensor terms).

        Parameters
        ----------
        angles, rates, accelerations : sequence of float
            rad, rad/s, rad/s^2.

        Returns
        -------
        Y : ndarray, shape (n,)
            m (rad) per coordinate.
        a_rigid : float
            The rigid motion's acceleration along the direction, m/s^2 (rad/s^2).
        A_q, A_qd, A_qdd : ndarray, shape (n,)
            m/s^2 per coordinate, its rate and its acceleration (SI).
        """
        angles, rates, accelerations = self._check(angles, rates, accelerations)
        kin = self._kinematics(angles, rates, accelerations)
        g, e, c = self._flags()
        if g or e or c:
            t, t1, t2t, t2v = self._transformation(kin)[:4]
        else:  # only T enters
            t = self._placement(kin)
        mech, body = self.mechanism, self.mechanism.body
        centripetal = "centripetal" in self.terms
        rigid_acc = kin.acceleration[0] + (kin.acceleration[1] if centripetal else 0.0)
        rigid_rot = kin.omega_dot[0] + (kin.omega_dot[1] if centripetal else 0.0)
        n = self.n_dof
        y, a_q, a_qd, a_qdd, rigid = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), 0.0
        for node, direction, kind, frame in mech.outputs[self.output]:
            b = body[node]
            d_global = kin.rotation[body[frame]] @ direction
            cvec = kin.rotation[b].T @ d_global
            w, wd_t, wd_v = kin.w[b], kin.w_dot[0][b], kin.w_dot[1][b]
            rows = 6 * node + (np.arange(3) if kind == 0 else np.arange(3, 6))

            def row(matrix, vector, rows=rows):  # vector . matrix[rows] over the coordinates
                return row_combination(matrix, rows, vector)

            u_row = row(t, cvec)
            y += u_row
            a_qdd += u_row
            # the transported rates 2 w x (T q' [+ T' q]) (w x for a rotation)
            turned = (2.0 if kind == 0 else 1.0) * (cvec @ skew(w))
            if g:
                a_qd += 2.0 * row(t1, cvec) + row(t, turned)
            if e:
                a_q += row(t2t, cvec)
            if c:
                a_q += row(t2v, cvec) + row(t1, turned)
            if kind == 0:
                rigid += d_global @ rigid_acc[node]
                spin = (skew(wd_t) if e else 0.0) + ((skew(wd_v) + skew(w) @ skew(w))
                                                     if c else 0.0)
                if e or c:
                    a_q += row(t, cvec @ spin)
            else:  # the angular acceleration Omega' + R (psi'' + w x psi')
                rigid += d_global @ rigid_rot[b]
        return y, float(rigid), a_q, a_qd, a_qdd

    def along(self, profiles: Sequence, offsets: np.ndarray, frozen: bool = False,
              update_every: int = 1) -> ScheduledSystem:
        """The frame carried along joint profiles: the system that newmark_varying steps.

        The pose part of the matrices (M, and T^T X T of the constant M0, C0, K0 with the
        frame-rate terms) and the load are exact at every call; the rate operators
        (gyroscopic, Euler, centrifugal, stiffening) are evaluated at every
        ``update_every``-th grid time and at the breaks (the anchors) and interpolated
        linearly in time between them.

        Parameters
        ----------
        profiles : sequence of TrapezoidalProfile
            The joint angles' profiles from their start, rad (s), one per joint.
        offsets : ndarray, shape (J,)
            The angles at t = 0 from the reference pose, rad.
        frozen : bool
            Hold the geometry at the reference pose (the rates still come from the
            profiles; with no terms kept, the frozen-pose model).
        update_every : int
            Grid times between two evaluations of the rate operators (>= 1).

        Returns
        -------
        ScheduledSystem
            Its states are (angles of the geometry, rates, accelerations): rad, rad/s,
            rad/s^2.
        """
        def kinematics(state):
            return self._kinematics(*map(tuple, state))

        hold = np.zeros(len(offsets)) if frozen else None
        return ScheduledSystem(
            self.n_dof, ProfileSchedule(profiles, offsets, hold),
            lambda state: self._pose_matrices(kinematics(state)),
            lambda state: self.load(*state),
            slow=lambda state: self._rate_matrices(kinematics(state)),
            update_every=update_every,
            constant=frozen and not self.terms and not self.stiffening)

    def _check(self, angles, rates, accelerations):
        out = []
        for name, values in (("angles", angles), ("rates", rates),
                             ("accelerations", accelerations)):
            v = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
            if v.size != self.n_joints or not np.all(np.isfinite(v)):
                raise ResvibError(f"{name} = {values!r}: expected {self.n_joints} finite "
                                  "values, one per joint in the order added")
            out.append(tuple(v.tolist()))
        return out
