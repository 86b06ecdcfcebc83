"""Modal gains from a recording of a known commanded move.

A free decay identifies each mode's f and zeta but not its gain to the sensor; a
recording of a *known* move does: the sensor's signal is linear in the gains,

    a(t) = sum_r g_r eta_r^(k)(t) + c_u u^(k)(t) + offset,

with eta_r the response of mode r with unit gain (the ``[modal]`` convention of
:mod:`resvib.systems.modal`: eta_r'' + 2 zeta_r omega_r eta_r' + omega_r^2 eta_r = -u'' for
an axis), k the derivative order the sensor measures (2 for an accelerometer), u the
commanded profile and c_u the riding gain (1 for a sensor riding on a linear axis along
it). :func:`fit_gains` computes every eta_r^(k) on the recording's own times with the
library's exact solver (:func:`resvib.solvers.exact`, the closed form ``resvib move``
uses) and solves the linear least-squares problem, reporting the residual and the
conditioning (the singular values of the column-scaled regression matrix: modes whose
responses to this move the recording cannot tell apart make it rank-deficient, and the
fit refuses rather than print gains of an unresolved combination).
:func:`modal_model_from_move` writes the result as a ``[modal]`` model file.

``resvib identify RECORDING --distance D --profile NOTATION [--t-start T0]`` calls
:func:`fit_gains` with the frequencies and damping ratios it identified.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_finite
from ..notation import parse_profile_times, profile_from_notation
from ..solvers import exact
from ..systems.modal import ModalMode, ModalSystem
from .units import derivative_order, si_unit

__all__ = ["GainFit", "MoveIdentification", "RANK_TOLERANCE", "fit_gains", "identify_move",
           "modal_model_from_move", "move_duration"]

#: A singular value of the column-scaled regression matrix below this fraction of the
#: largest is no information: the fit is rank-deficient there (dimensionless).
RANK_TOLERANCE = 1e-8


@dataclass(frozen=True)
class GainFit:
    """Result of :func:`fit_gains`.

    Attributes
    ----------
    frequencies_hz : ndarray
        The modes' undamped natural frequencies, Hz (as given).
    damping_ratios : ndarray
        Their damping ratios, dimensionless (as given).
    gains : ndarray
        g_r, the sensor's displacement per unit of the axis (m/m or m/rad), per mode.
    standard_errors : ndarray
        One standard deviation of each gain from the residual (white-noise assumption),
        in the gains' unit (m/m or m/rad).
    offset : float
        The fitted constant of the signal (a bias, gravity), in the signal's SI unit (0
        where not fitted).
    residual_rms : float
        RMS of signal minus fit, in the signal's SI unit.
    signal_rms : float
        RMS of the signal (offset removed), in the signal's SI unit.
    singular_values : ndarray
        Of the regression matrix with unit-norm columns, descending, dimensionless.
    samples : int
        Samples used.
    unit : str
        The signal's SI unit (``m/s^2`` ...).
    input_unit : str
        The axis' unit (m or rad).
    riding_gain : float
        The axis' own derivative's gain in the signal (1 or 0), as fitted around; signal
        unit per axis unit (m/m).
    """

    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    gains: np.ndarray
    standard_errors: np.ndarray
    offset: float
    residual_rms: float
    signal_rms: float
    singular_values: np.ndarray
    samples: int
    unit: str
    input_unit: str
    riding_gain: float

    @property
    def condition(self) -> float:
        """Condition number of the column-scaled regression, dimensionless."""
        return float(self.singular_values[0] / self.singular_values[-1])

    @property
    def relative_residual(self) -> float:
        """residual RMS / signal RMS, dimensionless."""
        return self.residual_rms / self.signal_rms if self.signal_rms else math.inf

    def to_dict(self) -> dict:
        """JSON-ready form (SI).

        Returns
        -------
        dict
            The attributes as lists and numbers, ``condition`` and
            ``relative_residual`` (dimensionless).
        """
        return {"frequencies_hz": self.frequencies_hz.tolist(),
                "damping_ratios": self.damping_ratios.tolist(), "gains": self.gains.tolist(),
                "standard_errors": self.standard_errors.tolist(),
                "gain_unit": f"{_displacement(self.unit)}/{self.input_unit}",
                "offset": self.offset, "residual_rms": self.residual_rms,
                "signal_rms": self.signal_rms, "relative_residual": self.relative_residual,
                "singular_values": self.singular_values.tolist(),
                "condition": self.condition, "samples": self.samples, "unit": self.unit,
                "riding_gain": self.riding_gain}

    def __str__(self) -> str:
        per = f"{_displacement(self.unit)}/{self.input_unit}"
        lines = [f"{'mode':>4} {'f_n (Hz)':>12} {'zeta':>10} {'gain (' + per + ')':>16} "
                 f"{'std':>10}"]
        for r, (f, z, g, e) in enumerate(zip(self.frequencies_hz, self.damping_ratios,
                                             self.gains, self.standard_errors, strict=True), 1):
            lines.append(f"{r:>4} {f:>12.6g} {z:>10.4g} {g:>16.6g} {e:>10.2g}")
        lines.append(f"residual RMS {self.residual_rms:.4g} {self.unit} of a signal RMS "
                     f"{self.signal_rms:.4g} {self.unit} "
                     f"({100 * self.relative_residual:.3g} %), "
                     f"{self.samples} samples; condition of the scaled regression "
                     f"{self.condition:.3g}")
        return "\n".join(lines)

    def modal_system(self, output: str = "sensor", name: str = "machine (identified)"
                     ) -> ModalSystem:
        """The fitted modes as a :class:`~resvib.systems.modal.ModalSystem`.

        Parameters
        ----------
        output : str
            The sensor's name.
        name : str
            The model's name.

        Returns
        -------
        ModalSystem
        """
        modes = tuple(ModalMode(float(f), float(z), (float(g),))
                      for f, z, g in zip(self.frequencies_hz, self.damping_ratios,
                                         self.gains, strict=True))
        return ModalSystem(modes, "axis", self.input_unit, (output,), (self.unit,),
                           (derivative_order(self.unit),), name=name)


def _displacement(unit: str) -> str:
    return unit.split("/", 1)[0]


def _array(name: str, values) -> np.ndarray:
    try:
        out = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ResvibError(f"{name}: must be numbers") from None
    if out.ndim != 1 or out.size == 0:
        raise ResvibError(f"{name}: must be a non-empty 1-D array (shape {out.shape})")
    if not np.all(np.isfinite(out)):
        first = int(np.flatnonzero(~np.isfinite(out))[0])
        raise ResvibError(f"{name}: must be finite (sample {first} is not)")
    return out


def fit_gains(time, values, frequencies_hz: Sequence[float], damping_ratios: Sequence[float],
              distance: float, profile, *, t_start: float = 0.0, unit: str = "m/s^2",
              input_unit: str = "m", riding: bool = True, offset: bool = True,
              timing_frequency: float | None = None) -> GainFit:
    """Per-mode gains of a sensor from its recording of a known commanded move.

    Parameters
    ----------
    time : array_like, shape (n,)
        Sample times, s, increasing (a :class:`~resvib.measure.readers.Recording`'s
        ``time``); the move starts ``t_start`` after the first sample.
    values : array_like, shape (n,)
        The channel, in ``unit`` (SI after reading: a Recording's ``channels[name]``).
    frequencies_hz : sequence of float
        Undamped natural frequencies of the modes, Hz (as identified).
    damping_ratios : sequence of float
        Their damping ratios, dimensionless.
    distance : float
        The commanded travel, m (or rad).
    profile : str or motion profile
        The commanded profile: the thesis notation (``"[*,0,2t1h,2]"``, its t_jh the
        damped half periods 1/(2 f_jd) of the modes given, or of ``timing_frequency``), or
        a profile object with position/velocity/acceleration (its own start is replaced
        by ``t_start``).
    t_start : float
        When the move starts, s after the first sample (0: at the record's start).
    unit : str
        What the channel measures (``"m/s^2"``, ``"mm/s^2"``, ``"m"``, ...; read by
        :func:`~resvib.measure.units.si_unit`, values converted with its factor).
    input_unit : {"m", "rad"}
        The axis' unit.
    riding : bool
        The sensor rides on the axis and measures along it in the axis' unit (its absolute
        signal includes the axis' own derivative, gain 1); False for a sensor that does
        not see the rigid motion (or measures relative to the axis).
    offset : bool
        Fit a constant (a bias, gravity on the sensor axis) with the gains.
    timing_frequency : float, optional
        f (Hz) whose half period the notation's ``t1h`` means (default the first mode's
        damped frequency).

    Returns
    -------
    GainFit

    Raises
    ------
    ResvibError
        For bad arrays, modes or options, a move outside the record, or a regression the
        recording cannot resolve (rank below the number of unknowns at
        :data:`RANK_TOLERANCE`).
    """
    t = _array("time", time)
    y = _array("values", values)
    if t.size != y.size:
        raise ResvibError(f"values: {y.size} samples, time has {t.size}")
    if np.any(np.diff(t) <= 0):
        raise ResvibError("time: must be strictly increasing")
    si, factor = si_unit(unit, where="unit")
    order = derivative_order(si, where="unit")
    if input_unit not in ("m", "rad"):
        raise ResvibError(f"input_unit = {input_unit!r}: an axis is in m or rad")
    f = _array("frequencies_hz", frequencies_hz)
    z = _array("damping_ratios", damping_ratios)
    if f.size != z.size:
        raise ResvibError(f"damping_ratios: {z.size} values for {f.size} frequencies")
    distance = check_finite("distance", distance)
    if distance == 0:
        raise ResvibError("distance = 0: a move of no travel identifies no gain")
    t_start = check_finite("t_start", t_start)
    relative = t - t[0]
    if not 0.0 <= t_start < relative[-1]:
        raise ResvibError(f"t_start = {t_start!r}: must be within the record, 0 ... "
                          f"{relative[-1]:.6g} s after its first sample")
    try:
        unit_modes = tuple(ModalMode(float(fr), float(zr), tuple(float(r == k)
                                                                   for k in range(f.size)))
                           for r, (fr, zr) in enumerate(zip(f, z, strict=True)))
    except ResvibError as exc:
        raise ResvibError(f"modes: {exc}") from None
    names = tuple(f"mode{r + 1}" for r in range(f.size))
    system = ModalSystem(unit_modes, "axis", input_unit, names, (si,) * f.size,
                         (order,) * f.size)
    if isinstance(profile, str):
        halves = np.array(system.modal_analysis().half_periods_s, dtype=float)
        if timing_frequency is not None:
            halves[0] = 0.5 / check_finite("timing_frequency", timing_frequency)
        move = profile_from_notation(profile, distance, halves, start=t_start)
    else:
        move = profile
        if abs(getattr(move, "start", 0.0) - t_start) > 1e-12 * max(1.0, t_start):
            raise ResvibError(f"profile: starts at {move.start!r} s, t_start = {t_start!r} s")
    if t_start + move.t_move > relative[-1]:
        raise ResvibError(f"t_start = {t_start!r}: the move ends at {t_start + move.t_move:.6g} "
                          f"s, after the record ({relative[-1]:.6g} s)")
    response = exact(system.linear_model(), {"axis": move}, relative)
    pick = (response.output, response.output_velocity, response.output_acceleration)[order]
    columns = [pick(name) for name in names]
    rigid = (move.position, move.velocity, move.acceleration)[order](relative)
    riding_gain = 1.0 if riding and si.split("/", 1)[0] == input_unit else 0.0
    target = y * factor - riding_gain * np.asarray(rigid, dtype=float)
    if offset:
        columns.append(np.ones_like(relative))
    design = np.column_stack(columns)
    norms = np.linalg.norm(design, axis=0)
    if np.any(norms == 0):
        raise ResvibError("the move does not excite every mode within the record")
    scaled = design / norms
    u, s, vt = np.linalg.svd(scaled, full_matrices=False)
    rank = int(np.sum(s > RANK_TOLERANCE * s[0]))
    if rank < s.size:
        raise ResvibError(f"the recording cannot separate the {f.size} modes' gains: the "
                          f"regression has rank {rank} of {s.size} (singular values "
                          + ", ".join(f"{v:.2g}" for v in s) + "); identify fewer modes or "
                          "record a longer or richer move")
    coefficients = (vt.T @ ((u.T @ target) / s)) / norms
    fitted = design @ coefficients
    residual = target - fitted
    dof = max(relative.size - s.size, 1)
    sigma2 = float(residual @ residual) / dof
    covariance = (vt.T / s**2) @ vt / np.outer(norms, norms)
    errors = np.sqrt(np.maximum(np.diag(covariance) * sigma2, 0.0))
    constant = float(coefficients[-1]) if offset else 0.0
    centred = y * factor - constant
    return GainFit(f, z, coefficients[:f.size], errors[:f.size], constant,
                   float(np.sqrt(np.mean(residual**2))), float(np.sqrt(np.mean(centred**2))),
                   s, relative.size, si, input_unit, riding_gain)


def modal_model_from_move(time, values, frequencies_hz: Sequence[float],
                          damping_ratios: Sequence[float], distance: float, profile, *,
                          t_start: float = 0.0, unit: str = "m/s^2", input_unit: str = "m",
                          riding: bool = True, offset: bool = True,
                          timing_frequency: float | None = None, output: str = "sensor",
                          name: str = "machine (identified)", comment: str = "") -> str:
    """A ``[modal]`` model file from a recording of a known move (see :func:`fit_gains`).

    Parameters
    ----------
    time, values, frequencies_hz, damping_ratios, distance, profile
        As for :func:`fit_gains` (s, the channel's unit, Hz, dimensionless, m or rad).
    t_start, unit, input_unit, riding, offset, timing_frequency
        As for :func:`fit_gains` (s, a unit, m or rad, flags, Hz).
    output : str
        The sensor's name in the file.
    name : str
        The model's name.
    comment : str
        Provenance for the file's header; the fit's residual and condition are appended.

    Returns
    -------
    str
        The TOML text (read it with :func:`resvib.io.parse_system`).
    """
    fit = fit_gains(time, values, frequencies_hz, damping_ratios, distance, profile,
                    t_start=t_start, unit=unit, input_unit=input_unit, riding=riding,
                    offset=offset, timing_frequency=timing_frequency)
    note = (f"gains fitted to a recorded move of {distance:g} {fit.input_unit}: residual RMS "
            f"{fit.residual_rms:.3g} {fit.unit} ({100 * fit.relative_residual:.3g} % of the "
            f"signal), condition {fit.condition:.3g}")
    return fit.modal_system(output, name).to_toml("\n".join(filter(None, [comment, note])))


def move_duration(profile: str) -> float:
    """The duration t_m of a commanded move in the thesis notation, where it is fixed.

    The ring-down of a recorded move starts at t_m; before the modes are identified their
    half periods are unknown, so t_m must not depend on them (``[*,0,2t1h,2]`` fixes it at
    2 s; ``[0.1,*,0.1,1]`` at 1 s; ``[t1h,0,t1h,*]`` does not).

    Parameters
    ----------
    profile : str
        The notation ``[t_acc, t_con, t_dec, t_m]``.

    Returns
    -------
    float
        t_m, s.

    Raises
    ------
    ResvibError
        Where t_m depends on the modes' half periods, or the notation cannot be read.
    """
    durations = set()
    for halves in ((0.25, 0.125, 0.0625, 0.03125), (0.3, 0.17, 0.07, 0.031)):
        t_acc, t_con, t_dec, t_move = parse_profile_times(profile, halves)
        if t_move is None:
            t_move = None if None in (t_acc, t_con, t_dec) else t_acc + t_con + t_dec
        durations.add(t_move)
    if len(durations) != 1 or None in durations:
        raise ResvibError(f"profile = {profile!r}: its duration t_m depends on the modes' "
                          "half periods, which are not known before the recording is "
                          "identified; give t_m in seconds (e.g. [*,0,2t1h,2])")
    return float(durations.pop())


@dataclass(frozen=True)
class MoveIdentification:
    """The modes of a recorded, known move: f and zeta from its ring-down, gains from all of
    it.

    Attributes
    ----------
    identification : Identification
        The time-domain identification of the ring-down (after the move ends).
    fit : GainFit
        The gains fitted to the whole recording with those modes.
    channel : str
        The sensor (the recording's channel).
    distance : float
        The commanded travel, m or rad.
    profile : str
        The commanded profile (thesis notation).
    t_start : float
        When the move starts, s after the record's first sample.
    t_move : float
        The move's duration, s.
    """

    identification: object
    fit: GainFit
    channel: str
    distance: float
    profile: str
    t_start: float
    t_move: float

    def to_dict(self) -> dict:
        """JSON-ready form (SI).

        Returns
        -------
        dict
            The identification's keys, ``gain_fit`` (:meth:`GainFit.to_dict`), ``channel``,
            ``distance`` (m or rad), ``profile``, ``t_start`` and ``t_move`` (s).
        """
        return {**self.identification.to_dict(), "gain_fit": self.fit.to_dict(),
                "channel": self.channel, "distance": self.distance, "profile": self.profile,
                "t_start": self.t_start, "t_move": self.t_move}

    def __str__(self) -> str:
        return (f"{self.identification}\n"
                f"gains of {self.channel} fitted to the recorded move of {self.distance:g} "
                f"{self.fit.input_unit} ({self.profile}, from t = {self.t_start:g} s, "
                f"{self.t_move:g} s long):\n{self.fit}")

    def table(self) -> tuple[list[str], list[list]]:
        """The modes as a table: the identification's columns and each mode's fitted gain.

        Returns
        -------
        header : list of str
            Column names with units.
        rows : list of list
            One row a mode (Hz, dimensionless, the gain in the sensor's displacement unit
            per axis unit).
        """
        header, rows = self.identification.table()
        per = f"{_displacement(self.fit.unit)}/{self.fit.input_unit}"
        return ([*header, f"gain_{per.replace('/', '_per_')}", "gain_std"],
                [[*row, float(g), float(e)] for row, g, e in
                 zip(rows, self.fit.gains, self.fit.standard_errors, strict=True)])

    def plot(self, ax=None, *, path=None):
        """The identification's figure (the stabilisation diagram over the ring-down's PSD).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes.
        """
        return self.identification.plot(ax, path=path)

    def modal_toml(self, *, name: str = "machine (identified)", command: str = "") -> str:
        """The ``[modal]`` model file of the modes with their fitted gains.

        Parameters
        ----------
        name : str
            The model's name.
        command : str
            The command that identified it, for the provenance comment.

        Returns
        -------
        str
            TOML text.
        """
        ident = self.identification
        what = command or f"resvib.measure ({ident.source})"
        comment = (f"identified by {what} ({ident.method}, band {ident.band[0]:g}.."
                   f"{ident.band[1]:g} Hz, orders 1..{ident.order}, {ident.selection}); "
                   f"gains fitted to the recorded move of {self.distance:g} "
                   f"{self.fit.input_unit}: residual RMS {self.fit.residual_rms:.3g} "
                   f"{self.fit.unit} ({100 * self.fit.relative_residual:.3g} % of the signal), "
                   f"condition {self.fit.condition:.3g}")
        return self.fit.modal_system(self.channel, name).to_toml(comment)


def identify_move(recording, distance: float, profile: str, *, channel: str | None = None,
                  t_start: float = 0.0, input_unit: str = "m", riding: bool = True,
                  band=None, order: int | None = None, frequencies=None,
                  criteria=None) -> MoveIdentification:
    """Identify a machine from a recording of a known commanded move.

    The modes' f and zeta come from the ring-down after the move (ERA,
    :func:`resvib.measure.decay.identify_decay`); their gains to the sensor from the whole
    recording (:func:`fit_gains`), which the ``[modal]`` model needs to judge moves.

    Parameters
    ----------
    recording : Recording
        The recording (:func:`resvib.measure.readers.read_recording`), SI.
    distance : float
        The commanded travel, m (or rad).
    profile : str
        The commanded profile in the thesis notation, its t_m fixed
        (:func:`move_duration`); its t_jh are the identified modes' half periods.
    channel : str, optional
        The sensor's channel (default the first).
    t_start : float
        When the move starts, s after the record's first sample.
    input_unit : {"m", "rad"}
        The axis' unit.
    riding : bool
        The sensor rides on the axis (see :func:`fit_gains`).
    band : (float, float), optional
        The band of the identification, Hz.
    order : int, optional
        Its highest model order, pole pairs.
    frequencies : sequence of float, optional
        Approximate natural frequencies to pick, Hz.
    criteria : Criteria, optional
        The stabilisation and selection criteria.

    Returns
    -------
    MoveIdentification

    Raises
    ------
    ResvibError
        For an unknown channel, a move that does not end within the record, or what
        :func:`fit_gains` and the identification refuse.
    """
    from .decay import identify_decay

    names = tuple(recording.channels)
    name = names[0] if channel is None else channel
    if name not in recording.channels:
        raise ResvibError(f"channel = {channel!r}: no such channel (the recording has "
                          + ", ".join(names) + ")")
    t_move = move_duration(profile)
    t_start = check_finite("t_start", t_start)
    relative = recording.time - recording.time[0]
    after = relative >= t_start + t_move
    if np.count_nonzero(after) < 64:
        raise ResvibError(f"the move ends at {t_start + t_move:g} s, too late in the record "
                          f"({relative[-1]:.6g} s) to leave a ring-down to identify")
    values = recording.channels[name]
    rest = float(np.mean(values[after]))  # the static offset (gravity, bias): the ring-down's
    ident = identify_decay(recording.time[after], values[after] - rest, band=band, order=order,
                           frequencies=frequencies, criteria=criteria, channels=(name,),
                           unit=recording.units[name],
                           source=f"{recording.source} after t = {t_start + t_move:g} s")
    f = [m.frequency_hz for m in ident.modes]
    z = [m.damping for m in ident.modes]
    fit = fit_gains(recording.time, values, f, z, distance, profile, t_start=t_start,
                    unit=recording.units[name], input_unit=input_unit, riding=riding)
    return MoveIdentification(ident, fit, name, float(distance), profile, t_start, t_move)
