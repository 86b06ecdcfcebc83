"""The commands of measured machines: ``residual`` (and, beside it, ``identify``).

``residual`` reads a recording (:func:`resvib.measure.readers.read_recording`), measures
the residual RMS of one channel after a move and its reduction against a baseline
recording (:func:`resvib.measure.residual.measured_residual`) and prints the result.
"""

from __future__ import annotations

from .common import JSON_HELP, report, write_history

__all__ = ["add_commands"]

#: The help of ``--units``.
UNITS_HELP = ("units the file does not state: one for every channel (mm/s^2) or NAME=UNIT "
              "pairs (accel_x=g,time=s); a unit the file states is used, never guessed")


def _read(args, path):
    from ..measure.readers import UNIFORMITY, read_recording

    return read_recording(path, units=args.units, resample=args.resample,
                          uniformity=UNIFORMITY if args.uniformity is None
                          else args.uniformity)


def _cmd_residual(args) -> int:
    from ..measure.residual import measured_residual

    recording = _read(args, args.recording)
    baseline = _read(args, args.baseline) if args.baseline is not None else None
    result = measured_residual(recording, args.t_move, t_start=args.t_start,
                               window=args.window, channel=args.channel, rest=args.rest,
                               baseline=baseline, baseline_t_move=args.baseline_t_move,
                               baseline_t_start=args.baseline_t_start)
    write_history(args, result)
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot))
    return report(args, result, computed=("baseline",))


def add_commands(sub) -> None:
    """Add ``residual`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    res = sub.add_parser(
        "residual", help="residual vibration measured from a recording",
        description="The RMS of one channel of a recording over the residual window "
        "[T0 + T_MOVE, T0 + T_MOVE + WINDOW] (trapezoidal, as for simulations), after its "
        "rest (the mean of the record's final rest: static offset and gravity) is "
        "removed, in the channel's own unit; with --baseline, the reduction in % against "
        "a recording of the reference move. Reads CSV (time [s],accel_x [mm/s^2]), "
        "Klipper raw accelerometer files and UFF 58/58b.")
    res.add_argument("recording", metavar="RECORDING", help="the recorded move")
    res.add_argument("--t-move", type=float, required=True, help="duration of the move, s")
    res.add_argument("--t-start", type=float, default=None,
                     help="start of the move, s in the record's time (default its start)")
    res.add_argument("--window", type=float, default=4.0,
                     help="length of the residual window, s (4)")
    res.add_argument("--rest", type=float, default=None,
                     help="the rest is the mean of the record's last REST s (default: "
                     "everything from the end of the move to the end of the record)")
    res.add_argument("--channel", default=None, help="the channel (default the first)")
    res.add_argument("--units", default=None, help=UNITS_HELP)
    res.add_argument("--uniformity", type=float, default=None,
                     help="relative tolerance of the uniform sampling (1e-3 of the step)")
    res.add_argument("--resample", action="store_true",
                     help="interpolate gapped or non-uniform samples onto a uniform grid "
                     "(said in the notes) instead of refusing them")
    res.add_argument("--baseline", metavar="REC", default=None,
                     help="a recording of the reference move: the reduction against it")
    res.add_argument("--baseline-t-move", type=float, default=None,
                     help="the reference move's duration, s (default --t-move)")
    res.add_argument("--baseline-t-start", type=float, default=None,
                     help="the reference move's start, s (default its record's start)")
    res.add_argument("--json", action="store_true", help=JSON_HELP)
    res.add_argument("--csv", metavar="PATH", default=None,
                     help="write the residual window (t_s, the channel minus its rest)")
    res.add_argument("--plot", metavar="PATH", default=None,
                     help="draw the recording(s) minus the rest, the window shaded")
    res.set_defaults(run=_cmd_residual)
