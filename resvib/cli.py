"""The ``resvib`` console script.

Every command takes ``--help``. Bad input prints one line ``resvib: error: ...``
on stderr and exits with status 2, without a traceback and without writing
partial output.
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


def _gains(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise ResvibError(f"--pid = {text!r}: must be three numbers KP,KI,KD")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ResvibError(f"--pid = {text!r}: must be three numbers KP,KI,KD") from None
    return values  # type: ignore[return-value]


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
    print(f"{'mode':>4} {'f_n (Hz)':>12} {'zeta':>10} {'f_d (Hz)':>12} {'t_h (s)':>12}")
    for j, (fn, zeta, fd, th) in enumerate(
        zip(modes.natural_frequencies_hz, modes.damping_ratios, modes.damped_frequencies_hz,
            modes.half_periods_s, strict=True), start=1):
        print(f"{j:>4} {fn:>12.6g} {zeta:>10.4g} {fd:>12.6g} {th:>12.6g}")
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
            _gains(args.pid), feedback=args.feedback, output=args.output,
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


def _link_move(system, args) -> int:
    from .systems.link import move, move_response

    if args.angle is None:
        raise ResvibError(f"MODEL = {args.model!r} is a rotating link: give --angle DEG")
    result = move(system, args.angle, args.profile, args.timing_frequency, args.residual)
    if args.plot:
        from .plot import plot_compare

        response, sensor = move_response(system, result, args.dt or 1e-3)
        plot_compare(args.plot, [(response.time, sensor, "sensor acceleration (absolute)")],
                     "time (s)", "acceleration (m/s²)", f"{args.profile}, {args.angle}°")
    data = result.to_dict()
    if args.json:
        _print_json(data)
        return 0
    for key, value in data.items():
        print(f"  {key:<20} {value:.6g}")
    return 0


def _cmd_move(args) -> int:
    from .io import load_system
    from .metrics import residual_metrics
    from .motion import profile_from_notation
    from .solvers import simulate
    from .systems.link import Link

    system = load_system(args.model)
    if isinstance(system, Link):
        return _link_move(system, args)
    if args.distance is None:
        raise ResvibError("--distance: required for this model (travel d0, m)")
    if args.timing_frequency is not None:
        raise ResvibError("--timing-frequency: only for rotating links")
    model = system.linear_model()
    profile = profile_from_notation(args.profile, args.distance, model.half_periods())
    if args.output is not None:
        model.output_index(args.output)
    options = {"gamma": args.gamma} if args.method == "newmark" and args.gamma else {}
    dt = args.dt if args.dt is not None else 1e-3
    if not args.residual > 0:
        raise ResvibError(f"--residual = {args.residual}: must be positive")
    t_end = profile.t_move + args.residual
    t_end = dt * np.ceil(t_end / dt - 1e-9)  # cover the whole window on the dt grid
    response = simulate(model, {model.input_names[0]: profile}, t_end, dt, method=args.method,
                        **options)
    metrics = residual_metrics(response, profile.t_move, args.residual, args.output)
    result = {
        "t_acc": profile.t_acc, "t_con": profile.t_con, "t_dec": profile.t_dec,
        "t_move": profile.t_move, "v_max": profile.v_max,
        "rms_displacement": metrics.rms_displacement,
        "rms_acceleration": metrics.rms_acceleration,
    }
    if args.plot:
        from .plot import plot_move

        plot_move(args.plot, [response], [args.method], profile.t_move, args.output,
                  residual_only=False, title=f"{args.profile}, d0 = {args.distance}",
                  profile=profile)
    if args.json:
        _print_json(result)
        return 0
    name = args.output or model.output_names[-1]
    print(f"profile {args.profile}: t_acc {profile.t_acc:.6g} s, t_con {profile.t_con:.6g} s, "
          f"t_dec {profile.t_dec:.6g} s, t_m {profile.t_move:.6g} s, v_max {profile.v_max:.6g}")
    print(f"residual window [{profile.t_move:.6g}, {t_end:.6g}] s of {name} ({args.method}, "
          f"dt = {dt:g} s):")
    print(f"  RMS displacement  {metrics.rms_displacement:.6g}")
    print(f"  RMS acceleration  {metrics.rms_acceleration:.6g}")
    return 0


def _cmd_sweep(args) -> int:
    from .design import parse_range, sweep
    from .io import load_system
    from .systems.link import Link, sweep_link

    system = load_system(args.model)
    model = system.linear_model()
    parameter, values = parse_range(args.vary)
    if isinstance(system, Link):
        if args.angle is None:
            raise ResvibError(f"MODEL = {args.model!r} is a rotating link: give --angle DEG")
        result = sweep_link(system, args.angle, args.profile, parameter, values,
                            args.timing_frequency, args.residual)
    else:
        if args.distance is None:
            raise ResvibError("--distance: required for this model (travel d0, m)")
        result = sweep(model, args.distance, args.profile, parameter, values, args.residual,
                       args.output)
    if args.csv or args.plot:
        import csv
        import os
        import tempfile

        if args.csv:
            handle, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(args.csv)) or ".",
                                           suffix=".csv")
            with os.fdopen(handle, "w", newline="") as stream:
                writer = csv.writer(stream)
                writer.writerow([f"{parameter}_s", "v_max", "rms_displacement",
                                 "rms_acceleration"])
                for row in zip(result.values, result.v_max, result.rms_displacement,
                               result.rms_acceleration, strict=True):
                    writer.writerow([f"{v:.12g}" for v in row])
            os.replace(tmp, args.csv)
        if args.plot:
            from .plot import plot_spectrum

            half = (0.5 / args.timing_frequency if args.timing_frequency
                    else float(model.half_periods()[0]))
            plot_spectrum(args.plot, [result], [args.profile], half,
                          f"residual RMS versus {parameter}")
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(f"{parameter + ' (s)':>12} {'v_max':>12} {'RMS disp':>12} {'RMS acc':>12}")
    for row in zip(result.values, result.v_max, result.rms_displacement,
                   result.rms_acceleration, strict=True):
        print(" ".join(f"{v:>12.6g}" for v in row))
    return 0


def _cmd_control(args) -> int:
    from .io import load_system
    from .link_control import PControl, controlled_moves, stability
    from .systems.link import Link

    system = load_system(args.model)
    if not isinstance(system, Link):
        raise ResvibError(f"MODEL = {args.model!r}: control needs a [link] model")
    control = PControl(args.p, actuator=args.actuator, sensing=args.sensing,
                       feedback=args.sign, bandwidth_hz=args.bandwidth,
                       acceleration_gain=args.k)
    verdict = stability(system, control)
    result = controlled_moves(system, args.angle, [args.profile], [control],
                              args.timing_frequency, args.residual)[0][0]
    data = result.to_dict() | {"stability": verdict}
    if args.json:
        _print_json(data)
        return 0
    print(f"P control after the move, Kp = {args.p} ({args.actuator} actuator, "
          f"{args.sensing} velocity, {args.sign} feedback)")
    for key, value in data.items():
        print(f"  {key:<20} {value}")
    if not verdict["stable"]:
        print(f"  UNSTABLE: worst pole {verdict['worst_pole']} 1/s")
    return 0


def _cmd_laminate(args) -> int:
    from .io import parse_document, resolve_model
    from .systems.link import laminate_from_document, laminate_summary

    label, text = resolve_model(args.file)
    laminate = laminate_from_document(parse_document(text, label), label)
    data = laminate_summary(laminate)
    if args.json:
        _print_json(data)
        return 0
    for key, value in data.items():
        print(f"  {key:<28} {value}")
    return 0


def _cmd_calibrate(args) -> int:
    from .io import load_system
    from .systems.link import calibrate_parameter

    system = load_system(args.model)
    _, result = calibrate_parameter(system, args.parameter, args.frequency, args.mode)
    data = {"parameter": args.parameter, "value": result.value,
            "frequency_hz": result.frequency_hz, "target_hz": result.target_hz,
            "mode": args.mode, "evaluations": result.evaluations}
    if args.json:
        _print_json(data)
        return 0
    print(f"{args.parameter} = {result.value:.8g} gives f_{args.mode} = "
          f"{result.frequency_hz:.8g} Hz (target {result.target_hz:g} Hz, "
          f"{result.evaluations} modal analyses)")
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
    from .cantilever import impulse_response, plot_impulse

    beam, gains = _beam(args), _gains(args.pid)
    options = _beam_options(args)
    method = options.pop("method")
    on = impulse_response(beam, gains, args.at, method=method, **options)
    summary = on.summary()
    if args.plot:
        off = impulse_response(beam, (0.0, 0.0, 0.0), args.at, method=method, **options)
        plot_impulse(args.plot, [off, on], ["control off", f"control on, PID {args.pid}"],
                     f"tip impulse, control force at {args.at * 1e3:g} mm")
    if args.json:
        _print_json(summary)
        return 0
    print(f"impulse at the tip, PID {args.pid} at Lc = {args.at * 1e3:g} mm ({method})")
    for key, value in summary.items():
        print(f"  {key:<18} {value}")
    if not summary["stable"]:
        print(f"  UNSTABLE: the discrete loop's spectral radius is "
              f"{summary['spectral_radius']:.6g} > 1, so it never settles")
    return 0


def _cmd_place(args) -> int:
    from .cantilever import parse_range, placement_sweep, plot_placement

    beam, gains = _beam(args), _gains(args.pid)
    positions = parse_range(args.range)
    result = placement_sweep(beam, gains, positions, **_beam_options(args))
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        plot_placement(args.plot, result, f"control-force position, PID {args.pid}")
    if args.json:
        _print_json(result.to_dict())
        return 0
    for criterion in ("settling", "rms"):
        best = result.optimum(criterion)
        print(f"optimum for {criterion}: " + ("no stable position" if best is None else
                                              ", ".join(f"{k} {v}" for k, v in best.items())))
    print(f"stable ranges (m): {result.stable_ranges()}")
    return 0


STEP_KEYS = ("SettlingTime", "SteadyStateError", "RMS", "Overshoot", "RiseTime", "PeakTime",
             "stable", "poles")


def _cmd_step(args) -> int:
    from .feedback import step_summary
    from .io import load_system

    system = load_system(args.model)
    summary = step_summary(
        system, _gains(args.pid), feedback=args.feedback, method=args.method, t_end=args.t_end,
        dt=args.dt, thesis_conventions=args.thesis_conventions,
        input_derivatives=not args.thesis_variant,
    )
    if args.plot:
        from .feedback import analytic_step, pid_newmark
        from .plot import plot_compare

        if args.method == "newmark":
            run = pid_newmark(system, _gains(args.pid), t_end=args.t_end, dt=args.dt,
                              sensor=args.feedback, input_derivatives=not args.thesis_variant)
            series = [(run.time, run.output(), "Newmark + PID")]
        else:
            step = analytic_step(system, _gains(args.pid), t_end=args.t_end,
                                 sensor=args.feedback)
            series = [(step.time, step.output, "analytic (python-control)")]
        plot_compare(args.plot, series, "time (s)", "output (m)", f"step, PID {args.pid}")
    if args.json:
        _print_json({key: summary.get(key) for key in STEP_KEYS} | {
            k: v for k, v in summary.items() if k not in STEP_KEYS})
        return 0
    print(f"unit step of the PID loop {args.pid} ({args.method}, "
          f"{'thesis' if args.thesis_conventions else 'python-control'} conventions)")
    for key, value in summary.items():
        if key != "poles":
            print(f"  {key:<18} {value}")
    worst = max(summary["poles"], key=lambda p: p[0]) if summary["poles"] else None
    print(f"  {'poles':<18} {len(summary['poles'])}, slowest {worst}")
    if not summary["stable"]:
        radius = summary.get("spectral_radius")
        print("  UNSTABLE: no step metrics"
              + (f" (the discrete loop's spectral radius is {radius:.6g} > 1)" if radius else ""))
    return 0


def _cmd_tune(args) -> int:
    from .feedback import tune_summary
    from .io import load_system

    system = load_system(args.model)
    summary = tune_summary(system, criterion=args.criterion, max_overshoot=args.max_overshoot,
                           feedback=args.feedback)
    if args.json:
        _print_json(summary)
        return 0
    print(f"PID tuned for {args.criterion}"
          + (f" with overshoot <= {args.max_overshoot} %" if args.max_overshoot else ""))
    for key, value in summary.items():
        print(f"  {key:<18} {value}")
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
        print(f"{rep.id}: {rep.title}")
        print(f"  {'row':<22} {'column':<24} {'published':>12} {'computed':>12} {'dev':>9}")
        for cell in rep.cells:
            dev = "" if cell.deviation is None else f"{100 * cell.deviation:+.2f}%"
            pub = "" if cell.published is None else f"{cell.published:.6g}"
            com = "" if cell.computed is None else f"{cell.computed:.6g}"
            line = f"  {cell.row:<22} {cell.column:<24} {pub:>12} {com:>12} {dev:>9}"
            if cell.thesis_reading is not None:
                line += f"   thesis' reading {cell.thesis_reading:.6g}"
            print(line)
        for note in rep.notes:
            print(f"  note: {note}")
        print()
    print(reproduce.summary(results))
    if args.out:
        print(f"report written to {args.out}/")
    return 0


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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (2 on bad input)."""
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
