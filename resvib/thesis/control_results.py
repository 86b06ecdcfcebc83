"""Reproductions of thesis section 2.4: PID control of the 4-DOF chain.

Tables 2.4-2.5 (Newmark and analytic columns) and Figures 2.15, 2.17-2.21, plus a
comparison of the thesis' hand-picked gains with optimal PID gains and LQR.

Each table cell carries two computations beside the published number:

``computed``
    the quantity as the thesis states it, on the physically consistent loop: the
    base motion z acts through k1 z + c1 z' (eq. 2.25) in the loop as well (eq. 2.42
    as printed), C = 0 means every damper is 0; t_s is the last exit from the
    two-sided +-2 % band ("decreases and stays within 2 percent of its final value").
``thesis_reading``
    what reproduces the printed numbers: the analytic column uses
    H_CL = (c1 s + k1) H41 G1 / (1 + k1 G1 H_avg), c1 in the numerator only, and keeps
    c1 = 1.5 N s/m in that numerator for the undamped table too; the Newmark column
    loads u = [k1 z, 0, 0, 0] (no c1 z'); t_s is the last time x4 is *below*
    (1 - 2 %) of the final value.

Common to both (the thesis' definitions, docs/design.md section 5): 60 s run, final value
= mean of x4 over the last 5 s, e_ss = 1 - final value, RMS of x4 over the whole run,
overshoot = 100 (max - final)/1 relative to the unit step and printed only where x4
exceeds the step; Newmark gamma = 0, dt = 1 ms, error from the previous step's average
position, the step as a unit-area trapezoidal velocity pulse of 4 steps.
"""

from __future__ import annotations

import copy
import functools
import inspect
import math
from collections.abc import Callable

import numpy as np

from .. import metrics
from ..control import PID, SampledLoop, pid_loop
from ..control.loop import PULSE_STEPS
from ..control.lqr import compare_controllers, lqr_benchmark
from ..control.tuning import TuneResult, tune_pid
from ..signals import time_grid
from . import published_control as published
from .chain_results import thesis_chain
from .reproduce import Reproduction, printed_half_unit, register

__all__ = [
    "DT", "READING_CONVENTIONS", "TEXT_CONVENTIONS", "T_END", "physical_analytic",
    "physical_newmark", "table_rows", "thesis_analytic", "thesis_newmark", "tuned_pid",
    "verdicts",
]

#: Run length of Tables 2.4-2.5, s.
T_END = 60.0
#: Newmark step and analytic sample step, s.
DT = 1e-3

#: Metric definitions of the thesis text (two-sided band).
TEXT_CONVENTIONS = metrics.Conventions(
    "thesis text", final_value="window", final_window=5.0, settling_side="both",
    overshoot_relative_to="reference",
)
#: Metric definitions that reproduce the thesis' printed numbers.
READING_CONVENTIONS = metrics.CONVENTIONS["thesis"]

_LABELS = {"ts": "t_s (s)", "ess": "e_ss", "rms": "RMS", "overshoot": "overshoot %"}
_METHODS = ("Newmark", "analytic")


def _row_label(gains) -> str:
    kp, ki, kd = gains
    return f"Kp={kp:g}, Ki={ki:g}, Kd={kd:g}"


