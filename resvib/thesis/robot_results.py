"""Reproductions of thesis chapter 4: the positioning axes of the six-axis serial robot.

Table 4.1 (sections from their printed dimensions), Table 4.4 (residual RMS of the
receiving point's acceleration a_R and its reductions for t_dec = k t_1h), Figures 4.9 and
4.10 (example signals), Figure 4.11 (RMS versus t_dec), the sensitivity of f1 to what the
thesis does not give, and the f1 workspace map.

Conventions, checked here:

- the model is the built-in ``thesis-robot`` (every assumption is written in its file);
  the motion M1 moves axes 1-3 by 60, 60 and 80 degrees from [0, -30, -30] to [60, 30, 50]
  degrees in t_m = 1.5 s with one triangular timing [*,0,k t1h,t_m] (Figure 4.7), t_1h from
  the undamped f1 at the stop pose (section 4.2.5), residual window t_res = 1 s;
- the RMS is the continuous-time RMS of the absolute a_R (elastic plus the rigid
  (r_j . c) theta_j'') over [t_m, t_m + 1 s] on the frame frozen at the stop pose (modal
  closed form, 20 modes);
- the model as assumed gives its own f1; the ``ANSYS`` columns are compared with the model
  whose three motor stiffnesses K_m are scaled by one factor to the thesis' ANSYS f1
  (9.20 Hz), the ``experiment`` columns with the one scaled to the measured f1 (9.03 Hz):
  a named calibration, reported with its factor.
"""

from __future__ import annotations

import copy
import functools
import math

import numpy as np

from ..calibrate import Calibration, calibrate
from ..design import frequency_map, moves, sweep
from ..design import move as design_move
from ..io import frame_from_table, model_table
from ..metrics import reduction
from ..model import LinearModel
from ..motion import trapezoidal_batch
from ..notation import profile_from_notation
from ..plot import plt
from ..solvers.modal import ModalSolver
from ..systems.frame3d import Frame3D, Section3D
from . import published_robot as pub
from .reproduce import Reproduction, register

__all__ = ["SHEAR_COEFFICIENT", "START", "STOP", "TRAVEL", "calibrated_robot", "fitted_joints",
           "robot", "robot_table", "shear_flexibility"]

#: start pose of motion M1, rad
START = np.radians(pub.START_DEG)
#: stop pose of motion M1, rad
STOP = np.radians(pub.STOP_DEG)
#: travel of motion M1 (axes 1-3), rad
TRAVEL = STOP - START
_MODEL = "thesis-robot"
_KS = tuple(row[0] for row in pub.TABLE_4_4.values())
_COLUMNS = {"ANSYS": (1, 3, 4), "experiment": (0, 1, 2)}  # f1 index, RMS and reduction fields


def robot_table() -> dict:
    """The ``[frame]`` table of the built-in ``thesis-robot`` (a fresh copy to edit).

    Returns
    -------
    dict
        The table as parsed (SI units).
    """
    return copy.deepcopy(_table())


@functools.cache
def _table() -> dict:
    return model_table(_MODEL, "frame")


@functools.cache
def robot(element_size: float | None = None) -> Frame3D:
    """The thesis robot as assumed in its model file (optionally on another mesh).

    Parameters
    ----------
    element_size : float, optional
        Largest element length, m (default the file's 25 mm).

    Returns
    -------
    Frame3D
    """
    return frame_from_table(_table(), _MODEL, element_size)


@functools.cache
def calibrated_robot(target_hz: float) -> tuple[Frame3D, Calibration]:
    """The robot with K_m1 = K_m2 = K_m3 scaled by one factor so that f1 at the stop pose
    is ``target_hz``.

    Parameters
    ----------
    target_hz : float
        f1 at the stop pose, Hz.

    Returns
    -------
    frame : Frame3D
        The calibrated robot (zero pose).
    calibration : Calibration
        The factor (dimensionless) and the frequency reached, Hz.
    """
    base = robot()
    result = calibrate(lambda c: base.with_joint_stiffness(c).linear_model(STOP), 1.0,
                       target_hz)
    return base.with_joint_stiffness(result.value), result


def _m1(frame: Frame3D, ks=_KS, t_res: float = pub.T_RES):
    """The Table 4.4 moves [*,0,k t1h,1.5] on ``frame`` frozen at the stop pose."""
    return moves(frame.posed(STOP), TRAVEL, [f"[*,0,{k:g}t1h,{pub.T_MOVE:g}]" for k in ks],
                 t_res=t_res)


def _rms(frame: Frame3D, ks=_KS) -> np.ndarray:
    return np.array([r.rms_acceleration for r in _m1(frame, ks)])


