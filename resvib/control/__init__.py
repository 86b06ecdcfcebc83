"""Active control on any LinearModel: one PID type, one sampled loop, one continuous loop.

- :mod:`~resvib.control.pid` — :class:`PID`, the one gains type and its validation;
- :mod:`~resvib.control.loop` — :class:`SampledLoop`: the controller inside the time step
  (the thesis' Newmark scheme with a one-sample delay, or the exact discretisation), its
  one-step map and stability, batched over actuator positions;
- :mod:`~resvib.control.continuous` — :class:`ClosedLoop`: the continuous closed loop for
  position actuators (PID) and for motors driven in velocity mode, python-control
  conversion, analytic step responses;
- :mod:`~resvib.control.stability` — :class:`Stability`, one verdict and one tolerance;
- :mod:`~resvib.control.step` — :func:`step_response` and :class:`StepResult`;
- :mod:`~resvib.control.tuning` — :func:`tune_pid` (CasADi/IPOPT);
- :mod:`~resvib.control.lqr` — :func:`lqr_benchmark`, :func:`compare_controllers`;
- :mod:`~resvib.control.placement` — the beam's pulse experiment and actuator placement;
- :mod:`~resvib.control.after_move` — P control of a link switched on after the move.

The control rooms import the model, signals, response, solvers, metrics and design
rooms; they reach systems only through the objects passed in (duck typing), and nothing
below imports them.
"""

from .continuous import ClosedLoop, closed_loop_statespace, pid_loop
from .loop import LoopResponse, SampledLoop, default_dt, step_reference
from .pid import PID, StateFeedback, as_pid
from .stability import Stability, continuous_stability, discrete_stability
from .step import AnalyticStep, StepResult, analytic_step, step_response

__all__ = ["PID", "AnalyticStep", "ClosedLoop", "LoopResponse", "SampledLoop", "Stability",
           "StateFeedback", "StepResult", "analytic_step", "as_pid", "closed_loop_statespace",
           "continuous_stability", "default_dt", "discrete_stability", "pid_loop",
           "step_reference", "step_response"]
