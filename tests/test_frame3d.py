"""Spatial frames: closed forms, convergence, joints, poses, rigid rotations, bad input."""

import doctest
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg
from resvib.generated import beam as generated

from resvib.errors import ResvibError
from resvib.modes import shift_invert_modes
from resvib.systems import frame3d
from resvib.systems.frame import rayleigh_coefficients
from resvib.systems.frame3d import Frame3D, Section3D
from resvib.systems.frame3d_members import rotation_matrix
from resvib.systems.frame_elements import member_stations

# a rectangular-ish steel section with distinct iy, iz (and polar != torsion)
STEEL = Section3D("steel", 210e9, 80e9, 7850, 1e-3, 2e-7, 5e-7, 3e-7, 7e-7)
ALU = Section3D("alu", 70e9, 26e9, 2700, 6e-4, 8e-8, 1.5e-7, 1.2e-7)
BETA = (1.875104068711961, 4.694091132974175)  # cantilever (beta_n L)
SKEW = np.array([1.0, 2.0, 2.0]) / 3.0
ROOT = np.array([0.1, -0.2, 0.3])


def frequencies(parts, count=None):
    """Sorted natural frequencies, Hz: all by dense eigh, or the lowest ``count``.

    The lowest modes come from shift-invert: dense eigh resolves omega^2 only to about
    eps * omega_max^2, a 1e-9 error on these frames' low modes, and comparing two models
    in different coordinates (a joint's frame or none, two poses) is then a comparison of
    two round-offs.
    """
    if count is not None:
        lam = shift_invert_modes(parts.K, parts.M, count)[0]
    else:
        lam = scipy.linalg.eigh(parts.K.toarray(), parts.M.toarray(), eigvals_only=True)
    return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * math.pi)


def test_docstring_example():
    assert doctest.testmod(frame3d).failed == 0


def skew_cantilever(elements, length=1.2):
    frame = Frame3D("cantilever")
    frame.add_node("root", ROOT)
    frame.add_node("tip", ROOT + length * SKEW)
    frame.add_member("root", "tip", STEEL, elements=elements, orientation=(0, 0, 1))
    frame.add_support("root")
    return frame


def cantilever_errors(elements, length=1.2):
    """Relative errors of the lowest two modes in each bending plane and of torsion."""
    frame = skew_cantilever(elements, length)
    parts = frame.assemble()
    lam, vectors = scipy.linalg.eigh(parts.K.toarray(), parts.M.toarray())
    full = (parts.transformation @ vectors).reshape(-1, 6, len(lam))  # node, dof, mode
    y = np.array(frame.members[0].orientation)
    z = np.cross(SKEW, y)
    shares = [  # kinetic-like share of each family: local v (iz), local w (iy), twist
        weight * (np.einsum("nkm,k->nm", full[:, offset:offset + 3], axis) ** 2).sum(axis=0)
        for axis, offset, weight in ((y, 0, STEEL.area), (z, 0, STEEL.area),
                                     (SKEW, 3, STEEL.polar))
    ]
    family = np.argmax(np.array(shares), axis=0)
    f = np.sqrt(lam) / (2 * math.pi)
    rho_a = STEEL.density * STEEL.area
    exact = {
        (0, 0): BETA[0] ** 2 * math.sqrt(STEEL.youngs_modulus * STEEL.iz / rho_a),
        (0, 1): BETA[1] ** 2 * math.sqrt(STEEL.youngs_modulus * STEEL.iz / rho_a),
        (1, 0): BETA[0] ** 2 * math.sqrt(STEEL.youngs_modulus * STEEL.iy / rho_a),
        (1, 1): BETA[1] ** 2 * math.sqrt(STEEL.youngs_modulus * STEEL.iy / rho_a),
    }
    exact = {key: value / (2 * math.pi * length**2) for key, value in exact.items()}
    exact[(2, 0)] = (math.pi / (2 * length) * math.sqrt(
        STEEL.shear_modulus * STEEL.torsion / (STEEL.density * STEEL.polar)) / (2 * math.pi))
    return {key: f[family == key[0]][key[1]] / value - 1 for key, value in exact.items()}


