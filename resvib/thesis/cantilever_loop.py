"""The loop of thesis section 2.5.2 and its settings: the PID-controlled cantilever's impulse
response in each reading, the L_c sweep and the thesis reading's Newmark decay factor fitted
to it at run time.

The reproductions that use them, and what each setting means, are
:mod:`resvib.thesis.cantilever_results`'s.
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from ..calibrate import interval_where
from ..control import impulse, pid_loop
from ..control import placement as cv
from ..model import LinearModel
from ..systems.beam import Beam
from . import published_cantilever as published
from .beam_results import thesis_cantilever
from .reproduce import Cell

__all__ = [
    "CANDIDATE_MARGIN", "CONTINUOUS_MODES", "DT", "GAMMA_START", "GAMMA_STEP",
    "GAMMA_TOLERANCE", "PULSE_FORCE", "SETTINGS", "SMALL_DAMPING", "SMALL_STEP", "T_END",
    "case", "continuous_poles", "lc_positions", "optimum_cells", "reading_gamma",
    "reading_gamma_fit", "reproduces_optimum", "setting_options", "sweep", "sweep_with",
    "thesis_beam",
]

#: Sample and integration step of the loop, s (1/(20 x 2.5 Hz), at the stated bound).
DT = 0.02
#: Length of the run, s.
T_END = 3.0
#: Where the search for the thesis reading's Newmark decay factor starts: docs/design.md
#: section 5's reading (dimensionless). The interval found does not depend on it as long as
#: it lies inside; the reading uses the interval's midpoint (:func:`reading_gamma`).
GAMMA_START = 0.0185
#: Grid step of the outward scan of gamma (dimensionless).
GAMMA_STEP = 4e-4
#: Bisection tolerance of the interval's ends (dimensionless).
GAMMA_TOLERANCE = 5e-5
#: The search steps only the sweep positions whose interpolated t_s at ``GAMMA_START``
#: lies within this of the optimum, s: as gamma changes, t_s(L_c) moves in jumps of half
#: a period of the closed-loop first mode (about 0.07 s) when a peak crosses the band, so
#: a position further off would need two such jumps within the interval to compete (the
#: tests check the interval's ends on all positions).
CANDIDATE_MARGIN = 0.15
#: The tip force of the pulse, N, for one sample.
PULSE_FORCE = 1.0
#: The small step of the stability check at which every case diverges, s.
SMALL_STEP = 1e-3
#: Modes of the continuous (unsampled) loop whose poles the notes report.
CONTINUOUS_MODES = 10
#: Structural damping ratio of the "physical loop with a little damping" variant
#: (dimensionless).
SMALL_DAMPING = 0.001

#: Named settings of :func:`resvib.control.placement.impulse_response`; the thesis
#: reading's gamma is fitted at run time (:func:`setting_options` adds it).
SETTINGS: dict[str, dict] = {
    "computed": {"method": "exact", "dt": DT, "load": "consistent"},
    "reading": {"method": "newmark", "dt": DT, "load": "node"},
    "gamma-0.005": {"method": "newmark", "dt": DT, "gamma": 0.005, "load": "node"},
    "two-mode": {"method": "newmark", "dt": DT, "gamma": 0.005, "load": "node", "modes": 2},
    "literal": {"method": "newmark", "dt": DT, "gamma": 0.0, "load": "node"},
    "damped": {"method": "exact", "dt": DT, "load": "consistent",
               "damping_ratio": SMALL_DAMPING},
}


def setting_options(name: str) -> dict:
    """The options of a named setting of :data:`SETTINGS`, with the thesis reading's
    fitted gamma (:func:`reading_gamma`).

    Parameters
    ----------
    name : str
        A key of :data:`SETTINGS`.

    Returns
    -------
    dict
        Keyword arguments of :func:`resvib.control.impulse.impulse_response` (dt in s).
    """
    options = dict(SETTINGS[name])
    if name == "reading":
        options["gamma"] = reading_gamma()
    return options


def thesis_beam(elements: int) -> Beam:
    """The Table 2.6 cantilever with ``elements`` equal elements.

    Parameters
    ----------
    elements : int
        Number of elements.

    Returns
    -------
    Beam
    """
    return thesis_cantilever(elements)


@functools.lru_cache(maxsize=256)
def case(elements: int, position: float, gains: tuple, setting: str,
         dt: float | None = None, modes: int | None = None,
         t_end: float = T_END, gamma: float | None = None) -> impulse.ImpulseResponse:
    """The impulse response of one case in a named setting (:data:`SETTINGS`), cached.

    ``dt`` overrides the setting's step (for the small-step stability check, with a short
    ``t_end``: only its spectral radius is used), ``modes`` truncates its model, ``gamma``
    replaces its decay factor (the ends of the reading's interval).

    Parameters
    ----------
    elements : int
        Elements of the Table 2.6 cantilever.
    position : float
        Position of the control force, m.
    gains : tuple
        (Kp, Ki, Kd), N/m, N/(m s), N s/m.
    setting : str
        A key of :data:`SETTINGS`.
    dt : float, optional
        Step, s; default the setting's.
    modes : int, optional
        Modal truncation; default the setting's.
    t_end : float
        Run length, s.
    gamma : float, optional
        Newmark decay factor (dimensionless); default the setting's.

    Returns
    -------
    ImpulseResponse
    """
    options = setting_options(setting)
    if dt is not None:
        options["dt"] = dt
    if modes is not None:
        options["modes"] = modes
    if gamma is not None:
        options["gamma"] = gamma
    return impulse.impulse_response(thesis_beam(elements), gains, position, t_end=t_end,
                                    impulse=PULSE_FORCE, **options)


def continuous_poles(elements: int, position: float, gains, modes: int = 10) -> np.ndarray:
    """Poles of the continuous PID loop (no sampling, no delay), lowest ``modes`` modes
    (or all if fewer), 1/s.

    The modal model of the beam with inputs F_tip, F_c and output tip_y through
    :func:`resvib.control.pid_loop` (D on the tip displacement).

    Parameters
    ----------
    elements : int
        Elements of the Table 2.6 cantilever.
    position : float
        Position of the control force, m.
    gains : (Kp, Ki, Kd)
        N/m, N/(m s), N s/m.
    modes : int
        Modes kept.

    Returns
    -------
    ndarray of complex
        1/s.
    """
    beam = thesis_beam(elements)
    full = impulse.beam_plant(beam)
    k = min(modes, full.n_dof)
    row = (beam.load_vectors(position, "node")[0] @ beam.bending_model().modal(None)[1])[:k]
    model = LinearModel(
        full.M[:k, :k], full.C[:k, :k], full.K[:k, :k],
        np.column_stack([full.B0[:k, full.input_index("F_tip")], row]), None, None,
        ("F_tip", "F_c"), full.output_matrix[[full.output_index("tip_y")], :k], ("tip_y",),
        name="modal cantilever",
    )
    return pid_loop(model, gains, sensor="tip_y", actuator="F_c").poles


# -------------------------------------------------------------------- sweep
def sweep(setting: str) -> cv.PlacementSweep:
    """The 504-point L_c sweep on the 504-element model in a named setting, cached.

    Parameters
    ----------
    setting : str
        A key of :data:`SETTINGS`.

    Returns
    -------
    PlacementSweep
    """
    return sweep_with(tuple(sorted(setting_options(setting).items())))


def lc_positions() -> np.ndarray:
    """The positions of the L_c sweep.

    Returns
    -------
    ndarray
        Positions of the control force, m.
    """
    spec = published.LC_SWEEP
    return np.linspace(spec["start"], spec["stop"], spec["count"])


@functools.lru_cache(maxsize=32)
def sweep_with(options: tuple, indices: tuple | None = None) -> cv.PlacementSweep:
    """The L_c sweep with these options, on some positions of the grid, cached.

    Parameters
    ----------
    options : tuple
        Sorted (key, value) items of the keyword arguments of
        :func:`resvib.control.placement.placement_sweep` (dt in s).
    indices : tuple of int, optional
        Indices into :func:`lc_positions` (dimensionless); all by default.

    Returns
    -------
    PlacementSweep
    """
    positions = lc_positions()
    if indices is not None:
        positions = positions[list(indices)]
    return cv.placement_sweep(thesis_beam(published.LC_SWEEP["elements"]),
                              published.TABLE_2_8_GAINS, positions, t_end=T_END,
                              impulse=PULSE_FORCE, **dict(options))


def optimum_cells(result: cv.PlacementSweep) -> dict[str, tuple[float, float | None]]:
    """The cells of a sweep's t_s optimum by lc-sweep column.

    Parameters
    ----------
    result : PlacementSweep
        A sweep of the L_c grid.

    Returns
    -------
    dict
        Column -> (printed, value): L_c in mm, t_s in s (value None where no optimum).
    """
    spec = published.LC_SWEEP
    best = result.optimum("settling")

    def field(name, scale=1.0):
        value = None if best is None else getattr(best, name)
        return None if value is None else scale * value

    return {
        "L_c (mm)": (1e3 * spec["optimum"], field("position", 1e3)),
        "t_s (s, interpolated)": (spec["settling_time"], field("value")),
        f"t_s (s, on the {1e3 * DT:g} ms grid)": (spec["settling_time"],
                                                   field("SettlingTime")),
    }


def reproduces_optimum(result: cv.PlacementSweep) -> bool:
    """Whether a sweep's t_s optimum is the printed one.

    Parameters
    ----------
    result : PlacementSweep
        A sweep of the L_c grid.

    Returns
    -------
    bool
        Each of the optimum's cells rounds to the printed value
        (:attr:`~resvib.thesis.reproduce.Cell.reading_matches`).
    """
    return all(Cell("optimum", column, printed, None, value).reading_matches
               for column, (printed, value) in optimum_cells(result).items())


@functools.cache
def reading_gamma_fit() -> dict:
    """The thesis reading's Newmark decay factor, fitted at run time to the L_c sweep.

    The cells that fix it are the sweep's t_s optimum (L_c = 197 mm, t_s = 0.72 s
    interpolated and on the 20 ms grid, each rounding to the printed value): from
    :data:`GAMMA_START` the scan steps outward by :data:`GAMMA_STEP` until the optimum
    moves, and both ends are bisected to :data:`GAMMA_TOLERANCE`
    (:func:`resvib.calibrate.interval_where`), each trial a sweep of the positions whose t_s
    at the start lies within :data:`CANDIDATE_MARGIN` of the optimum. The reading uses the
    interval's midpoint, whose sweep is the reading's full sweep.

    Returns
    -------
    dict
        ``gamma`` (the midpoint, dimensionless), ``interval``
        (:class:`~resvib.calibrate.ParameterInterval`, None if the optimum is not
        reproduced at the start: then ``gamma`` is the start, unfitted), ``candidates``
        (positions searched, m), ``below`` and ``above`` (the candidate sweeps just outside
        the ends, or None), ``seed`` (the full sweep at the start) and ``seconds`` (wall
        clock of the fit, s).
    """
    started = time.perf_counter()
    base = dict(SETTINGS["reading"])

    def options(gamma: float) -> tuple:
        return tuple(sorted(dict(base, gamma=float(gamma)).items()))

    seed = sweep_with(options(GAMMA_START))
    settled = np.where(seed.stable, seed.settling_time_interpolated, np.nan)
    indices = ()
    if np.any(np.isfinite(settled)):
        indices = tuple(int(i) for i in
                        np.flatnonzero(settled <= np.nanmin(settled) + CANDIDATE_MARGIN))
    fit = {"gamma": GAMMA_START, "interval": None, "candidates": lc_positions()[list(indices)],
           "below": None, "above": None, "seed": seed}
    if indices and reproduces_optimum(seed):
        def trial(gamma: float) -> cv.PlacementSweep:
            return sweep_with(options(gamma), indices)

        interval = interval_where(lambda g: reproduces_optimum(trial(g)), GAMMA_START,
                                  GAMMA_STEP, GAMMA_TOLERANCE, bounds=(0.0, math.inf),
                                  parameter="gamma")
        fit.update(gamma=interval.midpoint, interval=interval,
                   below=None if interval.below is None else trial(interval.below),
                   above=None if interval.above is None else trial(interval.above))
    fit["seconds"] = time.perf_counter() - started
    return fit


def reading_gamma() -> float:
    """The thesis reading's Newmark decay factor (dimensionless): the midpoint of the
    interval fitted by :func:`reading_gamma_fit`.

    Returns
    -------
    float
        Dimensionless.
    """
    return reading_gamma_fit()["gamma"]
