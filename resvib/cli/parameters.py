"""The commands about a model's parameters: ``laminate`` and ``calibrate``.

``laminate`` prints the classical-lamination stiffnesses of a ply stack, ``calibrate``
fits parameters of a model to measured modes: one scalar parameter to one frequency
(Brent's method, as before), or several keys of the model file (``--parameter KEY[=LO:HI]``,
repeated) to several frequencies (``--frequency [MODE:]F[d]``, repeated) and shapes
(``--shape MODE:V1,V2,...``) by bounded least squares, with its conditioning. Each parses
its options, calls the library and prints the result.
"""

from __future__ import annotations

import re

from ..errors import ResvibError, check_count, check_positive
from .common import JSON_HELP, MODEL_HELP, numbers, print_json, report

__all__ = ["add_commands"]

#: The unit of each laminate figure in the text table.
_LAMINATE_UNITS = {"thickness": "m", "density": "kg/m^3", "extensional_stiffness": "N/m",
                   "coupling_stiffness": "N", "bending_stiffness": "N m",
                   "bending_stiffness_per_width": "N m", "effective_modulus": "Pa"}


def _cmd_laminate(args) -> int:
    from ..io import laminate_from_document, parse_document, resolve_model

    label, text = resolve_model(args.file)
    data = laminate_from_document(parse_document(text, label), label).to_dict()
    if args.json:
        print_json(data, args)
        return 0
    from ..text import fields

    plies = data.pop("plies")
    angles = ", ".join(f"{p['angle_deg']:g}" for p in plies)
    print(f"laminate of {len(plies)} plies at {angles} deg (bottom to top)")
    print(fields((key, value, _LAMINATE_UNITS.get(key, "")) for key, value in data.items()))
    return 0


_FREQUENCY = re.compile(r"\s*(?:(?P<mode>\d+)\s*:)?\s*(?P<value>[^:d]+?)\s*(?P<damped>d)?\s*$")


def _frequencies(texts: list[str], mode: int | None) -> list:
    """``--frequency [MODE:]F[d]`` as targets: the i-th without MODE is mode i (or --mode
    with one), ``d`` marks a damped frequency."""
    from ..calibrate import ModeTarget

    out = []
    for i, text in enumerate(texts):
        match = _FREQUENCY.match(text)
        if match is None:
            raise ResvibError(f"--frequency = {text!r}: must be [MODE:]F[d], e.g. 9.03d (a "
                              "damped f1) or 3:43.68 (mode 3, undamped), Hz")
        try:
            value = float(match["value"])
        except ValueError:
            raise ResvibError(f"--frequency = {text!r}: F must be a number of Hz") from None
        number = int(match["mode"]) if match["mode"] else (mode or 1) if len(texts) == 1 \
            else i + 1
        if match["mode"] and mode is not None:
            raise ResvibError(f"--frequency = {text!r}: give the mode in --frequency or in "
                              "--mode, not both")
        out.append(ModeTarget(check_count("--frequency mode", number),
                              check_positive(f"--frequency = {text!r}: F", value),
                              damped=bool(match["damped"])))
    return out


def _shapes(texts: list[str], targets: list) -> list:
    """``--shape MODE:V1,V2,...``: the measured shape of a target's mode, at the model's
    outputs."""
    import dataclasses

    by_mode = {t.mode: i for i, t in enumerate(targets)}
    for text in texts:
        mode, _, values = text.partition(":")
        if not mode.strip().isdigit() or int(mode) not in by_mode:
            raise ResvibError(f"--shape = {text!r}: must be MODE:V1,V2,... for a mode given by "
                              f"--frequency ({', '.join(map(str, by_mode))})")
        i = by_mode[int(mode)]
        targets[i] = dataclasses.replace(targets[i], shape=tuple(numbers(values, "--shape")))
    return targets


def _parameters(texts: list[str]) -> tuple[list[str], dict]:
    """``--parameter KEY[=LO:HI]`` as keys and bounds (SI)."""
    keys, bounds = [], {}
    for text in texts:
        key, _, rng = text.partition("=")
        key = key.strip()
        if key in keys:
            raise ResvibError(f"--parameter = {text!r}: {key!r} is given twice")
        keys.append(key)
        if rng:
            parts = rng.split(":")
            try:
                lo, hi = (float(v) for v in parts)
            except ValueError:
                raise ResvibError(f"--parameter = {text!r}: bounds must be LO:HI in the key's "
                                  "SI unit, e.g. joints[1].stiffness=1e3:1e6") from None
            if not 0 < lo <= hi:
                raise ResvibError(f"--parameter = {text!r}: bounds must be 0 < LO <= HI")
            bounds[key] = (lo, hi)
    return keys, bounds


