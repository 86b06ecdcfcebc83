"""The motion-design commands: ``design``, ``shaper`` and ``robustness``.

``design`` designs a move per method under the drive's limits and judges each, ``shaper``
prints an input shaper's impulses, ``robustness`` the residual vibration of a move against
the error of the model's frequencies. Each parses its options, calls the design library
and prints the result; a frame is designed on its motion setup at the stop pose.
"""

from __future__ import annotations

import sys

from ..errors import ResvibError, check_positive
from ..names import DESIGN_METHODS, SHAPER_ALIASES, SHAPER_NAMES
from .common import MODEL_HELP, numbers, print_json, report
from .travel import subject, travel

__all__ = ["add_commands"]


def _moved(args, frame: bool = False):
    """(what the library moves, travel in SI): --distance, --angle, or --from/--to; with
    ``frame`` also the model and a frame's start and stop pose (rad, None otherwise)."""
    from ..io import load_system

    system = load_system(args.model)
    distance, stop = travel(system, args)
    if not frame:
        return subject(system, stop)[0], distance
    start = None if stop is None else stop - distance
    return subject(system, stop)[0], distance, system, start, stop


def _band(args, system, start, stop):
    """``--band FRACTION`` or ``--band path`` (the band f1 spans along a frame's path):
    (band, the PathBand or None)."""
    if args.band.strip().lower() == "path":
        if stop is None:
            raise ResvibError("--band path: the band f1 spans along a [frame] model's path; "
                              "give a frame with --from/--to, or a fraction")
        from ..design import path_band

        found = path_band(system, start, stop)
        return found.band, found
    try:
        band = float(args.band)
    except ValueError:
        raise ResvibError(f"--band = {args.band!r}: must be a fraction (0.1 = +-10 %) or "
                          "path") from None
    if not 0 < band < 1:
        raise ResvibError(f"--band = {args.band!r}: must be in (0, 1) (a fraction) or path")
    return band, None


def _target_modes(text: str | None):
    if text is None:
        return None
    values = numbers(text, "--target-modes")
    if not all(v == int(v) for v in values):
        raise ResvibError(f"--target-modes = {text!r}: must be whole mode numbers, e.g. 1,2")
    return [int(v) for v in values]


def _check_export(args) -> None:
    """``--export FILE``: a known extension, never an input file, one row to write."""
    from pathlib import Path

    from ..design.exporters import EXPORT_FORMATS

    if args.export is None:
        if args.rate is not None:
            raise ResvibError("--rate: the servo rate of an --export setpoint table; give "
                              "--export FILE.csv or FILE.json")
        return
    target = Path(args.export)
    suffix = target.suffix.lower()
    if suffix not in EXPORT_FORMATS:
        raise ResvibError(f"--export = {args.export!r}: the extension names the format; use "
                          f"{', '.join(EXPORT_FORMATS)}")
    if target.exists() and Path(args.model).exists() and target.samefile(args.model):
        raise ResvibError(f"--export = {args.export!r}: is the model file; give another file")
    if args.rate is not None:
        if suffix not in (".csv", ".json"):
            raise ResvibError(f"--rate: only for a setpoint table (.csv, .json), not "
                              f"{suffix}")
        check_positive("--rate", args.rate)


def _export_method(args) -> str | None:
    """The row --export writes: the one --method names, else the default (None)."""
    from ..design.shapers import shaper_name

    names = [] if args.method == "all" else args.method.split(",")
    if len(names) != 1 or names[0] in DESIGN_METHODS:
        return names[0] if len(names) == 1 else None
    return shaper_name(names[0])


def _limit(text: str | None, option: str, count: int):
    """``--vmax 3`` or ``--vmax 3,3,4``: one value for every joint or one per joint."""
    if text is None:
        return None
    values = numbers(text, option)
    if len(values) not in (1, count):
        raise ResvibError(f"{option} = {text!r}: give one value for every joint or one per "
                          f"joint; the model moves {count} (count must equal the joints)")
    for value in values:
        check_positive(option, value)
    return values[0] if len(values) == 1 else tuple(values)


