"""The PID law: one gains type and its validation, used by every controller in resvib.

u = Kp e + Ki int(e) dt + Kd de/dt with e = r - s (or, with the derivative on the
measurement, Kd d(-s)/dt: no derivative kick), plus an optional reference feedforward
Kff r. Units follow the loop: for a displacement actuator and sensor Kp is m/m, Ki 1/s
and Kd s; for a force actuator on a displacement sensor N/m, N/(m s) and N s/m. This room
imports the errors only.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ResvibError, check_finite, check_gains

__all__ = ["DERIVATIVES", "PID", "as_pid"]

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
    if isinstance(gains, PID):
        return gains
    return PID(*check_gains(gains), derivative=derivative, feedforward=feedforward)
