"""Planar frames: transformation, joints, loads, Rayleigh damping and scalable modes."""

import math

import numpy as np
import pytest
import scipy.sparse
from hypothesis import given, settings
from hypothesis import strategies as st

from resvib import Chain, LinearModel, PlanarFrame, ResvibError, Section, rayleigh_coefficients
from resvib.modes import LARGE_MODEL_DOF
from resvib.solvers.stepping import _bandwidth
from resvib.systems.frame import rayleigh_damping_ratios
from resvib.systems.frame_elements import element_matrices, transformation

STEEL = Section(200e9, 7800, 64e-6, 54.61e-12)  # the link of Table 2.10
ALU = Section.rectangle(68e9, 2800, 0.0254, 0.0008)


def l_frame(angle=0.0, elements=6, clamped=True):
    """An L-shaped frame clamped at the origin, two members of different sections."""
    frame = PlanarFrame("L")
    c, s = math.cos(angle), math.sin(angle)

    def point(x, y):
        return (c * x - s * y, s * x + c * y)

    root = frame.add_node(*point(0, 0))
    first = frame.add_member(root, point(0.4, 0), STEEL, elements)
    second = frame.add_member(first[-1], point(0.4, 0.3), ALU, elements)
    if clamped:
        frame.fix(root)
    frame.add_mass(second[-1], 0.05, 1e-5)
    return frame, second[-1]


def cantilever(elements=8, section=ALU, length=0.504, angle=0.0):
    frame = PlanarFrame("cantilever")
    end = (length * math.cos(angle), length * math.sin(angle))
    nodes = frame.add_member(frame.add_node(0, 0), end, section, elements)
    frame.fix(nodes[0])
    return frame, nodes


# -------------------------------------------------------------------- transformation
def test_transformation_is_orthogonal_and_rotates_rigid_motions():
    t = transformation(0.7)
    np.testing.assert_allclose(t @ t.T, np.eye(6), atol=1e-15)
    k, m = element_matrices((0.1, 0.2), (0.4, 0.6), STEEL)
    x1, y1, x2, y2 = 0.1, 0.2, 0.4, 0.6
    rigid = np.array([[1, 0, 0, 1, 0, 0], [0, 1, 0, 0, 1, 0],
                      [-y1, x1, 1, -y2, x2, 1]], float).T  # x, y and a small rotation
    np.testing.assert_allclose(k @ rigid, 0, atol=1e-9 * np.abs(k).max())
    length = math.hypot(0.3, 0.4)
    mass = STEEL.mass_per_length * length
    for d in range(2):
        assert rigid[:, d] @ m @ rigid[:, d] == pytest.approx(mass, rel=1e-14)


@settings(max_examples=15, deadline=None)
@given(st.floats(0.0, 2 * math.pi))
def test_a_rotated_frame_has_the_same_frequencies(angle):
    reference = l_frame(0.0)[0].linear_model().modes(6).natural_frequencies_hz
    rotated = l_frame(angle)[0].linear_model().modes(6).natural_frequencies_hz
    np.testing.assert_allclose(rotated, reference, rtol=1e-9)


@pytest.mark.parametrize("angle", [0.3, math.pi / 2, 2.5, -1.0])
def test_inclined_cantilever_static_tip_load(angle):
    frame, nodes = cantilever(4, STEEL, 0.5, angle)
    # a load perpendicular to the member: the components of a unit normal force
    frame.add_force("P", nodes[-1], "x", -math.sin(angle))
    frame.add_force("P", nodes[-1], "y", math.cos(angle))
    frame.add_output("normal", nodes[-1], "x", -math.sin(angle))
    frame.add_output("normal", nodes[-1], "y", math.cos(angle))
    model = frame.linear_model()
    q = np.linalg.solve(model.K, model.B0[:, 0])
    deflection = model.output_matrix[0] @ q
    assert deflection == pytest.approx(0.5**3 / (3 * STEEL.bending_stiffness), rel=1e-10)


def test_uniform_load_on_an_inclined_cantilever():
    """Consistent loads: q L^4/(8 EI) at the tip, exact at the nodes; global gravity."""
    angle = 0.4
    frame, nodes = cantilever(5, STEEL, 0.5, angle)
    frame.add_distributed_input("q", range(5), qy=1.0)  # local transverse, 1 N/m
    frame.add_distributed_input("g", range(5), qy=-1.0, local=False)  # global -y
    frame.add_output("tip_normal", nodes[-1], "x", -math.sin(angle))
    frame.add_output("tip_normal", nodes[-1], "y", math.cos(angle))
    model = frame.linear_model()
    q = np.linalg.solve(model.K, model.B0)
    tip = model.output_matrix[0] @ q
    expected = 0.5**4 / (8 * STEEL.bending_stiffness)
    assert tip[0] == pytest.approx(expected, rel=1e-10)
    assert tip[1] == pytest.approx(-math.cos(angle) * expected, rel=1e-6)


