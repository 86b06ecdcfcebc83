"""Beyond the thesis: the motion-design study (computed only, no published numbers).

For every thesis system driven by a motion (the chain, the steel link, both composite
links, the robot at its stop pose) :func:`resvib.design.design` designs a move per
method under the limits of a fast drive, judges each in closed form, re-simulates each
(sampled exact solution and Newmark), and compares the optimal design with the thesis'
rule: it must be as short and quieter within +-10 % frequency error. Ruckig's moves
(time-optimal, alone and followed by ZV/ZVD) are judged the same way when the optional
``ruckig`` package is installed. The rule's own residual against zeta and f t_m
(:func:`resvib.design.rule_residual_ratio`) and a (t_acc, t_dec) residual map with the
zero curves of mode 1 complete it.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..design import (
    Limits,
    ModalResidual,
    design,
    motion_setup,
    residual_map,
    ruckig_profile,
    rule_residual_ratio,
    shaper,
    zero_residual_move,
)
from ..files import write_csv
from ..io import load_system
from ..plot import plt, save
from .reproduce import Reproduction, register

__all__ = ["STUDY_CASES", "study"]

#: name -> (built-in model, stop pose in degrees or None, travel (m, or degrees per joint),
#: limits (SI of the travel)): drives whose time-optimal ramps are shorter than the first
#: period, where residual vibration matters.
STUDY_CASES = {
    "chain": ("thesis-chain", None, 0.05, Limits(0.05, 0.1)),
    "steel link": ("thesis-steel-link", None, 90.0, Limits(3.0, 30.0)),
    "composite [0/90]": ("composite-0-90", None, 90.0, Limits(3.0, 30.0)),
    "composite [45/-45]": ("composite-45-45", None, 90.0, Limits(3.0, 30.0)),
    "robot": ("thesis-robot", (60.0, 30.0, 50.0), (60.0, 60.0, 80.0), Limits(6.0, 20.0)),
}

_RUCKIG_CASES = ("chain", "steel link", "composite [0/90]")  # the comparison


@functools.cache
def _system(name: str):
    """(system, travel) of a study case, loaded (and calibrated) once per process."""
    model, pose, travel, _ = STUDY_CASES[name]
    system = load_system(model)
    if pose is not None:
        return system.posed(np.radians(pose)), np.radians(travel)
    rotational = motion_setup(system).rotational
    return system, math.radians(travel) if rotational else travel


@functools.cache
def study(name: str):
    """The design table of one study case, every row verified by simulation (cached).

    Parameters
    ----------
    name : str
        A key of :data:`STUDY_CASES`.

    Returns
    -------
    DesignResult
    """
    system, travel = _system(name)
    return design(system, travel, STUDY_CASES[name][3], check=True,
                  model_name=STUDY_CASES[name][0])


def _ruckig_rows(name: str) -> list[tuple[str, object]]:
    """Ruckig's time-optimal move, and it followed by ZV and ZVD for mode 1."""
    system, travel = _system(name)
    limits = STUDY_CASES[name][3]
    engine = ModalResidual(motion_setup(system), travel)
    base = ruckig_profile(travel, limits)
    f1, z1 = engine.frequency_hz(1), engine.damping_ratio(1)
    return [("ruckig", base)] + [(f"ruckig+{kind}", shaper(kind, f1, z1).shape(base))
                                 for kind in ("zv", "zvd")]


