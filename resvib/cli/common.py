"""What every command shares: the parser, the option values as read, the JSON and the text.

An error of the library names the option the user typed (:func:`user_terms`); ``--json`` prints
one document that starts with the command's ``inputs`` (:func:`print_json`), each input
once; a result without ``--json`` prints itself (:func:`report`). Only the standard
library and resvib's import-light modules are imported here: NumPy is imported by the
functions that use it, so that ``resvib --version`` and ``--help`` start without it.
"""

from __future__ import annotations

import json
import math
import re
import sys

from ..errors import ResvibError, check_finite

__all__ = ["ECHO", "JSON_HELP", "MODEL_HELP", "degrees", "executor", "gains",
           "gamma", "inputs", "numbers", "parallel_options", "print_json",
           "proportional_gain", "report", "user_terms", "write_history"]

#: The help of every MODEL argument.
MODEL_HELP = "a TOML model file or a built-in model name (see: resvib models)"
#: The help of most ``--json`` options.
JSON_HELP = "print JSON (SI units; the README lists each command's keys)"


def parallel_options(command, what: str) -> None:
    """``--workers N`` and ``--scheduler ADDRESS``: where the command's work runs.

    Parameters
    ----------
    command : argparse.ArgumentParser
        The command's parser.
    what : str
        What is computed in parallel, for the help (e.g. "chunks of cases").
    """
    command.add_argument("--workers", type=int, metavar="N", default=None,
                         help=f"compute the {what} in N local processes (1: serially, the "
                         "default); the numbers are those of the serial run")
    command.add_argument("--scheduler", metavar="ADDRESS", default=None,
                         help=f"compute the {what} on a dask.distributed cluster, e.g. "
                         'tcp://127.0.0.1:8786 (pip install "resvib[dask]")')


def executor(args):
    """The executor of ``--workers`` / ``--scheduler`` (a context; None: serial).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    contextlib.AbstractContextManager
        See :func:`resvib.parallel.executor`.
    """
    from ..parallel import executor as make

    return make(getattr(args, "workers", None), getattr(args, "scheduler", None))


# ------------------------------------------------------------------ option values
def numbers(text: str, option: str) -> list[float]:
    """A comma list of finite numbers (``0.5,1,2``), in the option's unit.

    Parameters
    ----------
    text : str
        As typed.
    option : str
        The option, for the message (``--frequencies``).

    Returns
    -------
    list of float
        In the unit of the option.
    """
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ResvibError(f"{option} = {text!r}: must be numbers separated by commas") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise ResvibError(f"{option} = {text!r}: must be finite numbers")
    return values


