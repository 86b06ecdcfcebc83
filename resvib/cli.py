"""The ``resvib`` console script.

Every command takes ``--help``. Bad input prints one line ``resvib: error: ...``
on stderr and exits with status 2, without a traceback and without writing
partial output. A number computed but in doubt (a :class:`~resvib.errors.ResvibWarning`)
prints one line ``resvib: warning: ...`` on stderr; the command goes on.

This module is long because every command's options, help texts and JSON are declared
here, at the edge, where degrees become radians once.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import signal
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from _resvib_launcher import interrupted, on_sigterm

from .errors import ResvibError, ResvibWarning, check_count, check_finite, check_positive
from .files import Outputs, check_file, check_folder, os_error
from .progress import configure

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
    "joint": ("joints", list), "actuator": ("actuator", str),
    "sensing": ("sensing", str), "sign": ("sign", str), "bandwidth": ("bandwidth_hz", float),
    "k": ("k", float), "parameter": ("parameter", str), "frequency": ("frequency_hz", float),
    "mode": ("mode", int), "modes": ("modes", int), "t_end": ("t_end", float),
    "at": ("at", float), "load": ("load", str), "damping_ratio": ("damping_ratio", float),
    "range": ("range", str), "criterion": ("criterion", str),
    "max_overshoot": ("max_overshoot_percent", float), "thesis_variant": ("thesis_variant",
                                                                          bool),
    "thesis_conventions": ("thesis_conventions", bool), "id": ("id", str),
    "pose_model": ("pose_model", str),
    "file": ("file", str), "vmax": ("v_max", float), "amax": ("a_max", float),
    "jerk": ("jerk", float), "target_modes": ("target_modes", str),
    "robust": ("robust", float), "max_residual": ("max_residual", float),
    "max_time": ("max_time", float), "tolerance": ("tolerance", float),
    "errors": ("errors", str), "shaper": ("shaper", str), "name": ("name", str),
    "damping": ("damping_ratio", float), "verify": ("verify", bool),
}


#: A library parameter -> the options (their argparse dests) that give it, where the names
#: differ: an error names what the user typed (:func:`_user_terms` translates the leading
#: parameter of every error message, in one place), e.g. ``a_max = -1`` -> ``--amax = -1``.
_PARAMETER_OPTIONS = {
    "text": ("profile",), "a_max": ("amax",), "v_max": ("vmax",),
    "frequency_hz": ("frequency",), "damping_ratio": ("damping",), "t_res": ("residual",),
    "bandwidth_hz": ("bandwidth",), "positions": ("range",), "travel": ("distance", "angle"),
    "gains": ("pid",), "law": ("pid",), "mode": ("target_modes",), "sensor": ("feedback",),
    "values": ("vary",), "acceleration_gain": ("k",),
}
_LEAD = re.compile(r"(?P<name>[A-Za-z_]\w*)(?:\[(?P<index>\d+)\])?(?P<rest> = |: )")


def _user_terms(message: str, args) -> str:
    """An error message naming the option the user typed instead of the library's
    parameter: ``a_max = -0.2: ...`` -> ``--amax = -0.2: ...``, ``positions[5] = 0.6``
    -> ``--range value 6 = 0.6`` (messages that already name an option, a file or a key
    of a model file are left as they are)."""
    options = getattr(args, "option_names", None)
    match = _LEAD.match(message)
    if not options or match is None:
        return message
    name = match["name"]
    for dest in (name, *_PARAMETER_OPTIONS.get(name, ())):
        if dest in options and (dest == name or getattr(args, dest, None) is not None):
            break
    else:
        return message
    rest = message[match.end("name"):]
    if match["index"] is not None:
        rest = f" value {int(match['index']) + 1}{message[match.start('rest'):]}"
    return options[dest] + rest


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
            value = (list(_gains(value).gains) if "," in value  # a P controller: KP
                     else [_proportional_gain(value), 0.0, 0.0])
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


def _report(args, result, data=None) -> int:
    """Print a command's result: JSON of ``data`` (default ``result.to_dict()``) with
    ``--json``, else the result's text; the exit status 0."""
    if args.json:
        _print_json(result.to_dict() if data is None else data, args)
    else:
        print(result)
    return 0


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
    from .model import polynomial_condition

    system = load_system(args.model)
    if not hasattr(system, "closed_loop"):
        raise ResvibError(
            f"MODEL = {args.model!r}: tf needs a [chain] model (its transfer functions are "
            "derived symbolically); use LinearModel.to_transfer_function for others"
        )
    frequencies = None
    if args.frequencies is not None:
        frequencies = _numbers(args.frequencies, "--frequencies")
        if min(frequencies) <= 0:
            raise ResvibError(f"--frequencies = {args.frequencies!r}: must be positive (Hz)")
    j = args.output or system.n
    if args.pid is None:
        num, den = system.receptance(args.output)
        label, unit = f"H_{j}1(s) = X_{j}(s)/F_1(s)", "m/N"

        def evaluate(s):
            return system.receptance_response(s, args.output)
    else:
        gains = _gains(args.pid).gains
        options = dict(feedback=args.feedback, output=args.output,
                       feedback_damping=not args.thesis_variant)
        num, den = system.closed_loop(gains, **options)
        label, unit = f"X_{j}(s)/X_r(s)", "m/m"

        def evaluate(s):
            return system.closed_loop_response(s, gains, **options)
    condition = polynomial_condition(num, den)
    values = None if frequencies is None else evaluate(2j * np.pi * np.asarray(frequencies))
    if args.json:
        data = {"num": [float(v) for v in num], "den": [float(v) for v in den],
                "condition": condition.to_dict()}
        if values is not None:
            data["inputs"] = _inputs(args) | {"frequencies_hz": frequencies}
            data["response"] = {"frequency_hz": frequencies,
                                "magnitude": [float(v) for v in np.abs(values)],
                                "phase_deg": [float(v) for v in np.degrees(np.angle(values))]}
        _print_json(data, args)
        return 0
    print(label)
    print(f"  num: {_polynomial_text(num)}")
    print(f"  den: {_polynomial_text(den)}")
    print(f"  {condition}")
    if condition.warning:
        print(condition.warning)
    if values is not None:
        print("  frequency response from direct solves of (s^2 M + s C + K) x = e_1:")
        print(f"  {'f (Hz)':>12} {'|H| (' + unit + ')':>14} {'phase (deg)':>12}")
        for f, v in zip(frequencies, values, strict=True):
            print(f"  {f:12.6g} {abs(v):14.6g} {math.degrees(np.angle(v)):12.2f}")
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


