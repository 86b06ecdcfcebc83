"""The best position of a beam's control force: placement sweeps and their optimisation.

A force position changes only the actuator's load vector of the loop of
:mod:`resvib.control.impulse`, so :func:`placement_sweep` builds and decomposes the FE
model once and steps all positions together (one case per position of one
:class:`~resvib.control.loop.SampledLoop`), with the spectral radius of every position's
one-step map; :func:`optimise_placement` refines the best grid point by a bounded scalar
search (and optionally the gains by Nelder-Mead). This room imports the impulse
experiment and the metrics.
"""

from __future__ import annotations

import functools
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_positive
from ..interop import data_frame
from ..metrics import envelope_settling_time
from ..names import PLACEMENT_CRITERIA
from ..parallel import chunk_slices, map_chunks
from ..text import column, number
from .impulse import (
    STABILITY_MODES,
    ImpulseResponse,
    beam_shapes,
    impulse_response,
    pulse_loop,
    pulse_samples,
    pulse_settings,
)
from .pid import as_pid

__all__ = ["CRITERIA", "CSV_COLUMNS", "CSV_UNITS", "GridOptimum", "PlacementOptimum",
           "PlacementSweep",
           "optimise_placement", "placement_sweep"]

#: Placement criteria.
CRITERIA = PLACEMENT_CRITERIA
#: Columns of :meth:`PlacementSweep.rows` and their units (the CSV header names each with
#: its unit, :meth:`PlacementSweep.table`; "" is dimensionless, a flag or a count).
CSV_UNITS = {"position": "m", "applied_position": "m", "SettlingTime": "s",
             "settling_time_interpolated": "s", "rms": "m", "peak_displacement": "m",
             "stable": "", "spectral_radius": "", "worst_mode": ""}
#: Keys of :meth:`PlacementSweep.rows`.
CSV_COLUMNS = tuple(CSV_UNITS)


def _none(value) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


@dataclass(frozen=True)
class GridOptimum:
    """The best stable position of a placement sweep for one criterion.

    The result of :meth:`PlacementSweep.optimum`: the grid position, not refined (see
    :func:`optimise_placement` for the continuous search).

    Attributes
    ----------
    position, applied_position : float
        The requested position of the control force and where it acts, m.
    criterion : str
        ``settling`` (the interpolated settling time) or ``rms``.
    value : float
        The criterion there: s for ``settling``, m for ``rms``.
    SettlingTime, settling_time_interpolated : float or None
        The settling time on the sample grid and interpolated between samples, s (None
        where the response does not settle).
    rms, peak_displacement : float
        RMS and peak of y_tip, m.
    spectral_radius : float
        Of the closed-loop one-step map, dimensionless.
    tied : list of float
        The stable positions with the same grid settling time, m (``settling`` only).
    """

    position: float
    applied_position: float
    criterion: str
    value: float
    SettlingTime: float | None
    settling_time_interpolated: float | None
    rms: float
    peak_displacement: float
    spectral_radius: float
    tied: list

    def to_dict(self) -> dict:
        """The attributes, in their order (``optimum_settling`` of ``resvib place --json``).

        Returns
        -------
        dict
            m, s and dimensionless, as the attributes.
        """
        return {"position": self.position, "applied_position": self.applied_position,
                "criterion": self.criterion, "value": self.value,
                "SettlingTime": self.SettlingTime,
                "settling_time_interpolated": self.settling_time_interpolated,
                "rms": self.rms, "peak_displacement": self.peak_displacement,
                "spectral_radius": self.spectral_radius, "tied": list(self.tied)}

    def __str__(self) -> str:
        return ", ".join(f"{k} {number(v)}" for k, v in self.to_dict().items())