def test_skew_cantilever_matches_closed_forms():
    errors = cantilever_errors(24)
    for key in ((0, 0), (0, 1), (1, 0), (1, 1)):  # bending in x-y (iz) and x-z (iy)
        assert 0 < errors[key] < 2e-6, (key, errors[key])
    assert 0 < errors[(2, 0)] < 2e-4  # torsion, linear elements


def test_mesh_convergence_orders():
    coarse, medium, fine = (cantilever_errors(n) for n in (4, 8, 16))
    for key in ((0, 0), (1, 0)):  # Hermite cubic bending: h^4
        orders = [math.log2(coarse[key] / medium[key]), math.log2(medium[key] / fine[key])]
        assert all(3.7 < p < 4.3 for p in orders), (key, orders)
    for key in ((0, 1), (1, 1)):
        assert coarse[key] > medium[key] > fine[key] > 0
    order = math.log2(medium[(2, 0)] / fine[(2, 0)])  # linear torsion: h^2
    assert 1.95 < order < 2.05


def test_element_size_and_interior_names():
    frame = Frame3D()
    frame.add_node("O", (0, 0, 0))
    frame.add_node("A1", (0, 0, 0.267))
    nodes = frame.add_member("O", "A1", STEEL, element_size=0.001)
    assert len(nodes) == 268 and nodes[1] == "O-A1#1" and nodes[-2] == "O-A1#266"
    nodes = frame.add_member("A1", "O", ALU, element_size=0.1, stations=[0.05])
    assert nodes == ["A1", "A1-O#1", "A1-O#2", "A1-O#3", "O"]
    np.testing.assert_allclose(frame.nodes["A1-O#1"], (0, 0, 0.217), atol=1e-15)
    assert np.allclose(frame.members[0].orientation, (1, 0, 0))  # vertical: default y = x


def l_frame(stiffness=None, axis=(0.0, 1.0, 1.0), elements=4):
    """Clamped at O, member O-A along x, joint A-A2 (or none), member to B with a mass."""
    frame = Frame3D("L")
    frame.add_node("O", (0, 0, 0))
    frame.add_node("A", (0.5, 0, 0))
    frame.add_node("B", (0.5, 0.4, 0.1))
    frame.add_member("O", "A", STEEL, elements=elements, orientation=(0, 1, 0))
    start = "A"
    if stiffness is not None:
        frame.add_node("A2", (0.5, 0, 0))
        frame.add_joint("A", "A2", axis, stiffness)
        start = "A2"
    frame.add_member(start, "B", ALU, elements=elements, orientation=(1, 0, 1))
    frame.add_support("O")
    frame.add_mass("B", 0.3, (1e-4, 2e-4, 3e-4))
    return frame


def test_welded_joint_equals_stiff_spring_and_no_joint():
    plain = frequencies(l_frame(None).assemble(), 10)
    welded = frequencies(l_frame(math.inf).assemble(), 10)
    np.testing.assert_allclose(welded, plain, rtol=1e-12)
    scale = ALU.youngs_modulus * ALU.iz / 0.4  # EI/L of the jointed member, N m/rad
    stiff = l_frame(1e12 * scale).assemble()
    # error ~ (EI/L) / K_m: 1.9e-7 at 1e6 EI/L, 1e-12 at 1e12 EI/L. A dense eigh of this K
    # (K_m = 1e17 beside the members' 1e4 ... 1e9) is off by 0.1: shift-invert solves it.
    np.testing.assert_allclose(frequencies(stiff, 10), plain, rtol=1e-11)
    soft = frequencies(l_frame(1e-2 * scale).assemble(), 10)
    assert soft[0] < 0.9 * plain[0]


