"""The commands that move a model: ``move``, ``sweep`` and ``map``.

Each parses its options, calls :mod:`resvib.design` (a frame's pose-updated move is
:func:`resvib.design.pose_updated_move`) and prints the result; a frame moves on its motion
setup at the stop pose (:func:`resvib.cli.travel.subject`).
"""

from __future__ import annotations

import dataclasses

from ..errors import ResvibError, check_count, check_positive
from ..names import POSE_MODELS, SOLVER_METHODS
from .common import (
    JSON_HELP,
    MODEL_HELP,
    executor,
    gamma,
    parallel_options,
    print_json,
    report,
    write_history,
)
from .travel import angles, is_frame, subject, travel

__all__ = ["STREAM_CASES", "add_commands"]

#: A sweep of more cases than this with ``--csv`` is streamed to the file by the chunk
#: (bounded memory) and summarised on stdout instead of printed.
STREAM_CASES = 100_000


def _cmd_move(args) -> int:
    from ..design import move
    from ..io import load_system

    model = load_system(args.model)
    if args.pose_model is not None and not is_frame(model):
        raise ResvibError("--pose-model: only for [frame] models (joint angles)")
    profile = args.profile
    if args.profile_file is not None:
        profile = _profile_file(model, args)
    if args.pose_model in ("updated", "updated-full"):
        if args.profile_file is not None:
            raise ResvibError("--profile-file: the pose-updated move takes --profile (a "
                              "notation)")
        return _pose_updated_move(model, args)
    distance, stop = travel(model, args)
    if args.gamma is not None and args.method != "newmark":
        raise ResvibError(f"--gamma: only for --method newmark (got --method {args.method})")
    if args.dt is not None and args.method == "exact" and not (args.plot or args.csv):
        raise ResvibError("--dt: the exact method needs no step; --dt sets the grid of a "
                          "time-stepping method or of the --plot/--csv history")
    options = {"gamma": gamma(args.gamma)} if args.gamma is not None else {}
    dt = check_positive("--dt", args.dt) if args.dt is not None else 1e-3
    t_res = check_positive("--residual", args.residual)
    moved, timing = subject(model, stop, args.timing_frequency)
    result = move(moved, distance, profile, t_res=t_res, method=args.method, dt=dt,
                  input=args.input, output=args.output, timing_frequency=timing,
                  history=bool(args.plot or args.csv), **options)
    write_history(args, result)
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    return report(args, result, result.to_dict() | ({"pose_model": "frozen"} if args.to else {}))


def _profile_file(model, args):
    """``--profile-file FILE``: the move it rebuilds; its travel fills --distance/--angle."""
    import math

    from ..design.exporters import read_move

    profile, inputs, _ = read_move(args.profile_file)
    if not is_frame(model) and args.distance is None and args.angle is None:
        from ..design import motion_setup

        if motion_setup(model, input=args.input).rotational:
            args.angle = math.degrees(inputs[0][1])
        else:
            args.distance = inputs[0][1]
    return profile


def _pose_updated_move(frame, args) -> int:
    """``move --pose-model updated``: the frame carried along the joint path, time-stepped."""
    from ..design import pose_updated_move

    distance, stop = travel(frame, args)
    if args.method != "exact" or args.gamma is not None:
        raise ResvibError("--method/--gamma: the pose-updated solution is its own Newmark "
                          "(average acceleration, split at the profile breaks); give --dt")
    result = pose_updated_move(frame, stop - distance, stop, args.profile,
                               t_res=check_positive("--residual", args.residual),
                               dt=check_positive("--dt", args.dt) if args.dt is not None
                               else 0.0025,
                               solution="full" if args.pose_model == "updated-full"
                               else "reduced")
    write_history(args, result)
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    return report(args, result, result.to_dict(timings=args.timings)
                  | {"pose_model": args.pose_model})


def _cmd_sweep(args) -> int:
    from ..design import motion_setup, sweep, sweep_to_file
    from ..files import csv_text
    from ..io import load_system
    from ..notation import parse_range_spec

    model = load_system(args.model)
    distance, stop = travel(model, args)
    moved, timing = subject(model, stop, args.timing_frequency)
    # the setup first: its half periods give the <k>t<j>h ends of --vary (0.5t1h:4t1h:50)
    setup = motion_setup(moved, input=args.input, output=args.output, timing_frequency=timing)
    parameter, grid = parse_range_spec(args.vary, setup.half_periods)
    residual = check_positive("--residual", args.residual)
    if args.csv and grid.count > STREAM_CASES:
        if args.plot:
            raise ResvibError(f"--plot: a sweep of {grid.count} cases (more than "
                              f"{STREAM_CASES}) is streamed to --csv, not plotted; plot a "
                              "coarser --vary")
        with executor(args) as pool:
            streamed = sweep_to_file(setup, distance, args.profile, parameter, grid,
                                     args.outputs.stage(args.csv), residual, executor=pool)
        streamed = dataclasses.replace(streamed, path=str(args.csv))
        return report(args, streamed, streamed.to_dict(timings=args.timings))
    with executor(args) as pool:
        result = sweep(setup, distance, args.profile, parameter, grid.values(), residual,
                       executor=pool)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.rows()))
    if args.plot:
        from ..plot import plot_spectrum

        plot_spectrum(args.outputs.stage(args.plot), [result], [args.profile],
                      float(result.setup.half_periods[0]), f"residual RMS versus {parameter}")
    return report(args, result)