def _mode_rms(frame: Frame3D, k: float) -> tuple[np.ndarray, np.ndarray]:
    """f (Hz) and the residual RMS of a_R (m/s^2) that each mode alone leaves after the move
    [*,0,k t1h,1.5] (the modal model at the stop pose, one mode at a time)."""
    setup = frame.posed(STOP).motion_setup()
    modal = setup.model
    profile = profile_from_notation(f"[*,0,{k:g}t1h,{pub.T_MOVE:g}]", 1.0, setup.half_periods)
    batch = trapezoidal_batch(1.0, profile.t_acc, profile.t_con, profile.t_dec)
    row = modal.output_row("sensor")
    rms = np.empty(modal.n_dof)
    for i in range(modal.n_dof):
        one = LinearModel(modal.M[i:i + 1, i:i + 1], modal.C[i:i + 1, i:i + 1],
                          modal.K[i:i + 1, i:i + 1], B2=modal.B2[i:i + 1],
                          input_names=modal.input_names)
        solver = ModalSolver(one, dict(zip(setup.inputs, TRAVEL, strict=True)))
        rms[i] = solver.residual_rms(batch, pub.T_RES, row[i:i + 1])[1][0]
    return np.sqrt(np.diag(modal.K)) / (2 * math.pi), rms


# ====================================================================== Table 4.1
def _printed_section(name: str) -> Section3D:
    """Table 4.1's section from its printed dimensions (cm -> m), with the long side of a
    rectangle along the local z axis."""
    shape, dims, *_ = pub.TABLE_4_1[name]
    e, g, rho = pub.TABLE_4_3["youngs_modulus"], 80.8e9, 1.0
    if shape == "tube":
        return Section3D.tube(name, e, g, rho, dims[1] / 100, dims[0] / 100)
    if shape == "rectangle":
        return Section3D.rectangle(name, e, g, rho, dims[1] / 100, dims[0] / 100)
    return Section3D.box(name, e, g, rho, dims[1] / 100, dims[0] / 100, dims[2] / 100)


def _member_31_dimensions() -> tuple[float, float]:
    """The rectangle (long, short side, cm) whose A and I_y are Table 4.1's Member-31 row."""
    _, _, area, _, i_y = pub.TABLE_4_1["Member-31"]
    # A = b h and I_y = b h^3/12 give h^2 = 12 I_y / A
    long = math.sqrt(12.0 * i_y / area)
    return long, area / long


@register("table-4.1", "Robot cross-sections: areas and moments of inertia from the dimensions")
def _table_4_1(rep: Reproduction) -> None:
    mismatched = []
    for name, (_shape, dims, area, i_x, i_y) in pub.TABLE_4_1.items():
        section = _printed_section(name)
        small, large = sorted((section.iy, section.iz))
        computed = {"area (cm²)": section.area * 1e4, "I_x (cm⁴)": small * 1e8,
                    "I_y (cm⁴)": large * 1e8}
        reading = {}
        if name == "Member-31":
            long, short = _member_31_dimensions()
            fitted = Section3D.rectangle(name, 1.0, 1.0, 1.0, short / 100, long / 100)
            small_f, large_f = sorted((fitted.iy, fitted.iz))
            reading = {"area (cm²)": fitted.area * 1e4, "I_x (cm⁴)": small_f * 1e8,
                       "I_y (cm⁴)": large_f * 1e8}
        for (column, value), printed in zip(computed.items(), (area, i_x, i_y), strict=True):
            rep.add(f"{name} {' x '.join(f'{d:g}' for d in dims)} cm", column, printed, value,
                    reading.get(column))
            if abs(value - printed) > 0.005 * printed:
                mismatched.append(f"{name} {column}")
    long, short = _member_31_dimensions()
    rep.notes += [
        f"Rows whose printed values do not follow from their printed dimensions (> 0.5 %): "
        f"{', '.join(mismatched) or 'none'}.",
        f"Member-31: the printed A = {pub.TABLE_4_1['Member-31'][2]} cm² and I_y = "
        f"{pub.TABLE_4_1['Member-31'][4]} cm⁴ follow from a {long:.4g} x {short:.4g} cm "
        "rectangle (the thesis' reading column, which then also gives I_x); the printed "
        "4.5 cm is that side rounded. The model uses the printed values.",
        "I_x is the smaller and I_y the larger second moment of each section (the printed "
        "order); tube: pi (R1^4 - R0^4)/4, box: outer minus inner rectangle.",
        "Member masses rho A L (Table 4.3 densities and lengths): "
        + ", ".join(f"{m.start}{m.end} {m.section.mass_per_length * _length(m):.3g} kg"
                    for m in robot().members)
        + f"; with the motors {_total_mass(robot()):.4g} kg in all.",
    ]


def _length(member) -> float:
    nodes = robot().nodes
    return float(np.linalg.norm(np.subtract(nodes[member.end], nodes[member.start])))


def _total_mass(frame: Frame3D) -> float:
    members = sum(m.section.mass_per_length * _length(m) for m in frame.members)
    return members + sum(m for m, _ in frame.masses.values())