def _limits(args, distance):
    """The drive's limits from --vmax/--amax/--jerk, one per joint where given so."""
    import numpy as np

    from ..design import Limits
    from ..design.synchronised import SYNCHRONIZATIONS

    if args.sync not in SYNCHRONIZATIONS:
        raise ResvibError(f"--sync = {args.sync!r}: must be one of "
                          f"{', '.join(SYNCHRONIZATIONS)}")
    count = np.atleast_1d(distance).size
    values = {key: _limit(getattr(args, key), option, count) for key, option in (
        ("vmax", "--vmax"), ("amax", "--amax"), ("jerk", "--jerk"))}
    for key, value in values.items():  # the JSON echo: one number as given; a list per
        setattr(args, key, None if isinstance(value, tuple) else value)  # joint: the result's
    limits = Limits(values["vmax"], values["amax"], values["jerk"])
    if count == 1 and args.sync != "phase":
        raise ResvibError(f"--sync = {args.sync!r}: synchronises several joints; this model "
                          "moves one input")
    return limits


def _cmd_design(args) -> int:
    from ..design import design

    _check_export(args)
    system, distance, model, start, stop = _moved(args, frame=True)
    limits = _limits(args, distance)
    band, along = _band(args, model, start, stop)
    if args.pose_check and stop is None:
        raise ResvibError("--pose-check: steps the move on a [frame] model carried along its "
                          "path; give a frame with --from/--to")
    for option in ("max_residual", "max_time"):  # bad input, not a method "not available"
        if getattr(args, option) is not None:
            check_positive(f"--{option.replace('_', '-')}", getattr(args, option))
    methods = "all" if args.method == "all" else args.method.split(",")
    result = design(system, distance, limits, methods=methods,
                    target_modes=_target_modes(args.target_modes), robust=args.robust,
                    tolerance=args.tolerance, max_residual=args.max_residual,
                    max_time=args.max_time, t_res=args.residual, check=args.verify,
                    model_name=args.model, synchronization=args.sync, band=band)
    extra = {}
    if along is not None:
        extra["path_band"] = along.to_dict()
    if args.pose_check:
        from ..design import pose_updated_check
        from ..design.exporters import default_row

        row = default_row(result, _export_method(args))
        extra["pose_check"] = {"method": row.method, **pose_updated_check(
            model, start, stop, row.move if row.move is not None else row.profile,
            t_res=args.residual)}
    if args.csv:
        from ..files import csv_text

        args.outputs.write_text(args.csv, csv_text(*result.table()))
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    if args.export:
        from ..design.exporters import DEFAULT_RATE, default_row, export

        method = _export_method(args)
        export(result, args.export, method,
               DEFAULT_RATE if args.rate is None else args.rate, outputs=args.outputs)
        row = default_row(result, method)
        how = "" if method is not None else ", the recommended row,"
        print(f"exported the {row.method} row{how} to {args.export}", file=sys.stderr)
    if args.json:
        return report(args, result, result.to_dict() | extra)
    report(args, result)
    if along is not None:
        print(f"{along}; --band path: +-{100 * along.band:.1f} %")
    if "pose_check" in extra:
        check = extra["pose_check"]
        print(f"pose-updated check of the {check['method']} row (the frame carried along its "
              f"path, Newmark dt {check['dt']:g} s, {check['solution']}): residual RMS "
              f"{check['pose_updated_rms']:.4g}"
              f" against {check['frozen_rms']:.4g} frozen at the stop pose on the same grid "
              f"({check['ratio']:.3g}x)")
    return 0


