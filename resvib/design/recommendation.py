"""The recommendation: the one row of a design table to use, why, and Klipper's figures.

:func:`recommend` names the row of a :class:`~resvib.design.DesignResult` (from
:func:`resvib.design.design`) that meets the user's goal, with one sentence computed from
the numbers, and gives every row the figures Klipper prints for a shaper
(:func:`row_figures`). The goal, in this order:

- ``max_residual`` (epsilon, output units): the shortest row (``t_move``) whose worst
  residual RMS within the table's band (``rms_worst``) is <= epsilon (to 1e-6 of it, the
  optimiser's tolerance), the quieter on a tie; if none is, the quietest row, and the
  sentence says so;
- ``max_time`` (T, s): the quietest row (smallest ``rms_worst``) with ``t_move`` <= T,
  the shorter on a tie; if none is that short, the shortest row;
- neither (the default): the quietest row no longer than the thesis rule's ``t_move``
  (the budget the ``optimal`` design keeps by default), or, without a ``rule`` row, the
  quietest row. Rows whose worst residuals differ by less than 1e-9 of the rigid move's
  are a tie.

The goal defaults to the one the table was designed for (its echoed ``max_residual`` /
``max_time``), so ``resvib design --max-residual EPS`` recommends for EPS.

Klipper's figures (``klippy/extras/shaper_calibrate.py``, reimplemented from its published
formulas) and their equivalents here:

- **vibrations %**: Klipper's is sum(max(V(f) psd(f) - t, 0)) / sum(max(psd(f) - t, 0))
  over a measured power spectral density, t = max(psd) / 20 (a shaper "reduces vibrations
  at most 20 times"), pessimised over damping ratios 0.075, 0.1 and 0.15, with V the
  shaper's residual vibration on a mode (:func:`klipper_vibrations`). With a model there
  is no PSD: the model-based equivalent (``vibration_percent``) is 100 times the row's
  worst residual RMS within the band over the rigid move's worst within the same band,
  every mode of the model and every kind of row included (a shaper row on a one-mode
  model at the nominal frequency: exactly 100 V). ``vibration_nominal_percent`` is the
  same at the model's frequencies.
- **smoothing**: Klipper's ``_get_shaper_smoothing``: with the impulses' centre
  t_s = sum(A_i T_i) / sum(A_i) and a the acceleration, the larger of the 180-degree
  offset sum(A_i a/2 (T_i - t_s)^2) / sum(A_i) and the 90-degree offset
  sqrt(2) sum over T_i >= t_s of A_i (v_sc + a/2 (T_i - t_s)) (T_i - t_s) / sum(A_i), with
  Klipper's square corner velocity v_sc = 5 mm/s (:func:`klipper_smoothing`): how far
  the shaped path strays from the commanded one, a length. Here it is taken at the
  peak acceleration of the move the shaper is applied to (the row's ``base``), in the
  travel's unit (m); unshaped rows have none.
- **max_accel**: Klipper's ``find_shaper_max_accel``: the largest acceleration whose
  smoothing stays <= 0.12 mm (Klipper bisects; both offsets are linear in a, so
  :func:`klipper_max_acceleration` solves it exactly).

For a rotary joint (travel in rad) the smoothing is the joint angle's (rad), and
Klipper's 0.12 mm and 5 mm/s become the angles that move a point at ``reach`` (m, default
1) from the joint by them: 1.2e-4 / reach rad and 5e-3 / reach rad/s (smoothing is
homogeneous of degree 1 in (a, v_sc), so this is Klipper's figure at the tool, divided
by the reach). A travel in other units (a force) has no smoothing.

A warning is given where the thesis rule (row ``rule``) leaves a larger residual RMS, at
the model's frequencies or worst within the band, than the plain time-optimal move
(``rigid``): it is slower, so it must be quieter to be worth using.
This room reads a design table; it imports only the shapers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_positive
from .shapers import Shaper

__all__ = ["KLIPPER_SCV", "KLIPPER_TARGET_SMOOTHING", "KLIPPER_TEST_DAMPING_RATIOS",
           "KLIPPER_VIBRATION_REDUCTION", "Recommendation", "RowFigures",
           "klipper_max_acceleration", "klipper_smoothing", "klipper_vibrations",
           "recommend", "row_figures"]

#: Klipper's TARGET_SMOOTHING of ``find_shaper_max_accel``, m (0.12 mm).
KLIPPER_TARGET_SMOOTHING = 0.12e-3
#: Klipper's default square corner velocity of the smoothing, m/s (5 mm/s).
KLIPPER_SCV = 5e-3
#: Klipper's SHAPER_VIBRATION_REDUCTION (dimensionless): vibrations below max(psd) / 20
#: are ignored.
KLIPPER_VIBRATION_REDUCTION = 20.0
#: Klipper's TEST_DAMPING_RATIOS (dimensionless), over which its vibrations are pessimised.
KLIPPER_TEST_DAMPING_RATIOS = (0.075, 0.1, 0.15)

_TIE = 1e-9  # residuals within this fraction of the rigid move's are a tie
_TIME_TIE = 1e-9  # s: a t_move within this of a budget meets it
_MEET = 1e-6  # an rms_worst within this fraction of epsilon meets it (the NLP's tolerance)


def _impulses(shaper) -> tuple[np.ndarray, np.ndarray]:
    """(times s, amplitudes) of a Shaper or a (times, amplitudes) pair."""
    if isinstance(shaper, Shaper):
        return shaper.times, shaper.amplitudes
    times, amplitudes = (np.asarray(v, dtype=float) for v in shaper)
    if times.shape != amplitudes.shape or times.ndim != 1 or not times.size:
        raise ResvibError(f"shaper = {shaper!r}: must be a Shaper or (times, amplitudes) of "
                          "one length")
    if not amplitudes.sum() > 0:
        raise ResvibError(f"shaper = {shaper!r}: the amplitudes must have a positive sum")
    return times, amplitudes


def _offsets(shaper, scv: float) -> tuple[float, float, float]:
    """(c0, c1, b1): the 90-degree offset is c0 + c1 a and the 180-degree one b1 a."""
    times, amplitudes = _impulses(shaper)
    total = float(amplitudes.sum())
    lag = times - float(amplitudes @ times) / total
    late = lag >= 0.0
    c0 = math.sqrt(2.0) * float(amplitudes[late] @ lag[late]) * scv / total
    c1 = math.sqrt(2.0) * 0.5 * float(amplitudes[late] @ lag[late] ** 2) / total
    b1 = 0.5 * float(amplitudes @ lag ** 2) / total
    return c0, c1, b1


def klipper_smoothing(shaper, acceleration: float, scv: float = KLIPPER_SCV) -> float:
    """Klipper's smoothing of a shaper: how far the shaped path strays, a length.

    Parameters
    ----------
    shaper : Shaper or (times, amplitudes)
        The impulse train, times in s.
    acceleration : float
        a, m/s^2 (or any length unit per s^2; Klipper's own is mm/s^2).
    scv : float
        Square corner velocity, the same length unit per s (default 5 mm/s in m/s).

    Returns
    -------
    float
        max(90-degree offset, 180-degree offset), the length unit of ``acceleration``.
    """
    c0, c1, b1 = _offsets(shaper, float(scv))
    a = float(acceleration)
    return max(c0 + c1 * a, b1 * a)


def klipper_max_acceleration(shaper, scv: float = KLIPPER_SCV,
                             target: float = KLIPPER_TARGET_SMOOTHING) -> float:
    """Klipper's max_accel: the largest acceleration whose smoothing is <= ``target``.

    Parameters
    ----------
    shaper : Shaper or (times, amplitudes)
        The impulse train, times in s.
    scv : float
        Square corner velocity, length unit per s (default 5 mm/s in m/s).
    target : float
        The smoothing target, the same length unit (default Klipper's 0.12 mm in m).

    Returns
    -------
    float
        a, length unit per s^2; 0 where even a = 0 smooths more than ``target``, inf for a
        single impulse (no smoothing).
    """
    c0, c1, b1 = _offsets(shaper, float(scv))
    target = check_positive("target", target)
    if c0 > target:
        return 0.0
    bounds = [(target - c0) / c1 if c1 > 0 else math.inf, target / b1 if b1 > 0 else math.inf]
    return min(bounds)


def klipper_vibrations(shaper, frequencies_hz, psd,
                       damping_ratios: Sequence[float] = KLIPPER_TEST_DAMPING_RATIOS) -> float:
    """Klipper's remaining vibrations of a shaper over a measured spectrum, a fraction.

    Parameters
    ----------
    shaper : Shaper
        The impulse train.
    frequencies_hz : array_like
        The PSD's frequency bins, Hz.
    psd : array_like
        The power spectral density on them (any unit; only its shape counts).
    damping_ratios : sequence of float
        The damping ratios the figure is pessimised over, dimensionless (Klipper's 0.075,
        0.1, 0.15).

    Returns
    -------
    float
        The largest over ``damping_ratios`` of sum(max(V psd - t, 0)) /
        sum(max(psd - t, 0)), t = max(psd) / 20, dimensionless (Klipper prints 100 times
        it as "vibrations %").
    """
    frequencies = np.asarray(frequencies_hz, dtype=float)
    power = np.asarray(psd, dtype=float)
    if power.shape != frequencies.shape or not power.size or not np.all(power >= 0):
        raise ResvibError("psd: must be >= 0, one value per frequency bin")
    threshold = power.max() / KLIPPER_VIBRATION_REDUCTION
    total = float(np.maximum(power - threshold, 0.0).sum())
    if not total > 0:
        raise ResvibError("psd: has no vibration above max(psd) / 20 (a flat spectrum)")
    return max(float(np.maximum(shaper.residual(frequencies, zeta) * power - threshold, 0.0)
                     .sum()) / total for zeta in damping_ratios)


@dataclass(frozen=True)
class RowFigures:
    """Klipper's figures of one row (see the module notes for the definitions).

    Attributes
    ----------
    method : str
        The row.
    t_move : float
        Its t_m, s.
    rms_worst : float
        Its worst residual RMS within the band, output units.
    vibration_percent, vibration_nominal_percent : float or None
        100 rms_worst / the rigid row's rms_worst, and the same of the nominal RMS, %
        (None without a rigid row or where the rigid move leaves nothing).
    acceleration : float or None
        The peak acceleration of the move the shaper is applied to, travel unit per s^2.
    smoothing : float or None
        Klipper's smoothing at ``acceleration``, travel unit (m or rad); None unshaped.
    max_acceleration : float or None
        Klipper's max_accel for the smoothing target, travel unit per s^2 (inf for no
        smoothing); None unshaped.
    """

    method: str
    t_move: float
    rms_worst: float
    vibration_percent: float | None
    vibration_nominal_percent: float | None
    acceleration: float | None
    smoothing: float | None
    max_acceleration: float | None

    def to_dict(self) -> dict:
        """The fields as a dict.

        Returns
        -------
        dict
            Every attribute (SI units: s, output units, %, unit per s^2, unit); an
            infinite ``max_acceleration`` as None.
        """
        out = dict(self.__dict__)
        if out["max_acceleration"] is not None and not math.isfinite(out["max_acceleration"]):
            out["max_acceleration"] = None
        return out


@dataclass(frozen=True)
class Recommendation:
    """The row to use for a goal, why, and every row's Klipper figures.

    Attributes
    ----------
    method : str
        The recommended row.
    goal : str
        ``max_residual``, ``max_time`` or ``default`` (see :func:`recommend`).
    target : float or None
        epsilon (output units), T (s), or the default's budget (s; None without one).
    reason : str
        One sentence, from the numbers.
    warnings : tuple of str
        E.g. the thesis rule worse than the rigid move.
    figures : tuple of RowFigures
        One per row, in the table's order.
    unit : str
        The travel's unit (``m``, ``rad``, ...).
    scv, smoothing_target : float or None
        Klipper's 5 mm/s and 0.12 mm in that unit (per s), None where it has no
        smoothing.
    reach : float
        For a rotary joint, the distance from it at which they are Klipper's, m.
    """

    method: str
    goal: str
    target: float | None
    reason: str
    warnings: tuple[str, ...]
    figures: tuple[RowFigures, ...]
    unit: str
    scv: float | None
    smoothing_target: float | None
    reach: float = 1.0

    def figure(self, method: str) -> RowFigures:
        """The figures of one row.

        Parameters
        ----------
        method : str
            Its name.

        Returns
        -------
        RowFigures
        """
        for one in self.figures:
            if one.method == method:
                return one
        raise ResvibError(f"method = {method!r}: not in this table")

    def to_dict(self) -> dict:
        """The ``recommendation`` of ``resvib design --json`` (SI units).

        Returns
        -------
        dict
            ``method``, ``goal``, ``target``, ``reason``, ``warnings``, ``unit``, ``scv``
            (unit/s), ``smoothing_target`` (unit), ``reach`` (m, a rotary joint's; else
            None) and ``rows`` (each
            :meth:`RowFigures.to_dict`).
        """
        return {"method": self.method, "goal": self.goal, "target": self.target,
                "reason": self.reason, "warnings": list(self.warnings), "unit": self.unit,
                "scv": self.scv, "smoothing_target": self.smoothing_target,
                "reach": self.reach if self.unit == "rad" else None,
                "rows": [one.to_dict() for one in self.figures]}

    def lines(self) -> list[str]:
        """The text of the recommendation.

        Returns
        -------
        list of str
            Klipper's figures per row (smoothing in mm or mrad, max accel in the travel's
            unit per s^2), the recommended row with its reason, the warnings.
        """
        milli = {"m": "mm", "rad": "mrad"}.get(self.unit)
        head = ("Klipper's figures: vibr % = worst residual RMS within the band over the "
                "rigid move's")
        if milli is not None:
            head += (f"; smoothing ({milli}) at the row's acceleration with scv "
                     f"{1e3 * self.scv:.4g} {milli}/s; max accel ({self.unit}/s^2) keeping "
                     f"smoothing <= {1e3 * self.smoothing_target:.4g} {milli}")
            if self.unit == "rad":
                head += f" (Klipper's mm at {self.reach:g} m from the joint)"
        out = [head, f"{'method':<10}{'vibr %':>9}{'smoothing':>11}{'max accel':>11}"]
        for one in self.figures:
            vibration = ("-" if one.vibration_percent is None
                         else f"{one.vibration_percent:.2f}")
            smooth = "-" if one.smoothing is None else f"{1e3 * one.smoothing:.4f}"
            top = ("-" if one.max_acceleration is None else "inf"
                   if not math.isfinite(one.max_acceleration) else f"{one.max_acceleration:.4g}")
            out.append(f"{one.method:<10}{vibration:>9}{smooth:>11}{top:>11}")
        out.append(f"recommended: {self.method}: {self.reason}")
        out += [f"warning: {text}" for text in self.warnings]
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())


def _travel_scale(result, reach: float) -> tuple[str, float | None, float | None]:
    """(unit, scv, smoothing target) of the table's travel."""
    unit = result.input_unit or ("rad" if result.inputs.get("rotational") else "m")
    if unit == "m":
        return unit, KLIPPER_SCV, KLIPPER_TARGET_SMOOTHING
    if unit == "rad":
        reach = check_positive("reach", reach)
        return unit, KLIPPER_SCV / reach, KLIPPER_TARGET_SMOOTHING / reach
    return unit, None, None