def _proportional_gain(text: str) -> float:
    """``--pid`` of a P controller: one gain KP, or KP,0,0 (KI and KD must be zero)."""
    if "," not in text:
        return check_finite("--pid", _numbers(text, "--pid")[0])
    kp, ki, kd = _gains(text).gains
    if ki or kd:
        raise ResvibError(f"--pid = {text!r}: the control after the move is proportional "
                          "only; give KP, or KP,0,0")
    return kp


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

    model = load_system(args.model)
    if args.pose_model is not None and not _is_frame(model):
        raise ResvibError("--pose-model: only for [frame] models (joint angles)")
    if args.pose_model == "updated":
        return _pose_updated_move(model, args)
    system, travel = _travel(model, args)
    if args.gamma is not None and args.method != "newmark":
        raise ResvibError(f"--gamma: only for --method newmark (got --method {args.method})")
    if args.dt is not None and args.method == "exact" and not (args.plot or args.csv):
        raise ResvibError("--dt: the exact method needs no step; --dt sets the grid of a "
                          "time-stepping method or of the --plot/--csv history")
    options = {"gamma": _gamma(args.gamma)} if args.gamma is not None else {}
    dt = check_positive("--dt", args.dt) if args.dt is not None else 1e-3
    result = move(system, travel, args.profile, t_res=check_positive("--residual",
                                                                     args.residual),
                  method=args.method, dt=dt, input=args.input, output=args.output,
                  timing_frequency=args.timing_frequency,
                  history=bool(args.plot or args.csv), **options)
    _write_history(args, result)
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    return _report(args, result, result.to_dict() | ({"pose_model": "frozen"} if args.to else {}))


