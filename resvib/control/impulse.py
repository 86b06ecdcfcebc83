"""A beam's digital PID loop after a tip pulse (thesis section 2.5.2, Figure 2.24).

The experiment (the library itself knows nothing of the thesis): a transverse force pulse
of ``impulse`` newtons acts at the beam tip for one sample (the force sample at t = dt,
zero at every other sample). A PID on the tip displacement, reference 0, sets a
transverse control force u at x = ``at``:

    e_m = 0 - y_tip(t_{m-1}),   u_m = Kp e_m + Ki sum_{j<=m} e_j dt + Kd (e_m - e_{m-1})/dt,

with Kp in N/m, Ki in N/(m s) and Kd in N s/m: a :class:`~resvib.control.loop.SampledLoop`
on the beam's bending model in modal coordinates (:func:`beam_plant`: every mode by
default, the full FE model, since Newmark's recursion and the exact solution are both
invariant under the modal transformation), the control force's modal load vector from the
beam's consistent nodal loads (or the nearest node), the pulse as the disturbance input
``F_tip``. ``method="newmark"`` is Newmark's method with decay factor ``gamma``; at a large
step its algorithmic damping and period elongation are part of the result.
``method="exact"`` integrates the same sampled loads, linear between samples, exactly:
the beam's true response to this digital controller. Stability is the spectral radius of
the loop's one-step map, from the lowest ``stability_modes`` modes with the residual
flexibility of the others.

Metrics (``SettlingTime``, ``RMS``, ``PeakDisplacement``): the peak |y_tip| (m); the RMS of
y_tip over the whole run (m, samples from t = 0); the settling time as the last exit from
the band |y_tip| < ``band`` x peak (:func:`resvib.metrics.envelope_settling_time`; None if
the loop is not asymptotically stable or the last sample is outside), also interpolated
between samples at the band crossing. :mod:`resvib.control.placement` sweeps and
optimises the actuator position. This room imports the sampled loop and the metrics; the
beam is used through its ``bending_model`` and ``load_vectors``.

Examples
--------
>>> from resvib.systems.beam import Beam
>>> beam = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, elements=84)
>>> result = impulse_response(beam, (8.0, 0.5, 0.5), 0.168, modes=2, gamma=0.005)
>>> result.stable, round(result.settling_time, 2), round(result.peak, 4)
(True, 0.98, 0.1164)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_finite, check_nonnegative, check_positive
from ..interop import data_frame, history_response
from ..metrics import envelope_settling_time, rms
from ..model import LinearModel
from ..names import SAMPLED_SCHEMES
from ..text import fields
from .loop import SampledLoop
from .pid import as_pid
from .stability import Stability

__all__ = ["METHODS", "STABILITY_MODES", "ImpulseResponse", "beam_plant", "beam_shapes",
           "impulse_response", "pulse_loop", "pulse_samples", "pulse_settings"]

#: Integration methods of the loop (the schemes of its sampled loop).
METHODS = SAMPLED_SCHEMES
#: Default number of modes in the eigenvalue problem of the stability check.
STABILITY_MODES = 32


def beam_plant(beam, modes: int | None = None,
               damping_ratio: float | None = None) -> LinearModel:
    """The beam's bending model in modal coordinates, its tip free (cached per beam).

    Parameters
    ----------
    beam : Beam
        The beam; its tip (x = L) must be free to move in y.
    modes : int, optional
        Keep the ``modes`` lowest bending modes (modal truncation); None keeps all.
    damping_ratio : float, optional
        Uniform modal damping ratio zeta >= 0 (dimensionless) of every mode instead of
        the beam's C.

    Returns
    -------
    LinearModel
        M = I, K = diag(omega^2), C = diag(2 zeta omega) (classical damping only), inputs
        ``F_tip`` and the beam's forces, outputs incl. ``tip_y``.
    """
    model = beam.bending_model()
    if "F_tip" not in model.input_names or "tip_y" not in model.output_names:
        raise ResvibError(
            f"beam: end_support = {beam.end_support!r}: the pulse and the sensor act at "
            "the tip, whose y must be free"
        )
    n = model.n_dof
    if modes is not None and (isinstance(modes, bool) or not isinstance(modes, (int, np.integer))
                              or not 1 <= modes <= n):
        raise ResvibError(f"modes = {modes!r}: must be None (all) or 1 ... {n}")
    plant, _ = model.modal(None if modes is None else int(modes))
    if damping_ratio is not None:
        zeta = check_nonnegative("damping_ratio", damping_ratio)
        plant = plant.with_damping(np.diag(2.0 * zeta * np.sqrt(np.maximum(
            np.diag(plant.K), 0.0))))
    return plant


def beam_shapes(beam, modes: int | None) -> np.ndarray:
    """The mode shapes Phi of :func:`beam_plant` (n x modes), q = Phi eta.

    Parameters
    ----------
    beam : Beam
    modes : int or None
        The lowest ``modes`` bending modes; None keeps all.

    Returns
    -------
    ndarray, shape (n, modes)
        Mass-normalised shapes (SI, Phi^T M Phi = I).
    """
    return beam.bending_model().modal(None if modes is None else int(modes))[1]


# ================================================================== results
@dataclass(frozen=True, eq=False)
class ImpulseResponse:
    """Tip response to the pulse with the PID loop closed.

    Attributes
    ----------
    time : ndarray, shape (N,)
        0, dt, ..., t_end, s.
    tip : ndarray, shape (N,)
        y_tip, m.
    control : ndarray, shape (N,)
        The control force u at the samples, N.
    position, applied_position : float
        Requested position of the control force and where it acts, m.
    gains : (Kp, Ki, Kd)
        N/m, N/(m s), N s/m.
    method : str
        ``newmark`` or ``exact``.
    modes : int
        Number of modes of the model (all modes of the FE model unless truncated).
    truncated : bool
        True for a modal-truncation model (fewer modes than DOFs).
    dt, gamma, band : float
        Step (s), Newmark decay factor, settling band (fraction of the peak).
    stability : Stability
        Of the closed-loop one-step map (``worst_mode``: the bending mode nearest the
        worst multiplier, 0 for a pole of the controller).
    stability_modes : int
        Modes in the eigenvalue problem.
    """

    time: np.ndarray = field(repr=False)
    tip: np.ndarray = field(repr=False)
    control: np.ndarray = field(repr=False)
    position: float
    applied_position: float
    gains: tuple[float, float, float]
    method: str
    modes: int
    truncated: bool
    dt: float
    gamma: float
    band: float
    stability: Stability = field(repr=False)
    stability_modes: int

    @property
    def stable(self) -> bool:
        """Spectral radius < 1: the loop is asymptotically stable."""
        return self.stability.stable

    @property
    def spectral_radius(self) -> float:
        """Of the closed-loop one-step map, dimensionless (< 1: stable)."""
        return self.stability.margin

    @property
    def worst_eigenvalue(self) -> complex:
        """The multiplier of largest modulus, dimensionless."""
        return self.stability.worst

    @property
    def worst_mode(self) -> int:
        """The bending mode of the worst multiplier (0: a pole of the controller)."""
        return int(self.stability.worst_mode or 0)

    @property
    def worst_pole(self) -> complex:
        """s-plane equivalent log(mu)/dt of the worst multiplier mu, 1/s (aliased)."""
        return self.stability.equivalent_pole

    @property
    def peak(self) -> float:
        """max |y_tip|, m."""
        return float(np.max(np.abs(self.tip)))

    @property
    def peak_time(self) -> float:
        """Time of the peak |y_tip|, s."""
        return float(self.time[int(np.argmax(np.abs(self.tip)))])

    @property
    def rms(self) -> float:
        """RMS of y_tip over the run, m."""
        return rms(self.tip)

    @property
    def settling_time(self) -> float | None:
        """Last exit from the band (None if not stable or not settled), s."""
        return envelope_settling_time(self.time, self.tip, self.band) if self.stable else None

    @property
    def settling_time_interpolated(self) -> float | None:
        """The band crossing interpolated between samples (None if not stable), s."""
        if not self.stable:
            return None
        return envelope_settling_time(self.time, self.tip, self.band, interpolate=True)

    def summary(self) -> dict:
        """``{"SettlingTime", "rms", "peak_displacement", "stable", "spectral_radius"}``.

        Returns
        -------
        dict
            SettlingTime (s, None if not settled), rms and peak_displacement of y_tip (m),
            stable, spectral_radius (dimensionless).
        """
        return {"SettlingTime": self.settling_time, "rms": self.rms,
                "peak_displacement": self.peak, "stable": self.stable,
                "spectral_radius": float(self.spectral_radius)}

    def to_dict(self) -> dict:
        """The summary plus the interpolated settling time, peak time, worst pole and setup.

        Returns
        -------
        dict
            :meth:`summary` plus SettlingTimeInterpolated and PeakTime (s), worst_pole
            ([re, im], 1/s), worst_mode, position and applied_position (m), gains (N/m,
            N/(m s), N s/m), method, modes, truncated, dt (s), gamma, stability_modes.
        """
        pole = self.worst_pole
        return dict(
            self.summary(),
            SettlingTimeInterpolated=self.settling_time_interpolated,
            PeakTime=self.peak_time,
            worst_pole=[float(pole.real), float(pole.imag)], worst_mode=self.worst_mode,
            position=self.position, applied_position=self.applied_position,
            gains=list(self.gains), method=self.method, modes=self.modes,
            truncated=self.truncated, dt=self.dt, gamma=self.gamma,
            stability_modes=self.stability_modes,
        )

    def history(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the run: what ``resvib impulse --csv`` writes.

        Returns
        -------
        header : list of str
            ``t_s``, ``y_tip_m`` (the tip displacement) and ``u_N`` (the control force).
        rows : list of list of float
            One row per sample: t in s, y_tip in m, u in N.
        """
        return ["t_s", "y_tip_m", "u_N"], np.column_stack(
            [self.time, self.tip, self.control]).tolist()

    def to_pandas(self):
        """The run as a pandas DataFrame: the columns of :meth:`history` (pandas optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s``, ``y_tip_m`` and ``u_N``: s, m and N.
        """
        return data_frame(*self.history())

    def to_control(self):
        """The run as python-control's ``TimeResponseData`` (imported here).

        Returns
        -------
        control.TimeResponseData
            Times in s; ``y_tip_m`` (m) and ``u_N`` (N) by name.
        """
        return history_response(*self.history(),
                                title=f"tip impulse, control force at {self.position:g} m")

    def plot(self, ax=None, *, path=None, label: str | None = None, band: bool = True):
        """y_tip against time, with the settling band about 0; returns ax.

        The legend says whether the response settled (its settling time) or not within
        the run ("not settled within the ... s window"; an unstable loop never settles).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        label : str, optional
            Legend label; default the gains and the spectral radius. The settling time,
            or "not settled ...", is appended.
        band : bool
            Draw this response's +-band (a fraction of its own peak |y_tip|) as well.

        Returns
        -------
        matplotlib Axes
        """
        from ..plot import axes, finish, target

        ax, path = target(ax, path)
        created = ax is None
        ax = axes(ax)
        label = label or (f"Kp={self.gains[0]:g}, Ki={self.gains[1]:g}, Kd={self.gains[2]:g} "
                          f"(rho={self.spectral_radius:.4f})")
        t_s = self.settling_time
        status = (f"t_s = {t_s:.4g} s" if t_s is not None else
                  f"not settled within the {float(self.time[-1]):g} s window")
        (line,) = ax.plot(self.time, self.tip, label=f"{label}: {status}", lw=1.2)
        if band:
            limit = self.band * self.peak
            ax.axhspan(-limit, limit, facecolor=line.get_color(), alpha=0.3, lw=0.6,
                       edgecolor=line.get_color(),
                       label=f"{label}: settling band, ±{100 * self.band:g} % of its "
                             f"peak |y_tip| (±{limit:.3g} m)")
        ax.set(xlabel="time (s)", ylabel="tip displacement y_tip (m)")
        ax.grid(alpha=0.3)
        return finish(ax, path, created)

    def __str__(self) -> str:
        lines = [f"impulse at the tip, PID {tuple(self.gains)} at Lc = "
                 f"{self.position * 1e3:g} mm ({self.method}, control period dt = "
                 f"{self.dt:g} s)"]
        units = {"SettlingTime": "s", "rms": "m", "peak_displacement": "m"}
        lines.append(fields((key, value, units.get(key, ""))
                            for key, value in self.summary().items()))
        if not self.stable:
            lines.append(f"  UNSTABLE: the discrete loop's spectral radius is "
                         f"{self.spectral_radius:.6g} > 1, so it never settles")
        return "\n".join(lines)


