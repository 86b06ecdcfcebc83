"""The thesis notation of a trapezoidal profile, ``[t_acc, t_con, t_dec, t_m]``.

Each entry is ``*`` (the time computed from t_m = t_acc + t_con + t_dec, eq. 2.28; at
most one), a number of seconds, or ``<k>t<j>h``: ``k`` times the half period
t_jh = 1/(2 f_jd) of mode j (eq. 2.31). :func:`profile_from_notation` builds the profile;
:func:`profile_arrays` reads a notation with ``T`` for a varied time into arrays (a
sweep); :func:`parse_grid` reads ``START:STOP:N`` and :func:`parse_range`
``NAME=START:STOP:N``. This room imports the motion
profiles and the errors.

Examples
--------
>>> t_1h = 0.479846
>>> profile = profile_from_notation("[*,0,t1h,2]", distance=0.05, half_periods=[t_1h])
>>> round(profile.t_acc, 4), round(profile.v_max, 6)
(1.5202, 0.05)
>>> profile.position(2.0)
0.05
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .errors import ResvibError, check_memory
from .motion import TrapezoidalProfile, trapezoidal

__all__ = ["PROFILE_TIMES", "Grid", "parse_grid", "parse_grid_spec", "parse_profile_times",
           "parse_range", "parse_range_spec", "profile_arrays", "profile_from_notation"]

#: names of the four entries of the thesis notation [t_acc, t_con, t_dec, t_m]
PROFILE_TIMES = ("t_acc", "t_con", "t_dec", "t_move")
_TIME_NAMES = PROFILE_TIMES

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_HALF_PERIOD = re.compile(rf"^(?P<k>{_NUMBER})?\s*t_?\{{?(?P<j>\d+)\s*h\}}?$", re.IGNORECASE)
_PLAIN = re.compile(rf"^{_NUMBER}$")


def parse_profile_times(
    text: str, half_periods: Sequence[float] = ()
) -> tuple[float | None, float | None, float | None, float | None]:
    """Read the thesis notation ``"[t_acc, t_con, t_dec, t_m]"`` into four times.

    Each entry is ``*`` (the time to compute; at most one), a plain number of seconds,
    or ``<k>t<j>h``: ``k`` (optional, may be decimal) times the j-th half period
    ``t_jh = 1 / (2 f_jd)`` (eq. 2.31), ``j >= 1``. ``t_1h``, ``t_{1h}`` and upper case
    are accepted too; whitespace and the brackets are optional.

    Parameters
    ----------
    text : str
        The notation, e.g. ``"[*,0,2t1h,2]"`` or ``"[0.1,*,0.1,1]"``.
    half_periods : sequence of float, optional
        Half periods t_1h, t_2h, ... (s) in ascending mode order, each > 0.

    Returns
    -------
    tuple of 4 float or None
        ``(t_acc, t_con, t_dec, t_move)`` in s, ``None`` for the ``*`` entry.

    Raises
    ------
    ResvibError
        Quoting the text, if it does not have four entries, an entry cannot be read, more
        than one entry is ``*``, an entry refers to a half period that is not given (or
        to ``t0h``), or an entry is negative or not finite.

    Examples
    --------
    >>> parse_profile_times("[*, 0, 2t1h, 2]", half_periods=[0.5])
    (None, 0.0, 1.0, 2.0)
    """
    if not isinstance(text, str):
        raise ResvibError(f"text = {text!r}: must be a string like '[*,0,2t1h,2]'")
    periods = []
    for i, h in enumerate(half_periods):
        value = float(h)
        if not value > 0.0:  # inf is allowed: a mode that does not oscillate
            raise ResvibError(f"half_periods[{i}] = {h!r}: must be positive")
        periods.append(value)
    body = text.strip()
    if body.startswith("["):
        if not body.endswith("]"):
            raise ResvibError(f"text = {text!r}: '[' without a closing ']'")
        body = body[1:-1]
    elif body.endswith("]"):
        raise ResvibError(f"text = {text!r}: ']' without an opening '['")
    entries = [entry.strip() for entry in body.split(",")]
    if len(entries) != 4:
        raise ResvibError(
            f"text = {text!r}: must have 4 entries [t_acc, t_con, t_dec, t_m], found {len(entries)}"
        )
    stars = [name for name, entry in zip(_TIME_NAMES, entries, strict=True) if entry == "*"]
    if len(stars) > 1:
        raise ResvibError(
            f"text = {text!r}: at most one entry may be '*', found {len(stars)} "
            f"({', '.join(stars)})"
        )
    times: list[float | None] = []
    for name, entry in zip(_TIME_NAMES, entries, strict=True):
        times.append(None if entry == "*" else _parse_entry(text, name, entry, periods))
    return times[0], times[1], times[2], times[3]


def _parse_entry(text: str, name: str, entry: str, periods: list[float]) -> float:
    """Read one entry that is not ``*``: a number or ``<k>t<j>h``, not negative."""
    where = f"text = {text!r}: {name} entry {entry!r}"
    value = _time_value(entry, periods, where)
    if value is None:
        raise ResvibError(f"{where}: cannot be read; use '*', a number of seconds or '<k>t<j>h'")
    if value < 0.0:
        raise ResvibError(f"{where}: must not be negative")
    return value


def _time_value(entry: str, periods: Sequence[float], where: str) -> float | None:
    """A number (s) or ``<k>t<j>h`` (k times the j-th half period, s); None if neither.

    The one reader of a time in the notation, for profile entries and grid ends alike.
    """
    if _PLAIN.match(entry):
        value = float(entry)
    elif match := _HALF_PERIOD.match(entry):
        k = float(match["k"]) if match["k"] is not None else 1.0
        j = int(match["j"])
        if j < 1:
            raise ResvibError(f"{where}: half-period index must be >= 1")
        if j > len(periods):
            raise ResvibError(
                f"{where}: refers to t{j}h but only {len(periods)} half period(s) given"
            )
        if math.isinf(periods[j - 1]):
            raise ResvibError(f"{where}: mode {j} does not oscillate (overdamped or rigid), "
                              "so it has no half period")
        value = k * periods[j - 1]
    else:
        return None
    if not math.isfinite(value):
        raise ResvibError(f"{where}: must be finite")
    return value


def profile_from_notation(
    text: str, distance: float, half_periods: Sequence[float] = (), start: float = 0.0
) -> TrapezoidalProfile:
    """Build a trapezoidal profile from the thesis notation ``"[t_acc, t_con, t_dec, t_m]"``.

    Parameters
    ----------
    text : str
        The notation; see :func:`parse_profile_times`.
    distance : float
        Travel d0 (m, or rad for a joint); finite, may be negative.
    half_periods : sequence of float, optional
        Half periods t_1h, t_2h, ... (s) in ascending mode order.
    start : float, optional
        Start time of the motion (s), default 0.

    Returns
    -------
    TrapezoidalProfile

    Raises
    ------
    ResvibError
        As :func:`parse_profile_times` and :func:`trapezoidal`; the message quotes
        ``text``.

    Examples
    --------
    >>> p = profile_from_notation("[0.1,*,0.1,1]", distance=1.0)
    >>> round(p.t_con, 12)
    0.8
    """
    t_acc, t_con, t_dec, t_move = parse_profile_times(text, half_periods)
    try:
        return trapezoidal(distance, t_acc, t_con, t_dec, t_move, start=start)
    except ResvibError as error:
        raise ResvibError(f"text = {text!r}: {error}") from None


class Grid(NamedTuple):
    """N equally spaced values from START to STOP, both included, computed by the slice.

    ``Grid(a, b, n).values()`` is ``numpy.linspace(a, b, n)`` bit for bit, and
    ``values(lo, hi)`` its slice ``[lo:hi]`` without the rest: a grid of 10^7 values is
    streamed in chunks. The number of values is ``count``; ``len()`` is that of the
    3-tuple. (A ``__len__`` returning ``count`` made every ``tuple(grid)`` -- the pickling
    of each chunk sent to a worker -- preallocate ``count`` slots: 80 MB and 79 ms a chunk
    at 10^7 values, the whole slowdown of two workers at that size.)

    Attributes
    ----------
    start, stop : float
        The ends, in the unit of the quantity gridded.
    count : int
        N.

    Examples
    --------
    >>> grid = Grid(0.1, 2.0, 7)
    >>> bool((grid.values(2, 5) == np.linspace(0.1, 2.0, 7)[2:5]).all())
    True
    """

    start: float
    stop: float
    count: int

    def values(self, lo: int = 0, hi: int | None = None) -> np.ndarray:
        """Values ``lo`` to ``hi - 1`` (default all), as numpy.linspace computes them.

        Parameters
        ----------
        lo, hi : int
            The slice of the grid, 0-based, ``hi`` excluded.

        Returns
        -------
        ndarray
            In the unit of START and STOP.
        """
        n = int(self.count)
        hi = n if hi is None else min(int(hi), n)
        lo = max(0, int(lo))
        check_memory(8.0 * max(0, hi - lo), f"a grid of {hi - lo} values")
        y = np.arange(lo, max(lo, hi), dtype=float)
        div = n - 1
        delta = np.subtract(self.stop, self.start, dtype=float)
        if div > 0:
            step = delta / div
            if step == 0:
                y /= div
                y *= delta
            else:
                y *= step
        else:
            y = y * delta
        y += self.start
        if n > 1 and hi == n and y.size:
            y[-1] = self.stop
        return y


def parse_grid(spec: str, label: str = "range", form: str = "START:STOP:N",
               minimum: int = 1, increasing: bool = False, shown: str | None = None,
               half_periods: Sequence[float] | None = None) -> np.ndarray:
    """``"START:STOP:N"`` -> N equally spaced values from START to STOP, both included.

    N may be written as a whole number in any float notation (``1e7``). A grid of times
    (``half_periods`` given) may write START and STOP as the profile notation writes a
    time: a number of seconds or ``<k>t<j>h``, k times the half period t_jh
    (``0.5t1h:4t1h:50``).

    Parameters
    ----------
    spec : str
        The grid text; START and STOP in the unit of the quantity gridded.
    label, form : str
        The parameter's name and the expected form, for the error messages.
    minimum : int
        Smallest N accepted.
    increasing : bool
        Reject STOP < START.
    shown : str, optional
        The text quoted in the error messages; default ``spec``.
    half_periods : sequence of float, optional
        t_1h, t_2h, ... (s): START and STOP may then be ``<k>t<j>h`` (a grid of times);
        None: numbers only.

    Returns
    -------
    ndarray, shape (N,)
        The values, in the unit of START and STOP (s for ``<k>t<j>h`` ends).

    Raises
    ------
    ResvibError
        For a malformed text, non-finite bounds or N below ``minimum``.

    Examples
    --------
    >>> parse_grid("0.5t1h:2t1h:4", half_periods=[0.4]).tolist()
    [0.2, 0.4, 0.6000000000000001, 0.8]
    """
    lo, hi, n = _grid_parts(spec, label, form, minimum, increasing, shown, half_periods)
    check_memory(8.0 * n, f"{label} = {(spec if shown is None else shown)!r}: a grid of {n} "
                 "values")
    return np.linspace(lo, hi, n)


def _grid_parts(spec: str, label: str, form: str, minimum: int, increasing: bool,
                shown: str | None, half_periods: Sequence[float] | None = None
                ) -> tuple[float, float, int]:
    """START, STOP and N of a grid text, checked (ends ``<k>t<j>h`` with half_periods)."""
    shown = spec if shown is None else shown
    where = f"{label} = {shown!r}"
    parts = str(spec).split(":")
    if len(parts) != 3:
        raise ResvibError(f"{where}: must look like {form}")
    if half_periods is None:
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise ResvibError(f"{where}: START and STOP must be numbers") from None
    else:
        periods = [float(h) for h in half_periods]
        ends = [_time_value(part.strip(), periods, f"{where}: {end} {part.strip()!r}")
                for end, part in zip(("START", "STOP"), parts[:2], strict=True)]
        if None in ends:
            raise ResvibError(f"{where}: START and STOP must be numbers of seconds or "
                              "multiples of a half period (<k>t<j>h, e.g. 0.5t1h)")
        lo, hi = ends
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ResvibError(f"{where}: START and STOP must be finite")
    n = _whole(parts[2])
    if n is None:
        raise ResvibError(f"{where}: N = {parts[2]!r} must be a whole number") from None
    if n < minimum:
        raise ResvibError(f"{where}: N = {n} must be at least {minimum}")
    if increasing and hi < lo:
        raise ResvibError(f"{where}: STOP must not be below START")
    return lo, hi, n


def _whole(text: str) -> int | None:
    """A whole number written as an integer or a float (``10000000``, ``1e7``), or None."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        return None
    return int(value) if math.isfinite(value) and value.is_integer() else None