def fitted_joints(columns: tuple[str, ...] = ("ANSYS", "experiment")) -> str:
    """The statement of the joint-stiffness calibration to the thesis' f1 (for ``fitted``).

    Parameters
    ----------
    columns : tuple of str
        The Table 4.4 columns whose calibration the result uses.

    Returns
    -------
    str
    """
    f_model = float(robot().natural_frequencies(1, STOP)[0])
    parts = []
    for column in columns:
        target = pub.TABLE_4_4_F1[_COLUMNS[column][0]]
        parts.append(f"x {calibrated_robot(target)[1].value:.5f} to the {column} f1 "
                     f"{target:g} Hz")
    return (f"K_m of joints 1-3 scaled by one factor fitted to the thesis' f1 at the stop "
            f"pose (the model as assumed gives {f_model:.4f} Hz): " + ", ".join(parts)
            + ". Every cell of the calibrated model depends on it.")


# ====================================================================== Table 4.4
@register("table-4.4", "Robot motion M1: residual RMS of a_R and reductions for t_dec = k t1h")
def _table_4_4(rep: Reproduction) -> None:
    rep.fitted.append(fitted_joints())
    f_model = float(robot().natural_frequencies(3, STOP)[0])
    for column, (index, *_) in _COLUMNS.items():
        rep.add("f1 at the stop pose (Hz)", f"{column}, model as assumed",
                pub.TABLE_4_4_F1[index], f_model)
    base_rms = _rms(robot())
    published_from = {}
    for column, (index, rms_field, red_field) in _COLUMNS.items():
        frame, fit = calibrated_robot(pub.TABLE_4_4_F1[index])
        rms = _rms(frame)
        printed = np.array([row[rms_field] for row in pub.TABLE_4_4.values()])
        implied = reduction(printed, printed[0])
        published_from[column] = implied
        for i, (motion, row) in enumerate(pub.TABLE_4_4.items()):
            label = f"{motion} [*,0,{row[0]}t1h,1.5]"
            rep.add(label, f"RMS {column} (m/s²), K_m x {fit.value:.4f}", row[rms_field],
                    rms[i])
            if i:
                rep.add(label, f"reduction {column} (%), K_m x {fit.value:.4f}",
                        row[red_field], reduction(rms[i], rms[0]), implied[i],
                        reading_source="printed")
        rep.notes.append(
            f"{column}: K_m1 = K_m2 = K_m3 scaled by {fit.value:.5f} (to "
            f"{fit.value * pub.TABLE_4_3['joint_stiffness']:.6g} N m/rad) brings f1 at the "
            f"stop pose from {f_model:.5g} to {fit.frequency_hz:.5g} Hz; the moves are timed "
            f"with that f1 (t_1h = {0.5 / fit.frequency_hz:.5g} s).")
    for k, texts in pub.TEXT_REDUCTIONS.items():
        for column, value in zip(("ANSYS", "experiment"), texts, strict=True):
            index = _KS.index(k)
            frame, fit = calibrated_robot(pub.TABLE_4_4_F1[_COLUMNS[column][0]])
            rms = _rms(frame, (1, k))
            rep.add(f"text: {k}t1h", f"reduction {column} (%)", value,
                    reduction(rms[1], rms[0]), published_from[column][index],
                    reading_source="printed")
    rows_ok = {column: [m for i, m in enumerate(pub.TABLE_4_4) if i and abs(
        published_from[column][i] - pub.TABLE_4_4[m][_COLUMNS[column][2]]) <= 0.05]
        for column in _COLUMNS}
    beta = pub.TABLE_4_3["beta"]
    freqs, alone = _mode_rms(robot(), 1)
    top = np.argsort(alone)[::-1][:3]
    alternative = _variant(_axes_reversed)
    freqs_alt, alone_alt = _mode_rms(alternative, 1)
    top_alt = np.argsort(alone_alt)[::-1][:3]
    rep.notes += [
        "Model as assumed (uncalibrated): RMS "
        + ", ".join(f"{k}t1h {v:.4g}" for k, v in zip(_KS, base_rms, strict=True))
        + " m/s²; reductions "
        + ", ".join(f"{v:.1f}" for v in reduction(base_rms[1:], base_rms[0])) + " %.",
        "What the printed numbers say (the reading column here is arithmetic on the "
        "thesis' printed RMS column, 1 - RMS_k/RMS_a, not a model result, and is not counted "
        "as a model match): the ANSYS reductions follow from its RMS "
        f"column for {', '.join(rows_ok['ANSYS']) or 'no row'} (M1_c's printed "
        f"{pub.TABLE_4_4['M1_c'][4]:g} % is {published_from['ANSYS'][2]:.2f} % by its RMS); "
        f"the experiment reductions do for {', '.join(rows_ok['experiment']) or 'no row'} "
        f"(M1_b: 1 - {pub.TABLE_4_4['M1_b'][1]:g}/{pub.TABLE_4_4['M1_a'][1]:g} = "
        f"{published_from['experiment'][1]:.1f} %, printed {pub.TABLE_4_4['M1_b'][2]:g} %). "
        "The text's "
        + " and ".join(f"{a:g} % / {b:g} % ({k}t1h)" for k, (a, b) in
                       pub.TEXT_REDUCTIONS.items())
        + " match neither column.",
        f"Figure 4.7 gives t_dec = {pub.FIGURE_4_7['t_dec']} s, one period at "
        f"{1 / pub.FIGURE_4_7['t_dec']:.4g} Hz (t_acc + t_dec = "
        f"{pub.FIGURE_4_7['t_acc'] + pub.FIGURE_4_7['t_dec']:.4g} s = t_m): a 2t1h case "
        "timed with neither printed f1.",
        "Which modes ring at the sensor (residual RMS of a_R that each mode alone leaves after "
        "M1_a, model as assumed): "
        + ", ".join(f"{freqs[i]:.4g} Hz {alone[i]:.3g} m/s²" for i in top)
        + "; with the opposite sense of axes 2 and 3: "
        + ", ".join(f"{freqs_alt[i]:.4g} Hz {alone_alt[i]:.3g} m/s²" for i in top_alt)
        + ". The thesis' strong reductions at even k need an a_R dominated by the first "
        "mode, which is why the model file takes the first convention.",
        f"Table 4.4's heading says F_1d (damped); with beta = {beta:g} s, zeta_1 = beta "
        f"omega_1/2 = {beta * math.pi * f_model:.4f} and f_1d differs from f_1 by "
        f"{100 * (1 - math.sqrt(1 - (beta * math.pi * f_model) ** 2)):.3f} %.",
    ]