def _one_parameter(args) -> bool:
    """The calibration of before: one field of the system against one undamped frequency."""
    return (len(args.parameter) == 1 and len(args.frequency) == 1 and not args.shape
            and args.pose is None and re.fullmatch(r"[A-Za-z_]\w*", args.parameter[0])
            is not None and re.fullmatch(r"\s*[0-9.eE+-]+\s*", args.frequency[0]) is not None)


def _cmd_calibrate(args) -> int:
    from ..calibrate import calibrate_parameter
    from ..io import load_system

    if _one_parameter(args):
        args.parameter, args.frequency = args.parameter[0], float(args.frequency[0])
        args.mode = 1 if args.mode is None else args.mode
        system = load_system(args.model)
        _, result = calibrate_parameter(system, args.parameter,
                                        check_positive("--frequency", args.frequency),
                                        check_count("--mode", args.mode))
        return report(args, result, computed=("frequency_hz",))
    return _calibrate_keys(args)


def _calibrate_keys(args) -> int:
    """Several keys of the model file against several measured modes."""
    import copy

    from ..calibrate import calibrate_model
    from ..io import get_key, read_document, set_key, system_from_table, system_table
    from .travel import angles, is_frame, is_modal

    targets = _shapes(args.shape or [], _frequencies(args.frequency, args.mode))
    keys, bounds = _parameters(args.parameter)
    label, document = read_document(args.model)
    kind, table = system_table(document, label)
    notes = []
    if kind == "link" and "calibrate_frequency" in table:
        table.pop("calibrate_frequency")
        notes.append(f"{label}: its calibrate_frequency is left out (the fit sets the "
                     "parameters)")
    initial = {key: get_key(document, key, kind) for key in keys}
    first = system_from_table(kind, table, label)
    if is_modal(first):
        raise ResvibError(f"MODEL = {args.model!r}: a [modal] model is its measured modes "
                          "already; calibrate a physical model to them")
    pose = angles(args.pose, "--pose", first)

    def build(values: dict):
        trial = copy.deepcopy(document)
        for key, value in values.items():
            set_key(trial, key, value, kind)
        system = system_from_table(kind, trial[kind], label)
        if is_frame(system):
            return system.linear_model(pose)
        bending = getattr(system, "bending_model", None)
        return bending() if bending is not None else system.linear_model()

    result = calibrate_model(build, initial, targets, bounds)
    args.frequency = None  # the targets are in the result, read as given
    if args.json:
        print_json(result.to_dict() | {"notes": notes}, args)
        return 0
    for note in notes:
        print(note)
    print(f"calibration of {label}" + (f" at the pose {args.pose} deg" if pose is not None
                                        else ""))
    print(result)
    return 0


def add_commands(sub) -> None:
    """Add ``laminate`` and ``calibrate`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    lam = sub.add_parser("laminate", help="classical lamination theory of a ply stack",
                         description="A, B, D matrices and the narrow-beam and plate "
                         "bending stiffnesses of a laminate ([laminate] or [link.laminate]).")
    lam.add_argument("file", metavar="FILE", help="TOML file or built-in link model")
    lam.add_argument("--json", action="store_true", help=JSON_HELP)
    lam.set_defaults(run=_cmd_laminate)

    cal = sub.add_parser("calibrate", help="fit parameters to measured frequencies and shapes",
                         description="Fit one scalar parameter (e.g. youngs_modulus) to a "
                         "measured natural frequency, or several numeric keys of the model "
                         "file to several measured modes by bounded least squares, with the "
                         "fit's residuals and conditioning (which parameters the data cannot "
                         "tell apart).")
    cal.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    cal.add_argument("--parameter", required=True, action="append", metavar="KEY[=LO:HI]",
                     help="a numeric key of the model file, dotted, arrays of tables indexed "
                     "from 0 (frame.joints[1].stiffness, link.laminate.ply.E1), optional "
                     "bounds in its SI unit; repeat for several (default bounds: 1/1000 to "
                     "1000 times the file's value)")
    cal.add_argument("--frequency", required=True, action="append", metavar="[MODE:]F[d]",
                     help="a measured frequency, Hz: d marks a damped one (a ring-down's "
                     "f_d), MODE its mode (default: the i-th --frequency is mode i); repeat")
    cal.add_argument("--shape", action="append", metavar="MODE:V1,V2,...", default=None,
                     help="a measured mode shape at the model's outputs, compared by MAC")
    cal.add_argument("--pose", default=None, metavar="DEG,...",
                     help="the pose of a [frame] model whose modes were measured, degrees")
    cal.add_argument("--mode", type=int, default=None,
                     help="the mode of a single --frequency (1)")
    cal.add_argument("--json", action="store_true", help=JSON_HELP)
    cal.set_defaults(run=_cmd_calibrate)