@dataclass(frozen=True, eq=False)
class PlacementSweep:
    """Figures of the loop for every position of the control force.

    Attributes
    ----------
    positions, applied_positions : ndarray, shape (P,)
        Requested positions and where the force acts, m.
    settling_time, settling_time_interpolated : ndarray
        s; NaN where the loop is not stable or not settled.
    rms, peak : ndarray
        RMS and peak of y_tip, m.
    spectral_radius : ndarray
        Of the closed-loop one-step map, dimensionless.
    stable : ndarray of bool
        Spectral radius < 1.
    worst_mode : ndarray of int
        The mode of the eigenvalue of largest modulus (see :class:`ImpulseResponse`).
    gains : (Kp, Ki, Kd)
    method : str
    modes : int
        Modes of the model.
    truncated : bool
        Modal-truncation model.
    dt, gamma, t_end, band : float
        Step and run length (s), Newmark decay factor and settling band (dimensionless).
    load : str
    stability_modes : int
    seconds : float
        Wall-clock time of the sweep, s.
    """

    positions: np.ndarray = field(repr=False)
    applied_positions: np.ndarray = field(repr=False)
    settling_time: np.ndarray = field(repr=False)
    settling_time_interpolated: np.ndarray = field(repr=False)
    rms: np.ndarray = field(repr=False)
    peak: np.ndarray = field(repr=False)
    spectral_radius: np.ndarray = field(repr=False)
    stable: np.ndarray = field(repr=False)
    worst_mode: np.ndarray = field(repr=False)
    gains: tuple[float, float, float]
    method: str
    modes: int
    truncated: bool
    dt: float
    gamma: float
    t_end: float
    band: float
    load: str
    stability_modes: int
    seconds: float

    def optimum(self, criterion: str = "settling") -> GridOptimum | None:
        """Best stable position for a criterion, None if no position qualifies.

        Parameters
        ----------
        criterion : {'settling', 'rms'}
            Smallest interpolated settling time (ties by RMS), or smallest RMS.

        Returns
        -------
        GridOptimum or None
            The position (m), the criterion's value (s or m), the settling times (s), RMS
            and peak (m), the spectral radius (dimensionless) and the tied positions (m).
        """
        if criterion not in CRITERIA:
            raise ResvibError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
        if criterion == "settling":
            key = np.where(self.stable, self.settling_time_interpolated, np.nan)
        else:
            key = np.where(self.stable, self.rms, np.nan)
        if not np.any(np.isfinite(key)):
            return None
        best = np.nanmin(key)
        candidates = np.nonzero(key == best)[0]
        i = int(candidates[np.argmin(self.rms[candidates])])
        tied = []
        if criterion == "settling":
            grid = self.settling_time[i]
            tied = [float(x) for x in self.positions[self.stable & (self.settling_time == grid)]]
        return GridOptimum(
            position=float(self.positions[i]),
            applied_position=float(self.applied_positions[i]),
            criterion=criterion, value=float(best),
            SettlingTime=_none(self.settling_time[i]),
            settling_time_interpolated=_none(self.settling_time_interpolated[i]),
            rms=float(self.rms[i]), peak_displacement=float(self.peak[i]),
            spectral_radius=float(self.spectral_radius[i]), tied=tied)

    def stable_ranges(self) -> list[tuple[float, float]]:
        """Runs of consecutive stable positions as (first, last), m.

        Returns
        -------
        list of (float, float)
            Positions, m.
        """
        ranges, start = [], None
        for i, ok in enumerate(self.stable):
            if ok and start is None:
                start = i
            if start is not None and (not ok or i == self.stable.size - 1):
                end = i if ok else i - 1
                ranges.append((float(self.positions[start]), float(self.positions[end])))
                start = None
        return ranges

    def rows(self) -> list[dict]:
        """One dict per position with the :data:`CSV_COLUMNS` keys (None for NaN).

        Returns
        -------
        list of dict
            Positions (m), settling times (s), RMS and peak (m), stable, spectral radius
            (dimensionless), worst mode.
        """
        return [
            {"position": float(self.positions[i]),
             "applied_position": float(self.applied_positions[i]),
             "SettlingTime": _none(self.settling_time[i]),
             "settling_time_interpolated": _none(self.settling_time_interpolated[i]),
             "rms": float(self.rms[i]), "peak_displacement": float(self.peak[i]),
             "stable": bool(self.stable[i]),
             "spectral_radius": float(self.spectral_radius[i]),
             "worst_mode": int(self.worst_mode[i])}
            for i in range(self.positions.size)
        ]

    def table(self) -> tuple[list[str], list[list]]:
        """(header, rows) of ``resvib place --csv``: the :meth:`rows` with units.

        Returns
        -------
        header : list of str
            ``position_m``, ``applied_position_m``, ``SettlingTime_s``, ... (the keys of
            :data:`CSV_UNITS`, each with its unit).
        rows : list of list
            One per position (m, s, dimensionless).
        """
        return ([column(key, unit) for key, unit in CSV_UNITS.items()],
                [[row[key] for key in CSV_UNITS] for row in self.rows()])

    def to_pandas(self):
        """The sweep as a pandas DataFrame: the columns of :meth:`table` (pandas is optional).

        Returns
        -------
        pandas.DataFrame
            One row per position; ``position_m``, ``SettlingTime_s``, ``rms_m``, ... (m, s,
            dimensionless).
        """
        return data_frame(*self.table())

    def to_dict(self, timings: bool = False) -> dict:
        """``resvib place --json``: setup, optima, stable ranges and the rows.

        Parameters
        ----------
        timings : bool, optional
            Add ``seconds``, the wall-clock time of the sweep (s); without it the document
            is the same bytes on every run (``resvib place --timings``).

        Returns
        -------
        dict
            Setup (dt and t_end in s), ``optimum_settling``, ``optimum_rms``,
            ``stable_ranges`` (m), ``stable_count``, ``results`` (:meth:`rows`), and
            ``seconds`` with ``timings``.
        """
        return {
            "gains": list(self.gains), "method": self.method, "modes": self.modes,
            "truncated": self.truncated, "dt": self.dt, "gamma": self.gamma,
            "t_end": self.t_end, "band": self.band, "load": self.load,
            "stability_modes": self.stability_modes,
            "optimum_settling": _optimum_dict(self.optimum("settling")),
            "optimum_rms": _optimum_dict(self.optimum("rms")),
            "stable_ranges": [list(r) for r in self.stable_ranges()],
            "stable_count": int(np.count_nonzero(self.stable)),
            "results": self.rows(),
        } | ({"seconds": self.seconds} if timings else {})

    def plot(self, ax=None, *, path=None, title: str = ""):
        """Settling time, RMS and spectral radius against the position (three axes).

        Parameters
        ----------
        ax : three matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        title : str
            Title; default the method, model and step.

        Returns
        -------
        The three axes.
        """
        from .. import plot

        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            _, axes = plot.plt.subplots(3, 1, figsize=(7.0, 7.2), sharex=True)
        x = 1e3 * self.positions
        axes[0].plot(x, self.settling_time, ".", ms=2, label="t_s on the sample grid")
        axes[0].plot(x, self.settling_time_interpolated, lw=0.8,
                     label="t_s interpolated between samples")
        best = self.optimum("settling")
        if best is not None:
            axes[0].plot(1e3 * best.position, best.value, "r*", ms=9,
                         label=f"optimum {1e3 * best.position:.1f} mm, "
                               f"{best.value:.3f} s")
        axes[0].set_ylabel("settling time (s)")
        axes[0].legend(fontsize=8)
        axes[1].semilogy(x, np.where(self.stable, self.rms, np.nan), lw=0.9, label="stable")
        axes[1].semilogy(x[~self.stable], self.rms[~self.stable], "x", color="0.6", ms=3,
                         label="not stable (run of t_end)")
        axes[1].set_ylabel("RMS of y_tip (m)")
        axes[1].legend(fontsize=8)
        axes[2].plot(x, self.spectral_radius, lw=0.9)
        axes[2].axhline(1.0, color="r", lw=0.6, label="1: the stability limit")
        axes[2].set_ylabel("spectral radius (-)")
        axes[2].legend(fontsize=8)
        axes[2].set_xlabel("position of the control force L_c (mm)")
        for one in axes:
            one.grid(alpha=0.3)
        axes[0].set_title(title or (
            f"{self.method}, {'modes=' + str(self.modes) if self.truncated else 'full model'}, "
            f"dt={self.dt:g} s, gamma={self.gamma:g}"))
        return plot.finish(axes, path, created)

    def __str__(self) -> str:
        lines = []
        for criterion in CRITERIA:
            best = self.optimum(criterion)
            lines.append(f"optimum for {criterion}: " + (
                "no stable position" if best is None else str(best)))
        lines.append(f"stable ranges (m): {number([list(r) for r in self.stable_ranges()])}")
        return "\n".join(lines)