# ------------------------------------------------------------------ responses
def _tf_step(num, den, t_end: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The step response of num/den on the grid: computed once per process for each
    (num, den, t_end, dt) (tables and figures share their runs); copies."""
    key = (tuple(np.asarray(num, dtype=float).tolist()),
           tuple(np.asarray(den, dtype=float).tolist()), float(t_end), float(dt))
    return tuple(a.copy() for a in _tf_step_once(*key))


@functools.lru_cache(maxsize=64)
def _tf_step_once(num: tuple, den: tuple, t_end: float, dt: float):
    import control

    times = time_grid(t_end, dt)
    response = control.step_response(control.tf(np.array(num), np.array(den)), times)
    return times, np.asarray(response.outputs, dtype=float).reshape(-1)


def physical_analytic(damped: bool, gains, t_end: float = T_END, dt: float = DT):
    """x4 step response of the physically consistent loop (eq. 2.42 as printed).

    Gains (0, 0, 0) mean control off: z follows the reference (open loop).

    Parameters
    ----------
    damped : bool
        The damped chain (Table 2.4) or the undamped one (Table 2.5).
    gains : (Kp, Ki, Kd)
        PID gains (m/m, 1/s, s).
    t_end, dt : float
        Run length and sample step, s.

    Returns
    -------
    times : ndarray
        s.
    x4 : ndarray
        The last mass's displacement for a unit step reference, m per m.
    """
    chain = thesis_chain(damped)
    if not any(gains):
        return _tf_step(*chain.base_transfer(), t_end, dt)
    return _tf_step(*chain.closed_loop(gains, feedback_damping=True), t_end, dt)


def thesis_analytic(damped: bool, gains, t_end: float = T_END, dt: float = DT):
    """x4 step response as the thesis' analytic column computed it.

    (c1 s + k1) H41 G1 / (1 + k1 G1 H_avg) with the damped chain's c1 = 1.5 N s/m in
    the numerator for both tables; H from the damped or undamped matrices.

    Parameters
    ----------
    damped, gains, t_end, dt
        See :func:`physical_analytic`.

    Returns
    -------
    times, x4 : ndarray
        See :func:`physical_analytic`.
    """
    return _tf_step(*_thesis_transfer(damped, gains), t_end, dt)


def _thesis_transfer(damped: bool, gains) -> tuple[np.ndarray, np.ndarray]:
    """(numerator, denominator) of the thesis' analytic column (see thesis_analytic)."""
    full, chain = thesis_chain(True), thesis_chain(damped)
    c1, k1 = full.dampers[0], full.springs[0]
    if not any(gains):
        num, den = chain.receptance()
        return np.polymul([c1, k1], num), den
    num, den = chain.closed_loop(gains, feedback_damping=False)
    if not damped:  # the undamped chain's numerator carries k1 only
        num = np.polymul([c1 / k1, 1.0], num)
    return num, den


def _sampled_loop(chain, gains, input_derivatives: bool, dt: float) -> SampledLoop:
    """The Newmark + PID loop of the chain (gains 0: control off, z = the reference): the
    one loop both the run and the discrete verdict use (the feed-forward that control off
    takes acts on the reference only, so the one-step map is that of the bare gains)."""
    law = PID(*gains, feedforward=0.0 if any(gains) else 1.0)
    return SampledLoop(chain.linear_model(), law, dt, sensor="average",
                       input_derivatives=input_derivatives)


def _newmark(loop: SampledLoop, t_end: float):
    """x4 by Newmark with the PID inside: (times, x4)."""
    response = loop.run(t_end)
    return response.time, response.output("x4")


def _chain_newmark(damped: bool, gains, input_derivatives: bool, t_end: float, dt: float,
                   loop: SampledLoop | None = None):
    """:func:`_newmark` of the thesis chain's loop (``loop``, if its caller built it for a
    verdict), run once per process for each (damped, gains, input_derivatives, t_end, dt):
    the tables and the figures share their runs. Copies."""
    key = (bool(damped), tuple(float(g) for g in gains), bool(input_derivatives),
           float(t_end), float(dt))
    if key not in _RUNS:
        if loop is None:
            loop = _sampled_loop(thesis_chain(damped), key[1], input_derivatives, dt)
        _RUNS[key] = _newmark(loop, t_end)
    return tuple(a.copy() for a in _RUNS[key])


#: The runs of :func:`_chain_newmark` by their key (some 40 of 60 s each: ~30 MB).
_RUNS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def _verdicts(loop: SampledLoop, gains):
    """(continuous, discrete) Stability of a loop of :func:`_sampled_loop`."""
    return (pid_loop(loop.plant, gains, input_derivatives=loop.input_derivatives).stability,
            loop.stability())


def verdicts(chain, gains, input_derivatives: bool = True, dt: float = DT):
    """(continuous, discrete) :class:`~resvib.control.Stability` of the chain's PID loop:
    the continuous poles and the Newmark + PID one-step map at ``dt``.

    Parameters
    ----------
    chain : Chain
        The plant.
    gains : (Kp, Ki, Kd)
        PID gains (m/m, 1/s, s).
    input_derivatives : bool
        The base acts through k1 and c1 (True) or k1 only (the thesis' Newmark load).
    dt : float
        Newmark step, s.

    Returns
    -------
    continuous, discrete : Stability
    """
    return _verdicts(_sampled_loop(chain, gains, input_derivatives, dt), gains)


def physical_newmark(damped: bool, gains, t_end: float = T_END, dt: float = DT):
    """x4 by Newmark + PID with u = k1 z + c1 z' (eq. 2.25).

    Parameters
    ----------
    damped, gains, t_end, dt
        See :func:`physical_analytic`.

    Returns
    -------
    times, x4 : ndarray
        See :func:`physical_analytic`.
    """
    return _chain_newmark(damped, gains, True, t_end, dt)


def thesis_newmark(damped: bool, gains, t_end: float = T_END, dt: float = DT):
    """x4 by Newmark + PID as the thesis ran it: u = [k1 z, 0, 0, 0].

    Parameters
    ----------
    damped, gains, t_end, dt
        See :func:`physical_analytic`.

    Returns
    -------
    times, x4 : ndarray
        See :func:`physical_analytic`.
    """
    return _chain_newmark(damped, gains, False, t_end, dt)


def _metrics(times, y, conventions, stable: bool) -> dict[str, float | None]:
    m = metrics.step_metrics(times, y, conventions=conventions, stable=stable)
    return {"ts": m.SettlingTime, "ess": m.SteadyStateError, "rms": m.RMS,
            "overshoot": m.Overshoot}


def table_rows(damped: bool) -> list[dict]:
    """Computed rows of Table 2.4 (damped) or 2.5 (undamped), cached per process.

    Parameters
    ----------
    damped : bool
        Table 2.4 (the damped chain) or Table 2.5 (undamped).

    Returns
    -------
    list of dict
        Per printed row: ``gains``, ``published`` (the printed pairs), ``computed`` and
        ``reading``, each {metric: (Newmark, analytic)} (t_s in s, e_ss and RMS in m,
        overshoot in %), and ``stability`` (physical and thesis-scheme (continuous,
        discrete) :class:`~resvib.control.Stability` pairs at dt = 1 ms
        (:func:`verdicts`); for gains 0 those of the plant). t_s and e_ss are None where
        the loop is not asymptotically stable (the undamped plant without control).
        ``variants``: figures of the same runs under other conventions that the notes
        quote: ``two_sided_ts`` (s, the reading's analytic run with the two-sided band),
        ``dc_gain_ts`` (s, with the DC gain as the final value), ``bare_overshoot`` (%,
        the physical analytic run under the reading's conventions) and ``grazing`` (y/final
        at the lower-band minimum at t_s of the reading's Newmark run and the lowest one
        after it, dimensionless).
    """
    return copy.deepcopy(_table_rows(bool(damped)))


@functools.lru_cache(maxsize=2)
def _table_rows(damped: bool) -> list[dict]:
    table = published.TABLE_2_4 if damped else published.TABLE_2_5
    chain = thesis_chain(damped)
    rows = []
    for entry in table:
        gains = entry["gains"]
        # physical loop, and the thesis' loop (k1 only in the feedback path), at 1 ms: each
        # built once, for its verdict and its run (shared with the figures)
        loops = {key: _sampled_loop(chain, gains, key == "computed", DT)
                 for key in ("computed", "reading")}
        physical = _verdicts(loops["computed"], gains)
        scheme = _verdicts(loops["reading"], gains)
        runs = {
            "computed": (_chain_newmark(damped, gains, True, T_END, DT, loops["computed"]),
                         physical_analytic(damped, gains), TEXT_CONVENTIONS, physical),
            "reading": (_chain_newmark(damped, gains, False, T_END, DT, loops["reading"]),
                        thesis_analytic(damped, gains),
                        READING_CONVENTIONS, scheme),
        }
        row = {"gains": gains, "published": entry, "stability": (physical, scheme)}
        for key, (newmark, analytic, conventions, (continuous, discrete)) in runs.items():
            first = _metrics(*newmark, conventions, continuous.stable and discrete.stable)
            second = _metrics(*analytic, conventions, continuous.stable)
            row[key] = {m: (first[m], second[m]) for m in published.TABLE_METRICS}
        row["variants"] = _variants(damped, gains, runs, row["reading"]["ts"][0])
        rows.append(row)
    return rows


def _variants(damped: bool, gains, runs: dict, newmark_ts) -> dict:
    """The figures of one row's runs under other conventions (see :func:`table_rows`)."""
    import dataclasses

    (newmark, analytic, _, _), physical = runs["reading"], runs["computed"][1]
    num, den = _thesis_transfer(damped, gains)
    gain = float(np.polyval(num, 0.0) / np.polyval(den, 0.0))
    dc = dataclasses.replace(READING_CONVENTIONS, final_value="dcgain")
    return {
        "two_sided_ts": metrics.step_metrics(*analytic,
                                             conventions=TEXT_CONVENTIONS).SettlingTime,
        "dc_gain_ts": metrics.step_metrics(*analytic, conventions=dc,
                                           final_value=gain).SettlingTime,
        "bare_overshoot": metrics.step_metrics(*physical,
                                               conventions=READING_CONVENTIONS).Overshoot,
        "grazing": (math.nan, math.nan) if newmark_ts is None
        else _band_minima(*newmark, newmark_ts),
    }


def _add_table(rep: Reproduction, damped: bool) -> list[dict]:
    rows = table_rows(damped)
    roundoff = []
    for row in rows:
        label = _row_label(row["gains"])
        for metric in published.TABLE_METRICS:
            for i, method in enumerate(_METHODS):
                printed = row["published"][metric][i]
                computed = row["computed"][metric][i]
                reading = row["reading"][metric][i]
                if metric == "ess" and any(row["gains"][1:2]):
                    # PI(D) rows: e_ss is round-off on both sides (|e| < 1e-11)
                    roundoff.append((label, method, printed, reading))
                    continue
                rep.add(label, f"{_LABELS[metric]} {method}", printed, computed, reading)
    rep.notes += _table_notes(rows, damped, roundoff)
    return rows


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"




def _agreement(rows, key: str) -> tuple[int, int, float]:
    """(cells within 0.5 %, cells compared, worst |deviation|) of one column kind."""
    within, total, worst = 0, 0, 0.0
    for row in rows:
        for metric in published.TABLE_METRICS:
            if metric == "ess" and row["gains"][1] != 0:
                continue
            for i in range(2):
                printed, value = row["published"][metric][i], row[key][metric][i]
                if printed in (None, 0) or value is None:
                    continue
                deviation = abs(value - printed) / abs(printed)
                total += 1
                within += deviation <= 0.005
                worst = max(worst, deviation)
    return within, total, worst


def _band_minima(times, y, t_s: float) -> tuple[float, float]:
    """y/final at the local minimum where the lower band is last left (t_s) and the lowest
    local minimum after it: how near the band edge the response grazes."""
    final = metrics.steady_state_value(times, y, READING_CONVENTIONS.final_window)
    ratio = np.asarray(y) / final
    inner = np.flatnonzero((ratio[1:-1] < ratio[:-2]) & (ratio[1:-1] <= ratio[2:])) + 1
    before = inner[times[inner] <= t_s + DT]
    after = inner[times[inner] > t_s + DT]
    if not (before.size and after.size):
        return math.nan, math.nan
    return float(ratio[before[-1]]), float(ratio[after].min())


def _table_notes(rows, damped: bool, roundoff) -> list[str]:
    within_r, total_r, worst_r = _agreement(rows, "reading")
    within_c, total_c, worst_c = _agreement(rows, "computed")
    system = "damped" if damped else "undamped (C = 0)"
    band = 100 * READING_CONVENTIONS.settling_threshold
    by_gains = {row["gains"]: row for row in rows}
    notes = [
        f"Chain of Figure 2.1, {system}, PID on the average of x1..x4 driving the base "
        "z, x4 judged, unit step. 'computed' = the physically consistent loop (z acts "
        "through k1 z + c1 z' in the loop as in eq. 2.25/2.42) with the thesis' stated "
        f"definitions (two-sided {100 * TEXT_CONVENTIONS.settling_threshold:g} % band); "
        "'thesis reading' = the variant that reproduces the printed numbers: analytic "
        "with c1 in the numerator of eq. 2.42 only, Newmark with u = [k1 z, 0, 0, 0], t_s "
        f"= last time below {100 - band:g} % of the final value. Both: {T_END:g} s, final "
        f"value = mean over the last {READING_CONVENTIONS.final_window:g} s, e_ss = 1 - "
        "final, RMS over the run, overshoot = 100 (max - final)/1 and '-' where x4 never "
        f"exceeds the step; Newmark gamma = {SampledLoop.gamma:g}, dt = {1e3 * DT:g} ms, "
        f"unit-area {PULSE_STEPS}-step velocity pulse.",
        f"Thesis reading: {within_r} of {total_r} compared cells within 0.5 % "
        f"(worst {100 * worst_r:.2f} %). Physically consistent computation: {within_c} "
        f"of {total_c} (worst {100 * worst_c:.2f} %).",
    ]
    if damped:
        failing = "(see table-2.5)"
    else:
        failing = "(" + "; ".join(
            f"{_row_label(g)}: {_fmt(by_gains[g]['variants']['two_sided_ts'])} s against "
            f"{by_gains[g]['published']['ts'][1]:g} s" for g in ((0.5, 0.0, 0.2), (0.5, 3.0, 0.2))
        ) + ")"
    notes.append(
        "t_s: docs/design.md section 5 reads the thesis as the last exit from the two-sided "
        f"+-{band:g} % band. That fails two undamped cells of the analytic column "
        f"{failing}: a late peak above +{band:g} % is ignored by the thesis. The last time "
        f"below -{band:g} % fits every cell but those named below."
    )
    if damped:
        slow = [row for row in rows if row["gains"][0] > 0.05 and row["gains"][1] == 0
                and row["gains"][2] < 0.1]
        drops = [1 - row["computed"]["ts"][i] / row["published"]["ts"][i]
                 for row in slow for i in range(2)]
        p_row = by_gains[(0.5, 0.0, 0.0)]
        pid = [row["published"]["overshoot"][i] - row["computed"]["overshoot"][i]
               for row in rows if row["gains"][1] > 0 for i in range(2)]
        notes.append(
            "The thesis variant of eq. 2.42 (c1 in the numerator only) is needed for the "
            "P and PD rows and the overshoots: with c1 s + k1 in the feedback path too "
            f"(physical), t_s of the P rows drops by {100 * min(drops):.0f}-"
            f"{100 * max(drops):.0f} % ({_row_label(p_row['gains'])}: "
            f"{p_row['computed']['ts'][1]:.2f} s analytic, {p_row['computed']['ts'][0]:.2f}"
            f" s Newmark, against {p_row['published']['ts'][1]:g} and "
            f"{p_row['published']['ts'][0]:g} s printed) and the PID overshoots by "
            f"{min(pid):.2f}-{max(pid):.2f} points, while e_ss and RMS barely move. The "
            "thesis' Newmark matches its analytic variant because both leave c1 z' out of "
            "the loop."
        )
        weak, off = by_gains[(0.05, 0.0, 0.0)], by_gains[(0.0, 0.0, 0.0)]
        notes.append(
            f"Unresolved: the analytic t_s of {_row_label(weak['gains'])} prints "
            f"{weak['published']['ts'][1]:g} s; resvib gives {weak['reading']['ts'][1]:g} s "
            f"(two-sided {weak['computed']['ts'][1]:g} s on the physical loop), the thesis' "
            f"own Newmark column {weak['published']['ts'][0]:g} s. With the DC gain as the "
            f"final value instead of the {READING_CONVENTIONS.final_window:g} s mean it would "
            f"be {_fmt(weak['variants']['dc_gain_ts'])} s, but then the control-off row "
            f"would not match ({_fmt(off['variants']['dc_gain_ts'])} s against "
            f"{off['published']['ts'][1]:g} s), so this cell alone seems to have used "
            "another final value."
        )
    else:
        full = thesis_chain(True)
        bare, kept, printed_ts = [], [], []
        for row in rows:
            if not any(row["gains"]):
                continue
            bare_overshoot = row["variants"]["bare_overshoot"]
            if row["published"]["overshoot"][1] is not None:
                bare.append((row["published"]["overshoot"][1] - bare_overshoot,
                             bare_overshoot, row["published"]["overshoot"][1]))
                kept.append(row["reading"]["overshoot"][1])
            printed_ts.append((row["reading"]["ts"][1], row["published"]["ts"][1]))
        low = max(bare)
        off_row = by_gains[(0.0, 0.0, 0.0)]
        kept = [off_row["reading"]["overshoot"][1]] + kept
        notes.append(
            "Undamped analytic column: with c1 = 0 in the numerator (C = 0 everywhere) the "
            f"overshoots come out {min(b[0] for b in bare):.2f}-{max(b[0] for b in bare):.2f}"
            f" points low (e.g. {low[1]:.2f} % against {low[2]:g} %); keeping the damped "
            f"chain's c1 = {full.dampers[0]:g} N s/m in (c1 s + k1) reproduces all of them "
            "to the printed digits (" + ", ".join(f"{v:.2f}" for v in kept) + ") and t_s "
            + ", ".join(f"{v:.4g}" + ("" if abs(v - p) <= printed_half_unit(p)
                                      else f" (printed {p:g})") for v, p in printed_ts)
            + ": the thesis set C = 0 in the matrices but not in the numerator factor."
        )
        pd = [row for row in rows if row["gains"][1] == 0 and 0 < row["gains"][2] < 0.1]
        grazing = [row["variants"]["grazing"] for row in pd]
        notes.append(
            "Unresolved (undamped Newmark column): the open-loop row (control off, no "
            f"settling) prints RMS {off_row['published']['rms'][0]:g} and overshoot "
            f"{off_row['published']['overshoot'][0]:g} %, against "
            f"{off_row['reading']['rms'][0]:.5g} and {off_row['reading']['overshoot'][0]:.4g}"
            f" % by Newmark at {1e3 * DT:g} ms and {off_row['reading']['rms'][1]:.5g}/"
            f"{off_row['reading']['overshoot'][1]:.2f} analytically; an undamped response's "
            f"maximum over {T_END:g} s depends on the phase alignment of the four modes, and "
            "no step, pulse length or gamma tried offline (0.5-10 ms, 1-200 steps) gives "
            "both printed numbers. The two lightly damped PD rows print t_s "
            + " and ".join(f"{row['published']['ts'][0]:g}" for row in pd) + " s against "
            + " and ".join(f"{row['reading']['ts'][0]:.2f}" for row in pd) + " s by "
            "Newmark (the thesis' own analytic column gives "
            + " and ".join(f"{row['published']['ts'][1]:.2f}" for row in pd) + " s, resvib's "
            + " and ".join(f"{row['reading']['ts'][1]:.2f}" for row in pd) + " s): the "
            "response grazes the band edge there (the minimum at t_s and the lowest one after "
            "it lie at " + " and ".join(f"{a:.4f} / {b:.4f}" for a, b in grazing)
            + f" of the final value, the edge at {1 - band / 100:g}), so t_s hops between "
            "peaks for a change of the signal of a few tenths of a percent."
        )
    if roundoff:
        printed = ", ".join(f"{p:.3g}" for _, _, p, _ in roundoff)
        largest = max(abs(r) for _, _, _, r in roundoff if r is not None)
        notes.append(
            "e_ss of the PI(D) rows is round-off on both sides (printed " + printed +
            f"; resvib |e_ss| <= {largest:.1e}): not compared cell by cell."
        )
    stability = []
    for row in rows:
        (physical, physical_map), (_, scheme_map) = row["stability"]
        if not any(row["gains"]):
            continue
        stability.append(
            f"{_row_label(row['gains'])}: worst pole {physical.worst.real:.4g}"
            f"{physical.worst.imag:+.4g}j 1/s, Newmark+PID spectral radius "
            f"{physical_map.margin:.6f} (thesis scheme {scheme_map.margin:.6f})"
        )
    notes.append("Stability at dt = 1 ms (continuous poles of the physical loop; spectral "
                 "radius of the Newmark+PID one-step map): " + "; ".join(stability) + ".")
    return notes


@register("table-2.4", "Closed-loop results for the damped chain (PID, Newmark and analytic)")
def _table_2_4(rep: Reproduction) -> None:
    _add_table(rep, damped=True)


@register("table-2.5", "Closed-loop results for the undamped chain (PID, Newmark and analytic)")
def _table_2_5(rep: Reproduction) -> None:
    _add_table(rep, damped=False)


# -------------------------------------------------------------------- figures
def _axes(rows: int, path, draw: Callable) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(rows, 1, figsize=(7.0, 2.6 * rows + 0.6), squeeze=False)
    try:
        draw([ax for ax in axes[:, 0]])
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)


