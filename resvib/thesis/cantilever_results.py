"""Reproductions of thesis section 2.5.2: PID control of the cantilever and its best actuator
location (Tables 2.7-2.8, Figure 2.25, the L_c sweep).

The loop (:mod:`resvib.control.placement`): the Table 2.6 beam, a 1 N tip force for one sample
(t = dt), then e_m = -y_tip(t_{m-1}) and u_m = Kp e_m + Ki sum e dt + Kd (e_m - e_{m-1})/dt
as a transverse force at L_c; 3 s run; t_s = last exit from the +-2 %-of-peak band; RMS
of y_tip over the run; the thesis' "overshoot" is the peak |y_tip| (x100 in Table 2.7,
metres in Table 2.8). The thesis gives no step and no Newmark decay factor for section
2.5 (only dt < 1/(20 f_1); section 2.6 uses gamma = 0.005 for another model).

Each cell carries two computations beside the printed number:

``computed`` (physically faithful)
    the full FE model (every bending mode) undamped (C = 0, as the thesis states), the
    same digital controller (sampled every dt = 0.02 s, one-sample delay), the loads
    linear between samples and the beam integrated *exactly* (method ``exact``), the
    force at L_c by its consistent nodal loads (L_c is a node in every case). This loop
    is unstable in every case: spillover of the undamped modes >= 3.
``thesis_reading``
    the full FE model by Newmark at dt = 0.02 s, the force at the node nearest L_c, t_s
    interpolated between samples at the band crossing (MATLAB's lsiminfo reports it so),
    with the Newmark decay factor gamma fitted at run time (:func:`reading_gamma_fit`):
    the printed cells of Tables 2.7-2.8 fit a wide range of gamma, and only the L_c
    sweep's optimum (197 mm, 0.72 s) narrows it to an interval, whose midpoint the
    reading uses; the algorithmic damping of that gamma is what keeps modes >= 3 stable
    at this step. The notes print the interval, the cells that fixed it and how the
    tables' cells fare at its ends.

The notes also report the readings of docs/design.md section 5 (gamma = 0.005: the full model
slowly unstable; a two-bending-mode model), the literal scheme at gamma = 0 and at dt =
1 ms, the continuous loop, and the physical loop with a little structural damping.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import plot
from ..control import impulse
from ..control import placement as cv
from . import published_cantilever as published
from .cantilever_loop import (
    CANDIDATE_MARGIN,
    CONTINUOUS_MODES,
    DT,
    GAMMA_START,
    GAMMA_STEP,
    GAMMA_TOLERANCE,
    PULSE_FORCE,
    SETTINGS,
    SMALL_DAMPING,
    SMALL_STEP,
    T_END,
    case,
    continuous_poles,
    optimum_cells,
    reading_gamma,
    reading_gamma_fit,
    setting_options,
    sweep,
    thesis_beam,
)
from .reproduce import Reproduction, register

__all__ = ["table_2_7_rows", "table_2_8_rows"]

#: Settings computed for every table row.
_TABLE_SETTINGS = ("computed", "reading", "gamma-0.005", "two-mode", "literal", "damped")


def _ts(response: impulse.ImpulseResponse, interpolated: bool) -> float | None:
    return response.settling_time_interpolated if interpolated else response.settling_time


# ------------------------------------------------------------------- tables
def _row(elements: int, position: float, gains, printed: dict) -> dict:
    gains = tuple(float(g) for g in gains)
    runs = {key: case(elements, position, gains, key) for key in _TABLE_SETTINGS}
    small = {key: case(elements, position, gains, key, dt=SMALL_STEP, t_end=10 * SMALL_STEP)
             for key in ("reading", "computed")}
    return {"elements": elements, "position": position, "gains": gains, "published": printed,
            "runs": runs, "small_step": small,
            "continuous": continuous_poles(elements, position, gains, CONTINUOUS_MODES)}


@functools.lru_cache(maxsize=1)
def _table_2_7() -> tuple:
    return tuple(
        _row(published.TABLE_2_7_ELEMENTS, published.TABLE_2_7_POSITION, entry["gains"],
             {"ts": entry["ts"], "rms": entry["rms"],
              "peak": entry["overshoot_percent"] / 100.0,
              "peak_printed": entry["overshoot_percent"]})
        for entry in published.TABLE_2_7)


@functools.lru_cache(maxsize=1)
def _table_2_8() -> tuple:
    return tuple(
        _row(entry["elements"], entry["position"], published.TABLE_2_8_GAINS,
             {"ts": entry["ts"], "rms": entry["rms"], "peak": entry["overshoot"],
              "peak_printed": entry["overshoot"]})
        for entry in published.TABLE_2_8)


def table_2_7_rows() -> list[dict]:
    """Rows of Table 2.7: ``published`` {ts, rms, peak (m)}, ``runs`` {setting: response},
    ``small_step`` (dt = 1 ms), ``continuous`` poles (1/s).

    Returns
    -------
    list of dict
        One per printed row; ts in s, rms and peak in m, poles in 1/s.
    """
    return list(_table_2_7())


def table_2_8_rows() -> list[dict]:
    """Rows of Table 2.8 (same layout as :func:`table_2_7_rows`).

    Returns
    -------
    list of dict
        See :func:`table_2_7_rows`.
    """
    return list(_table_2_8())


def _gains_label(gains) -> str:
    return f"Kp={gains[0]:g}, Ki={gains[1]:g}, Kd={gains[2]:g}"


def _deviation(value, printed) -> float:
    return math.inf if value is None else abs(value / printed - 1.0)


def _add_cells(rep: Reproduction, rows, label, peak_scale: float, peak_column: str) -> None:
    for row in rows:
        name = label(row)
        computed, reading = row["runs"]["computed"], row["runs"]["reading"]
        printed = row["published"]
        rep.add(name, "t_s (s)", printed["ts"], computed.settling_time,
                _ts(reading, True))
        rep.add(name, "RMS (m)", printed["rms"], computed.rms, reading.rms)
        rep.add(name, peak_column, printed["peak_printed"], peak_scale * computed.peak,
                peak_scale * reading.peak)
        rep.add(name, "spectral radius", None, computed.spectral_radius,
                reading.spectral_radius)


def _fmt(value, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def _spread(values) -> float:
    values = [v for v in values if v is not None]
    return max(values) / min(values) - 1.0 if values else 0.0


def _verdict(response: impulse.ImpulseResponse, ki: float) -> str:
    """What the eigenvalue of largest modulus is."""
    mu = response.worst_eigenvalue
    if response.worst_mode:
        pole = response.worst_pole
        return (f"mode {response.worst_mode}, {abs(pole.imag) / (2 * math.pi):.1f} Hz as "
                "sampled")
    if ki != 0.0 and abs(mu.imag) < 1e-9 and mu.real > 0:
        return f"integral action, T = {response.dt / (1.0 - abs(mu)):.0f} s"
    return "a closed-loop pole of no single mode"


def _continuous_modes(elements: int, poles: np.ndarray) -> list[int]:
    """Bending modes (1-based) nearest the unstable continuous poles."""
    omega = np.sqrt(np.diag(impulse.beam_plant(thesis_beam(elements)).K)[:10])
    unstable = poles[(poles.real > 0) & (poles.imag > 0)]
    return sorted({int(np.argmin(np.abs(omega - p.imag))) + 1 for p in unstable})


def _table_notes(rows, label) -> list[str]:
    first = rows[0]["runs"]["reading"]
    fit = reading_gamma_fit()
    notes = [
        f"Loop: Table 2.6 beam, {PULSE_FORCE:g} N tip force for one sample (t = dt = "
        f"{DT:g} s), then the PID on e_m = -y_tip(t_{{m-1}}) (reference 0, one-sample "
        f"delay, D on the error) sets a transverse force at L_c; {T_END:g} s; t_s = last "
        f"exit from the band |y_tip| < {100 * first.band:g} % of the peak; RMS of y_tip "
        "over the run; the thesis' 'overshoot' is the peak |y_tip|. Gains in N/m, N/(m s), "
        "N s/m. All FE bending modes (axial DOFs decouple exactly).",
        "computed = the physically faithful loop: the same digital controller, the loads "
        "linear between samples, the undamped FE model (C = 0 as the thesis states) "
        f"integrated exactly. thesis reading = Newmark at dt = {DT:g} s with gamma = "
        f"{reading_gamma():.5f}, "
        + ("fitted at run time to the L_c sweep's optimum (the midpoint of the interval "
           f"[{fit['interval'].low:.5f}, {fit['interval'].high:.5f}] of gamma that "
           "reproduces it; see lc-sweep)" if fit["interval"] is not None else
           "unfitted (no gamma near it reproduces the L_c sweep's optimum; see lc-sweep)")
        + ", force at the node nearest L_c, t_s interpolated between samples at the band "
        "crossing (as MATLAB's lsiminfo reports it). The thesis states neither dt nor "
        "gamma for section 2.5.",
    ]

    def deviations(setting: str, interpolated: bool, gamma: float | None = None) -> dict:
        worst = {key: 0.0 for key in ("ts", "rms", "peak")}
        for row in rows:
            run = row["runs"][setting] if gamma is None else case(
                row["elements"], row["position"], row["gains"], setting, gamma=gamma)
            for key, value in (("ts", _ts(run, interpolated)), ("rms", run.rms),
                               ("peak", run.peak)):
                worst[key] = max(worst[key], _deviation(value, row["published"][key]))
        return worst

    if fit["interval"] is not None:
        ends = [(g, deviations("reading", True, g)) for g in (fit["interval"].low,
                                                              fit["interval"].high)]
        notes.append(
            "At the ends of gamma's interval the reading's cells of this table stay close "
            "to the printed ones ("
            + "; ".join(f"gamma = {g:.5f}: t_s within {100 * d['ts']:.2f} %, RMS within "
                        f"{100 * d['rms']:.2f} %, peak within {100 * d['peak']:.2f} %"
                        for g, d in ends)
            + "): the table's cells do not narrow gamma, only the L_c sweep's optimum does."
        )
    reading, grid = deviations("reading", True), deviations("reading", False)
    notes.append(
        f"Thesis reading: t_s within {100 * reading['ts']:.2f} % (on the {1e3 * DT:g} ms grid "
        f"{100 * grid['ts']:.2f} %), RMS within {100 * reading['rms']:.2f} %, peak within "
        f"{100 * reading['peak']:.2f} % of every printed cell, and the loop is stable in "
        "every case: "
        + "; ".join(f"{label(r)}: rho = {r['runs']['reading'].spectral_radius:.5f} "
                    f"({_verdict(r['runs']['reading'], r['gains'][1])})" for r in rows)
        + "."
    )
    computed = [r["runs"]["computed"] for r in rows]
    ratio = [c.peak / r["runs"]["reading"].peak - 1.0 for c, r in zip(computed, rows,
                                                                      strict=True)]
    bending = thesis_beam(rows[-1]["elements"]).analytic_frequencies(4)
    notes.append(
        "Computed (physical) verdict: not asymptotically stable in any case — "
        + "; ".join(f"{label(r)}: rho = {c.spectral_radius:.5f} ({_verdict(c, r['gains'][1])})"
                    for r, c in zip(rows, computed, strict=True))
        + f". The growing modes lie above the {0.5 / DT:g} Hz Nyquist frequency of the "
        f"{1 / DT:g} Hz loop (mode 3 is {bending[2]:.0f} Hz, mode 4 {bending[3]:.0f} Hz) and "
        "are seen aliased: spillover of undamped modes through the one-sample delay, which "
        "Newmark's algorithmic damping hides. So t_s does not exist (None) and RMS and peak "
        f"are those of the {T_END:g} s run; the exact peaks are {100 * min(ratio):.0f}-"
        f"{100 * max(ratio):.0f} % above the reading's (Newmark's period elongation and "
        f"damping at {1e3 * DT:g} ms are in the printed numbers)."
    )
    damped = [r["runs"]["damped"] for r in rows]
    notes.append(
        f"With {100 * SMALL_DAMPING:g} % modal damping (not in the thesis) the exact loop is "
        + ("stable in every case: " if all(d.stable for d in damped) else "stable in "
           f"{sum(d.stable for d in damped)} of {len(damped)} cases: ")
        + "; ".join(f"{label(r)}: rho = {d.spectral_radius:.5f}, t_s = "
                    f"{_fmt(d.settling_time_interpolated)} s, RMS = {d.rms:.4g} m, peak = "
                    f"{d.peak:.4g} m" for r, d in zip(rows, damped, strict=True))
        + ". A real aluminium strip (0.1-1 % damping) would be controlled; the printed t_s "
        "of the undamped beam are a property of the integrator."
    )
    design, two = deviations("gamma-0.005", True), deviations("two-mode", False)
    notes.append(
        f"docs/design.md section 5 reading (Newmark gamma = {SETTINGS['gamma-0.005']['gamma']:g}, "
        "the decay factor section 2.6 uses): the full model is unstable ("
        + "; ".join(f"rho = {r['runs']['gamma-0.005'].spectral_radius:.5f}" for r in rows)
        + f"), so its t_s never settles although the peaks (within {100 * design['peak']:.2f}"
        f" %) and RMS (within {100 * design['rms']:.2f} %) match; its two-bending-mode "
        "truncation (modes=2) is stable and gives t_s = "
        + ", ".join(f"{_fmt(r['runs']['two-mode'].settling_time, 3)}" for r in rows)
        + " s on the grid (within " f"{100 * two['ts']:.1f} %) against "
        + ", ".join(f"{r['published']['ts']:g}" for r in rows)
        + f" printed, but peaks up to {100 * two['peak']:.1f} % and RMS up to "
        f"{100 * two['rms']:.1f} % off (the truncated modes' static flexibility is missing)."
    )
    continuous = sorted({m for r in rows for m in _continuous_modes(r["elements"],
                                                                    r["continuous"])})
    omega2 = float(np.sqrt(np.diag(impulse.beam_plant(thesis_beam(rows[-1]["elements"])).K)[1]))
    phase = math.degrees(1.5 * DT * omega2)
    notes.append(
        f"Literal Newmark (gamma = {SETTINGS['literal']['gamma']:g}, no algorithmic damping) "
        f"at dt = {DT:g} s: unstable ("
        + "; ".join(f"rho = {r['runs']['literal'].spectral_radius:.5f}" for r in rows)
        + f"). At dt = {1e3 * SMALL_STEP:g} ms every case is unstable, by Newmark (gamma = "
        f"{reading_gamma():.5f}) and exactly alike ("
        + "; ".join(f"{r['small_step']['reading'].spectral_radius:.4f} / "
                    f"{r['small_step']['computed'].spectral_radius:.4f}" for r in rows)
        + f"), because the continuous loop (no sampling, {CONTINUOUS_MODES} modes) is: its "
        "worst poles are "
        + "; ".join(f"{_pole(r['continuous'])}" for r in rows)
        + " 1/s, and it has unstable poles near modes "
        + ", ".join(str(m) for m in continuous)
        + " — the non-collocated D action on the tip gives the second and higher modes "
        f"negative damping. Sampled at {1e3 * DT:g} ms, one sample plus the half sample of the "
        f"backward difference (1.5 dt = {1.5 * DT:g} s) is about {phase:.0f} degrees of "
        f"phase at the second mode's {omega2:.1f} rad/s, which turns that negative damping "
        "positive: the thesis' loop works because it is slow."
    )
    return notes


def _pole(poles: np.ndarray) -> str:
    worst = poles[int(np.argmax(poles.real))]
    return f"{worst.real:+.3g}{worst.imag:+.4g}j"


@register("table-2.7", "Cantilever, PID at L_c = 168 mm: t_s, RMS and peak for three gain sets")
def _table_2_7_rep(rep: Reproduction) -> None:
    rep.fitted.append(_gamma_note())
    rows = table_2_7_rows()

    def label(row):
        return _gains_label(row["gains"])

    _add_cells(rep, rows, label, 100.0, "overshoot % (= 100 x peak tip displacement, m)")
    rep.notes += _table_notes(rows, label)
    rep.notes.append(
        f"Table 2.7 prints no L_c or element count: read as {published.TABLE_2_7_ELEMENTS} "
        f"elements and L_c = {1e3 * published.TABLE_2_7_POSITION:g} mm (its third row is "
        "Table 2.8's first and Figure 2.25's caption names "
        f"{1e3 * published.FIGURE_2_25['position']:g} mm). Its 'Overshoot %' is 100 x the "
        "peak tip displacement in m, not a percentage of anything (a "
        f"{PULSE_FORCE:g} N, {1e3 * DT:g} ms pulse has no reference amplitude)."
    )


@register("table-2.8", "Cantilever, Kp=8, Ki=0.5, Kd=0.5: element count and L_c")
def _table_2_8_rep(rep: Reproduction) -> None:
    rep.fitted.append(_gamma_note())
    rows = table_2_8_rows()

    def label(row):
        return f"{row['elements']} elements, L_c = {1e3 * row['position']:g} mm"

    _add_cells(rep, rows, label, 1.0, "overshoot (= peak tip displacement, m)")
    rep.notes += _table_notes(rows, label)
    spreads = {}
    for setting in ("reading", "computed"):
        worst = 0.0
        for position in {r["position"] for r in rows}:
            same = [r["runs"][setting] for r in rows if r["position"] == position]
            for key in ("rms", "peak"):
                worst = max(worst, _spread([getattr(x, key) for x in same]))
            worst = max(worst, _spread([x.settling_time_interpolated for x in same]))
        spreads[setting] = worst
    rep.notes.append(
        "Rows with equal L_c are printed equal for "
        + " and ".join("/".join(str(r["elements"]) for r in rows if r["position"] == x)
                       for x in sorted({r["position"] for r in rows}, reverse=True)
                       if sum(r["position"] == x for r in rows) > 1)
        + " elements; resvib's "
        f"differ by at most {100 * spreads['reading']:.2f} % in the thesis reading and "
        f"{100 * spreads['computed']:.2f} % in the exact computation: at dt = {DT:g} s the "
        "modes in which the meshes differ lie far above the loop's bandwidth, so the "
        "thesis' claim that the element count does not matter holds."
    )


# ------------------------------------------------------------------- figure
def _impulse_figure(position: float, gains, elements: int):
    def draw(path) -> None:
        reading = case(elements, position, tuple(gains), "reading")
        off = case(elements, position, (0.0, 0.0, 0.0), "reading")
        computed = case(elements, position, tuple(gains), "computed")
        damped = case(elements, position, tuple(gains), "damped")
        labels = ["control off (Newmark, thesis reading)",
                  f"control on, thesis reading (Newmark gamma={reading_gamma():.5f}), "
                  f"rho={reading.spectral_radius:.4f}",
                  f"control on, exact (C = 0), rho={computed.spectral_radius:.4f}",
                  f"control on, exact, {100 * SMALL_DAMPING:g} % damping, "
                  f"rho={damped.spectral_radius:.4f}"]
        fig, ax = plot.plt.subplots(figsize=(7.0, 4.0))
        for response, label in zip([off, reading, computed, damped], labels, strict=True):
            response.plot(ax, label=label, band=response is reading)
        ax.set_title(f"Figure 2.25: L_c = {1e3 * position:g} mm, {_gains_label(gains)}")
        ax.legend(fontsize=8, loc="upper right")
        plot.save(fig, path)

    return draw


@register("figure-2.25", "Cantilever tip response, control off and on (L_c = 168 mm, Kp=8, "
                         "Ki=0.5, Kd=0.5)")
def _figure_2_25(rep: Reproduction) -> None:
    rep.fitted.append(_gamma_note())
    position, gains = published.FIGURE_2_25["position"], published.FIGURE_2_25["gains"]
    elements = published.TABLE_2_7_ELEMENTS
    for setting, title in (("reading", "thesis reading"), ("computed", "exact, C = 0"),
                           ("damped", f"exact, {100 * SMALL_DAMPING:g} % damping")):
        on = case(elements, position, tuple(gains), setting)
        off = case(elements, position, (0.0, 0.0, 0.0), setting)
        rep.add(title, "peak tip displacement, control off (m)", None, off.peak)
        rep.add(title, "peak tip displacement, control on (m)", None, on.peak)
        rep.add(title, "RMS control off (m)", None, off.rms)
        rep.add(title, "RMS control on (m)", None, on.rms)
        rep.add(title, "RMS reduction (%)", None, 100.0 * (1.0 - on.rms / off.rms))
        rep.add(title, "t_s control on (s)", None, on.settling_time_interpolated)
        rep.add(title, "spectral radius control on", None, on.spectral_radius)
    rep.figures["figure-2.25.png"] = _impulse_figure(position, gains, elements)
    f1 = thesis_beam(elements).analytic_frequencies(1)[0]
    rep.notes += [
        "The thesis prints no numbers for Figure 2.25; the cells are computed only. Control "
        f"off is the undamped beam: it rings at {f1:.2f} Hz for ever (no t_s); the "
        f"{T_END:g} s RMS compares the two runs.",
        f"Thesis reading: Newmark at dt = {DT:g} s, gamma = "
        f"{reading_gamma():.5f} (see table-2.7). Exact, C = 0: the same digital loop integrated "
        "exactly, which grows slowly (spillover of modes >= 3). Exact with "
        f"{100 * SMALL_DAMPING:g} % modal damping: stable.",
    ]


def _sweep_figure(setting: str, title: str):
    def draw(path) -> None:
        axes = sweep(setting).plot(title=title)
        plot.save(axes[0].figure, path)

    return draw


def _mm(value) -> float | None:
    return None if value is None else 1e3 * value


def _mm_ranges(positions) -> str:
    """'194-196, 214 mm' for positions (m) on a 1 mm grid."""
    values = sorted(round(1e3 * x) for x in positions)
    groups, start = [], values[0]
    for previous, value in zip(values, values[1:] + [None], strict=True):
        if value is None or value != previous + 1:
            groups.append(f"{start}" if start == previous else f"{start}-{previous}")
            start = value
    return ", ".join(groups) + " mm"


def _where(opt) -> str:
    """Where a sweep's t_s optimum lies: the positions tied on the grid and its grid t_s."""
    if opt is None:
        return "no stable position"
    span = _mm_ranges(opt.tied or [opt.position])
    return f"{span} ({_fmt(opt.SettlingTime, 3)} s on the grid)"


