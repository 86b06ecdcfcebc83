"""Member interiors condensed onto their ends: exact coordinates for fine frame meshes.

The static shapes against the mesh's own statics and against a wrong derivation; the
condensed stiffness against G^T K G where that product is still well conditioned; the
thesis robot's assembly against the nodal one it replaced on coarse meshes, its rigid
joint rotations (exactly K_m, evaluated without rounding) and its frequencies down to
0.5 mm elements; the round-off estimate and its warning on models that stay
ill-conditioned.
"""

import math
import warnings

import numpy as np
import pytest
import scipy.sparse
import sympy as sp
from resvib.generated import beam as generated

from derive.beam import (
    BeamDerivationError,
    derive_frame3d,
    derive_planar,
    derive_static_shapes,
    verify_static_shapes,
)
from resvib import cli
from resvib.errors import ResvibWarning
from resvib.model import LinearModel
from resvib.modes import ROUNDING_WARNING, rounding_errors, shift_invert_modes
from resvib.systems.frame import PlanarFrame
from resvib.systems.frame3d import Frame3D, Section3D
from resvib.systems.frame_elements import Section
from resvib.systems.segments import find_segments
from resvib.thesis.robot_results import STOP, robot

STEEL = Section3D("steel", 210e9, 80e9, 7850, 1e-3, 2e-7, 5e-7, 3e-7, 7e-7)
#: f1, f2, f3 of the thesis robot at the stop pose on 12.5 mm elements (Hz), computed by
#: the nodal assembly this one replaced; 25 mm gives the same to 3e-9 (the mass's h^4)
_SPLIT = 134217729.0  # 2^27 + 1: Veltkamp's split of a double into two halves


