"""Beam elements (derive/ -> generated/) and the [beam] builder (thesis section 2.5)."""

import json

import numpy as np
import pytest
import sympy as sp
from resvib.generated import beam as generated

from derive import beam as dbeam
from resvib import Beam, ResvibError
from resvib.cli import main
from resvib.io import load_system, parse_system
from resvib.signals import PiecewisePolynomial
from resvib.solvers import simulate
from resvib.solvers.stepping import _bandwidth

THESIS = dict(youngs_modulus=68e9, density=2800, length=0.504, width=0.0254,
              thickness=0.0008)
TOML = """[beam]
youngs_modulus = 68e9
density = 2800
length = 0.504
width = 0.0254
thickness = 0.0008
elements = 3
support = "clamped"
"""
ANALYTIC = np.array([2.50717481, 15.71219633, 43.99460469])  # eq. 2.48, exact roots


def thesis_beam(elements=3, **kw):
    return Beam(**THESIS, elements=elements, **kw)


# ------------------------------------------------------------------ element matrices
def planar_closed_form(E, A, I, rho, L):
    """Textbook planar frame element typed out numerically (independent of derive/)."""
    a, b = E * A / L, E * I / L**3
    K = np.array([
        [a, 0, 0, -a, 0, 0],
        [0, 12 * b, 6 * b * L, 0, -12 * b, 6 * b * L],
        [0, 6 * b * L, 4 * b * L**2, 0, -6 * b * L, 2 * b * L**2],
        [-a, 0, 0, a, 0, 0],
        [0, -12 * b, -6 * b * L, 0, 12 * b, -6 * b * L],
        [0, 6 * b * L, 2 * b * L**2, 0, -6 * b * L, 4 * b * L**2],
    ])
    M = rho * A * L / 420 * np.array([
        [140, 0, 0, 70, 0, 0],
        [0, 156, 22 * L, 0, 54, -13 * L],
        [0, 22 * L, 4 * L**2, 0, 13 * L, -3 * L**2],
        [70, 0, 0, 140, 0, 0],
        [0, 54, 13 * L, 0, 156, -22 * L],
        [0, -13 * L, -3 * L**2, 0, -22 * L, 4 * L**2],
    ])
    return K, M


def test_generated_planar_element_equals_textbook():
    rng = np.random.default_rng(1)
    for _ in range(5):
        E, A, I, rho, L = rng.uniform(0.1, 3, 5)
        K, M = (np.array(x, float) for x in generated.planar_matrices(E, A, I, rho, L))
        K_ref, M_ref = planar_closed_form(E, A, I, rho, L)
        np.testing.assert_allclose(K, K_ref, rtol=1e-14, atol=1e-14 * np.abs(K_ref).max())
        np.testing.assert_allclose(M, M_ref, rtol=1e-14, atol=1e-14 * np.abs(M_ref).max())
        qx, qy = rng.normal(size=2)
        f = np.array(generated.planar_loads(qx, qy, L))
        np.testing.assert_allclose(
            f, [qx * L / 2, qy * L / 2, qy * L**2 / 12, qx * L / 2, qy * L / 2, -qy * L**2 / 12])


