"""The control commands: ``step``, ``tune``, ``impulse``, ``place`` and ``control``.

``step`` and ``tune`` work on a chain's PID loop, ``impulse`` and ``place`` on a beam under
PID control at a position, ``control`` on a rotating link's P control after a move. Each
parses its options, calls :mod:`resvib.control` and prints the result; CasADi loads only
for ``tune``, the one that solves with it.
"""

from __future__ import annotations

from ..errors import ResvibError, check_count
from ..names import (
    FEEDBACK_SIGNS,
    LOADS,
    MOTOR_ACTUATORS,
    SAMPLED_SCHEMES,
    SENSINGS,
    STEP_METHODS,
    TUNE_CRITERIA,
)
from .common import (
    JSON_HELP,
    MODEL_HELP,
    executor,
    gains,
    gamma,
    parallel_options,
    print_json,
    proportional_gain,
    report,
    write_history,
)

__all__ = ["add_commands"]


def _cmd_step(args) -> int:
    from ..control import step_response
    from ..io import load_system

    system = load_system(args.model)
    if args.dt is not None and args.method != "newmark":
        raise ResvibError("--dt: only for --method newmark (the analytic response needs no "
                          "step)")
    result = step_response(
        system, gains(args.pid), method=args.method, t_end=args.t_end, dt=args.dt,
        sensor=args.feedback, input_derivatives=not args.thesis_variant,
        conventions="thesis" if args.thesis_conventions else "python-control",
    )
    write_history(args, result)
    if args.plot:
        unit = f" ({result.output_unit})" if result.output_unit else ""
        result.plot(path=args.outputs.stage(args.plot), label=f"{result.output_name}{unit}, "
                    + ("Newmark + PID" if args.method == "newmark"
                       else "analytic (python-control)"))
    return report(args, result)


def _cmd_tune(args) -> int:
    from ..control.tuning import tune_pid
    from ..io import load_system

    system = load_system(args.model)
    with executor(args) as pool:
        result = tune_pid(system, criterion=args.criterion, max_overshoot=args.max_overshoot,
                          feedback=args.feedback, executor=pool)
    return report(args, result)


def _beam(args):
    from ..io import load_system
    from ..systems.beam import Beam

    system = load_system(args.model)
    if not isinstance(system, Beam):
        raise ResvibError(f"MODEL = {args.model!r}: {args.command} needs a [beam] model")
    return system


def _beam_options(args) -> dict:
    if args.gamma is not None and args.method != "newmark":
        raise ResvibError(f"--gamma: only for --method newmark (got --method {args.method})")
    decay = gamma(args.gamma) if args.gamma is not None else 0.0
    if args.modes is not None:
        check_count("--modes", args.modes)
    options = {"method": args.method, "modes": args.modes, "dt": args.dt, "gamma": decay,
               "t_end": args.t_end, "load": args.load}
    if args.damping_ratio is not None:
        options["damping_ratio"] = args.damping_ratio
    return options


def _cmd_impulse(args) -> int:
    from ..control.placement import impulse_response

    beam, law = _beam(args), gains(args.pid)
    options = _beam_options(args)
    on = impulse_response(beam, law, args.at, **options)
    write_history(args, on)
    if args.plot:
        off = impulse_response(beam, (0.0, 0.0, 0.0), args.at, **options)
        ax = off.plot(label="control off", band=False)
        ax.set_title(f"tip impulse, control force at {args.at * 1e3:g} mm")
        on.plot(ax, label=f"control on, PID {args.pid}")
        ax.legend(fontsize=8, loc="upper right")
        from ..plot import save

        save(ax.figure, args.outputs.stage(args.plot))
    return report(args, on, on.summary())