def _ratio(value: float, reference: float) -> str:
    return f"{value / reference:.3g} times" if reference > 0 else "more than"


def _percent(value: float, reference: float | None) -> float | None:
    return None if reference is None or not reference > 0 else 100.0 * value / reference


def row_figures(result, reach: float = 1.0) -> tuple[RowFigures, ...]:
    """Klipper's figures of every row of a design table (see the module notes).

    Parameters
    ----------
    result : DesignResult
        The design table.
    reach : float
        For a rotary joint, the distance (m) at which Klipper's 0.12 mm and 5 mm/s are
        taken; default 1 m.

    Returns
    -------
    tuple of RowFigures
        One per row, in the table's order.
    """
    _, scv, target = _travel_scale(result, reach)
    rigid = next((row for row in result.rows if row.method == "rigid"), None)
    out = []
    for row in result.rows:
        accel = smoothing = top = None
        if row.shaper is not None and scv is not None:
            base = row.base
            accel = row.scale * max(abs(float(base.max_acceleration)),
                                    abs(float(base.max_deceleration)))
            smoothing = klipper_smoothing(row.shaper, accel, scv)
            top = klipper_max_acceleration(row.shaper, scv, target)
        out.append(RowFigures(
            row.method, float(row.profile.t_move), row.rms_worst,
            _percent(row.rms_worst, None if rigid is None else rigid.rms_worst),
            _percent(row.rms_displacement, None if rigid is None else rigid.rms_displacement),
            accel, smoothing, top))
    return tuple(out)


