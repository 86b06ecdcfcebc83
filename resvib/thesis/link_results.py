"""Reproductions of thesis section 2.6 (steel link) and chapter 3 (composite link).

Steel link: Table 2.11 (modes), Table 2.12 (residual RMS with and without P control after
the move) and Figures 2.30-2.33. Composite link: Tables 3.2-3.8 and Figure 3.6.

Conventions (DESIGN.md section 5, checked here):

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
import tomllib
from importlib import resources

import numpy as np

from ..calibrate import calibrate_parameter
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
from ..io import link_from_table
from ..metrics import reduction
from ..systems.laminate import Laminate, Ply
from ..systems.link import Link, Payload
from . import published_link as pub
from .reproduce import Reproduction, register

__all__ = ["T_RES", "steel_link", "composite_link", "physical_control", "reading_control",
           "fitted_acceleration_gain", "thesis_laminate"]

T_RES = 4.0  # residual window of the thesis, s
STEEL_ANGLE = math.radians(pub.STEEL_ANGLE)  # theta_m of Table 2.12, rad (printed in degrees)
_GAINS = (10.0, 30.0, 45.0, 90.0)


def _builtin_table(file: str) -> dict:
    text = (resources.files("resvib") / "models" / file).read_text(encoding="utf-8")
    return tomllib.loads(text)["link"]


@functools.cache
def steel_link() -> Link:
    """The steel link of Table 2.10 from the built-in model file."""
    return link_from_table(_builtin_table("thesis_steel_link.toml"), "thesis_steel_link.toml")


@functools.cache
def composite_link(layup: str, stiffness: str) -> Link:
    """The composite link of Table 3.1 for ``layup`` ("0/90", "45/-45").

    ``stiffness``: "narrow" or "plate" (CLT), "simulation" or "experiment" (E calibrated
    to the thesis' ANSYS or measured f1 of Table 3.2).
    """
    file = "composite_0_90.toml" if layup == "0/90" else "composite_45_45.toml"
    table = dict(_builtin_table(file))
    table.pop("calibrate_frequency", None)
    laminate = dict(table["laminate"])
    laminate["stiffness"] = stiffness if stiffness in ("narrow", "plate") else "narrow"
    table["laminate"] = laminate
    link = link_from_table(table, file)
    if stiffness in ("simulation", "experiment"):
        column = 0 if stiffness == "simulation" else 1
        link, _ = calibrate_parameter(link, "youngs_modulus", pub.TABLE_3_2[layup][1][column])
    return link


def physical_control(gain: float) -> PControl:
    """The physical model: velocity-mode servo, absolute velocity, u = -Kp s."""
    return PControl(gain, "velocity", "absolute", "negative")


@functools.cache
def fitted_acceleration_gain() -> tuple[float, float]:
    """k (1/s) of the acceleration reading fitted to Table 2.12, and the RMS misfit (points)."""
    cases = [(reading, kp, red) for _, reading, _, gains in pub.TABLE_2_12
             for kp, (_, red) in gains.items()]
    return fit_acceleration_gain(steel_link(), STEEL_ANGLE, cases, t_res=T_RES)


def reading_control(gain: float, k: float | None = None) -> PControl:
    """The reproduction setting: theta'' = k Kp s on the relative velocity (k fitted)."""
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
    tip_payload = dataclasses.replace(link, payloads=(Payload(0.5, 0.62),),
                                      sensor_position=0.445)
    rep.notes += [
        f"FE model: {link.elements} elements, {model.n_dof} DOF (axial DOFs kept, the "
        "thesis' 301), motor joint K_m = 16000 N m/rad, payload 0.62 kg lumped 15 mm from "
        "the end (r = 0.485 m), sensor 0.054 kg 55 mm inboard of it (r = 0.430 m), payload "
        "rotary inertia 0 (DESIGN.md section 5).",
        "Mode 2 is out of the motion plane, which the planar FE (thesis and resvib) does not "
        "contain; resvib's value is a clamped Euler-Bernoulli estimate about the strong axis "
        "(I = h b^3/12, the joint rigid out of plane) with the same masses.",
        "Other placements miss the FEM values: the sensor mass at the payload gives "
        f"{_pair(dataclasses.replace(link, sensor_position=0.485))}, the payload at the tip "
        f"(sensor 55 mm inboard) {_pair(tip_payload)}.",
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
            schemes[name] = thesis_scheme_stability(link, control).margin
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
    printed_rows = moves(link, STEEL_ANGLE, ["[*,0.1,0.1,1]", "[*,0.05,0.1,1]",
                                            pub.TABLE_2_12_TEXT_CASE_4[1]], t_res=T_RES)
    schemes = _stability_rows(rep, link, _GAINS)
    bandwidths = {kp: _minimum_bandwidth(link, kp) for kp in (10.0, 90.0)}
    one_over_2pi = controlled_moves(link, STEEL_ANGLE, notations,
                                    [reading_control(g, 1 / (2 * math.pi)) for g in _GAINS],
                                    t_res=T_RES)
    unit_k = controlled_moves(link, STEEL_ANGLE, notations,
                              [reading_control(g, 1.0) for g in _GAINS], t_res=T_RES)

    scheme_reductions = []
    for (_, _, _, gains), row in zip(pub.TABLE_2_12, results, strict=True):
        for kp in gains:
            run = thesis_scheme(link, reading_control(kp), row[0].move)
            scheme_reductions.append(f"{reduction(run.rms, row[0].rms_off):.1f}")

    def reductions(table) -> str:
        parts = []
        for (_, _, _, gains), row in zip(pub.TABLE_2_12, table, strict=True):
            parts += [f"{row[_GAINS.index(kp)].reduction:.1f}" for kp in gains]
        return ", ".join(parts)

    rep.notes += [
        "Control-OFF: true RMS of the absolute sensor acceleration over [t_m, t_m + 4 s] "
        "(exact modal closed form, 20 bending modes, converged). The trapezoidal rows are "
        "read with the * on t_con: as printed ([*,0.1,0.1,1] = [0.8,0.1,0.1,1] and "
        f"[*,0.05,0.1,1]) they give {printed_rows[0].rms_acceleration:.4g} and "
        f"{printed_rows[1].rms_acceleration:.4g} m/s^2, 2-4 times the published 6.2974 and "
        "3.4. The text's fourth case [*,0.1,0.05,1] read as [0.1,*,0.05,1] gives "
        f"{printed_rows[2].rms_acceleration:.4g} m/s^2 (the table's [0.05,*,0.1,1] fits "
        "3.4 about as well).",
        "Actuator model (computed column): the servo runs in velocity mode, so its velocity "
        "loop makes the motor speed follow the command, theta' = u, with u = Kp (0 - s) and "
        "s the average absolute transverse velocity of all nodes (transverse positive in the "
        "direction of theta). The link sees the command only through theta'' = u': velocity "
        "feedback through a velocity source changes the inertia, it adds no damper, and "
        "switching the loop on makes the commanded speed jump (the resulting impulse in "
        "theta'' is taken exactly: the elastic velocities jump, the absolute ones do not). "
        "This is the physically right model for a velocity-mode servo whose velocity loop is "
        "far faster than the 3.2 Hz mode; its reductions are small and partly negative.",
        "Literal reading (relative velocities of the FE nodes, u = -Kp s): the effective "
        "mass I - Kp r w^T is singular at Kp x-bar = 1 (x-bar = 0.25 m, Kp = 4 rad/m), so "
        "every published gain is unstable in continuous time; the thesis' own scheme "
        "(Newmark, dt = 5 ms, gamma = 0.005, one-step delay, a resvib.control.SampledLoop) "
        "diverges "
        "for either sign. Spectral radii of that scheme: " + "; ".join(schemes) + ".",
        f"Thesis reading (the thesis_reading column): an angular-acceleration command "
        f"theta'' = k Kp s on the relative average velocity (the sign that damps), k fitted "
        f"to the twelve published reductions: k = {k:.4f} 1/s (RMS misfit "
        f"{misfit:.2f} percentage points). Fitted, not derived: with k = 1/(2 pi) = 0.1592 "
        f"the reductions are {reductions(one_over_2pi)} %; with k = 1 they are "
        f"{reductions(unit_k)} %. Run in the thesis' own scheme (Newmark, dt = 5 ms, "
        f"gamma = 0.005, one-step delay) the fitted reading gives "
        f"{', '.join(scheme_reductions)} %, as in continuous time. Such a command equals "
        f"a velocity loop of bandwidth "
        f"k/(2 pi) = {k / (2 * math.pi):.3f} Hz, more than two orders of magnitude below "
        "the link's first mode and four below a servo's velocity loop; it also leaves the "
        "motor turning at a constant speed after the vibration has died out (a pole at 0).",
        "With a finite velocity-loop bandwidth f_v (theta'' = 2 pi f_v (u - theta')) the "
        "absolute-velocity loop of the computed column is stable only for f_v >= "
        f"{bandwidths[10.0]:.0f} Hz at Kp = 10 and f_v >= {bandwidths[90.0]:.0f} Hz at "
        "Kp = 90: the velocity-source idealisation matters.",
        "Positioning error theta(inf) - theta(t_m) that the velocity loop (no position "
        "loop) leaves: " + "; ".join(angle_notes) + ".",
    ]


# ====================================================================== Figures 2.30-2.33
def _history(link: Link, notation: str, controls, dt: float = 1e-3):
    """Sensor signal for t in [0, t_m + 4]: open loop, then each closed loop after t_m."""
    result = move(link, STEEL_ANGLE, notation, t_res=T_RES)
    t_move = result.profile.t_move
    curves = {}
    for label, control in [("control off", PControl(0.0))] + list(controls):
        run = controlled_history(link, result, control, dt)
        curves[label] = run["sensor"][run["time"] >= t_move - 1e-12]
        time = run["time"]
    before = time <= t_move + 1e-12
    return time[before], run["sensor"][before], time[time >= t_move - 1e-12], curves


def _history_figure(rep: Reproduction, case: int) -> None:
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
        f"Sensor signal (absolute acceleration at r = 0.43 m) for theta_m = 90 deg and "
        f"{printed}" + (f" (read {reading})" if printed != reading else "") + "; the "
        "controller is switched on at t_m. Exact solution on a 1 ms grid (modal model).",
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
        fig.suptitle(f"theta_m = 90°, {printed}", fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    rep.figures[f"{rep.id}.png"] = draw


@register("figure-2.30", "Steel link: sensor signal for [*,0,0.1,1], control off and on")
def _figure_2_30(rep: Reproduction) -> None:
    _history_figure(rep, 0)


@register("figure-2.31", "Steel link: sensor signal for [*,0.1,0.1,1], control off and on")
def _figure_2_31(rep: Reproduction) -> None:
    _history_figure(rep, 2)


def _gain_figure(rep: Reproduction, case: int) -> None:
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
        f"RMS of the residual sensor signal versus Kp (0 ... 100 rad/m, {kps.size} gains, "
        "exact) for "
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
        ax.set_title(f"theta_m = 90°, {printed}", fontsize=10)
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


# ====================================================================== Table 3.2
@register("table-3.2", "Composite link natural frequencies: CLT narrow, CLT plate, calibrated")
def _table_3_2(rep: Reproduction) -> None:
    moduli, brackets = [], []
    for layup, (label, _) in pub.LAYUPS.items():
        links = {s: composite_link(layup, s)
                 for s in ("narrow", "plate", "simulation", "experiment")}
        values = {}
        for s, link in links.items():
            in_plane = link.natural_frequencies(2)
            values[s] = {1: float(in_plane[0]),
                         2: float(link.out_of_plane_frequencies(1)[0]),
                         3: float(in_plane[1])}
        for mode, (simulation, experiment) in pub.TABLE_3_2[layup].items():
            row = f"{label} mode {mode}" + (" (out of plane)" if mode == 2 else "")
            rep.add(row, "simulation (Hz), CLT narrow b/d11", simulation, values["narrow"][mode])
            rep.add(row, "simulation (Hz), CLT plate D11 b", simulation, values["plate"][mode])
            rep.add(row, "simulation (Hz), E calibrated to it", simulation,
                    values["simulation"][mode])
            rep.add(row, "experiment (Hz), E calibrated to it", experiment,
                    values["experiment"][mode])
        f_sim = pub.TABLE_3_2[layup][1][0]
        brackets.append(f"{label} narrow {100 * (values['narrow'][1] / f_sim - 1):+.1f} %, "
                        f"plate {100 * (values['plate'][1] / f_sim - 1):+.1f} %")
        laminate = links["narrow"].laminate
        moduli.append(
            f"{label}: E narrow {laminate.effective_modulus('narrow') / 1e9:.3f} GPa, plate "
            f"{laminate.effective_modulus('plate') / 1e9:.3f} GPa, calibrated to the "
            f"simulation {links['simulation'].youngs_modulus / 1e9:.3f} GPa and to the "
            f"experiment {links['experiment'].youngs_modulus / 1e9:.3f} GPa; membrane "
            f"E_x = {laminate.membrane_modulus() / 1e9:.3f} GPa")
    rep.notes += [
        "Beam model: 40 Euler-Bernoulli elements, L = 400 mm, b = 20 mm, h = 2 mm (eight "
        "0.25 mm plies of Table 3.1, symmetric lay-ups [0/90]_2s and [45/-45]_2s), "
        "rho = 1780 kg/m^3, K_m = 16000 N m/rad, the 54 g sensor at 320 mm. The thesis' "
        "ANSYS shell model has 80 elements.",
        "Effective moduli: " + "; ".join(moduli) + ".",
        "CLT against the ANSYS f1: " + "; ".join(brackets) + ". For [45/-45] the ANSYS "
        "shell lies between the narrow beam (the other curvatures free) and the plate "
        "(transverse curvature suppressed), so calibrating the modulus to a measured f1 is "
        "the honest route (the calibrated cells of mode 1 equal the target by construction; "
        "modes 2 and 3 are then predictions).",
        "Mode 2 is the first bending mode out of the motion plane (strong axis, "
        "I = h b^3/12) where the laminate bends in its own plane: its modulus is the membrane "
        "E_x = 1/(h a11), scaled by the same calibration factor for the calibrated columns. "
        "The thesis' third experimental value for [45/-45], 57.3 Hz, cannot be the second "
        "in-plane bending mode (the ANSYS value is 35.0 Hz); it is probably another mode.",
    ]


# ====================================================================== Table 3.3
@register("table-3.3", "Composite link motion cases: stopping angle, motion time, T_1h")
def _table_3_3(rep: Reproduction) -> None:
    for case, (angle, t_m) in pub.TABLE_3_3.items():
        tables = [t for t, (c, _) in pub.MOTION_TABLES.items() if c == case]
        rows = pub.MOTION_TABLES[tables[0]][1]["0/90"]
        used_t_m = float(rows[0][0].strip("[]").split(",")[3])
        rep.add(case, "t_m (s)", t_m, used_t_m)
        omega = rows[0][1]  # triangular omega_max = theta_m / (t_m / 2)
        rep.add(case, "theta_m (deg) from the printed omega_max", angle,
                math.degrees(omega * t_m / 2))
    for layup, (label, _) in pub.LAYUPS.items():
        f_sim, f_exp = pub.TABLE_3_2[layup][1]
        for column, f, stiffness in (("T_1h simulation (s)", f_sim, "simulation"),
                                     ("T_1h experiment (s)", f_exp, "experiment")):
            link = composite_link(layup, stiffness)
            rep.add(label, column, 1 / f / 2, 0.5 / link.timing_frequency())
        narrow = composite_link(layup, "narrow")
        rep.add(label, "T_1h simulation (s), CLT narrow prediction", 1 / f_sim / 2,
                0.5 / narrow.timing_frequency())
    rep.notes += [
        "T_1h = 1/f1/2 with f1 of Table 3.2; computed from the links calibrated to each "
        "frequency (equal by construction) and from the uncalibrated CLT narrow-beam link.",
        "The printed omega_max of the triangular rows gives back theta_m = 2 omega t_m / 2 "
        "for every case (Case-3 is 30 deg although the text says 60 deg).",
    ]


# ====================================================================== Tables 3.4-3.8
def _motion_table(rep: Reproduction, table_id: str) -> None:
    case, layups = pub.MOTION_TABLES[table_id]
    angle, _ = pub.TABLE_3_3[case]
    for layup, rows in layups.items():
        label = pub.LAYUPS[layup][0]
        notations = [r[0] for r in rows]
        f_exp = pub.TABLE_3_2[layup][1][1]
        sim = composite_link(layup, "simulation")
        theta = math.radians(angle)
        own = moves(sim, theta, notations, t_res=T_RES)
        timed = moves(sim, theta, notations, timing_frequency=f_exp, t_res=T_RES)
        measured = moves(composite_link(layup, "experiment"), theta, notations,
                              t_res=T_RES)
        base = {}
        for i, (notation, omega, rms_exp, red_exp, rms_sim, red_sim) in enumerate(rows):
            group = notation.split(",")[1]
            if notation.split(",")[2] == "t1h":
                base[group] = i
            b = base[group]
            row = f"{label} {notation}"
            rep.add(row, "omega_max (rad/s)", omega, own[i].omega_max,
                    thesis_reading=timed[i].omega_max)
            rep.add(row, "RMS simulation (m/s^2)", rms_sim, own[i].rms_acceleration,
                    thesis_reading=timed[i].rms_acceleration)
            if red_sim is not None:
                rep.add(row, "reduction simulation (%)", red_sim,
                        reduction(own[i].rms_acceleration, own[b].rms_acceleration),
                        thesis_reading=reduction(timed[i].rms_acceleration,
                                                 timed[b].rms_acceleration))
            rep.add(row, "RMS experiment (m/s^2)", rms_exp, measured[i].rms_acceleration)
            if red_exp is not None:
                rep.add(row, "reduction experiment (%)", red_exp,
                        reduction(measured[i].rms_acceleration, measured[b].rms_acceleration))
    rep.notes += [
        f"{case}: theta_m = {angle:g} deg. Window RMS of the absolute sensor acceleration "
        "(54 g sensor at 320 mm) over [t_m, t_m + 4 s], batched modal closed form.",
        "Simulation columns: the link calibrated to the ANSYS f1 (3.2283, 2.6351 Hz). "
        "computed = motion timed with that model's own f1 (Table 3.3's T_1h of the "
        "simulation); thesis_reading = timed with the experimental f1 (3.2386, 2.5608 Hz), "
        "which alone reproduces the printed omega_max. Reductions are against the row with "
        "t_dec = t_1h and the same t_con.",
        "Experiment columns: the link calibrated to the measured f1, timed with it "
        "(a prediction of the measurement, no fitted factor).",
    ]


@register("table-3.4", "Composite link Case-1 (90 deg, 2 s): omega_max, RMS, reductions")
def _table_3_4(rep: Reproduction) -> None:
    _motion_table(rep, "table-3.4")
    rep.notes.append(
        "[0/90] [*,0,t1h,2] (3.4070) is almost equal to [*,2t1h,t1h,2] (3.4082) although its "
        "deceleration is 1.155 times larger; a linear model gives about that ratio between "
        "the two, so the published triangular cell looks inconsistent.")


@register("table-3.5", "Composite link Case-2 (60 deg, 2 s): omega_max, RMS, reductions")
def _table_3_5(rep: Reproduction) -> None:
    _motion_table(rep, "table-3.5")


@register("table-3.6", "Composite link Case-3 (30 deg, 2 s): omega_max, RMS, reductions")
def _table_3_6(rep: Reproduction) -> None:
    _motion_table(rep, "table-3.6")


@register("table-3.7", "Composite link Case-4 (60 deg, 1 s): omega_max, RMS, reductions")
def _table_3_7(rep: Reproduction) -> None:
    _motion_table(rep, "table-3.7")


@register("table-3.8", "Composite link Case-5 (60 deg, 4 s): omega_max, RMS, reductions")
def _table_3_8(rep: Reproduction) -> None:
    _motion_table(rep, "table-3.8")
    rep.notes.append(
        "[0/90] trapezoidal omega_max: printed 0.4681, computed 0.4861 rad/s "
        "(= 1.0472/(2 + T_1h)): transposed digits.")


# ====================================================================== Figure 3.6
@register("figure-3.6", "Composite link Case-1: residual RMS versus deceleration time")
def _figure_3_6(rep: Reproduction) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    angle = pub.TABLE_3_3["Case-1"][0]
    k_values = np.linspace(0.5, 6.5, 241)
    curves = {}
    for layup, (label, _) in pub.LAYUPS.items():
        f_exp = pub.TABLE_3_2[layup][1][1]
        t1h = 0.5 / f_exp
        link = composite_link(layup, "simulation")
        for name, tc in (("triangular [*,0,T,2]", "0"), ("trapezoidal [*,2t1h,T,2]", "2t1h")):
            notations = [f"[*,{tc},{k * t1h:.12g},2]" for k in k_values]
            rms = np.array([m.rms_acceleration for m in moves(
                link, math.radians(angle), notations, timing_frequency=f_exp, t_res=T_RES)])
            curves[(label, name)] = rms
            inside = (k_values > 1.5) & (k_values < 6.5)
            best = int(np.argmin(np.where(inside, rms, np.inf)))
            rep.add(f"{label} {name}", "t_dec of the lowest RMS / T_1h", 2.0, k_values[best])
            minima = np.flatnonzero((rms[1:-1] < rms[:-2]) & (rms[1:-1] < rms[2:])) + 1
            rep.notes.append(f"{label} {name}: local minima at t_dec/T_1h = "
                             + ", ".join(f"{k_values[i]:.3f}" for i in minima) + ".")
    rep.notes += [
        "Sweep of t_dec = k T_1h, k = 0.5 ... 6.5 (241 moves per curve, batched modal closed "
        "form), the link calibrated to the ANSYS f1 and the motions timed with the "
        "experimental f1 as in Table 3.4; published points are the Table 3.4 cells.",
        "The thesis: t_dec = 2 T_1h is the most effective; the computed cells are the "
        "deceleration times of the lowest RMS on each curve (grid step 0.025 T_1h).",
    ]

    def draw(path) -> None:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=False)
        for ax, (layup, (label, _)) in zip(axes, pub.LAYUPS.items(), strict=True):
            rows = pub.MOTION_TABLES["table-3.4"][1][layup]
            for (lab, name), rms in curves.items():
                if lab == label:
                    ax.plot(k_values, rms, label=f"computed {name}")
            for start, marker in ((0, "o"), (6, "s")):
                ks = np.arange(1, 7)
                ax.plot(ks, [r[4] for r in rows[start:start + 6]], "k" + marker, ms=4,
                        mfc="none", label="published simulation" if start == 0 else None)
                ax.plot(ks, [r[2] for r in rows[start:start + 6]], "r" + marker, ms=4,
                        mfc="none", label="published experiment" if start == 0 else None)
            ax.set_title(f"{label}, Case-1 (90°, 2 s)", fontsize=10)
            ax.set_xlabel("t_dec / T_1h")
            ax.set_ylabel("RMS a_R (m/s²)")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    rep.figures[f"{rep.id}.png"] = draw


# a laminate of the thesis, for the CLI's ``resvib laminate`` example and the tests
def thesis_laminate(layup: str) -> Laminate:
    """The eight-ply laminate of Table 3.1 for ``layup`` ("0/90" or "45/-45")."""
    c = pub.COMPOSITE
    ply = Ply(c["E1"], c["E2"], c["nu12"], c["G12"], c["thickness"] / c["plies"],
              0.0, c["density"])
    return Laminate.from_angles(pub.LAYUPS[layup][1], ply)