def test_free_hinge_has_a_zero_frequency_rigid_mode():
    parts = l_frame(0.0).assemble()
    lam, vectors = scipy.linalg.eigh(parts.K.toarray(), parts.M.toarray())
    assert abs(lam[0]) < 1e-8 * lam[1] and lam[1] > 0
    r = parts.rigid_rotations[:, 0]
    m = parts.M.toarray()
    cosine = (vectors[:, 0] @ m @ r) / math.sqrt(r @ m @ r)  # eigenvectors are M-normal
    assert abs(abs(cosine) - 1) < 1e-8


def test_l_frame_equals_independent_dense_assembly():
    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    r1 = rz(0.3) @ ry(-0.4) @ rx(0.2)  # columns: member 1's local x, y, z
    r2 = r1 @ rz(math.pi / 2) @ rx(0.5)
    l1, l2, ne, km = 0.6, 0.45, 3, 5e3
    axis = r1[:, 2]
    tensor = np.array([[3e-4, 1e-5, 0], [1e-5, 2e-4, -2e-5], [0, -2e-5, 1e-4]])
    a_pt, b_pt = l1 * r1[:, 0], l1 * r1[:, 0] + l2 * r2[:, 0]
    frame = Frame3D()
    for name, p in (("O", (0, 0, 0)), ("A", a_pt), ("A2", a_pt), ("B", b_pt)):
        frame.add_node(name, p)
    frame.add_member("O", "A", STEEL, elements=ne, orientation=r1[:, 1] + 0.3 * r1[:, 0])
    frame.add_member("A2", "B", ALU, elements=ne, orientation=r2[:, 1])
    frame.add_joint("A", "A2", axis, km)
    frame.add_support("O")
    frame.add_mass("B", 0.4, tensor)
    ours = frequencies(frame.assemble())

    # dense: nodes O, 1, 2, A, A2, 4, 5, B; 6 global DOFs each
    pts = [i / ne * a_pt for i in range(ne + 1)] + [a_pt + i / ne * (b_pt - a_pt)
                                                     for i in range(ne + 1)]
    big_k, big_m = np.zeros((48, 48)), np.zeros((48, 48))
    for member, (rot, sec) in enumerate(((r1, STEEL), (r2, ALU))):
        t12 = np.kron(np.eye(4), rot.T)
        k, m = generated.frame3d_matrices(sec.youngs_modulus, sec.shear_modulus, sec.area,
                                          sec.iy, sec.iz, sec.torsion, sec.density, sec.polar,
                                          np.linalg.norm(pts[1] - pts[0]) if member == 0
                                          else np.linalg.norm(pts[5] - pts[4]))
        for e in range(ne):
            a = member * (ne + 1) + e
            idx = list(range(6 * a, 6 * a + 12))
            big_k[np.ix_(idx, idx)] += t12.T @ np.array(k) @ t12
            big_m[np.ix_(idx, idx)] += t12.T @ np.array(m) @ t12
    big_m[42:45, 42:45] += 0.4 * np.eye(3)
    big_m[45:48, 45:48] += tensor
    # coordinates: nodes 1..A (6 each), phi, nodes 5..B; node A2 = A + axis phi
    t = np.zeros((48, 6 * ne + 1 + 6 * ne))
    t[6:6 * (ne + 1), : 6 * ne] = np.eye(6 * ne)
    t[6 * (ne + 1):6 * (ne + 2), 6 * (ne - 1):6 * ne] = np.eye(6)
    t[6 * (ne + 1) + 3:6 * (ne + 2), 6 * ne] = axis
    t[6 * (ne + 2):, 6 * ne + 1:] = np.eye(6 * ne)
    k_red, m_red = t.T @ big_k @ t, t.T @ big_m @ t
    k_red[6 * ne, 6 * ne] += km
    dense = np.sqrt(scipy.linalg.eigh(k_red, m_red, eigvals_only=True)) / (2 * math.pi)
    np.testing.assert_allclose(ours, dense, rtol=1e-9)


