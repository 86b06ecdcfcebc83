"""The ``resvib`` console script.

Every command takes ``--help``. Bad input prints one line ``resvib: error: ...``
on stderr and exits with status 2, without a traceback and without writing
partial output.

This module is long because every command's options, help texts and JSON are declared
here, at the edge, where degrees become radians once.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import signal
import sys
from collections.abc import Sequence

import numpy as np

from .errors import ResvibError, check_count, check_finite, check_positive
from .files import Outputs, check_file, check_folder, os_error
from .progress import announce, configure

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and a ResvibError.

    A value that starts with a minus sign and is a number, a comma list of numbers or a
    range (``-1e-3``, ``-30,0,0``, ``-0.3:0.3:61``) is a value, not an option.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message: str):  # noqa: D401 - argparse API
        command = self.prog.removeprefix("resvib").strip()
        raise ResvibError(f"{command}: {message}" if command else message)


_NUMBER = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
_NEGATIVE = re.compile(rf"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?([,:]{_NUMBER})*$")


#: CLI option -> (JSON key, conversion): the inputs every ``--json`` echoes, in the units
#: of the JSON rule (SI bare, other units suffixed; angles stay the degrees given)
_ECHO = {
    "model": ("model", str), "profile": ("profile", str), "distance": ("distance", float),
    "angle": ("angle_deg", float), "start": ("from_deg", "degrees"),
    "to": ("to_deg", "degrees"), "pose": ("pose_deg", "degrees"),
    "residual": ("t_res", float), "method": ("method", str), "dt": ("dt", float),
    "gamma": ("gamma", float), "input": ("input", str), "output": ("output", str),
    "timing_frequency": ("timing_frequency_hz", float), "vary": ("vary", str),
    "pid": ("pid", "gains"), "feedback": ("feedback", str), "count": ("count", int),
    "joint": ("joints", list), "p": ("kp", float), "actuator": ("actuator", str),
    "sensing": ("sensing", str), "sign": ("sign", str), "bandwidth": ("bandwidth_hz", float),
    "k": ("k", float), "parameter": ("parameter", str), "frequency": ("frequency_hz", float),
    "mode": ("mode", int), "modes": ("modes", int), "t_end": ("t_end", float),
    "at": ("at", float), "load": ("load", str), "damping_ratio": ("damping_ratio", float),
    "range": ("range", str), "criterion": ("criterion", str),
    "max_overshoot": ("max_overshoot_percent", float), "thesis_variant": ("thesis_variant",
                                                                          bool),
    "thesis_conventions": ("thesis_conventions", bool), "id": ("id", str),
    "file": ("file", str),
}


def _inputs(args) -> dict:
    """The command's inputs as given (the ``inputs`` of every ``--json``)."""
    out = {"command": args.command}
    for option, (key, kind) in _ECHO.items():
        value = getattr(args, option, None)
        if value is None or value is False:
            continue
        if kind == "degrees":
            value = _degrees(value, option)
        elif kind == "gains":
            value = list(_gains(value).gains)
        elif kind is list:
            value = list(value)
        else:
            value = kind(value)
        out[key] = value
    return out


def _print_json(data, args=None) -> None:
    """Print a result as JSON, with the command's inputs first (a result file stands alone)."""
    if args is not None:
        data = {"inputs": _inputs(args)} | (data if isinstance(data, dict)
                                            else {"results": data})
    _check_finite_result(data)
    print(json.dumps(data, indent=2, allow_nan=False, default=_json_default))


def _check_finite_result(data, key: str = "result") -> None:
    """A non-finite number in a result is an error naming it, never JSON ``NaN``."""
    if isinstance(data, dict):
        for name, value in data.items():
            _check_finite_result(value, f"{key}.{name}" if key != "result" else str(name))
    elif isinstance(data, (list, tuple)):
        for i, value in enumerate(data):
            _check_finite_result(value, f"{key}[{i}]")
    elif isinstance(data, (float, np.floating)) and not math.isfinite(data):
        raise ResvibError(f"the computed {key} is {data}: not a finite number (an unstable "
                          "integration or a degenerate model; check the step and the model)")


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot serialise {type(value).__name__}")


def _finite_list(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in values]


# ------------------------------------------------------------------ commands
def _is_frame(system) -> bool:
    from .systems.frame3d import Frame3D

    return isinstance(system, Frame3D)


