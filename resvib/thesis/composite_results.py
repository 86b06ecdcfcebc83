"""Reproductions of thesis chapter 3: the single-link composite manipulator.

Tables 3.2-3.8 and Figure 3.6. Eight plies, symmetric lay-ups [0/90]_2s and [45/-45]_2s;
the ``simulation`` columns are compared with the link whose effective modulus is
calibrated to the thesis' ANSYS f1 (3.2283, 2.6351 Hz), the ``experiment`` columns with the
one calibrated to the measured f1 (3.2386, 2.5608 Hz). The simulation column's motions
were timed with the *experimental* f1 (``thesis_reading``); ``computed`` times them with the
model's own f1, as Table 3.3 says. Every RMS is the true continuous-time RMS of the
absolute sensor acceleration over [t_m, t_m + 4 s] (modal closed form).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..calibrate import calibrate_parameter
from ..design import moves
from ..io import link_from_table, model_table
from ..metrics import reduction
from ..systems.laminate import Laminate, Ply
from ..systems.link import Link
from . import published_link as pub
from .link_results import T_RES
from .reproduce import Reproduction, register

__all__ = ["cancelled", "composite_link", "deviation_summary", "deviations", "fitted_moduli",
           "thesis_laminate"]


@functools.cache
def composite_link(layup: str, stiffness: str) -> Link:
    """The composite link of Table 3.1 for ``layup`` ("0/90", "45/-45").

    Parameters
    ----------
    layup : {"0/90", "45/-45"}
        The laminate.
    stiffness : {"narrow", "plate", "simulation", "experiment"}
        E from CLT ("narrow" or "plate"), or calibrated to the thesis' ANSYS or measured
        f1 of Table 3.2.

    Returns
    -------
    Link
    """
    model = "composite-0-90" if layup == "0/90" else "composite-45-45"
    table = model_table(model, "link")
    table.pop("calibrate_frequency", None)
    laminate = dict(table["laminate"])
    laminate["stiffness"] = stiffness if stiffness in ("narrow", "plate") else "narrow"
    table["laminate"] = laminate
    link = link_from_table(table, model)
    if stiffness in ("simulation", "experiment"):
        column = 0 if stiffness == "simulation" else 1
        link, _ = calibrate_parameter(link, "youngs_modulus", pub.TABLE_3_2[layup][1][column])
    return link


# ====================================================================== Table 3.2
def fitted_moduli() -> str:
    """The statement of the moduli calibrated to the thesis' frequencies (for ``fitted``).

    Returns
    -------
    str
    """
    parts = []
    for layup, (label, _) in pub.LAYUPS.items():
        sim, exp = pub.TABLE_3_2[layup][1]
        parts.append(f"{label} {composite_link(layup, 'simulation').youngs_modulus / 1e9:.4f} "
                     f"GPa to the ANSYS f1 {sim:g} Hz and "
                     f"{composite_link(layup, 'experiment').youngs_modulus / 1e9:.4f} GPa to "
                     f"the measured {exp:g} Hz")
    return ("The links' effective Young's modulus is calibrated (fitted) to the thesis' "
            "first frequencies of Table 3.2: " + "; ".join(parts) + ". Every 'E calibrated', "
            "simulation and experiment cell depends on it.")


@register("table-3.2", "Composite link natural frequencies: CLT narrow, CLT plate, calibrated")
def _table_3_2(rep: Reproduction) -> None:
    rep.fitted.append(fitted_moduli())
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
    link = composite_link(next(iter(pub.LAYUPS)), "narrow")
    plies = link.laminate.plies
    rep.notes += [
        f"Beam model: {link.elements} Euler-Bernoulli elements, L = {1e3 * link.length:g} mm, "
        f"b = {1e3 * link.width:g} mm, h = {1e3 * link.thickness:g} mm ({len(plies)} plies "
        f"of {1e3 * plies[0].thickness:g} mm of Table 3.1, symmetric lay-ups "
        + " and ".join(f"{label}_2s" for label, _ in pub.LAYUPS.values())
        + f"), rho = {link.density:.0f} kg/m^3, K_m = {link.joint_stiffness:g} N m/rad, the "
        f"{1e3 * link.sensor_mass:g} g sensor at {1e3 * link.sensor_position:g} mm. The "
        "thesis' ANSYS shell model has 80 elements.",
        "Effective moduli: " + "; ".join(moduli) + ".",
        "CLT against the ANSYS f1: " + "; ".join(brackets) + ". For [45/-45] the ANSYS "
        "shell lies between the narrow beam (the other curvatures free) and the plate "
        "(transverse curvature suppressed), so calibrating the modulus to a measured f1 is "
        "the honest route (the calibrated cells of mode 1 equal the target by construction; "
        "modes 2 and 3 are then predictions).",
        "Mode 2 is the first bending mode out of the motion plane (strong axis, "
        "I = h b^3/12) where the laminate bends in its own plane: its modulus is the membrane "
        "E_x = 1/(h a11), scaled by the same calibration factor for the calibrated columns. "
        f"The thesis' third experimental value for {pub.LAYUPS['45/-45'][0]}, "
        f"{pub.TABLE_3_2['45/-45'][3][1]:.1f} Hz, cannot be the second in-plane bending mode "
        f"(the ANSYS value is {pub.TABLE_3_2['45/-45'][3][0]:.1f} Hz); it is probably "
        "another mode.",
    ]


# ====================================================================== Table 3.3
@register("table-3.3", "Composite link motion cases: stopping angle, motion time, T_1h")
def _table_3_3(rep: Reproduction) -> None:
    rep.fitted.append(fitted_moduli())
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
        f"for every case (Case-3 is {pub.TABLE_3_3['Case-3'][0]:g} deg although the text "
        f"says {pub.TABLE_3_3_TEXT_CASE_3_ANGLE:g} deg).",
    ]


# ====================================================================== Tables 3.4-3.8
def _motion_table(rep: Reproduction, table_id: str) -> None:
    rep.fitted.append(fitted_moduli())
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
    f1 = {column: ", ".join(f"{pub.TABLE_3_2[layup][1][column]:g}" for layup in pub.LAYUPS)
          for column in (0, 1)}
    rep.notes += [
        f"{case}: theta_m = {angle:g} deg. Window RMS of the absolute sensor acceleration "
        f"({1e3 * sim.sensor_mass:g} g sensor at {1e3 * sim.sensor_position:g} mm) over "
        f"[t_m, t_m + {T_RES:g} s], batched modal closed form.",
        f"Simulation columns: the link calibrated to the ANSYS f1 ({f1[0]} Hz). "
        "computed = motion timed with that model's own f1 (Table 3.3's T_1h of the "
        f"simulation); thesis_reading = timed with the experimental f1 ({f1[1]} Hz), "
        "which alone reproduces the printed omega_max. Reductions are against the row with "
        "t_dec = t_1h and the same t_con.",
        "Experiment columns: the link calibrated to the measured f1, timed with it "
        "(a prediction of the measurement, no fitted factor).",
        deviation_summary(rep.cells),
    ]


#: The columns of Tables 3.4-3.8 whose deviations :func:`deviation_summary` states:
#: (column, field, name, unit of the deviation).
_SUMMARISED = (
    ("RMS simulation (m/s^2)", "computed", "RMS simulation, own-f1 timing", "%"),
    ("RMS simulation (m/s^2)", "thesis_reading", "RMS simulation, thesis' timing", "%"),
    ("reduction simulation (%)", "computed", "reduction simulation, own-f1 timing", "points"),
    ("reduction simulation (%)", "thesis_reading", "reduction simulation, thesis' timing",
     "points"),
    ("RMS experiment (m/s^2)", "computed", "RMS experiment (prediction)", "%"),
    ("reduction experiment (%)", "computed", "reduction experiment (prediction)", "points"),
)


def cancelled(row: str) -> bool:
    """Whether a Tables 3.4-3.8 row cancels its residual (t_dec = 2 t_1h, a whole period):
    its RMS is a small difference of large terms and is stated apart.

    Parameters
    ----------
    row : str
        The cell's row (lay-up and notation).

    Returns
    -------
    bool
    """
    return row.rsplit("[", 1)[1].split(",")[2] == "2t1h"


def deviations(cells, column: str, field: str, unit: str) -> list[tuple[float, str]]:
    """(deviation, row) of one column of a motion table: relative in % for an RMS,
    percentage points for a reduction.

    Parameters
    ----------
    cells : list of Cell
    column : str
        The column's name.
    field : {"computed", "thesis_reading"}
    unit : {"%", "points"}

    Returns
    -------
    list of (float, str)
        The deviation (% for an RMS, percentage points for a reduction) and the row.
    """
    out = []
    for cell in cells:
        value = getattr(cell, field)
        if cell.column != column or value is None or cell.published is None:
            continue
        out.append((100 * (value / cell.published - 1) if unit == "%" else
                    value - cell.published, cell.row))
    return out


def deviation_summary(cells) -> str:
    """Every deviation of a motion table from the printed values, column by column: the
    range over the rows that do not cancel, and the cancelling rows apart.

    Parameters
    ----------
    cells : list of Cell

    Returns
    -------
    str
    """
    parts = []
    for column, field, name, unit in _SUMMARISED:
        found = deviations(cells, column, field, unit)
        # a cancelled RMS is a small difference of large terms; its reduction is not
        plain = [d for d in found if unit == "points" or not cancelled(d[1])]
        text = f"{name} {min(plain)[0]:+.1f} to {max(plain)[0]:+.1f} {unit}" if plain else ""
        apart = [f"{row} {value:+.1f}" for value, row in found
                 if unit == "%" and cancelled(row)]
        if apart:
            text += f" (rows with t_dec = 2 t_1h, cancelling: {', '.join(apart)} %)"
        parts.append(text)
    return ("Deviations from the printed values (relative for RMS, in points for "
            "reductions; a reduction against the row with t_dec = t_1h): "
            + "; ".join(p for p in parts if p) + ".")


@register("table-3.4", "Composite link Case-1 (90 deg, 2 s): omega_max, RMS, reductions")
def _table_3_4(rep: Reproduction) -> None:
    _motion_table(rep, "table-3.4")
    cells = {(c.row, c.column): c for c in rep.cells}
    label = pub.LAYUPS["0/90"][0]
    tri, trap = (cells[(f"{label} {n}", "RMS simulation (m/s^2)")]
                 for n in ("[*,0,t1h,2]", "[*,2t1h,t1h,2]"))
    omega = [cells[(c.row, "omega_max (rad/s)")].published for c in (tri, trap)]
    rep.notes.append(
        f"{label} [*,0,t1h,2] ({tri.published:.4f}) is almost equal to [*,2t1h,t1h,2] "
        f"({trap.published:.4f}) although its deceleration (omega_max / t_dec, the same "
        f"t_dec) is {omega[0] / omega[1]:.3f} times larger; the linear model gives "
        f"{tri.thesis_reading / trap.thesis_reading:.3f} between the two, so the published "
        "triangular cell looks inconsistent.")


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
    cell = next(c for c in rep.cells if c.row.startswith(pub.LAYUPS["0/90"][0] + " [*,2t1h,")
                and c.column == "omega_max (rad/s)")
    rep.notes.append(
        f"{pub.LAYUPS['0/90'][0]} trapezoidal omega_max: printed {cell.published:g}, "
        f"computed {cell.thesis_reading:.4f} rad/s: transposed digits.")


# ====================================================================== Figure 3.6
@register("figure-3.6", "Composite link Case-1: residual RMS versus deceleration time")
def _figure_3_6(rep: Reproduction) -> None:
    rep.fitted.append(fitted_moduli())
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
        f"Sweep of t_dec = k T_1h, k = {k_values[0]:g} ... {k_values[-1]:g} ({k_values.size} "
        "moves per curve, batched modal closed form), the link calibrated to the ANSYS f1 "
        "and the motions timed with the experimental f1 as in Table 3.4; published points "
        "are the Table 3.4 cells.",
        "The thesis: t_dec = 2 T_1h is the most effective; the computed cells are the "
        "deceleration times of the lowest RMS on each curve (grid step "
        f"{k_values[1] - k_values[0]:g} T_1h).",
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
    """The eight-ply laminate of Table 3.1 for ``layup`` ("0/90" or "45/-45").

    Parameters
    ----------
    layup : {"0/90", "45/-45"}
        The laminate.

    Returns
    -------
    Laminate
    """
    c = pub.COMPOSITE
    ply = Ply(c["E1"], c["E2"], c["nu12"], c["G12"], c["thickness"] / c["plies"],
              0.0, c["density"])
    return Laminate.from_angles(pub.LAYUPS[layup][1], ply)