# ====================================================================== Figures 4.9-4.11
def _example(rep: Reproduction, k: int, caption_tm: int) -> None:
    rep.fitted.append(fitted_joints(("ANSYS",)))
    frame, fit = calibrated_robot(pub.TABLE_4_4_F1[1])
    step = pub.TABLE_4_3["dt"] / 5
    result = design_move(frame.posed(STOP), TRAVEL, f"[*,0,{k}t1h,{pub.T_MOVE:g}]",
                         t_res=pub.T_RES, history=True, dt=step)
    printed = [row for row in pub.TABLE_4_4.values() if row[0] == k][0]
    rep.add(f"[*,0,{k}t1h,1.5]", "RMS ANSYS (m/s²)", printed[3], result.rms_acceleration)
    rep.add(f"[*,0,{k}t1h,1.5]", "RMS experiment (m/s²)", printed[1],
            result.rms_acceleration)
    time, accel = result.response.time, result.output_acceleration()
    after = time >= result.profile.t_move
    rep.add(f"[*,0,{k}t1h,1.5]", "peak |a_R| after t_m (m/s²)", None,
            float(np.max(np.abs(accel[after]))))
    rep.notes += [
        f"The caption says t_m = {caption_tm} s; Table 4.4 and Figure 4.7 use t_m = "
        f"{pub.T_MOVE:g} s, which is drawn here.",
        f"The model with K_m scaled by {fit.value:.4f} (f1 = {fit.frequency_hz:.4g} Hz), "
        f"frozen at the stop pose; a_R sampled every {1e3 * step:g} ms (exact).",
    ]

    def draw(path) -> None:
        fig, ax = plt.subplots(figsize=(7, 3.6))
        ax.plot(time, accel, lw=0.8, label="computed a_R (frozen pose)")
        ax.axvline(result.profile.t_move, color="grey", ls=":", lw=0.8, label="t_m")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("a_R (m/s²)")
        ax.set_title(f"M1, [*,0,{k}t1h,1.5], t_1h = {result.setup.half_periods[0]:.4g} s")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    rep.figures[f"{rep.id}.png"] = draw


@register("figure-4.9", "Robot example signal a_R for [*,0,t1h,t_m]")
def _figure_4_9(rep: Reproduction) -> None:
    _example(rep, 1, 1)


@register("figure-4.10", "Robot example signal a_R for [*,0,2t1h,t_m]")
def _figure_4_10(rep: Reproduction) -> None:
    _example(rep, 2, 1)


