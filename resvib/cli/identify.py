"""The ``identify`` command: natural frequencies, damping ratios and modal constants of a
measured machine from its FRFs (LSCF, LSFD) or its recordings (a free decay or an
output-only record, read by :func:`resvib.measure.readers.read_recording`).

FRF files are UFF files holding FRFs (dataset 58, function type 4) and text files read with
``--frequency-axis START:STEP``; anything else is a recording. ``--out MODEL.toml`` writes
the ``[modal]`` model file of the modes (atomically; never over one of the inputs).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ResvibError
from .common import JSON_HELP, numbers, print_json

__all__ = ["add_commands"]


def _pair(text: str | None, option: str, separator: str = ":") -> tuple[float, float] | None:
    if text is None:
        return None
    parts = text.split(separator)
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 2:
        raise ResvibError(f"{option} = {text!r}: give two numbers as A{separator}B")
    return values


def _is_frf(path: Path, axis) -> bool:
    if path.suffix.lower() in (".uff", ".unv"):
        from ..measure.frf import read_frf_uff

        try:
            read_frf_uff(path, unit="(m/s^2)/N")
        except ResvibError as exc:
            return "holds no FRF" not in str(exc)
        return True
    return axis is not None


def _cmd_identify(args) -> int:
    from ..files import check_file

    paths = [Path(p) for p in args.recordings]
    for p in paths:
        if not p.is_file():
            raise ResvibError(f"{p}: no such file")
    out = None
    if args.model_out is not None:
        out = check_file(args.model_out, "--out")  # never an input: resvib.files' policy
    band = _pair(args.band, "--band")
    axis = _pair(args.frequency_axis, "--frequency-axis")
    frequencies = numbers(args.frequencies, "--frequencies") if args.frequencies else None
    from ..measure.stabilisation import Criteria

    criteria = Criteria.parse(args.select)
    kinds = {_is_frf(p, axis) for p in paths}
    if len(kinds) > 1:
        raise ResvibError("give either FRF files or recordings, not both")
    move = (args.distance, args.profile)
    if any(v is not None for v in move) and None in move:
        raise ResvibError("--distance and --profile: give both (the commanded move), or "
                          "neither")
    frfs = kinds.pop()
    if args.distance is None and (args.t_start is not None or args.channel is not None):
        raise ResvibError("--t-start/--channel: go with a recorded move (--distance and "
                          "--profile)")
    if args.distance is not None:
        if frfs or len(paths) != 1:
            raise ResvibError("--distance/--profile: give one recording of the move, not FRFs")
        from ..errors import check_finite
        from ..measure.gains import identify_move
        from ..measure.readers import read_recording

        result = identify_move(read_recording(paths[0], units=args.units),
                               check_finite("--distance", args.distance), args.profile,
                               channel=args.channel, t_start=args.t_start or 0.0, band=band,
                               order=args.order, frequencies=frequencies, criteria=criteria)
    elif frfs:
        from ..measure.frf import read_frfs
        from ..measure.identify import DEFAULT_ORDER, identify_frf

        frf = read_frfs(paths, unit=args.units, frequency_axis=axis)
        result = identify_frf(frf, band=band, order=args.order or DEFAULT_ORDER,
                              frequencies=frequencies, criteria=criteria)
    else:
        from ..measure.decay import identify_recording

        result = identify_recording(paths, units=args.units, band=band, order=args.order,
                                    frequencies=frequencies, criteria=criteria)
    if args.csv:
        from ..files import csv_text

        args.outputs.write_text(args.csv, csv_text(*result.table()))
    if args.plot:
        result.plot(path=args.plot)
    if out is not None:
        command = "resvib identify " + " ".join(str(p) for p in paths)
        args.outputs.write_text(out, result.modal_toml(command=command))
    if args.json:
        print_json(result.to_dict(), args)
    else:
        print(result)
    return 0


def add_commands(sub) -> None:
    """Add ``identify`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    cmd = sub.add_parser(
        "identify", help="natural frequencies, damping and modal constants from measurements",
        description="Identify the modes of a measured machine: from FRF files (UFF 58, or "
        "text with --frequency-axis) by the least-squares complex-frequency method with a "
        "stabilisation diagram and LSFD modal constants; from a free decay or an "
        "output-only recording by a time-domain method with Welch PSD peaks as a "
        "cross-check. The modes are chosen automatically (stable poles across the model "
        "orders) unless --frequencies names them.")
    cmd.add_argument("recordings", metavar="RECORDING", nargs="+",
                     help="FRF files (.uff, or text with --frequency-axis) or recordings")
    cmd.add_argument("--band", metavar="F1:F2", help="the band fitted, Hz (default: all "
                     "of the data above 0 Hz)")
    cmd.add_argument("--order", type=int, metavar="N",
                     help="the highest model order, pole pairs (FRFs: 60)")
    cmd.add_argument("--frequencies", metavar="F1,F2,...",
                     help="approximate natural frequencies, Hz: the modes nearest to them "
                     "instead of the automatic choice")
    cmd.add_argument("--select", metavar="KEY=VALUE,...",
                     help="the stabilisation and selection criteria (defaults: frequency="
                     "0.01, damping=0.05, mac=0.98, residue=0.1, stable_orders=0.4, "
                     "max_damping=0.2, window=0.02)")
    cmd.add_argument("--units", metavar="UNIT",
                     help="the data's unit where the files state none, e.g. (m/s^2)/N")
    cmd.add_argument("--frequency-axis", metavar="START:STEP",
                     help="the frequency axis of text FRFs, Hz")
    cmd.add_argument("--distance", type=float, metavar="D",
                     help="the commanded travel of a recorded move, m: with --profile, the "
                     "modes come from its ring-down and their gains from the whole record")
    cmd.add_argument("--profile", metavar="NOTATION",
                     help="the recorded move's profile, [t_acc,t_con,t_dec,t_m] with t_m in s")
    cmd.add_argument("--t-start", type=float, metavar="T0",
                     help="when the recorded move starts, s after the first sample (0)")
    cmd.add_argument("--channel", metavar="NAME",
                     help="the sensor's channel of a recorded move (default the first)")
    cmd.add_argument("--json", action="store_true", help=JSON_HELP)
    cmd.add_argument("--csv", metavar="PATH", help="write the modes as CSV")
    cmd.add_argument("--plot", metavar="PATH",
                     help="write the stabilisation diagram and the measured against the "
                     "synthesised FRF")
    cmd.add_argument("--out", dest="model_out", metavar="MODEL.toml",
                     help="write the [modal] model file of the modes")
    cmd.set_defaults(run=_cmd_identify)