def parse_grid_spec(spec: str, label: str = "range", form: str = "START:STOP:N",
                    minimum: int = 1, increasing: bool = False, shown: str | None = None,
                    half_periods: Sequence[float] | None = None) -> Grid:
    """``"START:STOP:N"`` -> its :class:`Grid`, checked as :func:`parse_grid` checks it
    but not computed (a streamed sweep computes it by the chunk).

    Parameters
    ----------
    spec, label, form, minimum, increasing, shown, half_periods
        See :func:`parse_grid`.

    Returns
    -------
    Grid
        START and STOP in the unit of the quantity gridded (s for ``<k>t<j>h`` ends).
    """
    lo, hi, n = _grid_parts(spec, label, form, minimum, increasing, shown, half_periods)
    return Grid(lo, hi, n)


def parse_range(text: str, half_periods: Sequence[float] = ()) -> tuple[str, np.ndarray]:
    """``"t_dec=0.1:2:50"`` -> ("t_dec", 50 values from 0.1 to 2 including both ends).

    Parameters
    ----------
    text : str
        ``NAME=START:STOP:N`` with NAME one of :data:`PROFILE_TIMES`; START and STOP in s
        or as multiples of a half period (``t_dec=0.5t1h:4t1h:50``).
    half_periods : sequence of float, optional
        t_1h, t_2h, ... (s) for ``<k>t<j>h`` ends.

    Returns
    -------
    name : str
        The varied profile time.
    values : ndarray, shape (N,)
        Its values, s (N >= 2).

    Raises
    ------
    ResvibError
        For a malformed text or an unknown name.
    """
    name, spec = _range_parts(text)
    return name, parse_grid(spec, "--vary", "t_dec=START:STOP:N", minimum=2, shown=text,
                            half_periods=half_periods)