def arm(order=(0, 1, 2), stiffness=(28000.0, 28000.0, 28000.0), elements=4):
    """A 3-joint arm: ground-O about z, A-A2 about y, B-B2 about (0, 1, 1); mass at C."""
    frame = Frame3D("arm")
    for name, p in (("G", (0, 0, 0)), ("O", (0, 0, 0)), ("A", (0, 0, 0.3)),
                    ("A2", (0, 0, 0.3)), ("B", (0.5, 0, 0.3)), ("B2", (0.5, 0, 0.3)),
                    ("C", (0.9, 0.1, 0.3))):
        frame.add_node(name, p)
    frame.add_member("O", "A", STEEL, elements=elements)
    frame.add_member("A2", "B", STEEL, elements=elements, orientation=(0, 1, 0))
    frame.add_member("B2", "C", ALU, elements=elements, orientation=(0, 0, 1))
    frame.add_support("G")
    joints = [("G", "O", (0, 0, 1)), ("A", "A2", (0, 1, 0)), ("B", "B2", (0, 1, 1))]
    for j in order:
        frame.add_joint(*joints[j], stiffness[j])
    frame.add_mass("C", 1.5, (1e-3, 2e-3, 3e-3))
    frame.add_output("sensor", "C", (0, 1, 0))
    return frame


def test_frequencies_do_not_change_under_a_vertical_axis_at_the_support():
    frame = arm()
    base = frequencies(frame.assemble(), 12)
    turned = frame.posed((0.7, 0, 0))
    assert not np.allclose(turned.nodes["C"], frame.nodes["C"])
    np.testing.assert_allclose(frequencies(turned.assemble(), 12), base, rtol=1e-9)
    np.testing.assert_allclose(frequencies(frame.assemble((-2.0, 0, 0)), 12), base, rtol=1e-9)
    bent = frequencies(frame.assemble((0, 0.6, -0.9)), 12)
    assert np.max(np.abs(bent / base - 1)) > 1e-3  # other joints do change the frame


