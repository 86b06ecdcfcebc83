"""Errors raised by resvib.

Every error that a user can cause is a :class:`ResvibError`, a ``ValueError``
whose message names the parameter, its value and the rule that it broke. A result that
double precision cannot resolve to the digits printed is computed anyway and flagged
with a :class:`ResvibWarning` (``warnings.warn``) that says by how much it may be off.
"""

from __future__ import annotations

import functools
import sys

__all__ = ["LARGEST", "MAX_COUNT", "MEMORY_FRACTION", "ResvibError", "ResvibWarning",
           "check_count", "check_finite", "check_gains", "check_keys", "check_memory",
           "check_nonnegative", "check_positive", "check_record", "check_time",
           "format_bytes", "memory_limit", "memory_limits", "record_keys", "TIME_LIMIT",
           "time_limits"]

#: Largest magnitude of an input number: beyond it squares and products overflow
#: (a distance or an angle of 1e308 is garbage, not a move). Dimensionless.
LARGEST = 1e100

#: Default share of the machine's physical memory one computation may hold
#: (``RESVIB_MEMORY_LIMIT`` overrides it: bytes, or with a K/M/G/T suffix). Dimensionless.
MEMORY_FRACTION = 0.5


class ResvibError(ValueError):
    """Bad input to resvib: the message names the parameter, value and rule."""


class ResvibWarning(UserWarning):
    """A number resvib computed but cannot vouch for to the digits it prints.

    The message names the number, says by about how much it may be off and why; the
    computation goes on (the command line prints it as one ``resvib: warning:`` line).
    """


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
    if type(value) is float and -LARGEST <= value <= LARGEST:  # the common case, same rule
        return value
    if isinstance(value, bool) or _is_numpy(value, "bool_"):
        raise ResvibError(f"{name} = {value!r}: must be a number, not a boolean")
    try:
        number = float(value)
    except OverflowError:
        raise ResvibError(f"{name} = {_short(value)}: is too large (at most {LARGEST:g} in "
                          "magnitude)") from None
    except (TypeError, ValueError):
        raise ResvibError(f"{name} = {_short(value)}: must be a number") from None
    if number != number or number in (float("inf"), float("-inf")):
        raise ResvibError(f"{name} = {value!r}: must be finite")
    if abs(number) > LARGEST:
        raise ResvibError(f"{name} = {value!r}: is too large (at most {LARGEST:g} in "
                          "magnitude)")
    return number


def _is_numpy(value, kind: str) -> bool:
    """Whether ``value`` is a NumPy scalar of ``kind`` (``bool_``, ``integer``); NumPy is
    not imported for it (without NumPy loaded no value can be one), so that the command
    line's start-up (``resvib --version``) does not load it."""
    numpy = sys.modules.get("numpy")
    return numpy is not None and isinstance(value, getattr(numpy, kind))