def _degrees(text: str, option: str) -> list[float]:
    """A comma list of angles in degrees as given (``60,30,50``)."""
    try:
        return [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ResvibError(f"{option} = {text!r}: must be angles in degrees, "
                          "e.g. 60,30,50") from None


def _angles(text: str | None, option: str, system) -> np.ndarray | None:
    """Joint angles given in degrees at the edge (``60,30,50``), in rad; one per joint."""
    if text is None:
        return None
    if not _is_frame(system):
        raise ResvibError(f"{option}: only for [frame] models (joint angles); "
                          f"{system.name!r} has no joints to pose")
    values = _degrees(text, option)
    if len(values) != len(system.joints):
        raise ResvibError(f"{option} = {text!r}: expected {len(system.joints)} angles "
                          f"(degrees, one per joint), got {len(values)}")
    for value in values:
        if not math.isfinite(value) or abs(value) > 1e6:
            raise ResvibError(f"{option} = {text!r}: angles must be finite degrees")
    return np.radians(values)


def _cmd_modes(args) -> int:
    from .io import load_system

    system = load_system(args.model)
    pose = _angles(args.pose, "--pose", system)
    if _is_frame(system):
        model = system.linear_model(pose)
        modes = model.modes(min(args.count or 10, model.n_dof - 1))
    else:
        if args.count is not None:
            raise ResvibError("--count: only for [frame] models (the others list every mode)")
        model = system.linear_model()
        modes = model.modes()
    if args.json:
        data = {key: _finite_list(values) for key, values in modes.to_dict().items()}
        _print_json(data, args)
        return 0
    print(f"Modes of {model.name} ({model.n_dof} DOF)")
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
        _print_json({"num": [float(v) for v in num], "den": [float(v) for v in den]}, args)
        return 0
    print(label)
    print(f"  num: {_polynomial_text(num)}")
    print(f"  den: {_polynomial_text(den)}")
    return 0


def _gamma(value: float) -> float:
    """Newmark's amplitude decay factor: gamma >= 0 keeps the scheme unconditionally stable."""
    gamma = check_finite("--gamma", value)
    if not 0.0 <= gamma <= 1.0:
        raise ResvibError(f"--gamma = {value!r}: must be in [0, 1] (gamma >= 0 keeps Newmark "
                          "unconditionally stable: delta = 1/2 + gamma, beta = (1 + gamma)^2/4)")
    return gamma


def _gains(text: str):
    from .control import as_pid

    try:
        return as_pid(text)
    except ResvibError:
        raise ResvibError(f"--pid = {text!r}: must be three numbers KP,KI,KD") from None


def _travel(system, args):
    """(system to move, travel in SI): --distance (m) for chains, --angle (degrees) for
    links, --from/--to (degrees) for frames, moved on the frame frozen at the stop pose."""
    from .design import motion_setup

    if _is_frame(system):
        for option in ("angle", "distance"):
            if getattr(args, option) is not None:
                raise ResvibError(f"--{option}: a [frame] model moves by --from and --to "
                                  "(joint angles, degrees)")
        stop = _angles(args.to, "--to", system)
        if stop is None:
            raise ResvibError(f"MODEL = {args.model!r} is a frame: give --to (and --from, "
                              "default all 0) as joint angles in degrees")
        start = _angles(args.start, "--from", system)
        start = np.zeros_like(stop) if start is None else start
        return system.posed(stop), stop - start
    for option, name in (("start", "--from"), ("to", "--to")):
        if getattr(args, option) is not None:
            raise ResvibError(f"{name}: only for [frame] models (joint angles)")
    _check_motion_input(system, args)
    if motion_setup(system, input=args.input).rotational:
        if args.distance is not None:
            raise ResvibError(f"--distance: {args.model!r} is a rotating link; it moves by "
                              "--angle (degrees)")
        if args.angle is None:
            raise ResvibError(f"MODEL = {args.model!r} is a rotating link: give --angle DEG")
        return system, math.radians(check_finite("--angle", args.angle))
    if args.angle is not None:
        raise ResvibError(f"--angle: only for rotating links and frames; {args.model!r} moves "
                          "by --distance (m)")
    if args.distance is None:
        raise ResvibError("--distance: required for this model (travel d0, m)")
    if args.timing_frequency is not None:
        raise ResvibError("--timing-frequency: only for rotating links")
    return system, check_finite("--distance", args.distance)


def _check_motion_input(system, args) -> None:
    """A beam is driven by forces: moving it needs the input named (--input)."""
    from .systems.beam import Beam

    if isinstance(system, Beam) and args.input is None:
        inputs = ", ".join(system.linear_model().input_names) or "none"
        raise ResvibError(f"MODEL = {args.model!r} is a beam driven by forces ({inputs}): "
                          "name the input to move with --input, or use impulse/place")


def _cmd_move(args) -> int:
    from .design import move
    from .io import load_system

    system, travel = _travel(load_system(args.model), args)
    if args.gamma is not None and args.method != "newmark":
        raise ResvibError(f"--gamma: only for --method newmark (got --method {args.method})")
    if args.dt is not None and args.method == "exact" and not args.plot:
        raise ResvibError("--dt: the exact method needs no step; --dt sets the grid of a "
                          "time-stepping method or of the --plot history")
    options = {"gamma": _gamma(args.gamma)} if args.gamma is not None else {}
    dt = check_positive("--dt", args.dt) if args.dt is not None else 1e-3
    result = move(system, travel, args.profile, t_res=check_positive("--residual",
                                                                     args.residual),
                  method=args.method, dt=dt, input=args.input, output=args.output,
                  timing_frequency=args.timing_frequency, history=bool(args.plot),
                  **options)
    if args.plot:
        from .plot import save

        axes = result.plot()
        save(axes[0].figure, args.outputs.stage(args.plot))
    if args.json:
        _print_json(result.to_dict() | ({"pose_model": "frozen"} if args.to else {}), args)
        return 0
    print(result)
    return 0


def _cmd_sweep(args) -> int:
    from .design import sweep
    from .io import csv_text, load_system
    from .notation import parse_range

    system, travel = _travel(load_system(args.model), args)
    parameter, values = parse_range(args.vary)
    result = sweep(system, travel, args.profile, parameter, values,
                   check_positive("--residual", args.residual), args.output, args.input,
                   timing_frequency=args.timing_frequency)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.rows()))
    if args.plot:
        from .plot import plot_spectrum

        plot_spectrum(args.outputs.stage(args.plot), [result], [args.profile],
                      float(result.setup.half_periods[0]), f"residual RMS versus {parameter}")
    if args.json:
        _print_json(result.to_dict(), args)
        return 0
    print(result)
    return 0


