"""Tests of resvib.design.shapers: input shapers, residual vibration, insensitivity and shaping."""

from __future__ import annotations

import cmath
import doctest
import json
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq, minimize_scalar

import resvib
from resvib.design import SHAPERS, ShapedProfile, Shaper, shaper, shapers
from resvib.errors import ResvibError
from resvib.motion import MotionProfile, cycloidal, trapezoidal
from resvib.signals import PiecewisePolynomial
from resvib.solvers import exact, simulate

F = 2.5  # design frequency, Hz
DAMPINGS = (0.0, 0.05, 0.1)
ZERO_AT_DESIGN = ("zv", "zvd", "zvdd", "mzv", "2hump-ei")
EI_FAMILY = ("ei", "2hump-ei", "3hump-ei")
HUMPS = {"ei": 1, "2hump-ei": 2, "3hump-ei": 3}
# Published insensitivity widths at V = 5 % (Singhose), fractions of the design frequency.
PUBLISHED_WIDTH = {"zv": 0.064, "zvd": 0.287, "ei": 0.399, "2hump-ei": 0.725, "3hump-ei": 0.964}


def closed_form(name: str, v: float = 0.05) -> list[float]:
    """Undamped amplitudes at every half period, written out here independently."""
    if name == "zv":
        return [0.5, 0.5]
    if name == "zvd":
        return [0.25, 0.5, 0.25]
    if name == "ei":
        return [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4]
    if name == "2hump-ei":
        x = (v**2 * (math.sqrt(1 - v**2) + 1)) ** (1 / 3)
        a1 = (3 * x**2 + 2 * x + 3 * v**2) / (16 * x)
        return [a1, 0.5 - a1, 0.5 - a1, a1]
    a1 = (1 + 3 * v + 2 * math.sqrt(2 * v * (v + 1))) / 16
    a2 = (1 - v) / 4
    return [a1, a2, 1 - 2 * (a1 + a2), a2, a1]


def closed_form_width(amplitudes: list[float], v: float = 0.05) -> float:
    """Band width of |sum A_k exp(i pi k r)| <= v around r = 1, walking outward."""

    def excess(r: float) -> float:
        return abs(sum(a * cmath.exp(1j * math.pi * k * r) for k, a in enumerate(amplitudes))) - v

    edges = []
    for direction in (-1, 1):
        r = 1.0
        while excess(r + direction * 1e-4) <= 1e-9 * v:
            r += direction * 1e-4
        edges.append(brentq(excess, *sorted((r, r + direction * 1e-4)), xtol=1e-15))
    return edges[1] - edges[0]


def humps(s: Shaper) -> list[float]:
    """Heights of the local maxima of V inside the band V <= tolerance around f_n."""
    r = np.arange(0.3, 3.0, 1e-4)
    v = s.residual(r * s.frequency_hz)
    outside = np.flatnonzero(v > s.tolerance + 1e-9)
    centre = np.argmin(np.abs(r - 1.0))
    low, high = outside[outside < centre][-1], outside[outside > centre][0]
    inner = np.arange(low + 1, high)
    maxima = inner[(v[inner] >= v[inner - 1]) & (v[inner] >= v[inner + 1])]
    heights = []
    for i in maxima:
        peak = minimize_scalar(lambda x: -s.residual(x * s.frequency_hz),
                               bounds=(r[i - 1], r[i + 1]), method="bounded",
                               options={"xatol": 1e-12})
        heights.append(-peak.fun)
    return heights


