"""Units of measured channels (resvib.measure.units): stated, converted once, never guessed."""

import math

import pytest

from resvib.errors import ResvibError
from resvib.measure.units import derivative_order, si_unit


@pytest.mark.parametrize(("text", "unit", "factor"), [
    ("mm/s^2", "m/s^2", 1e-3), ("g", "m/s^2", 9.80665), ("deg", "rad", math.pi / 180),
    ("(m/s^2)/N", "(m/s^2)/N", 1.0), ("g/N", "(m/s^2)/N", 9.80665), ("mm/kN", "(m)/N", 1e-6),
])
def test_stated_units_convert_to_si(text, unit, factor):
    assert si_unit(text) == (unit, pytest.approx(factor, rel=1e-15))


@pytest.mark.parametrize("text", ["", "NONE", "none", "furlong", "(m/s^2)/parsec"])
def test_a_missing_or_unknown_unit_is_refused_by_name(text):
    with pytest.raises(ResvibError, match="channel 2"):
        si_unit(text, where="channel 2")


def test_derivative_order_follows_the_unit():
    assert [derivative_order(u) for u in ("m", "m/s", "m/s^2", "(m/s^2)/N")] == [0, 1, 2, 2]
    with pytest.raises(ResvibError, match="not a displacement"):
        derivative_order("N")