def _optimum_dict(best: GridOptimum | None) -> dict | None:
    return None if best is None else best.to_dict()


def _figures(time, y, stable, band):
    """(grid t_s, interpolated t_s, RMS, peak) arrays for the rows of y."""
    count = y.shape[0]
    ts, tsi = np.full(count, np.nan), np.full(count, np.nan)
    for i in range(count):
        if stable[i]:
            a = envelope_settling_time(time, y[i], band)
            b = envelope_settling_time(time, y[i], band, interpolate=True)
            ts[i] = np.nan if a is None else a
            tsi[i] = np.nan if b is None else b
    return ts, tsi, np.sqrt(np.mean(y**2, axis=1)), np.max(np.abs(y), axis=1)


def _positions_chunk(plant, law, method: str, dt: float, gamma: float, steps: int,
                     pulse: np.ndarray, band: float, chunk: tuple[np.ndarray, np.ndarray]):
    """Settling times (s), RMS and peak (m) of one chunk of positions (their modal load
    rows and stability verdicts), stepped together."""
    rows, stable = chunk
    loop = pulse_loop(plant, law, rows, method, dt, gamma)
    time, y, _ = loop.histories(steps * dt, output="tip_y", reference=0.0, disturbance=pulse)
    return _figures(time, y, stable, band)


