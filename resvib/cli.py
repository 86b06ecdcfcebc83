"""The ``resvib`` console script.

Every command takes ``--help``. Bad input prints one line ``resvib: error: ...``
on stderr and exits with status 2, without a traceback and without writing
partial output.

This module is long because every command's options and help sit beside the few lines
that call the library and print.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from .errors import ResvibError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and a ResvibError."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise ResvibError(f"{self.prog}: {message}")


def _print_json(data) -> None:
    print(json.dumps(data, indent=2, allow_nan=False, default=_json_default))


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot serialise {type(value).__name__}")


def _finite_list(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in values]


# ------------------------------------------------------------------ commands
def _cmd_modes(args) -> int:
    from .io import load_system

    system = load_system(args.model)
    modes = system.linear_model().modes()
    if args.json:
        data = {key: _finite_list(values) for key, values in modes.to_dict().items()}
        _print_json(data)
        return 0
    print(f"Modes of {system.name} ({system.linear_model().n_dof} DOF)")
    print(modes)
    return 0


def _polynomial_text(coefficients: Sequence[float]) -> str:
    degree = len(coefficients) - 1
    terms = []
    for i, c in enumerate(coefficients):
        power = degree - i
        if c == 0:
            continue
        mono = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        terms.append(f"{c:.6g}{' ' + mono if mono else ''}")
    return " + ".join(terms).replace("+ -", "- ") or "0"


def _cmd_tf(args) -> int:
    from .io import load_system

    system = load_system(args.model)
    if not hasattr(system, "closed_loop"):
        raise ResvibError(
            f"MODEL = {args.model!r}: tf needs a [chain] model (its transfer functions are "
            "derived symbolically); use LinearModel.to_transfer_function for others"
        )
    if args.pid is None:
        num, den = system.receptance(args.output)
        label = f"H_{args.output or system.n}1(s) = X_{args.output or system.n}(s)/F_1(s)"
    else:
        num, den = system.closed_loop(
            _gains(args.pid).gains, feedback=args.feedback, output=args.output,
            feedback_damping=not args.thesis_variant,
        )
        label = f"X_{args.output or system.n}(s)/X_r(s)"
    if args.json:
        _print_json({"num": [float(v) for v in num], "den": [float(v) for v in den]})
        return 0
    print(label)
    print(f"  num: {_polynomial_text(num)}")
    print(f"  den: {_polynomial_text(den)}")
    return 0


def _gains(text: str):
    from .control import as_pid

    try:
        return as_pid(text)
    except ResvibError:
        raise ResvibError(f"--pid = {text!r}: must be three numbers KP,KI,KD") from None


def _travel(system, args) -> float:
    """The move's travel in SI: --distance (m) for chains, --angle (degrees) for links."""
    import math

    from .design import motion_setup

    if motion_setup(system).rotational:
        if args.angle is None:
            raise ResvibError(f"MODEL = {args.model!r} is a rotating link: give --angle DEG")
        return math.radians(args.angle)
    if args.distance is None:
        raise ResvibError("--distance: required for this model (travel d0, m)")
    if args.timing_frequency is not None:
        raise ResvibError("--timing-frequency: only for rotating links")
    return args.distance


def _cmd_move(args) -> int:
    from .design import move
    from .io import load_system

    system = load_system(args.model)
    travel = _travel(system, args)
    options = {"gamma": args.gamma} if args.method == "newmark" and args.gamma else {}
    if not args.residual > 0:
        raise ResvibError(f"--residual = {args.residual}: must be positive")
    result = move(system, travel, args.profile, t_res=args.residual, method=args.method,
                  dt=args.dt if args.dt is not None else 1e-3, output=args.output,
                  timing_frequency=args.timing_frequency, history=bool(args.plot),
                  **options)
    if args.plot:
        from .plot import save

        axes = result.plot()
        save(axes[0].figure, args.plot)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(result)
    return 0