@register("design-study", "Beyond the thesis: moves designed against residual vibration")
def _design_study(rep: Reproduction) -> None:
    verdicts, worst_check = [], 0.0
    tables = {}
    for name in STUDY_CASES:
        result = study(name)
        tables[name] = result
        unit = "m"  # every judged output here is a displacement (x4, the sensor's)
        for row in result.rows:
            label = f"{name}: {row.method}"
            rep.add(label, "t_m (s)", None, row.profile.t_move)
            rep.add(label, f"residual RMS ({unit})", None, row.rms_displacement)
            rep.add(label, f"worst RMS within +-10 % ({unit})", None, row.rms_worst)
            # the differences are of near-equal RMS values, relative to the closed form:
            # their operands are cells of their own, their round-off relative to 1
            for method, solver in (("exact", "exact simulation"), ("newmark", "Newmark")):
                rep.add(label, f"{solver} RMS ({unit})", None,
                        row.verification[f"{method}_rms"])
                rep.add(label, f"{solver} vs closed form", None,
                        row.verification[f"{method}_difference"], scale=1.0)
            worst_check = max(worst_check, abs(row.verification["exact_difference"]),
                              abs(row.verification["newmark_difference"]))
        rule, optimal = result.row("rule"), result.row("optimal")
        shorter = optimal.profile.t_move <= rule.profile.t_move * (1 + 1e-9)
        quieter = optimal.rms_worst < rule.rms_worst
        verdicts.append(f"{name}: optimal t_m {optimal.profile.t_move:.4f} s vs the rule's "
                        f"{rule.profile.t_move:.4f} s, worst residual within +-10 % "
                        f"{optimal.rms_worst:.3e} vs {rule.rms_worst:.3e} {unit} "
                        f"({100 * (1 - optimal.rms_worst / rule.rms_worst):.0f} % less): "
                        + ("as short and quieter" if shorter and quieter else
                           "NOT as short and quieter"))
        rep.figures[f"design-study-{_slug(name)}.png"] = _draw(result, name)
        rep.figures[f"design-study-{_slug(name)}.csv"] = _table_csv(result)
    ruckig_note = _ruckig(rep, tables)
    ratios = rule_residual_ratio([0.0, 0.05, 0.05], [2.25, 2.0, 2.25])
    limits = "; ".join(f"{name} {case[3].v_max:g} and {case[3].a_max:g} "
                       f"{'rad' if tables[name].inputs['rotational'] else 'm'}/s, /s^2"
                       for name, case in STUDY_CASES.items())
    rep.notes += [
        "Computed only: the thesis prints no such study. The judged outputs are "
        "displacements (m): x4 of the chain, the sensor's transverse deflection on the links "
        "and on the robot. Limits (v_max, a_max): " + limits + "; the travels are the "
        "thesis' (0.05 m, 90 deg, the robot from (0, -30, -30) to (60, 30, 50) deg, its "
        "model posed at the stop pose, limits on each joint).",
        "Methods: rigid = time-optimal under the limits alone; rule = the shortest move "
        "with t_dec = 2k t_1h, k the smallest whole number not shorter than the rigid "
        "deceleration (rule-next: 2(k+1) t_1h); zero = the shortest move with mode 1 exactly "
        "at rest; zv/zvd/ei = the rigid move shaped for mode 1; optimal = the move of the "
        "smallest worst residual within +-10 % of every frequency, no longer than the rule "
        "(CasADi/IPOPT, trapezoids and S-curves, multi-start).",
        "Done-when check, optimal against the rule: " + "; ".join(verdicts) + ".",
        f"Every row re-simulated: the sampled exact solution and Newmark at dt = 1/(250 f1) "
        f"agree with the closed form within {100 * worst_check:.3f} % of the larger of the row's "
        "residual and the rigid move's (the two difference "
        "columns, fractions).",
        f"The rule's own residual (t_con = 0, t_dec = one damped period): undamped at "
        f"f t_m = 2.25 it leaves {100 * ratios[0]:.1f} % of the t_dec = t_1h residual (the "
        f"acceleration phase's); at zeta = 0.05, {100 * ratios[1]:.1f} % at f t_m = 2 and "
        f"{100 * ratios[2]:.1f} % at 2.25 (figure design-study-rule.png).",
        ruckig_note,
    ]
    rep.figures["design-study-rule.png"] = _draw_rule
    rep.figures["design-study-map.png"] = _draw_map


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name).strip("-").replace("--", "-")


def _draw(result, name: str):
    def draw(path) -> None:
        axes = result.plot()
        axes[0].set_title(f"{name}: the designed moves and their residual against "
                          "frequency error", fontsize=9)
        save(axes[0].figure, path)

    return draw


