"""Reproductions of thesis section 2.6: the rotating steel link.

Table 2.11 (modes), Table 2.12 (residual RMS with and without P control after the move)
and Figures 2.30-2.33 (the composite link of chapter 3: :mod:`.composite_results`).

Conventions (docs/design.md section 5, checked here):

- the steel link has its payload lumped 15 mm from the end and the sensor mass 55 mm
  inboard of it, payload rotary inertia 0; 100 elements, 301 DOF with the axial DOFs;
- the sensor signal is the absolute acceleration perpendicular to the link at the sensor;
  every RMS is the true continuous-time RMS over [t_m, t_m + 4 s] (modal closed form);
- Table 2.12's trapezoidal rows are read with the ``*`` on t_con ([0.1,*,0.1,1] and
  [0.05,*,0.1,1]);
- P control: ``computed`` is the physical model of a servo in velocity mode (the motor
  speed follows the command, theta' = u; absolute average transverse velocity, u = -Kp s),
  ``thesis_reading`` the acceleration command theta'' = k Kp s on the relative velocity
  with k fitted to the published reductions (a reproduction setting, not a derived law);
- composite link: eight plies, symmetric lay-ups [0/90]_2s and [45/-45]_2s; the
  ``simulation`` columns are compared with the link whose effective modulus is calibrated
  to the thesis' ANSYS f1 (3.2283, 2.6351 Hz), the ``experiment`` columns with the one
  calibrated to the measured f1 (3.2386, 2.5608 Hz). The simulation column's motions were
  timed with the experimental f1 (``thesis_reading``); ``computed`` times them with the
  model's own f1, as Table 3.3 says.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ..control.after_move import (
    PControl,
    controlled_history,
    controlled_moves,
    fit_acceleration_gain,
    gain_sweep,
    thesis_scheme,
    thesis_scheme_stability,
)
from ..control.after_move import closed_loop as link_loop
from ..design import move, moves
from ..io import load_system
from ..metrics import reduction
from ..systems.link import Link
from . import published_link as pub
from .reproduce import Reproduction, register

__all__ = ["T_RES", "fitted_acceleration_gain", "fitted_gain_statement",
           "physical_control", "reading_control", "steel_link"]

#: Residual window of the thesis, s.
T_RES = 4.0
STEEL_ANGLE = math.radians(pub.STEEL_ANGLE)  # theta_m of Table 2.12, rad (printed in degrees)
_GAINS = (10.0, 30.0, 45.0, 90.0)
#: The thesis' own scheme for the link (Table 2.10): Newmark step (s) and decay factor.
_SCHEME = {"dt": pub.STEEL["dt"], "gamma": pub.STEEL["gamma"]}
#: Bending modes of the closed-form RMS (converged; the library's default).
_MODES = 20


@functools.cache
def steel_link() -> Link:
    """The steel link of Table 2.10 from the built-in model file, built once per process.

    Returns
    -------
    Link
    """
    return load_system("thesis-steel-link")


def physical_control(gain: float) -> PControl:
    """The physical model: velocity-mode servo, absolute velocity, u = -Kp s.

    Parameters
    ----------
    gain : float
        Kp, rad/m.

    Returns
    -------
    PControl
    """
    return PControl(gain, "velocity", "absolute", "negative")


@functools.cache
def fitted_acceleration_gain() -> tuple[float, float]:
    """k (1/s) of the acceleration reading fitted to Table 2.12, and the RMS misfit (points).

    Returns
    -------
    k : float
        1/s.
    misfit : float
        RMS deviation of the reductions, in percentage points (%).
    """
    cases = [(reading, kp, red) for _, reading, _, gains in pub.TABLE_2_12
             for kp, (_, red) in gains.items()]
    return fit_acceleration_gain(steel_link(), STEEL_ANGLE, cases, t_res=T_RES)


def fitted_gain_statement() -> str:
    """The statement of the fitted gain factor k of the reading (for ``fitted``).

    Returns
    -------
    str
    """
    k, misfit = fitted_acceleration_gain()
    count = sum(len(gains) for *_, gains in pub.TABLE_2_12)
    return (f"k = {k:.6g} 1/s, the factor of the acceleration reading theta'' = -k Kp s (a "
            f"reproduction setting, not a derived law), fitted by least squares to the "
            f"{count} published reductions of Table 2.12 (RMS misfit {misfit:.2f} points). "
            "Every thesis' reading of this result depends on it.")


def reading_control(gain: float, k: float | None = None) -> PControl:
    """The reproduction setting: theta'' = k Kp s on the relative velocity (k fitted).

    Parameters
    ----------
    gain : float
        Kp, rad/m.
    k : float, optional
        1/s; default :func:`fitted_acceleration_gain`.

    Returns
    -------
    PControl
    """
    k = fitted_acceleration_gain()[0] if k is None else k
    return PControl(gain, "acceleration", "relative", "positive", acceleration_gain=k)


# ====================================================================== Table 2.11
def _pair(link: Link) -> str:
    f = link.natural_frequencies(2)
    return f"{f[0]:.4f} and {f[1]:.2f} Hz"


@register("table-2.11", "Natural frequencies of the rotating steel link (FEM and experiment)")
def _table_2_11(rep: Reproduction) -> None:
    link = steel_link()
    in_plane = link.natural_frequencies(2)
    out_of_plane = float(link.out_of_plane_frequencies(1)[0])
    computed = {1: float(in_plane[0]), 2: out_of_plane, 3: float(in_plane[1])}
    for mode, (fem, experiment) in pub.TABLE_2_11.items():
        label = f"mode {mode}" + (" (out of plane)" if mode == 2 else " (in plane)")
        rep.add(label, "FEM (Hz)", fem, computed[mode])
        rep.add(label, "experiment (Hz)", experiment, computed[mode])
    model = link.linear_model()
    payload = link.payloads[0]
    tip_payload = dataclasses.replace(
        link, payloads=(dataclasses.replace(payload, position=link.length),),
        sensor_position=link.length - pub.STEEL["sensor_from_payload"])
    rep.notes += [
        f"FE model: {link.elements} elements, {model.n_dof} DOF (axial DOFs kept, the "
        f"thesis' 301), motor joint K_m = {link.joint_stiffness:g} N m/rad, payload "
        f"{payload.mass:g} kg lumped {1e3 * (link.length - payload.position):.0f} mm from the "
        f"end (r = {payload.position:.3f} m), sensor {link.sensor_mass:g} kg "
        f"{1e3 * (payload.position - link.sensor_position):.0f} mm inboard of it (r = "
        f"{link.sensor_position:.3f} m), payload rotary inertia {payload.rotary_inertia:g} "
        "(docs/design.md section 5).",
        "Mode 2 is out of the motion plane, which the planar FE (thesis and resvib) does not "
        "contain; resvib's value is a clamped Euler-Bernoulli estimate about the strong axis "
        "(I = h b^3/12, the joint rigid out of plane) with the same masses.",
        "Other placements miss the FEM values: the sensor mass at the payload gives "
        f"{_pair(dataclasses.replace(link, sensor_position=payload.position))}, the payload "
        f"at the tip (sensor {1e3 * pub.STEEL['sensor_from_payload']:.0f} mm inboard) "
        f"{_pair(tip_payload)}.",
    ]


# ====================================================================== Table 2.12
def _stability_rows(rep: Reproduction, link: Link, gains) -> list[str]:
    """Cells: closed-loop stability per gain for every candidate model; returns note text."""
    literal = []
    for kp in gains:
        row = f"Kp={kp:g} stability"
        for column, control in (
                ("max Re pole, velocity servo, absolute s (1/s)", physical_control(kp)),
                ("max Re pole, velocity servo, relative s (1/s)",
                 PControl(kp, "velocity", "relative", "negative")),
                ("max Re pole, acceleration reading (1/s)", reading_control(kp))):
            rep.add(row, column, None, float(np.max(link_loop(link, control).poles.real)))
        schemes = {}
        for name, control in (("literal", PControl(kp, "velocity", "relative", "negative")),
                              ("literal, other sign",
                               PControl(kp, "velocity", "relative", "positive")),
                              ("reading", reading_control(kp))):
            schemes[name] = thesis_scheme_stability(link, control, **_SCHEME).margin
        rep.add(row, "spectral radius, thesis Newmark scheme, literal", None,
                schemes["literal"])
        rep.add(row, "spectral radius, thesis Newmark scheme, reading", None,
                schemes["reading"])
        literal.append(f"Kp = {kp:g}: literal {schemes['literal']:.4f}, other sign "
                       f"{schemes['literal, other sign']:.4f}, reading "
                       f"{schemes['reading']:.6f}")
    return literal


def _minimum_bandwidth(link: Link, kp: float) -> float:
    """Lowest velocity-loop bandwidth (Hz) at which the absolute-velocity loop is stable."""
    lo, hi = 1.0, 1e5
    if not link_loop(link, PControl(kp, "velocity_loop", "absolute",
                                    bandwidth_hz=hi)).stability.stable:
        return math.inf
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        if link_loop(link, PControl(kp, "velocity_loop", "absolute",
                                    bandwidth_hz=mid)).stability.stable:
            hi = mid
        else:
            lo = mid
    return hi


@register("table-2.12", "Steel link, theta_m = 90 deg: residual RMS with P control off and on")
def _table_2_12(rep: Reproduction) -> None:
    link = steel_link()
    rep.fitted.append(fitted_gain_statement())
    k, misfit = fitted_acceleration_gain()
    notations = [reading for _, reading, _, _ in pub.TABLE_2_12]
    controls = [physical_control(g) for g in _GAINS] + [reading_control(g) for g in _GAINS]
    results = controlled_moves(link, STEEL_ANGLE, notations, controls, t_res=T_RES)
    angle_notes = []
    for (printed, reading, off, gains), row in zip(pub.TABLE_2_12, results, strict=True):
        label = printed if printed == reading else f"{printed} read {reading}"
        rms_off = row[0].rms_off
        rep.add(label, "RMS control-off (m/s^2)", off, rms_off)
        for kp, (on, red) in gains.items():
            physical = row[_GAINS.index(kp)]
            fitted = row[len(_GAINS) + _GAINS.index(kp)]
            rep.add(label, f"RMS Kp={kp:g} (m/s^2)", on, physical.rms_on,
                    thesis_reading=fitted.rms_on)
            rep.add(label, f"reduction Kp={kp:g} (%)", red, physical.reduction,
                    thesis_reading=fitted.reduction)
        angle_notes.append(
            f"{reading}: " + ", ".join(
                f"Kp = {kp:g}: {math.degrees(row[_GAINS.index(kp)].angle_change):+.2f} deg"
                for kp in gains) + f"; the reading's motor keeps turning at "
            f"{row[len(_GAINS)].final_speed:+.2e} rad/s (Kp = 10)")
    trapezoids = [printed for printed, reading, _, _ in pub.TABLE_2_12 if printed != reading]
    printed_rows = moves(link, STEEL_ANGLE, trapezoids + [pub.TABLE_2_12_TEXT_CASE_4[1]],
                         t_res=T_RES)
    printed_off = [off for printed, reading, off, _ in pub.TABLE_2_12 if printed != reading]
    times = printed_rows[0].profile
    scheme = (f"Newmark, dt = {1e3 * _SCHEME['dt']:g} ms, gamma = {_SCHEME['gamma']:g}, "
              "one-step delay")
    f1 = float(link.natural_frequencies(1)[0])
    fourth = pub.TABLE_2_12[3]
    schemes = _stability_rows(rep, link, _GAINS)
    bandwidths = {kp: _minimum_bandwidth(link, kp) for kp in (min(_GAINS), max(_GAINS))}
    one_over_2pi = controlled_moves(link, STEEL_ANGLE, notations,
                                    [reading_control(g, 1 / (2 * math.pi)) for g in _GAINS],
                                    t_res=T_RES)
    unit_k = controlled_moves(link, STEEL_ANGLE, notations,
                              [reading_control(g, 1.0) for g in _GAINS], t_res=T_RES)

    scheme_reductions = []
    for (_, _, _, gains), row in zip(pub.TABLE_2_12, results, strict=True):
        for kp in gains:
            run = thesis_scheme(link, reading_control(kp), row[0].move, **_SCHEME)
            scheme_reductions.append(f"{reduction(run.rms, row[0].rms_off):.1f}")

    def reductions(table) -> str:
        parts = []
        for (_, _, _, gains), row in zip(pub.TABLE_2_12, table, strict=True):
            parts += [f"{row[_GAINS.index(kp)].reduction:.1f}" for kp in gains]
        return ", ".join(parts)

    rep.notes += [
        "Control-OFF: true RMS of the absolute sensor acceleration over [t_m, t_m + "
        f"{T_RES:g} s] (exact modal closed form, {_MODES} bending modes, converged). The "
        "trapezoidal rows are read with the * on t_con: as printed ("
        f"{trapezoids[0]} = [{times.t_acc:g},{times.t_con:g},{times.t_dec:g},"
        f"{times.t_move:g}] and {trapezoids[1]}) they give "
        f"{printed_rows[0].rms_acceleration:.4g} and {printed_rows[1].rms_acceleration:.4g} "
        f"m/s^2, {printed_rows[0].rms_acceleration / printed_off[0]:.1f} and "
        f"{printed_rows[1].rms_acceleration / printed_off[1]:.1f} times the published "
        f"{printed_off[0]:g} and {printed_off[1]:g}. The text's fourth case "
        f"{pub.TABLE_2_12_TEXT_CASE_4[0]} read as {pub.TABLE_2_12_TEXT_CASE_4[1]} gives "
        f"{printed_rows[2].rms_acceleration:.4g} m/s^2 (the table's {fourth[1]} gives "
        f"{results[3][0].rms_off:.4g} for the printed {fourth[2]:g}).",
        "Actuator model (computed column): the servo runs in velocity mode, so its velocity "
        "loop makes the motor speed follow the command, theta' = u, with u = Kp (0 - s) and "
        "s the average absolute transverse velocity of all nodes (transverse positive in the "
        "direction of theta). The link sees the command only through theta'' = u': velocity "
        "feedback through a velocity source changes the inertia, it adds no damper, and "
        "switching the loop on makes the commanded speed jump (the resulting impulse in "
        "theta'' is taken exactly: the elastic velocities jump, the absolute ones do not). "
        "This is the physically right model for a velocity-mode servo whose velocity loop is "
        f"far faster than the {f1:.2f} Hz mode; its reductions are small and partly "
        "negative.",
        "Literal reading (relative velocities of the FE nodes, u = -Kp s): the effective "
        f"mass I - Kp r w^T is singular at Kp x-bar = 1 (x-bar = {link.mean_radius:.4g} m, "
        f"Kp = {1 / link.mean_radius:.4g} rad/m), so every published gain (from "
        f"{min(_GAINS):g} rad/m) is unstable in continuous time; the thesis' own scheme ("
        f"{scheme}, a resvib.control.SampledLoop) diverges for either sign. Spectral radii "
        "of that scheme: " + "; ".join(schemes) + ".",
        f"Thesis reading (the thesis_reading column): an angular-acceleration command "
        f"theta'' = k Kp s on the relative average velocity (the sign that damps), k fitted "
        f"to the {len(scheme_reductions)} published reductions: k = {k:.4f} 1/s (RMS "
        f"misfit {misfit:.2f} percentage points). Fitted, not derived: with k = 1/(2 pi) = "
        f"{1 / (2 * math.pi):.4f} the reductions are {reductions(one_over_2pi)} %; with "
        f"k = 1 they are {reductions(unit_k)} %. Run in the thesis' own scheme ({scheme}) "
        f"the fitted reading gives {', '.join(scheme_reductions)} %, as in continuous time. "
        f"Such a command equals a velocity loop of bandwidth k/(2 pi) = "
        f"{k / (2 * math.pi):.3f} Hz, {f1 / (k / (2 * math.pi)):.0f} times below the link's "
        "first mode and far below a servo's velocity loop; it also leaves the motor turning "
        "at a constant speed after the vibration has died out (a pole at 0).",
        "With a finite velocity-loop bandwidth f_v (theta'' = 2 pi f_v (u - theta')) the "
        "absolute-velocity loop of the computed column is stable only for "
        + " and ".join(f"f_v >= {bandwidths[kp]:.0f} Hz at Kp = {kp:g}" for kp in bandwidths)
        + ": the velocity-source idealisation matters.",
        "Positioning error theta(inf) - theta(t_m) that the velocity loop (no position "
        "loop) leaves: " + "; ".join(angle_notes) + ".",
    ]


# ====================================================================== Figures 2.30-2.33
#: Sampling of the drawn sensor signals, s.
_HISTORY_DT = 1e-3


def _history(link: Link, notation: str, controls, dt: float = _HISTORY_DT):
    """Sensor signal for t in [0, t_m + 4]: open loop, then each closed loop after t_m."""
    result = move(link, STEEL_ANGLE, notation, t_res=T_RES)
    t_move = result.profile.t_move
    curves = {}
    for label, control in [("control off", PControl(0.0))] + list(controls):
        run = controlled_history(link, result, control, dt)
        time, sensor = run.time, run.output("sensor")
        curves[label] = sensor[time >= t_move - 1e-12]
    before = time <= t_move + 1e-12
    return time[before], sensor[before], time[time >= t_move - 1e-12], curves


def _history_figure(rep: Reproduction, case: int) -> None:
    rep.fitted.append(fitted_gain_statement())
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    link = steel_link()
    printed, reading, off, gains = pub.TABLE_2_12[case]
    kps = list(gains)
    panels = []
    for title, factory in (("velocity-mode servo (computed)", physical_control),
                           ("acceleration reading, k fitted (thesis' reading)",
                            reading_control)):
        controls = [(f"Kp = {kp:g}", factory(kp)) for kp in kps]
        panels.append((title, _history(link, reading, controls)))
    results = controlled_moves(link, STEEL_ANGLE, [reading],
                               [physical_control(kp) for kp in kps]
                               + [reading_control(kp) for kp in kps], t_res=T_RES)[0]
    rep.add(reading, "RMS control-off (m/s^2)", off, results[0].rms_off)
    for i, kp in enumerate(kps):
        rep.add(reading, f"RMS Kp={kp:g} (m/s^2)", gains[kp][0], results[i].rms_on,
                thesis_reading=results[len(kps) + i].rms_on)
    rep.notes += [
        f"Sensor signal (absolute acceleration at r = {link.sensor_position:g} m) for "
        f"theta_m = {pub.STEEL_ANGLE:g} deg and "
        f"{printed}" + (f" (read {reading})" if printed != reading else "") + "; the "
        f"controller is switched on at t_m. Exact solution on a {1e3 * _HISTORY_DT:g} ms grid "
        "(modal model).",
        "Top: the physical velocity-mode servo (absolute velocity feedback); bottom: the "
        "fitted acceleration reading that reproduces the published reductions.",
    ]

    def draw(path) -> None:
        fig, axes = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True)
        for ax, (title, (t0, s0, t1, curves)) in zip(axes, panels, strict=True):
            ax.plot(t0, s0, color="k", lw=0.8)
            for label, values in curves.items():
                ax.plot(t1, values, lw=0.8, label=label)
            ax.axvline(t1[0], color="grey", ls=":")
            ax.set_title(title, fontsize=9)
            ax.set_ylabel("a_R (m/s²)")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        axes[-1].set_xlabel("time (s)")
        fig.suptitle(f"theta_m = {pub.STEEL_ANGLE:g}°, {printed}", fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    rep.figures[f"{rep.id}.png"] = draw


@register("figure-2.30", "Steel link: sensor signal for [*,0,0.1,1], control off and on")
def _figure_2_30(rep: Reproduction) -> None:
    _history_figure(rep, pub.FIGURE_CASES["figure-2.30"])


@register("figure-2.31", "Steel link: sensor signal for [*,0.1,0.1,1], control off and on")
def _figure_2_31(rep: Reproduction) -> None:
    _history_figure(rep, pub.FIGURE_CASES["figure-2.31"])


def _gain_figure(rep: Reproduction, case: int) -> None:
    rep.fitted.append(fitted_gain_statement())
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    link = steel_link()
    printed, reading, off, gains = pub.TABLE_2_12[case]
    kps = np.unique(np.concatenate([np.linspace(0.0, 100.0, 51), list(gains)]))
    physical = gain_sweep(link, STEEL_ANGLE, reading, kps, physical_control(0.0),
                          t_res=T_RES)
    fitted = gain_sweep(link, STEEL_ANGLE, reading, kps, reading_control(0.0),
                        t_res=T_RES)
    for kp, (on, _) in gains.items():
        i = int(np.argmin(np.abs(kps - kp)))
        rep.add(reading, f"RMS Kp={kp:g} (m/s^2)", on, physical[i].rms_on,
                thesis_reading=fitted[i].rms_on)
    best = int(np.argmin([r.rms_on for r in physical]))
    rep.notes += [
        f"RMS of the residual sensor signal versus Kp ({kps[0]:g} ... {kps[-1]:g} rad/m, "
        f"{kps.size} gains, exact) for "
        f"{printed}" + (f" read {reading}" if printed != reading else "") + ".",
        f"Physical velocity-mode servo: RMS {physical[0].rms_on:.4g} at Kp = 0, lowest "
        f"{physical[best].rms_on:.4g} m/s^2 at Kp = {kps[best]:g}; fitted reading: "
        f"{fitted[-1].rms_on:.4g} m/s^2 at Kp = 100 (monotonic decrease, as published).",
    ]

    def draw(path) -> None:
        fig, ax = plt.subplots(figsize=(6.4, 4))
        ax.plot(kps, [r.rms_on for r in physical], label="velocity-mode servo (computed)")
        ax.plot(kps, [r.rms_on for r in fitted], label="acceleration reading, k fitted")
        ax.plot([0.0] + list(gains), [off] + [v[0] for v in gains.values()], "ko",
                label="published (Table 2.12)")
        ax.set_xlabel("Kp (rad/m)")
        ax.set_ylabel("RMS a_R (m/s²)")
        ax.set_title(f"theta_m = {pub.STEEL_ANGLE:g}°, {printed}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    rep.figures[f"{rep.id}.png"] = draw


@register("figure-2.32", "Steel link: residual RMS versus Kp for [*,0,0.1,1]")
def _figure_2_32(rep: Reproduction) -> None:
    _gain_figure(rep, pub.FIGURE_GAINS["figure-2.32"])


@register("figure-2.33", "Steel link: residual RMS versus Kp for [*,0.1,0.1,1]")
def _figure_2_33(rep: Reproduction) -> None:
    _gain_figure(rep, pub.FIGURE_GAINS["figure-2.33"])
