"""Readers of measured time histories: CSV, Klipper's raw accelerometer files, UFF 58.

Every reader returns a :class:`Recording`: uniform sample times (s) and named channels in
SI units, with what the reader did in its ``notes``. The formats:

- **CSV with units in the header**: the first column is the time, every other column a
  channel; each header cell is ``name [unit]`` or ``name (unit)`` (``time [s]``,
  ``accel_x [mm/s^2]``, ``x4 (m)``); lines before the header that start with ``#`` are
  comments. The time unit is ``s``, ``ms`` or ``us``; a channel's unit is any of
  :data:`resvib.measure.units.SI`.
- **Klipper raw accelerometer files** (``ACCELEROMETER_MEASURE``, Klipper's
  ``klippy/extras/adxl345.py``): the header ``#time,accel_x,accel_y,accel_z``, times in s,
  accelerations in mm/s^2 (Klipper's unit, stated by the format); the ``##drops=...``
  statistics line that Klipper wrote above the header from July 2020 to August 2021 is
  read into the notes (drops and overflows are lost samples, i.e. gaps).
- **UFF datasets 58 and 58b** (ASCII or binary) through pyuff: every time record
  (function type 1, or an abscissa of time) is a channel, named by its response entity
  (or its ordinate label), its unit the ordinate's unit label.
- **NumPy arrays**: :func:`recording_from_arrays`.

Units come from the file or from ``units=`` (``--units``) and are never guessed: a channel
whose file states none (UFF's ``NONE``, a CSV header without a unit) needs the user's;
where both state one they must agree. The sampling is accepted as uniform when every
sample time lies within ``uniformity`` (relative, of the step; default
:data:`UNIFORMITY`) of the uniform grid from the first to the last time, widened by the resolution
the times are written with (their rounding and that of the grid's ends; Klipper writes
microseconds). Beyond it, and
at gaps (a step over :data:`GAP` times the median step), the reader refuses the file in
one error naming the sample, or with ``resample=True`` interpolates linearly onto a
uniform grid at the median step and says so in the notes. NaN, a time that does not
increase, channels of unequal length and empty files are each one clear error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ResvibError, check_positive
from ..signals import time_grid
from .units import si_unit

__all__ = ["GAP", "Recording", "TIME_UNITS", "UNIFORMITY", "parse_units", "read_recording",
           "recording_from_arrays"]

#: Default uniformity tolerance: a sample time may lie this fraction of the step off the
#: uniform grid (dimensionless, relative to the step).
UNIFORMITY = 1e-3

#: A step longer than this many median steps is a gap (samples missing); dimensionless.
GAP = 1.5

#: The accepted units of a time column and their factor to s.
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}

#: Klipper's raw accelerometer header (klippy/extras/adxl345.py) and its unit.
_KLIPPER = ("time", "accel_x", "accel_y", "accel_z")
_KLIPPER_UNIT = "mm/s^2"
_HEADER = re.compile(r"^\s*(?P<name>.*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^)]*)\))?\s*$")


@dataclass(frozen=True, eq=False)
class Recording:
    """A measured time history: uniform sample times and named channels in SI units.

    Attributes
    ----------
    time : ndarray, shape (n,)
        Sample times, s, uniform (``time[0] + dt * arange(n)``), starting where the file
        starts.
    channels : dict of str to ndarray
        Each channel's samples, shape (n,), in its SI unit.
    units : dict of str to str
        Each channel's SI unit (``"m/s^2"``, ``"m"``, ``"rad"``, ``"N"``, ...).
    source : str
        The file read, or ``"array"``.
    notes : tuple of str
        What the reader did (units converted, times regularised, resampled, ...).
    """

    time: np.ndarray = field(repr=False)
    channels: dict = field(repr=False)
    units: dict
    source: str
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=float)
        if time.ndim != 1 or time.size < 2:
            raise ResvibError(f"{self.source}: a recording needs at least two sample times")
        for name, values in self.channels.items():
            if np.shape(values) != time.shape:
                raise ResvibError(f"{self.source}: channel {name!r} has shape "
                                  f"{np.shape(values)}, the time {time.shape}")
            if name not in self.units:
                raise ResvibError(f"{self.source}: channel {name!r} has no unit")

    @property
    def dt(self) -> float:
        """The sample step, s."""
        return float((self.time[-1] - self.time[0]) / (self.time.size - 1))

    def channel(self, name: str | None = None) -> str:
        """The name of one channel: ``name`` checked, or the only/first channel.

        Parameters
        ----------
        name : str, optional
            A channel's name; default the first channel.

        Returns
        -------
        str
            The channel's name.

        Raises
        ------
        ResvibError
            If there is no such channel.
        """
        if name is None:
            return next(iter(self.channels))
        if name not in self.channels:
            raise ResvibError(f"{self.source}: channel = {name!r}: no such channel (the "
                              f"recording has {', '.join(self.channels)})")
        return name

    def history(self):
        """The recording as a :class:`resvib.response.TimeHistory` (for CSV and plots).

        Returns
        -------
        resvib.response.TimeHistory
            The same samples (s, SI), titled by the source.
        """
        from ..response import TimeHistory

        return TimeHistory(self.time, dict(self.channels), dict(self.units),
                           title=f"recording {self.source}")

    def to_dict(self) -> dict:
        """The recording as plain lists.

        Returns
        -------
        dict
            ``source``, ``dt`` (s), ``samples``, ``units``, ``notes``, ``time`` (s) and
            ``channels`` (name -> list, SI).
        """
        return {"source": self.source, "dt": self.dt, "samples": int(self.time.size),
                "units": dict(self.units), "notes": list(self.notes),
                "time": self.time.tolist(),
                "channels": {k: np.asarray(v).tolist() for k, v in self.channels.items()}}

    def to_pandas(self):
        """The recording as a pandas DataFrame (pandas is optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s`` and each channel with its unit (``accel_x_m_s2``), one row a sample,
            s and SI units.
        """
        return self.history().to_pandas()

    def plot(self, ax=None, *, path=None):
        """Each channel against time, one panel a channel.

        Parameters
        ----------
        ax : sequence of matplotlib axes, optional
            One per channel (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes, one per channel.
        """
        return self.history().plot(ax, path=path)

    def __str__(self) -> str:
        names = ", ".join(f"{k} ({self.units[k]})" for k in self.channels)
        lines = [f"recording {self.source}: {self.time.size} samples at dt = {self.dt:.6g} s "
                 f"on [{self.time[0]:.6g}, {self.time[-1]:.6g}] s; {names}"]
        lines += [f"  note: {note}" for note in self.notes]
        return "\n".join(lines)


# ------------------------------------------------------------------ units
def parse_units(units, where: str = "units") -> dict[str, str] | str | None:
    """The ``units`` a user states: one unit for every channel, or one per channel.

    Parameters
    ----------
    units : str, dict of str to str, or None
        ``"mm/s^2"`` (every channel), ``"accel_x=mm/s^2,time=s"`` or a dict (per channel;
        ``time`` names the time column).
    where : str
        What states them, named in an error.

    Returns
    -------
    str, dict of str to str, or None
        One unit, or name -> unit.
    """
    if units is None or isinstance(units, dict):
        return units
    if not isinstance(units, str) or not units.strip():
        raise ResvibError(f"{where} = {units!r}: must be a unit (mm/s^2) or NAME=UNIT pairs "
                          "separated by commas")
    if "=" not in units:
        return units.strip()
    out = {}
    for pair in units.split(","):
        name, sep, unit = pair.partition("=")
        if not sep or not name.strip() or not unit.strip():
            raise ResvibError(f"{where} = {units!r}: {pair!r} is not NAME=UNIT")
        out[name.strip()] = unit.strip()
    return out


def _stated(units, name: str) -> str | None:
    if isinstance(units, dict):
        return units.get(name)
    return units


def _unit(source: str, name: str, in_file: str | None, units) -> tuple[str, float]:
    """(SI unit, factor) of a channel from the file's and the user's statement."""
    given = _stated(units, name)
    where = f"{source}: channel {name!r}"
    if in_file is None or not in_file.strip() or in_file.strip().upper() == "NONE":
        if given is None:
            raise ResvibError(f"{where}: the file states no unit; state it (units=, --units "
                              f"UNIT or {name}=UNIT); a unit is never guessed")
        return si_unit(given, where=f"{where}: units")
    stated = si_unit(in_file, where=where)
    if given is not None and si_unit(given, where=f"{where}: units") != stated:
        raise ResvibError(f"{where}: the file states {in_file!r}, units= says {given!r}: they "
                          "disagree (a unit stated by the file is used; units= fills in "
                          "what it leaves out)")
    return stated


def _time_factor(source: str, name: str, in_file: str | None, units) -> float:
    """Factor to s of the time column from the file's or the user's unit."""
    text = in_file if in_file and in_file.strip().upper() != "NONE" else None
    if text is None and isinstance(units, dict):
        text = units.get(name, units.get("time"))
    if text is None:
        raise ResvibError(f"{source}: the time column {name!r} states no unit; write it as "
                          f"'{name} [s]' or state it (units={{'time': 's'}}, --units time=s)")
    if text.strip() not in TIME_UNITS:
        raise ResvibError(f"{source}: the time column {name!r} has unit {text!r}; use one of "
                          + ", ".join(TIME_UNITS))
    return TIME_UNITS[text.strip()]


# ------------------------------------------------------------------ sampling
def _regular(source: str, time: np.ndarray, values: dict[str, np.ndarray],
             uniformity: float, resample: bool, resolution: float = 0.0):
    """(uniform time, values, notes): the rule of the module docstring."""
    n = time.size
    if n < 2:
        raise ResvibError(f"{source}: {n} sample{'s' if n != 1 else ''}; a recording needs "
                          "at least two")
    uniformity = check_positive("uniformity", uniformity)
    for name, v in {"time": time, **values}.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            i = int(bad[0])
            raise ResvibError(f"{source}: {name} is {v[i]} at sample {i} (t = {time[i]:.9g} s"
                              f"{'' if name != 'time' else ' read'}); every value must be a "
                              "finite number")
    steps = np.diff(time)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise ResvibError(f"{source}: the time does not increase at sample {i} (t = "
                          f"{time[i]:.9g} s after {time[i - 1]:.9g} s); the time column must "
                          "increase strictly")
    median = float(np.median(steps))
    gaps = np.flatnonzero(steps > GAP * median)
    dt = (time[-1] - time[0]) / (n - 1)
    uniform = time_grid(time[-1], dt, time[0], bytes_per_sample=8.0 * (1 + len(values)))[:n]
    off = np.abs(time - uniform)
    tolerance = uniformity * dt + resolution
    how = (f"the sampling must be uniform within uniformity = {uniformity:g} of the step"
           + (f" (plus the {resolution:g} s the times are written to)" if resolution
              else "") + "; resample=True (--resample) interpolates onto a uniform grid")
    if not resample:
        if gaps.size:
            i = int(gaps[0])
            missing = round(steps[i] / median) - 1
            raise ResvibError(f"{source}: a gap after sample {i} (t = {time[i]:.9g} s to "
                              f"{time[i + 1]:.9g} s, {steps[i] / median:.3g} median steps of "
                              f"{median:.6g} s: about {missing} sample"
                              f"{'s' if missing != 1 else ''} missing); {how}")
        if off.max() > tolerance:
            i = int(np.flatnonzero(off > tolerance)[0])
            raise ResvibError(f"{source}: sample {i} (t = {time[i]:.9g} s) lies "
                              f"{off[i] / dt:.3g} of the step {dt:.6g} s off the uniform grid; "
                              f"{how}")
        notes = []
        if off.max() > 1e-9 * dt + resolution:  # more than the file's own rounding
            notes.append(f"sample times up to {off.max() / dt:.2g} of the step off a uniform "
                         f"grid (within uniformity = {uniformity:g}): read as uniform at dt "
                         f"= {dt:.9g} s")
        return uniform, values, notes
    if not gaps.size and off.max() <= tolerance:
        return uniform, values, [
            "resample: the samples were already uniform; kept as read"]
    grid = time_grid(time[-1], median, time[0], bytes_per_sample=8.0 * (1 + len(values)))
    count = grid.size
    note = (f"resampled: {n} samples (steps {steps.min():.6g} to {steps.max():.6g} s) "
            f"interpolated linearly onto {count} uniform samples at dt = {median:.9g} s "
            "(the median step)")
    if gaps.size:
        i = int(gaps[np.argmax(steps[gaps])])
        note += (f"; {gaps.size} gap{'s' if gaps.size != 1 else ''} bridged, the longest "
                 f"{steps[i]:.6g} s after t = {time[i]:.9g} s")
    return grid, {k: np.interp(grid, time, v) for k, v in values.items()}, [note]


def _select(source: str, values: dict, channels) -> dict:
    if channels is None:
        return values
    names = [channels] if isinstance(channels, str) else list(channels)
    missing = [c for c in names if c not in values]
    if missing or not names:
        raise ResvibError(f"{source}: channels = {names!r}: no channel {missing[0]!r} (the "
                          f"file has {', '.join(values)})" if missing else
                          f"{source}: channels = []: name at least one channel")
    return {c: values[c] for c in names}


def _build(source, time, raw, file_units, units, channels, uniformity, resample,
           resolution=0.0, notes=()) -> Recording:
    if isinstance(units, dict):
        unknown = sorted(set(units) - set(raw) - {"time"})
        if unknown:
            raise ResvibError(f"{source}: units names {unknown[0]!r}, not a channel (the "
                              f"channels are {', '.join(raw)})")
    raw = _select(source, raw, channels)
    si, out_units, converted = {}, {}, []
    for name, values in raw.items():
        unit, factor = _unit(source, name, file_units.get(name), units)
        si[name] = np.asarray(values, dtype=float) * factor
        out_units[name] = unit
        if factor != 1.0:
            converted.append(f"{name} from {file_units.get(name) or _stated(units, name)}")
    notes = list(notes)
    if converted:
        notes.append("converted to SI: " + ", ".join(converted))
    grid, si, said = _regular(source, np.asarray(time, dtype=float), si, uniformity,
                              resample, resolution)
    return Recording(grid, si, out_units, source, tuple(notes + said))


# ------------------------------------------------------------------ the formats
def recording_from_arrays(time, values, *, units, names=None, source: str = "array",
                          uniformity: float = UNIFORMITY, resample: bool = False) -> Recording:
    """A recording from NumPy arrays, checked as a file is.

    Parameters
    ----------
    time : array_like, shape (n,)
        Sample times, s.
    values : dict of str to array_like, or array_like of shape (n,) or (n, k)
        The channels (a dict by name; an array's columns are named by ``names``, else
        ``channel_1``, ``channel_2``, ...), in the units ``units`` states.
    units : str or dict of str to str
        The unit of every channel, or of each by name (converted to SI).
    names : sequence of str, optional
        The names of an array's columns.
    source : str
        What the arrays are, for the messages and the notes.
    uniformity : float
        Relative tolerance of the uniform sampling (dimensionless, of the step).
    resample : bool
        Interpolate non-uniform samples onto a uniform grid instead of refusing them.

    Returns
    -------
    Recording
        In SI units, uniformly sampled.

    Raises
    ------
    ResvibError
        For a missing unit, channels of another length than the time, NaN, a time that
        does not increase, gaps or sampling beyond ``uniformity``.
    """
    time = np.asarray(time, dtype=float)
    if time.ndim != 1:
        raise ResvibError(f"{source}: time has shape {time.shape}; it must be one-dimensional")
    if isinstance(values, dict):
        raw = {str(k): np.asarray(v, dtype=float) for k, v in values.items()}
    else:
        array = np.asarray(values, dtype=float)
        array = array[:, None] if array.ndim == 1 else array
        if array.ndim != 2:
            raise ResvibError(f"{source}: values has shape {array.shape}; it must be (n,) or "
                              "(n, k)")
        labels = list(names) if names is not None else [f"channel_{j + 1}"
                                                         for j in range(array.shape[1])]
        if len(labels) != array.shape[1]:
            raise ResvibError(f"{source}: names has {len(labels)} entries for "
                              f"{array.shape[1]} columns")
        raw = {label: array[:, j] for j, label in enumerate(labels)}
    if not raw:
        raise ResvibError(f"{source}: no channels")
    for name, v in raw.items():
        if v.shape != time.shape:
            raise ResvibError(f"{source}: channel {name!r} has {v.size} values, the time "
                              f"{time.size}; every channel needs one value per sample time")
    return _build(source, time, raw, {}, parse_units(units), None, uniformity, resample)


def read_recording(path, *, units=None, channels=None, uniformity: float = UNIFORMITY,
                   resample: bool = False) -> Recording:
    """Read a time history: CSV with units in the header, Klipper raw or UFF 58/58b.

    The format is told by the content: a first line ``-1`` is UFF, a header
    ``#time,accel_x,accel_y,accel_z`` (after Klipper's optional ``##`` statistics line)
    Klipper's, anything else CSV (see the module docstring for each).

    Parameters
    ----------
    path : str or Path
        The file.
    units : str or dict of str to str, optional
        Units the file does not state: one for every channel (``"mm/s^2"``), or per
        channel (``{"accel_x": "g"}``, ``"accel_x=g,time=s"``).
    channels : str or sequence of str, optional
        Read only these channels (default all).
    uniformity : float
        Relative tolerance of the uniform sampling (dimensionless, of the step).
    resample : bool
        Interpolate non-uniform or gapped samples onto a uniform grid (said in the
        notes) instead of refusing them.

    Returns
    -------
    Recording
        In SI units, uniformly sampled, ``source`` the file's name.

    Raises
    ------
    ResvibError
        One clear error per defect: a missing file, an empty one, a missing or unknown
        unit, NaN, a time that does not increase, channels of unequal length, gaps or
        sampling beyond ``uniformity`` (without ``resample``).
    """
    path = Path(path)
    source = str(path)
    units = parse_units(units)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ResvibError(f"{source}: no such file") from None
    except IsADirectoryError:
        raise ResvibError(f"{source}: is a folder, not a recording") from None
    except OSError as exc:
        raise ResvibError(f"{source}: cannot be read ({exc.strerror or exc})") from None
    if not data.strip():
        raise ResvibError(f"{source}: the file is empty")
    if data.lstrip().split(b"\n", 1)[0].strip() == b"-1":
        return _read_uff(path, source, units, channels, uniformity, resample)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ResvibError(f"{source}: not a text file (CSV or Klipper), nor UFF") from None
    lines = [line.strip() for line in text.splitlines()]
    lines = [line for line in lines if line]
    notes = []
    if lines[0].startswith("##"):
        notes.append(f"Klipper statistics: {lines[0][2:].strip()}")
        lines = lines[1:]
    if lines and [c.strip() for c in lines[0].lstrip("#").split(",")] == list(_KLIPPER) \
            and lines[0].startswith("#"):
        return _read_klipper(source, lines, notes, units, channels, uniformity, resample)
    if notes:
        raise ResvibError(f"{source}: a Klipper statistics line (##) without Klipper's "
                          "header #time,accel_x,accel_y,accel_z")
    while lines and lines[0].startswith("#"):
        lines = lines[1:]
    if not lines:
        raise ResvibError(f"{source}: the file holds only comments")
    names, file_units = [], {}
    for cell in lines[0].split(","):
        match = _HEADER.match(cell)
        name = match["name"]
        unit = match["b"] if match["b"] is not None else match["p"]
        if not name:
            raise ResvibError(f"{source}: header cell {cell!r} has no name")
        if name in file_units:
            raise ResvibError(f"{source}: the header names {name!r} twice")
        names.append(name)
        file_units[name] = unit.strip() if unit is not None else None
    if len(names) < 2:
        raise ResvibError(f"{source}: the header {lines[0]!r} has no channel; a CSV needs a "
                          "time column and at least one channel (time [s],accel_x [m/s^2])")
    columns, resolution = _columns(source, lines[1:], names, first_line=_first_data(text))
    factor = _time_factor(source, names[0], file_units.pop(names[0]), units)
    return _build(source, columns[0] * factor,
                  dict(zip(names[1:], columns[1:], strict=True)), file_units,
                  units, channels, uniformity, resample, resolution * factor, notes)


def _first_data(text: str) -> int:
    """The 1-based line number of the first data line of a CSV (after the header)."""
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.strip().startswith("#"):
            return number + 1
    return 1


def _columns(source: str, rows: list[str], names: list[str], first_line: int):
    """(columns as float arrays, resolution of the time column in its unit)."""
    if not rows:
        raise ResvibError(f"{source}: a header but no samples")
    cells = [row.split(",") for row in rows]
    for i, row in enumerate(cells):
        if len(row) != len(names):
            short = len(row) < len(names)
            raise ResvibError(
                f"{source}: line {first_line + i} has {len(row)} values for {len(names)} "
                f"columns ({', '.join(names)})" + ("; a channel ends early: every channel "
                                                   "needs one value per sample time"
                                                   if short else ""))
    columns = []
    for j, name in enumerate(names):
        texts = [row[j].strip() for row in cells]
        try:
            columns.append(np.array(texts, dtype=float))
        except ValueError:
            for i, cell in enumerate(texts):
                try:
                    float(cell)
                except ValueError:
                    what = "is empty" if not cell else f"= {cell!r} is not a number"
                    raise ResvibError(f"{source}: line {first_line + i}, column {name!r} "
                                      f"{what}; every channel needs one number per sample "
                                      "time") from None
    decimals = [len(t.partition(".")[2]) for t in (row[0].strip() for row in cells)
                if "e" not in t.lower()]
    resolution = 10.0 ** -max(decimals) if decimals and len(decimals) == len(cells) else 0.0
    return columns, resolution


def _read_klipper(source, lines, notes, units, channels, uniformity, resample) -> Recording:
    header, rows = lines[0], [line for line in lines[1:] if not line.startswith("#")]
    names = [c.strip() for c in header.lstrip("#").split(",")]
    columns, resolution = _columns(source, rows, names, first_line=len(lines) - len(rows) + 1)
    for stat in ("drops", "overflows"):
        match = re.search(rf"{stat}=(\d+)", notes[0]) if notes else None
        if match and int(match[1]):
            notes.append(f"Klipper reports {stat}={match[1]}: samples were lost")
    notes.append(f"Klipper raw accelerometer file: accelerations in {_KLIPPER_UNIT} by "
                 "Klipper's format")
    file_units = {name: _KLIPPER_UNIT for name in names[1:]}
    return _build(source, columns[0], dict(zip(names[1:], columns[1:], strict=True)),
                  file_units, units, channels, uniformity, resample, resolution, notes)


def _read_uff(path, source, units, channels, uniformity, resample) -> Recording:
    try:
        import pyuff
    except ImportError:
        raise ResvibError(f"{source}: reading UFF needs pyuff, which is not installed "
                          '(pip install "resvib[measure]")') from None
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises anything on a malformed file
        raise ResvibError(f"{source}: not a readable UFF file ({type(exc).__name__}: "
                          f"{exc})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    if not sets:
        raise ResvibError(f"{source}: not a readable UFF file (no complete dataset: each "
                          "starts and ends with a line -1)")
    records = [s for s in sets if s.get("type") == 58 and (
        s.get("func_type") == 1 or s.get("abscissa_spec_data_type") == 17)]
    if not records:
        kinds = sorted({str(s.get("type")) for s in sets})
        raise ResvibError(f"{source}: no time record (UFF dataset 58 of function type 1, or "
                          f"of a time abscissa); the file holds datasets {', '.join(kinds)}")
    first = records[0]
    raw, file_units, notes = {}, {}, []
    for k, record in enumerate(records):
        data = np.asarray(record["data"])
        if np.iscomplexobj(data):
            raise ResvibError(f"{source}: record {k + 1} holds complex values; a time "
                              "history is real")
        x = np.asarray(record["x"], dtype=float)
        if x.shape != np.asarray(first["x"]).shape or not np.array_equal(x, first["x"]):
            raise ResvibError(f"{source}: record {k + 1} has other sample times than record "
                              "1; the channels of one recording share their times")
        name = next((str(record.get(key, "")).strip() for key in ("rsp_ent_name",
                                                                  "ordinate_axis_lab")
                     if str(record.get(key, "NONE")).strip() not in ("", "NONE")),
                    f"channel_{k + 1}")
        if name in raw:
            name = f"{name}:{record.get('rsp_node', 0)}:{record.get('rsp_dir', 0)}"
        if name in raw:
            name = f"{name}#{k + 1}"
        raw[name] = data.astype(float)
        file_units[name] = str(record.get("ordinate_axis_units_lab", "")).strip()
    time_unit = str(first.get("abscissa_axis_units_lab", "")).strip()
    factor = _time_factor(source, "time", time_unit, units)
    notes.append(f"UFF: {len(records)} time record{'s' if len(records) != 1 else ''}"
                 + (f" of {len(sets)} datasets" if len(sets) != len(records) else ""))
    return _build(source, np.asarray(first["x"], dtype=float) * factor, raw, file_units,
                  units, channels, uniformity, resample, 0.0, notes)
