"""Reproductions of thesis section 2.3: Tables 2.1-2.3 and Figures 2.4-2.12."""

from __future__ import annotations

from decimal import Decimal

import numpy as np

from ..design import sweep
from ..metrics import reduction, residual_metrics, thesis_sample_reading
from ..motion import trapezoidal_batch
from ..notation import profile_from_notation
from ..plot import plot_move, plot_profile, plot_spectrum
from ..signals import time_grid
from ..solvers import exact, simulate
from ..solvers.modal import ModalSolver
from . import published_passive as pub
from .chain_results import thesis_chain
from .reproduce import Reproduction, register

__all__ = ["fitted_sample_delay", "thesis_half_periods", "run_case"]

T_RES = 4.0  # residual window of the thesis, s
SAMPLE = 1e-3  # the thesis' 1 ms grid


def _model():
    return thesis_chain().linear_model()


def thesis_half_periods() -> np.ndarray:
    """t_jh from the damped frequencies rounded to 3 decimals, as the thesis computed them.

    Returns
    -------
    ndarray
        s.
    """
    return 0.5 / np.round(_model().modes().damped_frequencies_hz, 3)


def run_case(notation: str, half_periods, distance: float = pub.DISTANCE):
    """Profile, exact response on the 1 ms grid, window metrics and the thesis' sample.

    Parameters
    ----------
    notation : str
        The thesis notation of the move.
    half_periods : sequence of float
        t_jh for the notation, s.
    distance : float
        Travel d0, m.

    Returns
    -------
    profile : TrapezoidalProfile
    response : Response
    metrics : ResidualMetrics
    sample : (float, float)
        The thesis' sample reading: displacement (m) and acceleration (m/s^2).
    """
    model = _model()
    profile = profile_from_notation(notation, distance, half_periods)
    steps = int(round((profile.t_move + T_RES) / SAMPLE))
    times = time_grid(SAMPLE * steps, SAMPLE)
    response = exact(model, {"z": profile}, times)
    metrics = residual_metrics(response, profile.t_move, T_RES)
    sample = thesis_sample_reading(response, profile.t_move, delay=SAMPLE)
    return profile, response, metrics, sample


def fitted_sample_delay() -> tuple[np.ndarray, list[str]]:
    """t* - t_m solved from each printed 'RMS' (m) value with four or five significant
    digits: the delay at which |x4(t_m + delay) - d0| equals it (t_jh as the thesis
    computed them, the nearest root to 1 ms).

    Returns
    -------
    delays : ndarray
        One per such value, s.
    cases : list of str
        The cases they come from.
    """
    import scipy.optimize

    model, halves = _model(), thesis_half_periods()
    delays, cases = [], []
    for table in pub.TABLES.values():
        for case, (notation, _, printed, _, _) in table.items():
            if len(Decimal(repr(printed)).normalize().as_tuple().digits) < 4:
                continue
            profile = profile_from_notation(notation, pub.DISTANCE, halves)

            def misfit(delay, profile=profile, printed=printed):
                times = np.array([0.0, profile.t_move + delay])
                x4 = exact(model, {"z": profile}, times).output(model.output_names[-1])[-1]
                return abs(x4 - pub.DISTANCE) - printed

            grid = np.linspace(0.5 * SAMPLE, 1.5 * SAMPLE, 21)
            values = np.array([misfit(d) for d in grid])
            roots = [scipy.optimize.brentq(misfit, a, b, xtol=1e-12)
                     for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:],
                                             strict=True) if fa * fb <= 0]
            if roots:
                delays.append(min(roots, key=lambda d: abs(d - SAMPLE)))
                cases.append(case)
    return np.array(delays), cases


def _sample_fit_statement() -> str:
    delays, cases = fitted_sample_delay()
    return (f"t* - t_m = {1e3 * SAMPLE:g} ms, the instant of the single sample the published "
            f"'RMS' columns hold, is inferred from the thesis' numbers, not stated by it: the "
            f"{len(delays)} printed values with four or five significant digits "
            f"({', '.join(cases)}) solve for {1e3 * delays.mean():.3f} ms (from "
            f"{1e3 * delays.min():.3f} to {1e3 * delays.max():.3f} ms); every thesis' reading "
            "of this table depends on it.")


def _round_like(value: float, printed: float) -> float:
    """``value`` rounded to as many significant digits as ``printed`` shows."""
    digits = len(Decimal(repr(float(printed))).normalize().as_tuple().digits)
    return float(f"{value:.{digits}g}")