def _two_product(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """a b = p + e exactly (Dekker), elementwise."""
    p = a * b
    c, d = _SPLIT * a, _SPLIT * b
    ah, bh = c - (c - a), d - (d - b)
    al, bl = a - ah, b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def exact_energy(stiffness, r: np.ndarray) -> float:
    """r^T K r of the stored doubles without rounding (error-free products, fsum)."""
    coo = scipy.sparse.coo_matrix(stiffness)
    p, e = _two_product(coo.data, r[coo.row])
    terms = [part for x in (p, e) for part in _two_product(x, r[coo.col])]
    return math.fsum(np.concatenate(terms).tolist())


def nodal_model(parts, mech):
    """The nodal assembly the condensed one replaced: absolute DOFs, T^T K_full T."""
    names, moving = parts.node_names, {int(m): j for j, m in enumerate(mech.joint_moving)}
    columns, count = {}, 0
    for p in range(len(names)):
        if p in moving:
            continue
        for d in range(6):
            if mech.transformation[6 * p + d].nnz:  # not a supported DOF
                columns[6 * p + d] = count
                count += 1
    phi = {j: count + k for k, j in enumerate(sorted(mech.phi))}
    rows, cols, vals = [], [], []

    def place(node, row_node, d):
        if node in moving:
            j = moving[node]
            place(int(mech.joint_base[j]), row_node, d)
            if d >= 3 and j in phi:
                rows.append(6 * row_node + d)
                cols.append(phi[j])
                vals.append(mech.joint_axes[j][d - 3])
        elif 6 * node + d in columns:
            rows.append(6 * row_node + d)
            cols.append(columns[6 * node + d])
            vals.append(1.0)

    for p in range(len(names)):
        for d in range(6):
            place(p, p, d)
    t = scipy.sparse.csr_matrix((vals, (rows, cols)), shape=(6 * len(names),
                                                             count + len(phi)))
    springs = np.zeros(t.shape[1])
    for j, c in phi.items():
        springs[c] = mech.joint_stiffness[j]
    return (t.T @ mech.stiffness_full @ t + scipy.sparse.diags(springs)), \
        t.T @ mech.mass_full @ t


def frequencies(stiffness, mass, count=3):
    """The lowest natural frequencies, Hz (shift-invert)."""
    return np.sqrt(shift_invert_modes(stiffness, mass, count)[0]) / (2 * math.pi)


# ------------------------------------------------------------------ static shapes
@pytest.mark.parametrize("space", [False, True])
def test_static_shapes_are_what_the_mesh_solves_at_its_interior_nodes(space):
    rng = np.random.default_rng(3)
    length = 0.7
    xi = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.05, 0.95, 5)]))  # unequal
    d = 6 if space else 3
    size = d * xi.size
    k = np.zeros((size, size))
    for e, h in enumerate(np.diff(xi) * length):
        block = np.array(generated.frame3d_stiffness(210e9, 80e9, 1e-3, 2e-7, 5e-7, 3e-7, h)
                         if space else generated.planar_stiffness(210e9, 1e-3, 2e-7, h))
        k[d * e:d * e + 2 * d, d * e:d * e + 2 * d] += block
    ends = np.r_[0:d, size - d:size]
    inner = np.r_[d:size - d]
    u_ends = rng.standard_normal(2 * d)
    solved = np.linalg.solve(k[np.ix_(inner, inner)], -k[np.ix_(inner, ends)] @ u_ends)
    shape = generated.frame3d_static_shape if space else generated.planar_static_shape
    expected = np.concatenate([np.array(shape(x, length), dtype=float) @ u_ends
                               for x in xi[1:-1]])
    np.testing.assert_allclose(solved, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_derivation_refuses_a_shape_that_carries_an_interior_force():
    shapes = derive_static_shapes()
    xi = sp.Symbol("xi", real=True)
    wrong = shapes.planar.copy()
    wrong[1, 2] = wrong[1, 2] + xi**2 * (1 - xi) ** 2  # a bubble the statics do not have
    with pytest.raises(BeamDerivationError, match="interior force"):
        verify_static_shapes(type(shapes)(wrong, shapes.frame3d), derive_planar(),
                             derive_frame3d())


# ------------------------------------------------------------------ segments
def test_segments_are_the_straight_uniform_runs_between_kept_nodes():
    xyz = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 2], [4, 0]], dtype=float)
    starts, ends = np.array([0, 2, 2, 3, 4, 3]), np.array([1, 1, 3, 4, 5, 6])
    keys = np.array([0, 0, 0, 0, 0, 1])
    keep = np.zeros(7, dtype=bool)
    segments = find_segments(starts, ends, xyz, keys, keep)
    runs = sorted(tuple(sorted((int(s.nodes[0]), int(s.nodes[-1])))) for s in segments)
    # 0-1-2-3 straight (element 1 reversed), 3 a junction, 3-4-5 straight, 3-6 its own
    assert runs == [(0, 3), (3, 5), (3, 6)]
    keep[1] = True
    assert len(find_segments(starts, ends, xyz, keys, keep)) == 4


def test_condensed_stiffness_is_g_transpose_k_g_where_that_is_well_conditioned():
    frame = robot(0.1).posed(STOP)
    xyz = np.array(list(frame.nodes.values()))
    structure = frame._structure(frame._layout(), xyz)
    g, k = structure.expansion, structure.stiffness_full
    product = (g.T @ k @ g).toarray()
    written = structure.condensed.toarray()
    # the written-down blocks are exact; the product carries eps |G|^T |K| |G| of rounding
    scale = (abs(g).T @ abs(k) @ abs(g)).toarray()
    assert np.all(np.abs(product - written) <= 1e-12 * scale + 1e-12 * np.abs(written).max())
    # and G is unit diagonal with G^-1 = 2 I - G (interior rows reference only end columns)
    assert np.allclose((g @ (2 * scipy.sparse.eye(g.shape[0]) - g)).toarray(),
                       np.eye(g.shape[0]), atol=1e-12)


