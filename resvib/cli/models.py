"""The commands that show a model: ``models``, ``modes`` and ``tf``.

``models`` lists the built-in model files (or prints one) and ``modes`` the modal table
of any model; ``tf`` prints a chain's transfer function, with its conditioning and, at
given frequencies, the response from direct solves. Each parses, calls and prints.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import ResvibError, check_count
from .common import MODEL_HELP, numbers, print_json
from .travel import angles, is_frame, is_modal

__all__ = ["add_commands"]


def _cmd_models(args) -> int:
    from ..io import BUILTIN_MODELS, builtin_models, resolve_model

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
        print_json(models, args)
        return 0
    width = max(len(m["name"]) for m in models)
    for m in models:
        print(f"{m['name']:<{width}}  {m['kind']:<6} {m['description']}")
    print("\n'resvib models show NAME' prints a model file, ready to copy and edit.")
    return 0


def _cmd_modes(args) -> int:
    from ..io import load_system

    if args.count is not None:
        check_count("--count", args.count)
    system = load_system(args.model)
    pose = angles(args.pose, "--pose", system)
    if is_modal(system):
        return _modal_modes(system, args)
    if is_frame(system):
        model = system.linear_model(pose)
        if args.count is not None and args.count > model.n_dof - 1:
            raise ResvibError(f"--count = {args.count}: the model has {model.n_dof} DOF; at "
                              f"most {model.n_dof - 1} of its lowest modes can be asked for")
        modes = model.modes(min(10, model.n_dof - 1) if args.count is None else args.count)
    else:
        if args.count is not None:
            raise ResvibError("--count: only for [frame] models (the others list every mode)")
        model = system.linear_model()
        modes = model.modes()
    if args.json:
        data = {key: [float(v) if math.isfinite(v) else None for v in values]
                for key, values in modes.to_dict().items()}
        print_json(data, args)
        return 0
    print(f"Modes of {model.name} ({model.n_dof} DOF)")
    print(modes)
    return 0


def _modal_modes(system, args) -> int:
    """``modes`` of a [modal] model: its table from f and zeta, and its gains or that they
    are unknown (nothing else is needed)."""
    if args.count is not None:
        raise ResvibError("--count: only for [frame] models (the others list every mode)")
    modes = system.modal_analysis()
    gains = system.gain_matrix.T.tolist() if system.gains_known else None
    if args.json:
        data = {key: [float(v) if math.isfinite(v) else None for v in values]
                for key, values in modes.to_dict().items()}
        data |= {"outputs": list(system.outputs), "output_units": list(system.output_units),
                 "gain_units": [f"{unit}/{system.input_unit}" if system.input == "axis"
                                else f"{unit}/(N s^2)" for unit in system.displacement_units],
                 "gains": gains}
        print_json(data, args)
        return 0
    print(f"Modes of {system.name} (modal model, {system.n_modes} modes, input "
          f"{system.input} in {system.input_unit})")
    print(modes)
    if gains is None:
        print("gains unknown (identified from a free decay): modes and shapers only")
    else:
        for name, unit, column in zip(system.outputs, system.displacement_units,
                                      system.gain_matrix, strict=True):
            per = system.input_unit if system.input == "axis" else "(N s^2)"
            print(f"gains to {name} ({unit}/{per}): "
                  + ", ".join(f"{g:.6g}" for g in column))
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
    import numpy as np

    from ..io import load_system
    from ..transfer import polynomial_condition
    from .common import gains

    system = load_system(args.model)
    if not hasattr(system, "closed_loop"):
        raise ResvibError(
            f"MODEL = {args.model!r}: tf needs a [chain] model (its transfer functions are "
            "derived symbolically); use LinearModel.to_transfer_function for others"
        )
    frequencies = None
    if args.frequencies is not None:
        frequencies = numbers(args.frequencies, "--frequencies")
        if min(frequencies) <= 0:
            raise ResvibError(f"--frequencies = {args.frequencies!r}: must be positive (Hz)")
    j = args.output or system.n
    if args.pid is None:
        num, den = system.receptance(args.output)
        label, unit = f"H_{j}1(s) = X_{j}(s)/F_1(s)", "m/N"

        def evaluate(s):
            return system.receptance_response(s, args.output)
    else:
        pid = gains(args.pid).gains
        options = dict(feedback=args.feedback, output=args.output,
                       feedback_damping=not args.thesis_variant)
        num, den = system.closed_loop(pid, **options)
        label, unit = f"X_{j}(s)/X_r(s)", "m/m"

        def evaluate(s):
            return system.closed_loop_response(s, pid, **options)
    condition = polynomial_condition(num, den)
    values = None if frequencies is None else evaluate(2j * np.pi * np.asarray(frequencies))
    if args.json:
        data = {"num": [float(v) for v in num], "den": [float(v) for v in den],
                "condition": condition.to_dict()}
        if values is not None:
            data["response"] = {"frequency_hz": frequencies,
                                "magnitude": [float(v) for v in np.abs(values)],
                                "phase_deg": [float(v) for v in np.degrees(np.angle(values))]}
        print_json(data, args)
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


def add_commands(sub) -> None:
    """Add ``models``, ``modes`` and ``tf`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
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
    modes.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    modes.add_argument("--pose", metavar="DEG,...", help="joint angles, degrees ([frame] "
                       "models; default all 0)")
    modes.add_argument("--count", type=int, default=None,
                       help="number of modes ([frame] models; default 10)")
    modes.add_argument("--json", action="store_true", help="print JSON")
    modes.set_defaults(run=_cmd_modes)

    tf = sub.add_parser("tf", help="open- or closed-loop transfer function of a chain",
                        description="H_n1(s) without --pid; X_n(s)/X_r(s) under a PID with it.")
    tf.add_argument("model", metavar="MODEL", help=MODEL_HELP)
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