def _table(rep: Reproduction, table: dict) -> None:
    rep.fitted.append(_sample_fit_statement())
    true_halves = _model().half_periods()
    thesis_halves = thesis_half_periods()
    baseline = {}
    for case, (notation, v_pub, rms_pub, red_pub, acc_pub) in table.items():
        profile, _, metrics, _ = run_case(notation, true_halves)
        _, _, _, sample = run_case(notation, thesis_halves)
        group = case.split("_")[0]
        printed_sample = _round_like(sample[0], rms_pub)
        if case.endswith("_a"):
            baseline[group] = (metrics.rms_displacement, printed_sample)
        rep.add(case, "v_max (m/s)", v_pub, profile.v_max)
        rep.add(case, "RMS (m)", rms_pub, metrics.rms_displacement, thesis_reading=sample[0])
        if red_pub is not None:
            rep.add(case, "reduction (%)", red_pub,
                    reduction(metrics.rms_displacement, baseline[group][0]),
                    thesis_reading=reduction(printed_sample, baseline[group][1]))
        rep.add(case, "RMS (m/s^2)", acc_pub, metrics.rms_acceleration, thesis_reading=sample[1])
    rep.notes += [
        f"computed: the true RMS over the residual window [t_m, t_m + {T_RES:g} s] "
        "(continuous-time, exact solution); this is resvib's metric, and its reductions.",
        "thesis' reading: the published 'RMS' columns are one sample, |x4(t*) - d0| and "
        f"|x4''(t*)| at t* = t_m + {1e3 * SAMPLE:g} ms (the first sample after the motion on "
        f"a {1e3 * SAMPLE:g} ms grid, an RMS of a one-element vector), with t_jh from the "
        "rounded f_jd (docs/design.md section 5); "
        "its reductions are computed from those samples rounded as printed. Compare the "
        "published column with this reading; the window RMS is a different quantity.",
        f"t_1h: true {true_halves[0]:.6f} s; the thesis' {thesis_halves[0]:.6f} s.",
    ]


def _deviation_note(rep: Reproduction) -> None:
    judged = [c for c in rep.cells if c.reading_matches is not None]
    exact_ = [c for c in judged if c.reading_matches]
    close = [c for c in judged if not c.reading_matches
             and abs(c.thesis_reading - c.published) <= 0.005 * abs(c.published)]
    off = [f"{c.row} {c.column}: published {c.published:g}, reading {c.thesis_reading:.4g}"
           for c in judged if c not in exact_ and c not in close]
    rep.notes.append(
        f"Under the thesis' reading {len(exact_)} of {len(judged)} cells round to the published "
        f"value and {len(close)} more agree within 0.5 % (acceleration samples, which change "
        "fast just after t_m, agree to about three significant figures); the others: "
        + ("; ".join(off) or "none") + "."
    )


@register("table-2.1", "Triangular profiles [*,0,k t_jh,2]: v_max, residual RMS, reduction")
def _table_2_1(rep: Reproduction) -> None:
    _table(rep, pub.TABLE_2_1)
    _deviation_note(rep)
    cells = {(c.row, c.column): c for c in rep.cells}

    def printed_sample(case: str) -> float:
        """The sample reading rounded as the thesis prints it."""
        cell = cells[(case, "RMS (m)")]
        return _round_like(cell.thesis_reading, cell.published)

    a = printed_sample("Case1_a")
    for case in ("Case1_b", "Case1_d"):
        sample, printed = printed_sample(case), cells[(case, "reduction (%)")].published
        rep.notes.append(
            f"{case} reduction: the printed {printed:g} % is reproduced only against a "
            f"baseline ten times the printed Case1_a value: 100(1 - {sample:g}/(10 x {a:g})) "
            f"= {reduction(sample, 10 * a):.2f} %."
        )
    slip, odd = cells[("Case1_c", "RMS (m/s^2)")], cells[("Case1_d", "RMS (m/s^2)")]
    rep.notes += [
        f"Case1_c acceleration: the printed {slip.published:g} reads as "
        f"{_round_like(slip.thesis_reading, slip.published):g} (a digit slip).",
        f"Case1_d acceleration: the printed {odd.published:g} stays unexplained (the sample "
        f"reading is {odd.thesis_reading:.2g}).",
    ]


