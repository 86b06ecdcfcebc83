"""The residual vibration of a recorded move, by the definition used for simulations.

The move starts at ``t_start`` (default the record's start) and lasts ``t_move``; the
residual window is [t_start + t_move, t_start + t_move + window]. The channel's static
offset (its final position, a sensor's bias and gravity) is the mean of the record's final
rest: by default every sample from the end of the move to the end of the record, or the
last ``rest`` seconds of it; it is subtracted and stated. The RMS is
:func:`resvib.metrics.window_rms` (the trapezoidal RMS of the window, as every simulated
residual), in the channel's own unit: an accelerometer's RMS is an acceleration, never a
displacement integrated from it. A reduction against a baseline recording is
:func:`resvib.metrics.reduction`, 100 (1 - RMS / RMS_baseline), as in the thesis tables.

A mean taken over the window itself removes the offset to second order in the window's
own mean (RMS^2 drops by the square of the mean's error), so the default span is safe for
a record that ends right after the window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_finite, check_nonnegative, check_positive
from ..metrics import reduction, window_rms
from .readers import Recording
from .units import derivative_order

__all__ = ["MeasuredResidual", "measured_residual"]

_QUANTITY = {0: "displacement", 1: "velocity", 2: "acceleration"}


@dataclass(frozen=True, eq=False)
class MeasuredResidual:
    """The residual vibration of one channel of a recording after a move.

    Attributes
    ----------
    source : str
        The recording.
    channel : str
        The channel measured.
    unit : str
        Its SI unit (the unit of ``rms`` and ``rest``).
    quantity : str
        ``displacement``, ``velocity``, ``acceleration`` or ``signal`` (the unit's kind).
    t_start : float
        Start of the move, s.
    t_move : float
        Duration of the move, s.
    window : float
        Length of the residual window, s.
    rest_span : tuple of float
        The span whose mean is the rest, s.
    rest : float
        The static offset removed (units of the channel).
    rms : float
        The trapezoidal RMS of the channel minus the rest over the window (units of the
        channel).
    samples : int
        Samples in the window.
    baseline : MeasuredResidual or None
        The baseline recording's residual, measured the same way.
    reduction : float or None
        100 (1 - rms / baseline.rms), %.
    notes : tuple of str
        The recording's notes.
    recording : Recording or None
        The recording measured (for :meth:`history` and :meth:`plot`).
    """

    source: str
    channel: str
    unit: str
    quantity: str
    t_start: float
    t_move: float
    window: float
    rest_span: tuple[float, float]
    rest: float
    rms: float
    samples: int
    baseline: MeasuredResidual | None = None
    reduction: float | None = None
    notes: tuple[str, ...] = ()
    recording: Recording | None = field(default=None, repr=False)

    @property
    def window_span(self) -> tuple[float, float]:
        """The residual window [start, end], s."""
        start = self.t_start + self.t_move
        return start, start + self.window

    def to_dict(self) -> dict:
        """The result, SI (s, the channel's unit, %).

        Returns
        -------
        dict
            ``source``, ``channel``, ``unit``, ``quantity``, ``t_start``, ``t_move``,
            ``window``, ``window_span``, ``rest_span``, ``rest``, ``rms``, ``samples``,
            ``notes``, ``baseline`` (the same keys, or None) and ``reduction_percent``.
        """
        out = {"source": self.source, "channel": self.channel, "unit": self.unit,
               "quantity": self.quantity, "t_start": self.t_start, "t_move": self.t_move,
               "window": self.window, "window_span": list(self.window_span),
               "rest_span": list(self.rest_span), "rest": self.rest, "rms": self.rms,
               "samples": self.samples, "notes": list(self.notes)}
        out["baseline"] = None if self.baseline is None else self.baseline.to_dict()
        out["reduction_percent"] = self.reduction
        return out

    def history(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the residual window: the time and the channel minus the rest.

        Returns
        -------
        header : list of str
            ``t_s`` and the channel with its unit (``accel_x_m_s2``).
        rows : list of list of float
            One row per sample of the window: s, the channel's unit.
        """
        from ..text import column

        time, values = self._window()
        return (["t_s", column(self.channel, self.unit)],
                np.column_stack([time, values]).tolist())

    def _window(self) -> tuple[np.ndarray, np.ndarray]:
        if self.recording is None:
            raise ResvibError("this result holds no samples (made without its recording)")
        start, end = self.window_span
        time = self.recording.time
        mask = (time >= start - 1e-9) & (time <= end + 1e-9)
        return time[mask], self.recording.channels[self.channel][mask] - self.rest

    def to_pandas(self):
        """The residual window as a pandas DataFrame: the columns of :meth:`history`.

        Returns
        -------
        pandas.DataFrame
            ``t_s`` and the channel minus the rest, one row a sample (pandas is optional).
        """
        from ..interop import data_frame

        return data_frame(*self.history())

    def plot(self, ax=None, *, path=None):
        """The recording minus its rest, the window shaded (and the baseline's, dashed).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        matplotlib Axes
        """
        from ..plot import axes, finish, target

        ax, path = target(ax, path)
        created = ax is None
        ax = axes(ax)
        for result, style in ((self, "-"), (self.baseline, "--")):
            if result is None or result.recording is None:
                continue
            recording = result.recording
            ax.plot(recording.time - result.t_start,
                    recording.channels[result.channel] - result.rest, style, lw=0.8,
                    label=f"{result.source}: RMS {result.rms:.4g} {result.unit}")
        start, end = self.window_span
        ax.axvspan(start - self.t_start, end - self.t_start, color="0.85", zorder=0,
                   label="residual window")
        ax.set(xlabel="time from the start of the move (s)",
               ylabel=f"{self.channel} - rest ({self.unit})")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return finish(ax, path, created)

    def __str__(self) -> str:
        start, end = self.window_span
        lines = [f"residual {self.quantity} of {self.channel} in {self.source}",
                 f"  move {self.t_move:.6g} s from t = {self.t_start:.6g} s; residual window "
                 f"[{start:.6g}, {end:.6g}] s ({self.samples} samples)",
                 f"  rest (static offset, gravity) removed: {self.rest:.6g} {self.unit}, the "
                 f"mean over [{self.rest_span[0]:.6g}, {self.rest_span[1]:.6g}] s",
                 f"  RMS {self.rms:.6g} {self.unit} (trapezoidal, over the window)"]
        if self.baseline is not None:
            b0, b1 = self.baseline.window_span
            lines.append(f"  baseline {self.baseline.source}: RMS {self.baseline.rms:.6g} "
                         f"{self.baseline.unit} over [{b0:.6g}, {b1:.6g}] s (rest "
                         f"{self.baseline.rest:.6g}); reduction {self.reduction:.2f} %")
        lines += [f"  note: {note}" for note in self.notes]
        return "\n".join(lines)


def measured_residual(recording: Recording, t_move: float, *, t_start: float | None = None,
                      window: float = 4.0, channel: str | None = None,
                      rest: float | None = None, baseline: Recording | None = None,
                      baseline_t_move: float | None = None,
                      baseline_t_start: float | None = None) -> MeasuredResidual:
    """The residual RMS of a recorded move, and its reduction against a baseline.

    Parameters
    ----------
    recording : Recording
        The recorded move (:func:`resvib.measure.readers.read_recording`).
    t_move : float
        Duration of the move, s.
    t_start : float, optional
        Start of the move, s (default the record's first sample time).
    window : float
        Length of the residual window, s (the thesis' 4 s).
    channel : str, optional
        The channel (default the recording's first).
    rest : float, optional
        Length of the record's final span whose mean is the rest, s (default from the end
        of the move to the end of the record).
    baseline : Recording, optional
        A recording of the reference move, measured the same way (same channel, window
        and rest rule).
    baseline_t_move : float, optional
        Its move's duration, s (default ``t_move``).
    baseline_t_start : float, optional
        Its move's start, s (default its record's start).

    Returns
    -------
    MeasuredResidual
        RMS and rest in the channel's unit, the reduction in %.

    Raises
    ------
    ResvibError
        If the window does not fit in the record, the rest span does not lie after the
        move, or the channel is unknown.
    """
    result = _one(recording, t_move, t_start, window, channel, rest)
    if baseline is None:
        return result
    reference = _one(baseline, t_move if baseline_t_move is None else baseline_t_move,
                     baseline_t_start, window, result.channel, rest)
    if reference.unit != result.unit:
        raise ResvibError(f"{baseline.source}: channel {result.channel!r} is in "
                          f"{reference.unit}, the recording's in {result.unit}; a reduction "
                          "compares like with like")
    if not reference.rms > 0:
        raise ResvibError(f"{baseline.source}: the baseline's residual RMS is 0; no "
                          "reduction can be taken against it")
    return MeasuredResidual(**{**result.__dict__, "baseline": reference,
                               "reduction": float(reduction(result.rms, reference.rms))})


def _one(recording: Recording, t_move, t_start, window, channel, rest) -> MeasuredResidual:
    source = recording.source
    name = recording.channel(channel)
    t_move = check_nonnegative("t_move", t_move)
    window = check_positive("window", window)
    first, last = float(recording.time[0]), float(recording.time[-1])
    t0 = first if t_start is None else check_finite("t_start", t_start)
    slack = 0.5 * recording.dt
    if t0 < first - slack or t0 > last:
        raise ResvibError(f"{source}: t_start = {t0:.9g} s lies outside the record "
                          f"[{first:.9g}, {last:.9g}] s")
    start, end = t0 + t_move, t0 + t_move + window
    if end > last + slack:
        raise ResvibError(f"{source}: the residual window [{start:.9g}, {end:.9g}] s ends "
                          f"after the record does ({last:.9g} s); the record must cover the "
                          "window (record longer, or a shorter window)")
    if rest is None:
        span = (start, last)
    else:
        rest = check_positive("rest", rest)
        span = (last - rest, last)
        if span[0] < start - slack:
            raise ResvibError(f"{source}: rest = {rest:g} s: the span [{span[0]:.9g}, "
                              f"{last:.9g}] s starts before the move ends ({start:.9g} s); "
                              "the rest is measured after the move")
    time, values = recording.time, recording.channels[name]
    in_rest = (time >= span[0] - 1e-9) & (time <= span[1] + 1e-9)
    offset = float(np.mean(values[in_rest]))
    inside = int(np.count_nonzero((time >= start - 1e-9) & (time <= end + 1e-9)))
    rms = window_rms(time, values - offset, start, window)
    unit = recording.units[name]
    try:
        quantity = _QUANTITY[derivative_order(unit)]
    except ResvibError:
        quantity = "signal"
    return MeasuredResidual(source, name, unit, quantity, t0, t_move, window,
                            (float(span[0]), float(span[1])), offset, rms, inside,
                            notes=recording.notes, recording=recording)