def parse_range_spec(text: str, half_periods: Sequence[float] = ()) -> tuple[str, Grid]:
    """``"t_dec=0.1:2:1e7"`` -> ("t_dec", its :class:`Grid`), checked as
    :func:`parse_range` checks it, not computed.

    Parameters
    ----------
    text : str
        ``NAME=START:STOP:N`` with NAME one of :data:`PROFILE_TIMES`; START and STOP in s
        or as multiples of a half period.
    half_periods : sequence of float, optional
        t_1h, t_2h, ... (s) for ``<k>t<j>h`` ends.

    Returns
    -------
    name : str
        The varied profile time.
    grid : Grid
        Its values, s (N >= 2).
    """
    name, spec = _range_parts(text)
    return name, parse_grid_spec(spec, "--vary", "t_dec=START:STOP:N", minimum=2, shown=text,
                                 half_periods=half_periods)


def _range_parts(text: str) -> tuple[str, str]:
    match = re.fullmatch(r"\s*(\w+)\s*=\s*(\S+)\s*", text)
    if not match:
        raise ResvibError(f"--vary = {text!r}: must look like t_dec=START:STOP:N")
    name, spec = match.groups()
    if name not in PROFILE_TIMES:
        raise ResvibError(f"--vary = {text!r}: {name!r} is not one of {', '.join(PROFILE_TIMES)}")
    return name, spec