def _quietest(rows, tie: float):
    """The quietest of ``rows`` (smallest rms_worst; within ``tie`` of it, the shortest)."""
    low = min(row.rms_worst for row in rows)
    return min((row for row in rows if row.rms_worst <= low + tie),
               key=lambda row: float(row.profile.t_move))


def _shortest(rows, tie: float):
    """The shortest of ``rows`` (within 1e-9 s of it, the quietest)."""
    low = min(float(row.profile.t_move) for row in rows)
    return _quietest([row for row in rows if float(row.profile.t_move) <= low + _TIME_TIE],
                     tie)


def recommend(result, max_residual: float | None = None, max_time: float | None = None,
              reach: float = 1.0) -> Recommendation:
    """The row of a design table to use for a goal, and why (see the module notes).

    Parameters
    ----------
    result : DesignResult
        The design table.
    max_residual : float, optional
        epsilon, output units: the shortest row with rms_worst <= epsilon (default the
        table's own ``max_residual``).
    max_time : float, optional
        T, s: the quietest row with t_move <= T (default the table's own ``max_time``);
        ignored when ``max_residual`` is given.
    reach : float
        See :func:`row_figures`, m.

    Returns
    -------
    Recommendation
    """
    rows = list(result.rows)
    if not rows:
        raise ResvibError("result: the design table has no rows")
    if max_residual is None and max_time is None:
        max_residual = result.inputs.get("max_residual")
        max_time = result.inputs.get("max_time")
    rigid = next((row for row in rows if row.method == "rigid"), None)
    tie = _TIE * (rigid.rms_worst if rigid is not None else min(r.rms_worst for r in rows))
    unit = result.output_unit or "output units"
    band = f"within +-{100 * result.band:.4g} %"

    def said(row) -> str:
        text = f"t_m {float(row.profile.t_move):.4g} s, worst residual {row.rms_worst:.3e} {unit}"
        if rigid is not None and rigid.rms_worst > 0 and row is not rigid:
            text += f" ({100 * row.rms_worst / rigid.rms_worst:.3g} % of the rigid move's)"
        return text

    def runner_up(chosen, pool, what: str) -> str:
        others = [row for row in pool if row is not chosen]
        if not others:
            return ""
        other = _quietest(others, tie) if what == "quiet" else _shortest(others, tie)
        return f"; next {other.method}, {said(other)}"

    if max_residual is not None:
        eps = check_positive("max_residual", max_residual)
        goal, target = "max_residual", eps
        meeting = [row for row in rows if row.rms_worst <= eps * (1.0 + _MEET)]
        if meeting:
            chosen = _shortest(meeting, tie)
            reason = (f"the shortest row whose worst residual {band} is <= {eps:.3g} {unit}: "
                      f"{said(chosen)}" + runner_up(chosen, meeting, "short"))
        else:
            chosen = _quietest(rows, tie)
            reason = (f"no row keeps the worst residual {band} <= {eps:.3g} {unit}; the "
                      f"quietest is {said(chosen)}")
    else:
        rule = next((row for row in rows if row.method == "rule"), None)
        if max_time is not None:
            goal, target = "max_time", check_positive("max_time", max_time)
            budget = f"t_m <= {target:.4g} s"
        elif rule is not None:
            goal, target = "default", float(rule.profile.t_move)
            budget = f"t_m <= the rule's {target:.4g} s"
        else:
            goal, target, budget = "default", None, ""
        within = [row for row in rows if target is None
                  or float(row.profile.t_move) <= target + _TIME_TIE]
        if within:
            chosen = _quietest(within, tie)
            reason = (f"the quietest row {band}" + (f" with {budget}" if budget else "")
                      + f": {said(chosen)}" + runner_up(chosen, within, "quiet"))
        else:
            chosen = _shortest(rows, tie)
            reason = f"no row has {budget}; the shortest is {said(chosen)}"
    warnings = []
    rule = next((row for row in rows if row.method == "rule"), None)
    if rule is not None and rigid is not None and (
            rule.rms_worst > rigid.rms_worst or rule.rms_displacement > rigid.rms_displacement):
        warnings.append(
            f"the thesis rule is worse than the plain time-optimal move (rigid): "
            f"{_ratio(rule.rms_displacement, rigid.rms_displacement)} its residual RMS and "
            f"{_ratio(rule.rms_worst, rigid.rms_worst)} its worst {band}, "
            f"{float(rule.profile.t_move - rigid.profile.t_move):.3g} s longer; do not use "
            "the rule on this machine")
    unit_in, scv, smoothing_target = _travel_scale(result, reach)
    return Recommendation(chosen.method, goal, target, reason + ".", tuple(warnings),
                          row_figures(result, reach), unit_in, scv, smoothing_target,
                          float(reach))