def _reference(ax) -> None:
    """The unit-step reference, named in the legend (the figures keep the thesis' 10 s)."""
    ax.axhline(1.0, color="k", lw=0.6, ls="--", label="reference: unit step (1 m)")


def _window(times, y, t_max):
    keep = times <= t_max
    return times[keep], y[keep]


def _figure_newmark(damped: bool, gains, title: str, t_max: float = 10.0):
    def draw(path) -> None:
        def plot(axes):
            ax = axes[0]
            ax.plot(*_window(*thesis_newmark(damped, (0, 0, 0), t_max), t_max),
                    label="control off", color="0.6")
            ax.plot(*_window(*thesis_newmark(damped, gains, t_max), t_max),
                    label=f"Newmark, {_row_label(gains)}")
            _reference(ax)
            ax.set(xlabel="time (s)", ylabel="x4 (m per m of step)", title=title)
            ax.legend(loc="upper right", fontsize=8)
            ax.grid(alpha=0.3)

        _axes(1, path, plot)

    return draw


def _figure_analytic(damped: bool, gains, title: str, t_max: float = 10.0,
                     newmark: bool = False):
    def draw(path) -> None:
        def plot(axes):
            ax = axes[0]
            ax.plot(*_window(*thesis_analytic(damped, (0, 0, 0), t_max), t_max),
                    label="control off (analytic)", color="0.6")
            ax.plot(*_window(*thesis_analytic(damped, gains, t_max), t_max),
                    label=f"analytic, {_row_label(gains)}")
            if newmark:
                ax.plot(*_window(*thesis_newmark(damped, gains, t_max), t_max), "--",
                        label="Newmark")
            _reference(ax)
            ax.set(xlabel="time (s)", ylabel="x4 (m per m of step)", title=title)
            ax.legend(loc="upper right", fontsize=8)
            ax.grid(alpha=0.3)

        _axes(1, path, plot)

    return draw


