"""Readable text output: numbers to meaningful digits with their units, aligned and wrapped.

Every result's ``__str__`` lays out its fields with :func:`fields` (one ``label value unit``
line each, labels aligned, long values wrapped under their column) and formats numbers
with :func:`number` (six significant digits, no ``np.float64(...)`` reprs, no
``1.6280000000000001``; lists and matrices element by element). Every CSV column is named
by :func:`column`: the quantity and its unit (``t_s``, ``x4_m``, ``x4_acc_m_s2``, ``u_N``,
``f1_hz``).

A leaf room beside :mod:`resvib.errors`: it imports nothing from resvib.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["column", "fields", "number", "rate_unit"]

_WIDTH = 92  # characters of a line before a value wraps


_UNIT_WORDS = {"Hz": "hz", "%": "percent", "²": "2", "³": "3", "^": "", "/": "_", " ": "_",
               "·": "_"}


def column(name: str, unit: str) -> str:
    """A CSV column name: the quantity, then its unit (none for a dimensionless column).

    Parameters
    ----------
    name : str
        The quantity (its JSON key), e.g. ``"rms_acceleration"``.
    unit : str
        Its unit as text (``"m/s^2"``, ``"m/s²"``, ``"rad"``, ``"Hz"``, ``"%"``, ``"N"``);
        ``""`` for a dimensionless number, a count, a flag or a label.

    Returns
    -------
    str
        ``name_unit`` with ``/`` and spaces as ``_``, powers as digits, ``Hz`` as ``hz``
        and ``%`` as ``percent``.

    Examples
    --------
    >>> column("x4_acc", "m/s^2"), column("f1", "Hz"), column("u", "N"), column("stable", "")
    ('x4_acc_m_s2', 'f1_hz', 'u_N', 'stable')
    """
    text = str(unit).strip()
    for word, replacement in _UNIT_WORDS.items():
        text = text.replace(word, replacement)
    return f"{name}_{text}" if text else name


def rate_unit(unit: str, order: int = 1) -> str:
    """The unit of a quantity's ``order``-th time derivative: ``m`` -> ``m/s``, ``m/s^2``.

    Parameters
    ----------
    unit : str
        The quantity's unit (``""`` when not known).
    order : int
        1 or more.

    Returns
    -------
    str
        ``""`` when ``unit`` is ``""``.

    Examples
    --------
    >>> rate_unit("m"), rate_unit("rad", 2), rate_unit("N")
    ('m/s', 'rad/s^2', 'N/s')
    """
    if not unit:
        return ""
    return f"{unit}/s" if order == 1 else f"{unit}/s^{order}"


def number(value, digits: int = 6) -> str:
    """A value as text: numbers to ``digits`` significant digits, recursively for lists.

    Parameters
    ----------
    value : object
        A number, a bool, None, a string or a (nested) sequence or array of them.
    digits : int
        Significant digits of a float.

    Returns
    -------
    str
    """
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if not math.isfinite(value):
            return str(value)
        text = f"{value:.{digits}g}"
        return "0" if text in ("-0", "0") else text
    if isinstance(value, complex):
        return f"{number(value.real, digits)}{'+' if value.imag >= 0 else '-'}" \
               f"{number(abs(value.imag), digits)}j"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, dict):
        return ", ".join(f"{k} {number(v, digits)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return _array(value, digits, _scale(value))
    return str(value)


def _scale(value) -> float:
    """Largest finite magnitude in a nested list of numbers (0 if none)."""
    if isinstance(value, (list, tuple)):
        return max((_scale(v) for v in value), default=0.0)
    if isinstance(value, (float, int, np.floating, np.integer)) and not isinstance(value, bool):
        return abs(float(value)) if math.isfinite(float(value)) else 0.0
    return 0.0


def _array(value, digits: int, scale: float) -> str:
    """A nested list; entries below 1e-12 of its largest one print as 0 (round-off)."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_array(v, digits, scale) for v in value) + "]"
    if isinstance(value, (float, np.floating)) and abs(value) < 1e-12 * scale:
        return "0"
    return number(value, digits)


def fields(rows: Iterable[Sequence], indent: int = 2) -> str:
    """Aligned ``label  value unit`` lines; values wrap under their column.

    Parameters
    ----------
    rows : iterable of (label, value) or (label, value, unit)
        The unit is text (e.g. ``"m/s^2"``), appended after the value.
    indent : int
        Spaces before each label.

    Returns
    -------
    str
    """
    rows = [tuple(r) for r in rows]
    width = max((len(str(r[0])) for r in rows), default=0)
    lines = []
    for row in rows:
        label, value = str(row[0]), number(row[1])
        unit = f" {row[2]}" if len(row) > 2 and row[2] and row[1] is not None else ""
        prefix = " " * indent + f"{label:<{width}}  "
        wrapped = textwrap.wrap(value + unit, width=max(20, _WIDTH - len(prefix)),
                                break_long_words=False, break_on_hyphens=False) or [""]
        lines.append(prefix + wrapped[0])
        lines += [" " * len(prefix) + part for part in wrapped[1:]]
    return "\n".join(lines)
