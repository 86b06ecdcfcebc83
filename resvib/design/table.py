"""The design table: a profile table for a motion controller, one row per method.

For a system driven by a motion (any :func:`~resvib.design.motion_setup`), a travel and
the drive's limits, :func:`design` computes a move per method and judges each the same
way, in closed form (the engine, :mod:`resvib.design.engine`):

- ``rigid``: the time-optimal move under the limits alone (bang-coast-bang; with a jerk
  limit the seven-phase S-curve that Ruckig plans), the move a controller makes
  without a model of the structure, and the reference of ``added_time``;
- ``rule``, ``rule-next``: the thesis' rule, the shortest move with t_dec = 2k t_1h, k the
  smallest whole number (>= 1) whose t_dec is not shorter than the rigid move's (so the
  rule does not force a slower move), and the next multiple 2(k + 1) t_1h;
- ``zero``: the shortest move that leaves the target modes exactly at rest (damped);
- ``zv``, ``zvd``, ``ei``: the rigid move convolved with the shapers of the target modes
  (:mod:`resvib.design.shapers`), which keeps every limit (positive amplitudes summing to 1);
  the other shapers (``zvdd``, ``mzv``, ``2hump-ei``, ``3hump-ei``, any case, Klipper's
  ``2hump_ei``/``3hump_ei`` too) are rows of the same kind when named (``all`` keeps the
  eight :data:`DESIGN_METHODS`). Each shaper is designed for the model's own damping
  ratio of each target mode (Klipper's default is 0.1) and, with several target modes,
  is their convolution (one shaper per mode);
- ``optimal``: with ``max_residual`` (epsilon): the shortest move whose residual RMS
  stays <= epsilon at the nominal frequencies and at +-``robust``; without it, the
  move of the smallest worst residual over 1 + [-robust, robust] (every mode scaled)
  that is no longer than ``max_time`` (default: the rule's t_m), i.e. as short as the
  thesis rule and never louder than it within the band. CasADi/IPOPT, multi-start.

With several driven inputs (a robot's joints) every row above moves them with one
timing; with ``synchronization="time"`` or ``"none"`` ``rigid`` is Ruckig's synchronised
move and ``optimal`` per-joint S-curves (:mod:`resvib.design.multiaxis`), each row then
carrying every joint's profile (:attr:`DesignRow.move`).

Each row reports the residual RMS (displacement and acceleration) at the model's
frequencies, the worst over +-``band`` frequency error, mode 1's residual vibration
(a fraction of a step's) and its insensitivity band at ``tolerance``, and the time added
to the rigid move; :func:`verify` re-simulates a row by the sampled exact solution and by
Newmark at a fine step. :func:`ruckig_profile` reads a Ruckig trajectory (the optional
``ruckig`` package) as a profile, so that Ruckig's moves are judged the same way. This
room imports the metrics, the solvers and the other rooms of the design package.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_positive
from ..metrics import residual_metrics
from ..motion import SCurveProfile
from ..names import DESIGN_METHODS, SHAPER_NAMES
from ..signals import PiecewisePolynomial, run_end
from ..solvers import simulate
from ..text import column, rate_unit
from .engine import ModalResidual
from .multiaxis import quietest_multiaxis
from .optimal import Limits, quietest_move, shortest_move
from .recommendation import Recommendation, recommend
from .setup import motion_setup
from .shapers import ShapedProfile, shaper, shaper_name
from .synchronised import SYNCHRONIZATIONS, MultiAxisMove, synchronised_move

__all__ = ["DesignResult", "DesignRow", "design", "verify"]

_BAND_POINTS = 41  # frequency errors on which the worst residual within +-band is taken


@dataclass(frozen=True, eq=False)
class DesignRow:
    """One designed move and how it behaves.

    Attributes
    ----------
    method : str
        A name of :data:`DESIGN_METHODS` (or ``ruckig``, ``ruckig+zv`` ...).
    profile : motion profile
        The commanded move of the first driven input (m or rad, s).
    base : TrapezoidalProfile or SCurveProfile
        The profile before shaping (``profile`` itself when unshaped).
    rms_displacement, rms_acceleration : float
        Residual window RMS at the model's frequencies: output units (m or rad) and per
        s^2.
    rms_worst : float
        Largest residual RMS displacement over frequency errors within +-``band``
        (every mode scaled), output units.
    residual_vibration : float
        Mode 1's |J| / |d0| at its frequency, dimensionless.
    insensitivity : tuple of float
        Frequency errors (low, high), dimensionless, between which mode 1's residual
        vibration stays <= the tolerance (+-inf where open).
    added_time : float
        t_m minus the rigid move's, s.
    note : str
        How the row was designed.
    verification : dict or None
        See :func:`verify` (RMS in output units, relative differences dimensionless).
    scale : float
        Largest |travel| of the driven inputs over the first input's, dimensionless: the
        reported speed, acceleration and jerk are those of that input (the one the limits
        bind).
    move : MultiAxisMove or None
        Where every driven input has its own profile (``synchronization`` ``"time"`` or
        ``"none"``): all of them (``profile`` is then the first input's, ``scale`` 1).
    """

    method: str
    profile: object
    base: object
    rms_displacement: float
    rms_acceleration: float
    rms_worst: float
    residual_vibration: float
    insensitivity: tuple[float, float]
    added_time: float
    note: str = ""
    verification: dict | None = None
    scale: float = 1.0
    move: MultiAxisMove | None = None

    @property
    def shaper(self):
        """The Shaper convolved with :attr:`base`, or None."""
        return self.profile.shaper if isinstance(self.profile, ShapedProfile) else None

    def to_dict(self) -> dict:
        """One row of ``resvib design --json`` (SI: s, m or rad, m/s or rad/s, ...).

        Returns
        -------
        dict
            ``method``, the base times ``t_acc``, ``t_con``, ``t_dec`` and jerk times
            (s), ``t_move`` (s, shaped), ``v_max`` (m/s or rad/s), ``a_max`` (per s^2),
            ``jerk`` (per s^3, None for a trapezoid) of the input the limits bind,
            ``impulse_times`` (s) and ``impulse_amplitudes`` (dimensionless) where shaped,
            the residual numbers (output units; ``residual_vibration`` and
            ``insensitivity`` dimensionless, None where open) and ``added_time`` (s); a
            row of per-input profiles adds ``axes``, one dict per input (``input``, its
            times, ``t_move``, ``v_max``, ``a_max``, ``jerk``) and its ``t_move`` is the
            move's.
        """
        base, shaped = self.base, self.shaper
        jerk = base.jerk if isinstance(base, SCurveProfile) else None
        out = {"method": self.method, "t_acc": base.t_acc, "t_con": base.t_con,
               "t_dec": base.t_dec,
               "t_jerk_acc": getattr(base, "t_jerk_acc", 0.0),
               "t_jerk_dec": getattr(base, "t_jerk_dec", 0.0),
               "t_move": float(self.profile.t_move),
               "v_max": self.scale * abs(float(self.profile.v_max)),
               "a_max": self.scale * max(abs(float(self.profile.max_acceleration)),
                                         abs(float(self.profile.max_deceleration))),
               "jerk": None if jerk is None or not math.isfinite(jerk) else self.scale * jerk,
               "impulse_times": None if shaped is None else shaped.times.tolist(),
               "impulse_amplitudes": None if shaped is None else shaped.amplitudes.tolist(),
               "rms_displacement": self.rms_displacement,
               "rms_acceleration": self.rms_acceleration, "rms_worst": self.rms_worst,
               "residual_vibration": self.residual_vibration,
               "insensitivity": [_finite(v) for v in self.insensitivity],
               "insensitivity_width": _finite(self.insensitivity[1] - self.insensitivity[0]),
               "added_time": self.added_time, "note": self.note}
        if self.move is not None:
            out["t_move"] = self.move.t_move
            out["axes"] = [{"input": name, **_times(p), "t_move": float(p.t_move),
                            "v_max": abs(float(p.v_max)),
                            "a_max": max(abs(float(p.max_acceleration)),
                                         abs(float(p.max_deceleration))),
                            "jerk": _finite(p.jerk) if isinstance(p, SCurveProfile)
                            else None}
                           for name, p in zip(self.move.inputs, self.move.profiles,
                                              strict=True)]
        if self.verification is not None:
            out["verification"] = self.verification
        return out


def _times(profile) -> dict:
    """The phase times of a trapezoid or S-curve, s."""
    return {"t_acc": profile.t_acc, "t_con": profile.t_con, "t_dec": profile.t_dec,
            "t_jerk_acc": getattr(profile, "t_jerk_acc", 0.0),
            "t_jerk_dec": getattr(profile, "t_jerk_dec", 0.0)}


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


@dataclass(frozen=True, eq=False)
class DesignResult:
    """The profile table of :func:`design` with the inputs that produced it.

    Attributes
    ----------
    rows : list of DesignRow
        One per method, in the order asked.
    inputs : dict
        The echoed inputs (model, travel, limits, target modes, robust, tolerance, ...;
        SI units, angles also in degrees).
    band : float
        The frequency error of ``rms_worst``, a fraction (dimensionless).
    curves : dict of str to ndarray
        ``errors`` (dimensionless) and each method's residual RMS displacement
        against them (output units), for plots and CSV.
    output_unit : str
        The judged output's unit (``m`` or ``rad``; ``""`` where not known).
    input_unit : str
        The unit of the travel the limits bind (``m``, ``rad``, ``N``; ``""`` where not
        known).
    """

    rows: list[DesignRow]
    inputs: dict
    band: float
    curves: dict = field(default_factory=dict, repr=False)
    output_unit: str = ""
    input_unit: str = ""

    def row(self, method: str) -> DesignRow:
        """The row of one method.

        Parameters
        ----------
        method : str
            Its name.

        Returns
        -------
        DesignRow
        """
        for row in self.rows:
            if row.method == method:
                return row
        raise ResvibError(f"method = {method!r}: not in this table "
                          f"({', '.join(r.method for r in self.rows)})")

    @property
    def recommendation(self) -> Recommendation:
        """The row to use for the table's goal and why, with Klipper's figures
        (:func:`resvib.design.recommendation.recommend` with the echoed ``max_residual``
        / ``max_time``)."""
        return recommend(self)

    def to_dict(self) -> dict:
        """The ``resvib design --json`` schema: ``{"results": [...], **inputs}``.

        Returns
        -------
        dict
            ``results`` (one :meth:`DesignRow.to_dict` per method), ``band``
            (dimensionless), the echoed inputs and ``recommendation``
            (:meth:`Recommendation.to_dict`).
        """
        return {"results": [row.to_dict() for row in self.rows], **self.inputs,
                "band": self.band, "recommendation": self.recommendation.to_dict()}

    def table(self) -> tuple[list[str], list[list]]:
        """(header, rows) of the CSV: the scalar columns of every row.

        Returns
        -------
        header : list of str
            Column names with their units (the keys of :meth:`DesignRow.to_dict`, SI:
            ``t_acc_s``, ``v_max_m_s``, ``rms_displacement_m``, ...; the dimensionless
            ``residual_vibration`` and ``insensitivity_low``/``_high`` bare), Klipper's
            figures of :attr:`recommendation` (``vibration_percent``, ``smoothing``
            in the travel's unit and ``max_acceleration`` per s^2, blank for an unshaped
            row or an unbounded one), then ``shaper``, ``impulse_times_s`` and
            ``impulse_amplitudes`` (a shaped row's impulses, space-separated in one cell;
            blank for an unshaped row).
        rows : list of list
            One per method.
        """
        travel, out = self.input_unit, self.output_unit
        units = {"method": "", "t_acc": "s", "t_con": "s", "t_dec": "s", "t_jerk_acc": "s",
                 "t_jerk_dec": "s", "t_move": "s", "v_max": rate_unit(travel),
                 "a_max": rate_unit(travel, 2), "jerk": rate_unit(travel, 3),
                 "rms_displacement": out, "rms_acceleration": rate_unit(out, 2),
                 "rms_worst": out, "residual_vibration": "", "insensitivity_low": "",
                 "insensitivity_high": "", "added_time": "s", "vibration": "%",
                 "smoothing": travel, "max_acceleration": rate_unit(travel, 2)}
        units |= {"shaper": "", "impulse_times": "s", "impulse_amplitudes": ""}
        rows = []
        figures = self.recommendation.figures
        for row, figure in zip(self.rows, figures, strict=True):
            data = row.to_dict() | {"vibration": figure.vibration_percent}
            data |= {key: figure.to_dict()[key] for key in ("smoothing", "max_acceleration")}
            data["insensitivity_low"], data["insensitivity_high"] = data["insensitivity"]
            data["shaper"] = None if row.shaper is None else row.shaper.name
            for key in ("impulse_times", "impulse_amplitudes"):  # one cell, space-separated
                data[key] = None if data[key] is None else " ".join(map(repr, data[key]))
            rows.append([data[key] for key in units])
        return [column(key, unit) for key, unit in units.items()], rows

    def to_pandas(self):
        """The design table as a pandas DataFrame: the columns of :meth:`table` (pandas
        optional).

        Returns
        -------
        pandas.DataFrame
            One row a method, each column named with its unit (s, m/s, m, ...).
        """
        from ..interop import data_frame

        return data_frame(*self.table())

    def plot(self, ax=None, *, path=None):
        """Velocity of each move (top) and residual RMS against frequency error (bottom).

        Parameters
        ----------
        ax : two matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The two axes.
        """
        from .. import plot

        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            _, axes = plot.plt.subplots(2, 1, figsize=(7.0, 7.2))
        t_end = max(float(row.profile.t_move) for row in self.rows)
        time = np.linspace(0.0, t_end, 1200)
        for row in self.rows:
            axes[0].plot(time, row.profile.velocity(time), lw=1.2,
                         label=f"{row.method} ({float(row.profile.t_move):.3g} s)")
            axes[1].semilogy(100 * self.curves["errors"],
                             np.maximum(self.curves[row.method], 1e-300), lw=1.2,
                             label=row.method)
        unit = self.input_unit or ("rad" if self.inputs.get("rotational") else "m")
        axes[0].set_xlabel("time (s)")
        axes[0].set_ylabel(f"velocity of {self.inputs['driven_inputs'][0]} ({unit}/s)")
        axes[1].set_xlabel("frequency error of every mode (%)")
        axes[1].set_ylabel(f"residual RMS of {self.inputs['output']} - rest "
                           f"({self.output_unit or 'output unit'})")
        axes[1].axvspan(-100 * self.band, 100 * self.band, color="grey", alpha=0.1,
                        label=f"±{100 * self.band:g} % band of the worst-case RMS")
        for one in axes:
            one.grid(True, which="both", alpha=0.3)
            one.legend(fontsize=7)
        return plot.finish(axes, path, created)

    def __str__(self) -> str:
        unit = self.input_unit or ("rad" if self.inputs.get("rotational") else "m")
        out = self.output_unit or "its unit"
        lines = [f"design for {self.inputs['model']}: limits v_max {_limit(self.inputs['v_max'])} "
                 f"{rate_unit(unit)}, a_max {_limit(self.inputs['a_max'])} {rate_unit(unit, 2)}"
                 + (f", jerk {_limit(self.inputs['jerk'])} {rate_unit(unit, 3)}"
                    if self.inputs["jerk"] else "")
                 + f"; residual RMS of {self.inputs['output']} ({out}) over "
                 f"{self.inputs['t_res']:g} s; worst within +-{100 * self.band:.4g} % "
                 f"frequency error",
                 f"{'method':<10}{'t_acc s':>9}{'t_con s':>9}{'t_dec s':>9}{'t_m s':>9}"
                 f"{'+t s':>8}{'v_max':>9}{'a_max':>9}{'rms':>11}{'rms_worst':>11}"
                 f"{'V1 %':>8}{'band (V1<=tol)':>18}"]
        for row in self.rows:
            d = row.to_dict()
            low, high = (f"{100 * v:+.0f}" if v is not None else "open"
                         for v in d["insensitivity"])
            band = "none" if d["insensitivity"] == [0.0, 0.0] else f"{low}..{high} %"
            lines.append(f"{row.method:<10}{d['t_acc']:>9.4f}{d['t_con']:>9.4f}"
                         f"{d['t_dec']:>9.4f}{d['t_move']:>9.4f}{d['added_time']:>8.3f}"
                         f"{d['v_max']:>9.4g}{d['a_max']:>9.4g}{d['rms_displacement']:>11.3e}"
                         f"{d['rms_worst']:>11.3e}{100 * d['residual_vibration']:>8.2f}"
                         f"{band:>18}")
            if row.shaper is not None:
                times = ", ".join(f"{t:.5g}" for t in row.shaper.times)
                amplitudes = ", ".join(f"{a:.5g}" for a in row.shaper.amplitudes)
                lines.append(f"{'':<10}impulses at [{times}] s, amplitudes [{amplitudes}]")
            if row.move is not None:
                for axis in d["axes"]:
                    lines.append(f"{'':<3}{axis['input']:<7}{axis['t_acc']:>9.4f}"
                                 f"{axis['t_con']:>9.4f}{axis['t_dec']:>9.4f}"
                                 f"{axis['t_move']:>9.4f}{'':>8}{axis['v_max']:>9.4g}"
                                 f"{axis['a_max']:>9.4g}  jerk ramps {axis['t_jerk_acc']:.4g}, "
                                 f"{axis['t_jerk_dec']:.4g} s")
            if row.verification is not None:
                v = row.verification
                lines.append(f"{'':<10}verified: exact sampled {v['exact_rms']:.6g} "
                             f"({100 * v['exact_difference']:+.3f} %), Newmark dt "
                             f"{v['dt']:.3g} s {v['newmark_rms']:.6g} "
                             f"({100 * v['newmark_difference']:+.3f} %)")
        for method, reason in self.inputs.get("unavailable", {}).items():
            lines.append(f"{method:<10}not available: {reason}")
        return "\n".join(lines + self.recommendation.lines())


def _limit(value) -> str:
    """A limit for the header: one number, or one per input."""
    return ",".join(f"{v:g}" for v in value) if isinstance(value, (list, tuple)) \
        else f"{value:g}"


def _check_methods(methods) -> tuple[str, ...]:
    """The methods asked: ``all`` (the :data:`DESIGN_METHODS`), their names, and any
    shaper of :data:`~resvib.names.SHAPER_NAMES` (any case, Klipper's names too)."""
    if isinstance(methods, str):
        methods = (methods,)
    out = []
    for method in methods:
        if method == "all":
            out.extend(DESIGN_METHODS)
        elif method in DESIGN_METHODS:
            out.append(method)
        else:
            try:
                out.append(shaper_name(method))
            except ResvibError:
                raise ResvibError(f"method = {method!r}: must be one of "
                                  f"{', '.join(DESIGN_METHODS)}, a shaper "
                                  f"({', '.join(SHAPER_NAMES)}; Klipper's names too) or "
                                  "all") from None
    return tuple(dict.fromkeys(out))


def verify(setup, travel, profile, t_res: float = 4.0, dt: float | None = None,
           reference: float = 0.0) -> dict:
    """Re-simulate a move by the sampled exact solution and by Newmark at a fine step.

    Parameters
    ----------
    setup : MotionSetup
        What is moved.
    travel : float or sequence of float
        Travel of every driven input, m or rad.
    profile : motion profile or MultiAxisMove
        The move of the first input (m or rad), with ``as_piecewise()``; the other inputs
        follow it scaled to their travels. A MultiAxisMove gives every input its own.
    t_res : float
        Residual window, s.
    dt : float, optional
        Step, s (default 1/(250 f_1): 250 steps per period of mode 1).
    reference : float
        A residual RMS of the same output (output units, e.g. the rigid move's) below
        which differences are measured against it: a move designed to leave nothing is
        judged against what there was to cancel, not against its own rounding.

    Returns
    -------
    dict
        ``closed_form_rms``, ``exact_rms``, ``newmark_rms`` (output units), the
        differences of the last two from the first divided by max(closed form,
        ``reference``) (``*_difference``, dimensionless), and ``dt`` (s).
    """
    engine = ModalResidual(setup, travel, t_res)
    if isinstance(profile, MultiAxisMove):
        signal = signals = profile.signals()
    else:
        _, signal = engine.signal(profile)
    closed = float(engine.curve(signal, [0.0])["rms_displacement"][0])
    dt = 1.0 / (250.0 * engine.frequency_hz(1)) if dt is None else check_positive("dt", dt)
    weights = engine.weights
    scale = engine.distance
    if not isinstance(profile, MultiAxisMove):
        signals = {name: PiecewisePolynomial(signal.breaks, signal.coefficients * d / scale,
                                             before=signal.before * d / scale)
                   for name, d in weights.items()} if len(weights) > 1 else {
            setup.input if isinstance(setup.input, str) else setup.inputs[0]: signal}
    t_move = float(profile.t_move)
    out = {"closed_form_rms": closed, "dt": dt}
    for method in ("exact", "newmark"):
        response = simulate(setup.model, signals, run_end(t_move, t_res, dt), dt, method=method)
        value = residual_metrics(response, t_move, t_res, setup.output).rms_displacement
        out[f"{method}_rms"] = float(value)
        scale = max(closed, float(reference))
        out[f"{method}_difference"] = float((value - closed) / scale) if scale else 0.0
    return out


def design(system, travel, limits: Limits, *, methods="all",
           target_modes: Sequence[int] | None = None, robust: float | None = None,
           band: float = 0.1, tolerance: float = 0.05, max_residual: float | None = None,
           max_time: float | None = None, t_res: float = 4.0, check: bool = False,
           model_name: str | None = None, input: str | None = None,
           output: str | None = None, timing_frequency: float | None = None,
           modes: int = 20, synchronization: str = "phase") -> DesignResult:
    """Design a move per method and judge each in closed form (see the module notes).

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`resvib.design.motion_setup` (e.g. a Chain, a Link, a Frame3D posed at
        its stop pose).
    travel : float or sequence of float
        Travel of every driven input, m or rad.
    limits : Limits
        v_max, a_max (and jerk), SI units of the travel: one value for every input or one
        per input (:class:`Limits` of tuples).
    methods : str or sequence of str
        Names of :data:`DESIGN_METHODS` or of shapers (:data:`~resvib.names.SHAPER_NAMES`,
        Klipper's names too), or ``"all"`` (the :data:`DESIGN_METHODS`; in a list, they
        and the others named).
    target_modes : sequence of int, optional
        The modes the shapers and the zero design cancel (default mode 1) and whose
        residual the optimal design bounds (default every mode).
    robust : float, optional
        delta: the optimal design bounds the residual within +-delta frequency error
        (dimensionless); default ``band``.
    band : float
        Frequency error within which ``rms_worst`` is taken, a fraction (dimensionless).
    tolerance : float
        V in (0, 1) of the insensitivity band of mode 1, dimensionless.
    max_residual : float, optional
        epsilon, output units (m or rad): the optimal design is then the shortest with
        residual RMS <= epsilon within +-robust.
    max_time : float, optional
        The optimal design's longest t_m when ``max_residual`` is not given, s (default
        the rule's; with per-input profiles the rigid move's, Ruckig's duration).
    t_res : float
        Residual window, s.
    check : bool
        Re-simulate every row (:func:`verify`).
    model_name : str, optional
        The name echoed as ``model`` (default the setup model's name).
    input, output, timing_frequency, modes
        See :func:`resvib.design.motion_setup`.
    synchronization : {"phase", "time", "none"}
        With several driven inputs: ``"phase"`` (default) moves every input by one
        timing scaled to its travel (a straight line in joint space; under limits per
        input, the tightest of them on the largest travel, :meth:`Limits.one_timing`), so
        ``rigid`` is Ruckig's phase-synchronised move; ``"time"`` and ``"none"`` give
        every input its own profile: ``rigid`` is Ruckig's time-synchronised (or
        unsynchronised) move (:func:`~resvib.design.synchronised.synchronised_move`) and
        ``optimal`` the quietest move of per-input S-curves within each input's limits
        (:func:`~resvib.design.multiaxis.quietest_multiaxis`) in ``max_time`` (default
        the rigid move's duration: no time lost against Ruckig). The rule, zero and
        shaper rows keep one timing; so does ``optimal`` with ``max_residual``.

    Returns
    -------
    DesignResult

    Raises
    ------
    ResvibError
        For bad limits, modes the model does not have, an unknown method or no feasible
        optimal design.
    """
    if not isinstance(limits, Limits):
        raise ResvibError(f"limits = {limits!r}: must be a Limits(v_max, a_max, jerk)")
    if synchronization not in SYNCHRONIZATIONS:
        raise ResvibError(f"synchronization = {synchronization!r}: must be one of "
                          f"{', '.join(SYNCHRONIZATIONS)}")
    chosen = requested = _check_methods(methods)
    band = check_positive("band", band)
    if not band < 1:
        raise ResvibError(f"band = {band!r}: must be below 1 (a fraction)")
    if robust is not None and not 0 < robust < 1:
        raise ResvibError(f"robust = {robust!r}: must be in (0, 1) (a fraction, 0.1 = 10 %)")
    if not 0 < tolerance < 1:
        raise ResvibError(f"tolerance = {tolerance!r}: must be in (0, 1)")
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    engine = ModalResidual(setup, travel, t_res)
    targets = engine.check_modes(target_modes) if target_modes is not None else None
    cancel = targets or (1,)
    first = next(iter(engine.weights.values()))
    if not first:
        raise ResvibError("travel: the first driven input must move (a nonzero travel)")
    travels = list(engine.weights.values())
    per_input = limits
    if limits.per_axis:
        per_input.axes(len(travels))  # the count is checked, naming the limit
    limits = limits.one_timing(travels)  # one timing for every input
    multi = synchronization != "phase" and sum(1 for d in travels if d) > 1
    half = float(setup.half_periods[0])
    designs: dict[str, tuple] = {}
    rigid = shortest_move(engine, limits)
    designs["rigid"] = (rigid, rigid, "time-optimal under the limits alone"
                        + (", one timing for every input" if len(travels) > 1 else ""))
    if multi:
        axes = per_input.axes(len(travels))
        sync = synchronised_move(travels, [a.v_max for a in axes], [a.a_max for a in axes],
                                 None if per_input.jerk is None else [a.jerk for a in axes],
                                 synchronization, list(engine.weights))
        designs["rigid"] = (sync.profiles[0], sync.profiles[0],
                            f"time-optimal, every input its own profile ({sync.synchronization}"
                            "-synchronised, as Ruckig plans it)", sync)
    # the rule under limits: the smallest even multiple 2k t_1h that does not force a
    # slower deceleration than the rigid move's (k >= 1), and the next one
    k_rule = max(1, math.ceil(rigid.t_dec / (2 * half) - 1e-9))
    rule = None
    for name, k in (("rule", k_rule), ("rule-next", k_rule + 1)):
        if name in chosen or (name == "rule" and "optimal" in chosen):
            profile = shortest_move(engine, limits, t_dec=2 * k * half)
            designs[name] = (profile, profile, f"shortest with t_dec = {2 * k} t_1h = "
                             f"{2 * k * half:.6g} s")
            if name == "rule":
                rule = profile
    unavailable: dict[str, str] = {}
    if "zero" in chosen:
        try:
            profile = shortest_move(engine, limits, zero_modes=cancel)
            designs["zero"] = (profile, profile, f"shortest with modes {list(cancel)} "
                               "exactly at rest")
        except ResvibError as error:
            if len(chosen) == 1:
                raise
            unavailable["zero"] = str(error)
    for name in SHAPER_NAMES:
        if name in chosen:
            designs[name] = (_shaper_for(name, engine, cancel, tolerance).shape(rigid), rigid,
                             f"rigid move shaped for modes {list(cancel)}")
    if "optimal" in chosen:
        try:
            if multi and max_residual is None:
                designs["optimal"] = _optimal_axes(engine, per_input, designs, targets,
                                                   band if robust is None else robust,
                                                   max_time)
            else:
                designs["optimal"] = _optimal(engine, limits, designs, rule, targets,
                                              cancel, band if robust is None else robust,
                                              tolerance, max_residual, max_time)
        except ResvibError as error:
            if len(chosen) == 1:
                raise
            unavailable["optimal"] = str(error)
    chosen = tuple(name for name in chosen if name not in unavailable)
    errors = np.linspace(-band, band, _BAND_POINTS)
    curves = {"errors": errors}
    ratio = float(np.max(np.abs(list(engine.weights.values())))) / abs(first)
    rigid_move = designs["rigid"][3] if len(designs["rigid"]) > 3 else rigid
    rigid_signal = rigid_move.signals() if multi else engine.signal(rigid)[1]
    reference = float(engine.curve(rigid_signal, [0.0])["rms_displacement"][0])
    rows = []
    for name in chosen:
        profile, base, note, *axes_move = designs[name]
        move = axes_move[0] if axes_move else None
        signal = move.signals() if move is not None else engine.signal(profile)[1]
        values = engine.curve(signal, errors)
        nominal = engine.curve(signal, [0.0])
        curves[name] = values["rms_displacement"]
        judged = profile if move is None else move
        rows.append(DesignRow(
            name, profile, base, float(nominal["rms_displacement"][0]),
            float(nominal["rms_acceleration"][0]), float(values["rms_displacement"].max()),
            float(nominal["residual_vibration"][0, 0]), engine.band(signal, tolerance, 1),
            float(judged.t_move - rigid_move.t_move), note,
            verify(setup, travel, judged, t_res, reference=reference) if check else None,
            ratio if move is None else 1.0, move))
    inputs = {"model": model_name or setup.model.name, "output": setup.output,
              "driven_inputs": list(engine.weights), "rotational": setup.rotational,
              "v_max": _echo(per_input.v_max), "a_max": _echo(per_input.a_max),
              "jerk": _echo(per_input.jerk), "synchronization": synchronization,
              "method": "all" if requested == DESIGN_METHODS else list(requested),
              "target_modes": None if targets is None else list(targets),
              "robust": band if robust is None else robust, "tolerance": tolerance,
              "max_residual": max_residual,
              "max_time": max_time, "t_res": t_res, "unavailable": unavailable,
              "frequencies_hz": [engine.frequency_hz(j) for j in range(1, min(
                  engine.n_modes, 4) + 1)],
              "damping_ratios": [engine.damping_ratio(j) for j in range(1, min(
                  engine.n_modes, 4) + 1)], "t_1h": half}
    if setup.rotational:
        inputs["angle"] = travels if len(travels) > 1 else travels[0]
        inputs["angle_deg"] = [math.degrees(v) for v in travels] if len(travels) > 1 \
            else math.degrees(travels[0])
    else:
        inputs["distance"] = travels if len(travels) > 1 else travels[0]
    return DesignResult(rows, inputs, band, curves, setup.model.output_unit(setup.output),
                        setup.input_unit)


def _echo(value):
    """A limit for the inputs: a number, or a list of one per input."""
    return list(value) if isinstance(value, tuple) else value


def _optimal_axes(engine, limits, designs, targets, delta, max_time):
    """The optimal row of per-input profiles: (profile, base, note, move)."""
    sync = designs["rigid"][3]
    phase = synchronised_move(list(engine.weights.values()), limits.v_max, limits.a_max,
                              limits.jerk, "phase", list(engine.weights))
    seeds = [sync] + ([phase] if phase.synchronization == "phase" else [])
    budget = sync.t_move if max_time is None else check_positive("max_time", max_time)
    move = quietest_multiaxis(engine, limits, targets, delta, budget, seeds,
                              np.linspace(-delta, delta, _BAND_POINTS))
    note = (f"smallest worst residual within +-{100 * delta:g} % with t_m <= "
            f"{budget:.6g} s" + (" (the rigid move's)" if max_time is None else "")
            + ", every input its own S-curve")
    return move.profiles[0], move.profiles[0], note, move


def _optimal(engine, limits, designs, rule, targets, cancel, delta, tolerance, max_residual,
             max_time):
    """The optimal row: (profile, base, note); see :func:`design`."""
    seeds = [designs[k][0] for k in ("rule", "rigid")]
    residual_modes = targets or _relevant_modes(
        engine, seeds, np.linspace(-delta, delta, 9), max_residual)
    families = [None] + [_shaper_for(kind, engine, cancel, tolerance)
                         for kind in ("zv", "zvd")]
    if max_residual is not None:
        found, failure = [], None
        for family in families:
            try:
                found.append(shortest_move(
                    engine, limits, residual_modes=residual_modes,
                    max_residual=check_positive("max_residual", max_residual),
                    robust=delta, shaper=family))
            except ResvibError as error:
                failure = error
        if not found:
            raise failure
        profile = min(found, key=lambda p: p.t_move)
        note = (f"shortest with residual RMS <= {max_residual:.3g} within "
                f"+-{100 * delta:g} %")
    else:
        budget = rule.t_move if max_time is None else check_positive("max_time", max_time)
        profile = quietest_move(engine, limits, residual_modes, delta, budget, seeds,
                                np.linspace(-delta, delta, _BAND_POINTS), families)
        note = (f"smallest worst residual within +-{100 * delta:g} % with t_m <= "
                f"{budget:.6g} s" + (" (the rule's)" if max_time is None else ""))
    if isinstance(profile, ShapedProfile):
        note += f", a {profile.shaper.name}-shaped profile"
    return (profile, profile.profile if isinstance(profile, ShapedProfile) else profile,
            note)


def _shaper_for(kind: str, engine: ModalResidual, modes: Sequence[int], tolerance: float):
    """The shaper ``kind`` for every mode of ``modes``, convolved."""
    total = None
    for mode in modes:
        one = shaper(kind, engine.frequency_hz(mode), engine.damping_ratio(mode), tolerance)
        total = one if total is None else total.convolve(one)
    return total


def _relevant_modes(engine: ModalResidual, seeds: list, errors: np.ndarray,
                    bound: float | None = None) -> tuple[int, ...]:
    """The modes whose residual RMS, for a seed on the errors, reaches 1e-4 of the smaller
    of the seeds' total and ``bound``.

    The others leave the optimal design's residual unchanged to about 1e-8 relative and
    only make its NLP larger (20 modes of a link, of which 2 or 3 matter).
    """
    parts, totals = [], []
    for seed in seeds:
        _, signal = engine.signal(seed)
        totals.append(np.max(engine.curve(signal, errors)["rms_displacement"]))
        parts.append([np.max(engine.curve(signal, errors, modes=[mode])["rms_displacement"])
                      for mode in range(1, engine.n_modes + 1)])
    floor = 1e-4 * min(totals + ([bound] if bound is not None else []))
    keep = {mode for values in parts for mode, part in enumerate(values, 1) if part >= floor}
    return tuple(sorted(keep)) or (1,)