# ================================================================== the loops
def pulse_settings(beam, gains, method, modes, dt, gamma, t_end, impulse, load, band,
                   stability_modes, damping_ratio):
    """Check the settings of the pulse experiment (see :func:`impulse_response`).

    Parameters
    ----------
    beam, gains, method, modes, dt, gamma, t_end, impulse, load, band
        See :func:`impulse_response`.
    stability_modes, damping_ratio
        See :func:`impulse_response`.

    Returns
    -------
    (law, dt, gamma, steps, impulse, band, plant)
        The checked values, the number of steps and the plant of :func:`beam_plant`.
    """
    law = as_pid(gains)
    if method not in METHODS:
        raise ResvibError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    dt = check_positive("dt", dt)
    gamma = check_nonnegative("gamma", gamma)
    t_end = check_positive("t_end", t_end)
    steps = int(math.floor(t_end / dt + 1e-9))
    if steps < 2:
        raise ResvibError(f"t_end = {t_end!r}: must be at least two steps of dt = {dt} s")
    impulse = check_finite("impulse", impulse)
    band = check_positive("band", band)
    if band >= 1.0:
        raise ResvibError(f"band = {band!r}: must be a fraction of the peak, 0 < band < 1")
    if stability_modes is not None and (
            isinstance(stability_modes, bool)
            or not isinstance(stability_modes, (int, np.integer)) or stability_modes < 1):
        raise ResvibError(
            f"stability_modes = {stability_modes!r}: must be None (all) or an integer >= 1")
    plant = beam_plant(beam, modes, damping_ratio)
    return law, dt, gamma, steps, impulse, band, plant