def _figure_2_20_21(damped: bool):
    key = "figure-2.20" if damped else "figure-2.21"
    system = "damped" if damped else "undamped"

    def draw(path) -> None:
        def plot(axes):
            for ax, letter, gains in zip(axes, "abc", published.FIGURE_GAINS[key],
                                         strict=True):
                t_max = 10.0
                ax.plot(*_window(*thesis_analytic(damped, (0, 0, 0), t_max), t_max),
                        label="open loop", color="0.6")
                ax.plot(*_window(*thesis_analytic(damped, gains, t_max), t_max),
                        label="closed loop, analytic")
                ax.plot(*_window(*thesis_newmark(damped, gains, t_max), t_max), "--",
                        label="closed loop, Newmark")
                _reference(ax)
                ax.set(xlabel="time (s)", ylabel="x4 (m per m of step)",
                       title=f"{letter}) {_row_label(gains)}")
                ax.grid(alpha=0.3)
                ax.legend(loc="upper right", fontsize=7)
            number = key.split("-")[1]
            axes[0].figure.suptitle(f"Figure {number}: {system} chain (thesis reading)")

        _axes(3, path, plot)

    return draw


def _figure_cells(rep: Reproduction, damped: bool, gains, t_end: float = 10.0) -> None:
    """Peak, settling and Newmark-vs-analytic gap of a figure's closed loop."""
    loop = _sampled_loop(thesis_chain(damped), gains, False, DT)  # the thesis' scheme
    continuous, discrete = _verdicts(loop, gains)
    t_a, y_a = thesis_analytic(damped, gains, T_END)
    t_n, y_n = _chain_newmark(damped, gains, False, T_END, DT, loop)
    m = metrics.step_metrics(t_a, y_a, conventions=READING_CONVENTIONS)
    gap = float(np.max(np.abs(y_n - np.interp(t_n, t_a, y_a))))
    label = _row_label(gains)
    rep.add(label, "peak of x4 (analytic)", None, float(np.max(y_a)))
    rep.add(label, "t_s (s, analytic)", None, m.SettlingTime)
    rep.add(label, "max |Newmark - analytic|", None, gap)
    rep.add(label, "stable (1 = yes)", None,
            1.0 if continuous.stable and discrete.stable else 0.0)
    rep.notes.append(
        f"{label}, {'damped' if damped else 'undamped'}: continuous poles of the thesis "
        f"loop up to Re = {continuous.margin:.4g} 1/s, Newmark+PID spectral radius "
        f"{discrete.margin:.6f} at dt = 1 ms. Curves use the thesis reading (c1 in "
        "the numerator only; Newmark load u = [k1 z, 0, 0, 0]); the thesis prints no "
        "numbers for the figure, so the cells are computed only. Time axis cut at "
        f"{t_end:g} s. The Newmark curve lags the analytic one by about "
        f"{1e3 * DT * (1 + PULSE_STEPS / 2):g} ms (the one-step control delay plus half the "
        f"{PULSE_STEPS}-step pulse), so the largest gap is where x4 moves fastest, in the "
        "first second; it shrinks in proportion to dt."
    )