def _short(value) -> str:
    """repr of ``value``, shortened (a 400-digit integer prints as its first digits)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"


def memory_limits() -> list[tuple[int, str]]:
    """Every limit on the memory one computation may hold, bytes, with how to change it.

    ``RESVIB_MEMORY_LIMIT`` if set (bytes, or with a K/M/G/T suffix), else a share
    :data:`MEMORY_FRACTION` of the RAM; and always the limits the process really has: the
    address-space limit (``ulimit -v``, less what the process has mapped already) and the
    cgroup's ``memory.max`` (or ``memory.limit_in_bytes``), less what the cgroup uses.

    Returns
    -------
    list of (int, str)
        (bytes, the limit's name and how to change it).

    Raises
    ------
    ResvibError
        For an unreadable ``RESVIB_MEMORY_LIMIT``.
    """
    import os

    out = []
    text = os.environ.get("RESVIB_MEMORY_LIMIT", "").strip()
    if text:
        scale = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
        factor = scale.get(text[-1].upper(), 1)
        try:
            value = float(text[:-1] if factor > 1 else text) * factor
        except ValueError:
            value = -1.0
        if not value > 0 or value != value or value == float("inf"):
            raise ResvibError(f"RESVIB_MEMORY_LIMIT = {text!r}: must be a positive number of "
                              "bytes, optionally with K, M, G or T")
        out.append((int(value), f"RESVIB_MEMORY_LIMIT = {text}; set it to change the limit"))
    else:
        out.append((int(MEMORY_FRACTION * _physical_memory()),
                    f"{MEMORY_FRACTION:g} of the RAM; set RESVIB_MEMORY_LIMIT to change it"))
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY:
            out.append((max(0, soft - _mapped()), "the address-space limit RLIMIT_AS "
                        f"({format_bytes(soft)}; raise it with ulimit -v)"))
    except (ImportError, OSError, ValueError):
        pass
    cgroup = _cgroup_memory()
    if cgroup is not None:
        out.append(cgroup)
    return out


def memory_limit() -> int:
    """Bytes one computation may hold: the smallest of :func:`memory_limits`.

    Returns
    -------
    int
        Bytes.

    Raises
    ------
    ResvibError
        For an unreadable ``RESVIB_MEMORY_LIMIT``.
    """
    return min(value for value, _ in memory_limits())


def _mapped() -> int:
    """Bytes of address space the process has mapped (0 where it cannot be read)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as statm:
            import os

            return int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        return 0


@functools.cache
def _cgroup_files():
    """(limit file, usage file) of the process's cgroup memory controller (v2 memory.max,
    v1 memory.limit_in_bytes), or None: found once per process (its cgroup stays), read
    at every admission."""
    from pathlib import Path

    try:
        lines = Path("/proc/self/cgroup").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        v2 = parts[0] == "0" and parts[1] == ""
        if not v2 and "memory" not in parts[1].split(","):
            continue
        root = Path("/sys/fs/cgroup") if v2 else Path("/sys/fs/cgroup/memory")
        for folder in (root / parts[2].lstrip("/"), root):
            limit_file = folder / ("memory.max" if v2 else "memory.limit_in_bytes")
            if limit_file.is_file():
                return limit_file, folder / ("memory.current" if v2
                                             else "memory.usage_in_bytes")
    return None


def _cgroup_memory() -> tuple[int, str] | None:
    """(bytes left, name) of the cgroup's memory limit (v2 memory.max, v1
    memory.limit_in_bytes), or None without one."""
    files = _cgroup_files()
    if files is None:
        return None
    limit_file, used_file = files
    try:
        text = limit_file.read_text().strip()
    except OSError:
        return None
    if text == "max" or not text.isdigit() or int(text) >= 2**60:
        return None
    try:
        used = int(used_file.read_text().strip())
    except (OSError, ValueError):
        used = 0
    return (max(0, int(text) - used), f"the cgroup's {limit_file.name} "
            f"({format_bytes(int(text))}; {limit_file})")


@functools.lru_cache(maxsize=1)
def _physical_memory() -> int:
    """The machine's RAM, bytes (8 GB where it cannot be read); read once, it is fixed."""
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def check_memory(nbytes: float, what: str) -> None:
    """Refuse a computation whose peak memory estimate exceeds :func:`memory_limit`.

    Parameters
    ----------
    nbytes : float
        The estimate of what will be held at once, bytes.
    what : str
        What is allocated, for the message (e.g. "the time history: 1e9 samples x 8 states").

    Raises
    ------
    ResvibError
        With the estimate and the limit that binds (named, with how to change it).
    """
    limit, name = min(memory_limits())
    if not nbytes <= limit:
        raise ResvibError(f"{what}: needs about {format_bytes(nbytes)}, more than the limit "
                          f"of {format_bytes(limit)} ({name})")


def format_bytes(value: float) -> str:
    """A number of bytes for a message: ``65 TB``, ``1.2 GB``, ``512 B``.

    Parameters
    ----------
    value : float
        Bytes.

    Returns
    -------
    str
    """
    for unit, size in (("PB", 2**50), ("TB", 2**40), ("GB", 2**30), ("MB", 2**20),
                       ("kB", 2**10)):
        if value >= size:
            return f"{value / size:.3g} {unit}"
    return f"{value:.0f} B"


#: Default longest computation admitted, s (one day; ``RESVIB_TIME_LIMIT`` overrides it).
TIME_LIMIT = 86400.0


def time_limits() -> list[tuple[float, str]]:
    """Every limit on how long one computation may run, s, with how to change it.

    ``RESVIB_TIME_LIMIT`` if set (seconds, or with an s/m/h/d suffix), else
    :data:`TIME_LIMIT`; and the CPU-time limit ``RLIMIT_CPU`` (``ulimit -t``) less the CPU
    time used already.

    Returns
    -------
    list of (float, str)
        (s, the limit's name and how to change it).

    Raises
    ------
    ResvibError
        For an unreadable ``RESVIB_TIME_LIMIT``.
    """
    import os

    text = os.environ.get("RESVIB_TIME_LIMIT", "").strip()
    if text:
        scale = {"S": 1.0, "M": 60.0, "H": 3600.0, "D": 86400.0}
        factor = scale.get(text[-1].upper(), 0.0)
        try:
            value = float(text[:-1] if factor else text) * (factor or 1.0)
        except ValueError:
            value = -1.0
        if not value > 0 or value != value or value == float("inf"):
            raise ResvibError(f"RESVIB_TIME_LIMIT = {text!r}: must be a positive number of "
                              "seconds, optionally with s, m, h or d")
        out = [(value, f"RESVIB_TIME_LIMIT = {text}; set it to change the limit")]
    else:
        out = [(TIME_LIMIT, "one day by default; set RESVIB_TIME_LIMIT to change it")]
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_CPU)[0]
        if soft != resource.RLIM_INFINITY:
            used = resource.getrusage(resource.RUSAGE_SELF)
            out.append((max(0.0, soft - used.ru_utime - used.ru_stime),
                        f"the CPU-time limit RLIMIT_CPU ({soft} s; raise it with ulimit -t)"))
    except (ImportError, OSError, ValueError):
        pass
    return out