def _gamma_note() -> str:
    """The fit of the reading's gamma: the interval, the cells that fixed it, the search."""
    fit = reading_gamma_fit()
    interval, spec = fit["interval"], published.LC_SWEEP
    cells = (f"L_c = {1e3 * spec['optimum']:g} mm and t_s = {spec['settling_time']:g} s "
             f"(interpolated and on the {1e3 * DT:g} ms grid)")
    if interval is None:
        return (f"gamma is NOT fitted: at the start gamma = {GAMMA_START} the sweep's "
                f"optimum ({_where(fit['seed'].optimum('settling'))}) is not the printed "
                f"{cells}, so the reading uses that start unfitted.")

    def outside(value, result) -> str:
        if value is None:
            return "the search bound"
        return f"gamma = {value:.5f} puts the optimum at {_where(result.optimum('settling'))}"

    return (
        f"gamma is fitted at run time, like the steel link's k: the cells that fix it are "
        f"this sweep's t_s optimum, {cells}, each rounding to the printed value. Every "
        f"gamma in [{interval.low:.5f}, {interval.high:.5f}] reproduces them; just below, "
        f"{outside(interval.below, fit['below'])}, just above, "
        f"{outside(interval.above, fit['above'])}. The reading uses the midpoint, gamma = "
        f"{interval.midpoint:.5f}. Search: an outward scan from gamma = {GAMMA_START} in "
        f"steps of {GAMMA_STEP:g}, both ends bisected to {GAMMA_TOLERANCE:g} "
        f"({interval.evaluations} sweeps of the {fit['candidates'].size} positions "
        f"{_mm_ranges(fit['candidates'])} whose t_s at the start lies within "
        f"{CANDIDATE_MARGIN:g} s of the optimum), {fit['seconds']:.1f} s with the full "
        "sweep at the start."
    )