@register("figure-4.11", "Robot residual RMS versus the deceleration time (M1)")
def _figure_4_11(rep: Reproduction) -> None:
    rep.fitted.append(fitted_joints())
    curves = {}
    for column, (index, rms_field, _) in _COLUMNS.items():
        frame, fit = calibrated_robot(pub.TABLE_4_4_F1[index])
        half = 0.5 / fit.frequency_hz
        k = np.linspace(0.5, 6.5, 241)
        result = sweep(frame.posed(STOP), TRAVEL, f"[*,0,T,{pub.T_MOVE:g}]", "t_dec", k * half,
                       pub.T_RES)
        rms = result.rms_acceleration
        curves[column] = (k, rms, [row[rms_field] for row in pub.TABLE_4_4.values()])
        minima = np.flatnonzero((rms[1:-1] < rms[:-2]) & (rms[1:-1] < rms[2:])) + 1
        rep.add(column, "first local minimum of the RMS: t_dec / T_1h", 2.0,
                float(k[minima[0]]) if minima.size else None)
        rep.notes.append(f"{column}: local minima at t_dec/T_1h = "
                         + ", ".join(f"{k[i]:.3f}" for i in minima) + ".")
        for even, odd in ((2, 3), (4, 5)):
            rep.add(column, f"RMS({even}t1h)/RMS({odd}t1h)",
                    pub.TABLE_4_4[f"M1_{'abcdef'[even - 1]}"][rms_field]
                    / pub.TABLE_4_4[f"M1_{'abcdef'[odd - 1]}"][rms_field],
                    float(np.interp(even, k, rms) / np.interp(odd, k, rms)))
    rep.notes += [
        f"Sweep of t_dec = k T_1h, k = {k[0]:g} ... {k[-1]:g} ({k.size} moves per curve, "
        "batched modal closed form) on the frozen stop pose; the ANSYS curve on the model "
        f"calibrated to {pub.TABLE_4_4_F1[1]:.2f} Hz, the experiment curve on the one "
        f"calibrated to {pub.TABLE_4_4_F1[0]:.2f} Hz, each timed with its f1.",
        "The thesis: the RMS is lowest where 1/t_dec = f1 (even k) and highest at t_dec = "
        "T_1h; the ratio cells compare the even-to-odd steps of the printed and computed "
        "curves.",
    ]

    def draw(path) -> None:
        fig, ax = plt.subplots(figsize=(7, 4))
        for (column, (k, rms, printed)), color in zip(curves.items(), ("C0", "C3"),
                                                      strict=True):
            ax.plot(k, rms, color=color, label=f"computed, {column} f1")
            ax.plot(_KS, printed, "o", color=color, mfc="none",
                    label=f"published {column}")
        ax.set_xlabel("t_dec / T_1h")
        ax.set_ylabel("RMS a_R (m/s²)")
        ax.set_title(f"M1: {_degrees(pub.START_DEG)} -> {_degrees(pub.STOP_DEG)} deg in "
                     f"{pub.T_MOVE:g} s, t_res = {pub.T_RES:g} s")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    rep.figures[f"{rep.id}.png"] = draw


# ====================================================================== sensitivity
def _degrees(angles) -> str:
    """'[60, 30, 50]' for a pose in degrees."""
    return "[" + ", ".join(f"{a:g}" for a in angles) + "]"


#: Shear coefficient of the first-order Timoshenko estimate: below every section's own
#: (5/6 for the solid rectangles, about 0.53 for a thin tube, web area / area ~0.4-0.5 for
#: the boxes), so that the estimate errs on the large side (dimensionless).
SHEAR_COEFFICIENT = 0.4


def shear_flexibility(frame: Frame3D, angles, count: int = 3,
                      shear_coefficient: float = SHEAR_COEFFICIENT) -> np.ndarray:
    """First-order estimate of what Timoshenko elements would do to the lowest frequencies.

    resvib's frame elements are Euler-Bernoulli; the thesis' BEAM188 elements also carry
    shear strain. For each Euler-Bernoulli mode phi_j (mass-normalised, strain energy
    omega_j^2 / 2) the shear forces of its elements would store U_s = sum L V^2 /
    (2 kappa G A); to first order the frequency falls by U_s / omega_j^2 (half the
    energy ratio), the more so the smaller kappa.

    Parameters
    ----------
    frame : Frame3D
    angles : sequence of float
        The pose, rad.
    count : int
        Number of modes.
    shear_coefficient : float
        kappa, dimensionless.

    Returns
    -------
    ndarray, shape (count,)
        The estimated relative change of each frequency (negative: lower), dimensionless.
    """
    posed = frame.posed(angles)
    parts, elements = posed.assemble(), posed.elements()
    modes = LinearModel(parts.M, 0 * parts.M, parts.K).modes(count)
    omega2 = (2 * math.pi * modes.natural_frequencies_hz) ** 2
    nodal = parts.transformation @ modes.mode_shapes
    return np.array([-elements.shear_energy(nodal[:, j], shear_coefficient) / omega2[j]
                     for j in range(count)])


def _variant(edit) -> Frame3D:
    table = robot_table()
    edit(table)
    return frame_from_table(table, _MODEL)


def _section_of(table: dict, name: str) -> dict:
    return next(s for s in table["sections"] if s["name"] == name)


def _scale_joints(factor: float):
    def edit(table):
        for joint in table["joints"]:
            joint["stiffness"] = joint["stiffness"] * factor
    return edit


def _shift_nodes(names, offset):
    def edit(table):
        for name in names:
            table["nodes"][name] = list(np.add(table["nodes"][name], offset))
    return edit