def _model_mode(args) -> tuple[float, float]:
    """``shaper --model MODEL --mode J``: f_n (Hz) and zeta of the model's mode J (a [modal]
    model's from f and zeta alone: no gains are needed)."""
    from ..io import load_system
    from .travel import is_frame, is_modal

    if args.frequency is not None or args.damping is not None:
        raise ResvibError("--model: the mode's frequency and damping come from the model; "
                          "give either --model or --frequency/--damping")
    system = load_system(args.model)
    if is_frame(system):
        raise ResvibError(f"--model: the modes of the [frame] model {args.model!r} depend on "
                          "its pose; read them with resvib modes MODEL --pose DEG,... and "
                          "give --frequency and --damping")
    if is_modal(system):
        modes = system.modal_analysis()
    elif hasattr(system, "bending_model"):
        modes = system.modes()
    else:
        modes = system.linear_model().modes()
    count = modes.natural_frequencies_hz.size
    mode = 1 if args.mode is None else args.mode
    if isinstance(mode, bool) or not 1 <= mode <= count:
        raise ResvibError(f"--mode = {mode!r}: the model {args.model!r} has modes 1..{count}")
    return (float(modes.natural_frequencies_hz[mode - 1]),
            float(modes.damping_ratios[mode - 1]))


def _cmd_shaper(args) -> int:
    from ..design import shaper

    if args.model is not None:
        frequency, damping = _model_mode(args)
        args.frequency, args.damping = frequency, damping
    elif args.mode is not None:
        raise ResvibError("--mode: goes with --model")
    elif args.frequency is None:
        raise ResvibError("--frequency: required (the mode's undamped natural frequency, "
                          "Hz), or --model MODEL [--mode J]")
    if args.damping is None:
        args.damping = 0.0
    result = shaper(args.name, args.frequency, args.damping, args.tolerance)
    insensitivity = result.insensitivity(args.tolerance)
    if args.json:
        print_json(result.to_dict() | {"duration": result.duration,
                                       "insensitivity": insensitivity},
                   args, computed=("tolerance",))
        return 0
    if args.model is not None:
        print(f"mode {args.mode or 1} of {args.model}: f_n {args.frequency:.6g} Hz, "
              f"zeta {args.damping:.4g}")
    print(result)
    print(f"insensitivity width at V = {args.tolerance:g}: {insensitivity:.6g} of "
          "the design frequency")
    return 0


def _cmd_robustness(args) -> int:
    import math

    import numpy as np

    from ..design import motion_setup, robustness
    from ..notation import parse_grid

    system, distance = _moved(args)
    errors = parse_grid(args.errors, "--errors", "START:STOP:N, e.g. -0.3:0.3:61", minimum=2,
                        increasing=True)
    setup = motion_setup(system) if args.shaper is not None or args.json else None
    profile = args.profile
    if args.shaper is not None:
        from ..design import ModalResidual, shaper

        engine = ModalResidual(setup, distance)
        base, _ = engine.signal(profile)
        mode = 1 if args.mode is None else args.mode
        profile = shaper(args.shaper, engine.frequency_hz(mode), engine.damping_ratio(mode),
                         args.tolerance).shape(base)
    curve = robustness(system, distance, profile, errors, mode=args.mode, t_res=args.residual,
                       tolerance=args.tolerance,
                       label=args.profile + (f" * {args.shaper}" if args.shaper else ""))
    if args.csv:
        from ..files import csv_text

        args.outputs.write_text(args.csv, csv_text(*curve.table()))
    if args.plot:
        curve.plot(path=args.outputs.stage(args.plot))
    if args.json:
        values = list(np.atleast_1d(distance).astype(float))
        one = values if len(values) > 1 else values[0]
        moved = ({"angle": one, "angle_deg": [math.degrees(v) for v in values]
                  if len(values) > 1 else math.degrees(values[0])}
                 if setup.rotational else {"distance": one})
        print_json(curve.to_dict() | moved, args, computed=("errors",))
        return 0
    print(curve)
    return 0