def pulse_loop(plant, law, rows, method, dt, gamma) -> SampledLoop:
    """The SampledLoop of the experiment: one case per modal load row of the control force
    (``rows``, shape (cases, modes)), sensor ``tip_y``, disturbance ``F_tip``.

    Parameters
    ----------
    plant : LinearModel
        The modal plant of :func:`beam_plant`.
    law : PID
        The gains, N/m, N/(m s), N s/m.
    rows : ndarray, shape (cases, modes)
        Modal loads of a unit control force, SI (per N).
    method : {'newmark', 'exact'}
        The scheme.
    dt : float
        Step, s.
    gamma : float
        Newmark decay factor, dimensionless.

    Returns
    -------
    SampledLoop
    """
    return SampledLoop(plant, law, dt, actuator_loads=rows, sensor="tip_y", scheme=method,
                       gamma=gamma, input_derivatives=False, disturbance="F_tip")


def pulse_samples(steps: int, impulse: float) -> np.ndarray:
    """The tip force samples: ``impulse`` (N) at t = dt, zero elsewhere, shape (steps + 1,).

    Parameters
    ----------
    steps : int
        Steps of the run.
    impulse : float
        The force sample, N.

    Returns
    -------
    ndarray, shape (steps + 1,)
        Force samples, N.
    """
    samples = np.zeros(steps + 1)
    samples[1] = impulse
    return samples