def _all_sections(key: str, factor: float):
    def edit(table):
        for section in table["sections"]:
            section[key] = section[key] * factor
    return edit


def _swap_section_axes(table):
    for section in table["sections"]:
        if section["shape"] in ("rectangle", "box"):
            d = section["dimensions"]
            section["dimensions"] = [d[1], d[0], *d[2:]]


def _axes_reversed(table):
    for joint in table["joints"][1:]:
        joint["axis"] = [-v for v in joint["axis"]]


def _motor_two_on_b(table):
    next(m for m in table["masses"] if m["node"] == "A4")["node"] = "B"


def _motor_inertias(table):
    for mass in table["masses"]:
        inertia = mass["mass"] * 0.05**2 / 2
        mass["inertia"] = [inertia] * 3


def _member_12_tube(table):
    section = _section_of(table, "member-12")
    section["shape"], section["dimensions"] = "tube", [0.15, 0.1325]


def _offset_lateral(table):
    distal = ("A2", "A4", "B", "C", "D1", "D2", "D3", "D4", "S", "D5")
    _shift_nodes(distal, [-0.125, 0.125, 0.0])(table)
    table["members"][1]["orientation"] = [1, 0, 0]  # A1A2 now runs along y


def _member_31_printed_dimensions(table):
    _section_of(table, "member-31")["dimensions"] = [0.045, 0.1375]


def _sensor_at(distance: float):
    return _shift_nodes(("S",), [0.06 - distance, 0.0, 0.0])


#: the sensitivity study: label -> (edit of the model table, pose offset in degrees)
_VARIANTS = {
    "as assumed (the model file)": (lambda table: None, (0, 0, 0)),
    "axes 2 and 3 in the opposite sense (+y)": (_axes_reversed, (0, 0, 0)),
    "zero pose with the forearm along BC": (lambda table: None, (0, 0, 90)),
    "offset A1A2 lateral (along axis 2)": (_offset_lateral, (0, 0, 0)),
    "Member-12 as the tube of Member-11": (_member_12_tube, (0, 0, 0)),
    "Member-12 with E / 10": (lambda t: _section_of(t, "member-12").update(
        youngs_modulus=21e9), (0, 0, 0)),
    "Member-31 from 13.75 x 4.5 cm": (_member_31_printed_dimensions, (0, 0, 0)),
    "stiff section axes out of the motion plane": (_swap_section_axes, (0, 0, 0)),
    "shear modulus / 2 (torsion)": (_all_sections("shear_modulus", 0.5), (0, 0, 0)),
    "Motor-2 on B (joint 2's moving side)": (_motor_two_on_b, (0, 0, 0)),
    "motors 5, 6 100 mm outward": (_shift_nodes(("D3", "D4"), [0.1, 0, 0]), (0, 0, 0)),
    "motors 5, 6 100 mm inward": (_shift_nodes(("D3", "D4"), [-0.1, 0, 0]), (0, 0, 0)),
    "motor rotary inertias m (5 cm)^2/2": (_motor_inertias, (0, 0, 0)),
    "K_m x 0.5": (_scale_joints(0.5), (0, 0, 0)),
    "K_m x 2": (_scale_joints(2.0), (0, 0, 0)),
    "sensor 20 mm from D5": (_sensor_at(0.02), (0, 0, 0)),
    "sensor 120 mm from D5": (_sensor_at(0.12), (0, 0, 0)),
}


@register("robot-sensitivity", "Robot: f1 and the residual at the stop pose versus each "
          "unpublished assumption")