def placement_sweep(
    beam,
    gains: Sequence[float],
    positions,
    *,
    method: str = "newmark",
    modes: int | None = None,
    dt: float = 0.02,
    gamma: float = 0.0,
    t_end: float = 3.0,
    impulse: float = 1.0,
    load: str = "consistent",
    band: float = 0.02,
    stability_modes: int | None = STABILITY_MODES,
    damping_ratio: float | None = None,
    chunk: int = 128,
    executor=None,
) -> PlacementSweep:
    """Settling time, RMS, peak and stability for every position of the control force.

    The FE model is built and decomposed once; the positions are stepped together.

    Parameters
    ----------
    beam, gains, method, modes, dt, gamma, t_end, impulse, load, band
        See :func:`impulse_response`.
    stability_modes, damping_ratio
        See :func:`impulse_response`.
    positions : sequence of float
        Positions of the control force, m (0 < x <= L).
    chunk : int
        Positions stepped together (memory: about 5 chunk x modes floats).
    executor : concurrent.futures.Executor, optional
        Where the chunks of positions are stepped (None: here); the numbers are those
        of the serial run (see :func:`resvib.parallel.map_chunks`).

    Returns
    -------
    PlacementSweep
    """
    started = _time.perf_counter()
    law, dt, gamma, steps, impulse, band, plant = pulse_settings(
        beam, gains, method, modes, dt, gamma, t_end, impulse, load, band, stability_modes,
        damping_ratio)
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ResvibError(f"chunk = {chunk!r}: must be an integer >= 1")
    x = beam.check_positions(positions, "positions")
    if x.size == 0:
        raise ResvibError("positions = []: give at least one position")
    rows = beam.load_vectors(x, load, "positions") @ beam_shapes(beam, modes)
    pulse = pulse_samples(steps, impulse)
    verdicts = pulse_loop(plant, law, rows, method, dt, gamma).stability(stability_modes)
    verdicts = verdicts if isinstance(verdicts, list) else [verdicts]
    radius = np.array([v.margin for v in verdicts])
    stable = np.array([v.stable for v in verdicts])
    worst_mode = np.array([int(v.worst_mode or 0) for v in verdicts])
    slices = chunk_slices(x.size, int(chunk))
    work = functools.partial(_positions_chunk, plant, law, method, dt, gamma, steps, pulse,
                             band)
    parts = list(map_chunks(work, ((rows[sl], stable[sl]) for sl in slices),
                            executor=executor, total=len(slices), desc="positions (chunks)"))
    ts, tsi, rms_values, peak = (np.concatenate([p[i] for p in parts]) for i in range(4))
    kept = plant.n_dof if stability_modes is None else min(int(stability_modes), plant.n_dof)
    return PlacementSweep(
        positions=x, applied_positions=beam.applied_positions(x, load), settling_time=ts,
        settling_time_interpolated=tsi, rms=rms_values, peak=peak, spectral_radius=radius,
        stable=stable, worst_mode=worst_mode, gains=law.gains, method=method,
        modes=plant.n_dof, truncated=plant.n_dof < beam.bending_model().n_dof, dt=dt,
        gamma=gamma, t_end=steps * dt, band=band, load=load, stability_modes=kept,
        seconds=_time.perf_counter() - started,
    )