def impulse_response(
    beam,
    gains: Sequence[float],
    at: float,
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
) -> ImpulseResponse:
    """Tip response to a one-sample tip pulse with the PID force at ``at`` (Figure 2.24).

    Parameters
    ----------
    beam : Beam
        The beam (its C as modal damping; the thesis' is undamped, C = 0).
    gains : (Kp, Ki, Kd)
        PID gains, N/m, N/(m s), N s/m. (0, 0, 0) is control off.
    at : float
        Position of the control force, m from the root, 0 < at <= L.
    method : {'newmark', 'exact'}
        Newmark's method, or the exact solution of the same sampled loop.
    modes : int, optional
        Modal truncation to the lowest ``modes`` bending modes; None (default) is the
        full FE model.
    dt : float
        Sample and integration step, s (default 0.02 s: a 50 Hz controller).
    gamma : float
        Newmark decay factor >= 0, dimensionless (0: average acceleration, no
        algorithmic damping).
    t_end : float
        Length of the run, s.
    impulse : float
        The tip force sample at t = dt, N (zero at every other sample).
    load : {'consistent', 'node'}
        How the point force enters the FE model (see :meth:`Beam.load_vectors`).
    band : float
        Settling band as a fraction of the peak |y_tip| (dimensionless).
    stability_modes : int, optional
        Modes in the eigenvalue problem of the stability check; None uses all.
    damping_ratio : float, optional
        Uniform modal damping ratio (dimensionless) instead of the beam's C.

    Returns
    -------
    ImpulseResponse

    Raises
    ------
    ResvibError
        For bad gains, a position off the beam, an unknown method or load, or bad
        step, decay factor, run length, band or mode counts.
    """
    law, dt, gamma, steps, impulse, band, plant = pulse_settings(
        beam, gains, method, modes, dt, gamma, t_end, impulse, load, band, stability_modes,
        damping_ratio)
    rows = beam.load_vectors(at, load, "at") @ beam_shapes(beam, modes)
    loop = pulse_loop(plant, law, rows, method, dt, gamma)
    time, y, u = loop.histories(steps * dt, output="tip_y", reference=0.0,
                                disturbance=pulse_samples(steps, impulse))
    verdict = loop.stability(stability_modes)
    position = float(beam.check_positions(at, "at")[0])
    kept = plant.n_dof if stability_modes is None else min(int(stability_modes), plant.n_dof)
    return ImpulseResponse(
        time=time, tip=y[0], control=u[0], position=position,
        applied_position=float(beam.applied_positions(position, load)[0]), gains=law.gains,
        method=method, modes=plant.n_dof, truncated=plant.n_dof < beam.bending_model().n_dof,
        dt=dt, gamma=gamma, band=band, stability=verdict, stability_modes=kept,
    )