def _cmd_sweep(args) -> int:
    from .design import sweep
    from .io import load_system, write_csv
    from .notation import parse_range

    system = load_system(args.model)
    travel = _travel(system, args)
    parameter, values = parse_range(args.vary)
    result = sweep(system, travel, args.profile, parameter, values, args.residual,
                   args.output, timing_frequency=args.timing_frequency)
    if args.csv:
        write_csv(args.csv, *result.rows())
    if args.plot:
        from .plot import plot_spectrum

        plot_spectrum(args.plot, [result], [args.profile],
                      float(result.setup.half_periods[0]), f"residual RMS versus {parameter}")
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(result)
    return 0


def _cmd_control(args) -> int:
    import math

    from .control.after_move import PControl, closed_loop, controlled_moves
    from .io import load_system
    from .systems.link import Link

    system = load_system(args.model)
    if not isinstance(system, Link):
        raise ResvibError(f"MODEL = {args.model!r}: control needs a [link] model")
    control = PControl(args.p, actuator=args.actuator, sensing=args.sensing,
                       feedback=args.sign, bandwidth_hz=args.bandwidth,
                       acceleration_gain=args.k)
    verdict = closed_loop(system, control).stability
    result = controlled_moves(system, math.radians(args.angle), [args.profile], [control],
                              args.timing_frequency, args.residual)[0][0]
    data = result.to_dict() | {"stability": verdict.to_dict()}
    if args.json:
        _print_json(data)
        return 0
    print(result)
    print(f"  stability            {verdict}")
    return 0


def _cmd_laminate(args) -> int:
    from .io import laminate_from_document, parse_document, resolve_model

    label, text = resolve_model(args.file)
    data = laminate_from_document(parse_document(text, label), label).to_dict()
    if args.json:
        _print_json(data)
        return 0
    for key, value in data.items():
        print(f"  {key:<28} {value}")
    return 0


def _cmd_calibrate(args) -> int:
    from .calibrate import calibrate_parameter
    from .io import load_system

    system = load_system(args.model)
    _, result = calibrate_parameter(system, args.parameter, args.frequency, args.mode)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(result)
    return 0


def _beam(args):
    from .io import load_system
    from .systems.beam import Beam

    system = load_system(args.model)
    if not isinstance(system, Beam):
        raise ResvibError(f"MODEL = {args.model!r}: {args.command} needs a [beam] model")
    return system


def _beam_options(args) -> dict:
    options = {"method": args.method, "modes": args.modes, "dt": args.dt, "gamma": args.gamma,
               "t_end": args.t_end, "load": args.load}
    if args.damping_ratio is not None:
        options["damping_ratio"] = args.damping_ratio
    return options


def _cmd_impulse(args) -> int:
    from .control.placement import impulse_response

    beam, law = _beam(args), _gains(args.pid)
    options = _beam_options(args)
    on = impulse_response(beam, law, args.at, **options)
    if args.plot:
        from .plot import axes, save

        off = impulse_response(beam, (0.0, 0.0, 0.0), args.at, **options)
        ax = off.plot(axes(), label="control off")
        on.plot(ax, label=f"control on, PID {args.pid}")
        ax.set_title(f"tip impulse, control force at {args.at * 1e3:g} mm")
        ax.legend(fontsize=8, loc="upper right")
        save(ax.figure, args.plot)
    if args.json:
        _print_json(on.summary())
        return 0
    print(on)
    return 0


def _cmd_place(args) -> int:
    from .control.placement import CSV_COLUMNS, placement_sweep
    from .io import write_csv
    from .notation import parse_grid

    beam, law = _beam(args), _gains(args.pid)
    positions = parse_grid(args.range, "range", "start:stop:count, e.g. 0.001:0.504:504",
                           increasing=True)
    result = placement_sweep(beam, law, positions, **_beam_options(args))
    if args.csv:
        write_csv(args.csv, CSV_COLUMNS, [[row[k] for k in CSV_COLUMNS]
                                          for row in result.rows()])
    if args.plot:
        from .plot import save

        axes = result.plot(title=f"control-force position, PID {args.pid}")
        save(axes[0].figure, args.plot)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(result)
    return 0


