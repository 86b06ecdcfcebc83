"""Frequency-response functions as they are measured: sets of FRFs with their units.

An :class:`FRFSet` holds the FRFs of one test on one frequency axis: the complex value
of each measured point's FRF at every frequency line, in SI (an accelerance in
``(m/s^2)/N``, a mobility in ``(m/s)/N``, a receptance in ``m/N``). Its readers take what
instruments and tools write:

- text without an axis (:func:`read_frf_text`): one complex value a line, as Python or
  NumPy print them (``(-0.17-0.12j)``, parentheses optional), or two columns ``re im``;
  the axis is stated (``frequency_axis=(start, step)``, ``--frequency-axis START:STEP``);
- the Universal File Format dataset 58 (and 58b) through pyuff (:func:`read_frf_uff`),
  every FRF of the file (function type 4), with the units its records state;
- NumPy arrays (:func:`frf_from_arrays`).

Units come from the file or from the user and are never guessed: a file that states none
(text, or UFF's ``NONE``) is read only with the units the user states. NaN, a wrong
number of values, frequencies that do not rise and FRFs on different axes each get one
:class:`~resvib.errors.ResvibError` naming the file and the rule.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ResvibError
from .units import derivative_order, si_unit

__all__ = ["FRFSet", "frf_from_arrays", "read_frf_text", "read_frf_uff", "read_frfs"]

#: File extensions read as Universal File Format (the rest as text).
UFF_SUFFIXES = (".uff", ".unv")


@dataclass(frozen=True)
class FRFSet:
    """The FRFs of one test on one frequency axis, in SI.

    Attributes
    ----------
    frequency : ndarray, shape (n,)
        The frequency lines, Hz (rising).
    values : ndarray of complex, shape (points, n)
        Each measured point's FRF at every line, in :attr:`unit` (SI).
    unit : str
        The SI unit of the FRFs, a ratio such as ``(m/s^2)/N``.
    points : tuple of str
        The name of each measured point (a file's stem, or the UFF response and
        reference nodes).
    source : str
        The files read, or ``"array"``.
    notes : tuple of str
        What the readers did (a unit converted, an axis stated).
    """

    frequency: np.ndarray
    values: np.ndarray
    unit: str
    points: tuple[str, ...]
    source: str = "array"
    notes: tuple[str, ...] = field(default=())

    @property
    def derivative_order(self) -> int:
        """The order of the response the FRFs measure: 0 receptance, 1 mobility,
        2 accelerance (dimensionless)."""
        return derivative_order(self.unit, where=self.source)

    @property
    def response_unit(self) -> str:
        """The SI unit of the measured response (the ratio's numerator, e.g. ``m/s^2``)."""
        return self.unit[1:].split(")")[0] if self.unit.startswith("(") else \
            self.unit.split("/")[0]

    @property
    def input_unit(self) -> str:
        """The SI unit of the input (the ratio's denominator, e.g. ``N``)."""
        return self.unit.rsplit("/", 1)[1]


def _check_values(frequency, values, where: str) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(frequency, dtype=float)
    if f.ndim != 1 or f.size < 4:
        raise ResvibError(f"{where}: the frequency axis must be one row of at least 4 "
                          f"lines (got shape {f.shape})")
    if not np.all(np.isfinite(f)):
        raise ResvibError(f"{where}: the frequency axis holds NaN or infinite values")
    if np.any(np.diff(f) <= 0) or f[0] < 0:
        raise ResvibError(f"{where}: the frequency lines must rise from 0 Hz or more")
    try:
        h = np.asarray(values, dtype=complex)
    except (TypeError, ValueError):
        raise ResvibError(f"{where}: the FRF values are not numbers") from None
    if h.ndim == 1:
        h = h[None, :]
    if h.ndim != 2 or h.shape[1] != f.size:
        raise ResvibError(f"{where}: {h.shape[-1] if h.ndim else 0} FRF values per point "
                          f"for {f.size} frequency lines; they must be as many")
    bad = ~np.isfinite(h)
    if bad.any():
        point, line = np.argwhere(bad)[0]
        raise ResvibError(f"{where}: the FRF holds NaN or infinite values (point "
                          f"{point + 1}, line {line + 1} at {f[line]:g} Hz)")
    return f, h


def _unit(unit, where: str) -> tuple[str, float]:
    si, factor = si_unit(unit, where=where)
    if "/" not in si or not si.startswith("("):
        raise ResvibError(f"{where}: unit {unit!r} is not an FRF's ratio of a response "
                          "to an input, e.g. (m/s^2)/N")
    derivative_order(si, where=where)
    return si, factor


def frf_from_arrays(frequency, values, *, unit: str, points: Sequence[str] | None = None,
                    source: str = "array") -> FRFSet:
    """An FRF set from arrays.

    Parameters
    ----------
    frequency : array_like, shape (n,)
        The frequency lines, Hz.
    values : array_like of complex, shape (n,) or (points, n)
        The FRFs, in the units of ``unit``.
    unit : str
        Their unit, a ratio such as ``(m/s^2)/N`` or ``g/N`` (converted to SI).
    points : sequence of str, optional
        The point names (default ``point_1``, ``point_2``, ...).
    source : str
        What the values came from.

    Returns
    -------
    FRFSet

    Raises
    ------
    ResvibError
        For NaN, mismatched lengths, falling frequencies, or a unit that is not stated or
        not an FRF's.
    """
    f, h = _check_values(frequency, values, source)
    si, factor = _unit(unit, f"{source}: unit")
    names = tuple(points) if points is not None else tuple(
        f"point_{j}" for j in range(1, h.shape[0] + 1))
    if len(names) != h.shape[0]:
        raise ResvibError(f"{source}: {len(names)} point names for {h.shape[0]} FRFs")
    notes = () if factor == 1.0 else (f"{unit} converted to {si} (x {factor:g})",)
    return FRFSet(f, h * factor, si, names, source, notes)


_COMPLEX = re.compile(r"^\(?\s*([^()]+?)\s*\)?$")


def _parse_text(text: str, where: str) -> np.ndarray:
    values = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.replace(",", " ").split()
        try:
            if len(parts) == 2:
                values.append(complex(float(parts[0]), float(parts[1])))
            elif len(parts) == 1:
                body = _COMPLEX.match(parts[0])
                values.append(complex(body[1].replace("i", "j") if body else parts[0]))
            else:
                raise ValueError
        except ValueError:
            raise ResvibError(f"{where}, line {number}: {raw.strip()!r} is not one complex "
                              "value (e.g. (-0.17-0.12j)) or two columns 're im'") from None
    if not values:
        raise ResvibError(f"{where}: holds no FRF values")
    return np.array(values, dtype=complex)


def _frequency_axis(frequency_axis, n: int, where: str) -> np.ndarray:
    if frequency_axis is None:
        raise ResvibError(f"{where}: a text FRF has no frequency axis; state it "
                          "(frequency_axis=(start, step), --frequency-axis START:STEP)")
    try:
        start, step = (float(v) for v in frequency_axis)
    except (TypeError, ValueError):
        raise ResvibError(f"frequency_axis = {frequency_axis!r}: give (start, step) in "
                          "Hz") from None
    if not (np.isfinite(start) and start >= 0 and np.isfinite(step) and step > 0):
        raise ResvibError(f"frequency_axis = {frequency_axis!r}: the start must be >= 0 Hz "
                          "and the step > 0 Hz")
    return start + step * np.arange(n)


def read_frf_text(path: str | Path, *, frequency_axis, unit: str) -> FRFSet:
    """One FRF from a text file without a frequency axis.

    Parameters
    ----------
    path : str or Path
        One complex value a line (``(-0.17-0.12j)``, ``-0.17-0.12j`` or ``-0.17 -0.12``);
        ``#`` starts a comment.
    frequency_axis : (float, float)
        The first line's frequency and the line spacing, Hz.
    unit : str
        The FRF's unit (a ratio such as ``(m/s^2)/N``); a text file states none.

    Returns
    -------
    FRFSet
        One point, named by the file's stem.

    Raises
    ------
    ResvibError
        For a missing file, a line that is not a value, NaN, or no axis or unit stated.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ResvibError(f"{p}: {exc.strerror or exc}") from None
    h = _parse_text(text, str(p))
    f = _frequency_axis(frequency_axis, h.size, str(p))
    if unit is None:
        raise ResvibError(f"{p}: a text FRF states no unit; state it (unit=..., --units), "
                          "e.g. (m/s^2)/N")
    result = frf_from_arrays(f, h, unit=unit, points=(p.stem,), source=str(p))
    return FRFSet(result.frequency, result.values, result.unit, result.points, str(p),
                  result.notes + (f"frequency axis stated: {f[0]:g} Hz + k * "
                                  f"{f[1] - f[0]:g} Hz, {f.size} lines",))


def _uff_label(text) -> str | None:
    text = "" if text is None else str(text).strip()
    return None if not text or text.upper() == "NONE" else text


def read_frf_uff(path: str | Path, *, unit: str | None = None) -> FRFSet:
    """The FRFs of a Universal File Format file (datasets 58/58b, function type 4).

    Parameters
    ----------
    path : str or Path
        The UFF file, read by pyuff.
    unit : str, optional
        The FRFs' unit where the file states none (``NONE``); a file's own unit labels
        are used otherwise, and a different stated unit is refused.

    Returns
    -------
    FRFSet
        One point per FRF, named ``rsp<node><dir>/ref<node><dir>``.

    Raises
    ------
    ResvibError
        For a file pyuff cannot read, one without FRFs, FRFs on different axes, units
        neither in the file nor stated, or a stated unit that contradicts the file.
    """
    import pyuff

    p = Path(path)
    if not p.is_file():
        raise ResvibError(f"{p}: no such file")
    try:
        sets = pyuff.UFF(str(p)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on malformed files
        raise ResvibError(f"{p}: not a readable UFF file ({exc})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    frfs = [s for s in sets if s.get("type") == 58 and s.get("func_type") == 4]
    if not frfs:
        raise ResvibError(f"{p}: holds no FRF (UFF dataset 58 of function type 4)")
    frequency = np.asarray(frfs[0]["x"], dtype=float)
    values, names, labels = [], [], set()
    for k, s in enumerate(frfs, start=1):
        x = np.asarray(s["x"], dtype=float)
        if x.shape != frequency.shape or not np.allclose(x, frequency, rtol=1e-9, atol=0):
            raise ResvibError(f"{p}: FRF {k} is on another frequency axis than FRF 1")
        values.append(np.asarray(s["data"], dtype=complex))
        names.append(f"rsp{s.get('rsp_node')}{s.get('rsp_dir')}/ref{s.get('ref_node')}"
                     f"{s.get('ref_dir')}")
        top = _uff_label(s.get("ordinate_axis_units_lab"))
        bottom = _uff_label(s.get("orddenom_axis_units_lab"))
        labels.add(None if top is None or bottom is None else f"({top})/{bottom}")
    if len(labels) > 1:
        raise ResvibError(f"{p}: its FRFs state different units ({sorted(map(str, labels))})")
    stated = labels.pop()
    if stated is None and unit is None:
        raise ResvibError(f"{p}: the file states no unit (NONE); state it (unit=..., "
                          "--units), e.g. (m/s^2)/N")
    if stated is not None and unit is not None and \
            si_unit(stated, where=str(p)) != si_unit(unit, where="unit"):
        raise ResvibError(f"{p}: the file states {stated!r}, the stated unit is {unit!r}")
    result = frf_from_arrays(frequency, np.array(values), unit=stated or unit,
                             points=tuple(names), source=str(p))
    how = "from the file" if stated is not None else "as stated"
    return FRFSet(result.frequency, result.values, result.unit, result.points, str(p),
                  result.notes + (f"{len(frfs)} FRF(s) read by pyuff, units {how}",))


def read_frfs(paths: Sequence[str | Path] | str | Path, *, unit: str | None = None,
              frequency_axis=None) -> FRFSet:
    """The FRFs of several files as one set on one axis (UFF by extension, else text).

    Parameters
    ----------
    paths : path or sequence of paths
        ``.uff``/``.unv`` files are read by :func:`read_frf_uff`, the rest by
        :func:`read_frf_text`.
    unit : str, optional
        The FRFs' unit (needed for text and for UFF files that state none).
    frequency_axis : (float, float), optional
        ``(start, step)`` in Hz of the text files.

    Returns
    -------
    FRFSet

    Raises
    ------
    ResvibError
        For any file's defect, or files on different axes or in different units.
    """
    paths = [paths] if isinstance(paths, (str, Path)) else list(paths)
    if not paths:
        raise ResvibError("no FRF file given")
    sets = [read_frf_uff(p, unit=unit) if Path(p).suffix.lower() in UFF_SUFFIXES
            else read_frf_text(p, frequency_axis=frequency_axis, unit=unit) for p in paths]
    first = sets[0]
    for other in sets[1:]:
        if other.frequency.shape != first.frequency.shape or not np.allclose(
                other.frequency, first.frequency, rtol=1e-9, atol=0):
            raise ResvibError(f"{other.source}: another frequency axis than {first.source} "
                              f"({other.frequency.size} lines from {other.frequency[0]:g} Hz "
                              f"against {first.frequency.size} from {first.frequency[0]:g})")
        if other.unit != first.unit:
            raise ResvibError(f"{other.source}: unit {other.unit} against {first.unit} of "
                              f"{first.source}")
    if len(sets) == 1:
        return first
    notes = tuple(dict.fromkeys(n for s in sets for n in s.notes))
    return FRFSet(first.frequency, np.vstack([s.values for s in sets]), first.unit,
                  tuple(n for s in sets for n in s.points),
                  ", ".join(s.source for s in sets), notes)