def test_doctests():
    result = doctest.testmod(shapers, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0


# ---------------------------------------------------------------------------------------
# Shapers
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("zeta", DAMPINGS)
@pytest.mark.parametrize("name", SHAPERS)
def test_shapers_are_positive_unit_sequences(name, zeta):
    s = shaper(name, F, zeta)
    assert s.name == name and s.frequency_hz == F and s.damping_ratio == zeta
    assert abs(s.amplitudes.sum() - 1.0) <= 1e-12
    assert np.all(s.amplitudes > 0.0)
    assert s.times[0] == 0.0 and np.all(np.diff(s.times) > 0.0)
    assert s.duration == s.times[-1]
    assert s.tolerance == (0.05 if name in EI_FAMILY else None)
    assert SHAPERS[name](F, zeta).to_dict() == s.to_dict()


@pytest.mark.parametrize("zeta", DAMPINGS)
@pytest.mark.parametrize("name", SHAPERS)
def test_design_point_residual(name, zeta):
    s = shaper(name, F, zeta)
    if name in ZERO_AT_DESIGN:
        assert s.residual(F) <= 1e-12
    else:
        assert abs(s.residual(F) - 0.05) <= 1e-9


@pytest.mark.parametrize("name", ["zv", "zvd", "zvdd"])
@pytest.mark.parametrize("zeta", [0.05, 0.3])
def test_zv_family_closed_form(name, zeta):
    s = shaper(name, F, zeta)
    k = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    n = s.times.size - 1
    expected = np.array([math.comb(n, j) * k**j for j in range(n + 1)]) / (1 + k) ** n
    np.testing.assert_allclose(s.amplitudes, expected, rtol=1e-14)
    np.testing.assert_allclose(s.times, 0.5 * np.arange(n + 1) / (F * math.sqrt(1 - zeta**2)),
                               rtol=1e-14)


def test_residual_formula_and_vectorisation():
    s = shaper("3hump-ei", F, 0.1)
    f = np.linspace(0.0, 3 * F, 36).reshape(3, 12)
    w, zeta = 2 * np.pi * f[..., None], 0.07
    wd = w * math.sqrt(1 - zeta**2)
    grow = s.amplitudes * np.exp(zeta * w * s.times)
    expected = np.exp(-zeta * w[..., 0] * s.duration) * np.hypot(
        (grow * np.cos(wd * s.times)).sum(-1), (grow * np.sin(wd * s.times)).sum(-1))
    np.testing.assert_allclose(s.residual(f, zeta), expected, rtol=1e-12, atol=1e-15)
    assert isinstance(s.residual(F), float) and s.residual(0.0) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("name", PUBLISHED_WIDTH)
def test_undamped_insensitivity_widths(name):
    s = shaper(name, F)
    np.testing.assert_allclose(s.amplitudes, closed_form(name), rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.times * F, 0.5 * np.arange(s.times.size), rtol=0, atol=1e-15)
    width = s.insensitivity(0.05)
    assert width == pytest.approx(closed_form_width(closed_form(name)), abs=1e-9)
    assert round(width, 3) == PUBLISHED_WIDTH[name]


def test_insensitivity_defaults_and_empty_band():
    assert shaper("ei", F, tolerance=0.1).insensitivity() == pytest.approx(
        closed_form_width(closed_form("ei", 0.1), 0.1), abs=1e-9)
    assert shaper("zvd", F).insensitivity() == shaper("zvd", F).insensitivity(0.05)
    assert shaper("ei", F).insensitivity(0.01) == 0.0  # the design point is a 5 % hump
    # heavy damping: the residual stays below V at all high frequencies
    assert shaper("ei", F, 0.45, 0.1).insensitivity() == math.inf


@pytest.mark.parametrize("zeta", DAMPINGS)
def test_zvd_residual_is_flat_at_the_design_point(zeta):
    h = 1e-5  # step in f / f_n

    def one_sided(name: str) -> list[float]:
        s = shaper(name, F, zeta)
        return [(s.residual(F * (1 + d)) - s.residual(F)) / h for d in (-h, h)]

    assert max(abs(d) for d in one_sided("zvd")) < 1e-4  # V = O(df**2): derivative 0
    assert min(abs(d) for d in one_sided("zv")) > 1.0  # ZV: a kink of slope ~pi/2


@pytest.mark.parametrize("zeta", DAMPINGS)
@pytest.mark.parametrize("name", EI_FAMILY)
def test_ei_humps_reach_exactly_the_tolerance(name, zeta):
    heights = humps(shaper(name, F, zeta))
    assert len(heights) == HUMPS[name]
    np.testing.assert_allclose(heights, 0.05, rtol=0, atol=1e-9)


@pytest.mark.parametrize("tolerance", [0.01, 0.1])
def test_ei_other_tolerances(tolerance):
    for name in EI_FAMILY:
        heights = humps(shaper(name, F, 0.05, tolerance))
        np.testing.assert_allclose(heights, tolerance, rtol=0, atol=1e-9)


def test_convolution():
    a, b = shaper("zv", F, 0.05), shaper("zv", 1.7 * F, 0.05)
    both = a.convolve(b)
    assert both.name == "zv*zv" and both.duration == pytest.approx(a.duration + b.duration)
    f = np.linspace(0.1, 4 * F, 200)
    np.testing.assert_allclose(both.residual(f), a.residual(f) * b.residual(f), rtol=1e-12,
                               atol=1e-15)
    # equal times merge: ZV * ZV at one mode is ZVD
    square = a.convolve(a)
    np.testing.assert_allclose(square.times, shaper("zvd", F, 0.05).times, rtol=1e-15)
    np.testing.assert_allclose(square.amplitudes, shaper("zvd", F, 0.05).amplitudes, rtol=1e-14)
    # two modes cancelled at once
    for first, second in (("zvd", "2hump-ei"), ("zv", "mzv")):
        two = shaper(first, 1.0, 0.02).convolve(shaper(second, 3.3, 0.08))
        assert two.residual(1.0, 0.02) < 1e-12 and two.residual(3.3, 0.08) < 1e-12


# ---------------------------------------------------------------------------------------
# Shaping signals
# ---------------------------------------------------------------------------------------


def random_piecewise(rng) -> PiecewisePolynomial:
    breaks = np.cumsum(rng.uniform(0.05, 0.4, 6)) + 0.3
    return PiecewisePolynomial(breaks, rng.normal(size=(5, 4)), before=0.7)


def test_shaped_piecewise_is_the_sum_of_shifted_copies():
    rng = np.random.default_rng(3)
    signal = random_piecewise(rng)
    s = shaper("3hump-ei", F, 0.1)
    shaped = s.shape(signal)
    assert isinstance(shaped, PiecewisePolynomial) and shaped.before == signal.before
    t = np.concatenate([rng.uniform(-1.0, signal.breaks[-1] + s.duration + 2.0, 4000),
                        [signal.breaks[0] - 1e-3, signal.breaks[-1] + s.duration + 5.0]])
    for order in (0, 1, 2):
        expected = sum(a * signal.derivative(order)(t - ti)
                       for ti, a in zip(s.times, s.amplitudes, strict=True))
        np.testing.assert_allclose(shaped.derivative(order)(t), expected, rtol=0, atol=1e-12)
    shifted = (signal.breaks[None, :] + s.times[:, None]).ravel()
    assert np.all(np.min(np.abs(shaped.breaks[:, None] - shifted), axis=1) < 1e-12)


def test_coinciding_breaks_are_merged():
    zv = shaper("zv", F)
    profile = trapezoidal(1.0, t_acc=zv.duration, t_con=3 * zv.duration, t_dec=zv.duration)
    breaks = zv.shape(profile).as_piecewise().breaks
    assert np.min(np.diff(breaks)) > 1e-9
    assert breaks.size == np.unique(np.round((profile.as_piecewise().breaks[None, :]
                                              + zv.times[:, None]).ravel(), 9)).size


@pytest.mark.parametrize("distance", [0.05, -0.3])
def test_shaped_profile(distance):
    profile = trapezoidal(distance, t_acc=0.3, t_con=0.5, t_dec=0.2, start=0.4)
    s = shaper("zvd", F, 0.05)
    shaped = s.shape(profile)
    assert isinstance(shaped, ShapedProfile) and isinstance(shaped, MotionProfile)
    assert shaped.t_move == pytest.approx(profile.t_move + s.duration, abs=1e-15)
    end = shaped.start + shaped.t_move
    assert shaped.position(end) == pytest.approx(distance, abs=1e-15)
    assert shaped.position(end + 10.0) == pytest.approx(distance, abs=1e-15)
    assert shaped.position(shaped.start - 1e-9) == 0.0 and shaped.velocity(end + 1.0) == 0.0
    assert shaped.breaks[0] == shaped.start and shaped.breaks[-1] == pytest.approx(end)
    assert shaped.as_piecewise() is shaped.as_piecewise()
    # derivatives against central finite differences, away from the breaks
    t = np.linspace(shaped.start - 0.1, end + 0.1, 3001)
    t = t[np.min(np.abs(t[:, None] - shaped.breaks), axis=1) > 1e-4]
    h = 1e-6
    for value, derivative in ((shaped.position, shaped.velocity),
                              (shaped.velocity, shaped.acceleration)):
        numeric = (value(t + h) - value(t - h)) / (2 * h)
        scale = np.max(np.abs(derivative(t)))
        np.testing.assert_allclose(derivative(t), numeric, rtol=0, atol=1e-6 * scale)
    samples = np.sort(np.concatenate([t, shaped.breaks]))
    sign = math.copysign(1.0, distance)
    assert shaped.v_max == pytest.approx(sign * np.max(sign * shaped.velocity(samples)), abs=1e-15)
    acceleration = shaped.acceleration(samples)
    assert shaped.max_acceleration == pytest.approx(sign * np.max(sign * acceleration), abs=1e-12)
    assert shaped.max_deceleration == pytest.approx(sign * np.max(-sign * acceleration), abs=1e-12)
    assert abs(shaped.v_max) < abs(profile.v_max) + 1e-15


def test_exact_solver_on_a_shaped_trapezoid():
    model = resvib.Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200]).linear_model()
    modes = model.modes()
    first = modes.eigenvalues[0]
    zv = shapers.zv(abs(first) / (2 * np.pi), modes.damping_ratios[0])
    assert zv.duration == pytest.approx(modes.half_periods_s[0], rel=1e-12)
    distance = 0.05
    profile = trapezoidal(distance, t_acc=0.3, t_con=0.4, t_dec=0.3)
    shaped = zv.shape(profile)
    t_end, dt = 5.0, 0.01
    plain = simulate(model, {"z": profile}, t_end, dt)
    response = simulate(model, {"z": shaped}, t_end, dt, method="exact")
    # linear and time-invariant: the response is the sum of delayed plain responses
    expected = sum(a * exact(model, {"z": profile}, response.time - ti).q
                   for ti, a in zip(zv.times, zv.amplitudes, strict=True))
    np.testing.assert_allclose(response.q, expected, rtol=0, atol=1e-11)
    # the final position is reached: after the move, a free vibration about rest at distance
    assert response.inputs[-1, 0] == pytest.approx(distance, abs=1e-15)
    assert model.rest_output([distance]) == pytest.approx(distance, rel=1e-12)
    rest = np.concatenate([np.linalg.solve(model.K, model.B0 @ [distance]), np.zeros(model.n_dof)])
    after = response.time >= shaped.start + shaped.t_move

    def deviation(r):
        return np.hstack([r.q, r.qd])[after] - rest

    x = deviation(response)
    step = scipy.linalg.expm(model.state_matrix() * dt)
    np.testing.assert_allclose(x[1:], x[:-1] @ step.T, rtol=0, atol=1e-12)
    # the ZV shaper removes the first mode from the residual vibration
    values, vectors = np.linalg.eig(model.state_matrix())
    mode = np.argmin(np.abs(values - first))
    amplitude = {name: np.abs(np.linalg.solve(vectors, deviation(r).T)[mode])
                 for name, r in (("plain", plain), ("shaped", response))}
    assert np.max(amplitude["plain"]) > 1e-3 * distance
    assert np.max(amplitude["shaped"] / amplitude["plain"]) < 1e-8