def check_time(seconds: float, what: str) -> None:
    """Refuse a computation whose estimated run time (a lower bound) exceeds the limit.

    Parameters
    ----------
    seconds : float
        The estimate, s (a lower bound: what is refused could not finish in time).
    what : str
        What is computed, for the message.

    Raises
    ------
    ResvibError
        With the estimate and the limit that binds.
    """
    limit, name = min(time_limits())
    if not seconds <= limit:
        raise ResvibError(f"{what}: takes at least {_duration(seconds)}, more than the limit "
                          f"of {_duration(limit)} ({name})")


def _duration(seconds: float) -> str:
    for unit, size in (("d", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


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
    if number < 1.0 / LARGEST:
        raise ResvibError(f"{name} = {value!r}: is too small (at least {1.0 / LARGEST:g}; "
                          "its powers underflow)")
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
    if isinstance(value, bool) or not (isinstance(value, int) or _is_numpy(value, "integer")):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ResvibError(f"{name} = {value!r}: must be a whole number >= 1")
    if value < 1:
        raise ResvibError(f"{name} = {value}: must be at least 1")
    if value > MAX_COUNT:
        digits = str(int(value))
        shown = digits if len(digits) <= 20 else f"{digits[0]}.{digits[1:6]}e+{len(digits) - 1}"
        raise ResvibError(f"{name} = {shown}: must be at most 2^53 = {MAX_COUNT} (the largest "
                          "count a float holds exactly)")
    return int(value)


#: The largest count :func:`check_count` accepts: 2^53, the largest integer below which
#: every integer is a float (dimensionless); any memory estimate of more is refused anyway.
MAX_COUNT = 2**53


def check_keys(value, allowed, required, where: str) -> None:
    """The one check of a table's keys: a mapping with no key outside ``allowed`` and every
    key of ``required`` (a model file's table and a record given as a dict alike).

    Parameters
    ----------
    value : object
        The table (must be a mapping).
    allowed, required : iterable of str
        Its allowed keys and the keys it must have.
    where : str
        The table as the message names it (``[beam.masses #2]``, ``masses[1]``).

    Raises
    ------
    ResvibError
        ``{where} = {value}: must be a table with ...``, ``unknown key {key} in {where}
        (allowed: ...)`` (the first unknown key as written) or ``{where} is missing the key
        {key}``.
    """
    from collections.abc import Mapping

    allowed = tuple(allowed)
    if not isinstance(value, Mapping):
        raise ResvibError(f"{where} = {_short(value)}: must be a table with the keys "
                          f"{', '.join(sorted(allowed))}")
    for key in value:
        if key not in allowed:
            raise ResvibError(f"unknown key {key!r} in {where} (allowed: "
                              f"{', '.join(sorted(allowed))})")
    for key in required:
        if key not in value:
            raise ResvibError(f"{where} is missing the key {key!r}")


def record_keys(cls) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(allowed, required) keys of a record type: its fields, and those without a default.

    Parameters
    ----------
    cls : dataclass type
        The record type.

    Returns
    -------
    allowed, required : tuple of str
    """
    import dataclasses

    fields = dataclasses.fields(cls)
    return (tuple(f.name for f in fields),
            tuple(f.name for f in fields if f.default is dataclasses.MISSING
                  and f.default_factory is dataclasses.MISSING))


def check_record(cls, value, label: str):
    """``value`` as a ``cls`` record: itself, or ``cls(**value)`` for a mapping whose keys
    pass :func:`check_keys`.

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
    if isinstance(value, cls):
        return value
    check_keys(value, *record_keys(cls), label)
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