def _edge(result: cv.PlacementSweep) -> float | None:
    """Largest stable position of a sweep, mm (None if none is stable)."""
    ranges = result.stable_ranges()
    return 1e3 * ranges[-1][1] if ranges else None


@register("lc-sweep", "Best position of the control force: L_c = 1 ... 504 mm on 504 elements")
def _lc_sweep(rep: Reproduction) -> None:
    rep.fitted.append(_gamma_note())
    spec = published.LC_SWEEP
    results = {key: sweep(key) for key in ("computed", "reading", "damped", "two-mode",
                                           "gamma-0.005")}
    best = {key: s.optimum("settling") for key, s in results.items()}
    best_rms = {key: s.optimum("rms") for key, s in results.items()}

    def field(key, name):
        return None if best[key] is None else getattr(best[key], name)

    exact, fitted = optimum_cells(results["computed"]), optimum_cells(results["reading"])
    for column, (printed, value) in fitted.items():
        rep.add("optimum (t_s criterion)", column, printed, exact[column][1], value)
    rep.add("optimum (t_s criterion)", "RMS (m)", None, field("computed", "rms"),
            field("reading", "rms"))
    rep.add("optimum (RMS criterion)", "L_c (mm)", None,
            _mm(None if best_rms["computed"] is None else best_rms["computed"].position),
            _mm(None if best_rms["reading"] is None else best_rms["reading"].position))
    rep.add("stability", "stable positions of 504", None,
            int(np.count_nonzero(results["computed"].stable)),
            int(np.count_nonzero(results["reading"].stable)))
    rep.add("stability", "largest stable L_c (mm)", None, _edge(results["computed"]),
            _edge(results["reading"]))
    continuous = cv.optimise_placement(
        thesis_beam(spec["elements"]), published.TABLE_2_8_GAINS, criterion="settling",
        sweep=results["reading"], t_end=T_END,
        impulse=PULSE_FORCE,
        **{k: v for k, v in setting_options("reading").items() if k != "load"})
    rep.add("continuous optimum (thesis reading, scipy bounded)", "L_c (mm)",
            1e3 * spec["optimum"], None, 1e3 * continuous.position)
    rep.add("continuous optimum (thesis reading, scipy bounded)", "t_s (s, interpolated)",
            spec["settling_time"], None, continuous.value)
    damped = best["damped"]
    rep.add(f"optimum, exact with {100 * SMALL_DAMPING:g} % damping", "L_c (mm)",
            1e3 * spec["optimum"], _mm(None if damped is None else damped.position))
    rep.add(f"optimum, exact with {100 * SMALL_DAMPING:g} % damping", "t_s (s, interpolated)",
            spec["settling_time"], None if damped is None else damped.value)
    rep.figures["lc-sweep.png"] = _sweep_figure(
        "reading", f"L_c sweep, thesis reading (Newmark dt = {DT} s, gamma = "
                   f"{reading_gamma():.5f})")
    rep.figures["lc-sweep-damped.png"] = _sweep_figure(
        "damped", f"L_c sweep, exact, {100 * SMALL_DAMPING:g} % modal damping")
    two, five = best["two-mode"], best["gamma-0.005"]
    five_gamma = SETTINGS["gamma-0.005"]["gamma"]
    reading = results["reading"]
    edge = _edge(reading)
    beyond = None if edge is None else round(edge + 1.0) / 1e3
    truncations, pair = {}, math.nan
    if beyond is not None:
        for count in (1, 2):
            run = case(spec["elements"], beyond, published.TABLE_2_8_GAINS, "reading",
                       modes=count)
            truncations[count] = run.spectral_radius
        pair = abs(run.worst_pole.imag)  # the two-mode model's growing pair, rad/s
    where = _where
    step = (spec["stop"] - spec["start"]) / (spec["count"] - 1)
    rep.notes += [
        f"Sweep: L_c = {1e3 * spec['start']:g}, {1e3 * (spec['start'] + step):g}, ..., "
        f"{1e3 * spec['stop']:g} mm on the {spec['elements']}-element model (every L_c a "
        f"node), {_gains_label(published.TABLE_2_8_GAINS)}, the loop of table-2.7; the "
        "optimum is the stable position with "
        "the smallest interpolated t_s (ties by RMS); stability is the spectral radius of "
        "the closed-loop one-step map at every position. The FE model is decomposed once "
        f"and the positions stepped together: the reading's sweep took "
        f"{reading.seconds:.2f} s here.",
        f"Thesis reading (Newmark gamma = {reading_gamma():.5f}): the optimum is "
        f"{where(best['reading'])}, interpolated {_fmt(field('reading', 'value'))} s; "
        f"printed {1e3 * spec['optimum']:g} mm and {spec['settling_time']:g} s. t_s(L_c) is "
        "jagged — it jumps by half oscillation periods as the last band exit moves from "
        "one peak to another — so the optimum is fragile in gamma.",
        "Computed (exact, C = 0): "
        + (f"{int(np.count_nonzero(results['computed'].stable))} stable positions"
           if np.any(results["computed"].stable) else "no position gives a stable loop")
        + ", so " + ("the optimum is " + where(best["computed"]) if best["computed"] else
                     f"there is no optimum: the thesis' {1e3 * spec['optimum']:g} mm cannot "
                     "be reproduced physically without damping")
        + f". With {100 * SMALL_DAMPING:g} % modal damping the loop is stable for L_c <= "
        f"{_fmt(_edge(results['damped']), 4)} mm and the best position is "
        f"{where(damped)}; the RMS optimum lies further out ("
        + (f"{1e3 * best_rms['damped'].position:.0f} mm" if best_rms["damped"] else "-")
        + ").",
        "docs/design.md section 5 readings: the two-bending-mode model (gamma = "
        f"{SETTINGS['two-mode']['gamma']:g}) "
        f"gives {where(two)}, not {1e3 * spec['optimum']:g} mm; the full model at gamma = "
        f"{five_gamma:g} is stable at only "
        f"{int(np.count_nonzero(results['gamma-0.005'].stable))} of {spec['count']} positions "
        f"(optimum {where(five)}).",
        f"Stability boundary (thesis reading): stable up to L_c = {_fmt(edge, 4)} mm. Just "
        f"beyond, at {_fmt(_mm(beyond), 4)} mm, the one-mode model is "
        f"{'stable' if truncations.get(1, 2.0) < 1 else 'unstable'} (rho = "
        f"{_fmt(truncations.get(1))}) and the two-mode model "
        f"{'stable' if truncations.get(2, 2.0) < 1 else 'unstable'} (rho = "
        f"{_fmt(truncations.get(2))}): the pair that goes unstable is the closed-loop first "
        f"mode, stiffened by Kp to about {pair:.0f} rad/s, destabilised through its coupling "
        "with the "
        "second mode by the delayed, non-collocated D term (docs/design.md calls it mode 2; it "
        "is a pole of no single mode).",
        f"Continuous optimisation (scipy bounded Brent between the neighbours of the best "
        f"grid point, consistent loads so that L_c is continuous): L_c = "
        f"{1e3 * continuous.position:.3f} mm, t_s = {continuous.value:.4f} s, "
        f"{continuous.evaluations} evaluations, {continuous.seconds:.2f} s.",
    ]
