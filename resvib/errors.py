"""Errors raised by resvib.

Every error that a user can cause is a :class:`ResvibError`, a ``ValueError``
whose message names the parameter, its value and the rule that it broke.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ResvibError", "check_count", "check_finite", "check_gains", "check_nonnegative",
           "check_positive", "check_record"]


class ResvibError(ValueError):
    """Bad input to resvib: the message names the parameter, value and rule."""


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a finite number.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
        The value, in any unit.

    Returns
    -------
    float
        As a float, in the unit of ``value``.
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ResvibError(f"{name} = {value!r}: must be a number") from None
    if number != number or number in (float("inf"), float("-inf")):
        raise ResvibError(f"{name} = {value!r}: must be finite")
    return number


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not finite and > 0.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
        The value, in any unit.

    Returns
    -------
    float
        As a float, in the unit of ``value``.
    """
    number = check_finite(name, value)
    if number <= 0.0:
        raise ResvibError(f"{name} = {value!r}: must be positive")
    return number


def check_nonnegative(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not finite and >= 0.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
        The value, in any unit.

    Returns
    -------
    float
        As a float, in the unit of ``value``.
    """
    number = check_finite(name, value)
    if number < 0.0:
        raise ResvibError(f"{name} = {value!r}: must not be negative")
    return number


def check_count(name: str, value) -> int:
    """Return ``value`` as an int, or raise if it is not a whole number >= 1.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : int
        The count (an integral float is accepted).

    Returns
    -------
    int
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ResvibError(f"{name} = {value!r}: must be a whole number >= 1")
    if value < 1:
        raise ResvibError(f"{name} = {value}: must be at least 1")
    return int(value)


def check_record(cls, value, label: str):
    """``value`` as a ``cls`` record: itself, or ``cls(**value)`` for a mapping.

    Parameters
    ----------
    cls : dataclass type
        The record type (e.g. a lumped mass), whose fields are the allowed keys.
    value : cls or mapping
        The record or its keys.
    label : str
        Where it sits, for the message (e.g. ``"masses[2]"``).

    Returns
    -------
    cls

    Raises
    ------
    ResvibError
        For a key the record does not have, a missing one, or another type.
    """
    import dataclasses
    from collections.abc import Mapping

    if isinstance(value, cls):
        return value
    keys = [f.name for f in dataclasses.fields(cls)]
    if not isinstance(value, Mapping):
        raise ResvibError(f"{label} = {value!r}: must be a table with {', '.join(keys)}")
    unknown = sorted(set(value) - set(keys))
    if unknown:
        raise ResvibError(f"{label}: unknown key {unknown[0]!r} (allowed: {', '.join(keys)})")
    required = [f.name for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    for key in required:
        if key not in value:
            raise ResvibError(f"{label}: is missing the key {key!r}")
    return cls(**value)


def check_gains(gains) -> tuple[float, float, float]:
    """(Kp, Ki, Kd) as floats from three numbers or the text ``"KP,KI,KD"``.

    Parameters
    ----------
    gains : sequence of 3 float or str
        The PID gains (units of the loop).

    Returns
    -------
    tuple of 3 float
        (Kp, Ki, Kd), in the units of the loop.

    Raises
    ------
    ResvibError
        Unless ``gains`` is three finite numbers.
    """
    if isinstance(gains, str):
        parts = gains.split(",")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if len(parts) != 3 or len(values) != 3:
            raise ResvibError(f"gains = {gains!r}: must be three numbers KP,KI,KD")
        gains = values
    try:
        count = len(gains)
    except TypeError:
        count = -1
    if isinstance(gains, bytes) or count != 3:
        raise ResvibError(f"gains = {gains!r}: must be three numbers (Kp, Ki, Kd)")
    return tuple(check_finite(name, g) for name, g in zip(("Kp", "Ki", "Kd"), gains,
                                                          strict=True))