# ------------------------------------------------------------------------- joints
def joint_cantilever(stiffness, elements=10):
    """A cantilever whose root is a joint: fixed node 0, link starting at node 1."""
    frame = PlanarFrame("joint")
    ground = frame.add_node(0, 0)
    start = frame.add_node(0, 0)
    frame.fix(ground)
    frame.add_joint(ground, start, stiffness)
    frame.add_member(start, (0.5, 0), STEEL, elements)
    return frame


def test_rigid_joint_equals_a_clamp_and_stiff_spring_tends_to_it():
    clamped = cantilever(10, STEEL, 0.5)[0].linear_model().modes(3).natural_frequencies_hz
    rigid = joint_cantilever(math.inf).linear_model()
    assert rigid.n_dof == 30
    np.testing.assert_allclose(rigid.modes(3).natural_frequencies_hz, clamped, rtol=1e-12)
    previous = None
    for k in (1e2, 1e4, 1e6):
        f = joint_cantilever(k).linear_model().modes(3).natural_frequencies_hz
        error = abs(f[0] / clamped[0] - 1)
        assert f[0] < clamped[0]
        if previous is not None:
            assert error < previous / 50  # ~ 1/k
        previous = error
    assert previous < 1e-4


def test_zero_stiffness_joint_is_a_hinge():
    """k = 0: a pinned-free link, one rigid rotation, then beta L = 3.9266, 7.0686."""
    model = joint_cantilever(0.0, 40).linear_model()
    modes = model.modes(3)
    assert modes.natural_frequencies_hz[0] == 0 and np.isnan(modes.damping_ratios[0])
    beta = np.array([3.926602312, 7.068582745])
    wave = math.sqrt(STEEL.bending_stiffness / STEEL.mass_per_length)
    expected = beta**2 / 0.5**2 * wave / (2 * math.pi)
    np.testing.assert_allclose(modes.natural_frequencies_hz[1:], expected, rtol=1e-6)
    # a motor joint to a fixed node is a rotational spring to ground at the root
    frame = PlanarFrame()
    nodes = frame.add_member(frame.add_node(0, 0), (0.5, 0), STEEL, 10)
    frame.fix(nodes[0], ("x", "y"))
    frame.add_spring(nodes[0], "rz", 16000.0)
    spring = frame.linear_model()
    motor = joint_cantilever(16000.0).linear_model()
    np.testing.assert_allclose(motor.K, spring.K)
    np.testing.assert_allclose(motor.M, spring.M)


def test_hinge_between_two_members_shares_translations():
    frame = PlanarFrame()
    left = frame.add_member(frame.add_node(0, 0), (0.25, 0), STEEL, 4)
    mid = frame.add_node(0.25, 0)
    frame.add_joint(left[-1], mid, 0.0)
    right = frame.add_member(mid, (0.5, 0), STEEL, 4)
    frame.fix(left[0], ("x", "y"))
    frame.fix(right[-1], ("x", "y"))
    numbers = frame.dof_numbers()
    assert numbers[left[-1], 0] == numbers[mid, 0] and numbers[left[-1], 1] == numbers[mid, 1]
    assert numbers[left[-1], 2] != numbers[mid, 2]
    # two pinned-pinned halves joined by a hinge: a mechanism (one zero mode)
    f = frame.linear_model().modes(2).natural_frequencies_hz
    assert f[0] == 0 and f[1] > 0


# ---------------------------------------------------------------- damping, modes
def test_rayleigh_coefficients_hit_two_targets():
    a, b = rayleigh_coefficients([0.02, 0.05], [3.0, 40.0])
    np.testing.assert_allclose(rayleigh_damping_ratios(a, b, [3.0, 40.0]), [0.02, 0.05])
    frame = l_frame()[0]
    model = frame.linear_model()
    f = model.modes(2).natural_frequencies_hz
    frame.set_damping_ratios([0.01, 0.03], f)
    damped = frame.linear_model().modes(4)
    np.testing.assert_allclose(damped.damping_ratios[:2], [0.01, 0.03], rtol=1e-9)
    np.testing.assert_allclose(damped.damping_ratios,
                               rayleigh_damping_ratios(*frame.rayleigh,
                                                       damped.natural_frequencies_hz))
    with pytest.raises(ResvibError, match="Rayleigh damping needs both >= 0"):
        frame.set_damping_ratios([0.05, 0.0001], [1.0, 100.0])


def test_modes_count_equals_full_modes_for_small_models():
    frame = l_frame()[0]
    frame.set_rayleigh(0.5, 1e-5)
    model = frame.linear_model()
    assert model.n_dof <= LARGE_MODEL_DOF
    full, few = model.modes(), model.modes(5)
    np.testing.assert_allclose(few.natural_frequencies_hz, full.natural_frequencies_hz[:5],
                               rtol=1e-8)
    np.testing.assert_allclose(few.damping_ratios, full.damping_ratios[:5], rtol=1e-8)
    dots = np.abs(np.einsum("ij,ij->j", few.mode_shapes, model.M @ full.mode_shapes[:, :5]))
    np.testing.assert_allclose(dots, 1, rtol=1e-8)
    # non-proportional damping: the sparse state pencil equals the dense state matrix
    chain = Chain([1, 1, 1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8, 0.1, 3], [600, 400, 200, 200, 80, 900])
    lin = chain.linear_model()
    all_modes, two = lin.modes(), lin.modes(2)
    np.testing.assert_allclose(two.eigenvalues, all_modes.eigenvalues[:2], rtol=1e-10)
    np.testing.assert_allclose(two.damping_ratios, all_modes.damping_ratios[:2], rtol=1e-9)
    with pytest.raises(ResvibError, match="count = 0"):
        lin.modes(0)