def degrees(text: str, option: str) -> list[float]:
    """A comma list of angles in degrees as given (``60,30,50``).

    Parameters
    ----------
    text : str
        As typed.
    option : str
        The option, for the message.

    Returns
    -------
    list of float
        deg.
    """
    try:
        return [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ResvibError(f"{option} = {text!r}: must be angles in degrees, "
                          "e.g. 60,30,50") from None


def gains(text: str):
    """``--pid KP,KI,KD`` as the library's PID law.

    Parameters
    ----------
    text : str
        As typed.

    Returns
    -------
    resvib.control.PID
        The gains in the units of the loop.
    """
    from ..control import as_pid

    try:
        return as_pid(text)
    except ResvibError:
        raise ResvibError(f"--pid = {text!r}: must be three numbers KP,KI,KD") from None


def proportional_gain(text: str) -> float:
    """``--pid`` of a P controller: one gain KP, or KP,0,0 (KI and KD must be zero).

    Parameters
    ----------
    text : str
        As typed.

    Returns
    -------
    float
        KP, in the units of the loop.
    """
    if "," not in text:
        return check_finite("--pid", numbers(text, "--pid")[0])
    kp, ki, kd = gains(text).gains
    if ki or kd:
        raise ResvibError(f"--pid = {text!r}: the control after the move is proportional "
                          "only; give KP, or KP,0,0")
    return kp


def gamma(value: float) -> float:
    """Newmark's amplitude decay factor: gamma >= 0 keeps the scheme unconditionally stable.

    Parameters
    ----------
    value : float
        ``--gamma``, dimensionless.

    Returns
    -------
    float
        In [0, 1], dimensionless.
    """
    number = check_finite("--gamma", value)
    if not 0.0 <= number <= 1.0:
        raise ResvibError(f"--gamma = {value!r}: must be in [0, 1] (gamma >= 0 keeps Newmark "
                          "unconditionally stable: delta = 1/2 + gamma, beta = (1 + gamma)^2/4)")
    return number


# ------------------------------------------------------------------ errors in user terms
#: A library parameter -> the options (their argparse dests) that give it, where the names
#: differ: an error names what the user typed (:func:`user_terms` translates the leading
#: parameter of every error message, in one place), e.g. ``a_max = -1`` -> ``--amax = -1``.
_PARAMETER_OPTIONS = {
    "text": ("profile",), "a_max": ("amax",), "v_max": ("vmax",),
    "frequency_hz": ("frequency",), "damping_ratio": ("damping",), "t_res": ("residual",),
    "bandwidth_hz": ("bandwidth",), "positions": ("range",), "travel": ("distance", "angle"),
    "gains": ("pid",), "law": ("pid",), "mode": ("target_modes",), "sensor": ("feedback",),
    "values": ("vary",), "acceleration_gain": ("k",),
}
_LEAD = re.compile(r"(?P<name>[A-Za-z_]\w*)(?:\[(?P<index>\d+)\])?(?P<rest> = |: )")


def user_terms(message: str, args) -> str:
    """An error message naming the option the user typed instead of the library's parameter.

    ``a_max = -0.2: ...`` -> ``--amax = -0.2: ...``, ``positions[5] = 0.6`` -> ``--range
    value 6 = 0.6`` (messages that already name an option, a file or a key of a model
    file are left as they are).

    Parameters
    ----------
    message : str
        The library's message.
    args : argparse.Namespace or None
        The parsed command line (None before it is parsed).

    Returns
    -------
    str
    """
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


# ------------------------------------------------------------------ output
#: CLI option -> (JSON key, conversion): the inputs every ``--json`` echoes, in the units
#: of the JSON rule (SI bare, other units suffixed; angles stay the degrees given)
ECHO = {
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
    "frequencies": ("frequencies_hz", "numbers"),
    "recording": ("recording", str), "t_move": ("t_move", float),
    "t_start": ("t_start", float), "window": ("window", float), "rest": ("rest", float),
    "channel": ("channel", str), "units": ("units", str), "uniformity": ("uniformity", float),
    "resample": ("resample", bool), "baseline": ("baseline", str),
    "baseline_t_move": ("baseline_t_move", float),
    "baseline_t_start": ("baseline_t_start", float),
}


def inputs(args) -> dict:
    """The command's inputs as given: the ``inputs`` of every ``--json``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    dict
        ``command`` and the JSON key of every option given (:data:`ECHO`), in the units
        of the JSON rule.
    """
    out = {"command": args.command}
    for option, (key, kind) in ECHO.items():
        value = getattr(args, option, None)
        if value is None or value is False:
            continue
        if kind == "degrees":
            value = degrees(value, option)
        elif kind == "numbers":
            value = numbers(value, f"--{option}")
        elif kind == "gains":
            value = (list(gains(value).gains) if "," in value  # a P controller: KP
                     else [proportional_gain(value), 0.0, 0.0])
        elif kind is list:
            value = list(value)
        elif isinstance(value, list):  # a repeated option: each value converted
            value = [kind(v) for v in value]
        else:
            value = kind(value)
        out[key] = value
    return out


def print_json(data, args=None, computed: tuple[str, ...] = ()) -> None:
    """Print a result as JSON, with the command's inputs first (a result file stands alone).

    Each input is echoed once: a top-level key of ``data`` that ``inputs`` holds is left
    out (the result's own copy of what was given), unless it is in ``computed`` (a
    quantity of the result that shares its name with an input, e.g. the frequency a
    calibration reaches).

    Parameters
    ----------
    data : dict or list
        The result (a list goes under ``results``).
    args : argparse.Namespace, optional
        The parsed command line (None: print ``data`` alone).
    computed : tuple of str
        Keys of ``data`` kept although ``inputs`` has them.
    """
    if args is not None:
        given = inputs(args)
        if not isinstance(data, dict):
            data = {"results": data}
        data = {"inputs": given} | {key: value for key, value in data.items()
                                    if key not in given or key in computed}
    _check_finite_result(data)
    print(json.dumps(data, indent=2, allow_nan=False, default=_json_default))


def report(args, result, data=None, computed: tuple[str, ...] = ()) -> int:
    """Print a command's result: its JSON with ``--json``, else the result's text.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    result : object
        The result (printed as ``str(result)`` without ``--json``).
    data : dict, optional
        What ``--json`` prints (default ``result.to_dict()``).
    computed : tuple of str
        See :func:`print_json`.

    Returns
    -------
    int
        The exit status, 0.
    """
    if args.json:
        print_json(result.to_dict() if data is None else data, args, computed)
    else:
        print(result)
    return 0


def write_history(args, result) -> None:
    """``--csv FILE``: the result's time history (``t_s`` and each column with its unit).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (its ``outputs`` stage the file).
    result : object
        A result with ``history()`` (header, rows).
    """
    if getattr(args, "csv", None):
        from ..files import csv_text

        args.outputs.write_text(args.csv, csv_text(*result.history()))


def _check_finite_result(data, key: str = "result") -> None:
    """A non-finite number in a result is an error naming it, never JSON ``NaN``."""
    if isinstance(data, dict):
        for name, value in data.items():
            _check_finite_result(value, f"{key}.{name}" if key != "result" else str(name))
    elif isinstance(data, (list, tuple)):
        for i, value in enumerate(data):
            _check_finite_result(value, f"{key}[{i}]")
    elif isinstance(data, float) or _is_numpy_float(data):
        if not math.isfinite(data):
            raise ResvibError(f"the computed {key} is {data}: not a finite number (an "
                              "unstable integration or a degenerate model; check the step "
                              "and the model)")


def _is_numpy_float(value) -> bool:
    numpy = sys.modules.get("numpy")  # without NumPy loaded no value is a NumPy float
    return numpy is not None and isinstance(value, numpy.floating)


def _json_default(value):
    numpy = sys.modules.get("numpy")
    if numpy is not None and isinstance(value, numpy.generic):
        return value.item()
    raise TypeError(f"cannot serialise {type(value).__name__}")