def _cmd_map(args) -> int:
    from .design import frequency_map
    from .io import csv_text, load_system
    from .notation import parse_grid

    system = load_system(args.model)
    if not _is_frame(system):
        raise ResvibError(f"MODEL = {args.model!r}: map needs a [frame] model (joint angles)")
    pose = _angles(args.pose, "--pose", system)
    pose = np.zeros(len(system.joints)) if pose is None else pose
    joints = {}
    for text in args.joint:
        name, _, grid = text.partition("=")
        try:
            j = int(name) - 1
        except ValueError:
            raise ResvibError(f"--joint = {text!r}: must look like J=START:STOP:N "
                              "(J the 1-based joint, angles in degrees)") from None
        if not 0 <= j < len(system.joints) or j in joints:
            raise ResvibError(f"--joint = {text!r}: joint {j + 1} is not one of "
                              f"1..{len(system.joints)} given once")
        joints[j] = np.radians(parse_grid(grid, "--joint", "J=START:STOP:N", shown=text))
    result = frequency_map(system, pose, joints, check_count("--count", args.count))
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.rows()))
    if args.plot:
        from .plot import save

        save(result.plot().figure, args.outputs.stage(args.plot))
    if args.json:
        _print_json(result.to_dict(), args)
        return 0
    print(f"Natural frequencies of {system.name} over poses (Hz)")
    print(result)
    return 0


