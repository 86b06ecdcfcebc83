"""Pose-updated moves of spatial frames: the floating-frame equations and their solution.

Closed forms and independent references: the matrices along the path are the posed
frame's matrices turned into the bodies' frames; kinematics and the moving constraint's
derivatives against finite differences; a shaft spinning about its axis (whirl shift), a
rotor's lumped inertia (inertial-frame gyroscopics), Southwell's rotating cantilever
(softening and stiffening); the equations against an independently built Lagrangian
(Jacobi's integral); with every term off, resvib's frozen Newmark to round-off; energy
conservation, second-order time-step convergence and small moves that agree with the
frozen pose.
"""

import math

import matplotlib
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg

from resvib.design import pose_updated_move
from resvib.errors import ResvibError
from resvib.io import frame_from_table, model_table
from resvib.metrics import window_rms
from resvib.model import LinearModel
from resvib.motion import TrapezoidalProfile
from resvib.solvers import simulate
from resvib.solvers.varying import newmark_varying, split_grid
from resvib.systems.frame3d import Frame3D, Section3D
from resvib.systems.frame3d_path import TERMS, FramePath

from .test_segments import universal_arm

matplotlib.use("Agg")

STOP = np.radians([60.0, 30.0, 50.0])
THESIS_TRAVEL = np.radians([60.0, 60.0, 80.0])


def coarse_robot(size=0.1):
    """The built-in thesis robot on a coarse mesh (f1 converged to ~1e-6 at 0.1 m)."""
    table = model_table("thesis-robot", "frame")
    return frame_from_table(table, "thesis-robot", element_size=size)


def arm(polar=1e-14, rayleigh=(0.0, 0.0)):
    """A small three-axis arm with skew joint 3 and distinct sections (the tests' own)."""
    s1 = Section3D("a", 70e9, 26e9, 2700, 4e-4, 2e-8, 5e-8, 4e-8, polar)
    s2 = Section3D("b", 70e9, 26e9, 2700, 3e-4, 1.5e-8, 3e-8, 3e-8, polar)
    frame = Frame3D("arm")
    for name, p in dict(G=(0, 0, 0), O=(0, 0, 0), A=(0, 0, 0.3), B=(0, 0, 0.3),
                        C=(0.4, 0.05, 0.35), D=(0.4, 0.05, 0.35), E=(0.7, 0.05, 0.2)).items():
        frame.add_node(name, p)
    frame.add_member("O", "A", s1, elements=3)
    frame.add_member("B", "C", s1, elements=4, orientation=(0, 1, 0))
    frame.add_member("D", "E", s2, elements=3, orientation=(0, 1, 0))
    frame.add_support("G")
    frame.add_joint("G", "O", (0, 0, 1), 3000.0)
    frame.add_joint("A", "B", (0, 1, 0), 2000.0)
    frame.add_joint("C", "D", (0, 1, 0.2), 800.0)
    for node, mass in (("A", 2.0), ("C", 1.0), ("E", 0.5)):
        frame.add_mass(node, mass)
    frame.add_output("sensor", "E", (0, 0, 1), turns_with="C")
    frame.set_rayleigh(*rayleigh)
    return frame


def spinning(member_to, elements, section, mass=None, axis=(0, 0, 1), output=(1, 0, 0)):
    """A member clamped to a hub that a welded joint turns about ``axis``."""
    frame = Frame3D("spinning")
    frame.add_node("G", (0, 0, 0))
    frame.add_node("O", (0, 0, 0))
    frame.add_node("T", member_to)
    frame.add_member("O", "T", section, elements=elements,
                     orientation=(0, 1, 0) if abs(member_to[1]) < 1e-12 else None)
    frame.add_support("G")
    frame.add_joint("G", "O", axis)
    if mass is not None:
        frame.add_mass("T", *mass)
    frame.add_output("tip", "T", output)
    return frame


def frequencies(mass, damping, stiffness):
    """Positive imaginary parts of the eigenvalues of M s^2 + C s + K, sorted (rad/s)."""
    m, c, k = (np.asarray(x.toarray() if hasattr(x, "toarray") else x) for x in
               (mass, damping, stiffness))
    n = m.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    lam = np.linalg.eigvals(a)
    return np.sort(lam.imag[lam.imag > 1e-6])


