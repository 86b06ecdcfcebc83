"""Tests of resvib.motion: profiles, piecewise polynomials and the thesis notation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from resvib.errors import ResvibError
from resvib.motion import (
    CycloidalProfile,
    MotionProfile,
    TrapezoidalProfile,
    cycloidal,
    step_pulse,
    trapezoidal,
    triangular,
)
from resvib.notation import parse_profile_times, profile_from_notation
from resvib.signals import PiecewisePolynomial

# Thesis section 2.3: f_1d = 1.042 Hz rounded, t_1h = 1 / (2 f_1d) = 0.479846 s.
T_1H = 0.479846
F_1D = 1.0 / (2.0 * T_1H)
D0 = 0.05


def trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    """Trapezoid rule (independent of np.trapezoid, which needs NumPy >= 2.0)."""
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def half_periods() -> list[float]:
    return [1.0 / (2.0 * F_1D)]


def sig(value: float, digits: int) -> float:
    """Round to ``digits`` significant figures."""
    return float(f"{value:.{digits - 1}e}")


def central_difference(f, t: np.ndarray, h: float) -> np.ndarray:
    return (np.asarray(f(t + h)) - np.asarray(f(t - h))) / (2.0 * h)


def away_from(breaks: np.ndarray, t: np.ndarray, margin: float) -> np.ndarray:
    return t[np.min(np.abs(t[:, None] - breaks[None, :]), axis=1) > margin]


PROFILES = [
    TrapezoidalProfile(0.05, 1.520154, 0.0, 0.479846),
    TrapezoidalProfile(0.05, 3.040308, 0.479846, 0.479846),
    TrapezoidalProfile(-0.7, 0.3, 1.1, 0.6, start=0.25),
    TrapezoidalProfile(1.0, 0.1, 0.8, 0.1),
    step_pulse(0.004, start=0.002),
]


# ---------------------------------------------------------------------------------------
# Thesis values (Tables 2.1-2.3)
# ---------------------------------------------------------------------------------------


def test_thesis_triangular_t1h() -> None:
    profile = profile_from_notation("[*,0,t1h,2]", D0, half_periods())
    assert round(profile.t_acc, 4) == 1.5202
    assert round(profile.t_dec, 4) == 0.4798
    assert profile.t_con == 0.0
    assert profile.v_max == pytest.approx(0.05, rel=1e-12)
    # eq. 2.29 for the triangular profile
    assert profile.v_max == pytest.approx(D0 / (0.5 * profile.t_acc + 0.5 * profile.t_dec))


def test_thesis_trapezoidal_table_2_2() -> None:
    profile = profile_from_notation("[*,t1h,t1h,4]", D0, half_periods())
    assert round(profile.t_acc, 4) == 3.0403
    assert sig(profile.v_max, 3) == 0.0223
    profile = profile_from_notation("[*,2t1h,t1h,4]", D0, half_periods())
    assert sig(profile.v_max, 3) == 0.0202
    assert profile.t_con == pytest.approx(2 * T_1H)


def test_thesis_two_half_periods_and_printed_times() -> None:
    profile = profile_from_notation("[*,0,2t1h,2]", D0, half_periods())
    assert profile.t_dec == pytest.approx(2 * T_1H)
    assert profile.t_acc == pytest.approx(2 - 2 * T_1H)
    assert profile.v_max == pytest.approx(0.05)
    printed = profile_from_notation("[1.5202,0,0.4798,2]", D0)
    assert printed.t_move == pytest.approx(2.0)
    assert printed.v_max == pytest.approx(0.05)


def test_thesis_rotating_link_star_on_t_con() -> None:
    profile = profile_from_notation("[0.1,*,0.1,1]", 1.0)
    assert profile.t_con == pytest.approx(0.8)
    profile = profile_from_notation("[0.05,*,0.1,1]", 1.0)
    assert profile.t_con == pytest.approx(0.85)
    profile = profile_from_notation("[*,0,0.1,1]", 1.0)
    assert profile.t_acc == pytest.approx(0.9)


# ---------------------------------------------------------------------------------------
# Profile behaviour
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("profile", PROFILES)
def test_position_reaches_distance_exactly_and_stays(profile: TrapezoidalProfile) -> None:
    end = profile.start + profile.t_move
    after = end + np.array([0.0, 1e-9, 0.1, 1.0, 10.0, 1e3])
    assert np.all(profile.position(after) == profile.distance)
    assert np.all(profile.velocity(after) == 0.0)
    assert np.all(profile.acceleration(after) == 0.0)
    before = profile.start - np.array([1e-9, 0.1, 10.0])
    assert np.all(profile.position(before) == 0.0)
    assert np.all(profile.velocity(before) == 0.0)
    assert np.all(profile.acceleration(before) == 0.0)
    assert profile.position(profile.start) == 0.0


@pytest.mark.parametrize("profile", PROFILES)
def test_velocity_and_acceleration_are_derivatives(profile: TrapezoidalProfile) -> None:
    span = profile.t_move
    h = 1e-6 * span
    t = np.linspace(profile.start - 0.2 * span, profile.start + 1.2 * span, 2001)
    t = away_from(profile.breaks, t, 3 * h)
    scale_v = abs(profile.v_max)
    scale_a = max(abs(profile.max_acceleration), abs(profile.max_deceleration))
    np.testing.assert_allclose(
        profile.velocity(t), central_difference(profile.position, t, h), atol=1e-7 * scale_v
    )
    np.testing.assert_allclose(
        profile.acceleration(t),
        central_difference(profile.velocity, t, h),
        atol=1e-7 * scale_a,
    )


@pytest.mark.parametrize("profile", PROFILES)
def test_integral_of_velocity_is_distance(profile: TrapezoidalProfile) -> None:
    # The velocity is piecewise linear, so the trapezoid rule on a grid that contains
    # the breaks is exact.
    t = np.union1d(np.linspace(profile.start, profile.start + profile.t_move, 137), profile.breaks)
    area = trapezoid(profile.velocity(t), t)
    assert area == pytest.approx(profile.distance, rel=1e-12)
    # and of acceleration over each ramp gives v_max
    assert profile.max_acceleration * profile.t_acc == pytest.approx(profile.v_max)
    assert profile.max_deceleration * profile.t_dec == pytest.approx(profile.v_max)


@pytest.mark.parametrize("profile", PROFILES)
def test_continuity_at_breaks(profile: TrapezoidalProfile) -> None:
    eps = 1e-10 * profile.t_move
    for b in profile.breaks:
        assert profile.position(b - eps) == pytest.approx(
            profile.position(b), abs=1e-9 * abs(profile.distance)
        )
        assert profile.velocity(b - eps) == pytest.approx(
            profile.velocity(b), abs=1e-8 * abs(profile.v_max)
        )


@pytest.mark.parametrize("profile", PROFILES)
def test_acceleration_levels(profile: TrapezoidalProfile) -> None:
    s = profile.start
    assert profile.acceleration(s + 0.5 * profile.t_acc) == pytest.approx(profile.max_acceleration)
    assert profile.acceleration(s + profile.t_move - 0.5 * profile.t_dec) == pytest.approx(
        -profile.max_deceleration
    )
    if profile.t_con > 0:
        mid = s + profile.t_acc + 0.5 * profile.t_con
        assert profile.acceleration(mid) == 0.0
        assert profile.velocity(mid) == pytest.approx(profile.v_max)
        assert profile.position(mid) == pytest.approx(
            profile.v_max * (0.5 * profile.t_acc + 0.5 * profile.t_con)
        )


def test_piecewise_pieces_of_trapezoid() -> None:
    trap = TrapezoidalProfile(2.0, 0.5, 1.0, 0.25, start=1.0)
    pp = trap.as_piecewise()
    assert isinstance(pp, PiecewisePolynomial)
    np.testing.assert_allclose(pp.breaks, [1.0, 1.5, 2.5, 2.75, 4.5])
    np.testing.assert_allclose(trap.breaks, [1.0, 1.5, 2.5, 2.75])
    assert pp.degree == 2 and pp.n_pieces == 4
    v = trap.v_max
    assert v == pytest.approx(2.0 / (0.25 + 1.0 + 0.125))
    np.testing.assert_allclose(pp.coefficients[0], [0.0, 0.0, 0.5 * v / 0.5])
    np.testing.assert_allclose(pp.coefficients[1], [0.25 * v, v, 0.0])
    np.testing.assert_allclose(pp.coefficients[2], [1.25 * v, v, -0.5 * v / 0.25])
    np.testing.assert_array_equal(pp.coefficients[3], [2.0, 0.0, 0.0])
    # Triangular: zero-length constant piece omitted.
    tri = triangular(1.0, t_acc=0.3, t_move=1.0)
    assert tri.as_piecewise().n_pieces == 3
    assert tri.t_dec == pytest.approx(0.7)
    assert len(tri.breaks) == 3


def test_piecewise_derivative_matches_profile() -> None:
    profile = PROFILES[2]
    pp = profile.as_piecewise()
    t = np.linspace(-1.0, 4.0, 777)
    np.testing.assert_allclose(pp.derivative()(t), profile.velocity(t), rtol=0, atol=1e-15)
    np.testing.assert_allclose(pp.derivative(2)(t), profile.acceleration(t), atol=1e-15)
    assert pp.derivative(0) is pp
    third = pp.derivative(3)
    assert third.degree == 0
    assert np.all(third(t) == 0.0)
    assert pp.derivative(7).degree == 0


def test_piecewise_polynomial_evaluation_and_derivative() -> None:
    rng = np.random.default_rng(1)
    breaks = np.cumsum(rng.uniform(0.1, 1.0, 6))
    coefficients = rng.normal(size=(5, 4))
    pp = PiecewisePolynomial(breaks, coefficients)
    # Direct evaluation in local time, right-continuous at the breaks.
    for p in range(5):
        for tau in (0.0, 0.5 * (breaks[p + 1] - breaks[p])):
            expected = sum(coefficients[p, k] * tau**k for k in range(4))
            assert pp(breaks[p] + tau) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    # Before: held constant, so every derivative is zero there; after: last piece continued.
    assert pp(breaks[0] - 3.0) == coefficients[0, 0]
    assert pp.before == coefficients[0, 0]
    assert pp.derivative()(breaks[0] - 3.0) == 0.0
    assert pp.derivative(2)(breaks[0] - 1e-9) == 0.0
    assert PiecewisePolynomial(breaks, coefficients, before=-2.0)(breaks[0] - 1.0) == -2.0
    tau = breaks[-1] + 0.3 - breaks[-2]
    assert pp(breaks[-1] + 0.3) == pytest.approx(
        sum(coefficients[-1, k] * tau**k for k in range(4))
    )
    # Derivative against finite differences inside the pieces.
    h = 1e-6
    t = away_from(breaks, np.linspace(breaks[0], breaks[-1] + 0.5, 400), 3 * h)
    np.testing.assert_allclose(pp.derivative()(t), central_difference(pp, t, h), atol=1e-7)
    np.testing.assert_allclose(
        pp.derivative(2)(t), central_difference(pp.derivative(), t, h), atol=1e-7
    )
    # Shapes and scalars.
    grid = np.linspace(0.0, 3.0, 12).reshape(3, 4)
    assert pp(grid).shape == (3, 4)
    assert isinstance(pp(1.0), float)
    # Read-only public arrays, copied from the input.
    assert not pp.breaks.flags.writeable and not pp.coefficients.flags.writeable
    coefficients[0, 0] = 99.0
    assert pp.coefficients[0, 0] != 99.0


def test_profile_protocol_and_scalar_outputs() -> None:
    for profile in (*PROFILES, cycloidal(1.0, 2.0)):
        assert isinstance(profile, MotionProfile)
        assert isinstance(profile.position(0.3), float)
        assert isinstance(profile.velocity(0.3), float)
        assert isinstance(profile.acceleration(0.3), float)
        assert profile.velocity(np.zeros((2, 3))).shape == (2, 3)


def test_negative_distance_mirrors() -> None:
    forward = trapezoidal(0.3, t_acc=0.2, t_con=0.5, t_dec=0.3)
    back = trapezoidal(-0.3, t_acc=0.2, t_con=0.5, t_dec=0.3)
    t = np.linspace(-0.1, 1.5, 101)
    np.testing.assert_allclose(back.position(t), -forward.position(t))
    assert back.v_max == -forward.v_max
    assert back.max_deceleration == -forward.max_deceleration


def test_trapezoidal_each_missing_time() -> None:
    full = trapezoidal(1.0, 0.2, 0.5, 0.3, 1.0)
    for name in ("t_acc", "t_con", "t_dec", "t_move"):
        kwargs = {"t_acc": 0.2, "t_con": 0.5, "t_dec": 0.3, "t_move": 1.0, name: None}
        profile = trapezoidal(1.0, **kwargs)
        assert profile.t_acc == pytest.approx(full.t_acc)
        assert profile.t_con == pytest.approx(full.t_con)
        assert profile.t_dec == pytest.approx(full.t_dec)
        assert profile.t_move == pytest.approx(1.0)
    # rounding: 1.0 - 0.1 - 0.9 is not exactly zero, must still be accepted as t_con = 0
    assert trapezoidal(1.0, 0.1, None, 0.9, 1.0).t_con == 0.0


def test_tiny_times_relative_to_start() -> None:
    # t_con too small to move the break in floating point: piece dropped, still exact.
    profile = TrapezoidalProfile(1.0, 1.0, 1e-300, 1.0)
    assert profile.as_piecewise().n_pieces == 3
    assert profile.position(2.0) == 1.0
    assert profile.velocity(1.0) == pytest.approx(1.0)
    with pytest.raises(ResvibError, match="t_acc"):
        TrapezoidalProfile(1.0, 1e-30, 1.0, 1.0, start=1.0)
    with pytest.raises(ResvibError, match="t_dec"):
        TrapezoidalProfile(1.0, 1.0, 1.0, 1e-30, start=1.0)


def test_start_offset() -> None:
    base = trapezoidal(1.0, 0.2, 0.5, 0.3)
    shifted = trapezoidal(1.0, 0.2, 0.5, 0.3, start=2.5)
    t = np.linspace(0.0, 2.0, 55)
    np.testing.assert_allclose(shifted.position(t + 2.5), base.position(t), atol=1e-15)
    np.testing.assert_allclose(shifted.breaks, base.breaks + 2.5)


# ---------------------------------------------------------------------------------------
# Cycloidal and step pulse
# ---------------------------------------------------------------------------------------


def test_cycloidal_profile() -> None:
    profile = CycloidalProfile(distance=0.4, t_move=2.0, start=0.5)
    assert profile.position(0.5) == 0.0
    assert profile.position(2.5) == 0.4
    assert profile.position(np.array([3.0, 100.0])).tolist() == [0.4, 0.4]
    assert profile.position(-1.0) == 0.0
    for t in (0.5, 2.5, -1.0, 7.0):
        assert profile.velocity(t) == 0.0
        assert profile.acceleration(t) == 0.0
    assert profile.velocity(1.5) == pytest.approx(profile.v_max)
    assert profile.v_max == pytest.approx(2 * 0.4 / 2.0)
    assert profile.position(1.5) == pytest.approx(0.2)
    assert profile.acceleration(1.0) == pytest.approx(profile.max_acceleration)
    assert profile.acceleration(2.0) == pytest.approx(-profile.max_deceleration)
    assert profile.max_acceleration == pytest.approx(2 * math.pi * 0.4 / 4.0)
    np.testing.assert_allclose(profile.breaks, [0.5, 2.5])
    assert profile.as_piecewise() is None
    # near the ends velocity and acceleration go to zero continuously
    assert abs(profile.velocity(0.5 + 1e-6)) < 1e-10
    assert abs(profile.acceleration(2.5 - 1e-6)) < 1e-5
    h = 1e-6
    t = np.linspace(0.0, 3.0, 301)
    t = away_from(profile.breaks, t, 3 * h)
    np.testing.assert_allclose(
        profile.velocity(t), central_difference(profile.position, t, h), atol=1e-8
    )
    np.testing.assert_allclose(
        profile.acceleration(t), central_difference(profile.velocity, t, h), atol=1e-7
    )


def test_step_pulse() -> None:
    pulse = step_pulse(0.004, start=0.001)
    assert pulse.distance == 1.0
    assert pulse.t_acc == pytest.approx(0.001)
    assert pulse.t_dec == pytest.approx(0.001)
    assert pulse.t_move == pytest.approx(0.004)
    assert pulse.position(0.001) == 0.0
    assert pulse.position(0.0) == 0.0
    assert pulse.position(0.005) == 1.0
    assert pulse.position(10.0) == 1.0
    t = np.union1d(np.linspace(0.0, 0.006, 61), pulse.breaks)
    assert trapezoid(pulse.velocity(t), t) == pytest.approx(1.0, rel=1e-12)
    assert pulse.v_max == pytest.approx(1.0 / 0.003)
    triangle = step_pulse(1.0, ramp_fraction=0.5)
    assert triangle.t_con == 0.0
    assert triangle.v_max == pytest.approx(2.0)


# ---------------------------------------------------------------------------------------
# Errors: every one is a ResvibError naming the parameter
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"distance": 1.0, "t_acc": -0.1, "t_con": 0.5, "t_dec": 0.3}, "t_acc"),
        ({"distance": 1.0, "t_acc": 0.1, "t_con": -0.5, "t_dec": 0.3}, "t_con"),
        ({"distance": 1.0, "t_acc": 0.1, "t_con": 0.5, "t_dec": math.nan}, "t_dec"),
        ({"distance": 1.0, "t_acc": 0.1, "t_con": 0.5, "t_move": math.inf}, "t_move"),
        ({"distance": 1.0, "t_acc": 0.1, "t_con": 0.5, "t_dec": 0.3, "t_move": -1}, "t_move"),
        ({"distance": 1.0, "t_acc": 0.1, "t_move": 1.0}, "t_con"),
        ({"distance": 1.0, "t_acc": 0.1, "t_con": 0.5, "t_dec": 0.3, "t_move": 1.0}, "t_move"),
        ({"distance": 1.0, "t_con": 0.5, "t_dec": 0.8, "t_move": 1.0}, "t_acc"),
        ({"distance": 1.0, "t_acc": 0.0, "t_con": 0.0, "t_dec": 0.0}, "t_move"),
        ({"distance": 1.0, "t_acc": 0.0, "t_con": 0.5, "t_dec": 0.3}, "t_acc"),
        ({"distance": 1.0, "t_acc": 0.3, "t_con": 0.5, "t_dec": 0.0}, "t_dec"),
        ({"distance": 1.0, "t_con": 0.5, "t_dec": 0.5, "t_move": 1.0}, "t_acc"),
        ({"distance": math.nan, "t_acc": 0.1, "t_con": 0.5, "t_dec": 0.3}, "distance"),
        ({"distance": "far", "t_acc": 0.1, "t_con": 0.5, "t_dec": 0.3}, "distance"),
        ({"distance": 1.0, "t_acc": 0.1, "t_con": 0.5, "t_dec": 0.3, "start": math.inf}, "start"),
    ],
)
def test_trapezoidal_errors(kwargs: dict, name: str) -> None:
    with pytest.raises(ResvibError, match=name):
        trapezoidal(**kwargs)


def test_trapezoidal_accepts_sum_within_tolerance() -> None:
    assert trapezoidal(1.0, 0.1, 0.5, 0.4, 1.0 + 1e-12).t_move == pytest.approx(1.0)


def test_unknown_keyword_rejected() -> None:
    with pytest.raises(TypeError):
        trapezoidal(1.0, t_acc=0.1, t_const=0.5, t_dec=0.3)  # type: ignore[call-arg]


@pytest.mark.parametrize(
    ("factory", "name"),
    [
        (lambda: TrapezoidalProfile(1.0, 0.0, 0.5, 0.5), "t_acc"),
        (lambda: TrapezoidalProfile(1.0, 0.5, 0.5, 0.0), "t_dec"),
        (lambda: TrapezoidalProfile(1.0, 0.5, -0.5, 0.5), "t_con"),
        (lambda: TrapezoidalProfile(math.inf, 0.5, 0.5, 0.5), "distance"),
        (lambda: CycloidalProfile(1.0, 0.0), "t_move"),
        (lambda: CycloidalProfile(math.nan, 1.0), "distance"),
        (lambda: cycloidal(1.0, 1.0, start=math.nan), "start"),
        (lambda: step_pulse(0.0), "duration"),
        (lambda: step_pulse(1.0, ramp_fraction=0.0), "ramp_fraction"),
        (lambda: step_pulse(1.0, ramp_fraction=0.6), "ramp_fraction"),
        (lambda: step_pulse(1.0, start=math.inf), "start"),
        (lambda: PiecewisePolynomial([0.0, 0.0], [[1.0]]), "breaks"),
        (lambda: PiecewisePolynomial([0.0], np.zeros((0, 1))), "breaks"),
        (lambda: PiecewisePolynomial([0.0, math.inf], [[1.0]]), "breaks"),
        (lambda: PiecewisePolynomial([0.0, 1.0, 2.0], [[1.0]]), "coefficients"),
        (lambda: PiecewisePolynomial([0.0, 1.0], [[math.nan]]), "coefficients"),
        (lambda: PiecewisePolynomial([0.0, 1.0], [[1.0]], before=math.inf), "before"),
        (lambda: PiecewisePolynomial([0.0, 1.0], [[1.0]]).derivative(-1), "order"),
        (lambda: PiecewisePolynomial([0.0, 1.0], [[1.0]]).derivative(1.5), "order"),
        (lambda: PiecewisePolynomial([0.0, 1.0], [[1.0]])(math.nan), "t"),
        (lambda: TrapezoidalProfile(1.0, 0.5, 0.5, 0.5).position([0.0, math.inf]), "t"),
        (lambda: cycloidal(1.0, 1.0).velocity(math.nan), "t"),
    ],
)
def test_constructor_errors(factory, name: str) -> None:
    with pytest.raises(ResvibError, match=rf"\b{name}\b"):
        factory()


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[*,0,t1h]", "4 entries"),
        ("[*,0,t1h,2,3]", "4 entries"),
        ("[*,0,2x,2]", "t_dec entry '2x'"),
        ("[*,0,t1,2]", "t_dec entry 't1'"),
        ("[*,,t1h,2]", "t_con entry ''"),
        ("[*,*,t1h,2]", "at most one"),
        ("[*,0,t3h,2]", "t3h"),
        ("[*,0,t0h,2]", ">= 1"),
        ("[*,-1,t1h,2]", "t_con entry '-1'"),
        ("[*,0,-2t1h,2]", "negative"),
        ("[*,0,t1h,2", "'\\['"),
        ("*,0,t1h,2]", "'\\]'"),
        ("[*,0,nan,2]", "t_dec entry 'nan'"),
    ],
)
def test_notation_errors(text: str, fragment: str) -> None:
    with pytest.raises(ResvibError, match=fragment) as info:
        parse_profile_times(text, [T_1H, 0.18])
    assert repr(text) in str(info.value)


def test_notation_errors_from_trapezoidal_quote_text() -> None:
    text = "[*,t1h,2t1h,1]"
    with pytest.raises(ResvibError, match="t_acc") as info:
        profile_from_notation(text, D0, half_periods())
    assert repr(text) in str(info.value)
    with pytest.raises(ResvibError, match="t_move"):
        profile_from_notation("[0.5,0,0.5,2]", D0)
    with pytest.raises(ResvibError, match="text"):
        parse_profile_times(2.0, [])  # type: ignore[arg-type]
    with pytest.raises(ResvibError, match=r"half_periods\[1\]"):
        parse_profile_times("[*,0,t1h,2]", [0.5, -0.1])


def test_notation_forms() -> None:
    periods = [0.5, 0.2, 0.1]
    assert parse_profile_times("[*,0,2t1h,2]", periods) == (None, 0.0, 1.0, 2.0)
    assert parse_profile_times("  * , 0.5t1h , 3t2h , 4 ", periods) == (
        None,
        0.25,
        pytest.approx(0.6),
        4.0,
    )
    assert parse_profile_times("[1.5202,0,0.4798,2]", []) == (1.5202, 0.0, 0.4798, 2.0)
    assert parse_profile_times("[t_{1h}, *, T3H, 1e0]", periods) == (0.5, None, 0.1, 1.0)
    assert parse_profile_times("[.5t1h,*,t1h,2]", periods)[0] == 0.25


# ---------------------------------------------------------------------------------------
# Properties
# ---------------------------------------------------------------------------------------


@settings(max_examples=200, deadline=None, database=None)
@given(
    distance=st.floats(1e-6, 1e3),
    t_acc=st.floats(1e-3, 10.0),
    t_con=st.floats(0.0, 10.0),
    t_dec=st.floats(1e-3, 10.0),
    start=st.floats(-5.0, 5.0),
)
def test_property_monotone_and_ends_at_distance(
    distance: float, t_acc: float, t_con: float, t_dec: float, start: float
) -> None:
    profile = trapezoidal(distance, t_acc=t_acc, t_con=t_con, t_dec=t_dec, start=start)
    t = np.union1d(np.linspace(start - 1.0, start + profile.t_move + 1.0, 501), profile.breaks)
    x = profile.position(t)
    assert np.all(np.diff(x) >= -1e-12 * distance)
    assert np.all(x >= -1e-12 * distance) and np.all(x <= distance * (1 + 1e-12))
    assert profile.position(start + profile.t_move) == distance
    assert profile.position(start + 2 * profile.t_move + 1.0) == distance
    assert np.all(profile.velocity(t) >= 0.0)
    assert profile.v_max == pytest.approx(distance / (profile.t_move - 0.5 * t_acc - 0.5 * t_dec))
    # the computed time reproduces the given one
    again = trapezoidal(distance, t_acc=None, t_con=t_con, t_dec=t_dec, t_move=profile.t_move)
    assert again.t_acc == pytest.approx(t_acc, rel=1e-9, abs=1e-9 * profile.t_move)


def test_half_periods_may_hold_a_mode_that_does_not_oscillate():
    """An overdamped or rigid mode has t_jh = inf: allowed in the list, an error if used."""
    from resvib.notation import parse_profile_times

    assert parse_profile_times("[*,0,2t1h,2]", [0.1, float("inf")])[2] == pytest.approx(0.2)
    with pytest.raises(ResvibError, match="mode 2 does not oscillate"):
        parse_profile_times("[*,0,t2h,2]", [0.1, float("inf")])