def test_poses_compose_as_products_of_exponentials():
    frame = arm()
    twice = frame.posed((0.2, -0.4, 0.5)).posed((0, 0, 0.7))
    once = frame.posed((0.2, -0.4, 1.2))
    for name, p in once.nodes.items():
        np.testing.assert_allclose(twice.nodes[name], p, atol=1e-14)
    np.testing.assert_allclose(twice.masses["C"][1], once.masses["C"][1], atol=1e-16)
    # a three-joint pose against explicit Rodrigues rotations of the zero-pose screws
    theta = (0.4, -0.7, 1.1)
    scrambled = arm(order=(2, 0, 1))  # joints added distal first
    assert scrambled.joint_order() == (1, 2, 0) and frame.joint_order() == (0, 1, 2)
    posed = scrambled.posed((theta[2], theta[0], theta[1]))
    screws = [(np.zeros(3), np.array([0, 0, 1.0])), (np.array([0, 0, 0.3]), np.array([0, 1.0, 0])),
              (np.array([0.5, 0, 0.3]), np.array([0, 1, 1]) / math.sqrt(2))]

    def exp(j, x):
        point, axis = screws[j]
        return point + rotation_matrix(axis, theta[j]) @ (x - point)

    zero = frame.nodes
    for name, p in zero.items():
        body = 3 if name.startswith("B2") or name == "C" else (
            2 if name.startswith("A2") or name == "B" else (1 if name != "G" else 0))
        expected = np.array(p)
        for j in reversed(range(body)):  # distal first
            expected = exp(j, expected)
        np.testing.assert_allclose(posed.nodes[name], expected, atol=1e-14, err_msg=name)
    rot = np.eye(3)
    for j in range(3):
        rot = rot @ rotation_matrix(screws[j][1], theta[j])
    np.testing.assert_allclose(posed.masses["C"][1], rot @ np.diag([1e-3, 2e-3, 3e-3]) @ rot.T,
                               atol=1e-16)
    np.testing.assert_allclose(posed.outputs["sensor"][0][1], rot @ [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(posed.members[2].orientation, rot @ [0, 0, 1], atol=1e-15)
    axis_b = rotation_matrix(screws[0][1], theta[0]) @ rotation_matrix(screws[1][1], theta[1])
    np.testing.assert_allclose(posed.joints[0].axis, axis_b @ screws[2][1], atol=1e-15)


def test_rigid_rotations_are_strain_free_except_the_own_spring():
    stiffness = (28000.0, 15000.0, 9000.0)
    for angles in (None, (0.3, -0.5, 0.8)):
        parts = arm(stiffness=stiffness).assemble(angles)
        k = parts.K.toarray()
        for j in range(3):
            r = parts.rigid_rotations[:, j]
            phi = parts.coordinate_names.index(f"joint{j}_phi")
            residual = k @ r
            assert residual[phi] == pytest.approx(stiffness[j], rel=1e-9)
            residual[phi] = 0.0
            assert np.max(np.abs(residual)) < 1e-12 * np.max(np.abs(k) @ np.abs(r))
            np.testing.assert_allclose(parts.B2[:, j], -(parts.M @ r), rtol=1e-12, atol=1e-12)
            full = parts.transformation @ r
            tip = 6 * parts.node_names.index("C")
            assert np.linalg.norm(full[tip + 3:tip + 6]) == pytest.approx(1.0)


def test_inertia_load_of_a_unit_angular_acceleration():
    length, ne, tip_mass, izz = 0.8, 5, 0.7, 2e-3
    frame = Frame3D()
    for name, p in (("G", (0, 0, 0)), ("O", (0, 0, 0)), ("E", (length, 0, 0))):
        frame.add_node(name, p)
    nodes = frame.add_member("O", "E", STEEL, elements=ne, orientation=(0, 1, 0))
    frame.add_support("G")
    frame.add_joint("G", "O", (0, 0, 1), 1e4)
    frame.add_mass("E", tip_mass, (1e-3, 1e-3, izz))
    parts = frame.assemble()
    # independent: consistent load int N_i rho A x dx of Hermite cubics, plus the tip mass
    h, rho_a = length / ne, STEEL.mass_per_length
    xi, w = np.polynomial.legendre.leggauss(4)
    s = 0.5 * (xi + 1)
    shapes = np.array([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3),
                       3 * s**2 - 2 * s**3, h * (s**3 - s**2)])
    load = np.zeros(6 * len(parts.node_names))  # over the nodes' global DOFs
    for e in range(ne):
        x = (e + s) * h
        element = shapes @ (0.5 * w * h * rho_a * x)
        for node, offset, value in zip((nodes[e], nodes[e], nodes[e + 1], nodes[e + 1]),
                                       (1, 5, 1, 5), element, strict=True):
            load[6 * parts.node_names.index(node) + offset] += value
    tip = 6 * parts.node_names.index("E")
    load[tip + 1] += tip_mass * length
    load[tip + 5] += izz
    vector = parts.transformation.T @ load  # the coordinates' share of it, T^T f
    np.testing.assert_allclose(parts.M @ parts.rigid_rotations[:, 0], vector, rtol=1e-12,
                               atol=1e-12 * np.abs(vector).max())
    # phi carries the whole moment about the axis: int rho A x^2 dx + m L^2 + Izz
    moment = rho_a * length**3 / 3 + tip_mass * length**2 + izz
    assert vector[parts.coordinate_names.index("joint0_phi")] == pytest.approx(moment, rel=1e-12)


def test_welded_joint_inertia_load_drops_only_the_phi_row():
    stiff = l_frame(1e9).assemble()
    welded = l_frame(math.inf).assemble()
    for parts in (stiff, welded):
        assert parts.B2.shape == (parts.n_dof, 1)
    keep = [i for i, name in enumerate(stiff.coordinate_names) if name != "joint0_phi"]
    assert [stiff.coordinate_names[i] for i in keep] == list(welded.coordinate_names)
    np.testing.assert_allclose(welded.B2[:, 0], stiff.B2[keep, 0], rtol=1e-12, atol=1e-15)


def test_undamped_free_response_conserves_energy_and_rayleigh_damping():
    frame = arm(elements=3)
    parts = frame.assemble((0.2, 0.4, -0.3))
    m, k = parts.M.toarray(), parts.K.toarray()
    force = parts.output_matrix.toarray()[0] * 50.0
    q, v = np.linalg.solve(k, force), np.zeros(len(force))
    acc = np.linalg.solve(m, -k @ q)
    dt = 2e-4
    lhs = scipy.linalg.cho_factor(m + 0.25 * dt**2 * k)
    energy = [0.5 * q @ k @ q]
    for _ in range(300):  # Newmark average acceleration
        new_acc = scipy.linalg.cho_solve(lhs, -k @ (q + dt * v + 0.25 * dt**2 * acc))
        q = q + dt * v + 0.25 * dt**2 * (acc + new_acc)
        v = v + 0.5 * dt * (acc + new_acc)
        acc = new_acc
        energy.append(0.5 * v @ m @ v + 0.5 * q @ k @ q)
    assert np.max(np.abs(np.array(energy) / energy[0] - 1)) < 1e-10
    assert np.max(np.abs(v)) > 0  # it did move
    before = frame.linear_model().C.copy()
    a, b = frame.set_damping_ratios((0.01, 0.02), (5.0, 80.0))
    assert (a, b) == rayleigh_coefficients((0.01, 0.02), (5.0, 80.0))
    assert abs(frame.linear_model().C - before).max() > 0  # not the model cached before
    damped = frame.assemble()
    np.testing.assert_allclose(damped.C.toarray(), a * damped.M.toarray() + b * damped.K.toarray())
    frame.set_rayleigh(0.0, 1e-3)  # eq. 4.1 with eta = 0, beta = 0.001 (Table 4.3)
    np.testing.assert_allclose(frame.assemble().C.toarray(), 1e-3 * frame.assemble().K.toarray())


def test_output_rows_follow_the_member():
    frame = arm()
    parts = frame.assemble((0.0, 0.0, math.pi / 2))
    row = parts.output_matrix.toarray()[0]
    rot = rotation_matrix(np.array([0, 1, 1]) / math.sqrt(2), math.pi / 2)
    names = parts.coordinate_names
    got = [row[names.index(f"nC_{d}")] for d in ("ux", "uy", "uz")]
    np.testing.assert_allclose(got, rot @ [0, 1, 0], atol=1e-15)
    tip = 6 * parts.node_names.index("C")  # and through T, C's displacement along it
    along = (rot @ [0, 1, 0]) @ parts.transformation[tip:tip + 3].toarray()
    np.testing.assert_allclose(row, along, atol=1e-15)
    assert parts.output_names == ("sensor",)


def test_thesis_sized_robot_assembles_sparse():
    # the built-in thesis robot on chapter 4's 1 mm mesh; its speed is measured in make
    # bench, not here
    from resvib.io import frame_from_table
    from resvib.thesis.robot_results import robot_table

    frame = frame_from_table(robot_table(), "thesis_robot.toml", element_size=0.001)
    parts = frame.assemble((math.radians(60), math.radians(30), math.radians(50)))
    assert sum(len(m.nodes) - 1 for m in frame.members) == 1982
    assert 11_800 < parts.n_dof < 12_000
    assert parts.K.nnz < 40 * parts.n_dof and parts.M.nnz < 100 * parts.n_dof
    lam = scipy.sparse.linalg.eigsh(parts.K.tocsc(), k=10, M=parts.M.tocsc(), sigma=-1.0,
                                    return_eigenvectors=False)
    f = np.sort(np.sqrt(lam)) / (2 * math.pi)  # SciPy's own shift-invert on the matrices
    assert 5.0 < f[0] < 15.0 and np.all(np.diff(f) > 0)
    r = parts.rigid_rotations
    residual = parts.K @ r  # exactly K_m on phi_j and nothing else (tests/test_segments.py)
    for j in range(3):
        residual[parts.coordinate_names.index(f"joint{j}_phi"), j] -= 28000.0
    assert np.max(np.abs(residual)) == 0.0


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda f: f.add_member("O", "O2", STEEL, elements=2),
         r"member 'O'-'O2': the end nodes coincide at \(0.0, 0.0, 0.0\)"),
        (lambda f: f.add_member("O", "A", STEEL, elements=2, orientation=(2, 0, 0)),
         r"orientation = \(2, 0, 0\): is parallel to member 'O'-'A'"),
        (lambda f: f.add_member("O", "A", STEEL), r"elements = None, element_size = None: give"),
        (lambda f: f.add_member("O", "A", STEEL, elements=2, element_size=0.1), r"exactly one"),
        (lambda f: f.add_joint("O", "A", (0, 0, 1), 1.0),
         r"joint 'O'-'A': .* got \(0.0, 0.0, 0.0\) and \(1.0, 0.0, 0.0\)"),
        (lambda f: f.add_joint("O", "O2", (0, 0, 0), 1.0),
         r"axis = \(0, 0, 0\): must be a non-zero"),
        (lambda f: f.add_joint("O", "O2", (0, 0, 1), -1.0), r"stiffness = -1.0: must be >= 0"),
        (lambda f: f.add_node("O", (1, 2, 3)), r"node = 'O': names must be non-empty and unique"),
        (lambda f: f.add_support("O", ("ux", "tz")), r"dofs = 'tz': must be 'all' or among"),
        (lambda f: f.add_output("s", "A", (0, 1, 0), kind="velocity"), r"kind = 'velocity'"),
        (lambda f: f.add_mass("A", 1.0, (1, -1, 1)), r"inertia\[1\] = -1.0: must not be negative"),
        (lambda f: Section3D("x", 1, 1, 1, 1, -1, 1, 1), r"iy = -1: must be positive"),
    ],
)
def test_bad_input_names_the_key_value_and_rule(build, message):
    frame = Frame3D()
    for name, p in (("O", (0, 0, 0)), ("O2", (0, 0, 0)), ("A", (1, 0, 0))):
        frame.add_node(name, p)
    with pytest.raises(ResvibError, match=message):
        build(frame)