def rotations_of_coordinates(path, kin):
    """S: reduced body-frame coordinates -> global axes (each node's body rotation)."""
    mech = path.mechanism
    n = len(mech.source)
    s = np.zeros((n, n))
    by_triplet = {}
    for c, src in enumerate(mech.source):
        if src >= 0:
            by_triplet.setdefault(src // 3, []).append(c)
    for c, src in enumerate(mech.source):
        if src < 0:
            s[c, c] = 1.0
            continue
        r = kin.rotation[mech.body[src // 6]]
        for c2 in by_triplet[src // 3]:
            s[c2, c] = r[mech.source[c2] % 3, src % 3]
    return s


# ------------------------------------------------------------------ matrices and kinematics
def test_reference_pose_matrices_and_loads_are_the_frozen_model():
    frame = coarse_robot().posed(STOP)
    path = FramePath(frame, terms=())
    mass, damping, stiffness = path.matrices([0, 0, 0], [0, 0, 0], [0, 0, 0])
    parts = frame.assemble()
    for ours, theirs in ((mass, parts.M), (damping, parts.C), (stiffness, parts.K)):
        assert abs(ours - theirs).max() <= 1e-14 * abs(theirs).max()
    for j in range(3):
        load = path.load([0, 0, 0], [0, 0, 0], np.eye(3)[j])
        assert np.max(np.abs(load - parts.B2[:, j])) < 1e-13 * np.max(np.abs(parts.B2))


@pytest.mark.parametrize("chained", [False, True])
def test_matrices_along_the_path_are_the_posed_frames_in_the_bodies_frames(chained):
    frame = universal_arm() if chained else coarse_robot()
    path = FramePath(frame, terms=())
    angles = np.radians([25.0, -40.0, 70.0, 15.0][:path.n_joints])
    still = (0.0,) * path.n_joints
    mass, _, stiffness = path.matrices(angles, still, still)
    s = rotations_of_coordinates(path, path._kinematics(tuple(angles), still, still))
    posed = frame.posed(angles).assemble()
    m_body = s.T @ posed.M.toarray() @ s
    k_body = s.T @ posed.K.toarray() @ s
    assert np.max(np.abs(m_body - mass.toarray())) < 1e-13 * np.max(np.abs(m_body))
    assert np.max(np.abs(k_body - stiffness.toarray())) < 1e-13 * np.max(np.abs(k_body))
    positions = path._kinematics(tuple(angles), still, still).position
    assert np.allclose(positions, np.array(list(frame.posed(angles).nodes.values())),
                       atol=1e-12)


@pytest.mark.parametrize("chained", [False, True])
def test_kinematics_and_constraint_derivatives_match_finite_differences(chained):
    frame = universal_arm() if chained else arm()  # two joints at one point, and a weld
    path = FramePath(frame)
    theta = np.radians([20.0, -35.0, 50.0, 10.0][:path.n_joints])
    rate = np.array([1.3, -0.7, 2.1, 0.9][:path.n_joints])
    acc = np.array([4.0, 3.0, -5.0, 2.0][:path.n_joints])

    def at(t):  # a smooth path through (theta, rate, acc) at t = 0
        kin = path._kinematics(tuple(theta + rate * t + 0.5 * acc * t * t),
                               tuple(rate + acc * t), tuple(acc))
        return kin, path._transformation(kin)

    (kin, (t0, t1, t2t, t2v, _)), h = at(0.0), 1e-5
    (kp, tp), (km, tm) = at(h), at(-h)
    velocity = (kp.position - km.position) / (2 * h)
    acceleration = (kp.position - 2 * kin.position + km.position) / h**2
    assert np.allclose(acceleration, kin.acceleration[0] + kin.acceleration[1], atol=1e-4)
    omega = np.einsum("bij,bkj->bik", (kp.rotation - km.rotation) / (2 * h), kin.rotation)
    assert np.allclose(omega[:, [2, 0, 1], [1, 2, 0]], kin.omega, atol=1e-8)
    speed = np.linalg.norm(velocity, axis=1)
    assert np.max(speed) > 0.5  # m/s: the path moves the arm
    d1 = ((tp[0] - tm[0]) / (2 * h)).toarray()
    d2 = ((tp[0] - 2 * t0 + tm[0]) / h**2).toarray()
    assert np.max(np.abs(d1 - t1.toarray())) < 1e-7
    assert np.max(np.abs(d2 - (t2t + t2v).toarray())) < 1e-3
    assert np.max(np.abs(t1.toarray())) > 0.5  # joints 2 and 3 turn their moving nodes' rows


def test_gyroscopic_matrix_is_skew_and_the_rest_of_c_is_dm_dt():
    frame = arm()
    path = FramePath(frame)
    theta, rate, acc = np.radians([10.0, 20.0, -30.0]), np.array([1.5, -2.0, 3.0]), np.zeros(3)
    kin = path._kinematics(tuple(theta), tuple(rate), tuple(acc))
    t = path._transformation(kin)[0]
    gy, _ = path._rate_blocks(kin, True, False, False)
    g = (t.T @ path._matrix(gy) @ t).toarray()
    assert np.max(np.abs(g + g.T)) < 1e-14 * np.max(np.abs(g)) and np.max(np.abs(g)) > 0
    _, damping, _ = path.matrices(theta, rate, acc)
    h = 1e-6
    dm = (path.matrices(theta + h * rate, rate, acc)[0]
          - path.matrices(theta - h * rate, rate, acc)[0]).toarray() / (2 * h)
    c = damping.toarray()
    assert np.max(np.abs(0.5 * (c + c.T) - dm)) < 1e-7 * np.max(np.abs(c))


# ------------------------------------------------------------------ rotating references
def test_shaft_spinning_about_its_axis_whirls_at_the_frequencies_shifted_by_the_spin():
    section = Section3D("round", 210e9, 80e9, 7850, 1e-3, 2e-7, 2e-7, 4e-7)
    tip = np.array([0.2, 0.3, 0.9])
    frame = spinning(tuple(tip), 8, section, axis=tuple(tip / np.linalg.norm(tip)))
    path = FramePath(frame)
    m, _, k = path.matrices([0], [0], [0])
    still = np.sqrt(scipy.linalg.eigh(k.toarray(), m.toarray(), eigvals_only=True))
    spin = 40.0
    turning = frequencies(*path.matrices([0.7], [spin], [0.0]))
    expected = np.sort([still[0] - spin, still[0] + spin, still[2] - spin, still[2] + spin])
    assert np.allclose(turning[:4], expected, rtol=1e-9)


def test_rotor_inertia_whirls_as_in_the_inertial_frame():
    shaft = Section3D("shaft", 210e9, 80e9, 1e-3, 1e-4, 8e-10, 8e-10, 1.6e-9)
    it, ip, spin = 0.01, 0.018, 30.0
    frame = spinning((0, 0, 0.3), 4, shaft, mass=(2.0, (it, it, ip)))
    turning = frequencies(*FramePath(frame).matrices([0.4], [spin], [0.0]))[:5]
    parts = frame.assemble()  # the inertial frame: the spin adds Ip spin on the disc tilt
    tilt = [parts.coordinate_names.index(f"nT_{d}") for d in ("rx", "ry")]
    gyro = np.zeros(parts.M.shape)
    gyro[tilt[0], tilt[1]], gyro[tilt[1], tilt[0]] = ip * spin, -ip * spin
    inertial = frequencies(parts.M, gyro, parts.K)[:5]
    candidates = np.concatenate([inertial, inertial - spin, inertial + spin])
    for value in turning:  # forward whirls drop by the spin, backward ones rise
        assert np.min(np.abs(candidates - value)) < 1e-8 * value
    assert abs(turning[0] - (inertial[1] - spin)) < 1e-8 * turning[0]


@pytest.mark.parametrize("stiffening", [False, True])
def test_rotating_cantilever_softens_and_stiffens_as_southwell(stiffening):
    e, rho, area, inertia = 70e9, 2700.0, 1e-4, 1e-9
    frame = spinning((1.0, 0, 0), 20, Section3D("s", e, 26e9, rho, area, inertia, inertia,
                                                2 * inertia), output=(0, 0, 1))
    scale = math.sqrt(e * inertia / (rho * area))  # 1/s for a 1 m beam
    path = FramePath(frame, TERMS, stiffening=stiffening)
    for spin, flap_published in ((1.0, 3.6816), (2.0, 4.1373)):  # Wright et al. 1982
        w = frequencies(*path.matrices([0.3], [spin * scale], [0.0]))[:2] / scale
        flap = flap_published if stiffening else 3.516015
        lag = math.sqrt(flap**2 - spin**2)  # in-plane: the centrifugal softening -spin^2
        assert abs(w[0] - lag) < 2e-4 * lag
        assert abs(w[1] - flap) < (2e-4 if stiffening else 1e-5) * flap


def test_centrifugal_load_stretches_a_spinning_bar():
    e, rho = 70e9, 2700.0
    frame = spinning((1.0, 0, 0), 12, Section3D("s", e, 26e9, rho, 1e-4, 1e-9, 1e-9, 2e-9))
    path = FramePath(frame)
    spin = 100.0
    _, _, k = path.matrices([0.0], [spin], [0.0])
    q = scipy.linalg.solve(k.toarray(), path.load([0.0], [spin], [0.0]))
    tip = path.mechanism.coordinate_names.index("nT_ux")
    softening = 1 + 2 * rho * spin**2 / (5 * e)  # u(L) = tan(kL)/k - L, k^2 = rho w^2/E
    assert abs(q[tip] / (rho * spin**2 / (3 * e) * softening) - 1) < 1e-5


# ------------------------------------------------------------------ Lagrange and Newmark
def test_equations_are_the_euler_lagrange_equations_of_an_independent_lagrangian():
    """Jacobi's integral: dh/dt = -dL/dt along the solution, L built by quadrature."""
    frame = arm()
    path = FramePath(frame)
    mech = path.mechanism
    travel, start = np.radians([17.0, 13.0, -20.0]), np.radians([-10.0, 20.0, 30.0])
    profiles = [TrapezoidalProfile(d, 0.06, 0.03, 0.05) for d in travel]
    system = path.along(profiles, start)
    dt, breaks = 2e-4, [0.0, 0.06, 0.09, 0.14]
    response = newmark_varying(system, np.arange(0, 0.142, dt), breaks=breaks)
    x_gauss, w_gauss = np.polynomial.legendre.leggauss(4)
    x_gauss, w_gauss = 0.5 * (x_gauss + 1), 0.5 * w_gauss

    def shape(xi, length):  # the centreline field, written out again
        h = [1 - 3 * xi**2 + 2 * xi**3, length * (xi - 2 * xi**2 + xi**3),
             3 * xi**2 - 2 * xi**3, length * (xi**3 - xi**2)]
        s = np.zeros((3, 12))
        s[0, 0], s[0, 6] = 1 - xi, xi
        s[1, [1, 5, 7, 11]] = h
        s[2, [2, 4, 8, 10]] = h[0], -h[1], h[2], -h[3]
        return s

    fields = np.array([[lam.T @ shape(xi, length) @ np.kron(np.eye(4), lam) for xi in x_gauss]
                       for lam, length in zip(mech.element_axes, mech.element_length,
                                              strict=True)])  # (E, G, 3, 12), body axes
    weights = (mech.element_sections["density"] * mech.element_sections["area"]
               * mech.element_length)[:, None] * w_gauss
    ends = mech.element_nodes

    def geometry(t):
        kin = path._kinematics(*map(tuple, system.state(t, 1)))
        return kin, path._transformation(kin)[0]

    def lagrangian(t, q, qd, delta=1e-6):
        """KE of the field by Gauss quadrature, velocities by differences of the pose."""
        kin, t0 = geometry(t)
        (kp, tp), (km, tm) = geometry(t + delta), geometry(t - delta)
        u = (t0 @ q).reshape(-1, 6)
        ud = (t0 @ qd + (tp - tm) @ q / (2 * delta)).reshape(-1, 6)
        spin = np.einsum("bji,bjk->bik", kin.rotation, (kp.rotation - km.rotation) / (2 * delta))
        omega = spin[:, [2, 0, 1], [1, 2, 0]]
        body = mech.body
        rigid = np.einsum("nji,nj->ni", kin.rotation[body],
                          (kp.position - km.position) / (2 * delta))
        ue = np.concatenate([u[ends[:, 0]], u[ends[:, 1]]], axis=1)
        ude = np.concatenate([ud[ends[:, 0]], ud[ends[:, 1]]], axis=1)
        v = (np.einsum("g,ei->egi", 1 - x_gauss, rigid[ends[:, 0]])
             + np.einsum("g,ei->egi", x_gauss, rigid[ends[:, 1]])
             + np.cross(omega[body[ends[:, 0]]][:, None], np.einsum("egij,ej->egi", fields, ue))
             + np.einsum("egij,ej->egi", fields, ude))
        energy = 0.5 * np.sum(weights * np.einsum("egi,egi->eg", v, v))
        for i in np.flatnonzero(mech.lumped_mass):
            v = rigid[i] + np.cross(omega[body[i]], u[i, :3]) + ud[i, :3]
            energy += 0.5 * mech.lumped_mass[i] * (v @ v)
        stiffness = t0.T @ mech.stiffness_full @ t0
        springs = sum(mech.joint_stiffness[j] * q[c] ** 2 for j, c in mech.phi.items())
        return energy - 0.5 * (q @ (stiffness @ q)) - 0.5 * springs

    zero = np.zeros(path.n_dof)

    def reduced(t, q, qd):  # L without its rigid part (a function of t only)
        return lagrangian(t, q, qd) - lagrangian(t, zero, zero)

    def jacobi(k):  # h = q' dL/dq' - L = L2 - L0
        t, q, qd = response.time[k], response.q[k], response.qd[k]
        plus, minus, still = reduced(t, q, qd), reduced(t, q, -qd), reduced(t, q, zero)
        return 0.5 * (plus + minus) - 2 * still

    residuals, scale = [], 0.0
    for k in range(20, 700, 34):
        t = response.time[k]
        if min(abs(t - b) for b in breaks) < 3 * dt:
            continue
        h_dot = (jacobi(k + 1) - jacobi(k - 1)) / (response.time[k + 1] - response.time[k - 1])
        d = 1e-5
        l_dot = (reduced(t + d, response.q[k], response.qd[k])
                 - reduced(t - d, response.q[k], response.qd[k])) / (2 * d)
        residuals.append(h_dot + l_dot)
        scale = max(scale, abs(l_dot))
    assert scale > 0.5  # W: the elastic-rigid exchange is tested, not noise
    # 7e-5 here (O(dt^2)); without the euler terms 2e-2, without the centrifugal 3e-3
    assert np.max(np.abs(residuals)) < 2e-4 * scale


def test_every_term_off_at_the_stop_pose_is_the_frozen_newmark():
    frame = coarse_robot().posed(STOP)
    travel = np.radians([6.0, 6.0, 8.0])
    profiles = [TrapezoidalProfile(d, 0.2, 0.05, 0.1) for d in travel]
    path = FramePath(frame, terms=())
    system = path.along(profiles, -travel, frozen=True)
    times = np.arange(0, 0.6 + 1e-9, 0.0025)
    ours = newmark_varying(system, times)  # grid sampling, as stepping.newmark
    sparse = frame.linear_model()  # stepping.newmark takes dense matrices
    model = LinearModel(sparse.M.toarray(), sparse.C.toarray(), sparse.K.toarray(),
                        B2=sparse.B2, input_names=sparse.input_names,
                        output_matrix=sparse.output_matrix, output_names=sparse.output_names)
    theirs = simulate(model, dict(zip(model.input_names, profiles, strict=True)), 0.6, 0.0025,
                      method="newmark")
    # round-off: SuperLU here, banded Cholesky there, cond(a0 M + K) ~ 1e8
    assert np.max(np.abs(ours.q - theirs.q)) < 1e-7 * np.max(np.abs(theirs.q))
    assert ours.factorizations == 1
    row = model.output_matrix[model.output_index("sensor")]
    gains = row @ frame.assemble().rigid_rotations  # the frozen a_R adds (r_j . c) theta_j"
    expected = theirs.qdd @ row + sum(g * p.acceleration(theirs.time)
                                      for g, p in zip(gains, profiles, strict=True))
    a = np.array([path.sensor(*system.state(t, 1), q, qd, qdd)[1] for t, q, qd, qdd in
                  zip(ours.time, ours.q, ours.qd, ours.qdd, strict=True)])
    assert np.max(np.abs(a - expected)) < 1e-7 * np.max(np.abs(expected))


def test_undamped_free_response_at_a_pose_conserves_energy():
    frame = coarse_robot()
    frame.set_rayleigh(0.0, 0.0)
    path = FramePath(frame)
    profiles = [TrapezoidalProfile(0.0, 0.1, 0.0, 0.1) for _ in range(3)]  # no motion
    system = path.along(profiles, STOP)
    mass, _, stiffness = path.matrices(STOP, [0, 0, 0], [0, 0, 0])
    q0 = scipy.sparse.linalg.spsolve(stiffness.tocsc(), path.load(STOP, [0, 0, 0], [3, -2, 5]))
    response = newmark_varying(system, np.arange(0, 0.5, 0.0025),
                               np.concatenate([q0, np.zeros(path.n_dof)]))
    energy = 0.5 * (np.einsum("ki,ki->k", response.qd, response.qd @ mass.T)
                    + np.einsum("ki,ki->k", response.q, response.q @ stiffness.T))
    assert np.ptp(energy) < 1e-8 * energy[0]  # round-off of a 147-DOF run, cond(K) ~ 1e9
    assert np.ptp(response.q[:, 0]) > 0  # it vibrates


def test_time_step_convergence_is_second_order_through_the_breaks():
    frame = coarse_robot()
    path = FramePath(frame)
    travel = np.radians([20.0, 20.0, 25.0])
    profiles = [TrapezoidalProfile(d, 0.1333, 0.0, 0.0667) for d in travel]  # off-grid breaks
    breaks = [0.0, 0.1333, 0.2]
    system = path.along(profiles, STOP - travel)
    runs = {}
    for dt in (0.004, 0.002, 0.001):
        response = newmark_varying(system, np.arange(0, 0.28 + 1e-9, dt), breaks=breaks)
        keep = response.on_grid & (np.abs(response.time / 0.004 - np.round(response.time / 0.004))
                                   < 1e-6)
        runs[dt] = response.q[keep][:, 0::7]
    d1 = np.max(np.abs(runs[0.004] - runs[0.002]))
    d2 = np.max(np.abs(runs[0.002] - runs[0.001]))
    assert 1.8 < math.log2(d1 / d2) < 2.3, (d1, d2)  # errors quarter with every halving
    grid = newmark_varying(system, np.arange(0, 0.28 + 1e-9, 0.002))  # no split: 1st order
    assert np.max(np.abs(grid.q[::2][:, 0::7] - runs[0.001])) > 2 * d2


def test_split_grid_moves_or_inserts_breaks():
    times, on_grid, at_break = split_grid(np.arange(0, 1.01, 0.1), [0.3 + 1e-12, 0.45, 2.0])
    assert times.size == 12 and at_break.sum() == 2 and (~on_grid).sum() == 1
    assert times[3] == 0.3 + 1e-12 and times[5] == 0.45


# ------------------------------------------------------------------ moves
def test_small_moves_agree_with_the_frozen_pose_and_the_gap_shrinks_with_the_move():
    frame = coarse_robot()
    gaps = []
    # t_dec = t1h: no cancellation (at 2t1h the first mode cancels to ~2 %, which inflates
    # any relative difference fifty-fold)
    for degrees in (0.5, 2.0):
        start = STOP - THESIS_TRAVEL * degrees / 60.0
        result = pose_updated_move(frame, start, STOP, "[*,0,t1h,0.5]", t_res=0.3, dt=0.005)
        gaps.append(abs(result.relative_difference))
    assert gaps[0] < 2e-3  # 0.2 % per degree of travel
    assert gaps[0] < 0.4 * gaps[1]  # first order in the move: 4x the move, ~4x the gap
    assert result.frozen_exact[1] > 0  # the closed form beside (Newmark at 5 ms: 18 % off)


def test_pose_updated_move_reports_both_solutions():
    frame = coarse_robot()
    start = STOP - THESIS_TRAVEL / 6
    result = pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.4]", t_res=0.2, dt=0.005,
                               update_every=2, solution="full")
    out = result.to_dict()
    assert out["terms"] == list(TERMS) and out["update_every"] == 2
    assert out["travels_deg"] == pytest.approx([10.0, 10.0, 40 / 3])
    assert out["relative_difference"] == pytest.approx(result.difference
                                                       / result.frozen.rms_acceleration)
    every = pose_updated_move(frame, start, STOP, "[*,0,2t1h,0.4]", t_res=0.2, dt=0.005,
                              solution="full")
    # the rate operators every 2nd step, interpolated: second order in the interval
    assert abs(result.rms_acceleration / every.rms_acceleration - 1) < 1e-3
    assert "updated - frozen" in str(result) and "pose-updated" in str(result)
    assert result.plot() is not None
    rms = window_rms(result.updated.time, result.updated.acceleration, 0.4, 0.2)
    assert rms == result.rms_acceleration
    # the run ends at the first grid time at or after t_m + t_res (signals.run_end)
    assert result.updated.time[-1] == pytest.approx(0.6, abs=1e-12)
    assert np.count_nonzero(result.updated.response.on_grid) == 121


def test_a_move_assembles_once_and_its_results_are_tables_and_responses(monkeypatch):
    from resvib.systems.frame3d_assembly import Frame3DAssembly

    pandas = pytest.importorskip("pandas")
    calls = []
    structure = Frame3DAssembly._structure
    monkeypatch.setattr(Frame3DAssembly, "_structure",
                        lambda self, *args: calls.append(1) or structure(self, *args))
    frame = coarse_robot()
    result = pose_updated_move(frame, STOP - THESIS_TRAVEL / 60, STOP, "[*,0,2t1h,0.3]",
                               t_res=0.05, dt=0.005)
    assert len(calls) == 1  # the stop pose's model and both paths share one assembly
    frame.motion_setup(pose=STOP)  # the frozen move's setup: the model and its r_j at once
    assert len(calls) == 2
    header, rows = result.history()
    pandas.testing.assert_frame_equal(result.to_pandas(), pandas.DataFrame(rows, columns=header))
    sensor = result.updated.to_pandas()
    assert list(sensor.columns) == ["t_s", "displacement_m", "acceleration_m_s2"]
    np.testing.assert_array_equal(sensor["acceleration_m_s2"], result.updated.acceleration)
    np.testing.assert_array_equal(sensor["t_s"], result.updated.time)
    data = result.to_control()
    assert list(data.output_labels) == header[1:]
    np.testing.assert_array_equal(data.outputs[2], result.frozen.displacement)
    assert list(result.frozen.to_control().output_labels) == ["displacement_m",
                                                               "acceleration_m_s2"]


def test_bad_terms_and_poses_are_refused():
    frame = coarse_robot()
    with pytest.raises(ResvibError, match="terms = .*unknown coriolis"):
        FramePath(frame, terms=("coriolis",))
    with pytest.raises(ResvibError, match="angles = .*expected 3 joint angles"):
        pose_updated_move(frame, [0, 0], STOP, "[*,0,2t1h,0.5]")
    with pytest.raises(ResvibError, match="rates = "):
        FramePath(frame).matrices(STOP, [0, 0], [0, 0, 0])


def test_a_sensors_rows_are_the_transposed_product_bit_for_bit():
    """row_combination (a few rows of a sparse map, weighted) gives the very floating-point
    sums of ``matrix.T @ spread`` with the weights at those rows and zeros elsewhere."""
    import scipy.sparse

    from resvib.systems.frame3d_members import row_combination

    rng = np.random.default_rng(7)
    for trial in range(50):
        m, n = int(rng.integers(3, 60)), int(rng.integers(3, 80))
        matrix = scipy.sparse.random(m, n, density=0.3, random_state=trial, format="csr")
        matrix.data = rng.standard_normal(matrix.data.size) * 10.0 ** rng.integers(
            -8, 8, matrix.data.size)
        rows = np.sort(rng.choice(m, size=3, replace=False))
        weights = rng.standard_normal(3)
        spread = np.zeros(m)
        spread[rows] = weights
        expected = matrix.T @ spread
        np.testing.assert_array_equal(row_combination(matrix, rows, weights), expected)
    # a row with a duplicate entry (not canonical): both entries count
    duplicated = scipy.sparse.csr_matrix((np.array([1.0, 2.0, 4.0]), np.array([1, 1, 0]),
                                          np.array([0, 2, 3])), shape=(2, 3))
    np.testing.assert_array_equal(row_combination(duplicated, np.array([0, 1]),
                                                  np.array([1.0, 10.0])), [40.0, 3.0, 0.0])