@register("figure-2.15", "Newmark solution, undamped chain, Kp=10, Ki=5, Kd=0.5")
def _figure_2_15(rep: Reproduction) -> None:
    gains = published.FIGURE_GAINS["figure-2.15"][0]
    _figure_cells(rep, False, gains)
    rep.figures["figure-2.15.png"] = _figure_newmark(
        False, gains, "Figure 2.15: Newmark, undamped (thesis reading)")


@register("figure-2.17", "Analytic solution, undamped chain, Kp=10, Ki=5, Kd=0.5")
def _figure_2_17(rep: Reproduction) -> None:
    gains = published.FIGURE_GAINS["figure-2.17"][0]
    _figure_cells(rep, False, gains)
    rep.figures["figure-2.17.png"] = _figure_analytic(
        False, gains, "Figure 2.17: analytic, undamped (thesis reading)")


@register("figure-2.18", "Newmark against analytic, undamped chain, Kp=10, Ki=5, Kd=0.5")
def _figure_2_18(rep: Reproduction) -> None:
    gains = published.FIGURE_GAINS["figure-2.18"][0]
    _figure_cells(rep, False, gains)
    rep.figures["figure-2.18.png"] = _figure_analytic(
        False, gains, "Figure 2.18: Newmark and analytic, undamped (thesis reading)",
        newmark=True)