def _shaper_choice(text: str) -> str:
    """A shaper name in any case or Klipper's spelling, as its SHAPERS key (argparse then
    checks the choice and lists them)."""
    key = text.strip().lower()
    return SHAPER_ALIASES.get(key, key)


_SHAPER_HELP = (" | ".join(SHAPER_NAMES)
                + f" (any case; also Klipper's {', '.join(SHAPER_ALIASES)})")


def _travel_options(command) -> None:
    """The model and its travel, the window and the tolerance of ``design`` and
    ``robustness``."""
    command.add_argument("model", metavar="MODEL", help=MODEL_HELP)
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


def add_commands(sub) -> None:
    """Add ``design``, ``shaper`` and ``robustness`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    des = sub.add_parser("design", help="a move per method: limits, residual, robustness",
                         description="Design a move under the drive's limits by every method "
                         "(rigid, thesis rule, zero-residual, shapers, optimal) and judge "
                         "each in closed form: residual RMS, worst within the frequency "
                         "band, insensitivity, added time; then Klipper's figures per row "
                         "(remaining vibration, smoothing, max accel) and the recommended "
                         "row for the goal (--max-residual, --max-time, default the "
                         "quietest row as short as the thesis rule), with the reason. "
                         "--method chooses what is computed, --export writes the row it "
                         "names or else the recommended one.")
    _travel_options(des)
    per_joint = ("; one value for every joint or one per joint, e.g. 3,3,4 ([frame] "
                 "models)")
    des.add_argument("--vmax", required=True, metavar="V[,V...]",
                     help="speed limit, m/s or rad/s" + per_joint)
    des.add_argument("--amax", required=True, metavar="A[,A...]",
                     help="acceleration limit, m/s^2 or rad/s^2" + per_joint)
    des.add_argument("--jerk", default=None, metavar="J[,J...]",
                     help="jerk limit, m/s^3 or rad/s^3 (S-curves; default none: "
                     "trapezoids)" + per_joint)
    des.add_argument("--sync", default="phase", metavar="time|phase|none",
                     help="how the joints of a [frame] model are synchronised: phase "
                     "(default) one timing for every joint, scaled to its travel; time "
                     "every joint its own profile, all ending together (Ruckig's default): "
                     "rigid is Ruckig's time-synchronised move and optimal the quietest "
                     "move of per-joint S-curves in its time (or --max-time); none every "
                     "joint its own shortest move for rigid")
    des.add_argument("--target-modes", default=None, metavar="1,2",
                     help="modes the shapers and the zero design cancel (default 1) and "
                     "whose residual the optimal design bounds (default all)")
    des.add_argument("--robust", type=float, default=None, metavar="DELTA",
                     help="frequency error the optimal design must tolerate, a fraction "
                     "(default 0.1)")
    des.add_argument("--method", default="all",
                     help=f"what is computed: {' | '.join(DESIGN_METHODS)} | all, any shaper "
                     f"({_SHAPER_HELP}), or a comma list such as all,mzv,3hump_ei (all: "
                     "the first eight). Shapers use the model's damping of each target "
                     "mode (Klipper's default is 0.1) and convolve one per --target-modes "
                     "mode. --export writes the one row named here; with several, the "
                     "recommended row. --max-residual/--max-time set the goal of the "
                     "optimal row and of the recommendation")
    des.add_argument("--max-residual", type=float, default=None, metavar="EPS",
                     help="optimal: the shortest move with residual RMS <= EPS (output "
                     "units) within +-DELTA; the recommendation: the shortest row whose "
                     "worst residual within the band is <= EPS. Default (neither option): "
                     "the quietest move (row) as short as the rule")
    des.add_argument("--max-time", type=float, default=None, metavar="T",
                     help="without --max-residual: the optimal move's longest t_m, s (the "
                     "rule's), and the recommendation: the quietest row with t_m <= T")
    des.add_argument("--band", default="0.1", metavar="FRACTION|path",
                     help="frequency error of every mode within which rms_worst is taken and "
                     "(without --robust) the optimal design is robust, a fraction (0.1); "
                     "path: the band f1 spans along a [frame] model's path from --from to "
                     "--to, relative to the frozen stop pose's f1 (reported)")
    des.add_argument("--pose-check", action="store_true",
                     help="[frame] models: step the row --export would write on the frame "
                     "carried along its path (pose-updated, every rigid-motion term) against "
                     "the frozen stop pose (the reduced solution: about a second)")
    des.add_argument("--verify", action="store_true",
                     help="re-simulate every move (sampled exact and Newmark)")
    des.add_argument("--json", action="store_true", help="print JSON (SI units)")
    des.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    des.add_argument("--plot", metavar="FILE",
                     help="write the velocities and robustness curves as PNG")
    des.add_argument("--export", metavar="FILE", default=None,
                     help="write one row for a controller, the format by the extension: "
                     ".csv/.json setpoint table at --rate (.json also rebuilds the move: "
                     "resvib move --profile-file), .cfg Klipper [input_shaper], .gcode "
                     "Marlin M593 (shaper rows). The row: the one --method names; with "
                     "several or all methods, the recommended row (see --max-residual, "
                     "--max-time)")
    des.add_argument("--rate", type=float, default=None, metavar="HZ",
                     help="servo rate of the --export setpoint table, Hz (1000)")
    des.set_defaults(run=_cmd_design)

    shp = sub.add_parser("shaper", help="input-shaper impulses for a mode",
                         description="Impulse times (s) and amplitudes of an input shaper "
                         "for a mode of frequency F and damping ratio Z.")
    shp.add_argument("name", metavar="NAME", choices=list(SHAPER_NAMES), type=_shaper_choice,
                     help=_SHAPER_HELP)
    shp.add_argument("--frequency", type=float, default=None,
                     help="the mode's undamped natural frequency, Hz")
    shp.add_argument("--damping", type=float, default=None, help="damping ratio (0)")
    shp.add_argument("--model", default=None, metavar="MODEL",
                     help=f"{MODEL_HELP}: its mode --mode gives the frequency and damping "
                     "(a [modal] model needs no gains for this)")
    shp.add_argument("--mode", type=int, default=None,
                     help="the model's mode (1-based, with --model; default 1)")
    shp.add_argument("--tolerance", type=float, default=0.05,
                     help="vibration tolerance V of the EI shapers and of the insensitivity "
                     "width, a fraction (0.05)")
    shp.add_argument("--json", action="store_true", help='print {"times", "amplitudes", ...}')
    shp.set_defaults(run=_cmd_shaper)

    rob = sub.add_parser("robustness", help="residual RMS against frequency error",
                         description="Residual RMS of a move against the error of the "
                         "model's frequencies (every mode, or --mode J alone), in closed "
                         "form.")
    _travel_options(rob)
    rob.add_argument("--profile", required=True,
                     help='thesis notation [t_acc,t_con,t_dec,t_m], e.g. "[*,0,2t1h,2]"')
    rob.add_argument("--errors", default="-0.3:0.3:61", metavar="START:STOP:N",
                     help="frequency errors, fractions (-0.3:0.3:61)")
    rob.add_argument("--mode", type=int, default=None,
                     help="only this mode's frequency is in error (default all modes)")
    rob.add_argument("--shaper", choices=list(SHAPER_NAMES), default=None,
                     type=_shaper_choice, metavar="NAME",
                     help=f"shape the profile for mode 1 (or --mode): {_SHAPER_HELP}")
    rob.add_argument("--json", action="store_true", help="print JSON")
    rob.add_argument("--csv", metavar="FILE", help="write the curve as CSV")
    rob.add_argument("--plot", metavar="FILE", help="write the curve as PNG")
    rob.set_defaults(run=_cmd_robustness)