# ------------------------------------------------------------------ the thesis robot
@pytest.mark.parametrize("size", [0.2, 0.1, 0.05])
def test_coarse_meshes_agree_with_the_nodal_assembly(size):
    frame = robot(size).posed(STOP)
    parts, mech = frame.assemble(), frame.mechanism()
    ours = frequencies(parts.K, parts.M, 6)
    stiffness, mass = nodal_model(parts, mech)
    omega2, shapes = shift_invert_modes(stiffness, mass, 6)
    theirs = np.sqrt(omega2) / (2 * math.pi)
    # they differ by the nodal assembly's own round-off, which its estimate bounds here:
    # 1e-10 at 0.2 and 0.1 m, 2e-9 at 0.05 m (estimates 6e-10, 7e-10, 8e-9)
    bound = rounding_errors(stiffness, shapes, omega2)
    assert np.all(np.abs(ours / theirs - 1) <= bound + 1e-11), (ours / theirs - 1, bound)
    assert np.all(bound < 1e-8)


@pytest.mark.parametrize("size", [0.001, 0.0005])
def test_rigid_joint_rotations_carry_exactly_the_motor_stiffness(size):
    parts = robot(size).assemble(STOP)
    assert 11_800 * 0.001 / size < parts.n_dof < 12_100 * 0.001 / size
    for j in range(3):
        r = parts.rigid_rotations[:, j]
        energy = exact_energy(parts.K, r)
        assert abs(energy - 28000.0) <= 1e-10 * 28000.0, (j, energy)
        assert np.count_nonzero(r) == 1  # phi_j alone: nothing relative to the joint frame
        field = parts.transformation @ r  # and it is the rigid rotation of the distal side
        assert np.max(np.abs(parts.M @ r + parts.B2[:, j])) <= 1e-12 * np.max(np.abs(
            parts.B2[:, j]))
        assert np.max(np.abs(field)) > 0.5


def test_thesis_robot_frequencies_stay_converged_down_to_half_a_millimetre():
    converged = robot(0.0125).natural_frequencies(3, STOP, cache=False)
    coarse = robot(0.025).natural_frequencies(3, STOP, cache=False)
    np.testing.assert_allclose(coarse, converged, rtol=1e-8)  # the mesh study's own limit
    for size in (0.001, 0.0005):  # the thesis' 1 mm mesh (11,895 DOF) and half of it
        with warnings.catch_warnings():
            warnings.simplefilter("error", ResvibWarning)  # and no warning on the way
            fine = robot(size).natural_frequencies(3, STOP, cache=False)
        np.testing.assert_allclose(fine, converged, rtol=1e-6)


def test_thesis_robot_modes_at_1_mm_through_the_linear_model():
    model = robot(0.001).linear_model(STOP)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ResvibWarning)
        modes = model.modes(3)
    assert np.all(modes.rounding_errors < 1e-9)
    converged = robot(0.0125).natural_frequencies(3, STOP, cache=False)
    np.testing.assert_allclose(modes.natural_frequencies_hz, converged, rtol=1e-6)