# ============================================================== optimisation
@dataclass(frozen=True)
class PlacementOptimum:
    """Result of :func:`optimise_placement`.

    Attributes
    ----------
    position : float
        Optimal position of the control force, m.
    gains : (Kp, Ki, Kd)
        The gains (optimised too if asked), N/m, N/(m s), N s/m.
    criterion : str
        ``settling`` (interpolated settling time, s) or ``rms`` (m).
    value : float
        The criterion at the optimum (s for ``settling``, m for ``rms``).
    figures : dict
        :meth:`ImpulseResponse.to_dict` at the optimum.
    grid_position, grid_value : float
        The best grid point that bracketed the search, m and criterion units.
    bracket : (float, float)
        Interval of the continuous search, m.
    evaluations : int
        Loop evaluations of the continuous search.
    seconds : float
        Wall-clock time, s.
    """

    position: float
    gains: tuple[float, float, float]
    criterion: str
    value: float
    figures: dict
    grid_position: float
    grid_value: float
    bracket: tuple[float, float]
    evaluations: int
    seconds: float

    def to_dict(self, timings: bool = False) -> dict:
        """JSON-ready form.

        Parameters
        ----------
        timings : bool, optional
            Add ``seconds``, the wall-clock time of the search (s); without it the
            document is the same bytes on every run.

        Returns
        -------
        dict
            The attributes (m, s and the gains' units as in the class).
        """
        return {"position": self.position, "gains": list(self.gains),
                "criterion": self.criterion, "value": self.value, "figures": self.figures,
                "grid_position": self.grid_position, "grid_value": self.grid_value,
                "bracket": list(self.bracket), "evaluations": self.evaluations,
                } | ({"seconds": self.seconds} if timings else {})

    def __str__(self) -> str:
        return (f"best position {1e3 * self.position:.3f} mm for {self.criterion}: "
                f"{self.value:.6g} ({self.evaluations} evaluations, {self.seconds:.2f} s)")