def test_bad_mechanisms_are_reported():
    frame = arm()
    with pytest.raises(ResvibError, match=r"angles = .*: expected 3 joint angles .* got 2"):
        frame.posed((0.1, 0.2))
    with pytest.raises(ResvibError, match=r"expected 3 joint angles"):
        frame.assemble(0.3)
    floating = Frame3D()
    for name, p in (("O", (0, 0, 0)), ("O2", (0, 0, 0)), ("A", (1, 0, 0))):
        floating.add_node(name, p)
    floating.add_member("O2", "A", STEEL, elements=2)
    floating.add_joint("O", "O2", (0, 0, 1), 10.0)
    with pytest.raises(ResvibError, match=r"1 joints but no supports"):
        floating.joint_order()
    floating.add_support("A")  # the moving side holds the support: base and moving swapped
    with pytest.raises(ResvibError, match=r"joint 0 .*reaches the support at node 'A'"):
        floating.assemble()
    with pytest.raises(ResvibError, match=r"moving = 'O2': is already the moving node of joint 0"):
        floating.add_joint("O", "O2", (0, 0, 1), 10.0)
    loop = arm()
    loop.add_member("C", "G", STEEL, elements=1)  # back to the ground node
    with pytest.raises(ResvibError, match=r"closed loop"):
        loop.joint_order()


