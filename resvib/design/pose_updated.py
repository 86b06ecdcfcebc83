"""Pose-updated moves of a spatial frame: the frame carried along its joint path, solved.

The frozen-pose solution (:func:`resvib.design.move` on ``frame.posed(stop)``) solves the
linear model of the stop pose under the tangential inertia loads of the commanded joint
accelerations. :func:`pose_updated_move` moves the frame instead: every joint follows one
trapezoidal timing with its own travel, the frame's equations are re-evaluated along the
path (:class:`~resvib.systems.frame3d_path.FramePath`, the floating-frame formulation
and its terms) and stepped in time (:func:`resvib.solvers.varying.newmark_varying`, the
grid split at the profile breaks); the frozen pose is solved on the same grid and in
closed form (:class:`~resvib.solvers.modal.ModalSolver`) for the comparison.
:func:`path_history` is one time-stepped solution; :class:`SensorHistory` holds it at the
judged output, :class:`PoseUpdatedMove` both solutions and their residuals. The run ends
at :func:`resvib.signals.run_end` on :func:`resvib.signals.time_grid`, as every move.

By default (``solution="reduced"``) both time-stepped solutions run on a basis over the
path (:mod:`resvib.solvers.reduced`): the lowest modes at states along the move and the
static responses to its loads, the frame evaluated at anchors at most ``anchor_step``
apart and interpolated between them, each with two convergence checks (half the modes
per state; every other anchor, Richardson) that it reports, and warns past 1 %; ``solution="full"``
steps every coordinate and evaluates the frame at every step (the reproductions).
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, ResvibWarning, check_count, check_memory, check_positive
from ..metrics import window_rms
from ..motion import TrapezoidalProfile, trapezoidal_batch
from ..notation import profile_from_notation
from ..signals import run_end, time_grid
from ..solvers.modal import ModalSolver
from ..solvers.reduced import newmark_reduced, path_basis
from ..solvers.resolution import check_resolution
from ..solvers.varying import SteppedResponse, newmark_varying, split_grid
from ..systems.frame3d import Frame3D
from ..systems.frame3d_path import TERMS, FramePath

__all__ = ["ANCHOR_STEP", "BASIS_MODES", "BASIS_STATES", "REDUCED_WARNING", "SOLUTIONS",
           "PoseUpdatedMove", "ReducedCheck", "SensorHistory", "path_history",
           "pose_updated_move"]

#: The reduced solution's basis: this many lowest modes at each of BASIS_STATES states
#: along the move (and the static responses to the load there).
BASIS_MODES = 8
#: States where the basis is sampled, evenly spaced in time over the move (both ends).
BASIS_STATES = 3
#: Longest time between two evaluations of the full frame in the reduced solution, s.
ANCHOR_STEP = 0.05
#: The time-stepped solutions of :func:`pose_updated_move`.
SOLUTIONS = ("reduced", "full")
#: Relative change (dimensionless) of the RMS in a reduced solution's convergence
#: checks beyond which it warns.
REDUCED_WARNING = 0.01


@dataclass(frozen=True)
class ReducedCheck:
    """How the reduced pose-updated solution was made and how well it has converged.

    Attributes
    ----------
    size : int
        Basis vectors.
    half : int
        Vectors of the leading basis with half the modes per state.
    anchors : int
        Evaluations of the full frame (anchors, one per side at a break).
    basis_change : float
        Residual-window RMS of the difference of a_R between the half basis and the whole
        one, relative to the RMS of a_R (dimensionless): the convergence estimate in the
        number of basis vectors (it bounds the change of the RMS).
    anchor_change : float
        The same between every other anchor and all of them, over 2^4 - 1 (dimensionless):
        the Richardson estimate of the error of the interpolation in time, which is
        fourth order in the anchor spacing.
    """

    size: int
    half: int
    anchors: int
    basis_change: float
    anchor_change: float

    def __str__(self) -> str:
        return (f"{self.size} basis vectors (a_R changes by {self.basis_change:.1e} of its "
                f"RMS from {self.half}), {self.anchors} evaluations of the frame "
                f"(interpolation error about {self.anchor_change:.1e} of it)")

    def to_dict(self) -> dict:
        """The check as numbers.

        Returns
        -------
        dict
            ``basis_vectors``, ``half_basis_vectors``, ``anchors`` (counts) and the two
            relative RMS changes (dimensionless).
        """
        return {"basis_vectors": self.size, "half_basis_vectors": self.half,
                "anchors": self.anchors, "rms_change_from_half_basis": self.basis_change,
                "rms_change_from_half_anchors": self.anchor_change}


@dataclass(frozen=True, eq=False)
class SensorHistory:
    """One solution of a move at the judged output.

    Attributes
    ----------
    label : str
        ``pose-updated`` or ``frozen``.
    time : ndarray
        Sample times, s.
    displacement : ndarray
        Elastic displacement of the output along its turning direction, m.
    acceleration : ndarray
        Its absolute acceleration a_R, m/s^2.
    rms_displacement : float
        Residual-window RMS of the displacement, m.
    rms_acceleration : float
        Residual-window RMS of a_R (trapezoidal rule on the samples), m/s^2.
    elapsed : float
        Wall-clock time of the run, s.
    response : SteppedResponse
        The coordinates (in the bodies' frames of the stop pose at the end).
    check : ReducedCheck or None
        A reduced solution's convergence checks (None for the full solution).
    """

    label: str
    time: np.ndarray
    displacement: np.ndarray
    acceleration: np.ndarray
    rms_displacement: float
    rms_acceleration: float
    elapsed: float
    response: SteppedResponse = field(repr=False)
    check: ReducedCheck | None = None

    def to_dict(self, timings: bool = False) -> dict:
        """RMS values (SI); the run time only when asked (a result document is the same
        bytes on every run).

        Parameters
        ----------
        timings : bool, optional
            Add ``elapsed_s``, the wall-clock time of the run (s).

        Returns
        -------
        dict
            ``rms_displacement`` (m), ``rms_acceleration`` (m/s^2), ``factorizations``,
            and ``elapsed_s`` (s) with ``timings``.
        """
        out = {"rms_displacement": self.rms_displacement,
               "rms_acceleration": self.rms_acceleration,
               "factorizations": self.response.factorizations}
        if self.check is not None:
            out["reduced"] = self.check.to_dict()
        if timings:
            out["elapsed_s"] = self.elapsed
        return out

    def history(self) -> tuple[list[str], np.ndarray]:
        """(header, rows) of the samples.

        Returns
        -------
        header : list of str
            ``t_s``, ``displacement_m`` and ``acceleration_m_s2`` (the elastic displacement
            of the judged output and its absolute acceleration a_R).
        rows : ndarray, shape (N, 3)
            One row per sample: t in s, the displacement in m, a_R in m/s^2.
        """
        return (["t_s", "displacement_m", "acceleration_m_s2"],
                np.column_stack([self.time, self.displacement, self.acceleration]))

    def to_pandas(self):
        """The samples as a pandas DataFrame: the columns of :meth:`history` (pandas
        optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s``, ``displacement_m``, ``acceleration_m_s2`` (s, m, m/s^2).
        """
        from ..interop import data_frame

        return data_frame(*self.history())

    def to_control(self):
        """The samples as python-control's ``TimeResponseData`` (imported there).

        Returns
        -------
        control.TimeResponseData
            Times in s; the displacement (m) and a_R (m/s^2) as outputs, by column name.
        """
        from ..interop import history_response

        return history_response(*self.history(), title=f"{self.label} move")

    def __str__(self) -> str:
        return (f"{self.label}: RMS a_R {self.rms_acceleration:.6g} m/s^2, RMS d_R "
                f"{self.rms_displacement:.6g} m")


@dataclass(frozen=True, eq=False)
class PoseUpdatedMove:
    """A simultaneous multi-axis move solved pose-updated and frozen, and their residuals.

    Attributes
    ----------
    notation : str
        The thesis notation of the profile timing.
    profile : TrapezoidalProfile
        The first joint's profile (rad, s); every joint shares its timing.
    travels : tuple of float
        Travel of every joint, rad.
    start, stop : tuple of float
        Start and stop pose, rad (joint angles of the frame given).
    t_res : float
        Residual window length, s.
    dt : float
        Time step, s.
    terms : tuple of str
        The rigid-motion terms kept (:data:`~resvib.systems.frame3d_path.TERMS`).
    stiffening : bool
        Whether the centrifugal geometric stiffness was added.
    update_every : int
        Steps between re-evaluations of the matrices.
    timing_frequency : float
        f1 at the stop pose (undamped) whose half period t_1h timed the profile, Hz.
    updated : SensorHistory
        The pose-updated solution.
    frozen : SensorHistory
        The frozen-pose solution on the same grid (stop-pose matrices, tangential
        loads only: resvib's frozen Newmark).
    frozen_exact : tuple of float
        (RMS displacement m, RMS acceleration m/s^2) of the frozen pose in closed form
        (the modal engine of :func:`resvib.design.move`).
    solution : str
        ``reduced`` (on a basis over the path, :mod:`resvib.solvers.reduced`) or ``full``
        (every coordinate stepped, the matrices at every step).
    checks : tuple of ReducedCheck
        The reduced solution's convergence checks (updated, frozen); empty when full.
    """

    notation: str
    profile: TrapezoidalProfile
    travels: tuple[float, ...]
    start: tuple[float, ...]
    stop: tuple[float, ...]
    t_res: float
    dt: float
    terms: tuple[str, ...]
    stiffening: bool
    update_every: int
    timing_frequency: float
    updated: SensorHistory
    frozen: SensorHistory
    frozen_exact: tuple[float, float]
    solution: str = "full"
    checks: tuple = ()

    @property
    def rms_acceleration(self) -> float:
        """Residual RMS of a_R of the pose-updated solution, m/s^2."""
        return self.updated.rms_acceleration

    @property
    def difference(self) -> float:
        """Pose-updated minus frozen (same grid) residual RMS of a_R, m/s^2."""
        return self.updated.rms_acceleration - self.frozen.rms_acceleration

    @property
    def relative_difference(self) -> float:
        """:attr:`difference` relative to the frozen RMS, dimensionless."""
        return self.difference / self.frozen.rms_acceleration

    def to_dict(self, timings: bool = False) -> dict:
        """The move and both solutions (SI; angles also in degrees).

        Parameters
        ----------
        timings : bool, optional
            Add each solution's wall-clock run time ``elapsed_s`` (s); without it the
            document is the same bytes on every run.

        Returns
        -------
        dict
            Profile times (s), travels (rad and deg), f1 (Hz), t_1h (s), both RMS of each
            solution (m, m/s^2), the closed-form frozen RMS, the difference (m/s^2) and
            relative difference (dimensionless), the terms, the run times (s) and the
            ``solution`` (each reduced solution with its checks under ``reduced``).
        """
        p = self.profile
        return {
            "notation": self.notation, "t_acc": p.t_acc, "t_con": p.t_con,
            "t_dec": p.t_dec, "t_move": p.t_move, "t_res": self.t_res, "dt": self.dt,
            "travels_rad": list(self.travels),
            "travels_deg": [math.degrees(v) for v in self.travels],
            "start_deg": [math.degrees(v) for v in self.start],
            "stop_deg": [math.degrees(v) for v in self.stop],
            "timing_frequency_hz": self.timing_frequency,
            "t_1h": 0.5 / self.timing_frequency,
            "terms": list(self.terms), "stiffening": self.stiffening,
            "update_every": self.update_every,
            "updated": self.updated.to_dict(timings), "frozen": self.frozen.to_dict(timings),
            "frozen_exact": {"rms_displacement": self.frozen_exact[0],
                             "rms_acceleration": self.frozen_exact[1]},
            "difference": self.difference, "relative_difference": self.relative_difference,
            "solution": self.solution,
        }

    def history(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of both solutions on their common grid (``move --csv``).

        Returns
        -------
        header : list of str
            ``t_s``, then ``updated_m`` and ``updated_acc_m_s2`` (the pose-updated elastic
            displacement of the judged output and its absolute acceleration a_R), and
            ``frozen_m``, ``frozen_acc_m_s2`` (the frozen pose, same grid).
        rows : list of list of float
            One row per sample: t in s, displacements in m, accelerations in m/s^2.
        """
        return (["t_s", "updated_m", "updated_acc_m_s2", "frozen_m", "frozen_acc_m_s2"],
                np.column_stack([self.updated.time, self.updated.displacement,
                                 self.updated.acceleration, self.frozen.displacement,
                                 self.frozen.acceleration]).tolist())

    def to_pandas(self):
        """Both solutions as a pandas DataFrame: the columns of :meth:`history` (pandas
        optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s``, then the displacement (m) and a_R (m/s^2) of the pose-updated and of
            the frozen solution.
        """
        from ..interop import data_frame

        return data_frame(*self.history())

    def to_control(self):
        """Both solutions as python-control's ``TimeResponseData`` (imported there).

        Returns
        -------
        control.TimeResponseData
            Times in s; the columns of :meth:`history` as outputs, by name.
        """
        from ..interop import history_response

        return history_response(*self.history(), title=f"pose-updated move {self.notation}")

    def plot(self, ax=None, *, path=None):
        """The sensor's absolute acceleration a_R of both solutions over the run.

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes.
        """
        from .. import plot

        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            _, axes = plot.plt.subplots(figsize=(6.4, 3.6))
        for history in (self.frozen, self.updated):
            axes.plot(history.time, history.acceleration, lw=1, label=history.label)
        axes.axvline(self.profile.t_move, color="grey", ls=":", lw=0.8)
        axes.set_xlabel("time (s)")
        axes.set_ylabel("a_R (m/s²)")
        axes.set_title(f"{self.notation}: residual RMS {self.updated.rms_acceleration:.4g} "
                       f"(updated) vs {self.frozen.rms_acceleration:.4g} m/s² (frozen)")
        axes.grid(True, alpha=0.3)
        axes.legend()
        return plot.finish(axes, path, created)

    def __str__(self) -> str:
        p = self.profile
        return (f"{self.notation}: t_acc {p.t_acc:.6g} s, t_dec {p.t_dec:.6g} s, t_m "
                f"{p.t_move:.6g} s, f1 {self.timing_frequency:.6g} Hz, dt {self.dt:.6g} s\n"
                f"  {self.updated}\n  {self.frozen}\n"
                f"  frozen closed form: RMS a_R {self.frozen_exact[1]:.6g} m/s^2\n"
                f"  updated - frozen: {self.difference:+.6g} m/s^2 "
                f"({100 * self.relative_difference:+.3f} %); terms "
                f"{', '.join(self.terms) or 'none'}"
                f"{' + stiffening' if self.stiffening else ''}"
                + (f"\n  reduced: {self.checks[0]}" if self.checks else "\n  full solution"))


def path_history(path: FramePath, travels: Sequence[float], profile: TrapezoidalProfile, *,
                 t_res: float = 1.0, dt: float = 0.0025, update_every: int = 1,
                 split_breaks: bool = True, frozen: bool = False,
                 label: str | None = None, solution: str = "reduced") -> SensorHistory:
    """One time-stepped solution of a move ending at ``path``'s reference pose.

    Joint j travels ``travels[j]`` with ``profile``'s timing and arrives at the reference
    pose of ``path`` (its frame is the frame at the stop pose); the judged output is
    sampled at every step and its residual RMS taken over [t_m, t_m + t_res].

    Parameters
    ----------
    path : FramePath
        The frame at the stop pose, with the terms it keeps.
    travels : sequence of float
        Travel of every joint, rad.
    profile : TrapezoidalProfile or sequence of motion profiles
        The timing (its own travel is not used), s; or every joint's own profile (of its
        travel, rad: a multi-axis move's ``profiles``), the run then ends with the last.
    t_res : float
        Residual window, s.
    dt : float
        Time step, s.
    update_every : int
        Evaluate the rate operators every this many steps and interpolate them between;
        the pose (T and the constant matrices' T^T X T) is exact at every step.
    split_breaks : bool
        Split the grid at the profile breaks (see :func:`pose_updated_move`).
    frozen : bool
        Hold the geometry at the stop pose (the rates still come from the path; with no
        terms kept this is the frozen-pose model).
    label : str, optional
        Default ``frozen`` or ``pose-updated``.
    solution : str
        ``reduced`` (a basis over the path, with its checks in ``check``) or ``full``
        (see :func:`pose_updated_move`); ``update_every`` and ``split_breaks`` are the
        full solution's.

    Returns
    -------
    SensorHistory
    """
    t_res, dt = check_positive("t_res", t_res), check_positive("dt", dt)
    _check_solution(solution, update_every, split_breaks)
    for one in profile if isinstance(profile, (list, tuple)) else [profile]:
        check_resolution("newmark", dt, one.breaks, exact=False)
    if solution == "reduced":
        return _reduced_history(path, travels, profile, t_res=t_res, dt=dt, frozen=frozen,
                                label=label)
    return _history(path, travels, profile, t_res=t_res, dt=dt, update_every=update_every,
                    split_breaks=split_breaks, frozen=frozen, label=label)


def _check_solution(solution: str, update_every: int, split_breaks: bool) -> None:
    if solution not in SOLUTIONS:
        raise ResvibError(f"solution = {solution!r}: choose one of {', '.join(SOLUTIONS)}")
    if solution == "reduced" and (update_every != 1 or not split_breaks):
        raise ResvibError("update_every/split_breaks: options of the full solution (the "
                          "reduced one interpolates along the pieces between the breaks); "
                          "give solution='full'")


def _timing(path: FramePath, travels, profile, t_res: float, dt: float):
    """Every joint's profile, t_m, the breaks and the run's end of a move (its memory
    admitted before anything is built: q, q', q'' of every step, the sensor's y and a)."""
    travels = np.atleast_1d(np.asarray(travels, dtype=float)).ravel()
    if isinstance(profile, (list, tuple)):  # every joint its own profile
        profiles = list(profile)
        t_move = max(float(p.t_move) for p in profiles)
        edges = np.unique(np.concatenate([np.append(p.breaks, p.t_move) for p in profiles]))
        edges = edges[np.append(True, np.diff(edges) > 1e-12 * max(t_move, 1.0))]
    else:
        profiles = [TrapezoidalProfile(float(d), profile.t_acc, profile.t_con, profile.t_dec)
                    for d in travels]
        t_move = profile.t_move
        edges = profile.breaks.tolist() + [profile.t_move]
    end = run_end(t_move, t_res, dt)
    check_memory(8.0 * (end / dt + 1) * (3 * path.n_dof + 4), f"a pose-updated move of "
                 f"{end / dt:.3g} steps (dt = {dt:g} s) x {path.n_dof} degrees of freedom")
    return travels, profiles, t_move, [float(b) for b in edges], end


def _history(path: FramePath, travels, profile: TrapezoidalProfile, *, t_res: float, dt: float,
             update_every: int, split_breaks: bool, frozen: bool = False,
             label: str | None = None) -> SensorHistory:
    """:func:`path_history` on inputs checked by its caller (the full solution)."""
    travels, profiles, t_move, edges, end = _timing(path, travels, profile, t_res, dt)
    system = path.along(profiles, -travels, frozen=frozen, update_every=update_every)
    times = time_grid(end, dt)
    breaks = edges if split_breaks else None
    started = _time.perf_counter()
    grid = split_grid(times, breaks)[0]
    system.prepare(grid, breaks or ())
    y, a = np.empty(grid.size), np.empty(grid.size)

    def observe(k, t, q, qd, qdd):  # the sensor as the step is taken: the path still
        y[k], a[k] = path.sensor(*system.state(t, 1), q, qd, qdd)  # holds T, T', T''

    response = newmark_varying(system, times, breaks=breaks, observe=observe)
    elapsed = _time.perf_counter() - started
    return SensorHistory(label or ("frozen" if frozen else "pose-updated"), response.time, y, a,
                         window_rms(response.time, y, t_move, t_res),
                         window_rms(response.time, a, t_move, t_res), elapsed, response)


def _reduced_history(path: FramePath, travels, profile: TrapezoidalProfile, *, t_res: float,
                     dt: float, frozen: bool = False, basis_modes: int = BASIS_MODES,
                     anchor_step: float = ANCHOR_STEP,
                     label: str | None = None) -> SensorHistory:
    """:func:`path_history` on a basis over the path (:mod:`resvib.solvers.reduced`), and
    its convergence checks."""
    travels, profiles, t_move, breaks, end = _timing(path, travels, profile, t_res, dt)
    started = _time.perf_counter()
    system = path.along(profiles, -travels, frozen=frozen)
    times = time_grid(end, dt)
    system.prepare(split_grid(times, breaks)[0], breaks)
    states = np.linspace(0.0, t_move, BASIS_STATES)
    modes = min(check_count("basis_modes", basis_modes), path.n_dof)
    basis = path_basis(system, states, modes)
    half = basis.groups[max(1, modes // 2)]

    def outputs(t: float, side: int):
        y, rigid, a_q, a_qd, a_qdd = path.sensor_rows(*system.state(t, side))
        zero = np.zeros_like(y)
        return np.array([0.0, rigid]), np.array([[y, a_q], [zero, a_qd], [zero, a_qdd]])

    run = newmark_reduced(system, basis.vectors, times, breaks=breaks,
                          anchor_step=anchor_step, outputs=outputs, sizes=(half, basis.size))
    small, whole = run.responses
    elapsed = _time.perf_counter() - started
    time, y, a = whole.time, whole.outputs[:, 0], whole.outputs[:, 1]
    v = basis.vectors
    response = SteppedResponse(time, whole.p @ v.T, whole.pd @ v.T, whole.pdd @ v.T,
                               whole.on_grid, whole.at_break, whole.factorizations)
    rms_a = window_rms(time, a, t_move, t_res)

    def change(other) -> float:  # the RMS of the difference (no cancellation of errors)
        gap = window_rms(time, other.outputs[:, 1] - a, t_move, t_res)
        return gap / rms_a if rms_a else 0.0

    # the interpolation is fourth order: every other anchor is 2^4 times further off, so
    # the error of all of them is about the difference over 2^4 - 1 (Richardson)
    check = ReducedCheck(basis.size, half, run.anchors, change(small),
                         change(run.coarse) / 15.0)
    label = label or ("frozen" if frozen else "pose-updated")
    worst = max(check.basis_change, check.anchor_change)
    if worst > REDUCED_WARNING:
        warnings.warn(ResvibWarning(
            f"the reduced {label} solution may be off by {worst:.2g} of its residual RMS "
            "(its a_R changes by as much from half its basis, or its interpolation between "
            "evaluations of the frame is estimated that far off); solve it with "
            "solution='full' (--pose-model updated-full)"), stacklevel=3)
    return SensorHistory(label, time, y, a, window_rms(time, y, t_move, t_res), rms_a,
                         elapsed, response, check)


def pose_updated_move(frame: Frame3D, start: Sequence[float], stop: Sequence[float],
                      notation: str, *, t_res: float = 1.0, dt: float = 0.0025,
                      terms: Sequence[str] = TERMS, stiffening: bool = False,
                      update_every: int = 1, split_breaks: bool = True,
                      modes: int = 20, solution: str = "reduced",
                      basis_modes: int = BASIS_MODES,
                      anchor_step: float = ANCHOR_STEP) -> PoseUpdatedMove:
    """A simultaneous move of every joint from ``start`` to ``stop``, pose-updated.

    Every joint follows the notation's trapezoidal profile (one timing, t_jh from the
    undamped modes at the stop pose as in :meth:`Frame3D.motion_setup`) with its own
    travel ``stop - start``. The frame is carried along the path in the frames of its
    stop pose (:mod:`resvib.systems.frame3d_path`) and stepped at ``dt``; the frozen-pose
    solution is computed on the same grid and in closed form for the comparison.

    Parameters
    ----------
    frame : Frame3D
        The frame at its zero pose (the angles are measured from it).
    start, stop : sequence of float
        Joint angles of the start and stop pose, rad.
    notation : str
        The profile timing, e.g. ``"[*,0,2t1h,1.5]"``.
    t_res : float
        Residual window, s.
    dt : float
        Time step, s (the thesis' 2.5 ms by default).
    terms : sequence of str
        Rigid-motion terms kept (:data:`~resvib.systems.frame3d_path.TERMS`, all by default).
    stiffening : bool
        Add the centrifugal geometric stiffness.
    update_every : int
        Evaluate the rate operators (gyroscopic, Euler, centrifugal, stiffening) every
        this many steps and interpolate them linearly between; the pose part of the
        matrices and the load are exact at every step.
    split_breaks : bool
        Split the grid at the profile breaks (second order through them); ``False``
        samples right-continuously on the grid like :func:`resvib.solvers.stepping.newmark`.
    modes : int
        Modes of the frozen closed form.
    solution : str
        ``reduced`` (default): both time-stepped solutions on a basis over the path,
        :data:`BASIS_MODES` modes at :data:`BASIS_STATES` states and the static responses,
        the frame evaluated every ``anchor_step`` at most, with their convergence checks
        (a :class:`~resvib.errors.ResvibWarning` past 1 %); ``full``: every coordinate
        stepped and the matrices evaluated at every step (the reproductions' solution).
    basis_modes : int
        Modes per state of the reduced basis.
    anchor_step : float
        Longest time between two evaluations of the frame in the reduced solution, s.

    Returns
    -------
    PoseUpdatedMove
    """
    _check_solution(solution, update_every, split_breaks)
    t_res = check_positive("t_res", t_res)
    dt = check_positive("dt", dt)
    theta0, theta1 = frame.joint_angles(start), frame.joint_angles(stop)
    posed = frame.posed(theta1)
    travels = theta1 - theta0
    setup = posed.motion_setup(modes=modes)
    profile = profile_from_notation(notation, float(travels[0]), setup.half_periods)
    check_resolution("newmark", dt, profile.breaks, [setup.timing_frequency_hz], exact=False)
    checks: tuple = ()
    if solution == "full":
        options = {"t_res": t_res, "dt": dt, "update_every": update_every,
                   "split_breaks": split_breaks}
        updated = _history(FramePath(posed, terms, stiffening), travels, profile, **options)
        frozen = _history(FramePath(posed, ()), travels, profile, frozen=True, **options)
    else:
        options = {"t_res": t_res, "dt": dt, "basis_modes": basis_modes,
                   "anchor_step": check_positive("anchor_step", anchor_step)}
        updated = _reduced_history(FramePath(posed, terms, stiffening), travels, profile,
                                   **options)
        frozen = _reduced_history(FramePath(posed, ()), travels, profile, frozen=True,
                                  **options)
        checks = (updated.check, frozen.check)
    solver = ModalSolver(setup.model, dict(zip(setup.inputs, travels.tolist(), strict=True)))
    row = setup.model.output_row(setup.output)
    batch = trapezoidal_batch(1.0, [profile.t_acc], [profile.t_con], [profile.t_dec])
    rms_d, rms_a = solver.residual_rms(batch, t_res, row)
    return PoseUpdatedMove(notation, profile, tuple(travels.tolist()), tuple(theta0.tolist()),
                           tuple(theta1.tolist()), t_res, dt,
                           tuple(t for t in TERMS if t in terms), bool(stiffening),
                           int(update_every), setup.timing_frequency_hz, updated, frozen,
                           (float(rms_d[0]), float(rms_a[0])), solution, checks)