@register("figure-2.19", "Newmark against analytic, damped chain, Kp=10, Ki=5, Kd=0.5")
def _figure_2_19(rep: Reproduction) -> None:
    gains = published.FIGURE_GAINS["figure-2.19"][0]
    _figure_cells(rep, True, gains)
    rep.figures["figure-2.19.png"] = _figure_analytic(
        True, gains, "Figure 2.19: Newmark and analytic, damped (thesis reading)",
        newmark=True)


@register("figure-2.20", "Open and closed loop, damped chain, three gain sets")
def _figure_2_20(rep: Reproduction) -> None:
    for gains in published.FIGURE_GAINS["figure-2.20"]:
        _figure_cells(rep, True, gains)
    rep.figures["figure-2.20.png"] = _figure_2_20_21(True)


@register("figure-2.21", "Closed loop, undamped chain, three gain sets")
def _figure_2_21(rep: Reproduction) -> None:
    for gains in published.FIGURE_GAINS["figure-2.21"]:
        _figure_cells(rep, False, gains)
    rep.figures["figure-2.21.png"] = _figure_2_20_21(False)


# --------------------------------------------------------- beyond the thesis
def tuned_pid(criterion: str) -> TuneResult:
    """``tune_pid(thesis_chain(True), criterion)`` with its defaults, computed once per
    process (the tuning of section-2.4-tuning; the tests of tune_pid read the same run).

    Parameters
    ----------
    criterion : {'itae', 'settling'}
        See :func:`resvib.control.tuning.tune_pid`.

    Returns
    -------
    TuneResult
        A copy (gains m/m, 1/s, s; criterion in its units: ITAE m s^2, settling s).
    """
    return copy.deepcopy(_tuned_pid(str(criterion)))