def test_shear_energy_of_a_tip_load_is_p_squared_l_over_2_kappa_g_a():
    """A tip load P on a cantilever: every element carries the shear force P, so the shear
    energy Timoshenko elements would store is P^2 L / (2 kappa G A), and the bending energy
    the Euler-Bernoulli mesh stores exactly is P^2 L^3 / (6 E I)."""
    length, load, kappa = 1.2, 150.0, 0.5
    frame = skew_cantilever(8, length)
    parts, elements = frame.assemble(), frame.elements()
    assert elements.lengths.sum() == pytest.approx(length, rel=1e-14)
    tip = parts.node_names.index("tip")
    force = np.zeros(parts.transformation.shape[0])
    force[6 * tip:6 * tip + 3] = load * elements.triads[-1][1]  # along the local y axis
    static = scipy.sparse.linalg.spsolve(parts.K.tocsc(), parts.transformation.T @ force)
    nodal = parts.transformation @ static
    shear = elements.end_forces(nodal)[:, 1]
    np.testing.assert_allclose(np.abs(shear), load, rtol=1e-9)
    expected = load**2 * length / (2 * kappa * STEEL.shear_modulus * STEEL.area)
    assert elements.shear_energy(nodal, kappa) == pytest.approx(expected, rel=1e-9)
    bending = 0.5 * static @ (parts.K @ static)
    assert bending == pytest.approx(load**2 * length**3 / (6 * STEEL.youngs_modulus * STEEL.iz),
                                    rel=1e-9)
    with pytest.raises(ResvibError, match="shear_coefficient"):
        elements.shear_energy(nodal, 0.0)


