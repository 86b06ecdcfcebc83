"""The travel of a move as the user gives it, converted to SI once.

``--distance`` (m) moves a chain or a beam's input, ``--angle`` (degrees) a rotating link,
``--from``/``--to`` (joint angles in degrees) a frame, which is moved on its linear model
frozen at the stop pose: :func:`subject` hands the library the frame's own motion setup
at that pose (``Frame3D.motion_setup(pose=...)``), so the frame is not copied and posed
first. Degrees become radians here, and nowhere else.
"""

from __future__ import annotations

import math

from ..errors import ResvibError, check_finite
from .common import degrees

__all__ = ["angles", "is_frame", "is_modal", "subject", "travel"]


def is_frame(system) -> bool:
    """Whether ``system`` is a spatial frame (a [frame] model, moved by joint angles).

    Parameters
    ----------
    system : object
        What a model file gave.

    Returns
    -------
    bool
    """
    from ..systems.frame3d import Frame3D

    return isinstance(system, Frame3D)


def is_modal(system) -> bool:
    """Whether ``system`` is a [modal] model (a machine given by its modes).

    Parameters
    ----------
    system : object
        What a model file gave.

    Returns
    -------
    bool
    """
    from ..systems.modal import ModalSystem

    return isinstance(system, ModalSystem)


def angles(text: str | None, option: str, system):
    """Joint angles given in degrees (``60,30,50``), in rad; one per joint of the frame.

    Parameters
    ----------
    text : str or None
        As typed (None: not given).
    option : str
        The option, for the message (``--to``).
    system : object
        The model; only a frame has joints.

    Returns
    -------
    ndarray or None
        rad, one per joint; None when not given.
    """
    if text is None:
        return None
    if not is_frame(system):
        raise ResvibError(f"{option}: only for [frame] models (joint angles); "
                          f"{system.name!r} has no joints to pose")
    values = degrees(text, option)
    if len(values) != len(system.joints):
        raise ResvibError(f"{option} = {text!r}: expected {len(system.joints)} angles "
                          f"(degrees, one per joint), got {len(values)}")
    for value in values:
        if not math.isfinite(value) or abs(value) > 1e6:
            raise ResvibError(f"{option} = {text!r}: angles must be finite degrees")
    import numpy as np

    return np.radians(values)


def travel(system, args):
    """The travel in SI and, for a frame, its stop pose.

    Parameters
    ----------
    system : object
        The model.
    args : argparse.Namespace
        ``--distance`` (m) for chains and a beam's input, ``--angle`` (degrees) for links,
        ``--from``/``--to`` (degrees) for frames.

    Returns
    -------
    travel : float or ndarray
        m, rad, or the moved input's unit; per joint for a frame (rad).
    stop : ndarray or None
        A frame's stop pose, rad (None for the other models).
    """
    if is_frame(system):
        for option in ("angle", "distance"):
            if getattr(args, option) is not None:
                raise ResvibError(f"--{option}: a [frame] model moves by --from and --to "
                                  "(joint angles, degrees)")
        stop = angles(args.to, "--to", system)
        if stop is None:
            raise ResvibError(f"MODEL = {args.model!r} is a frame: give --to (and --from, "
                              "default all 0) as joint angles in degrees")
        start = angles(args.start, "--from", system)
        if start is None:
            import numpy as np

            start = np.zeros_like(stop)
        if not _nonzero(stop - start):
            raise ResvibError(f"--to = {args.to!r}: equals the start pose; a move needs a "
                              "travel (a zero move has no residual vibration to compute)")
        return stop - start, stop
    for option, name in (("start", "--from"), ("to", "--to")):
        if getattr(args, option) is not None:
            raise ResvibError(f"{name}: only for [frame] models (joint angles)")
    _check_motion_input(system, args)
    from ..design import motion_setup

    if motion_setup(system, input=args.input).rotational:
        if args.distance is not None:
            raise ResvibError(f"--distance: {args.model!r} is a rotating link; it moves by "
                              "--angle (degrees)")
        if args.angle is None:
            raise ResvibError(f"MODEL = {args.model!r} is a rotating link: give --angle DEG")
        return math.radians(_travel("--angle", args.angle)), None
    if args.angle is not None:
        raise ResvibError(f"--angle: only for rotating links and frames; {args.model!r} moves "
                          "by --distance (m)")
    if args.distance is None:
        raise ResvibError("--distance: required for this model (travel d0, m)")
    if args.timing_frequency is not None:
        raise ResvibError("--timing-frequency: only for rotating links")
    return _travel("--distance", args.distance), None


def _travel(option: str, value: float) -> float:
    """A finite, non-zero travel (a zero move has nothing to compute: its answers are 0/0)."""
    number = check_finite(option, value)
    if number == 0.0:
        raise ResvibError(f"{option} = {value!r}: must not be zero (a move needs a travel; "
                          "a zero move has no residual vibration to compute)")
    return number


def _nonzero(values) -> bool:
    """Whether any entry of ``values`` is non-zero."""
    return any(float(v) != 0.0 for v in values)


def subject(system, stop, timing_frequency: float | None = None):
    """What the library moves, and the timing frequency left for it to apply.

    Parameters
    ----------
    system : object
        The model.
    stop : ndarray or None
        A frame's stop pose, rad (from :func:`travel`).
    timing_frequency : float, optional
        ``--timing-frequency``, Hz.

    Returns
    -------
    subject : object
        The system itself, or a frame's motion setup at the stop pose.
    timing_frequency : float or None
        Hz; None once a frame's setup holds it.
    """
    if stop is None:
        return system, timing_frequency
    return system.motion_setup(timing_frequency=timing_frequency, pose=stop), None


def _check_motion_input(system, args) -> None:
    """A beam is driven by forces: moving it needs the input named (--input)."""
    from ..systems.beam import Beam

    if isinstance(system, Beam) and args.input is None:
        inputs = ", ".join(system.linear_model().input_names) or "none"
        raise ResvibError(f"MODEL = {args.model!r} is a beam driven by forces ({inputs}): "
                          "name the input to move with --input, or use impulse/place")