@register("table-2.2", "Trapezoidal profiles [*,t1h,k t1h,4] (Case 5)")
def _table_2_2(rep: Reproduction) -> None:
    _table(rep, pub.TABLE_2_2)
    _deviation_note(rep)
    cells = {(c.row, c.column): c for c in rep.cells}
    typo = cells[("Case5_a", "RMS (m)")]
    sample_a = typo.thesis_reading
    meant = round(sample_a, 4)
    others = ("Case5_b", "Case5_c", "Case5_d")
    fixed = [f"{reduction(cells[(c, 'RMS (m)')].thesis_reading, meant):.2f}" for c in others]
    printed = [f"{cells[(c, 'reduction (%)')].published:.2f}" for c in others]
    rep.notes.append(
        f"Case5_a: the printed {typo.published:g} is a typo for {meant:g}: the sample "
        f"reading is {sample_a:.4g} m, and against {meant:g} the reductions are "
        f"{', '.join(fixed)} % (published {', '.join(printed)})."
    )


@register("table-2.3", "Trapezoidal profiles [*,2t1h,k t1h,4] (Case 6)")
def _table_2_3(rep: Reproduction) -> None:
    _table(rep, pub.TABLE_2_3)
    _deviation_note(rep)


# ------------------------------------------------------------------ figures
def _profile_figure(rep: Reproduction, notation: str, published_times) -> None:
    profile = profile_from_notation(notation, pub.DISTANCE, thesis_half_periods())
    for name, value, computed in zip(("t_acc", "t_con", "t_dec", "t_m"), published_times,
                                     (profile.t_acc, profile.t_con, profile.t_dec,
                                      profile.t_move), strict=True):
        rep.add(notation, f"{name} (s)", value, computed)
    rep.notes.append("Times from the thesis' t_1h (rounded f_1d), as in its caption.")
    rep.figures[f"{rep.id}.png"] = lambda path: plot_profile(
        path, profile, f"{notation}, d0 = {pub.DISTANCE} m")


def _caption(identifier: str) -> str:
    return "[" + ", ".join(f"{t:g}" for t in pub.FIGURE_PROFILES[identifier][1]) + "]"


@register("figure-2.4", f"Triangular velocity profile t_i = {_caption('figure-2.4')}")
def _figure_2_4(rep: Reproduction) -> None:
    _profile_figure(rep, *pub.FIGURE_PROFILES["figure-2.4"])


@register("figure-2.10", f"Trapezoidal velocity profile t_i = {_caption('figure-2.10')}")
def _figure_2_10(rep: Reproduction) -> None:
    _profile_figure(rep, *pub.FIGURE_PROFILES["figure-2.10"])


def _response_figure(rep: Reproduction, notations, residual_only: bool, title: str,
                     with_profile: bool = False) -> None:
    halves = _model().half_periods()
    runs = [run_case(n, halves) for n in notations]
    for notation, (_, _, metrics, sample) in zip(notations, runs, strict=True):
        rep.add(notation, "window RMS (m)", None, metrics.rms_displacement,
                thesis_reading=sample[0])
        rep.add(notation, "window RMS (m/s^2)", None, metrics.rms_acceleration,
                thesis_reading=sample[1])
    responses = [r[1] for r in runs]
    profile = runs[-1][0] if with_profile else None
    rep.figures[f"{rep.id}.png"] = lambda path: plot_move(
        path, responses, list(notations), runs[0][0].t_move, residual_only=residual_only,
        title=title, profile=profile)


@register("figure-2.5", "End-mass response to [*,0,t1h,2]: displacement and acceleration")
def _figure_2_5(rep: Reproduction) -> None:
    _response_figure(rep, ["[*,0,t1h,2]"], False, "x4 for [*,0,t1h,2] (exact)")


@register("figure-2.6", "Residual vibration after [*,0,t1h,2]")
def _figure_2_6(rep: Reproduction) -> None:
    _response_figure(rep, ["[*,0,t1h,2]"], True, "residual x4 - d0 for [*,0,t1h,2]")


@register("figure-2.7", "Residual vibration after [*,0,2t1h,2], with the input profile")
def _figure_2_7(rep: Reproduction) -> None:
    _response_figure(rep, ["[*,0,t1h,2]", "[*,0,2t1h,2]"], True,
                     "residual x4 - d0: t_dec = t1h and 2 t1h", with_profile=True)