def _pose_updated_move(frame, args) -> int:
    """``move --pose-model updated``: the frame carried along the joint path, time-stepped."""
    from .systems.frame3d_motion import pose_updated_move

    _, travel = _travel(frame, args)
    if args.method != "exact" or args.gamma is not None:
        raise ResvibError("--method/--gamma: the pose-updated solution is its own Newmark "
                          "(average acceleration, split at the profile breaks); give --dt")
    stop = _angles(args.to, "--to", frame)
    result = pose_updated_move(frame, stop - travel, stop, args.profile,
                               t_res=check_positive("--residual", args.residual),
                               dt=check_positive("--dt", args.dt) if args.dt is not None
                               else 0.0025)
    _write_history(args, result)
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    return _report(args, result, result.to_dict() | {"pose_model": "updated"})


def _write_history(args, result) -> None:
    """``--csv FILE``: the result's time history (``t_s`` and each column with its unit)."""
    if getattr(args, "csv", None):
        from .io import csv_text

        args.outputs.write_text(args.csv, csv_text(*result.history()))


#: A sweep of more cases than this with ``--csv`` is streamed to the file by the chunk
#: (bounded memory) and summarised on stdout instead of printed.
STREAM_CASES = 100_000


def _executor(args):
    """The executor of ``--workers`` / ``--scheduler`` (a context; None: serial)."""
    from .parallel import executor

    return executor(getattr(args, "workers", None), getattr(args, "scheduler", None))


def _cmd_sweep(args) -> int:
    from .design import motion_setup, sweep, sweep_to_file
    from .io import csv_text, load_system
    from .notation import parse_range_spec

    system, travel = _travel(load_system(args.model), args)
    # the setup first: its half periods give the <k>t<j>h ends of --vary (0.5t1h:4t1h:50)
    setup = motion_setup(system, input=args.input, output=args.output,
                         timing_frequency=args.timing_frequency)
    parameter, grid = parse_range_spec(args.vary, setup.half_periods)
    residual = check_positive("--residual", args.residual)
    if args.csv and len(grid) > STREAM_CASES:
        if args.plot:
            raise ResvibError(f"--plot: a sweep of {len(grid)} cases (more than "
                              f"{STREAM_CASES}) is streamed to --csv, not plotted; plot a "
                              "coarser --vary")
        with _executor(args) as executor:
            streamed = sweep_to_file(setup, travel, args.profile, parameter, grid,
                                     args.outputs.stage(args.csv), residual,
                                     executor=executor)
        streamed = dataclasses.replace(streamed, path=str(args.csv))
        return _report(args, streamed)
    with _executor(args) as executor:
        result = sweep(setup, travel, args.profile, parameter, grid.values(), residual,
                       executor=executor)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.rows()))
    if args.plot:
        from .plot import plot_spectrum

        plot_spectrum(args.outputs.stage(args.plot), [result], [args.profile],
                      float(result.setup.half_periods[0]), f"residual RMS versus {parameter}")
    return _report(args, result)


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
    count = check_count("--count", args.count)
    with _executor(args) as executor:
        result = frequency_map(system, pose, joints, count, executor=executor)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.rows()))
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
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
        _print_json(models, args)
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
    control = PControl(_proportional_gain(args.pid), actuator=args.actuator, sensing=args.sensing,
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
    return _report(args, result)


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
    _write_history(args, on)
    if args.plot:
        off = impulse_response(beam, (0.0, 0.0, 0.0), args.at, **options)
        ax = off.plot(label="control off", band=False)
        ax.set_title(f"tip impulse, control force at {args.at * 1e3:g} mm")
        on.plot(ax, label=f"control on, PID {args.pid}")
        ax.legend(fontsize=8, loc="upper right")
        from .plot import save

        save(ax.figure, args.outputs.stage(args.plot))
    return _report(args, on, on.summary())


def _cmd_place(args) -> int:
    from .control.placement import placement_sweep
    from .io import csv_text
    from .notation import parse_grid

    beam, law = _beam(args), _gains(args.pid)
    positions = parse_grid(args.range, "range", "start:stop:count, e.g. 0.001:0.504:504",
                           increasing=True)
    options = _beam_options(args)
    with _executor(args) as executor:
        result = placement_sweep(beam, law, positions, **options, executor=executor)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.table()))
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot),
                    title=f"control-force position, PID {args.pid}")
    return _report(args, result)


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
    _write_history(args, result)
    if args.plot:
        unit = f" ({result.output_unit})" if result.output_unit else ""
        result.plot(path=args.outputs.stage(args.plot), label=f"{result.output_name}{unit}, "
                    + ("Newmark + PID" if args.method == "newmark"
                       else "analytic (python-control)"))
    return _report(args, result)