def _cmd_map(args) -> int:
    import numpy as np

    from ..design import frequency_map
    from ..files import csv_text
    from ..io import load_system
    from ..notation import parse_grid

    system = load_system(args.model)
    if not is_frame(system):
        raise ResvibError(f"MODEL = {args.model!r}: map needs a [frame] model (joint angles)")
    pose = angles(args.pose, "--pose", system)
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
    with executor(args) as pool:
        result = frequency_map(system, pose, joints, count, executor=pool)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.rows()))
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    if args.json:
        print_json(result.to_dict(), args, computed=("model", "joints"))
        return 0
    print(f"Natural frequencies of {system.name} over poses (Hz)")
    print(result)
    return 0


def _travel_options(command, frame_help: str) -> None:
    """MODEL, --distance, --angle, --from and --to of ``move`` and ``sweep``."""
    command.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    command.add_argument("--distance", type=float, help="travel d0, m (chains); for a beam's "
                         "force --input, the force's final value, N")
    command.add_argument("--angle", type=float, help="joint rotation, degrees (links)")
    command.add_argument("--from", dest="start", metavar="DEG,...", help=frame_help)


def add_commands(sub) -> None:
    """Add ``move``, ``sweep`` and ``map`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    move = sub.add_parser("move", help="residual vibration after one velocity-profile move",
                          description="Move the model's first input along a trapezoidal "
                          "profile and report the residual vibration of an output.")
    _travel_options(move, "start pose, joint angles in degrees ([frame] models; default 0)")
    move.add_argument("--to", metavar="DEG,...",
                      help="stop pose, degrees ([frame] models; the move is computed on the "
                      "frame frozen there, t1h from its f1)")
    move.add_argument("--timing-frequency", type=float, metavar="F",
                      help="frequency (Hz) whose half period times t1h (links; default "
                      "the model's f1)")
    shape = move.add_mutually_exclusive_group(required=True)
    shape.add_argument("--profile",
                       help='thesis notation [t_acc,t_con,t_dec,t_m], e.g. "[*,0,2t1h,2]"')
    shape.add_argument("--profile-file", metavar="FILE",
                       help="a move written by resvib design --export FILE.json (trapezoid, "
                       "S-curve or shaped, rebuilt exactly); its travel is used where "
                       "--distance/--angle is not given")
    move.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    move.add_argument("--method", default="exact", choices=SOLVER_METHODS,
                      help="exact (modal closed form), rk4, newmark or cvodes (exact)")
    move.add_argument("--dt", type=float, default=None, help="output/integration step, s (1e-3)")
    move.add_argument("--gamma", type=float, default=None,
                      help="Newmark amplitude decay factor, 0...1 (0; --method newmark only)")
    move.add_argument("--pose-model", choices=POSE_MODELS, default=None,
                      help="[frame] models: frozen (the stop pose's linear model, closed "
                      "form; the default), updated (matrices and the rigid-body loads "
                      "along the joint path, Newmark at --dt, default 0.0025 s, on a basis "
                      "over the path with its convergence checks) or updated-full (every "
                      "coordinate stepped, the matrices at every step)")
    move.add_argument("--input", default=None,
                      help="the input moved (default the model's own: a chain's base, a "
                      "link's joint; required for a beam, whose inputs are forces)")
    move.add_argument("--output", default=None, help="output name (default: the last)")
    move.add_argument("--json", action="store_true", help="print JSON (SI units)")
    move.add_argument("--timings", action="store_true",
                      help="add the wall-clock run times of a --pose-model updated move to "
                      "--json (elapsed_s; without it two runs print the same bytes)")
    move.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    move.add_argument("--csv", metavar="FILE", help="write the time history as CSV: t_s, "
                      "every output with its unit (x4_m, ...), the judged output's "
                      "absolute acceleration (x4_acc_m_s2)")
    move.set_defaults(run=_cmd_move)

    swp = sub.add_parser("sweep", help="residual RMS versus one profile time (a spectrum)",
                         description="Vary one profile time (marked T in --profile) and "
                         "compute the residual RMS of every case in closed form.")
    _travel_options(swp, "start pose, degrees ([frame] models)")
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
    swp.add_argument("--timings", action="store_true",
                     help="add the wall-clock run time of a streamed sweep to --json "
                     "(seconds; without it two runs print the same bytes)")
    parallel_options(swp, "chunks of cases")
    swp.set_defaults(run=_cmd_sweep)

    fmap = sub.add_parser("map", help="natural frequencies of a frame over poses",
                          description="f1 (and more with --count) of a [frame] model over a "
                          "grid of one or two joint angles; the other joints keep --pose.")
    fmap.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    fmap.add_argument("--pose", metavar="DEG,...", help="angles of all joints, degrees "
                      "(default 0); the varied joints' entries are replaced")
    fmap.add_argument("--joint", action="append", required=True, metavar="J=START:STOP:N",
                      help="vary joint J (1-based) over N angles, degrees; once or twice")
    fmap.add_argument("--count", type=int, default=1, help="frequencies per pose (1)")
    fmap.add_argument("--csv", metavar="FILE", help="write the map as CSV")
    fmap.add_argument("--plot", metavar="FILE", help="write f1 as PNG")
    fmap.add_argument("--json", action="store_true", help=JSON_HELP)
    parallel_options(fmap, "chunks of poses")
    fmap.set_defaults(run=_cmd_map)
