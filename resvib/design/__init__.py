"""Motion design: everything that designs or judges a move, over one modal-residual engine.

The rooms (each imports only the ones above it in this list, and the layers below the
design package):

- :mod:`~resvib.design.engine`: the modal-residual engine, :class:`ModalResidual` over
  :class:`~resvib.solvers.modal.ModalSolver`: the batched residual RMS of many
  trapezoids, the per-mode factorisation, the profile spectrum J and the quadratic form
  the CasADi NLPs bound, all on one window kernel;
- :mod:`~resvib.design.shapers`: input shapers (ZV, ZVD, EI, ...) and shaped profiles;
- :mod:`~resvib.design.setup`: :func:`motion_setup`, how a system is driven by a motion;
- :mod:`~resvib.design.moving`: :func:`move` and :func:`moves` by the thesis notation;
- :mod:`~resvib.design.pose_updated`: :func:`pose_updated_move`, a frame's move carried
  along its joint path and stepped in time, against the frozen pose;
- :mod:`~resvib.design.sweeps`: :func:`sweep`, :func:`sweep_to_file` (streamed) and
  :func:`sweep_histories`;
- :mod:`~resvib.design.maps`: :func:`residual_map` over (t_acc, t_dec) and
  :func:`frequency_map` over poses;
- :mod:`~resvib.design.frequency_error`: :func:`robustness`, the residual against
  frequency error;
- :mod:`~resvib.design.optimal`: exact zeros and the shortest and quietest moves under
  drive limits (CasADi/IPOPT);
- :mod:`~resvib.design.recommendation`: :func:`recommend`, the row of a design table to
  use for a goal and why, with Klipper's figures (vibrations, smoothing, max_accel);
- :mod:`~resvib.design.table`: :func:`design`, the profile table of every method, and
  :func:`verify`;
- :mod:`~resvib.design.synchronised`: multi-axis moves under per-axis limits, time-,
  phase- or not synchronised, in closed form (Ruckig's trajectories);
- :mod:`~resvib.design.exporters`: setpoint tables, the move's JSON description and the
  firmware sections of a design row;
- :mod:`~resvib.design.multiaxis`: the quietest multi-axis move, every input its own
  S-curve within its own limits (CasADi/IPOPT).

Every public name is importable from the package (``from resvib.design import move,
design, Limits``), each from its one room; the rooms load when first used (PEP 562), so
``import resvib.design`` costs nothing until a name is asked for, and a move never loads
the optimiser's rooms. The design table is the function :func:`design`
(``resvib.design.design``, the ``resvib design`` command): the package is named for what
it holds, the function for what it does.
"""

from __future__ import annotations

import importlib

#: The room of every public name of the package (its one home).
_HOMES = {
    **dict.fromkeys(("motion_setup", "half_period_multiple"), "setup"),
    **dict.fromkeys(("MoveResult", "move", "moves"), "moving"),
    **dict.fromkeys(("PoseUpdatedMove", "SensorHistory", "path_history", "pose_updated_move"),
                    "pose_updated"),
    **dict.fromkeys(("StreamedSweep", "SweepResult", "sweep", "sweep_columns",
                     "sweep_histories", "sweep_to_file"), "sweeps"),
    **dict.fromkeys(("FrequencyMap", "ResidualMap", "frequency_map", "residual_map"), "maps"),
    **dict.fromkeys(("ModalResidual", "as_profile", "check_errors", "residual_energy",
                     "spectrum", "stretch", "trapezoid_spectrum"), "engine"),
    **dict.fromkeys(("RobustnessCurve", "robustness"), "frequency_error"),
    **dict.fromkeys(("Limits", "quietest_move", "rule_residual_ratio", "shortest_move",
                     "zero_residual_move"), "optimal"),
    **dict.fromkeys(("DesignResult", "DesignRow", "design", "verify"),
                    "table"),
    **dict.fromkeys(("SHAPERS", "ShapedProfile", "Shaper", "ei", "mzv", "shaper",
                     "shaper_name", "three_hump_ei", "two_hump_ei", "zv", "zvd", "zvdd",
                     "SHAPER_ALIASES", "SHAPER_NAMES"), "shapers"),
    **dict.fromkeys(("EXPORT_FORMATS", "SampledMove", "describe", "export", "export_text",
                     "klipper_section", "klipper_shaper", "marlin_gcode", "read_move", "replay",
                     "setpoint_table"), "exporters"),
    **dict.fromkeys(("KLIPPER_SCV", "KLIPPER_TARGET_SMOOTHING", "KLIPPER_TEST_DAMPING_RATIOS",
                     "KLIPPER_VIBRATION_REDUCTION", "Recommendation", "RowFigures",
                     "klipper_max_acceleration", "klipper_smoothing", "klipper_vibrations",
                     "recommend", "row_figures"), "recommendation"),
    **dict.fromkeys(("PathBand", "path_band", "pose_updated_check", "quietest_multiaxis"),
                    "multiaxis"),
    **dict.fromkeys(("SYNCHRONIZATIONS", "MultiAxisMove", "axis_limits", "ruckig_profile",
                     "synchronised_move"),
                    "synchronised"),
    # the names are defined once, in resvib.names (import-light, for the command line)
    "DESIGN_METHODS": "table",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    room = _HOMES.get(name)
    if room is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{room}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))

