"""The names resvib accepts for its methods and options, written once, import-light.

Each library module that checks one of these names takes its tuple from here (e.g.
:data:`resvib.solvers.METHODS` is :data:`SOLVER_METHODS`), and the command line offers the
same tuples as its choices. Only the standard library is imported, so that ``resvib
--help`` builds every command's options without loading NumPy or SciPy.
"""

from __future__ import annotations

__all__ = ["ACTUATORS", "DESIGN_METHODS", "FEEDBACK_SIGNS", "LOADS", "MOTOR_ACTUATORS",
           "PLACEMENT_CRITERIA", "POSE_MODELS", "SAMPLED_SCHEMES", "SENSINGS", "SHAPER_ALIASES",
           "SHAPER_NAMES", "SOLVER_METHODS", "STEP_METHODS", "TUNE_CRITERIA"]

#: How a linear model's response is computed (:func:`resvib.solvers.simulate`): the modal
#: closed form, then the time-stepping integrators of :mod:`resvib.solvers.stepping`.
SOLVER_METHODS = ("exact", "rk4", "newmark", "cvodes")

#: How a PID step response is computed (:func:`resvib.control.step_response`).
STEP_METHODS = ("analytic", "newmark")

#: The schemes of a sampled loop (:class:`resvib.control.loop.SampledLoop`): Newmark, or
#: the exact zero-order-hold discretisation.
SAMPLED_SCHEMES = ("newmark", "exact")

#: How a force at a beam position is applied (:class:`resvib.systems.beam.Beam`): the
#: consistent nodal load, or the nearest node.
LOADS = ("consistent", "node")

#: How the actuator follows the controller output (:mod:`resvib.control.continuous`).
ACTUATORS = ("position", "velocity", "velocity_loop", "acceleration")

#: How the motor follows the P control after a move (:class:`resvib.control.after_move.PControl`):
#: the actuators but the position source.
MOTOR_ACTUATORS = ACTUATORS[1:]

#: Readings of a velocity sensor on an inertially driven plant.
SENSINGS = ("absolute", "relative")

#: The sign of the P control after a move: u = -Kp s or u = +Kp s.
FEEDBACK_SIGNS = ("negative", "positive")

#: What :func:`resvib.control.tuning.tune_pid` minimises.
TUNE_CRITERIA = ("itae", "settling")

#: What picks the best position of a placement sweep (:mod:`resvib.control.placement`).
PLACEMENT_CRITERIA = ("settling", "rms")

#: A frame's move: on the linear model frozen at the stop pose, or pose-updated along the
#: joint path (:mod:`resvib.design.pose_updated`), reduced onto a basis over the path or
#: with every coordinate stepped (updated-full).
POSE_MODELS = ("frozen", "updated", "updated-full")

#: The input shapers by name (the keys of :data:`resvib.design.SHAPERS`, in order).
SHAPER_NAMES = ("zv", "zvd", "zvdd", "mzv", "ei", "2hump-ei", "3hump-ei")

#: Other spellings of the shaper names, read case-insensitively: Klipper's
#: ``[input_shaper] shaper_type`` names (``klippy/extras/shaper_defs.py``: ``zv``, ``mzv``,
#: ``zvd``, ``ei``, ``2hump_ei``, ``3hump_ei``; the first four are resvib's own names). At
#: zero damping each gives Klipper's impulses exactly; for a damped mode resvib designs
#: the EI family exactly for that damping, where Klipper uses fitted approximations.
SHAPER_ALIASES: dict[str, str] = {"2hump_ei": "2hump-ei", "3hump_ei": "3hump-ei"}

#: The methods of the design table (:func:`resvib.design.design`), in its order.
DESIGN_METHODS = ("rigid", "rule", "rule-next", "zero", "zv", "zvd", "ei", "optimal")