def _cmd_models(args) -> int:
    from .io import BUILTIN_MODELS, builtin_models, resolve_model

    if args.words[:1] == ["show"] and len(args.words) == 2:
        name = args.words[1]
        if name not in BUILTIN_MODELS:
            raise ResvibError(f"NAME = {name!r}: not a built-in model "
                              f"({', '.join(BUILTIN_MODELS)})")
        print(resolve_model(name)[1], end="")
        return 0
    if args.words:
        raise ResvibError(f"models {' '.join(args.words)!r}: use 'resvib models' or "
                          "'resvib models show NAME'")
    models = builtin_models()
    if args.json:
        _print_json(models)
        return 0
    width = max(len(m["name"]) for m in models)
    for m in models:
        print(f"{m['name']:<{width}}  {m['kind']:<6} {m['description']}")
    print("\n'resvib models show NAME' prints a model file, ready to copy and edit.")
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
        _print_json(data, args)
        return 0
    from .text import fields

    print(result)
    print(fields([("stability", str(verdict))]))
    return 0


def _cmd_laminate(args) -> int:
    from .io import laminate_from_document, parse_document, resolve_model

    label, text = resolve_model(args.file)
    data = laminate_from_document(parse_document(text, label), label).to_dict()
    if args.json:
        _print_json(data, args)
        return 0
    from .text import fields

    units = {"thickness": "m", "density": "kg/m^3", "extensional_stiffness": "N/m",
             "coupling_stiffness": "N", "bending_stiffness": "N m",
             "bending_stiffness_per_width": "N m", "effective_modulus": "Pa"}
    plies = data.pop("plies")
    angles = ", ".join(f"{p['angle_deg']:g}" for p in plies)
    print(f"laminate of {len(plies)} plies at {angles} deg (bottom to top)")
    print(fields((key, value, units.get(key, "")) for key, value in data.items()))
    return 0


def _cmd_calibrate(args) -> int:
    from .calibrate import calibrate_parameter
    from .io import load_system

    system = load_system(args.model)
    _, result = calibrate_parameter(system, args.parameter,
                                    check_positive("--frequency", args.frequency),
                                    check_count("--mode", args.mode))
    if args.json:
        _print_json(result.to_dict(), args)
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
    if args.gamma is not None and args.method != "newmark":
        raise ResvibError(f"--gamma: only for --method newmark (got --method {args.method})")
    gamma = _gamma(args.gamma) if args.gamma is not None else 0.0
    if args.modes is not None:
        check_count("--modes", args.modes)
    options = {"method": args.method, "modes": args.modes, "dt": args.dt, "gamma": gamma,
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
        save(ax.figure, args.outputs.stage(args.plot))
    if args.json:
        _print_json(on.summary(), args)
        return 0
    print(on)
    return 0


def _cmd_place(args) -> int:
    from .control.placement import CSV_COLUMNS, placement_sweep
    from .io import csv_text
    from .notation import parse_grid

    beam, law = _beam(args), _gains(args.pid)
    positions = parse_grid(args.range, "range", "start:stop:count, e.g. 0.001:0.504:504",
                           increasing=True)
    result = placement_sweep(beam, law, positions, **_beam_options(args))
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(CSV_COLUMNS, [[row[k] for k in CSV_COLUMNS]
                                                                 for row in result.rows()]))
    if args.plot:
        from .plot import save

        axes = result.plot(title=f"control-force position, PID {args.pid}")
        save(axes[0].figure, args.outputs.stage(args.plot))
    if args.json:
        _print_json(result.to_dict(), args)
        return 0
    print(result)
    return 0


def _cmd_step(args) -> int:
    from .control import step_response
    from .io import load_system

    system = load_system(args.model)
    if args.dt is not None and args.method != "newmark":
        raise ResvibError("--dt: only for --method newmark (the analytic response needs no "
                          "step)")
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
        save(ax.figure, args.outputs.stage(args.plot))
    if args.json:
        _print_json(result.to_dict(), args)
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
        _print_json(result.to_dict(), args)
        return 0
    print(result)
    return 0


def _cmd_reproduce(args) -> int:
    from .thesis import reproduce

    if args.id == "list":
        if args.out is not None:
            raise ResvibError("--out: 'list' writes no report")
        if args.json:
            _print_json([{"id": i, "title": t} for i, t in reproduce.ids()])
            return 0
        for identifier, title in reproduce.ids():
            print(f"{identifier:<18} {title}")
        return 0
    targets = [i for i, _ in reproduce.ids()] if args.id == "all" else [args.id]
    if args.id != "all":
        reproduce.check_id(args.id)
    results = []
    for step, identifier in enumerate(targets, start=1):
        if len(targets) > 1:
            announce(step, len(targets), identifier)
        results.append(reproduce.run(identifier))
    if args.out is not None:
        reproduce.write_report(results, args.out)
    if args.json:
        data = [r.to_dict() for r in results]
        _print_json(data if args.id == "all" else data[0], args)
        return 0
    for rep in results:
        print(rep)
        print()
    print(reproduce.summary(results))
    if args.out is not None:
        print(f"report written to {args.out}/")
    return 0