def test_generated_3d_element_bending_planes_and_torsion():
    rng = np.random.default_rng(2)
    E, G, A, Iy, Iz, J, rho, Ip, L = rng.uniform(0.2, 3, 9)
    K, M = (np.array(x, float) for x in generated.frame3d_matrices(E, G, A, Iy, Iz, J, rho, Ip, L))
    assert np.allclose(K, K.T) and np.allclose(M, M.T)
    # the x-y plane (u, v, tz) is the planar element with I = Iz
    planar = [0, 1, 5, 6, 7, 11]
    K2, M2 = planar_closed_form(E, A, Iz, rho, L)
    np.testing.assert_allclose(K[np.ix_(planar, planar)], K2, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(M[np.ix_(planar, planar)], M2, rtol=1e-14, atol=1e-14)
    # x-z plane: ty = -dw/dx, so the planar element with the rotation's sign flipped
    flip = np.diag([1, 1, -1, 1, 1, -1])
    xz = [0, 2, 4, 6, 8, 10]
    K3, M3 = planar_closed_form(E, A, Iy, rho, L)
    np.testing.assert_allclose(K[np.ix_(xz, xz)], flip @ K3 @ flip, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(M[np.ix_(xz, xz)], flip @ M3 @ flip, rtol=1e-14, atol=1e-14)
    torsion = [3, 9]
    t = np.ix_(torsion, torsion)
    np.testing.assert_allclose(K[t], G * J / L * np.array([[1, -1], [-1, 1]]))
    np.testing.assert_allclose(M[t], rho * Ip * L / 6 * np.array([[2, 1], [1, 2]]))
    # rigid motions: translations and the three small rotations are strain free
    x2 = L
    rigid = np.zeros((12, 6))
    for d in range(3):
        rigid[[d, 6 + d], d] = 1
    rigid[[3, 9], 3] = 1  # twist
    rigid[[4, 10], 4], rigid[8, 4] = 1, -x2  # rotation about y: w = -x
    rigid[[5, 11], 5], rigid[7, 5] = 1, x2  # rotation about z: v = x
    np.testing.assert_allclose(K @ rigid, 0, atol=1e-12 * np.abs(K).max())
    qx, qy, qz = rng.normal(size=3)
    f = np.array(generated.frame3d_loads(qx, qy, qz, L))
    assert f[[0, 6]].tolist() == pytest.approx([qx * L / 2] * 2)
    assert f[[5, 11]].tolist() == pytest.approx([qy * L**2 / 12, -qy * L**2 / 12])
    assert f[[4, 10]].tolist() == pytest.approx([-qz * L**2 / 12, qz * L**2 / 12])


def test_symbolic_derivation_equals_textbook_and_eq_2_47_mass():
    planar = dbeam.derive_planar()
    ref = dbeam.textbook_planar()
    assert (planar.K - ref.K).applyfunc(sp.expand) == sp.zeros(6, 6)
    assert (planar.M - ref.M).applyfunc(sp.expand) == sp.zeros(6, 6)
    s = dbeam.planar_symbols()
    assert planar.M[1, 1] == sp.Rational(156, 420) * s["rho"] * s["A"] * s["L"]
    dbeam.verify(dbeam.derive_frame3d(), dbeam.textbook_frame3d(), "3-D", dbeam.FRAME3D_DOFS)


def test_derive_stops_when_an_entry_differs():
    ref = dbeam.textbook_planar()
    s = dbeam.planar_symbols()
    wrong = ref.K.copy()
    wrong[4, 5] = -6 * s["E"] * s["I"] / s["L"] ** 3  # the garbled printed eq. 2.47 entry
    wrong[5, 4] = wrong[4, 5]
    bad = dbeam.ElementMatrices(wrong, ref.M, ref.f)
    with pytest.raises(dbeam.BeamDerivationError, match=r"stiffness K\[v2, th2\]"):
        dbeam.verify(bad, ref, "planar", dbeam.PLANAR_DOFS)
    loads = dbeam.ElementMatrices(ref.K, ref.M, ref.f.subs(s["qy"], -s["qy"]))
    with pytest.raises(dbeam.BeamDerivationError, match="load vector"):
        dbeam.verify(loads, ref, "planar", dbeam.PLANAR_DOFS)


# --------------------------------------------------------------------- frequencies
def test_cantilever_converges_to_eq_2_48_at_order_four():
    counts = np.array([3, 6, 12, 24])
    errors = np.array([thesis_beam(n).bending_frequencies(3) / ANALYTIC - 1 for n in counts])
    assert np.all(errors > 0)  # consistent mass: from above
    assert np.all(np.diff(errors, axis=0) < 0)
    order = np.polyfit(np.log(counts), np.log(errors[:, 0]), 1)[0]
    assert -4.2 < order < -3.8
    f84 = thesis_beam(84).linear_model().modes(3).natural_frequencies_hz
    np.testing.assert_allclose(f84, ANALYTIC, rtol=1e-7)
    np.testing.assert_allclose(thesis_beam(84).analytic_frequencies(3), ANALYTIC, rtol=1e-8)


def test_thesis_cantilever_builtin_and_504_elements():
    beam = load_system("thesis-cantilever")
    assert isinstance(beam, Beam) and beam.name == "thesis cantilever" and beam.elements == 3
    model = beam.linear_model()
    assert model.n_dof == 9 and model.input_names == ("F_tip",)
    np.testing.assert_allclose(model.modes().natural_frequencies_hz[:3], ANALYTIC, rtol=0.013)
    big = thesis_beam(504).linear_model()
    assert big.n_dof == 1512
    np.testing.assert_allclose(big.modes(3).natural_frequencies_hz, ANALYTIC, rtol=1e-6)


def test_axial_modes_are_separate_and_high():
    beam = thesis_beam(30)
    full = beam.linear_model().modes(8).natural_frequencies_hz
    bending = beam.bending_frequencies(8)
    first_axial = np.sqrt(68e9 / 2800) / (4 * 0.504)
    assert first_axial > bending[6]  # axial modes lie far above the low bending modes
    np.testing.assert_allclose(full[:6], bending[:6], rtol=1e-10)


@pytest.mark.parametrize(("support", "end", "rigid"), [
    ("pinned", "pinned", 0), ("clamped", "clamped", 0), ("clamped", "pinned", 0),
    ("free", "free", 2), ("pinned", "free", 1),
])
def test_other_supports_match_closed_forms(support, end, rigid):
    beam = thesis_beam(40, support=support, end_support=end)
    f = beam.linear_model(axial=False).modes(rigid + 3).natural_frequencies_hz
    assert np.all(f[:rigid] == 0)
    np.testing.assert_allclose(f[rigid:], beam.analytic_frequencies(3), rtol=1e-5)


# ---------------------------------------------------------------------- statics
def test_static_tip_load_gives_PL3_over_3EI():
    beam = thesis_beam(3)
    model = beam.linear_model()
    P = 0.7
    q = np.linalg.solve(model.K, model.B0[:, 0] * P)
    EI = beam.youngs_modulus * beam.second_moment
    tip = model.output_matrix[model.output_index("tip_y")] @ q
    assert tip == pytest.approx(P * beam.length**3 / (3 * EI), rel=1e-12)
    rot = model.output_matrix[model.output_index("tip_rz")] @ q
    assert rot == pytest.approx(P * beam.length**2 / (2 * EI), rel=1e-12)
    # a force at Lc: deflection under the load P a^3/(3EI), at the tip + slope * (L - a)
    lc = 0.168
    m2 = beam.linear_model(force_at=lc)
    assert m2.input_names == ("F_tip", "F_c") and m2.output_names[-1] == "tip_y"
    q = np.linalg.solve(m2.K, m2.B0[:, m2.input_index("F_c")] * P)
    y_c = m2.output_matrix[m2.output_index("y_F_c")] @ q
    assert y_c == pytest.approx(P * lc**3 / (3 * EI), rel=1e-12)
    tip = m2.output_matrix[m2.output_index("tip_y")] @ q
    assert tip == pytest.approx(P * lc**3 / (3 * EI) + P * lc**2 / (2 * EI) * (0.504 - lc),
                                rel=1e-12)


def test_force_at_places_a_node():
    beam = thesis_beam(3)
    xs = beam.node_positions(force_at=0.2)
    assert 0.2 in xs and len(xs) == 5
    assert beam.node_at(0.2, force_at=0.2) == 2
    model = beam.linear_model(force_at={"u": 0.1, "w": 0.2})
    assert model.input_names == ("F_tip", "u", "w")
    assert beam.nearest_node_position(0.2) == pytest.approx(0.168)
    assert model.coordinate_names[:3] == ("n1_x", "n1_y", "n1_rz")


def test_tip_mass_and_springs():
    mass = 0.05
    beam = thesis_beam(24, masses=[{"position": 0.504, "mass": mass}])
    # exact: 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0, mu = m / (rho A L)
    import scipy.optimize

    mu = mass / (2800 * beam.area * beam.length)

    def g(b):
        c, s, ch, sh = np.cos(b), np.sin(b), np.cosh(b), np.sinh(b)
        return 1 + c * ch + mu * b * (c * sh - s * ch)

    b1 = scipy.optimize.brentq(g, 0.1, 1.875)
    wave = np.sqrt(68e9 * beam.second_moment / (2800 * beam.area))
    f1 = b1**2 / beam.length**2 * wave / 2 / np.pi
    assert beam.bending_frequencies(1)[0] == pytest.approx(f1, rel=1e-7)
    # a very stiff spring at the tip makes it a propped cantilever
    propped = thesis_beam(24, springs=[{"position": 0.504, "stiffness": 1e9}])
    ref = thesis_beam(24, end_support="pinned").bending_frequencies(2)
    np.testing.assert_allclose(propped.bending_frequencies(2), ref, rtol=1e-6)
    rot = thesis_beam(24, support="pinned",
                      springs=[{"position": 0, "stiffness": 1e9, "kind": "rotational"}])
    np.testing.assert_allclose(rot.bending_frequencies(2), thesis_beam(24).bending_frequencies(2),
                               rtol=1e-5)


# ---------------------------------------------------------------------- dynamics
def test_newmark_on_the_beam_agrees_with_exact():
    model = thesis_beam(6).linear_model(axial=False)
    assert _bandwidth(model.M, model.K) <= 3
    # a C1 force bump (piecewise cubic), 0.1 N peak, over 0.1 s
    T = 0.1
    bump = PiecewisePolynomial([0, T / 2, T, 2 * T],
                               [[0, 0, 3 * 0.4 / T**2, -2 * 0.8 / T**3],
                                [0.1, 0, -3 * 0.4 / T**2, 2 * 0.8 / T**3],
                                [0, 0, 0, 0]])
    exact = simulate(model, {"F_tip": bump}, 1.0, 2e-4, method="exact").output("tip_y")
    newmark = simulate(model, {"F_tip": bump}, 1.0, 2e-4, method="newmark").output("tip_y")
    peak = np.abs(exact).max()
    assert peak > 1e-3
    assert np.abs(newmark - exact).max() < 2e-4 * peak
    coarse = simulate(model, {"F_tip": bump}, 1.0, 2e-3, method="newmark").output("tip_y")
    assert np.abs(coarse[::10] - exact[::100]).max() > 10 * np.abs(newmark - exact).max()


def test_rayleigh_damping_ratios_on_the_beam():
    from resvib import rayleigh_coefficients

    f = ANALYTIC
    a, b = rayleigh_coefficients([0.01, 0.02], [f[0], f[2]])
    beam = thesis_beam(30, rayleigh=(a, b))
    modes = beam.linear_model().modes(3)
    np.testing.assert_allclose(modes.damping_ratios[[0, 2]], [0.01, 0.02], rtol=1e-4)
    omega = 2 * np.pi * modes.natural_frequencies_hz
    np.testing.assert_allclose(modes.damping_ratios, a / (2 * omega) + b * omega / 2, rtol=1e-9)
    small = thesis_beam(3, rayleigh=(a, b)).linear_model()
    # the classical closed form equals the state-matrix eigenvalues: the underdamped
    # modes' upper eigenvalues, and the slower real root of each overdamped mode
    lam = np.linalg.eigvals(small.state_matrix())
    got = small.modes()
    under = got.damping_ratios < 1
    assert under.sum() == 6
    np.testing.assert_allclose(np.sort_complex(got.eigenvalues[under]),
                               np.sort_complex(lam[lam.imag > 0]), rtol=1e-8)
    real = np.sort(lam[lam.imag == 0].real)
    for value in got.eigenvalues[~under]:
        assert np.min(np.abs(real - value.real)) < 1e-8 * abs(value)


# -------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize(("change", "message"), [
    (dict(thickness=-0.0008), "thickness = -0.0008: must be positive"),
    (dict(elements=0), "elements = 0: must be at least 1"),
    (dict(elements=2.5), "elements = 2.5: must be a whole number"),
    (dict(support="fixed"), "support = 'fixed': must be one of clamped, pinned, free"),
    (dict(masses=[{"position": 0.6, "mass": 1}]), r"masses\[0\].position = 0.6: must lie on"),
    (dict(masses=[{"position": 0.1, "mass": -1}]), r"masses\[0\].mass = -1: must not be"),
    (dict(springs=[{"position": 0.1, "stiffness": 1, "kind": "twist"}]), "kind = 'twist'"),
    (dict(masses=[{"position": 0.1, "weight": 1}]), "unknown key 'weight'"),
])
def test_bad_beams_raise(change, message):
    with pytest.raises(ResvibError, match=message):
        Beam(**{**THESIS, "elements": 3, **change})