def _sensitivity(rep: Reproduction) -> None:
    base = None
    for label, (edit, offset) in _VARIANTS.items():
        frame = _variant(edit)
        stop = STOP + np.radians(offset)
        f = frame.natural_frequencies(3, stop)
        setup_frame = frame.posed(stop)
        results = moves(setup_frame, TRAVEL, [f"[*,0,{k}t1h,{pub.T_MOVE:g}]" for k in (1, 2)],
                        t_res=pub.T_RES)
        rms = np.array([r.rms_acceleration for r in results])
        if base is None:
            base = f[0]
        rep.add(label, "f1 at the stop pose (Hz)", pub.TABLE_4_4_F1[1] if base == f[0]
                and label.startswith("as assumed") else None, f[0])
        # a difference of near-equal frequencies (zero for what f1 does not depend on):
        # its round-off is that of f1 itself, 100 % of it
        rep.add(label, "f1 change (%)", None, 100 * (f[0] / base - 1), scale=100.0)
        rep.add(label, "f2 (Hz)", None, f[1])
        rep.add(label, "f3 (Hz)", None, f[2])
        rep.add(label, "RMS a_R [*,0,t1h,1.5] (m/s²)", None, rms[0])
        rep.add(label, "reduction at 2t1h (%)", None, reduction(rms[1], rms[0]))
    shear = shear_flexibility(robot(), STOP)
    row = f"Timoshenko shear flexibility, kappa = {SHEAR_COEFFICIENT:g} (first-order estimate)"
    for j, value in enumerate(shear, start=1):
        rep.add(row, f"f{j} change (%)", None, 100 * value, scale=100.0)
    forearm = _VARIANTS["zero pose with the forearm along BC"][1]
    rep.notes += [
        "The thesis' ANSYS BEAM188 elements are Timoshenko beams, resvib's Euler-Bernoulli: "
        "the shear forces of each mode would store an energy that lowers f_j, to first "
        f"order, by {', '.join(f'{-100 * v:.3f}' for v in shear)} % (f1, f2, f3, with a "
        f"shear coefficient {SHEAR_COEFFICIENT:g} below every section's own, so an upper "
        "estimate): far below the 40 % gap of the uncalibrated f1.",
        "Each row changes one assumption of the thesis-robot model file and recomputes f1 "
        f"at the stop pose {_degrees(pub.STOP_DEG)} deg and motion M1 (frozen pose, t_1h "
        f"from the row's own f1). The published {pub.TABLE_4_4_F1[1]:.2f} Hz (ANSYS) stands "
        "beside the first row only.",
        "'zero pose with the forearm along BC' reads the angles from a zero pose with "
        f"Member-3 in line with BC: the stop pose is then theta3 = {pub.STOP_DEG[2]:g} + "
        f"{forearm[2]:g} deg in this model's convention.",
        "Sensor rows move node S along D4D5 (the thesis' d_sensor is not given); f1 does not "
        "depend on it, the RMS does.",
    ]


# ====================================================================== f1 map
_MESHES = (0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625, 0.001, 0.0005)
_MAP_AXES = {1: (-30.0, 60.0, 19), 2: (-30.0, 80.0, 23)}  # joint (0-based) -> degrees grid


@register("robot-f1-map", "Robot: f1 over the workspace (theta2, theta3) and its mesh "
          "convergence")
def _f1_map(rep: Reproduction) -> None:
    study, dofs = {}, {}
    for size in _MESHES:
        frame = frame_from_table(_table(), _MODEL, size)  # not cached: the 1 mm model is big
        model = frame.linear_model(STOP)
        study[size] = float(model.modes(1).natural_frequencies_hz[0])
        dofs[size] = model.n_dof
        nodes = frame.nodes
        elements = [(m.section, float(np.linalg.norm(np.subtract(nodes[m.end], nodes[m.start])))
                     / (len(m.nodes) - 1)) for m in frame.members]  # the last: the finest
        rep.add(f"mesh {size * 1e3:g} mm", "f1 at the stop pose (Hz)", None, study[size])
    sizes = list(study)
    changes = ", ".join(f"{fine * 1e3:g} mm {study[fine] / study[coarse] - 1:+.1e}"
                        for coarse, fine in zip(sizes[:-1], sizes[1:], strict=True))
    frame = robot()
    grids = {j: np.radians(np.linspace(*spec)) for j, spec in _MAP_AXES.items()}
    result = frequency_map(frame, STOP, grids)
    f1 = result.f1
    i, j = np.unravel_index(np.argmin(f1), f1.shape)
    k, m = np.unravel_index(np.argmax(f1), f1.shape)
    rep.add("map", "lowest f1 (Hz)", None, float(f1[i, j]))
    rep.add("map", "highest f1 (Hz)", None, float(f1[k, m]))
    start = float(frame.natural_frequencies(1, START)[0])
    stop = float(frame.natural_frequencies(1, STOP)[0])
    rep.add("start pose [0, -30, -30]", "f1 (Hz)", None, start)
    rep.add("stop pose [60, 30, 50]", "f1 (Hz)", pub.TABLE_4_4_F1[1], stop)
    rotated = float(frame.natural_frequencies(1, STOP * np.array([0, 1, 1]))[0])
    rep.add("stop pose with theta1 = 0", "f1 (Hz)", None, rotated)
    mesh = max(member["element_size"] for member in _table()["members"])  # the file's
    thesis, finest = 0.001, sizes[-1]
    stiffest = max(12 * sec.youngs_modulus * max(sec.iy, sec.iz) / h**3
                   for sec, h in elements)
    joint = min(j["stiffness"] for j in _table()["joints"])
    spread = max(abs(study[size] / study[mesh] - 1) for size in sizes if size <= mesh)
    rep.notes += [
        f"Mesh study at the stop pose: f1 changes from the next coarser mesh: {changes}. "
        f"f1 = {study[mesh]:.10g} Hz on the model file's (and the map's) {1e3 * mesh:g} mm, "
        f"{study[thesis]:.10g} Hz on the thesis' {1e3 * thesis:g} mm mesh ({dofs[thesis]} "
        f"DOF) and {study[finest]:.10g} Hz on {1e3 * finest:g} mm ({dofs[finest]} DOF): "
        f"from {1e3 * mesh:g} mm down they agree to {spread:.1e} (converged; the joint "
        "springs and motor masses set f1). The coordinates keep the finest meshes right: a "
        "joint's rigid rotation is its phi alone and member interiors are condensed onto "
        f"their ends, so no element's stiffness (12 E I / h^3 up to {stiffest:.1e} N/m on "
        f"{1e3 * finest:g} mm) is formed against a joint's {joint:g} N m/rad.",
        f"Map: theta2 from {_MAP_AXES[1][0]:g} to {_MAP_AXES[1][1]:g} deg ({_MAP_AXES[1][2]} "
        f"values), theta3 from {_MAP_AXES[2][0]:g} to {_MAP_AXES[2][1]:g} deg "
        f"({_MAP_AXES[2][2]}), theta1 = {pub.STOP_DEG[0]:g} deg (f1 does not depend on "
        "theta1 without gravity: the stop pose with theta1 = 0 gives "
        f"{rotated:.6g} Hz); lowest f1 {f1[i, j]:.4g} Hz at theta2 = "
        f"{np.degrees(grids[1][i]):.3g}, theta3 = {np.degrees(grids[2][j]):.3g} deg, highest "
        f"{f1[k, m]:.4g} Hz at {np.degrees(grids[1][k]):.3g}, {np.degrees(grids[2][m]):.3g}.",
        f"The move M1 goes from f1 = {start:.4g} Hz at the start pose to {stop:.4g} Hz at the "
        "stop pose (the thesis: 'from rigid to flexible position').",
    ]

    def draw(path) -> None:
        ax = result.plot()
        ax.plot(pub.STOP_DEG[1], pub.STOP_DEG[2], "w*", ms=10, label="stop pose")
        ax.plot(pub.START_DEG[1], pub.START_DEG[2], "wo", ms=6, label="start pose")
        ax.legend(fontsize=8)
        fig = ax.figure
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    def table(path) -> None:
        from ..files import csv_text

        path.write_text(csv_text(*result.rows()), encoding="utf-8")

    rep.figures[f"{rep.id}.png"] = draw
    rep.figures[f"{rep.id}-grid.csv"] = table