def _table_csv(result):
    def write(path) -> None:
        header, rows = result.table()
        errors = result.curves["errors"]
        header = header + [f"rms_at_{100 * e:+.1f}%" for e in errors[::5]]
        rows = [row + [float(v) for v in result.curves[row[0]][::5]] for row in rows]
        write_csv(path, header, rows)

    return write


def _ruckig(rep: Reproduction, tables: dict) -> str:
    try:
        import ruckig  # noqa: F401
    except ImportError:
        return ("Ruckig comparison skipped: the optional ruckig package is not installed "
                "(pip install -e '.[bench]'); `make bench` shows it too.")
    lines, faster = [], []
    for name in _RUCKIG_CASES:
        system, travel = _system(name)
        engine = ModalResidual(motion_setup(system), travel)
        errors = tables[name].curves["errors"]
        rigid = tables[name].row("rigid").profile.t_move
        worst = {}
        for method, profile in _ruckig_rows(name):
            _, signal = engine.signal(profile)
            values = engine.curve(signal, errors)["rms_displacement"]
            worst[method] = (float(profile.t_move), float(values.max()))
            label = f"{name}: {method}"
            rep.add(label, "t_m (s)", None, profile.t_move)
            rep.add(label, "residual RMS", None, float(values[errors.size // 2]))
            rep.add(label, "worst RMS within +-10 %", None, float(values.max()))
            if method == "ruckig":
                lines.append(f"{name}: Ruckig's time-optimal t_m {profile.t_move:.4f} s, the "
                             f"rigid row's {rigid:.4f} s")
        for method in ("ruckig+zv", "ruckig+zvd"):  # as quiet, as soon as possible
            row = design(system, travel, STUDY_CASES[name][3], methods=["optimal"],
                         max_residual=worst[method][1]).rows[0]
            label = f"{name}: resvib <= {method}"
            rep.add(label, "t_m (s)", None, row.profile.t_move)
            rep.add(label, "residual RMS", None, row.rms_displacement)
            rep.add(label, "worst RMS within +-10 %", None, row.rms_worst)
            faster.append(f"{name} {method} {worst[method][0]:.4f} s -> "
                          f"{row.profile.t_move:.4f} s")
    return ("Ruckig (time-optimal without a model of the structure, then ZV/ZVD): "
            + "; ".join(lines) + "; its moves are the rigid row's, so its residual is too, "
            "and Ruckig+ZV/ZVD are the zv/zvd rows. The shortest resvib design as quiet "
            "within +-10 % as Ruckig+ZV or Ruckig+ZVD (rows 'resvib <= ...'): "
            + "; ".join(faster) + ".")


def _draw_rule(path) -> None:
    ft = np.linspace(1.05, 6.0, 400)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for zeta in (0.0, 0.01, 0.05, 0.1):
        period = 1 / math.sqrt(1 - zeta**2)
        valid = ft > period * 1.0001
        ax.semilogy(ft[valid], 100 * rule_residual_ratio(zeta, ft[valid]), label=f"zeta = {zeta:g}")
    ax.set_xlabel("f t_m (motion time in periods of the mode)")
    ax.set_ylabel("rule's residual / residual at t_dec = t_1h (%)")
    ax.set_title("what t_dec = 2 t_1h (t_con = 0) leaves: the acceleration phase's residual",
                 fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)


def _draw_map(path) -> None:
    system, travel = _system("chain")
    engine = ModalResidual(motion_setup(system), travel)
    t_move = 2.25
    axis = np.linspace(0.05, 2.2, 120)
    grid = residual_map(engine, t_move, axis, axis)
    zero = zero_residual_move(engine.frequency_hz(1), engine.damping_ratio(1), travel, t_move)
    half = float(motion_setup(system).half_periods[0])
    ax = grid.plot(marks={"exact zero (mode 1)": (zero.t_acc, zero.t_dec),
                          "rule t_dec = 2 t_1h": (t_move - 2 * half, 2 * half)})
    save(ax.figure, path)