@functools.lru_cache(maxsize=2)
def _tuned_pid(criterion: str) -> TuneResult:
    return tune_pid(thesis_chain(True), criterion)


@register("section-2.4-tuning", "Thesis PID gains against optimal PID (ITAE, settling) and LQR")
def _tuning(rep: Reproduction) -> None:
    chain = thesis_chain(True)
    tuned_itae, tuned_settling = tuned_pid("itae"), tuned_pid("settling")
    lqr = lqr_benchmark(chain)
    rows = compare_controllers(chain, tuned=tuned_itae, lqr=lqr).rows
    settling_rows = compare_controllers(chain, tuned=tuned_settling, lqr=lqr).rows
    rows.insert(2, dict(settling_rows[1], controller="tuned PID (settling)"))
    rows[1]["controller"] = "tuned PID (ITAE)"
    thesis_row, thesis_gains = rows[0], tuple(tuned_itae.baseline["gains"])
    run_length = float(lqr.time[-1])
    margin = inspect.signature(tune_pid).parameters["margin"].default
    weights = {name: inspect.signature(lqr_benchmark).parameters[name].default
               for name in ("output_weight", "integral_weight")}
    for row in rows:
        label = row["controller"]
        if row["gains"] is not None:
            label += " " + _row_label(row["gains"])
        for key in ("ITAE", "SettlingTime", "Overshoot", "RMS", "PeakActuator",
                    "PeakActuatorNoKick"):
            # an overshoot (% of the final value) can be zero but for round-off: its
            # round-off is relative to the whole step, 100 %
            rep.add(label, key, None, row[key], scale=100.0 if key == "Overshoot" else None)
    rep.notes += [
        "Not in the thesis: the damped chain, PID on the average position driving the "
        "base (physically consistent loop, D on the error as in the thesis), unit step. "
        f"ITAE = int_0^{tuned_itae.horizon:g} t |1 - x4| dt; SettlingTime "
        f"({100 * metrics.CONVENTIONS['python-control'].settling_threshold:g} % band, last "
        "exit) and Overshoot (% of the final value) in python-control conventions from the "
        f"exact step response over {run_length:g} s; RMS of x4 over {run_length:g} s.",
        f"Tuned by CasADi/IPOPT (multi-start from a 6x6x6 bracketing grid plus the thesis "
        f"gains, Nelder-Mead polish on the exact criterion, poles left of -{margin:g} 1/s): "
        f"ITAE {tuned_itae.criterion_value:.4f} against {tuned_itae.baseline['itae']:.4f} "
        f"for ({', '.join(f'{g:g}' for g in thesis_gains)}) in {tuned_itae.seconds:.1f} s; "
        "settling "
        f"{tuned_settling.criterion_value:.3f} s against "
        f"{tuned_settling.baseline['SettlingTime']:.3f} s in "
        f"{tuned_settling.seconds:.1f} s. The thesis' hand-picked gains are close to the "
        "ITAE optimum of this loop structure ("
        f"{100 * (tuned_itae.baseline['itae'] / tuned_itae.criterion_value - 1):.0f} % "
        "worse); an overshoot limit is what they miss "
        f"({tuned_itae.baseline['Overshoot']:.0f} % of the final value; "
        "tune_pid(max_overshoot=...) imposes one).",
        f"PeakActuator is max |z| in the Newmark+PID scheme at {1e3 * DT:g} ms with the "
        f"thesis' {PULSE_STEPS}-step pulse: with D on the error the base jumps by Kd de/dt "
        f"({thesis_row['PeakActuator']:.0f} m for Kd = {thesis_gains[2]:g}), the derivative "
        "kick, which grows as the pulse shortens. PeakActuatorNoKick is the same gains with "
        "D on the measurement (same poles, other zeros).",
        "LQR: control.lqr on the proper realisation of the chain with the integral of "
        f"r - (average position) as an extra state, Q = {weights['output_weight']:g} x4^2 + "
        f"{weights['integral_weight']:g} xi^2 + {float(np.min(np.diag(lqr.Q))):g} |x|^2, "
        f"R = {float(np.asarray(lqr.R).ravel()[0]):g} (1/m^2): full-state feedback settles in "
        f"{lqr.metrics.SettlingTime:.3f} s without overshoot and with z never beyond "
        f"{lqr.peak_actuator:.3f} m, which no PID on the average position approaches.",
    ]