def test_bad_force_positions():
    beam = thesis_beam(3)
    with pytest.raises(ResvibError, match="acts on the clamped support"):
        beam.linear_model(force_at=0.0)
    with pytest.raises(ResvibError, match="must lie on the beam"):
        beam.linear_model(force_at=0.7)
    with pytest.raises(ResvibError, match="unique"):
        beam.linear_model(force_at={"F_tip": 0.2})


@pytest.mark.parametrize(("old", "new", "message"), [
    ("thickness = 0.0008", "thickness = -0.0008", "thickness = -0.0008: must be positive"),
    ("elements = 3", "elements = 0", "elements = 0: must be at least 1"),
    ('support = "clamped"', 'support = "welded"', "support = 'welded'"),
    ("elements = 3", "elements = 3\nlenght = 1", r"unknown key 'lenght' in \[beam\]"),
    ('support = "clamped"', 'support = "clamped"\n[[beam.masses]]\nposition = 0.9\nmass = 0.01',
     r"\[beam.masses #1\] position = 0.9: must lie on the beam"),
    ('support = "clamped"', 'support = "clamped"\n[[beam.masses]]\nposition = 0.1\nmas = 1',
     r"unknown key 'mas' in \[beam.masses #1\]"),
    ("elements = 3", "", "missing the key 'elements'"),
])
def test_bad_beam_files_name_the_file(tmp_path, old, new, message):
    path = tmp_path / "bad.toml"
    path.write_text(TOML.replace(old, new))
    with pytest.raises(ResvibError, match=message) as info:
        load_system(path)
    assert str(path) in str(info.value)