def _cmd_tune(args) -> int:
    from .control.tuning import tune_pid
    from .io import load_system

    system = load_system(args.model)
    with _executor(args) as executor:
        result = tune_pid(system, criterion=args.criterion, max_overshoot=args.max_overshoot,
                          feedback=args.feedback, executor=executor)
    return _report(args, result)


def _cmd_reproduce(args) -> int:
    from .thesis import report, reproduce

    if args.id == "list":
        if args.out is not None:
            raise ResvibError("--out: 'list' writes no report")
        if args.json:
            _print_json([{"id": i, "title": t} for i, t in reproduce.ids()], args)
            return 0
        for identifier, title in reproduce.ids():
            print(f"{identifier:<18} {title}")
        return 0
    targets = [i for i, _ in reproduce.ids()] if args.id == "all" else [args.id]
    if args.id != "all":
        reproduce.check_id(args.id)
    with _executor(args) as executor:
        results = reproduce.run_many(targets, executor, figures=args.out is not None)
    if args.out is not None:
        report.write_report(results, args.out)
    if args.json:
        data = [r.to_dict() for r in results]
        _print_json(data if args.id == "all" else data[0], args)
        return 0
    for rep in results:
        print(rep)
        print()
    print(report.summary(results))
    if args.out is not None:
        print(f"report written to {args.out}/")
    return 0


_MODEL_HELP = "a TOML model file or a built-in model name (see: resvib models)"
_JSON_HELP = "print JSON (SI units; the README lists each command's keys)"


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
    """The system to move and the travel (SI): --distance, --angle, or --from/--to."""
    from .io import load_system

    return _travel(load_system(args.model), args)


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
    for option in ("max_residual", "max_time"):  # bad input, not a method "not available"
        if getattr(args, option) is not None:
            check_positive(f"--{option.replace('_', '-')}", getattr(args, option))
    methods = "all" if args.method == "all" else args.method.split(",")
    result = design(system, travel, limits, methods=methods,
                    target_modes=_modes_option(args.target_modes), robust=args.robust,
                    tolerance=args.tolerance, max_residual=args.max_residual,
                    max_time=args.max_time, t_res=args.residual, check=args.verify,
                    model_name=args.model)
    if args.csv:
        from .io import csv_text

        args.outputs.write_text(args.csv, csv_text(*result.table()))
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    return _report(args, result)


def _cmd_shaper(args) -> int:
    from .shaping import shaper

    result = shaper(args.name, args.frequency, args.damping, args.tolerance)
    data = result.to_dict() | {"duration": result.duration,
                               "insensitivity": result.insensitivity(args.tolerance),
                               "insensitivity_tolerance": args.tolerance}
    if args.json:
        _print_json(data, args)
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
        from .io import csv_text

        args.outputs.write_text(args.csv, csv_text(*curve.table()))
    if args.plot:
        curve.plot(path=args.outputs.stage(args.plot))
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
        _print_json(data, args)
        return 0
    print(curve)
    return 0