def test_large_model_full_spectrum_uses_accurate_low_modes():
    frame, _ = cantilever(140, ALU)
    model = frame.linear_model()
    assert model.n_dof == 420 > LARGE_MODEL_DOF
    full, few = model.modes(), model.modes(4)
    assert full.natural_frequencies_hz.size == 420
    assert np.all(np.diff(full.natural_frequencies_hz) >= 0)
    np.testing.assert_allclose(full.natural_frequencies_hz[:4], few.natural_frequencies_hz,
                               rtol=1e-12)
    assert np.all(full.damping_ratios == 0)


def test_singular_stiffness_free_free_frame():
    frame = PlanarFrame()
    frame.add_member(frame.add_node(0, 0), (0.504, 0), ALU, 60)
    modes = frame.linear_model().modes(5)
    f = modes.natural_frequencies_hz
    assert np.all(f[:3] == 0) and np.all(np.isnan(modes.damping_ratios[:3]))
    wave = math.sqrt(ALU.bending_stiffness / ALU.mass_per_length)
    beta = np.array([4.730040745, 7.853204624])
    np.testing.assert_allclose(f[3:], beta**2 / 0.504**2 * wave / (2 * math.pi), rtol=1e-6)


def test_negative_stiffness_is_refused_when_the_model_is_built():
    # one rule for construction, simulate and modes: no model with an indefinite K exists
    with pytest.raises(ResvibError, match="negative eigenvalue -2 .*statically unstable"):
        LinearModel(np.eye(3), np.zeros((3, 3)), np.diag([1.0, -2.0, 3.0]))
    with pytest.raises(ResvibError, match="1 negative eigenvalue.*statically unstable"):
        LinearModel(scipy.sparse.eye(3), scipy.sparse.csr_matrix((3, 3)),
                    scipy.sparse.diags([1.0, -2.0, 3.0]))
    # a rigid-body mode (K singular, semi-definite) is a valid model
    LinearModel(np.eye(2), np.zeros((2, 2)), np.array([[1.0, -1.0], [-1.0, 1.0]]))


# ------------------------------------------------------------------- assembly
def test_assembly_is_sparse_symmetric_and_banded():
    frame, tip = l_frame(0.3, 20)
    parts = frame.assemble()
    assert parts.bandwidth <= 5
    assert abs(parts.K - parts.K.T).max() == 0 and abs(parts.M - parts.M.T).max() == 0
    model = frame.linear_model()
    assert 4 * (_bandwidth(model.K, model.M) + 1) <= model.n_dof  # banded Newmark path
    assert model.coordinate_names[0] == "n1_x"
    free, _ = l_frame(0.3, 20, clamped=False)
    free_model = free.linear_model()
    for dof in ("x", "y"):
        ones = np.zeros(free_model.n_dof)
        ones[[free.dof_index(n, dof) for n in range(len(free.nodes))]] = 1.0
        assert ones @ free_model.M @ ones == pytest.approx(free.total_mass(), rel=1e-12)
    rcm = frame.assemble(ordering="rcm")
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(rcm.K.toarray())),
                               np.sort(np.linalg.eigvalsh(parts.K.toarray())), rtol=1e-9,
                               atol=1e-6)


@pytest.mark.parametrize(("action", "message"), [
    (lambda f: f.add_element(0, 0, STEEL), "the nodes coincide"),
    (lambda f: f.add_element(0, 7, STEEL), "node"),
    (lambda f: f.fix(0, "z"), "dof = 'z'"),
    (lambda f: f.add_joint(0, 1, 10.0), "must coincide"),
    (lambda f: f.add_joint(0, 0, 10.0), "two different nodes"),
    (lambda f: f.add_mass(1, -1.0), "mass = -1.0: must not be negative"),
    (lambda f: f.add_member(0, (1.0, 0.0), STEEL, 0), "elements = 0"),
    (lambda f: f.set_rayleigh(-1, 0), "a = -1"),
])
def test_bad_frames_raise(action, message):
    frame = PlanarFrame()
    frame.add_node(0, 0)
    frame.add_node(1, 0)
    with pytest.raises(ResvibError, match=message):
        action(frame)


def test_bad_sections_and_inputs_raise():
    with pytest.raises(ResvibError, match="area = -1"):
        Section(1e9, 1000, -1, 1e-8)
    with pytest.raises(ResvibError, match="thickness = 0"):
        Section.rectangle(1e9, 1000, 0.1, 0)
    frame, nodes = cantilever(2)
    frame.add_force("F", nodes[0], "y")
    with pytest.raises(ResvibError, match="is fixed"):
        frame.assemble()
    with pytest.raises(ResvibError, match="no elements"):
        PlanarFrame().assemble()