def test_shaping_rejects_non_polynomial_signals():
    with pytest.raises(ResvibError, match="signal"):
        shaper("zv", F).shape(cycloidal(1.0, 1.0))
    with pytest.raises(ResvibError, match="profile"):
        ShapedProfile(cycloidal(1.0, 1.0), shaper("zv", F))
    with pytest.raises(ResvibError, match="other"):
        shaper("zv", F).convolve([0.0, 1.0])


# ---------------------------------------------------------------------------------------
# Output and bad input
# ---------------------------------------------------------------------------------------


def test_to_dict_and_str():
    s = shaper("ei", F, 0.05)
    data = json.loads(json.dumps(s.to_dict()))
    assert data == {"name": "ei", "times": s.times.tolist(), "amplitudes": s.amplitudes.tolist(),
                    "frequency_hz": F, "damping_ratio": 0.05, "tolerance": 0.05}
    assert shaper("zv", F).to_dict()["tolerance"] is None
    text = str(s)
    assert "ei" in text and "Hz" in text and "t_i (s)" in text
    assert len(text.splitlines()) == 2 + s.times.size


@pytest.mark.parametrize("name", SHAPERS)
@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [({"damping_ratio": 1.0}, "damping_ratio"), ({"damping_ratio": -0.01}, "damping_ratio"),
     ({"damping_ratio": math.nan}, "damping_ratio"), ({"tolerance": 0.0}, "tolerance"),
     ({"tolerance": 1.0}, "tolerance"), ({"frequency_hz": 0.0}, "frequency_hz"),
     ({"frequency_hz": math.nan}, "frequency_hz"), ({"frequency_hz": math.inf}, "frequency_hz"),
     ({"frequency_hz": -1.0}, "frequency_hz")],
)
def test_bad_design_input(name, kwargs, parameter):
    arguments = {"frequency_hz": F, "damping_ratio": 0.0, "tolerance": 0.05} | kwargs
    with pytest.raises(ResvibError, match=parameter):
        shaper(name, **arguments)


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ResvibError, match=r"name = 'zvdx'.*zv, zvd, zvdd, mzv, ei, 2hump-ei"):
        shaper("zvdx", F)


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [({"times": [0.1, 0.2]}, "times"), ({"times": [0.0, -0.2]}, "times"),
     ({"amplitudes": [0.5, 0.6]}, "amplitudes"), ({"amplitudes": [1.0]}, "amplitudes"),
     ({"times": [0.0, math.nan]}, "times"), ({"name": ""}, "name"),
     ({"frequency_hz": 0.0}, "frequency_hz"), ({"damping_ratio": 1.0}, "damping_ratio"),
     ({"tolerance": 1.5}, "tolerance")],
)
def test_bad_shaper_fields(kwargs, parameter):
    fields = {"name": "x", "times": [0.0, 0.2], "amplitudes": [0.5, 0.5], "frequency_hz": F}
    with pytest.raises(ResvibError, match=parameter):
        Shaper(**(fields | kwargs))


