"""How a system is driven by a motion: :func:`motion_setup`, and the thesis rule's multiple
of a half period (:func:`half_period_multiple`).

One :func:`~resvib.design.move` and one :func:`~resvib.design.sweep` serve every system: a
LinearModel, a Chain, a Beam, a Link — anything whose
:class:`~resvib.motion.MotionSetup` says which model a move is computed on, which input it
drives, which output is judged and which half periods t_jh = 1/(2 f_jd) (eq. 2.31) the
thesis notation ``[t_acc, t_con, t_dec, t_m]`` refers to. A system may provide
``motion_setup(timing_frequency=None, modes=20)`` (a Link does: its lowest bending modes,
the joint angle, the sensor, the undamped f1); otherwise the system's LinearModel, its
first input, its last output and its damped half periods are used. This room imports
the model and the motion; the systems only through their ``motion_setup``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ResvibError, check_positive
from ..model import LinearModel, as_model
from ..motion import MotionSetup

__all__ = ["half_period_multiple", "motion_setup"]


def motion_setup(system, *, input: str | None = None, output: str | None = None,
                 timing_frequency: float | None = None, modes: int = 20) -> MotionSetup:
    """How ``system`` is driven by a motion (see the module notes).

    Parameters
    ----------
    system : LinearModel, a system or a MotionSetup
        A system with ``motion_setup`` supplies its own; otherwise its LinearModel; a
        MotionSetup is used as it is (without ``timing_frequency``).
    input, output : str, optional
        The driven input and the judged output (defaults: the setup's, or the first
        input and the last output).
    timing_frequency : float, optional
        f (Hz) whose half period stands for t_1h (default the model's first mode).
    modes : int
        Modes a system's own setup keeps (a Link's bending modes).

    Returns
    -------
    MotionSetup
    """
    own = getattr(system, "motion_setup", None)
    if isinstance(system, MotionSetup):
        if timing_frequency is not None:
            raise ResvibError("timing_frequency: a MotionSetup already has its half periods")
        setup = system
    elif own is not None:
        setup = own(timing_frequency=timing_frequency, modes=modes)
    else:
        model = as_model(system)
        if model.n_inputs == 0:
            raise ResvibError(f"model {model.name!r}: has no inputs to move")
        halves = np.array(model.half_periods(), dtype=float)
        if timing_frequency is not None:
            halves[0] = 0.5 / check_positive("timing_frequency", timing_frequency)
        setup = MotionSetup(model, model.input_names[0], model.output_names[-1], halves)
    if input is not None or output is not None:
        if input is not None:
            setup.model.input_index(input)
        if output is not None:
            setup.model.output_index(output)
        gain = setup.output_acceleration_gain
        if input is not None and len(setup.inputs) > 1:
            gain = setup.gains[setup.inputs.index(input)] if input in setup.inputs else 0.0
        setup = MotionSetup(setup.model, input or setup.input, output or setup.output,
                            setup.half_periods, setup.rotational, gain)
    return setup


def half_period_multiple(model: LinearModel, k: float = 2.0, mode: int = 1) -> float:
    """k t_jh = k/(2 f_jd) of eq. 2.31 (mode j is 1-based), s.

    The thesis' rule: a deceleration time of an even multiple of t_1h (whole
    periods of the first damped mode) cancels the residual vibration best.

    Parameters
    ----------
    model : LinearModel
    k : float
        The multiple (dimensionless).
    mode : int
        The mode j, 1-based.

    Returns
    -------
    float
        k t_jh, s.

    Raises
    ------
    ResvibError
        For a mode the model does not have.
    """
    halves = model.half_periods()
    if not 1 <= mode <= halves.size:
        raise ResvibError(f"mode = {mode}: the model has modes 1..{halves.size}")
    return float(k * halves[mode - 1])
