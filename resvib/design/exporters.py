"""Exporters of a designed move to a motion controller: setpoint tables (CSV, JSON), a
JSON description that rebuilds the move exactly, Klipper's ``[input_shaper]`` section and
Marlin's ``M593``.

:func:`export` writes one row of a design table (:func:`resvib.design.design`) in the
format its file's extension names (:data:`EXPORT_FORMATS`), atomically
(:mod:`resvib.files`):

- ``.csv``: the setpoint table at ``rate`` (Hz, default 1000): ``t_s`` and per driven
  input its position, velocity, acceleration and jerk, sampled exactly from the
  piecewise polynomial (:func:`setpoint_table`); the jerk cell is blank where an
  acceleration jump (an impulsive jerk) lies in the sample's interval [t_k, t_k+1);
- ``.json``: the move's description (:func:`describe`: the profile kind, its times,
  the impulse train of a shaped row, every input's travel) and the same setpoint table;
  :func:`read_move` rebuilds the profile exactly (``resvib move --profile-file``);
- ``.cfg``: Klipper's ``[input_shaper]`` section (:func:`klipper_section`) for a row
  shaped by one ZV, MZV, ZVD, EI, 2-hump or 3-hump EI shaper;
- ``.gcode``: Marlin's ``M593`` (:func:`marlin_gcode`), which implements ZV only.

Which row: ``method`` names it; without it, the default row (:func:`default_row`) is
the table's recommendation (:mod:`resvib.design.recommendation`: for the table's goal,
by default the quietest row within the band that is no longer than the thesis rule).

Klipper's EI, 2-hump and 3-hump EI shapers are curve fits in the damping ratio with the
vibration tolerance fixed at 5 %, not the exact designs of :mod:`resvib.design.shapers`;
:func:`klipper_shaper` builds the firmware's own impulses from its published formulas so
that the section is judged on what Klipper will run (:func:`klipper_section` reports the
residual vibration of both at the model's mode and warns where Klipper's is worse).

:func:`replay` rebuilds what a drive makes of a setpoint table (a cubic Hermite
interpolator of position and velocity, or a zero- or first-order hold of acceleration),
so that the residual of the table itself can be judged. This room imports the design
table, the shapers, the motion profiles and the files.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ResvibError, check_positive
from ..motion import SCurveProfile, TrapezoidalProfile
from ..motion.base import PiecewiseMotion
from ..signals import PiecewisePolynomial
from ..text import column, rate_unit
from .shapers import ShapedProfile, Shaper

__all__ = ["DEFAULT_RATE", "EXPORT_FORMATS", "KLIPPER_SHAPERS", "REPLAY_KINDS", "SampledMove",
           "default_row", "describe", "export", "export_text", "klipper_section",
           "klipper_shaper", "marlin_gcode", "profile_from_dict", "profile_to_dict",
           "read_move", "replay", "setpoint_table"]

#: The file extensions :func:`export` writes, and what each holds.
EXPORT_FORMATS = {".csv": "setpoint table (CSV, units in the header)",
                  ".json": "move description that rebuilds the row exactly, and its "
                           "setpoint table",
                  ".cfg": "Klipper [input_shaper] section (shaper rows)",
                  ".gcode": "Marlin M593 (ZV rows)"}

#: Default servo rate of a setpoint table, Hz.
DEFAULT_RATE = 1000.0

#: Klipper's ``shaper_type`` names (``klippy/extras/shaper_defs.py``) by resvib's name.
KLIPPER_SHAPERS = {"zv": "zv", "mzv": "mzv", "zvd": "zvd", "ei": "ei",
                   "2hump-ei": "2hump_ei", "3hump-ei": "3hump_ei"}

#: How :func:`replay` interpolates a setpoint table.
REPLAY_KINDS = ("hermite", "zoh", "foh")

_FORMAT = "resvib-move"
_VERSION = 1
_KLIPPER_TOLERANCE = 0.05  # Klipper's SHAPER_VIBRATION_REDUCTION = 20
_KLIPPER_MAX_DAMPING = {"zv": 0.99, "mzv": 0.99, "zvd": 0.99, "ei": 0.4, "2hump_ei": 0.3,
                        "3hump_ei": 0.2}
# Klipper's 2- and 3-hump EI: impulse times (in undamped periods 1/f) and amplitudes as
# cubics in the damping ratio, ascending powers (the published fits Klipper uses).
_HUMP_FITS = {
    "2hump_ei": (
        ((0.0, 0.0, 0.0, 0.0), (0.49890, 0.16270, -0.54262, 6.16180),
         (0.99748, 0.18382, -1.58270, 8.17120), (1.49920, -0.09297, -0.28338, 1.85710)),
        ((0.16054, 0.76699, 2.26560, -1.22750), (0.33911, 0.45081, -2.58080, 1.73650),
         (0.34089, -0.61533, -0.68765, 0.42261), (0.15997, -0.60246, 1.00280, -0.93145))),
    "3hump_ei": (
        ((0.0, 0.0, 0.0, 0.0), (0.49974, 0.23834, 0.44559, 12.4720),
         (0.99849, 0.29808, -2.36460, 23.3990), (1.49870, 0.10306, -2.01390, 17.0320),
         (1.99960, -0.28231, 0.61536, 5.40450)),
        ((0.11275, 0.76632, 3.29160, -1.44380), (0.23698, 0.61164, -2.57850, 4.85220),
         (0.30008, -0.19062, -2.14560, 0.13744), (0.23775, -0.73297, 0.46885, -2.08650),
         (0.11244, -0.45439, 0.96382, -1.46000))),
}


# --- The move as data -----------------------------------------------------------------------


def profile_to_dict(profile) -> dict:
    """Plain data that rebuilds a design row's profile exactly (:func:`profile_from_dict`).

    Parameters
    ----------
    profile : TrapezoidalProfile, SCurveProfile or ShapedProfile
        The move (m or rad, s).

    Returns
    -------
    dict
        ``kind`` (``trapezoid``, ``s-curve`` or ``shaped``); the travel ``distance`` (m or
        rad) and the times (s) ``t_acc``, ``t_con``, ``t_dec``, ``start`` (and
        ``t_jerk_acc``, ``t_jerk_dec`` of an S-curve); a shaped move's ``base`` (one of
        the others) and ``shaper`` (``name``, ``times`` in s, ``amplitudes``
        dimensionless, ``frequency_hz`` in Hz, ``damping_ratio``, ``tolerance``).

    Raises
    ------
    ResvibError
        For another kind of profile.
    """
    if isinstance(profile, ShapedProfile):
        return {"kind": "shaped", "base": profile_to_dict(profile.profile),
                "shaper": profile.shaper.to_dict()}
    if isinstance(profile, (TrapezoidalProfile, SCurveProfile)):
        out = {"kind": "trapezoid" if isinstance(profile, TrapezoidalProfile) else "s-curve",
               "distance": float(profile.distance), "t_acc": float(profile.t_acc),
               "t_con": float(profile.t_con), "t_dec": float(profile.t_dec),
               "start": float(profile.start)}
        if isinstance(profile, SCurveProfile):
            out |= {"t_jerk_acc": float(profile.t_jerk_acc),
                    "t_jerk_dec": float(profile.t_jerk_dec)}
        return out
    raise ResvibError(f"profile = {profile!r}: only trapezoids, S-curves and shaped moves "
                      "can be exported")


def _number(data: dict, key: str, where: str) -> float:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
            value):
        raise ResvibError(f"{where}{key} = {value!r}: must be a finite number")
    return float(value)


def profile_from_dict(data: dict, where: str = "profile.") -> object:
    """The profile :func:`profile_to_dict` describes, rebuilt exactly.

    Parameters
    ----------
    data : dict
        See :func:`profile_to_dict` (SI units).
    where : str
        The key path named in errors.

    Returns
    -------
    TrapezoidalProfile, SCurveProfile or ShapedProfile

    Raises
    ------
    ResvibError
        For an unknown kind, a missing or non-numeric entry, or times the profile rejects.
    """
    if not isinstance(data, dict):
        raise ResvibError(f"{where.rstrip('.') or 'profile'} = {data!r}: must be an object")
    kind = data.get("kind")
    if kind == "shaped":
        shaper = data.get("shaper")
        if not isinstance(shaper, dict):
            raise ResvibError(f"{where}shaper = {shaper!r}: must be an object with name, "
                              "times, amplitudes, frequency_hz, damping_ratio")
        try:
            one = Shaper(str(shaper["name"]), np.asarray(shaper["times"], dtype=float),
                         np.asarray(shaper["amplitudes"], dtype=float),
                         float(shaper["frequency_hz"]), float(shaper.get("damping_ratio", 0.0)),
                         shaper.get("tolerance"))
        except (KeyError, TypeError, ValueError) as error:
            if isinstance(error, ResvibError):
                raise
            raise ResvibError(f"{where}shaper: {error!s} (needs name, times, amplitudes, "
                              "frequency_hz, damping_ratio)") from None
        return ShapedProfile(profile_from_dict(data.get("base"), f"{where}base."), one)
    if kind not in ("trapezoid", "s-curve"):
        raise ResvibError(f"{where}kind = {kind!r}: must be trapezoid, s-curve or shaped")
    times = [_number(data, key, where) for key in ("distance", "t_acc", "t_con", "t_dec")]
    start = _number(data, "start", where) if "start" in data else 0.0
    if kind == "trapezoid":
        return TrapezoidalProfile(*times, start=start)
    return SCurveProfile(*times, _number(data, "t_jerk_acc", where),
                         _number(data, "t_jerk_dec", where), start=start)


def _axes(result) -> list[tuple[str, float]]:
    """(name, travel) of every driven input of a design table (m or rad)."""
    travel = result.inputs.get("angle", result.inputs.get("distance"))
    travels = list(np.atleast_1d(np.asarray(travel, dtype=float)))
    return list(zip(result.inputs["driven_inputs"], (float(v) for v in travels), strict=True))


def _row_axes(result, row) -> list[tuple[str, float, object]]:
    """(name, travel, profile) of every driven input of one row (m or rad, s).

    A row of one timing (``row.move`` is None) gives every input the row's profile, to be
    scaled to its travel; a per-joint row (``--sync time``/``none``) gives each input its
    own profile (:class:`~resvib.design.synchronised.MultiAxisMove`).
    """
    if row.move is None:
        return [(name, travel, row.profile) for name, travel in _axes(result)]
    return [(name, float(profile.distance), profile)
            for name, profile in zip(row.move.inputs, row.move.profiles, strict=True)]


def default_row(result, method: str | None = None):
    """The row :func:`export` writes: the one ``method`` names, else the recommended.

    Parameters
    ----------
    result : DesignResult
        The design table.
    method : str, optional
        A method of the table.

    Returns
    -------
    DesignRow
        That row; without ``method``, the one the table recommends
        (``result.recommendation``, :func:`resvib.design.recommendation.recommend`).
    """
    return result.row(result.recommendation.method if method is None else method)


def describe(result, method: str | None = None) -> dict:
    """The JSON description of one row: what :func:`read_move` rebuilds.

    Parameters
    ----------
    result : DesignResult
        The design table.
    method : str, optional
        The row (default :func:`default_row`).

    Returns
    -------
    dict
        ``format`` (``resvib-move``), ``version``, ``method``, ``model``, ``output``,
        ``unit`` (the travel's, m or rad), ``inputs`` (each driven input's ``name`` and
        ``travel``, m or rad; in a row of one timing the profile is the first one's, the
        others follow it scaled to their travels; in a per-joint row each entry also holds
        its own ``profile`` and the description its ``synchronization``), ``profile``
        (:func:`profile_to_dict`, the first input's), ``t_move`` (s) and the row's residual
        ``rms_displacement`` and ``rms_worst`` (output units) and ``band`` (dimensionless).
    """
    row = default_row(result, method)
    inputs = [{"name": name, "travel": travel} for name, travel, _ in _row_axes(result, row)]
    extra = {}
    if row.move is not None:
        for entry, profile in zip(inputs, row.move.profiles, strict=True):
            entry["profile"] = profile_to_dict(profile)
        extra = {"synchronization": row.move.synchronization}
    t_move = float(row.profile.t_move if row.move is None else row.move.t_move)
    return {"format": _FORMAT, "version": _VERSION, "method": row.method,
            "model": result.inputs["model"], "output": result.inputs["output"],
            "unit": result.input_unit, "inputs": inputs, **extra,
            "profile": profile_to_dict(row.profile), "t_move": t_move,
            "rms_displacement": row.rms_displacement, "rms_worst": row.rms_worst,
            "band": result.band}


def read_move(data: dict | str | Path) -> tuple[object, list[tuple[str, float]], dict]:
    """Rebuild a move from its description (a dict, or the JSON file :func:`export` wrote).

    Parameters
    ----------
    data : dict, str or Path
        The description, or the path of its ``.json`` file.

    Returns
    -------
    profile : TrapezoidalProfile, SCurveProfile or ShapedProfile
        The first input's move (m or rad, s).
    inputs : list of (str, float)
        Each driven input's name and travel (m or rad).
    description : dict
        The whole description.

    Raises
    ------
    ResvibError
        For a file that cannot be read or is not a resvib move description.
    """
    if not isinstance(data, dict):
        from ..files import os_error

        try:
            text = Path(data).read_text(encoding="utf-8")
        except OSError as exc:
            raise os_error(exc, data) from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ResvibError(f"profile file {str(data)!r}: not JSON ({error})") from None
        if isinstance(data, dict) and "move" in data and "format" not in data:
            data = data["move"]
    if not isinstance(data, dict) or data.get("format") != _FORMAT:
        raise ResvibError(f"format = {data.get('format') if isinstance(data, dict) else data!r}"
                          f": not a {_FORMAT} description (write one with resvib design "
                          "--export FILE.json)")
    if data.get("version") != _VERSION:
        raise ResvibError(f"version = {data.get('version')!r}: this resvib reads version "
                          f"{_VERSION}")
    inputs = data.get("inputs")
    if not isinstance(inputs, list) or not inputs:
        raise ResvibError(f"inputs = {inputs!r}: must list each driven input's name and travel")
    axes = [(str(one.get("name")), _number(one, "travel", "inputs[].")) for one in inputs]
    if any(isinstance(one, dict) and "profile" in one for one in inputs):
        raise ResvibError(f"synchronization = {data.get('synchronization')!r}: this is a "
                          "per-joint move (every joint its own profile), and a profile file "
                          "gives one timing to every joint; load its setpoint table "
                          "(--export FILE.csv) into the drive instead")
    profile = profile_from_dict(data.get("profile"))
    if abs(float(profile.distance) - axes[0][1]) > 1e-12 * max(1.0, abs(axes[0][1])):
        raise ResvibError(f"profile.distance = {profile.distance!r}: must be the first "
                          f"input's travel {axes[0][1]!r}")
    return profile, axes, data


# --- Setpoint table -------------------------------------------------------------------------


def _jumps(profile) -> np.ndarray:
    """Times (s) where the acceleration jumps (an impulsive jerk)."""
    acceleration = profile.as_piecewise().derivative(2)
    breaks = acceleration.breaks
    left = np.array([np.polyval(c[::-1], breaks[i + 1] - breaks[i])
                     for i, c in enumerate(acceleration.coefficients[:-1])])
    right = acceleration.coefficients[1:, 0]
    scale = max(abs(float(profile.max_acceleration)), abs(float(profile.max_deceleration)),
                1e-300)
    inner = breaks[1:-1][np.abs(right - left) > 1e-9 * scale]
    first = [breaks[0]] if abs(acceleration.coefficients[0, 0]) > 1e-9 * scale else []
    return np.concatenate([first, inner])


def _samples_until(end: float, rate: float) -> np.ndarray:
    """Sample times k / rate (s) from 0 to the first at or after ``end`` (s)."""
    rate = check_positive("rate", rate)
    count = math.ceil(end * rate - 1e-9)
    return np.arange(count + 1) / rate


def setpoint_table(result, method: str | None = None, rate: float = DEFAULT_RATE
                   ) -> tuple[list[str], list[list]]:
    """(header, rows) of a row's setpoint table at ``rate``, sampled exactly.

    Parameters
    ----------
    result : DesignResult
        The design table.
    method : str, optional
        The row (default :func:`default_row`).
    rate : float
        Servo rate, Hz: samples at k / rate from t = 0 to the first sample at or after
        the end of the move (at rest there).

    Returns
    -------
    header : list of str
        ``t_s``, then per driven input ``<input>_position_<unit>``,
        ``<input>_velocity_<unit>_s``, ``<input>_acceleration_<unit>_s2`` and
        ``<input>_jerk_<unit>_s3`` (SI).
    rows : list of list
        One per sample; the jerk is None (blank) where an acceleration jump lies in
        [t_k, t_k + 1/rate).
    """
    row = default_row(result, method)
    return _table(_row_axes(result, row), result.input_unit, rate)


def _table(axes, unit, rate):
    """The setpoint table of (name, travel, profile) axes: each axis sampled from its own
    profile (scaled to its travel where the profile's own distance differs) and held at
    its end until the longest one ends."""
    end = max(float(profile.start + profile.t_move) for _, _, profile in axes)
    times = _samples_until(end, rate)
    header, columns, impulsive = ["t_s"], [times], []
    for name, travel, profile in axes:
        own = float(profile.distance)
        factor = travel / own if own else 0.0
        piecewise = profile.as_piecewise()
        stop = float(profile.start + profile.t_move)
        held = times > stop
        rest = float(piecewise(np.array([stop]))[0])
        jumps = _jumps(profile)
        flags = np.zeros(times.size, dtype=bool)
        if jumps.size:
            index = np.floor(jumps * rate + 1e-9).astype(int)
            flags[index[(index >= 0) & (index < times.size)]] = True
        impulsive.append(flags)
        for k, word in enumerate(("position", "velocity", "acceleration", "jerk")):
            header.append(column(f"{name}_{word}", rate_unit(unit, k) if k else unit))
            values = piecewise.derivative(k)(times)
            values[held] = rest if k == 0 else 0.0
            columns.append(factor * values)
    rows = []
    for i in range(times.size):
        rows.append([None if (j % 4 == 0 and j and impulsive[j // 4 - 1][i]) else float(c[i])
                     for j, c in enumerate(columns)])
    return header, rows


# --- Firmware shapers -----------------------------------------------------------------------


def klipper_shaper(name: str, frequency_hz: float, damping_ratio: float = 0.1) -> Shaper:
    """The shaper Klipper runs for ``shaper_type = name`` (its published formulas).

    ZV, MZV and ZVD are the closed forms resvib uses too; EI is Klipper's quadratic (in
    zeta) fit of the amplitudes and cubic fit of the middle time, and the 2- and 3-hump EI
    its cubic fits of every time and amplitude, all for a vibration tolerance of 5 %.
    Amplitudes are normalised to sum 1 (Klipper divides by their sum); Klipper also
    centres the impulses in time when it runs them, a pure delay that changes no
    residual.

    Parameters
    ----------
    name : str
        Klipper's or resvib's name (``zv``, ``mzv``, ``zvd``, ``ei``, ``2hump_ei``,
        ``3hump_ei``).
    frequency_hz : float
        ``shaper_freq``, Hz: the undamped natural frequency.
    damping_ratio : float
        ``damping_ratio`` (Klipper's default 0.1), dimensionless, below Klipper's limit of
        the type (0.99; EI 0.4, 2-hump 0.3, 3-hump 0.2).

    Returns
    -------
    Shaper
        Named ``klipper-<name>``, times in s.

    Raises
    ------
    ResvibError
        For a type Klipper does not have or a damping ratio beyond its limit.
    """
    key = KLIPPER_SHAPERS.get(name, name)
    if key not in _KLIPPER_MAX_DAMPING:
        raise ResvibError(f"shaper = {name!r}: Klipper has no such shaper_type (it has "
                          f"{', '.join(_KLIPPER_MAX_DAMPING)})")
    f = check_positive("frequency_hz", frequency_hz)
    zeta = float(damping_ratio)
    if not 0.0 <= zeta < _KLIPPER_MAX_DAMPING[key]:
        raise ResvibError(f"damping_ratio = {damping_ratio!r}: Klipper's {key} takes "
                          f"[0, {_KLIPPER_MAX_DAMPING[key]})")
    root = math.sqrt(1.0 - zeta * zeta)
    period = 1.0 / (f * root)  # damped period
    v = _KLIPPER_TOLERANCE
    if key in ("zv", "zvd"):
        k = math.exp(-zeta * math.pi / root)
        amplitudes = [1.0, k] if key == "zv" else [1.0, 2.0 * k, k * k]
        times = [0.5 * period * i for i in range(len(amplitudes))]
    elif key == "mzv":
        k = math.exp(-0.75 * zeta * math.pi / root)
        a1 = 1.0 - 1.0 / math.sqrt(2.0)
        amplitudes, times = [a1, (math.sqrt(2.0) - 1.0) * k, a1 * k * k], \
            [0.0, 0.375 * period, 0.75 * period]
    elif key == "ei":
        a1 = np.polyval([0.49599 + 3.17316 * v, 0.80008 + 1.23328 * v,
                         0.24968 + 0.24961 * v], zeta)
        a3 = np.polyval([0.85181 - 4.90094 * v, -0.83249 + 1.41498 * v,
                         0.25149 + 0.21474 * v], zeta)
        middle = 0.4999 + np.polyval([(1.75601 + 336.989 * v) * v, (4.26169 - 108.644 * v) * v,
                                      (0.46159 + 8.57843 * v) * v, 0.0], zeta)
        amplitudes, times = [a1, 1.0 - a1 - a3, a3], [0.0, middle * period, period]
    else:
        time_fit, amplitude_fit = _HUMP_FITS[key]
        times = [np.polyval(c[::-1], zeta) / f for c in time_fit]
        amplitudes = [np.polyval(c[::-1], zeta) for c in amplitude_fit]
    amplitudes = np.asarray(amplitudes, dtype=float)
    return Shaper(f"klipper-{key}", np.asarray(times, dtype=float),
                  amplitudes / amplitudes.sum(), f, zeta)


def _single_shaper(row, firmware: str) -> Shaper:
    shaper = row.shaper
    if shaper is None:
        raise ResvibError(f"--export: the {row.method!r} row is not shaped; a {firmware} "
                          "file holds a shaper (export it as .csv or .json, or choose a "
                          "shaper row with --method)")
    if "*" in shaper.name:
        raise ResvibError(f"--export: the {row.method!r} row is shaped for several modes "
                          f"({shaper.name}); {firmware} runs one shaper per axis (export it "
                          "as .csv or .json)")
    return shaper


def klipper_section(result, method: str | None = None, axes: str = "xy") -> str:
    """Klipper's ``[input_shaper]`` section for a shaped row, judged on Klipper's shaper.

    Parameters
    ----------
    result : DesignResult
        The design table.
    method : str, optional
        The row (default :func:`default_row`); it must be shaped for one mode by a shaper
        Klipper has.
    axes : str
        The printer axes to configure: ``x``, ``y`` or ``xy`` (both, the default).

    Returns
    -------
    str
        Comment lines (the design, and the residual vibration of Klipper's shaper and of
        resvib's at the model's mode, dimensionless), then ``shaper_type_<axis>``,
        ``shaper_freq_<axis>`` (Hz) and ``damping_ratio_<axis>``.

    Raises
    ------
    ResvibError
        For a row that is not shaped, shaped for several modes, or by a shaper Klipper
        does not have (ZVDD).

    Warns
    -----
    UserWarning
        Where Klipper's shaper leaves more vibration than resvib's within the table's
        band (its curve fits, or a tolerance other than Klipper's 5 %).
    """
    row = default_row(result, method)
    shaper = _single_shaper(row, "Klipper .cfg")
    if shaper.name not in KLIPPER_SHAPERS:
        raise ResvibError(f"--export: Klipper has no {shaper.name} shaper (it has "
                          f"{', '.join(KLIPPER_SHAPERS.values())}); export this row as .csv "
                          "or .json")
    if axes not in ("x", "y", "xy"):
        raise ResvibError(f"axes = {axes!r}: must be x, y or xy")
    name = KLIPPER_SHAPERS[shaper.name]
    theirs = klipper_shaper(name, shaper.frequency_hz, shaper.damping_ratio)
    f, zeta = shaper.frequency_hz, shaper.damping_ratio
    band = np.linspace(1.0 - result.band, 1.0 + result.band, 41) * f
    ours_band, theirs_band = (float(np.max(s.residual(band, zeta))) for s in (shaper, theirs))
    ours_at, theirs_at = (float(s.residual(f, zeta)) for s in (shaper, theirs))
    lines = [f"# resvib design {result.inputs['model']}: the {row.method} row, "
             f"{shaper.name} shaper for f_n = {f:.6g} Hz, zeta = {zeta:.6g}",
             f"# residual vibration at f_n (fraction of an unshaped step's): Klipper's "
             f"{name} {theirs_at:.3e}, resvib's {ours_at:.3e}; worst within "
             f"+-{100 * result.band:g} %: Klipper's {theirs_band:.3e}, resvib's "
             f"{ours_band:.3e}"]
    if theirs_band > ours_band * 1.01 + 1e-12:
        message = (f"Klipper's {name} shaper leaves {theirs_band:.3e} of a step's vibration "
                   f"within +-{100 * result.band:g} % against resvib's {ours_band:.3e} "
                   "(its fixed 5 % tolerance and curve fits in the damping)")
        lines.append(f"# warning: {message}")
        warnings.warn(message, stacklevel=2)
    lines.append("[input_shaper]")
    for axis in axes:
        lines += [f"shaper_type_{axis}: {name}", f"shaper_freq_{axis}: {f:.6g}",
                  f"damping_ratio_{axis}: {zeta:.6g}"]
    return "\n".join(lines) + "\n"


def marlin_gcode(result, method: str | None = None, axes: str = "xy") -> str:
    """Marlin's ``M593`` for a ZV-shaped row (Marlin's integrated input shaping is ZV).

    Parameters
    ----------
    result : DesignResult
        The design table.
    method : str, optional
        The row (default :func:`default_row`); it must be shaped by one ZV shaper.
    axes : str
        ``x``, ``y`` or ``xy``.

    Returns
    -------
    str
        A comment line and ``M593 <axes> F<f_n Hz> D<zeta>``.

    Raises
    ------
    ResvibError
        For a row that is not ZV-shaped for one mode.
    """
    row = default_row(result, method)
    shaper = _single_shaper(row, "Marlin .gcode")
    if shaper.name != "zv":
        raise ResvibError(f"--export: Marlin's M593 runs a ZV shaper, the {row.method!r} row "
                          f"is {shaper.name}-shaped (choose --method zv, or export .cfg, .csv "
                          "or .json)")
    if axes not in ("x", "y", "xy"):
        raise ResvibError(f"axes = {axes!r}: must be x, y or xy")
    flags = " ".join(axis.upper() for axis in axes)
    return (f"; resvib design {result.inputs['model']}: the {row.method} row, zv shaper for "
            f"f_n = {shaper.frequency_hz:.6g} Hz, zeta = {shaper.damping_ratio:.6g}\n"
            f"M593 {flags} F{shaper.frequency_hz:.6g} D{shaper.damping_ratio:.6g}\n")


# --- Writing --------------------------------------------------------------------------------


def export_text(result, suffix: str, method: str | None = None,
                rate: float = DEFAULT_RATE) -> str:
    """The text :func:`export` writes for a file of extension ``suffix``.

    Parameters
    ----------
    result : DesignResult
        The design table.
    suffix : str
        A key of :data:`EXPORT_FORMATS` (any case).
    method : str, optional
        The row (default :func:`default_row`).
    rate : float
        Servo rate of a setpoint table, Hz.

    Returns
    -------
    str
    """
    from ..files import csv_text

    key = suffix.lower()
    if key not in EXPORT_FORMATS:
        raise ResvibError(f"--export: the extension {suffix!r} names no format; use "
                          f"{', '.join(EXPORT_FORMATS)}")
    if key == ".cfg":
        return klipper_section(result, method)
    if key == ".gcode":
        return marlin_gcode(result, method)
    header, rows = setpoint_table(result, method, rate)
    if key == ".csv":
        return csv_text(header, rows)
    data = {**describe(result, method), "rate_hz": check_positive("rate", rate)}
    lines = ",\n  ".join(json.dumps(row) for row in rows)
    return (json.dumps(data, indent=1)[:-2] + ',\n "setpoints": {"columns": '
            f"{json.dumps(header)},\n  \"rows\": [\n  {lines}]}}\n}}\n")


def export(result, path: str | Path, method: str | None = None, rate: float = DEFAULT_RATE,
           outputs=None) -> Path:
    """Write one row of a design table in the format ``path``'s extension names.

    Parameters
    ----------
    result : DesignResult
        The design table.
    path : str or Path
        The file (``.csv``, ``.json``, ``.cfg``, ``.gcode``; :data:`EXPORT_FORMATS`).
    method : str, optional
        The row (default :func:`default_row`).
    rate : float
        Servo rate of a setpoint table, Hz (default 1000).
    outputs : resvib.files.Outputs, optional
        Stage the file there (renamed in with the command's other files); default written
        atomically at once.

    Returns
    -------
    Path
        The file.
    """
    from ..files import write_text

    text = export_text(result, Path(path).suffix, method, rate)
    if outputs is not None:
        return outputs.write_text(path, text)
    return write_text(path, text)


# --- What a drive makes of a table ----------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SampledMove(PiecewiseMotion):
    """The motion a drive makes of a setpoint table (:func:`replay`); a MotionProfile.

    Attributes
    ----------
    distance : float
        The last sample's position, m or rad.
    start : float
        0 s.
    t_move : float
        The last sample's time, s.
    breaks : ndarray
        The sample times, s.
    v_max, max_acceleration, max_deceleration : float
        Peak velocity (m/s or rad/s) and acceleration (m/s^2 or rad/s^2) of the samples,
        signed as ``distance``.
    """

    distance: float
    t_move: float
    breaks: np.ndarray = field(repr=False)
    v_max: float
    max_acceleration: float
    max_deceleration: float
    start: float = 0.0
    _piecewise: PiecewisePolynomial = field(init=False, repr=False)
    _velocity: PiecewisePolynomial = field(init=False, repr=False)
    _acceleration: PiecewisePolynomial = field(init=False, repr=False)


def replay(times, position, velocity, acceleration=None, kind: str = "hermite"
           ) -> SampledMove:
    """A setpoint table as a drive interpolates it, as a piecewise polynomial move.

    Parameters
    ----------
    times : array_like, shape (K,)
        Sample times, s, equally spaced from 0.
    position, velocity : array_like, shape (K,)
        Samples, m or rad and per s; the last at rest.
    acceleration : array_like, shape (K,), optional
        Samples, per s^2 (for ``zoh`` and ``foh``).
    kind : str
        ``hermite``: the cubic through (p_k, v_k) and (p_k+1, v_k+1), continuous in
        position and velocity (a drive's position interpolator); ``zoh``: on each interval
        p_k + v_k tau + a_k tau^2/2 (acceleration held); ``foh``: the acceleration linear
        from a_k to a_k+1, p_k + v_k tau + a_k tau^2/2 + (a_k+1 - a_k) tau^3/(6h). The
        holds restart from each sample's p_k and v_k (their position steps at the samples,
        of order h^3 times the jerk, enter the solvers as steps).

    Returns
    -------
    SampledMove
    """
    if kind not in REPLAY_KINDS:
        raise ResvibError(f"kind = {kind!r}: must be one of {', '.join(REPLAY_KINDS)}")
    t = np.asarray(times, dtype=float)
    p, v = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
    if t.ndim != 1 or t.size < 2 or p.shape != t.shape or v.shape != t.shape:
        raise ResvibError("times, position, velocity: must be 1-D of one length >= 2")
    h = np.diff(t)
    p0, p1, v0, v1 = p[:-1], p[1:], v[:-1], v[1:]
    if kind == "hermite":
        c2 = (3.0 * (p1 - p0) / h - 2.0 * v0 - v1) / h
        c3 = (2.0 * (p0 - p1) / h + v0 + v1) / h**2
    else:
        if acceleration is None:
            raise ResvibError(f"acceleration: required by kind = {kind!r}")
        a = np.asarray(acceleration, dtype=float)
        c2 = 0.5 * a[:-1]
        c3 = np.zeros_like(c2) if kind == "zoh" else (a[1:] - a[:-1]) / (6.0 * h)
    coefficients = np.column_stack([p0, v0, c2, c3])
    coefficients = np.vstack([coefficients, [p[-1], 0.0, 0.0, 0.0]])
    breaks = np.concatenate([t, [t[-1] + max(h[-1], 1.0)]])
    piecewise = PiecewisePolynomial(breaks, coefficients, before=float(p[0]))
    sign = -1.0 if p[-1] < p[0] else 1.0
    acc = np.asarray(acceleration, dtype=float) if acceleration is not None else \
        np.gradient(v, t)
    move = SampledMove(float(p[-1]), float(t[-1]), t.copy(), sign * float(np.max(sign * v)),
                       sign * float(np.max(sign * acc)), sign * float(np.max(-sign * acc)))
    move._keep(piecewise)
    return move