def profile_arrays(notation: str, parameter: str, values: np.ndarray,
                   half_periods: Sequence[float]) -> dict[str, np.ndarray]:
    """The four profile times for every value of the varied one, as arrays.

    ``notation`` is the thesis' ``[t_acc, t_con, t_dec, t_m]`` in which the varied
    entry is written ``T`` and (at most) one other entry is ``*``.

    Parameters
    ----------
    notation : str
        The profile with its varied entry ``T``, e.g. ``"[T,0,2t1h,*]"``.
    parameter : str
        The varied time, one of :data:`PROFILE_TIMES`; must be the ``T`` entry.
    values : ndarray
        The varied time's values, s.
    half_periods : sequence of float
        t_jh of the modes, s, for the ``k tjh`` entries.

    Returns
    -------
    dict of str to ndarray
        ``t_acc``, ``t_con``, ``t_dec`` and ``t_move`` (s), each of the shape of ``values``.

    Raises
    ------
    ResvibError
        For a malformed notation, times that do not add up, or a time that comes out
        negative (zero for all but ``t_con``).
    """
    entries = notation.strip().strip("[]").split(",")
    if len(entries) != 4:
        raise ResvibError(f"--profile = {notation!r}: must have four entries")
    varied = [i for i, e in enumerate(entries) if e.strip() == "T"]
    if len(varied) != 1:
        raise ResvibError(f"--profile = {notation!r}: exactly one entry must be T (the varied)")
    index = varied[0]
    if PROFILE_TIMES[index] != parameter:
        raise ResvibError(
            f"--vary {parameter}: the T in --profile {notation!r} is {PROFILE_TIMES[index]}"
        )
    entries[index] = "0"
    fixed = parse_profile_times("[" + ",".join(entries) + "]", half_periods)
    values = np.asarray(values, dtype=float)
    missing = [name for name, v in zip(PROFILE_TIMES, fixed, strict=True)
               if v is None and name != parameter]
    # the fixed times as full arrays; the varied one is ``values``, the missing one is
    # computed below (neither is filled first)
    times = {name: values if name == parameter else None if name in missing[:1]
             else np.full(values.shape, np.nan if v is None else float(v))
             for name, v in zip(PROFILE_TIMES, fixed, strict=True)}
    if missing:
        name = missing[0]
        others = [times[n] for n in PROFILE_TIMES[:3] if n != name]
        times[name] = (times["t_move"] - sum(others)) if name != "t_move" else sum(
            times[n] for n in PROFILE_TIMES[:3])
    total = times["t_acc"] + times["t_con"] + times["t_dec"]
    if (np.abs(total - times["t_move"]) > 1e-9 * np.maximum(1, times["t_move"])).any():
        raise ResvibError(f"--profile = {notation!r}: the times do not add up to t_m")
    for name in PROFILE_TIMES:
        bad = times[name] < 0 if name == "t_con" else times[name] <= 0
        if bad.any():
            value = times[parameter][np.argmax(bad)]
            rule = "must not be negative" if name == "t_con" else "must be positive"
            raise ResvibError(f"{name} {rule}: it is {times[name][np.argmax(bad)]:.6g} s for "
                              f"{parameter} = {value:.6g} s")
    return times