_MODEL_HELP = "a TOML model file or a built-in model name (see: resvib models)"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``resvib`` command."""
    from . import __version__

    parser = _Parser(prog="resvib", description="Residual vibration of flexible machines "
                     "moved by velocity profiles: models, moves, sweeps, control and the "
                     "thesis reproductions. MODEL is a TOML model file or a built-in model "
                     "name (resvib models).")
    parser.add_argument("--version", action="version", version=f"resvib {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    models = sub.add_parser("models", help="list the built-in models, or print one's file",
                            description="List the built-in models with one line each, or "
                            "print a model file ready to copy and edit (models show NAME).")
    models.add_argument("words", nargs="*", metavar="show NAME",
                        help="'show NAME' prints that model's TOML file")
    models.add_argument("--json", action="store_true",
                        help='print [{"name", "kind", "file", "description"}]')
    models.set_defaults(run=_cmd_models)

    modes = sub.add_parser("modes", help="modal table: frequencies, damping, half periods",
                           description="Undamped and damped modal analysis of a model.")
    modes.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    modes.add_argument("--pose", metavar="DEG,...", help="joint angles, degrees ([frame] "
                       "models; default all 0)")
    modes.add_argument("--count", type=int, default=None,
                       help="number of modes ([frame] models; default 10)")
    modes.add_argument("--json", action="store_true", help="print JSON")
    modes.set_defaults(run=_cmd_modes)

    tf = sub.add_parser("tf", help="open- or closed-loop transfer function of a chain",
                        description="H_n1(s) without --pid; X_n(s)/X_r(s) under a PID with it.")
    tf.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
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
    move.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    move.add_argument("--distance", type=float, help="travel d0, m (chains)")
    move.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
    move.add_argument("--from", dest="start", metavar="DEG,...",
                      help="start pose, joint angles in degrees ([frame] models; default 0)")
    move.add_argument("--to", metavar="DEG,...",
                      help="stop pose, degrees ([frame] models; the move is computed on the "
                      "frame frozen there, t1h from its f1)")
    move.add_argument("--timing-frequency", type=float, metavar="F",
                      help="frequency (Hz) whose half period times t1h (links; default "
                      "the model's f1)")
    move.add_argument("--profile", required=True,
                      help='thesis notation [t_acc,t_con,t_dec,t_m], e.g. "[*,0,2t1h,2]"')
    move.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    move.add_argument("--method", default="exact", choices=["exact", "rk4", "newmark", "cvodes"])
    move.add_argument("--dt", type=float, default=None, help="output/integration step, s (1e-3)")
    move.add_argument("--gamma", type=float, default=None,
                      help="Newmark amplitude decay factor, 0...1 (0; --method newmark only)")
    move.add_argument("--input", default=None,
                      help="the input moved (default the model's own: a chain's base, a "
                      "link's joint; required for a beam, whose inputs are forces)")
    move.add_argument("--output", default=None, help="output name (default: the last)")
    move.add_argument("--json", action="store_true", help="print JSON (SI units)")
    move.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    move.set_defaults(run=_cmd_move)

    swp = sub.add_parser("sweep", help="residual RMS versus one profile time (a spectrum)",
                         description="Vary one profile time (marked T in --profile) and "
                         "compute the residual RMS of every case in closed form.")
    swp.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    swp.add_argument("--distance", type=float, help="travel d0, m (chains)")
    swp.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
    swp.add_argument("--from", dest="start", metavar="DEG,...",
                     help="start pose, degrees ([frame] models)")
    swp.add_argument("--to", metavar="DEG,...", help="stop pose, degrees ([frame] models)")
    swp.add_argument("--timing-frequency", type=float, metavar="F",
                     help="frequency (Hz) whose half period times t1h (links)")
    swp.add_argument("--profile", required=True, help='e.g. "[*,0,T,2]" (T is varied)')
    swp.add_argument("--vary", required=True, help="NAME=START:STOP:N, e.g. t_dec=0.1:2:100")
    swp.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    swp.add_argument("--output", default=None, help="output name (default: the last)")
    swp.add_argument("--input", default=None, help="the input moved (required for a beam)")
    swp.add_argument("--csv", metavar="FILE", help="write the spectrum as CSV")
    swp.add_argument("--plot", metavar="FILE", help="write the spectrum as PNG")
    swp.add_argument("--json", action="store_true", help="print JSON")
    swp.set_defaults(run=_cmd_sweep)

    fmap = sub.add_parser("map", help="natural frequencies of a frame over poses",
                          description="f1 (and more with --count) of a [frame] model over a "
                          "grid of one or two joint angles; the other joints keep --pose.")
    fmap.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    fmap.add_argument("--pose", metavar="DEG,...", help="angles of all joints, degrees "
                      "(default 0); the varied joints' entries are replaced")
    fmap.add_argument("--joint", action="append", required=True, metavar="J=START:STOP:N",
                      help="vary joint J (1-based) over N angles, degrees; once or twice")
    fmap.add_argument("--count", type=int, default=1, help="frequencies per pose (1)")
    fmap.add_argument("--csv", metavar="FILE", help="write the map as CSV")
    fmap.add_argument("--plot", metavar="FILE", help="write f1 as PNG")
    fmap.add_argument("--json", action="store_true")
    fmap.set_defaults(run=_cmd_map)

    step = sub.add_parser("step", help="unit-step response of the PID loop on a chain",
                          description="PID on a weighted feedback of the coordinates, output "
                          "the base motion; analytic (python-control) or Newmark with the PID "
                          "inside the time stepping.")
    step.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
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
    tune.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    tune.add_argument("--criterion", default="itae", choices=["itae", "settling"])
    tune.add_argument("--max-overshoot", type=float, default=None, metavar="PCT")
    tune.add_argument("--feedback", default="average")
    tune.add_argument("--json", action="store_true")
    tune.set_defaults(run=_cmd_tune)

    def beam_options(command) -> None:
        command.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
        command.add_argument("--pid", metavar="KP,KI,KD", required=True)
        command.add_argument("--method", default="newmark", choices=["newmark", "exact"])
        command.add_argument("--modes", type=int, default=None,
                             help="modal truncation: keep this many bending modes")
        command.add_argument("--dt", type=float, default=0.02, help="control period, s")
        command.add_argument("--gamma", type=float, default=None,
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
    ctl.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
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
    cal.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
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
    rep.add_argument("--out", metavar="DIR", help="write Markdown, CSV and PNG files here "
                     "(all or nothing; results already in DIR are kept)")
    rep.set_defaults(run=_cmd_reproduce)
    for command in sub.choices.values():
        command.add_argument("--quiet", action="store_true",
                             help="no progress on stderr (bars are drawn only on a terminal)")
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
    previous = _on_sigterm()
    try:
        args = build_parser().parse_args(argv)
        quiet = getattr(args, "quiet", False)
        configure(bar=sys.stderr.isatty() and not quiet, lines=not quiet)
        _check_outputs(args)
        with Outputs() as outputs:  # every file of the command, renamed in at the end
            args.outputs = outputs
            return args.run(args)
    except ResvibError as exc:
        print(f"resvib: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `resvib ... | head`
        return 0
    except OSError as exc:
        print(f"resvib: error: {os_error(exc)}", file=sys.stderr)
        return 2
    except _Terminated:
        print("resvib: terminated (SIGTERM); no file was written or changed", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("resvib: interrupted (SIGINT); no file was written or changed", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like SIGINT's KeyboardInterrupt so that the same clean-up runs."""


def _on_sigterm():
    """Turn SIGTERM into :class:`_Terminated` (main thread only); the previous handler."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise _Terminated()

    return signal.signal(signal.SIGTERM, handler)


def _check_outputs(args) -> None:
    """Every output path is checked before the computation (not after it)."""
    for option in ("csv", "plot"):
        value = getattr(args, option, None)
        if value is not None:
            check_file(value, f"--{option}", plot=option == "plot")
    if getattr(args, "out", None) is not None:
        check_folder(args.out, "--out")


if __name__ == "__main__":
    sys.exit(main())