def _add_design_commands(sub) -> None:
    """The ``design``, ``shaper`` and ``robustness`` commands (motion design)."""
    from .motion_design import DESIGN_METHODS
    from .shaping import SHAPER_ALIASES, SHAPERS

    def shaper_choice(text: str) -> str:
        """A shaper name in any case or Klipper's spelling, as its SHAPERS key (argparse
        then checks the choice and lists them)."""
        key = text.strip().lower()
        return SHAPER_ALIASES.get(key, key)

    names = " | ".join(SHAPERS) + f" (any case; also Klipper's {', '.join(SHAPER_ALIASES)})"

    def travel_options(command) -> None:
        command.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
        command.add_argument("--distance", type=float, help="travel, m (chains)")
        command.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
        command.add_argument("--from", dest="start", metavar="DEG,...",
                             help="start pose, joint angles in degrees ([frame] models; "
                             "default 0)")
        command.add_argument("--to", metavar="DEG,...",
                             help="stop pose, degrees ([frame] models: the design is made on "
                             "the frame frozen there; every joint moves with one timing)")
        command.add_argument("--input", default=None,
                             help="the driven input (default the model's motion input)")
        command.set_defaults(timing_frequency=None)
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

    shp = sub.add_parser("shaper", help="input-shaper impulses for a mode",
                         description="Impulse times (s) and amplitudes of an input shaper "
                         "for a mode of frequency F and damping ratio Z.")
    shp.add_argument("name", metavar="NAME", choices=list(SHAPERS), type=shaper_choice,
                     help=names)
    shp.add_argument("--frequency", type=float, required=True,
                     help="the mode's undamped natural frequency, Hz")
    shp.add_argument("--damping", type=float, default=0.0, help="damping ratio (0)")
    shp.add_argument("--tolerance", type=float, default=0.05,
                     help="vibration tolerance V of the EI shapers and of the insensitivity "
                     "width, a fraction (0.05)")
    shp.add_argument("--json", action="store_true", help='print {"times", "amplitudes", ...}')
    shp.set_defaults(run=_cmd_shaper)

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
    rob.add_argument("--shaper", choices=list(SHAPERS), default=None, type=shaper_choice,
                     metavar="NAME", help=f"shape the profile for mode 1 (or --mode): {names}")
    rob.add_argument("--json", action="store_true", help="print JSON")
    rob.add_argument("--csv", metavar="FILE", help="write the curve as CSV")
    rob.add_argument("--plot", metavar="FILE", help="write the curve as PNG")
    rob.set_defaults(run=_cmd_robustness)


