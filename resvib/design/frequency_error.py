"""Robustness of a move to frequency error, in closed form, mode by mode.

A frequency error is a real machine whose modes are ``s = 1 + e`` times faster than the
model's, with the same damping ratios and shapes:

- **all modes** (``mode=None``): the model with ``M, s C, s^2 K`` (and the input's
  stiffness and damping loads scaled alike) under a profile equals the nominal model
  under the profile stretched ``s`` times in time, on a window ``s T``; the curve is
  exact for every model;
- **one mode j**: the eigenvalue pair of mode j becomes ``s lambda_j`` and its deviation
  that of the stretched profile, ``P_j J(s lambda_j)``; the other modes keep theirs.
  For classical (e.g. modal or Rayleigh) damping this is exactly the model whose mode j
  has its stiffness scaled by s^2 and its damping by s.

The curve is the engine's (:class:`~resvib.design.engine.ModalResidual`): the window
energy with the scaled eigenvalues, and the percentage residual vibration
``|J(s lambda_k)| / |d0|`` of every mode. This room imports the engine and the motion
setup.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import check_memory
from ..text import column, rate_unit
from .engine import ModalResidual, check_errors
from .setup import motion_setup

__all__ = ["RobustnessCurve", "robustness"]


@dataclass(frozen=True, eq=False)
class RobustnessCurve:
    """Residual vibration of one move against the error of the model's frequencies.

    Attributes
    ----------
    label : str
        The move (its notation or method).
    errors : ndarray
        Frequency errors e (the machine's frequencies are 1 + e times the model's),
        dimensionless.
    rms_displacement, rms_acceleration : ndarray
        Residual window RMS of y - y_rest (output units: m or rad) and of y'' (per s^2).
    residual_vibration : ndarray, shape (errors, modes)
        |J(s lambda_k)| / |d0| of every mode, dimensionless (a fraction of a step's).
    mode : int or None
        The mode whose frequency is in error (None: all modes).
    t_move : float
        Duration of the move, s.
    tolerance : float
        V of :attr:`band`, dimensionless.
    band : tuple of float
        Frequency errors (low, high) between which mode ``band_mode``'s residual
        vibration stays at or below ``tolerance`` (dimensionless; +-inf where open).
    band_mode : int
        The mode of :attr:`band`.
    output : str
        The judged output.
    frequencies_hz : tuple of float
        Undamped natural frequencies of the modes, Hz.
    output_unit : str
        The judged output's unit (``m`` or ``rad``; ``""`` where not known).
    """

    label: str
    errors: np.ndarray
    rms_displacement: np.ndarray
    rms_acceleration: np.ndarray
    residual_vibration: np.ndarray
    mode: int | None
    t_move: float
    tolerance: float
    band: tuple[float, float]
    band_mode: int = 1
    output: str = ""
    frequencies_hz: tuple[float, ...] = field(default=(), repr=False)
    output_unit: str = ""

    @property
    def width(self) -> float:
        """float: Insensitivity width high - low of :attr:`band`, dimensionless (inf if open)."""
        return float(self.band[1] - self.band[0])

    def to_dict(self) -> dict:
        """The ``resvib robustness --json`` schema.

        Returns
        -------
        dict
            ``label``, ``errors`` (dimensionless), both RMS lists (output units, per s^2),
            ``residual_vibration`` (per mode, dimensionless), ``mode``, ``t_move`` (s),
            ``tolerance``, ``band`` and ``width`` (dimensionless; None where open).
        """
        def finite(value: float) -> float | None:
            return float(value) if math.isfinite(value) else None

        return {"label": self.label, "output": self.output, "mode": self.mode,
                "t_move": self.t_move, "frequencies_hz": list(self.frequencies_hz),
                "errors": self.errors.tolist(),
                "rms_displacement": self.rms_displacement.tolist(),
                "rms_acceleration": self.rms_acceleration.tolist(),
                "residual_vibration": self.residual_vibration.T.tolist(),
                "tolerance": self.tolerance, "band_mode": self.band_mode,
                "band": [finite(v) for v in self.band], "width": finite(self.width)}

    def table(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of ``resvib robustness --csv``: one row per frequency error.

        Returns
        -------
        header : list of str
            ``error`` (a fraction, dimensionless), ``rms_displacement_m`` and
            ``rms_acceleration_m_s2`` (the output's unit, and per s^2).
        rows : list of list of float
            One row per error: the error (dimensionless), the RMS in the output's unit
            and in that unit per s^2.
        """
        unit = self.output_unit
        header = ["error", column("rms_displacement", unit),
                  column("rms_acceleration", rate_unit(unit, 2))]
        return header, [[float(e), float(d), float(a)] for e, d, a in zip(
            self.errors, self.rms_displacement, self.rms_acceleration, strict=True)]

    def to_pandas(self):
        """The curve as a pandas DataFrame: the columns of :meth:`table` (pandas optional).

        Returns
        -------
        pandas.DataFrame
            One row a frequency error, each column named with its unit.
        """
        from ..interop import data_frame

        return data_frame(*self.table())

    def plot(self, ax=None, *, path=None, label: str | None = None):
        """Residual RMS displacement against frequency error (%) on one axes.

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        label : str, optional
            Legend label (default :attr:`label`).

        Returns
        -------
        The axes.
        """
        from .. import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        if created:
            _, ax = plot.plt.subplots(figsize=(6.4, 4.2))
        ax.semilogy(100 * self.errors, np.maximum(self.rms_displacement, 1e-300),
                    label=label or self.label)
        ax.set_xlabel("frequency error (%)" + ("" if self.mode is None else
                                               f", mode {self.mode}"))
        ax.set_ylabel(f"residual RMS of {self.output}"
                      + (f" ({self.output_unit})" if self.output_unit else ""))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        return plot.finish(ax, path, created)

    def __str__(self) -> str:
        low, high = (f"{100 * v:+.1f} %" if math.isfinite(v) else "open" for v in self.band)
        head = (f"{self.label}: t_m {self.t_move:.6g} s; frequency error of "
                f"{'all modes' if self.mode is None else f'mode {self.mode}'}; mode "
                f"{self.band_mode} residual vibration <= {100 * self.tolerance:g} % from "
                f"{low} to {high}")
        lines = [head, f"{'error %':>9} {'rms_displacement':>18} {'rms_acceleration':>18} "
                       f"{'V mode ' + str(self.band_mode) + ' %':>14}"]
        for e, d, a, v in zip(self.errors, self.rms_displacement, self.rms_acceleration,
                              self.residual_vibration[:, self.band_mode - 1], strict=True):
            lines.append(f"{100 * e:>9.2f} {d:>18.6g} {a:>18.6g} {100 * v:>14.4g}")
        return "\n".join(lines)


def robustness(system, travel, profile, errors, *, mode: int | None = None,
               t_res: float = 4.0, tolerance: float = 0.05, band_mode: int = 1,
               label: str | None = None, input: str | None = None,
               output: str | None = None, timing_frequency: float | None = None,
               modes: int = 20) -> RobustnessCurve:
    """Residual vibration of a move against frequency error, in closed form.

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`resvib.design.motion_setup`.
    travel : float or sequence of float
        Travel of the driven input(s), m or rad.
    profile : str or motion profile
        The thesis notation (``"[*,0,2t1h,2]"``) or a piecewise-polynomial profile (a
        trapezoid, an S-curve, a shaped profile), starting at t = 0 with the travel of the
        (first) driven input; several inputs move with its timing, scaled to their travels.
    errors : array_like
        Frequency errors e > -1 (dimensionless; -0.3 ... 0.3 for +-30 %).
    mode : int, optional
        Only this mode's frequency is in error (default: all modes, s = 1 + e each).
    t_res : float
        Residual window, s.
    tolerance : float
        V in (0, 1) of the insensitivity band, dimensionless.
    band_mode : int
        The mode whose residual vibration the band measures.
    label : str, optional
        Name of the move (default the notation, or the profile's class).
    input, output, timing_frequency, modes
        See :func:`resvib.design.motion_setup`.

    Returns
    -------
    RobustnessCurve

    Examples
    --------
    >>> from resvib.io import load_system
    >>> curve = robustness(load_system("thesis-chain"), 0.05, "[*,0,2t1h,2]", [-0.1, 0, 0.1])
    >>> [f"{v:.3g}" for v in curve.rms_displacement]
    ['0.000613', '0.000407', '0.000562']
    """
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    engine = ModalResidual(setup, travel, t_res)
    move, signal = engine.signal(profile)
    errors = check_errors(errors)
    # measured about 4.5 kB an error (the batched modal responses and the curve's rows)
    check_memory(4096.0 * np.size(errors), f"a robustness curve of {np.size(errors)} errors")
    band_mode = engine.check_modes([band_mode])[0]
    if mode is not None:
        mode = engine.check_modes([mode])[0]
    values = engine.curve(signal, errors, mode)
    band = engine.band(signal, tolerance, band_mode)
    return RobustnessCurve(
        label or (profile if isinstance(profile, str) else type(profile).__name__), errors,
        values["rms_displacement"], values["rms_acceleration"], values["residual_vibration"],
        mode, float(move.t_move), float(tolerance), band, band_mode, setup.output,
        tuple(engine.frequency_hz(j) for j in range(1, engine.n_modes + 1)),
        setup.model.output_unit(setup.output))