def _cmd_place(args) -> int:
    from ..control.placement import placement_sweep
    from ..files import csv_text
    from ..notation import parse_grid

    beam, law = _beam(args), gains(args.pid)
    positions = parse_grid(args.range, "range", "start:stop:count, e.g. 0.001:0.504:504",
                           increasing=True)
    options = _beam_options(args)
    with executor(args) as pool:
        result = placement_sweep(beam, law, positions, **options, executor=pool)
    if args.csv:
        args.outputs.write_text(args.csv, csv_text(*result.table()))
    if args.plot:
        result.plot(path=args.outputs.stage(args.plot),
                    title=f"control-force position, PID {args.pid}")
    return report(args, result, result.to_dict(timings=args.timings))


def _cmd_control(args) -> int:
    import math

    from ..control.after_move import PControl, closed_loop, controlled_moves
    from ..io import load_system
    from ..systems.link import Link

    system = load_system(args.model)
    if not isinstance(system, Link):
        raise ResvibError(f"MODEL = {args.model!r}: control needs a [link] model")
    control = PControl(proportional_gain(args.pid), actuator=args.actuator,
                       sensing=args.sensing, feedback=args.sign, bandwidth_hz=args.bandwidth,
                       acceleration_gain=args.k)
    verdict = closed_loop(system, control).stability
    result = controlled_moves(system, math.radians(args.angle), [args.profile], [control],
                              args.timing_frequency, args.residual)[0][0]
    data = result.to_dict() | {"stability": verdict.to_dict()}
    if args.json:
        print_json(data, args, computed=("profile",))
        return 0
    from ..text import fields

    print(result)
    print(fields([("stability", str(verdict))]))
    return 0