def test_a_frame_without_a_sensor_keeps_its_every_coordinate_output_sparse():
    # every coordinate as an output: an n x n identity held sparse (n nonzeros), never
    # dense (at the thesis' 1 mm mesh a dense one is 1.1 GB and took 9 s to build)
    from resvib.io import frame_from_table
    from resvib.thesis.robot_results import robot_table

    table = {key: value for key, value in robot_table().items() if key != "sensor"}
    bare = frame_from_table(table, "no sensor").linear_model()
    named = frame_from_table(robot_table(), "thesis_robot.toml").linear_model()
    n = bare.n_dof
    assert scipy.sparse.issparse(bare.output_matrix) and bare.output_matrix.nnz == n
    assert bare.output_names == bare.coordinate_names
    column = bare.coordinate_names.index("joint0_phi")
    assert np.array_equal(bare.output_row("joint0_phi"), np.eye(n)[column])
    np.testing.assert_allclose(bare.modes(3).natural_frequencies_hz,
                               named.modes(3).natural_frequencies_hz, rtol=1e-12)
    # the every-coordinate response is the solution vector itself
    s = 2j * math.pi * 3.0
    direct = scipy.sparse.linalg.spsolve(
        (s**2 * bare.M + s * bare.C + bare.K).tocsc(),
        (bare.B0 + s * bare.B1 + s**2 * bare.B2)[:, 0].astype(complex))
    np.testing.assert_allclose(bare.frequency_response(s)[:, 0], direct, rtol=1e-12,
                               atol=1e-12 * np.abs(direct).max())
    assert scipy.sparse.issparse(bare.with_damping(bare.C).output_matrix)
    modal, shapes = bare.modal(4)
    assert isinstance(modal.output_matrix, np.ndarray) and modal.output_matrix.shape == (n, 4)
    np.testing.assert_array_equal(modal.output_matrix, shapes)


def test_a_members_interior_nodes_are_placed_and_named_as_one_by_one():
    """add_member adds its interior nodes at once: at p0 + (p1 - p0) s / L bit for bit,
    named start-end#k; a name already taken is one error naming it, and nothing added."""
    frame = Frame3D("names")
    frame.add_node("A", (0.0, 0.0, 0.0))
    frame.add_node("B", (0.3, -0.2, 0.7))
    names = frame.add_member("A", "B", STEEL, elements=7, stations=[0.05])
    p0, p1 = np.array([0.0, 0.0, 0.0]), np.array([0.3, -0.2, 0.7])
    length = float(np.linalg.norm(p1 - p0))
    stations = member_stations(length, 7, [0.05])
    assert names == ["A", *[f"A-B#{k}" for k in range(1, stations.size - 1)], "B"]
    for k, s in enumerate(stations[1:-1], start=1):
        assert frame.nodes[f"A-B#{k}"] == tuple((p0 + (p1 - p0) * s / length).tolist())
    frame.add_node("C", (1.0, 0.0, 0.0))
    frame.add_node("A-C#2", (5.0, 5.0, 5.0))
    before = dict(frame.nodes)
    with pytest.raises(ResvibError, match=r"node = 'A-C#2': names must be .*unique"):
        frame.add_member("A", "C", STEEL, elements=3)
    assert frame.nodes == before
