"""The control laws of the loops: PID (one gains type and its validation) and state feedback.

u = Kp e + Ki int(e) dt + Kd de/dt with e = r - s (or, with the derivative on the
measurement, Kd d(-s)/dt: no derivative kick), plus an optional reference feedforward
Kff r. Units follow the loop: for a displacement actuator and sensor Kp is m/m, Ki 1/s
and Kd s; for a force actuator on a displacement sensor N/m, N/(m s) and N s/m. This room
imports the errors only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import ResvibError, check_finite, check_gains

__all__ = ["DERIVATIVES", "PID", "StateFeedback", "as_pid"]

#: Where the D term acts: on the error e (the thesis) or on the measurement -s.
DERIVATIVES = ("error", "measurement")


@dataclass(frozen=True)
class PID:
    """PID gains and the structure of the law.

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral and derivative gains (units of the loop, see the module).
    derivative : {"error", "measurement"}
        D on the error (a step reference gives a derivative kick) or on -s.
    feedforward : float
        Kff: the actuator signal gains Kff r, in actuator units per reference unit
        (with zero gains and Kff = 1 the actuator follows the reference: control off on
        the same grid and load as the loop).

    Raises
    ------
    ResvibError
        For a gain that is not a finite number or an unknown ``derivative``.

    Examples
    --------
    >>> as_pid("0.5,3,0.2").gains
    (0.5, 3.0, 0.2)
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    derivative: str = "error"
    feedforward: float = 0.0

    def __post_init__(self) -> None:
        for name, label in (("kp", "Kp"), ("ki", "Ki"), ("kd", "Kd"), ("feedforward", "Kff")):
            object.__setattr__(self, name, check_finite(label, getattr(self, name)))
        if self.derivative not in DERIVATIVES:
            raise ResvibError(
                f"derivative = {self.derivative!r}: must be 'error' (D on e = r - s, the "
                "thesis) or 'measurement' (D on -s, no derivative kick)"
            )

    @property
    def gains(self) -> tuple[float, float, float]:
        """(Kp, Ki, Kd), in the units of the loop (see the module)."""
        return (self.kp, self.ki, self.kd)

    @property
    def is_off(self) -> bool:
        """All three gains zero."""
        return not any(self.gains)

    def label(self) -> str:
        """``Kp=.., Ki=.., Kd=..`` for reports.

        Returns
        -------
        str
        """
        return f"Kp={self.kp:g}, Ki={self.ki:g}, Kd={self.kd:g}"

    def command(self, error, integral, rate, reference, q, qd):
        """The actuator signal z = Kp e + Ki S + Kd rate + Kff r (units of the actuator).

        Parameters
        ----------
        error, integral, rate : float or ndarray
            e (sensor units), S = sum(e) dt (sensor units x s) and the D term's rate
            (sensor units per s).
        reference : float or ndarray
            r, in units of the sensor.
        q, qd : ndarray
            The plant coordinates and velocities (SI; unused by a PID).

        Returns
        -------
        float or ndarray
            z, in units of the actuator.
        """
        return self.kp * error + self.ki * integral + self.kd * rate + self.feedforward * reference

    def to_dict(self) -> dict:
        """``{"Kp", "Ki", "Kd", "derivative", "feedforward"}``.

        Returns
        -------
        dict
            The gains in the units of the loop, the structure and Kff.
        """
        return {"Kp": self.kp, "Ki": self.ki, "Kd": self.kd, "derivative": self.derivative,
                "feedforward": self.feedforward}

    def __str__(self) -> str:
        return f"PID({self.label()}, D on {self.derivative})"


@dataclass(frozen=True, eq=False)
class StateFeedback:
    """State feedback on the plant's coordinates and velocities of the previous sample.

    z = Kr r - Kq . q - Kv . q' (a SampledLoop reads the plant one sample late, as for the
    PID).

    Parameters
    ----------
    position_gains : array_like, shape (n,)
        Kq, actuator units per unit of each coordinate (e.g. m/m, N/m).
    velocity_gains : array_like, shape (n,), optional
        Kv, actuator units per unit velocity of each coordinate (e.g. m s/m); default 0.
    reference_gain : float
        Kr, actuator units per unit reference (dimensionless for a displacement loop).

    Raises
    ------
    ResvibError
        For gains that are not finite or of different lengths.
    """

    position_gains: np.ndarray
    velocity_gains: np.ndarray | None = None
    reference_gain: float = 0.0

    #: no integral state (dimensionless: a state feedback has no Ki)
    ki: ClassVar[float] = 0.0
    #: no derivative state (dimensionless: a state feedback has no Kd)
    kd: ClassVar[float] = 0.0
    #: the D term's placement (unused)
    derivative: ClassVar[str] = "error"

    def __post_init__(self) -> None:
        kq = np.asarray(self.position_gains, dtype=float).reshape(-1)
        kv = np.zeros_like(kq) if self.velocity_gains is None else np.asarray(
            self.velocity_gains, dtype=float).reshape(-1)
        if kq.shape != kv.shape or not (np.all(np.isfinite(kq)) and np.all(np.isfinite(kv))):
            raise ResvibError(f"state feedback gains of shapes {kq.shape} and {kv.shape}: must "
                              "be finite and one per coordinate")
        object.__setattr__(self, "position_gains", kq)
        object.__setattr__(self, "velocity_gains", kv)
        object.__setattr__(self, "reference_gain", check_finite("reference_gain",
                                                                self.reference_gain))

    @property
    def gains(self) -> tuple[float, float, float]:
        """(0, 0, 0): a state feedback has no PID gains (dimensionless)."""
        return (0.0, 0.0, 0.0)

    def command(self, error, integral, rate, reference, q, qd):
        """z = Kr r - Kq . q - Kv . q' (actuator units); see :meth:`PID.command`.

        Parameters
        ----------
        error, integral, rate : float or ndarray
            Unused (in units of the sensor, times s, per s).
        reference : float or ndarray
            r, in units of the sensor.
        q, qd : ndarray
            The plant coordinates (m, rad) and velocities (m/s, rad/s) of the previous
            sample.

        Returns
        -------
        float or ndarray
            z, in units of the actuator.
        """
        return (self.reference_gain * reference - self.position_gains @ q
                - self.velocity_gains @ qd)

    def label(self) -> str:
        """A short description for reports.

        Returns
        -------
        str
        """
        return f"state feedback on {self.position_gains.size} coordinates"

    def to_dict(self) -> dict:
        """``{"position_gains", "velocity_gains", "reference_gain"}``.

        Returns
        -------
        dict
            Gains in actuator units per unit coordinate, velocity and reference.
        """
        return {"position_gains": self.position_gains.tolist(),
                "velocity_gains": self.velocity_gains.tolist(),
                "reference_gain": self.reference_gain}

    def __str__(self) -> str:
        return self.label()


def as_pid(gains, derivative: str = "error", feedforward: float = 0.0) -> PID:
    """A :class:`PID` from a PID, three numbers (Kp, Ki, Kd) or the text ``"KP,KI,KD"``.

    Parameters
    ----------
    gains : PID, sequence of 3 float or str
        The gains, in the units of the loop (see the module); a PID is returned
        unchanged.
    derivative, feedforward
        See :class:`PID` (ignored for a PID).

    Returns
    -------
    PID

    Raises
    ------
    ResvibError
        Unless ``gains`` is three finite numbers.
    """
    if isinstance(gains, (PID, StateFeedback)):
        return gains
    return PID(*check_gains(gains), derivative=derivative, feedforward=feedforward)