def parallel_options(command, what: str) -> None:
    """``--workers N`` and ``--scheduler ADDRESS``: where the command's work runs."""
    command.add_argument("--workers", type=int, metavar="N", default=None,
                         help=f"compute the {what} in N local processes (1: serially, the "
                         "default); the numbers are those of the serial run")
    command.add_argument("--scheduler", metavar="ADDRESS", default=None,
                         help=f"compute the {what} on a dask.distributed cluster, e.g. "
                         'tcp://127.0.0.1:8786 (pip install "resvib[dask]")')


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
    tf.add_argument("--frequencies", metavar="HZ,...",
                    help="also print the frequency response at these frequencies (Hz), from "
                    "direct solves, never from the polynomials")
    tf.add_argument("--json", action="store_true",
                    help='print {"num": [...], "den": [...], "condition": {...}}')
    tf.set_defaults(run=_cmd_tf)

    move = sub.add_parser("move", help="residual vibration after one velocity-profile move",
                          description="Move the model's first input along a trapezoidal "
                          "profile and report the residual vibration of an output.")
    move.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    move.add_argument("--distance", type=float, help="travel d0, m (chains); for a beam's "
                      "force --input, the force's final value, N")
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
    move.add_argument("--method", default="exact", choices=["exact", "rk4", "newmark", "cvodes"],
                      help="exact (modal closed form), rk4, newmark or cvodes (exact)")
    move.add_argument("--dt", type=float, default=None, help="output/integration step, s (1e-3)")
    move.add_argument("--gamma", type=float, default=None,
                      help="Newmark amplitude decay factor, 0...1 (0; --method newmark only)")
    move.add_argument("--pose-model", choices=["frozen", "updated"], default=None,
                      help="[frame] models: frozen (the stop pose's linear model, closed "
                      "form; the default) or updated (matrices and the rigid-body loads "
                      "along the joint path, Newmark at --dt, default 0.0025 s)")
    move.add_argument("--input", default=None,
                      help="the input moved (default the model's own: a chain's base, a "
                      "link's joint; required for a beam, whose inputs are forces)")
    move.add_argument("--output", default=None, help="output name (default: the last)")
    move.add_argument("--json", action="store_true", help="print JSON (SI units)")
    move.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    move.add_argument("--csv", metavar="FILE", help="write the time history as CSV: t_s, "
                      "every output with its unit (x4_m, ...), the judged output's "
                      "absolute acceleration (x4_acc_m_s2)")
    move.set_defaults(run=_cmd_move)

    swp = sub.add_parser("sweep", help="residual RMS versus one profile time (a spectrum)",
                         description="Vary one profile time (marked T in --profile) and "
                         "compute the residual RMS of every case in closed form.")
    swp.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    swp.add_argument("--distance", type=float, help="travel d0, m (chains); for a beam's "
                     "force --input, the force's final value, N")
    swp.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
    swp.add_argument("--from", dest="start", metavar="DEG,...",
                     help="start pose, degrees ([frame] models)")
    swp.add_argument("--to", metavar="DEG,...", help="stop pose, degrees ([frame] models)")
    swp.add_argument("--timing-frequency", type=float, metavar="F",
                     help="frequency (Hz) whose half period times t1h (links)")
    swp.add_argument("--profile", required=True, help='e.g. "[*,0,T,2]" (T is varied)')
    swp.add_argument("--vary", required=True, help="NAME=START:STOP:N, N values of the T "
                     "time, both ends included; START and STOP in s or as multiples of a "
                     "half period, e.g. t_dec=0.1:2:100 or t_dec=0.5t1h:4t1h:50")
    swp.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    swp.add_argument("--output", default=None, help="output name (default: the last)")
    swp.add_argument("--input", default=None, help="the input moved (required for a beam)")
    swp.add_argument("--csv", metavar="FILE", help="write the spectrum as CSV")
    swp.add_argument("--plot", metavar="FILE", help="write the spectrum as PNG")
    swp.add_argument("--json", action="store_true", help="print JSON")
    parallel_options(swp, "chunks of cases")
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
    fmap.add_argument("--json", action="store_true", help=_JSON_HELP)
    parallel_options(fmap, "chunks of poses")
    fmap.set_defaults(run=_cmd_map)

    step = sub.add_parser("step", help="unit-step response of the PID loop on a chain",
                          description="PID on a weighted feedback of the coordinates, output "
                          "the base motion; analytic (python-control) or Newmark with the PID "
                          "inside the time stepping.")
    step.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    step.add_argument("--pid", metavar="KP,KI,KD", required=True,
                      help="PID gains Kp, Ki, Kd on the base displacement (m/m, 1/s, s)")
    step.add_argument("--feedback", default="average", help="average | last | W1,W2,...")
    step.add_argument("--method", default="analytic", choices=["analytic", "newmark"],
                      help="analytic (python-control) or newmark (PID in the time step)")
    step.add_argument("--t-end", type=float, default=60.0, help="simulated time, s (60)")
    step.add_argument("--dt", type=float, default=None, help="Newmark step, s (1e-3)")
    step.add_argument("--thesis-conventions", action="store_true",
                      help="the thesis' definitions: final value = mean of the last 5 s, "
                      "overshoot relative to the unit step, RMS over the run")
    step.add_argument("--thesis-variant", action="store_true",
                      help="Newmark load u = [k1 z, 0, ...] without c1 z' (as the thesis)")
    step.add_argument("--json", action="store_true", help=_JSON_HELP)
    step.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    step.add_argument("--csv", metavar="FILE",
                      help="write the response as CSV: t_s and the output (x4_m)")
    step.set_defaults(run=_cmd_step)

    tune = sub.add_parser("tune", help="optimal PID gains (CasADi/IPOPT, multi-start)",
                          description="PID gains Kp, Ki, Kd >= 0 that minimise ITAE, or the "
                          "settling time under an overshoot limit, subject to stability.")
    tune.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    tune.add_argument("--criterion", default="itae", choices=["itae", "settling"],
                      help="minimise ITAE, or the settling time (itae)")
    tune.add_argument("--max-overshoot", type=float, default=None, metavar="PCT",
                      help="overshoot limit, %% of the final value (settling)")
    tune.add_argument("--feedback", default="average",
                      help="sensed signal: average | last | W1,W2,... (average)")
    tune.add_argument("--json", action="store_true", help=_JSON_HELP)
    parallel_options(tune, "starts")
    tune.set_defaults(run=_cmd_tune)

    def beam_options(command) -> None:
        command.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
        command.add_argument("--pid", metavar="KP,KI,KD", required=True,
                             help="PID gains Kp, Ki, Kd on the tip displacement "
                             "(N/m, N/(m s), N s/m)")
        command.add_argument("--method", default="newmark", choices=["newmark", "exact"],
                             help="newmark (the thesis' scheme) or exact (zero-order hold)")
        command.add_argument("--modes", type=int, default=None,
                             help="modal truncation: keep this many bending modes "
                             "(default all: the full FE model)")
        command.add_argument("--dt", type=float, default=0.02,
                             help="control period: the PID's sample step and the Newmark "
                             "step, s (0.02, the thesis' reading: 1/(20 x 2.5 Hz))")
        command.add_argument("--gamma", type=float, default=None,
                             help="Newmark amplitude decay, 0...1 (0; the thesis' reading: "
                             "0.0185)")
        command.add_argument("--t-end", type=float, default=3.0, help="run length, s (3)")
        command.add_argument("--load", default="consistent", choices=["consistent", "node"],
                             help="force at Lc: consistent nodal load, or the nearest node")
        command.add_argument("--damping-ratio", type=float, default=None,
                             help="modal damping ratio added to every mode (default none: "
                             "the model's own damping)")
        command.add_argument("--json", action="store_true", help=_JSON_HELP)

    imp = sub.add_parser("impulse", help="tip impulse of a beam under PID control at Lc",
                         description="A 1 N tip force for one sample, then a PID on the tip "
                         "displacement (reference 0) sets a transverse force at Lc.")
    beam_options(imp)
    imp.add_argument("--at", type=float, required=True, help="control position Lc, m")
    imp.add_argument("--plot", metavar="FILE", help="write a PNG, control off and on")
    imp.add_argument("--csv", metavar="FILE", help="write the controlled run as CSV: t_s, "
                     "y_tip_m, u_N (the control force)")
    imp.set_defaults(run=_cmd_impulse)

    plc = sub.add_parser("place", help="sweep the control-force position along a beam",
                         description="Settling time, RMS and stability for every Lc.")
    beam_options(plc)
    plc.add_argument("--range", required=True, help="START:STOP:N in m, e.g. 0.001:0.504:504")
    plc.add_argument("--csv", metavar="FILE", help="write one row per Lc as CSV")
    plc.add_argument("--plot", metavar="FILE", help="plot settling time and RMS against Lc")
    parallel_options(plc, "chunks of positions")
    plc.set_defaults(run=_cmd_place)

    ctl = sub.add_parser("control", help="P control after the move of a rotating link",
                         description="A P controller on the average transverse velocity of "
                         "the link, switched on at t_m, acting on the motor. The default "
                         "actuator is a servo in velocity mode (a velocity source).")
    ctl.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    ctl.add_argument("--pid", required=True, metavar="KP[,0,0]",
                     help="the P gain, rad/m (the controller after the move is "
                     "proportional: KP, or KP,0,0 as on the other controller commands)")
    ctl.add_argument("--angle", type=float, required=True, help="joint rotation, degrees")
    ctl.add_argument("--profile", required=True, help='thesis notation, e.g. "[*,0,t1h,1]"')
    ctl.add_argument("--actuator", default="velocity",
                     choices=["velocity", "velocity_loop", "acceleration"],
                     help="the motor as a velocity source, a velocity loop of finite "
                     "bandwidth, or an acceleration source (velocity)")
    ctl.add_argument("--sensing", default="absolute", choices=["absolute", "relative"],
                     help="sense the absolute or the relative transverse velocity (absolute)")
    ctl.add_argument("--sign", default="negative", choices=["negative", "positive"],
                     help="u = -Kp s (negative) or +Kp s")
    ctl.add_argument("--bandwidth", type=float, default=100.0,
                     help="velocity-loop bandwidth, Hz (100; --actuator velocity_loop)")
    ctl.add_argument("--k", type=float, default=1.0,
                     help="acceleration gain, 1/s (1; --actuator acceleration; the thesis' "
                     "fitted reading is 0.1566 with --sensing relative --sign positive)")
    ctl.add_argument("--timing-frequency", type=float, metavar="F",
                     help="frequency that times t_jh, Hz (default the model's f1)")
    ctl.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    ctl.add_argument("--json", action="store_true", help=_JSON_HELP)
    ctl.set_defaults(run=_cmd_control)

    lam = sub.add_parser("laminate", help="classical lamination theory of a ply stack",
                         description="A, B, D matrices and the narrow-beam and plate "
                         "bending stiffnesses of a laminate ([laminate] or [link.laminate]).")
    lam.add_argument("file", metavar="FILE", help="TOML file or built-in link model")
    lam.add_argument("--json", action="store_true", help=_JSON_HELP)
    lam.set_defaults(run=_cmd_laminate)

    cal = sub.add_parser("calibrate", help="fit one parameter to a measured frequency",
                         description="Find the value of one scalar parameter (e.g. "
                         "youngs_modulus) that gives a measured natural frequency.")
    cal.add_argument("model", metavar="MODEL", help=_MODEL_HELP)
    cal.add_argument("--parameter", required=True,
                     help="the scalar model key to fit, e.g. youngs_modulus or joint_stiffness")
    cal.add_argument("--frequency", type=float, required=True, help="measured, Hz")
    cal.add_argument("--mode", type=int, default=1, help="1-based mode number (1)")
    cal.add_argument("--json", action="store_true", help=_JSON_HELP)
    cal.set_defaults(run=_cmd_calibrate)

    rep = sub.add_parser("reproduce", help="a thesis result: published vs computed",
                         description="Reproduce a thesis table, figure or equation. "
                         "ID is one of `resvib reproduce list`, or all.")
    rep.add_argument("id", metavar="ID", help="reproduction ID, 'list' or 'all'")
    parallel_options(rep, "reproductions")
    rep.add_argument("--json", action="store_true", help="print JSON")
    rep.add_argument("--out", metavar="DIR", help="write Markdown, CSV and PNG files here "
                     "(all or nothing; results already in DIR are kept)")
    rep.set_defaults(run=_cmd_reproduce)
    _add_design_commands(sub)
    for command in sub.choices.values():
        command.add_argument("--quiet", action="store_true",
                             help="no progress on stderr (bars are drawn only on a terminal)")
        command.set_defaults(option_names={  # dest -> what the user types, for the errors
            action.dest: action.option_strings[-1] if action.option_strings
            else action.metavar or action.dest.upper()
            for action in command._actions if action.dest != "help"})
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
    previous = on_sigterm()
    args = None
    try:
        args = build_parser().parse_args(argv)
        quiet = getattr(args, "quiet", False)
        configure(bar=sys.stderr.isatty() and not quiet, lines=not quiet)
        _check_outputs(args)
        with Outputs() as outputs, warnings.catch_warnings():  # files renamed in at the end
            warnings.showwarning = _show_warning
            args.outputs = outputs
            return args.run(args)
    except ResvibError as exc:
        print(f"resvib: error: {_user_terms(str(exc), args)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `resvib ... | head`
        return 0
    except OSError as exc:
        print(f"resvib: error: {os_error(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM as Terminated: one line
        return interrupted(exc)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A ResvibWarning as one line on stderr; other warnings as Python prints them."""
    if issubclass(category, ResvibWarning):
        print(f"resvib: warning: {message}", file=sys.stderr)
    else:
        print(warnings.formatwarning(message, category, filename, lineno, line),
              file=sys.stderr, end="")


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