def test_bad_query_input():
    s = shaper("zv", F)
    with pytest.raises(ResvibError, match="frequency_hz"):
        s.residual([1.0, -1.0])
    with pytest.raises(ResvibError, match="damping_ratio"):
        s.residual(1.0, damping_ratio=1.0)
    with pytest.raises(ResvibError, match="tolerance"):
        s.insensitivity(tolerance=0.0)


def test_damped_design_that_does_not_exist():
    with pytest.raises(ResvibError, match="damping_ratio = 0.3.*3hump-ei"):
        shaper("3hump-ei", F, 0.3, 0.1)


# --- Klipper's names -------------------------------------------------------------------------
def _klipper(name: str, f: float, v_tol: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Klipper's closed forms (klippy/extras/shaper_defs.py) at zero damping, normalised:
    (times s, amplitudes)."""
    t_d = 1.0 / f
    if name == "zv":
        a, t = [1.0, 1.0], [0.0, 0.5]
    elif name == "mzv":
        a1 = 1.0 - 1.0 / math.sqrt(2.0)
        a, t = [a1, math.sqrt(2.0) - 1.0, a1], [0.0, 0.375, 0.75]
    elif name == "zvd":
        a, t = [1.0, 2.0, 1.0], [0.0, 0.5, 1.0]
    elif name == "ei":
        a1 = 0.25 * (1.0 + v_tol)
        a, t = [a1, 0.5 * (1.0 - v_tol), a1], [0.0, 0.5, 1.0]
    elif name == "2hump_ei":
        v2 = v_tol ** 2
        x = (v2 * (math.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
        a1 = (3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x)
        a, t = [a1, 0.5 - a1, 0.5 - a1, a1], [0.0, 0.5, 1.0, 1.5]
    else:  # 3hump_ei
        a1 = 0.0625 * (1.0 + 3.0 * v_tol + 2.0 * math.sqrt(2.0 * (v_tol + 1.0) * v_tol))
        a2 = 0.25 * (1.0 - v_tol)
        a, t = [a1, a2, 0.5 * (1.0 + v_tol) - 2.0 * a1, a2, a1], [0.0, 0.5, 1.0, 1.5, 2.0]
    a = np.array(a)
    return np.array(t) * t_d, a / a.sum()


KLIPPER = ("zv", "mzv", "zvd", "ei", "2hump_ei", "3hump_ei")


@pytest.mark.parametrize("name", KLIPPER)
def test_every_klipper_name_is_accepted_in_any_case_and_gives_klippers_impulses(name):
    """Each of Klipper's shaper_type names (and its upper and mixed case) is the shaper of
    that name: at zero damping Klipper's own closed form, to round-off."""
    from resvib.design import shaper_name

    key = shaper_name(name)
    times, amplitudes = _klipper(name, F)
    for spelling in (name, name.upper(), name.capitalize()):
        assert shaper_name(spelling) == key
        s = shaper(spelling, F, 0.0, 0.05)
        assert s.name == key
        np.testing.assert_allclose(s.times, times, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(s.amplitudes, amplitudes, rtol=1e-12, atol=1e-15)


def test_every_alias_is_tested_and_leads_to_a_shaper():
    from resvib.design import SHAPER_ALIASES

    assert set(SHAPER_ALIASES) <= set(KLIPPER) and set(SHAPER_ALIASES.values()) <= set(SHAPERS)
    assert set(KLIPPER) - set(SHAPER_ALIASES) <= set(SHAPERS)


@pytest.mark.parametrize("name", ["MZV", "2hump_ei", "3HUMP_EI", "Zvd"])
def test_the_command_line_takes_klippers_names(name, capsys):
    from resvib.cli import main

    assert main(["shaper", name, "--frequency", "40", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["inputs"]["name"] == shaper(name, 40.0).name and "name" not in data
    assert main(["robustness", "thesis-chain", "--distance", "0.05", "--profile",
                 "[*,0,2t1h,2]", "--errors", "-0.1:0.1:3", "--shaper", name, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["inputs"]["shaper"] == shaper(name, 1.0).name


def test_an_unknown_name_lists_the_known_ones_and_klippers():
    with pytest.raises(ResvibError, match=r"name = 'hump': unknown shaper; known: zv, .*"
                                          r"also Klipper's 2hump_ei, 3hump_ei"):
        shaper("hump", F)