@register("figure-2.11", "Residual vibration after [*,t1h,t1h,4] and [*,t1h,2t1h,4]")
def _figure_2_11(rep: Reproduction) -> None:
    _response_figure(rep, ["[*,t1h,t1h,4]", "[*,t1h,2t1h,4]"], True,
                     "trapezoidal: t_dec = t1h and 2 t1h", with_profile=True)


def _integrator_figure(rep: Reproduction, residual_only: bool) -> None:
    model = _model()
    profile = profile_from_notation("[*,0,t1h,2]", pub.DISTANCE, model.half_periods())
    dt = pub.INTEGRATOR_STEP
    t_end = dt * np.floor((profile.t_move + T_RES) / dt)
    runs = {m: simulate(model, {"z": profile}, t_end, dt, method=m)
            for m in ("exact", "rk4", "newmark")}
    ref = runs["exact"].output()
    peak = np.max(np.abs(ref))
    for method in ("rk4", "newmark"):
        # a difference of near-equal responses, relative to the peak: round-off relative 1
        rep.add(f"{method} vs exact, dt = {dt} s", "max |error| / peak x4", None,
                np.max(np.abs(runs[method].output() - ref)) / peak, scale=1.0)
    rep.notes.append("The thesis compares Newmark and RK4 visually; resvib adds the exact "
                     "solution and reports each integrator's error at the thesis' step.")
    rep.figures[f"{rep.id}.png"] = lambda path: plot_move(
        path, [runs["rk4"], runs["newmark"]], ["Runge-Kutta (CasADi)", "Newmark"],
        profile.t_move, residual_only=residual_only,
        title=f"[*,0,t1h,2], dt = {dt} s")


@register("figure-2.8", "Newmark and Runge-Kutta superposed for [*,0,t1h,2]")
def _figure_2_8(rep: Reproduction) -> None:
    _integrator_figure(rep, False)


@register("figure-2.9", "Residual vibration: Newmark and Runge-Kutta superposed")
def _figure_2_9(rep: Reproduction) -> None:
    _integrator_figure(rep, True)


@register("figure-2.12", "Response spectrum: residual RMS versus t_dec for Case 5 and Case 6")
def _figure_2_12(rep: Reproduction) -> None:
    model = _model()
    t1h = model.half_periods()[0]
    values = np.linspace(0.05, 5 * t1h, 400)
    # t_dec can only grow until t_acc = t_m - t_con - t_dec reaches zero
    results = []
    for label, notation in (("Case-5 [*,t1h,T,4]", "[*,t1h,T,4]"),
                            ("Case-6 [*,2t1h,T,4]", "[*,2t1h,T,4]")):
        result = sweep(model, pub.DISTANCE, notation, "t_dec", values, T_RES)
        results.append((label, result))
        # local minima of the displacement spectrum, in multiples of t_1h
        rms = result.rms_displacement
        minima = np.flatnonzero((rms[1:-1] < rms[:-2]) & (rms[1:-1] < rms[2:])) + 1
        for k, index in enumerate(minima[:2], start=1):
            rep.add(label, f"minimum {k}: t_dec / t_1h", 2.0 * k, values[index] / t1h)
    sample_minima = []
    for label, result in results:
        batch = trapezoidal_batch(pub.DISTANCE, result.times["t_acc"], result.times["t_con"],
                                  result.times["t_dec"])
        tip = ModalSolver(model).states(batch, (result.times["t_move"] + SAMPLE)[:, None])
        sample = np.abs(tip[:, 0, 3] - pub.DISTANCE)
        lows = np.flatnonzero((sample[1:-1] < sample[:-2]) & (sample[1:-1] < sample[2:])) + 1
        sample_minima.append(f"{label}: " + ", ".join(f"{values[i] / t1h:.2f}" for i in lows))
    rep.notes += [
        f"Minima of the thesis' single-sample reading |x4(t_m + {1e3 * SAMPLE:g} ms) - d0| "
        "versus t_dec, in multiples of t_1h: " + "; ".join(sample_minima) + ".",
        "The thesis finds that even multiples of t_1h cancel best; the published cells are "
        "those multiples (2, 4) and the computed ones the local minima of the window-RMS "
        f"spectrum ({values.size} points, closed form).",
        "The caption says Case-3 and Case-4, the text Case-5 and Case-6; the curves are "
        "those of Tables 2.2-2.3.",
    ]
    rep.figures[f"{rep.id}.png"] = lambda path: plot_spectrum(
        path, [r for _, r in results], [label for label, _ in results], t1h,
        "Residual RMS versus deceleration time")