def _cmd_step(args) -> int:
    from .control import step_response
    from .io import load_system

    system = load_system(args.model)
    result = step_response(
        system, _gains(args.pid), method=args.method, t_end=args.t_end, dt=args.dt,
        sensor=args.feedback, input_derivatives=not args.thesis_variant,
        conventions="thesis" if args.thesis_conventions else "python-control",
    )
    if args.plot:
        from .plot import axes, save

        ax = result.plot(axes(), label="Newmark + PID" if args.method == "newmark"
                         else "analytic (python-control)")
        ax.set_title(f"step, PID {args.pid}")
        ax.legend(fontsize=8)
        save(ax.figure, args.plot)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(result)
    return 0


def _cmd_tune(args) -> int:
    from .control.tuning import tune_pid
    from .io import load_system

    system = load_system(args.model)
    result = tune_pid(system, criterion=args.criterion, max_overshoot=args.max_overshoot,
                      feedback=args.feedback)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(result)
    return 0


def _cmd_reproduce(args) -> int:
    from .thesis import reproduce

    if args.id == "list":
        for identifier, title in reproduce.ids():
            print(f"{identifier:<18} {title}")
        return 0
    targets = [i for i, _ in reproduce.ids()] if args.id == "all" else [args.id]
    results = [reproduce.run(identifier) for identifier in targets]
    if args.out:
        reproduce.write_report(results, args.out)
    if args.json:
        data = [r.to_dict() for r in results]
        _print_json(data if args.id == "all" else data[0])
        return 0
    for rep in results:
        print(rep)
        print()
    print(reproduce.summary(results))
    if args.out:
        print(f"report written to {args.out}/")
    return 0