def _beam_command_options(command) -> None:
    """The options ``impulse`` and ``place`` share: the beam, the PID and the run."""
    command.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    command.add_argument("--pid", metavar="KP,KI,KD", required=True,
                         help="PID gains Kp, Ki, Kd on the tip displacement "
                         "(N/m, N/(m s), N s/m)")
    command.add_argument("--method", default="newmark", choices=SAMPLED_SCHEMES,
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
    command.add_argument("--load", default="consistent", choices=LOADS,
                         help="force at Lc: consistent nodal load, or the nearest node")
    command.add_argument("--damping-ratio", type=float, default=None,
                         help="modal damping ratio added to every mode (default none: "
                         "the model's own damping)")
    command.add_argument("--json", action="store_true", help=JSON_HELP)


def add_commands(sub) -> None:
    """Add ``step``, ``tune``, ``impulse``, ``place`` and ``control`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    step = sub.add_parser("step", help="unit-step response of the PID loop on a chain",
                          description="PID on a weighted feedback of the coordinates, output "
                          "the base motion; analytic (python-control) or Newmark with the PID "
                          "inside the time stepping.")
    step.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    step.add_argument("--pid", metavar="KP,KI,KD", required=True,
                      help="PID gains Kp, Ki, Kd on the base displacement (m/m, 1/s, s)")
    step.add_argument("--feedback", default="average", help="average | last | W1,W2,...")
    step.add_argument("--method", default="analytic", choices=STEP_METHODS,
                      help="analytic (python-control) or newmark (PID in the time step)")
    step.add_argument("--t-end", type=float, default=60.0, help="simulated time, s (60)")
    step.add_argument("--dt", type=float, default=None, help="Newmark step, s (1e-3)")
    step.add_argument("--thesis-conventions", action="store_true",
                      help="the thesis' definitions: final value = mean of the last 5 s, "
                      "overshoot relative to the unit step, RMS over the run")
    step.add_argument("--thesis-variant", action="store_true",
                      help="Newmark load u = [k1 z, 0, ...] without c1 z' (as the thesis)")
    step.add_argument("--json", action="store_true", help=JSON_HELP)
    step.add_argument("--plot", metavar="FILE", help="write a PNG of the response")
    step.add_argument("--csv", metavar="FILE",
                      help="write the response as CSV: t_s and the output (x4_m)")
    step.set_defaults(run=_cmd_step)

    tune = sub.add_parser("tune", help="optimal PID gains (CasADi/IPOPT, multi-start)",
                          description="PID gains Kp, Ki, Kd >= 0 that minimise ITAE, or the "
                          "settling time under an overshoot limit, subject to stability.")
    tune.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    tune.add_argument("--criterion", default="itae", choices=TUNE_CRITERIA,
                      help="minimise ITAE, or the settling time (itae)")
    tune.add_argument("--max-overshoot", type=float, default=None, metavar="PCT",
                      help="overshoot limit, %% of the final value (settling)")
    tune.add_argument("--feedback", default="average",
                      help="sensed signal: average | last | W1,W2,... (average)")
    tune.add_argument("--json", action="store_true", help=JSON_HELP)
    parallel_options(tune, "starts")
    tune.set_defaults(run=_cmd_tune)

    imp = sub.add_parser("impulse", help="tip impulse of a beam under PID control at Lc",
                         description="A 1 N tip force for one sample, then a PID on the tip "
                         "displacement (reference 0) sets a transverse force at Lc.")
    _beam_command_options(imp)
    imp.add_argument("--at", type=float, required=True, help="control position Lc, m")
    imp.add_argument("--plot", metavar="FILE", help="write a PNG, control off and on")
    imp.add_argument("--csv", metavar="FILE", help="write the controlled run as CSV: t_s, "
                     "y_tip_m, u_N (the control force)")
    imp.set_defaults(run=_cmd_impulse)

    plc = sub.add_parser("place", help="sweep the control-force position along a beam",
                         description="Settling time, RMS and stability for every Lc.")
    _beam_command_options(plc)
    plc.add_argument("--range", required=True, help="START:STOP:N in m, e.g. 0.001:0.504:504")
    plc.add_argument("--csv", metavar="FILE", help="write one row per Lc as CSV")
    plc.add_argument("--plot", metavar="FILE", help="plot settling time and RMS against Lc")
    plc.add_argument("--timings", action="store_true",
                     help="add the wall-clock run time to --json (seconds; without it two "
                     "runs print the same bytes)")
    parallel_options(plc, "chunks of positions")
    plc.set_defaults(run=_cmd_place)

    ctl = sub.add_parser("control", help="P control after the move of a rotating link",
                         description="A P controller on the average transverse velocity of "
                         "the link, switched on at t_m, acting on the motor. The default "
                         "actuator is a servo in velocity mode (a velocity source).")
    ctl.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    ctl.add_argument("--pid", required=True, metavar="KP[,0,0]",
                     help="the P gain, rad/m (the controller after the move is "
                     "proportional: KP, or KP,0,0 as on the other controller commands)")
    ctl.add_argument("--angle", type=float, required=True, help="joint rotation, degrees")
    ctl.add_argument("--profile", required=True, help='thesis notation, e.g. "[*,0,t1h,1]"')
    ctl.add_argument("--actuator", default="velocity", choices=MOTOR_ACTUATORS,
                     help="the motor as a velocity source, a velocity loop of finite "
                     "bandwidth, or an acceleration source (velocity)")
    ctl.add_argument("--sensing", default="absolute", choices=SENSINGS,
                     help="sense the absolute or the relative transverse velocity (absolute)")
    ctl.add_argument("--sign", default="negative", choices=FEEDBACK_SIGNS,
                     help="u = -Kp s (negative) or +Kp s")
    ctl.add_argument("--bandwidth", type=float, default=100.0,
                     help="velocity-loop bandwidth, Hz (100; --actuator velocity_loop)")
    ctl.add_argument("--k", type=float, default=1.0,
                     help="acceleration gain, 1/s (1; --actuator acceleration; the thesis' "
                     "fitted reading is 0.1566 with --sensing relative --sign positive)")
    ctl.add_argument("--timing-frequency", type=float, metavar="F",
                     help="frequency that times t_jh, Hz (default the model's f1)")
    ctl.add_argument("--residual", type=float, default=4.0, help="window t_res, s (4)")
    ctl.add_argument("--json", action="store_true", help=JSON_HELP)
    ctl.set_defaults(run=_cmd_control)