# ====================================================================== pose-updated
#: the mesh of the pose-updated runs, m: f1 converged to 1e-8 already (robot-f1-map), and
#: a time-stepped run costs per step what the 25 mm mesh costs
_POSE_MESH = 0.1


@register("robot-pose-updated", "Robot motion M1: frozen pose against pose-updated, "
          "time-stepped at the thesis' 2.5 ms")
def _pose_updated(rep: Reproduction) -> None:
    from ..design.pose_updated import pose_updated_move
    from ..systems.frame3d_path import TERMS

    rep.fitted.append(fitted_joints(("ANSYS",)))
    dt = pub.TABLE_4_3["dt"]
    base, fit = calibrated_robot(pub.TABLE_4_4_F1[1])
    frame = frame_from_table(_table(), _MODEL, _POSE_MESH).with_joint_stiffness(fit.value)
    gaps = []
    for motion, row in pub.TABLE_4_4.items():
        k = row[0]
        result = pose_updated_move(frame, START, STOP, f"[*,0,{k}t1h,{pub.T_MOVE:g}]",
                                   t_res=pub.T_RES, dt=dt, solution="full")
        label = f"{motion} [*,0,{k}t1h,1.5]"
        rep.add(label, "frozen pose, closed form (m/s²)", row[3], result.frozen_exact[1])
        rep.add(label, f"frozen pose, Newmark {dt * 1e3:g} ms (m/s²)", row[3],
                result.frozen.rms_acceleration)
        rep.add(label, f"pose-updated, Newmark {dt * 1e3:g} ms (m/s²)", row[3],
                result.rms_acceleration)
        rep.add(label, "pose-updated - frozen, same grid (%)", None,
                100 * result.relative_difference)
        gaps.append(100 * result.relative_difference)
    rep.notes += [
        f"Both time-stepped on the same {dt * 1e3:g} ms grid (Table 4.3's step), split at the "
        "profile breaks (second order); the published column beside each is Table 4.4's "
        f"ANSYS RMS. Model: K_m scaled by {fit.value:.5f} to f1 = {fit.frequency_hz:.4g} Hz "
        f"(as Table 4.4's ANSYS column), on {_POSE_MESH * 1e3:g} mm elements.",
        "Pose-updated: the elastic frame carried along the commanded joint path (floating "
        "frame of reference, linear in the elastic coordinates), M, C, K and the rigid-motion "
        "loads re-evaluated at every step, the joint constraint T(theta) with T' and T''; "
        f"terms kept: {', '.join(TERMS)} (centrifugal stiffening and gravity not modelled).",
        "The pose-updated residual differs from the frozen one by "
        + ", ".join(f"{g:+.1f}" for g in gaps) + " % (k = 1 ... 6): little where the "
        "residual is large (odd k), much where the first mode cancels (even k), since a "
        "small change of the response then is a large part of what is left.",
    ]