# ------------------------------------------------------------------ motion design
def _numbers(text: str, option: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ResvibError(f"{option} = {text!r}: must be numbers separated by commas") from None
    if not values or not all(np.isfinite(values)):
        raise ResvibError(f"{option} = {text!r}: must be finite numbers")
    return values


def _design_system(args):
    """The system to move and the travel (SI) from --distance, --angle or --from/--to."""
    import math

    from .design import motion_setup
    from .io import load_system

    system = load_system(args.model)
    given = [name for name in ("distance", "angle") if getattr(args, name) is not None]
    if (args.start is None) != (args.stop is None):
        raise ResvibError("--from and --to: give both (start and stop positions)")
    if args.start is not None:
        given.append("from/to")
    if len(given) != 1:
        raise ResvibError("give one of --distance D (m), --angle A (degrees) or --from and "
                          f"--to (got {', '.join(given) or 'none'})")
    posed = getattr(system, "posed", None)
    if posed is not None:
        if args.start is None:
            raise ResvibError(f"MODEL = {args.model!r} moves several joints: give --from and "
                              "--to, one angle per joint in degrees")
        start, stop = _numbers(args.start, "--from"), _numbers(args.stop, "--to")
        if len(start) != len(stop):
            raise ResvibError(f"--from has {len(start)} angles, --to {len(stop)}: give one per "
                              "joint")
        system = posed([math.radians(v) for v in stop])
        return system, [math.radians(b - a) for a, b in zip(start, stop, strict=True)]
    rotational = motion_setup(system).rotational
    if args.start is not None:
        start, stop = _numbers(args.start, "--from"), _numbers(args.stop, "--to")
        if len(start) != 1 or len(stop) != 1:
            raise ResvibError("--from and --to: one position each for this model")
        travel = stop[0] - start[0]
        return system, math.radians(travel) if rotational else travel
    if rotational:
        if args.angle is None:
            raise ResvibError(f"MODEL = {args.model!r} is a rotating link: give --angle DEG")
        return system, math.radians(args.angle)
    if args.distance is None:
        raise ResvibError(f"MODEL = {args.model!r}: give --distance D (travel, m)")
    return system, args.distance


def _modes_option(text: str | None):
    if text is None:
        return None
    values = _numbers(text, "--target-modes")
    if not all(v == int(v) for v in values):
        raise ResvibError(f"--target-modes = {text!r}: must be whole mode numbers, e.g. 1,2")
    return [int(v) for v in values]


def _cmd_design(args) -> int:
    from .motion_design import design
    from .optimal import Limits

    system, travel = _design_system(args)
    limits = Limits(args.vmax, args.amax, args.jerk)
    methods = "all" if args.method == "all" else args.method.split(",")
    result = design(system, travel, limits, methods=methods,
                    target_modes=_modes_option(args.target_modes), robust=args.robust,
                    tolerance=args.tolerance, max_residual=args.max_residual,
                    max_time=args.max_time, t_res=args.residual, check=args.verify,
                    model_name=args.model)
    if args.csv:
        from .io import write_csv

        write_csv(args.csv, *result.table())
    if args.plot:
        from .plot import save

        axes = result.plot()
        save(axes[0].figure, args.plot)
    if args.json:
        data = result.to_dict()
        if args.start is not None:
            data |= {"from": _numbers(args.start, "--from"), "to": _numbers(args.stop, "--to")}
        _print_json(data)
        return 0
    print(result)
    return 0


def _cmd_shaper(args) -> int:
    from .shaping import shaper

    result = shaper(args.name, args.frequency, args.damping, args.tolerance)
    data = result.to_dict() | {"duration": result.duration,
                               "insensitivity": result.insensitivity(args.tolerance),
                               "insensitivity_tolerance": args.tolerance}
    if args.json:
        _print_json(data)
        return 0
    print(result)
    print(f"insensitivity width at V = {args.tolerance:g}: {data['insensitivity']:.6g} of "
          "the design frequency")
    return 0


def _cmd_robustness(args) -> int:
    from .notation import parse_grid
    from .robustness import robustness

    system, travel = _design_system(args)
    errors = parse_grid(args.errors, "--errors", "START:STOP:N, e.g. -0.3:0.3:61", minimum=2,
                        increasing=True)
    profile = args.profile
    if args.shaper is not None:
        from .design import motion_setup
        from .robustness import ModalResidual
        from .shaping import shaper

        engine = ModalResidual(motion_setup(system), travel)
        base, _ = engine.signal(profile)
        mode = 1 if args.mode is None else args.mode
        profile = shaper(args.shaper, engine.frequency_hz(mode), engine.damping_ratio(mode),
                         args.tolerance).shape(base)
    curve = robustness(system, travel, profile, errors, mode=args.mode, t_res=args.residual,
                       tolerance=args.tolerance,
                       label=args.profile + (f" * {args.shaper}" if args.shaper else ""))
    if args.csv:
        from .io import write_csv

        write_csv(args.csv, ["error", "rms_displacement", "rms_acceleration"],
                  [[float(e), float(d), float(a)] for e, d, a in zip(
                      curve.errors, curve.rms_displacement, curve.rms_acceleration,
                      strict=True)])
    if args.plot:
        from .plot import save

        ax = curve.plot()
        ax.legend(fontsize=8)
        save(ax.figure, args.plot)
    if args.json:
        import math

        from .design import motion_setup

        values = list(np.atleast_1d(travel).astype(float))
        one = values if len(values) > 1 else values[0]
        moved = ({"angle": one, "angle_deg": [math.degrees(v) for v in values]
                  if len(values) > 1 else math.degrees(values[0])}
                 if motion_setup(system).rotational else {"distance": one})
        data = curve.to_dict() | {"model": args.model, "profile": args.profile,
                                  "shaper": args.shaper, "t_res": args.residual,
                                  "errors_spec": args.errors} | moved
        _print_json(data)
        return 0
    print(curve)
    return 0


def _allow_negative_values(parser: argparse.ArgumentParser) -> None:
    """Let option values such as ``-0.3:0.3:61`` or ``-30,20,40`` start with a minus."""
    import re

    parser._negative_number_matcher = re.compile(r"^-\.?\d")


def _add_design_commands(sub) -> None:
    """The ``design``, ``shaper`` and ``robustness`` commands (motion design)."""
    from .motion_design import DESIGN_METHODS
    from .shaping import SHAPERS

    def travel_options(command) -> None:
        command.add_argument("model", metavar="MODEL", help="model TOML file or built-in name "
                             "(thesis-chain, thesis-steel-link, composite-0-90, "
                             "composite-45-45, thesis-robot)")
        command.add_argument("--distance", type=float, help="travel, m (chains)")
        command.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
        command.add_argument("--from", dest="start", metavar="A[,B,...]",
                             help="start position(s): degrees per joint for a robot (whose "
                             "model is posed at --to), m or degrees otherwise")
        command.add_argument("--to", dest="stop", metavar="A[,B,...]", help="stop position(s)")
        command.add_argument("--residual", type=float, default=4.0,
                             help="residual window t_res, s (4)")
        command.add_argument("--tolerance", type=float, default=0.05,
                             help="residual vibration V of the insensitivity band, a fraction "
                             "of a step's (0.05)")

    des = sub.add_parser("design", help="a move per method: limits, residual, robustness",
                         description="Design a move under the drive's limits by every method "
                         "(rigid, thesis rule, zero-residual, shapers, optimal) and judge "
                         "each in closed form: residual RMS, worst within the frequency "
                         "band, insensitivity, added time.")
    travel_options(des)
    des.add_argument("--vmax", type=float, required=True, help="speed limit, m/s or rad/s")
    des.add_argument("--amax", type=float, required=True,
                     help="acceleration limit, m/s^2 or rad/s^2")
    des.add_argument("--jerk", type=float, default=None,
                     help="jerk limit, m/s^3 or rad/s^3 (S-curves; default none: trapezoids)")
    des.add_argument("--target-modes", default=None, metavar="1,2",
                     help="modes the shapers and the zero design cancel (default 1) and "
                     "whose residual the optimal design bounds (default all)")
    des.add_argument("--robust", type=float, default=None, metavar="DELTA",
                     help="frequency error the optimal design must tolerate, a fraction "
                     "(default 0.1)")
    des.add_argument("--method", default="all",
                     help=f"{' | '.join(DESIGN_METHODS)} | all, or a comma list (all)")
    des.add_argument("--max-residual", type=float, default=None, metavar="EPS",
                     help="optimal: the shortest move with residual RMS <= EPS (output "
                     "units) within +-DELTA; default: the quietest move as short as the rule")
    des.add_argument("--max-time", type=float, default=None, metavar="T",
                     help="optimal without --max-residual: longest t_m, s (the rule's)")
    des.add_argument("--verify", action="store_true",
                     help="re-simulate every move (sampled exact and Newmark)")
    des.add_argument("--json", action="store_true", help="print JSON (SI units)")
    des.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    des.add_argument("--plot", metavar="FILE",
                     help="write the velocities and robustness curves as PNG")
    des.set_defaults(run=_cmd_design)
    _allow_negative_values(des)

    shp = sub.add_parser("shaper", help="input-shaper impulses for a mode",
                         description="Impulse times (s) and amplitudes of an input shaper "
                         "for a mode of frequency F and damping ratio Z.")
    shp.add_argument("name", metavar="NAME", choices=list(SHAPERS),
                     help=" | ".join(SHAPERS))
    shp.add_argument("--frequency", type=float, required=True,
                     help="the mode's undamped natural frequency, Hz")
    shp.add_argument("--damping", type=float, default=0.0, help="damping ratio (0)")
    shp.add_argument("--tolerance", type=float, default=0.05,
                     help="vibration tolerance V of the EI shapers and of the insensitivity "
                     "width, a fraction (0.05)")
    shp.add_argument("--json", action="store_true", help='print {"times", "amplitudes", ...}')
    shp.set_defaults(run=_cmd_shaper)
    _allow_negative_values(shp)

    rob = sub.add_parser("robustness", help="residual RMS against frequency error",
                         description="Residual RMS of a move against the error of the "
                         "model's frequencies (every mode, or --mode J alone), in closed "
                         "form.")
    travel_options(rob)
    rob.add_argument("--profile", required=True,
                     help='thesis notation [t_acc,t_con,t_dec,t_m], e.g. "[*,0,2t1h,2]"')
    rob.add_argument("--errors", default="-0.3:0.3:61", metavar="START:STOP:N",
                     help="frequency errors, fractions (-0.3:0.3:61)")
    rob.add_argument("--mode", type=int, default=None,
                     help="only this mode's frequency is in error (default all modes)")
    rob.add_argument("--shaper", choices=list(SHAPERS), default=None,
                     help="shape the profile for mode 1 (or --mode)")
    rob.add_argument("--json", action="store_true", help="print JSON")
    rob.add_argument("--csv", metavar="FILE", help="write the curve as CSV")
    rob.add_argument("--plot", metavar="FILE", help="write the curve as PNG")
    rob.set_defaults(run=_cmd_robustness)
    _allow_negative_values(rob)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``resvib`` command."""
    parser = _Parser(prog="resvib", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    modes = sub.add_parser("modes", help="modal table: frequencies, damping, half periods",
                           description="Undamped and damped modal analysis of a model.")
    modes.add_argument("model", metavar="MODEL", help="model TOML file or built-in name "
                       "(thesis-chain)")
    modes.add_argument("--json", action="store_true", help="print JSON")
    modes.set_defaults(run=_cmd_modes)

    tf = sub.add_parser("tf", help="open- or closed-loop transfer function of a chain",
                        description="H_n1(s) without --pid; X_n(s)/X_r(s) under a PID with it.")
    tf.add_argument("model", metavar="MODEL")
    tf.add_argument("--pid", metavar="KP,KI,KD", help="PID gains (closed loop)")
    tf.add_argument("--feedback", default="average",
                    help="sensed signal: average | last | W1,W2,... (default average)")
    tf.add_argument("--output", type=int, default=None, help="1-based mass index (default last)")
    tf.add_argument("--thesis-variant", action="store_true",
                    help="c1 s + k1 in the numerator only, as the thesis' analytic column")
    tf.add_argument("--json", action="store_true", help='print {"num": [...], "den": [...]}')
    tf.set_defaults(run=_cmd_tf)

    move = sub.add_parser("move", help="residual vibration after one velocity-profile move",
                          description="Move the model's first input along a trapezoidal "
                          "profile and report the residual vibration of an output.")
    move.add_argument("model", metavar="MODEL")
    move.add_argument("--distance", type=float, help="travel d0, m (chains)")
    move.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
    move.add_argument("--timing-frequency", type=float, metavar="F",
                      help="frequency (Hz) whose half period times t1h (links; default "
                      "the model's f1)")
    move.add_argument("--profile", required=True,
                      help='thesis notation [t_acc,t_con,t_dec,t_m], e.g. "[*,0,2t1h,2]"')
    move.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    move.add_argument("--method", default="exact", choices=["exact", "rk4", "newmark", "cvodes"])
    move.add_argument("--dt", type=float, default=None, help="output/integration step, s (1e-3)")
    move.add_argument("--gamma", type=float, default=0.0, help="Newmark amplitude decay (0)")
    move.add_argument("--output", default=None, help="output name (default: the last)")
    move.add_argument("--json", action="store_true", help="print JSON (SI units)")
    move.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    move.set_defaults(run=_cmd_move)

    swp = sub.add_parser("sweep", help="residual RMS versus one profile time (a spectrum)",
                         description="Vary one profile time (marked T in --profile) and "
                         "compute the residual RMS of every case in closed form.")
    swp.add_argument("model", metavar="MODEL")
    swp.add_argument("--distance", type=float, help="travel d0, m (chains)")
    swp.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
    swp.add_argument("--timing-frequency", type=float, metavar="F",
                     help="frequency (Hz) whose half period times t1h (links)")
    swp.add_argument("--profile", required=True, help='e.g. "[*,0,T,2]" (T is varied)')
    swp.add_argument("--vary", required=True, help="NAME=START:STOP:N, e.g. t_dec=0.1:2:100")
    swp.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    swp.add_argument("--output", default=None, help="output name (default: the last)")
    swp.add_argument("--csv", metavar="FILE", help="write the spectrum as CSV")
    swp.add_argument("--plot", metavar="FILE", help="write the spectrum as PNG")
    swp.add_argument("--json", action="store_true", help="print JSON")
    swp.set_defaults(run=_cmd_sweep)

    step = sub.add_parser("step", help="unit-step response of the PID loop on a chain",
                          description="PID on a weighted feedback of the coordinates, output "
                          "the base motion; analytic (python-control) or Newmark with the PID "
                          "inside the time stepping.")
    step.add_argument("model", metavar="MODEL")
    step.add_argument("--pid", metavar="KP,KI,KD", required=True)
    step.add_argument("--feedback", default="average", help="average | last | W1,W2,...")
    step.add_argument("--method", default="analytic", choices=["analytic", "newmark"])
    step.add_argument("--t-end", type=float, default=60.0, help="simulated time, s (60)")
    step.add_argument("--dt", type=float, default=None, help="Newmark step, s (1e-3)")
    step.add_argument("--thesis-conventions", action="store_true",
                      help="the thesis' definitions: final value = mean of the last 5 s, "
                      "overshoot relative to the unit step, RMS over the run")
    step.add_argument("--thesis-variant", action="store_true",
                      help="Newmark load u = [k1 z, 0, ...] without c1 z' (as the thesis)")
    step.add_argument("--json", action="store_true")
    step.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    step.set_defaults(run=_cmd_step)

    tune = sub.add_parser("tune", help="optimal PID gains (CasADi/IPOPT, multi-start)",
                          description="PID gains Kp, Ki, Kd >= 0 that minimise ITAE, or the "
                          "settling time under an overshoot limit, subject to stability.")
    tune.add_argument("model", metavar="MODEL")
    tune.add_argument("--criterion", default="itae", choices=["itae", "settling"])
    tune.add_argument("--max-overshoot", type=float, default=None, metavar="PCT")
    tune.add_argument("--feedback", default="average")
    tune.add_argument("--json", action="store_true")
    tune.set_defaults(run=_cmd_tune)

    def beam_options(command) -> None:
        command.add_argument("model", metavar="MODEL")
        command.add_argument("--pid", metavar="KP,KI,KD", required=True)
        command.add_argument("--method", default="newmark", choices=["newmark", "exact"])
        command.add_argument("--modes", type=int, default=None,
                             help="modal truncation: keep this many bending modes")
        command.add_argument("--dt", type=float, default=0.02, help="control period, s")
        command.add_argument("--gamma", type=float, default=0.0,
                             help="Newmark amplitude decay (the thesis' reading: 0.0185)")
        command.add_argument("--t-end", type=float, default=3.0, help="run length, s (3)")
        command.add_argument("--load", default="consistent", choices=["consistent", "node"],
                             help="force at Lc: consistent nodal load, or the nearest node")
        command.add_argument("--damping-ratio", type=float, default=None,
                             help="modal damping ratio added to every mode")
        command.add_argument("--json", action="store_true")

    imp = sub.add_parser("impulse", help="tip impulse of a beam under PID control at Lc",
                         description="A 1 N tip force for one sample, then a PID on the tip "
                         "displacement (reference 0) sets a transverse force at Lc.")
    beam_options(imp)
    imp.add_argument("--at", type=float, required=True, help="control position Lc, m")
    imp.add_argument("--plot", metavar="FILE", help="write a PNG, control off and on")
    imp.set_defaults(run=_cmd_impulse)

    plc = sub.add_parser("place", help="sweep the control-force position along a beam",
                         description="Settling time, RMS and stability for every Lc.")
    beam_options(plc)
    plc.add_argument("--range", required=True, help="START:STOP:N in m, e.g. 0.001:0.504:504")
    plc.add_argument("--csv", metavar="FILE")
    plc.add_argument("--plot", metavar="FILE")
    plc.set_defaults(run=_cmd_place)

    ctl = sub.add_parser("control", help="P control after the move of a rotating link",
                         description="A P controller on the average transverse velocity of "
                         "the link, switched on at t_m, acting on the motor. The default "
                         "actuator is a servo in velocity mode (a velocity source).")
    ctl.add_argument("model", metavar="MODEL")
    ctl.add_argument("--p", type=float, required=True, metavar="KP", help="gain, rad/m")
    ctl.add_argument("--angle", type=float, required=True, help="joint rotation, degrees")
    ctl.add_argument("--profile", required=True, help='thesis notation, e.g. "[*,0,t1h,1]"')
    ctl.add_argument("--actuator", default="velocity",
                     choices=["velocity", "velocity_loop", "acceleration"])
    ctl.add_argument("--sensing", default="absolute", choices=["absolute", "relative"])
    ctl.add_argument("--sign", default="negative", choices=["negative", "positive"],
                     help="u = -Kp s (negative) or +Kp s")
    ctl.add_argument("--bandwidth", type=float, default=100.0,
                     help="velocity-loop bandwidth, Hz (velocity_loop)")
    ctl.add_argument("--k", type=float, default=1.0,
                     help="acceleration gain, 1/s (acceleration; the thesis' fitted "
                     "reading is 0.1566 with --sensing relative --sign positive)")
    ctl.add_argument("--timing-frequency", type=float, metavar="F")
    ctl.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    ctl.add_argument("--json", action="store_true")
    ctl.set_defaults(run=_cmd_control)

    lam = sub.add_parser("laminate", help="classical lamination theory of a ply stack",
                         description="A, B, D matrices and the narrow-beam and plate "
                         "bending stiffnesses of a laminate ([laminate] or [link.laminate]).")
    lam.add_argument("file", metavar="FILE", help="TOML file or built-in link model")
    lam.add_argument("--json", action="store_true")
    lam.set_defaults(run=_cmd_laminate)

    cal = sub.add_parser("calibrate", help="fit one parameter to a measured frequency",
                         description="Find the value of one scalar parameter (e.g. "
                         "youngs_modulus) that gives a measured natural frequency.")
    cal.add_argument("model", metavar="MODEL")
    cal.add_argument("--parameter", required=True)
    cal.add_argument("--frequency", type=float, required=True, help="measured, Hz")
    cal.add_argument("--mode", type=int, default=1, help="1-based mode number (1)")
    cal.add_argument("--json", action="store_true")
    cal.set_defaults(run=_cmd_calibrate)

    rep = sub.add_parser("reproduce", help="a thesis result: published vs computed",
                         description="Reproduce a thesis table, figure or equation. "
                         "ID is one of `resvib reproduce list`, or all.")
    rep.add_argument("id", metavar="ID", help="reproduction ID, 'list' or 'all'")
    rep.add_argument("--json", action="store_true", help="print JSON")
    rep.add_argument("--out", metavar="DIR", help="write Markdown, CSV and PNG files here")
    rep.set_defaults(run=_cmd_reproduce)
    _add_design_commands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (2 on bad input).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status.
    """
    try:
        args = build_parser().parse_args(argv)
        return args.run(args)
    except ResvibError as exc:
        print(f"resvib: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `resvib ... | head`
        return 0


if __name__ == "__main__":
    sys.exit(main())