def test_one_key_check_for_records_and_files(tmp_path):
    """A record given as a dict and the same table in a file meet one key check
    (:func:`resvib.errors.check_keys`): one message form, naming the table, the key and the
    allowed keys; a file's record table is checked there once, a missing key included."""
    allowed = "(allowed: mass, position, rotary_inertia)"
    with pytest.raises(ResvibError) as record:
        Beam(**{**THESIS, "elements": 3, "masses": [{"position": 0.1, "weight": 1}]})
    assert str(record.value) == f"unknown key 'weight' in masses[0] {allowed}"
    path = tmp_path / "bad.toml"
    path.write_text(TOML.replace('support = "clamped"', 'support = "clamped"\n'
                                 '[[beam.masses]]\nposition = 0.1\nweight = 1'))
    with pytest.raises(ResvibError) as file:
        load_system(path)
    assert str(file.value) == f"{path}: unknown key 'weight' in [beam.masses #1] {allowed}"
    path.write_text(TOML.replace('support = "clamped"', 'support = "clamped"\n'
                                 '[[beam.masses]]\nmass = 1'))
    with pytest.raises(ResvibError) as missing:
        load_system(path)
    assert str(missing.value) == f"{path}: [beam.masses #1] is missing the key 'position'"
    with pytest.raises(ResvibError, match=r"masses\[0\] is missing the key 'position'"):
        Beam(**{**THESIS, "elements": 3, "masses": [{"mass": 1}]})


def test_model_file_with_masses_springs_forces_and_damping():
    text = TOML + """
[beam.damping]
ratios = [0.01, 0.02]
frequencies = [2.5, 44.0]

[[beam.masses]]
position = 0.3
mass = 0.01
rotary_inertia = 1e-6

[[beam.springs]]
position = 0.2
stiffness = 50.0

[[beam.forces]]
name = "F_c"
position = 0.168
"""
    beam = parse_system(text, "x.toml")
    assert beam.masses[0].mass == 0.01 and beam.springs[0].kind == "translational"
    model = beam.linear_model()
    assert model.input_names == ("F_tip", "F_c")
    assert model.output_names == ("y_F_c", "tip_x", "tip_rz", "tip_y")
    assert beam.rayleigh[0] > 0 and beam.rayleigh[1] > 0


def test_cli_modes_for_the_builtin_cantilever(capsys):
    assert main(["modes", "thesis-cantilever", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["natural_frequencies_hz"]) == 9
    np.testing.assert_allclose(data["natural_frequencies_hz"][:3], ANALYTIC, rtol=0.013)
    assert data["damping_ratios"][:3] == [0.0, 0.0, 0.0]
