"""How a system is driven by a motion profile: :class:`MotionSetup` (what
:mod:`resvib.design` moves). This room imports the errors only (the model for type hints).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ResvibError, check_finite

if TYPE_CHECKING:
    from ..model import LinearModel

__all__ = ["MotionSetup"]


@dataclass(frozen=True, eq=False)
class MotionSetup:
    """How a system is driven by a motion profile (what :mod:`resvib.design` moves).

    Parameters
    ----------
    model : LinearModel
        The model a move is computed on (e.g. a link's lowest bending modes).
    input : str or tuple of str
        The driven input (a base displacement in m, a joint angle in rad), or the inputs
        driven together by one profile timing (a robot's joint angles), each with its own
        travel.
    output : str
        The judged output.
    half_periods : ndarray
        t_jh of the notation's ``k t<j>h`` entries, s, in mode order.
    rotational : bool
        The travel is an angle (rad; degrees only at the edges), not a distance (m).
    output_acceleration_gain : float or tuple of float
        The judged output's absolute acceleration adds this times the input's
        acceleration (a sensor at radius x_s on a rotating link: x_s theta''), m/rad;
        one gain per input where there are several.
    """

    model: LinearModel
    input: str | tuple[str, ...]
    output: str
    half_periods: np.ndarray
    rotational: bool = False
    output_acceleration_gain: float | tuple[float, ...] = 0.0

    def __post_init__(self) -> None:
        gains = np.atleast_1d(np.asarray(self.output_acceleration_gain, dtype=float))
        if gains.size not in (1, len(self.inputs)) or (gains.size == 1 and len(self.inputs) > 1
                                                       and gains[0] != 0.0):
            raise ResvibError(f"output_acceleration_gain = {self.output_acceleration_gain!r}: "
                              f"give one gain per input ({len(self.inputs)})")

    @property
    def inputs(self) -> tuple[str, ...]:
        """The driven inputs (one name for a single-input move)."""
        return (self.input,) if isinstance(self.input, str) else tuple(self.input)

    @property
    def gains(self) -> tuple[float, ...]:
        """``output_acceleration_gain`` per input (m/rad, or output units per input unit)."""
        gains = np.atleast_1d(np.asarray(self.output_acceleration_gain, dtype=float))
        if gains.size == 1:
            gains = np.full(len(self.inputs), gains[0])
        return tuple(float(g) for g in gains)

    def weights(self, travel) -> dict[str, float]:
        """The travel of every driven input, checked: {input: d} (m or rad).

        Parameters
        ----------
        travel : float or sequence of float
            One travel per input (a single number for a single input), m or rad.

        Returns
        -------
        dict of str to float
            m or rad.

        Raises
        ------
        ResvibError
            If the count differs from the inputs' or a travel is not finite.
        """
        try:  # as objects, so that check_finite sees a boolean as one (float(True) = 1)
            values = np.atleast_1d(np.asarray(travel, dtype=object)).ravel()
            np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ResvibError(f"travel = {travel!r}: must be a number or one number per "
                              f"driven input ({', '.join(self.inputs)})") from None
        if values.size != len(self.inputs):
            raise ResvibError(f"travel = {travel!r}: expected {len(self.inputs)} value(s), one "
                              f"per driven input ({', '.join(self.inputs)})")
        return {name: check_finite(f"travel[{name}]" if values.size > 1 else "travel", v)
                for name, v in zip(self.inputs, values.tolist(), strict=True)}

    @property
    def timing_frequency_hz(self) -> float:
        """f of the first half period, 1/(2 t_1h), Hz."""
        return float(0.5 / self.half_periods[0])

    @property
    def input_unit(self) -> str:
        """The unit of the travel: ``rad`` for a rotation, else the model's input unit
        (``m`` for a base displacement, ``N`` for a force; ``""`` where not known)."""
        return "rad" if self.rotational else self.model.input_unit(self.inputs[0])

    @property
    def travel_names(self) -> tuple[str, str]:
        """The words of the travel and its peak rate, as results name them.

        ``("distance", "v_max")`` for a displacement (m), ``("angle", "omega_max")`` for
        a rotation (rad), ``("force", "rate_max")`` for a force (N), ``("moment",
        "rate_max")`` for a moment (N m) and ``("travel", "rate_max")`` otherwise.
        """
        if self.rotational:
            return "angle", "omega_max"
        return {"m": ("distance", "v_max"), "N": ("force", "rate_max"),
                "N m": ("moment", "rate_max")}.get(self.input_unit, ("travel", "rate_max"))