def test_coordinates_map_back_to_nodal_displacements():
    frame = robot(0.05).posed(STOP)
    xyz = np.array(list(frame.nodes.values()))
    c = frame._coordinates(xyz)
    q = np.random.default_rng(5).standard_normal(len(c.names))
    np.testing.assert_allclose(frame._coordinates_of(c, c.transformation @ q), q,
                               rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------ the warning
def stub_frame(stub: float) -> Frame3D:
    """A soft member on a motor joint with a short stiff stub at its tip: ill-conditioned."""
    soft = Section3D("soft", 210e9, 80e9, 7850, 1e-4, 1e-10, 1e-10, 2e-10)
    stiff = Section3D("stiff", 210e9, 80e9, 7850, 1e-2, 1e-5, 1e-5, 2e-5)
    frame = Frame3D("stub")
    for name, p in (("G", (0, 0, 0)), ("O", (0, 0, 0)), ("A", (1, 0, 0)),
                    ("B", (1 + stub, 0, 0))):
        frame.add_node(name, p)
    frame.add_member("O", "A", soft, elements=10, orientation=(0, 1, 0))
    frame.add_member("A", "B", stiff, elements=1, orientation=(0, 1, 0))
    frame.add_support("G")
    frame.add_joint("G", "O", (0, 0, 1), 10.0)
    frame.add_mass("B", 1.0)
    return frame


def test_an_ill_conditioned_frame_warns_with_its_estimated_error():
    # a 1 mm stub 1e7 times stiffer than the member it ends moves with the member's tip as
    # a rigid piece through entries of 1e16 N/m: f1 is 4e-4 off, and it says so
    with pytest.warns(ResvibWarning, match=r"stub: f1 = 0\.\d+ Hz may be off by about"):
        modes = stub_frame(1e-3).linear_model().modes(2)
    soft = Section3D("soft", 210e9, 80e9, 7850, 1e-4, 1e-10, 1e-10, 2e-10)
    lumped = Frame3D("the stub as a rigid lumped mass at A")  # the same physics, well posed
    for name, p in (("G", (0, 0, 0)), ("O", (0, 0, 0)), ("A", (1, 0, 0))):
        lumped.add_node(name, p)
    lumped.add_member("O", "A", soft, elements=10, orientation=(0, 1, 0))
    lumped.add_support("G")
    lumped.add_joint("G", "O", (0, 0, 1), 10.0)
    mass = 1.0 + 7850 * 1e-2 * 1e-3
    centre = (1.0 * 1e-3 + 7850 * 1e-2 * 1e-3 * 0.5e-3) / mass
    lumped.add_mass("A", mass, (0.0, mass * centre**2, mass * centre**2))
    reference = lumped.linear_model().modes(1).natural_frequencies_hz[0]
    error = abs(modes.natural_frequencies_hz[0] / reference - 1)
    assert 1e-5 < error < modes.rounding_errors[0] < 100 * error
    with pytest.warns(ResvibWarning):
        stub_frame(1e-3).natural_frequencies(2, cache=False)
    with warnings.catch_warnings():  # the member alone is fine
        warnings.simplefilter("error", ResvibWarning)
        well = stub_frame(0.3)
        assert np.all(well.linear_model().modes(2).rounding_errors < ROUNDING_WARNING)


def test_a_planar_cantilever_meshed_far_too_finely_warns():
    section = Section.rectangle(68e9, 2800, 0.0254, 0.0008)
    frame = PlanarFrame("fine cantilever")
    nodes = frame.add_member(frame.add_node(0, 0), (0.504, 0), section, elements=2000)
    frame.fix(nodes[0])
    parts = frame.assemble()
    model = LinearModel(parts.M, parts.C, parts.K, name=frame.name)
    with pytest.warns(ResvibWarning, match="fine cantilever: f1 = 2.5"):
        modes = model.modes(1)
    exact = (1.875104068711961**2 * math.sqrt(section.bending_stiffness
                                              / section.mass_per_length) / 0.504**2 / (2 * math.pi))
    error = abs(modes.natural_frequencies_hz[0] / exact - 1)  # 3e-6: round-off, not h^4
    assert 0.1 * error < modes.rounding_errors[0] < 1000 * error


def test_rounding_errors_are_nan_for_rigid_modes_and_scale_with_the_entries():
    k = np.array([[2.0, -1.0], [-1.0, 2.0]]) * 1e3
    shapes = np.array([[1.0, 1.0], [1.0, -1.0]]) / math.sqrt(2)
    errors = rounding_errors(k, shapes, np.array([1e3, 3e3]))
    assert np.all(errors > 0) and np.all(errors < 1e-15)
    assert np.isnan(rounding_errors(k, shapes, np.array([0.0, 3e3]))[0])


def test_the_command_line_prints_the_warning_as_one_line(tmp_path, capsys):
    path = tmp_path / "stub.toml"
    path.write_text("""
[frame]
name = "stub"
[frame.nodes]
G = [0, 0, 0]
O = [0, 0, 0]
A = [1, 0, 0]
B = [1.001, 0, 0]
[[frame.sections]]
name = "soft"
youngs_modulus = 210e9
shear_modulus = 80e9
density = 7850
area = 1e-4
iy = 1e-10
iz = 1e-10
torsion = 2e-10
[[frame.sections]]
name = "stiff"
youngs_modulus = 210e9
shear_modulus = 80e9
density = 7850
area = 1e-2
iy = 1e-5
iz = 1e-5
torsion = 2e-5
[[frame.members]]
from = "O"
to = "A"
section = "soft"
elements = 10
orientation = [0, 1, 0]
[[frame.members]]
from = "A"
to = "B"
section = "stiff"
elements = 1
orientation = [0, 1, 0]
[[frame.supports]]
node = "G"
[[frame.joints]]
base = "G"
moving = "O"
axis = [0, 0, 1]
stiffness = 10
[[frame.masses]]
node = "B"
mass = 1.0
""", encoding="utf-8")
    assert cli.main(["modes", str(path), "--count", "2"]) == 0
    out, err = capsys.readouterr()
    assert "Modes of stub" in out
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("resvib: warning: stub: f1 = ")


def universal_arm():
    """Two joints at one point (a universal joint: A-A2 about y, then A2-A3 about z) and a
    welded one, on members of several elements."""
    frame = Frame3D("universal")
    for name, p in (("G", (0, 0, 0)), ("O", (0, 0, 0)), ("A", (0, 0, 0.4)),
                    ("A2", (0, 0, 0.4)), ("A3", (0, 0, 0.4)), ("B", (0.3, 0.1, 0.5)),
                    ("B2", (0.3, 0.1, 0.5)), ("C", (0.6, 0.1, 0.5))):
        frame.add_node(name, p)
    frame.add_member("O", "A", STEEL, elements=5)
    frame.add_member("A3", "B", STEEL, elements=6, orientation=(0, 1, 0))
    frame.add_member("B2", "C", STEEL, elements=4, orientation=(0, 0, 1))
    frame.add_support("G")
    frame.add_joint("G", "O", (0, 0, 1), 2e4)
    frame.add_joint("A", "A2", (0, 1, 0), 8e3)
    frame.add_joint("A2", "A3", (0, 0, 1), 5e3)
    frame.add_joint("B", "B2", (1, 0, 0))  # welded
    frame.add_mass("C", 0.8, (1e-3, 2e-3, 3e-3))
    frame.add_output("sensor", "C", (0, 0, 1))
    return frame


def test_chained_and_welded_joints_agree_with_the_nodal_assembly():
    frame = universal_arm().posed((0.3, -0.4, 0.7, 0.2))
    parts, mech = frame.assemble(), frame.mechanism()
    stiffness, mass = nodal_model(parts, mech)
    omega2, shapes = shift_invert_modes(stiffness, mass, 8)
    np.testing.assert_allclose(frequencies(parts.K, parts.M, 8),
                               np.sqrt(omega2) / (2 * math.pi), rtol=1e-10)
    for j, k_m in enumerate((2e4, 8e3, 5e3)):
        r = parts.rigid_rotations[:, j]
        assert exact_energy(parts.K, r) == k_m and np.count_nonzero(r) == 1
    # the welded joint: its rigid rotation wherever the coordinates hold it, and B2 the
    # consistent load of the full field
    welded = parts.rigid_rotations[:, 3]
    assert exact_energy(parts.K, welded) > 0  # it bends the member the weld joins
    c = frame._coordinates(np.array(list(frame.nodes.values())))
    field = parts.transformation @ welded
    tip = 6 * parts.node_names.index("C")
    axis = np.array(frame.joints[3].axis)
    np.testing.assert_allclose(field[tip + 3:tip + 6], axis, atol=1e-12)
    np.testing.assert_allclose(frame._coordinates_of(c, field), welded, atol=1e-12)
