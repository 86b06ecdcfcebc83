"""Units of measured channels: what a file or a user states, converted once to SI.

A measured channel's unit is read from its file or given by the user and never guessed
(a file that states none, such as UFF's ``NONE``, needs the user's). Each accepted spelling
maps to an SI unit and the factor that converts a value into it; a ratio such as
``(m/s^2)/N`` (an accelerance) is the quotient of two such units.
"""

from __future__ import annotations

import re

from ..errors import ResvibError

__all__ = ["SI", "si_unit", "derivative_order"]

#: SI unit and factor of every accepted spelling of a quantity's unit (a value in the
#: spelling times the factor is a value in the SI unit). g is the standard gravity.
SI: dict[str, tuple[str, float]] = {
    "m": ("m", 1.0), "mm": ("m", 1e-3), "um": ("m", 1e-6), "µm": ("m", 1e-6),
    "m/s": ("m/s", 1.0), "mm/s": ("m/s", 1e-3),
    "m/s^2": ("m/s^2", 1.0), "m/s2": ("m/s^2", 1.0), "m/s**2": ("m/s^2", 1.0),
    "m/s²": ("m/s^2", 1.0), "mm/s^2": ("m/s^2", 1e-3), "mm/s²": ("m/s^2", 1e-3),
    "mm/s2": ("m/s^2", 1e-3), "mm/s**2": ("m/s^2", 1e-3),
    "g": ("m/s^2", 9.80665),
    "rad": ("rad", 1.0), "deg": ("rad", 3.141592653589793 / 180.0),
    "rad/s": ("rad/s", 1.0), "deg/s": ("rad/s", 3.141592653589793 / 180.0),
    "rad/s^2": ("rad/s^2", 1.0), "rad/s2": ("rad/s^2", 1.0), "rad/s²": ("rad/s^2", 1.0),
    "deg/s^2": ("rad/s^2", 3.141592653589793 / 180.0),
    "N": ("N", 1.0), "kN": ("N", 1e3), "N m": ("N m", 1.0), "Nm": ("N m", 1.0),
    "V": ("V", 1.0), "mV": ("V", 1e-3),
    "1": ("1", 1.0),
}

#: Order of the time derivative each SI motion unit measures (0 displacement, 1 velocity,
#: 2 acceleration).
_ORDER = {"m": 0, "rad": 0, "m/s": 1, "rad/s": 1, "m/s^2": 2, "rad/s^2": 2}


def _one(text: str, where: str) -> tuple[str, float]:
    key = text.strip()
    if key.startswith("(") and key.endswith(")"):
        key = key[1:-1].strip()
    if key in SI:
        return SI[key]
    raise ResvibError(f"{where}: unit {text!r} is not known; use one of "
                      + ", ".join(sorted(SI)) + " (or a ratio such as (m/s^2)/N)")


def si_unit(text: str, *, where: str = "unit") -> tuple[str, float]:
    """The SI unit of a stated unit and the factor that converts a value into it.

    Parameters
    ----------
    text : str
        The unit as a file or a user states it: one of :data:`SI`, or a ratio
        ``NUMERATOR/DENOMINATOR`` of two of them with the numerator in parentheses
        (``(m/s^2)/N``) or a single-unit denominator (``g/N``).
    where : str
        What states the unit (the file, its column or the option), named in an error.

    Returns
    -------
    unit : str
        The SI unit (``"(m/s^2)/N"`` for a ratio).
    factor : float
        The value in ``text`` times ``factor`` is the value in ``unit`` (SI unit per stated
        unit; 1 where they are the same).

    Raises
    ------
    ResvibError
        If ``text`` is empty, ``NONE`` (a file that states no unit) or not known.
    """
    if not isinstance(text, str) or not text.strip() or text.strip().upper() == "NONE":
        raise ResvibError(f"{where}: no unit is stated ({text!r}); state it (--units)")
    key = text.strip()
    if key in SI:
        return SI[key]
    match = re.fullmatch(r"\((.+)\)\s*/\s*(.+)", key) or re.fullmatch(r"([^/()]+)/([^/()]+)",
                                                                      key)
    if match is None:
        return _one(key, where)
    top, bottom = _one(match[1], where), _one(match[2], where)
    return f"({top[0]})/{bottom[0]}", top[1] / bottom[1]


def derivative_order(unit: str, *, where: str = "unit") -> int:
    """The order of the time derivative of a motion an SI unit measures.

    Parameters
    ----------
    unit : str
        An SI motion unit (``m``, ``m/s``, ``m/s^2`` or their rotational forms), or a
        ratio of one to a load unit (its numerator counts).
    where : str
        What states the unit, named in an error.

    Returns
    -------
    int
        0 for a displacement, 1 for a velocity, 2 for an acceleration.

    Raises
    ------
    ResvibError
        If the unit is not a motion.
    """
    key = unit[1:].split(")")[0] if unit.startswith("(") else unit
    if key not in _ORDER:
        raise ResvibError(f"{where}: {unit!r} is not a displacement, velocity or "
                          "acceleration unit")
    return _ORDER[key]