def optimise_placement(
    beam,
    gains: Sequence[float],
    *,
    criterion: str = "settling",
    bounds: tuple[float, float] | None = None,
    grid: int = 64,
    sweep: PlacementSweep | None = None,
    vary_gains: bool = False,
    gain_bounds: Sequence[tuple[float, float]] | None = None,
    tolerance: float = 1e-5,
    **options,
) -> PlacementOptimum:
    """Continuous optimisation of the control-force position (and optionally the gains).

    A grid (``sweep``, or ``grid`` equally spaced positions over ``bounds``) brackets the
    best stable position; ``scipy.optimize.minimize_scalar`` (bounded Brent) then refines
    it between the neighbouring grid points, with consistent nodal loads so that the
    criterion is continuous in x. With ``vary_gains`` Nelder-Mead then moves (x, Kp, Ki,
    Kd) together within ``bounds`` and ``gain_bounds``. Unstable or unsettled points are
    penalised above every feasible value, so the result is always stable; it is never
    worse than the best grid point.

    Parameters
    ----------
    beam : Beam
        The beam.
    gains : (Kp, Ki, Kd)
        Gains (the start when ``vary_gains``), N/m, N/(m s), N s/m.
    criterion : {'settling', 'rms'}
        Interpolated settling time (s) or RMS of y_tip (m).
    bounds : (float, float), optional
        Search interval, m; default (L/grid, L).
    grid : int
        Grid points when no ``sweep`` is given (>= 3).
    sweep : PlacementSweep, optional
        A sweep to bracket from (its gains and setup should match ``options``).
    vary_gains : bool
        Optimise the gains too.
    gain_bounds : three (low, high) pairs, optional
        Gain box for ``vary_gains``; default (0, 4 |g| + 1) each.
    tolerance : float
        Position tolerance of the bounded search, m.
    **options
        ``method``, ``modes``, ``dt``, ``gamma``, ``t_end``, ``impulse``, ``band``,
        ``stability_modes``, ``damping_ratio`` of :func:`impulse_response` (``load`` is
        ``consistent``).

    Returns
    -------
    PlacementOptimum

    Raises
    ------
    ResvibError
        For a bad criterion, bounds or grid, or when no grid point is stable.
    """
    import scipy.optimize

    started = _time.perf_counter()
    if criterion not in CRITERIA:
        raise ResvibError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
    if "load" in options:
        raise ResvibError("load: optimise_placement uses consistent loads (continuous in x)")
    gains = as_pid(gains).gains
    length = beam.length
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 3:
        raise ResvibError(f"grid = {grid!r}: must be an integer >= 3")
    if bounds is None:
        bounds = (length / grid, length)
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ResvibError(f"bounds = {bounds!r}: must be (low, high) in m") from None
    if not (0.0 < lo < hi <= length * (1 + 1e-9)):
        raise ResvibError(f"bounds = {bounds!r}: must satisfy 0 < low < high <= L = {length} m")
    tolerance = check_positive("tolerance", tolerance)
    if sweep is None:
        sweep = placement_sweep(beam, gains, np.linspace(lo, hi, int(grid)), **options)
    key = sweep.settling_time_interpolated if criterion == "settling" else sweep.rms
    key = np.where(sweep.stable & (sweep.positions >= lo) & (sweep.positions <= hi), key, np.nan)
    if not np.any(np.isfinite(key)):
        raise ResvibError(
            f"bounds = ({lo}, {hi}): no grid position gives a stable, settled loop with "
            f"gains {list(gains)}"
        )
    i = int(np.nanargmin(key))
    penalty = 10.0 * float(np.nanmax(key)) + 1.0
    evaluations = 0

    def evaluate(x: float, g) -> tuple[float, ImpulseResponse]:
        nonlocal evaluations
        evaluations += 1
        response = impulse_response(beam, g, x, load="consistent", **options)
        value = (response.settling_time_interpolated if criterion == "settling"
                 else response.rms)
        if not response.stable or value is None:
            return penalty + response.spectral_radius, response
        return float(value), response

    left = float(sweep.positions[max(i - 1, 0)])
    right = float(sweep.positions[min(i + 1, sweep.positions.size - 1)])
    left, right = max(left, lo), min(right, hi)
    best_x, best_g = float(sweep.positions[i]), gains
    best_value, best_response = evaluate(best_x, gains)
    if right > left:
        found = scipy.optimize.minimize_scalar(
            lambda x: evaluate(float(x), gains)[0], bounds=(left, right), method="bounded",
            options={"xatol": tolerance})
        value, response = evaluate(float(found.x), gains)
        if value < best_value:
            best_x, best_value, best_response = float(found.x), value, response
    if vary_gains:
        if gain_bounds is None:
            gain_bounds = [(0.0, 4.0 * abs(g) + 1.0) for g in gains]
        box = [(lo, hi)] + [tuple(float(v) for v in pair) for pair in gain_bounds]
        if len(box) != 4 or any(len(pair) != 2 or pair[1] <= pair[0] for pair in box):
            raise ResvibError(f"gain_bounds = {gain_bounds!r}: must be three (low, high) pairs")
        start = np.array([best_x, *best_g], dtype=float)
        found = scipy.optimize.minimize(
            lambda v: evaluate(float(v[0]), tuple(v[1:]))[0], start, method="Nelder-Mead",
            bounds=box, options={"maxfev": 300, "xatol": tolerance, "fatol": 1e-6})
        value, response = evaluate(float(found.x[0]), tuple(found.x[1:]))
        if value < best_value:
            best_x, best_g, best_value, best_response = (
                float(found.x[0]), tuple(float(v) for v in found.x[1:]), value, response)
    if not best_response.stable:
        raise ResvibError("optimise_placement: no stable optimum found")
    return PlacementOptimum(
        position=best_x, gains=tuple(best_g), criterion=criterion, value=best_value,
        figures=best_response.to_dict(), grid_position=float(sweep.positions[i]),
        grid_value=float(key[i]), bracket=(left, right), evaluations=evaluations,
        seconds=_time.perf_counter() - started,
    )
