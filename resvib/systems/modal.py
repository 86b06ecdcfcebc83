"""The ``[modal]`` model kind: a machine given by its modes, as a measurement gives them.

A modal model gives each mode r by its undamped natural frequency f_r (Hz), its damping
ratio zeta_r and, where known, the gain g_kr from the input to each sensor k. The
convention of the gains (the one :mod:`resvib.measure` writes and this builder reads):

- input ``"axis"`` (the moved axis' position u, in m or rad, as every resvib model's
  base motion)::

      y_k(s) = sum_r g_kr (-s^2 U(s)) / (s^2 + 2 zeta_r omega_r s + omega_r^2)

  with y_k the sensor's displacement *relative to the moving axis* (m, or rad) and U the
  axis position: g_kr is dimensionless (m/m) or in m/rad. A sensor riding on the machine
  reads the absolute s^2 y_k + s^2 U (an accelerometer along the axis): the absolute
  acceleration adds the axis' own acceleration with gain 1 where the sensor's
  displacement unit is the axis' (m on a linear axis, rad for a gyroscope on a rotary
  one), and 0 otherwise (an accelerometer on a rotary axis: its radius is not in the
  model). After the move U'' = 0 and the residual is s^2 y_k alone, whatever that gain.
- input ``"force"`` (N at a point)::

      y_k(s) = sum_r g_kr F(s) / (s^2 + 2 zeta_r omega_r s + omega_r^2)

  g_kr in m/(N s^2): the residue of the receptance in this normalised form (an
  accelerance (m/s^2)/N is s^2 times the receptance).

In modal coordinates eta_r this is the :class:`~resvib.model.LinearModel` with M = I,
C = diag(2 zeta_r omega_r), K = diag(omega_r^2), the axis input through the inertia
matrix B2 = -1 (each mode driven by -u'') or the force through B0 = 1, and the outputs
y_k = sum_r g_kr eta_r. Each sensor states what it measures (``"m/s^2"``: an
accelerometer; ``"m"``, ``"m/s"`` or the rad forms), its unit and the order of the time
derivative it measures; its gains are in that unit's displacement (m or rad) per input
unit, and the model's output is that displacement. The one modal-residual engine
(:mod:`resvib.design.engine`) takes this model by its poles and gains like any other.

A bare ring-down identifies f and zeta but no gains: such a model says its gains are
unknown, serves :meth:`ModalSystem.modal_analysis` (and a shaper designed from frequencies), and
every computation that needs the gains (a move, a sweep, a design, a robustness curve)
refuses it in one line instead of assuming 1.

Units of measured channels are read by :mod:`resvib.measure.units`, a layer above this
one: :func:`resvib.io.builders.modal_from_table` converts them and hands this builder SI
units and derivative orders.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_count, check_positive
from ..model import LinearModel
from ..modes import ModalResult
from ..motion import MotionSetup

__all__ = ["INPUTS", "ModalMode", "ModalSystem"]

#: input kind -> the input units it may have
INPUTS = {"axis": ("m", "rad"), "force": ("N",)}

#: derivative order -> the suffix of an SI motion unit (m, m/s, m/s^2)
_SUFFIX = {0: "", 1: "/s", 2: "/s^2"}


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ResvibError(f"{name} = {value!r}: must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ResvibError(f"{name} = {value!r}: must be finite")
    return value


@dataclass(frozen=True)
class ModalMode:
    """One mode of a :class:`ModalSystem`.

    Parameters
    ----------
    frequency : float
        Undamped natural frequency f_n = omega_n / (2 pi), Hz (> 0, finite).
    damping : float
        Damping ratio zeta, dimensionless, 0 <= zeta < 1.
    gains : sequence of float, optional
        g_kr, one per output: the output's displacement unit per input unit (m/m, m/rad
        or m/(N s^2); see the module notes for the convention); None where unknown.
    frequency_uncertainty : float, optional
        One standard deviation of ``frequency`` as identified, Hz (>= 0).
    damping_uncertainty : float, optional
        One standard deviation of ``damping``, dimensionless (>= 0).
    """

    frequency: float
    damping: float
    gains: tuple[float, ...] | None = None
    frequency_uncertainty: float | None = None
    damping_uncertainty: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        frequency = _finite("frequency", self.frequency)
        if frequency <= 0:
            raise ResvibError(f"frequency = {self.frequency!r}: must be > 0 (Hz)")
        if not 1e-100 < frequency < 1e100:
            raise ResvibError(f"frequency = {self.frequency!r}: must be within 1e-100 ... "
                              "1e100 Hz (omega^2 in double range)")
        damping = _finite("damping", self.damping)
        if not 0.0 <= damping < 1.0:
            raise ResvibError(f"damping = {self.damping!r}: must be in [0, 1) (a damping "
                              "ratio; an overdamped mode does not ring)")
        set_(self, "frequency", frequency)
        set_(self, "damping", damping)
        if self.gains is not None:
            if isinstance(self.gains, (str, bytes)) or not isinstance(
                    self.gains, (Sequence, np.ndarray)):
                raise ResvibError(f"gains = {self.gains!r}: must be a list of numbers")
            set_(self, "gains", tuple(_finite(f"gains[{i}]", g)
                                      for i, g in enumerate(self.gains)))
        for key in ("frequency_uncertainty", "damping_uncertainty"):
            value = getattr(self, key)
            if value is not None:
                value = _finite(key, value)
                if value < 0:
                    raise ResvibError(f"{key} = {value!r}: must be >= 0 (a standard "
                                      "deviation)")
                set_(self, key, value)

    @property
    def omega(self) -> float:
        """omega_n = 2 pi f_n, rad/s."""
        return 2.0 * math.pi * self.frequency


@dataclass(frozen=True)
class ModalSystem:
    """A machine given by its modes (the ``[modal]`` model kind; see the module notes).

    Parameters
    ----------
    modes : sequence of ModalMode
        The modes, in any order (kept in ascending frequency).
    input : {"axis", "force"}
        What drives the modes: the moved axis' position or a force at a point.
    input_unit : str
        ``"m"`` or ``"rad"`` for an axis, ``"N"`` for a force.
    outputs : sequence of str
        Sensor names, one per gain of every mode.
    output_units : sequence of str
        The SI unit each sensor measures (``"m/s^2"``, ``"m"``, ``"rad/s"``, ...).
    output_orders : sequence of int
        The order of the time derivative each sensor measures (0, 1 or 2), as
        :func:`resvib.measure.units.derivative_order` reads it from the unit.
    name : str
        Label for reports.
    source : str
        The file the model came from (named in errors).
    """

    modes: tuple[ModalMode, ...]
    input: str = "axis"
    input_unit: str = "m"
    outputs: tuple[str, ...] = ("sensor",)
    output_units: tuple[str, ...] = ("m/s^2",)
    output_orders: tuple[int, ...] = (2,)
    name: str = "modal model"
    source: str = "<modal>"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        modes = tuple(self.modes)
        if not modes:
            raise ResvibError("modes = []: a modal model needs at least one mode")
        for i, mode in enumerate(modes):
            if not isinstance(mode, ModalMode):
                raise ResvibError(f"modes[{i}] = {mode!r}: must be a ModalMode")
        if self.input not in INPUTS:
            raise ResvibError(f"input = {self.input!r}: must be one of {', '.join(INPUTS)}")
        if self.input_unit not in INPUTS[self.input]:
            raise ResvibError(f"input_unit = {self.input_unit!r}: an input {self.input!r} is "
                              f"in {' or '.join(INPUTS[self.input])}")
        outputs = tuple(self.outputs) if not isinstance(self.outputs, str) else (self.outputs,)
        if not outputs or any(not isinstance(o, str) or not o.strip() for o in outputs):
            raise ResvibError(f"outputs = {list(outputs)!r}: must be one or more sensor names")
        if len(set(outputs)) != len(outputs):
            raise ResvibError(f"outputs = {list(outputs)!r}: a sensor name is given twice")
        for key in ("output_units", "output_orders"):
            values = tuple(getattr(self, key))
            if len(values) != len(outputs):
                raise ResvibError(f"{key} = {list(values)!r}: must have one entry per output "
                                  f"({len(outputs)}: {', '.join(outputs)})")
            set_(self, key, values)
        for unit, order in zip(self.output_units, self.output_orders, strict=True):
            if order not in _SUFFIX or unit != self._displacement(unit, order) + _SUFFIX[order]:
                raise ResvibError(f"output_units = {unit!r}: with derivative order {order!r} "
                                  "must be m, m/s, m/s^2 or their rad forms")
        known = [mode.gains is not None for mode in modes]
        if any(known) and not all(known):
            missing = [i + 1 for i, k in enumerate(known) if not k]
            raise ResvibError(f"modes[{missing[0] - 1}].gains: missing while other modes give "
                              "theirs; give the gains of every mode or of none (unknown)")
        for i, mode in enumerate(modes):
            if mode.gains is not None and len(mode.gains) != len(outputs):
                raise ResvibError(f"modes[{i}].gains = {list(mode.gains)!r}: must give one gain "
                                  f"per output ({len(outputs)}: {', '.join(outputs)})")
        order = sorted(range(len(modes)), key=lambda i: modes[i].frequency)
        set_(self, "modes", tuple(modes[i] for i in order))
        set_(self, "outputs", outputs)

    @staticmethod
    def _displacement(unit: str, order: int) -> str:
        """The displacement unit (m or rad) of a sensor's SI unit of derivative ``order``."""
        base = unit[:len(unit) - len(_SUFFIX.get(order, ""))] if order else unit
        return base if base in ("m", "rad") else "?"

    # ------------------------------------------------------------------ properties
    @property
    def gains_known(self) -> bool:
        """True where every mode gives its gains (not a bare ring-down)."""
        return self.modes[0].gains is not None

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return len(self.modes)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies f_n, ascending, Hz."""
        return np.array([m.frequency for m in self.modes])

    @property
    def damping_ratios(self) -> np.ndarray:
        """Damping ratios zeta, dimensionless, in mode order."""
        return np.array([m.damping for m in self.modes])

    @property
    def gain_matrix(self) -> np.ndarray:
        """G with G[k, r] = g_kr, shape (outputs, modes); output displacement unit per
        input unit (m/m, m/rad, m/(N s^2)).

        Raises
        ------
        ResvibError
            Where the gains are unknown (:meth:`require_gains`).
        """
        self.require_gains("the gains")
        return np.array([m.gains for m in self.modes], dtype=float).T

    @property
    def displacement_units(self) -> tuple[str, ...]:
        """The displacement unit (m or rad) of every sensor: the unit of the model's
        outputs and of the numerator of the gains."""
        return tuple(self._displacement(u, o)
                     for u, o in zip(self.output_units, self.output_orders, strict=True))

    @property
    def riding_gains(self) -> tuple[float, ...]:
        """Per sensor, the gain of the axis' own acceleration in the sensor's absolute
        acceleration (1 where the sensor rides on the axis in the axis' unit, else 0),
        output unit per input unit."""
        return tuple(1.0 if self.input == "axis" and unit == self.input_unit else 0.0
                     for unit in self.displacement_units)

    def require_gains(self, what: str = "this computation") -> None:
        """Refuse, in one line, what needs gains a free decay did not identify.

        Parameters
        ----------
        what : str
            What needs them (for the message).

        Raises
        ------
        ResvibError
            Naming the model's file, where the gains are unknown.
        """
        if not self.gains_known:
            raise ResvibError(
                f"{self.source}: the modal model's gains are unknown (identified from a free "
                f"decay): {what} needs the gain of each mode to the sensor; identify them "
                "from an FRF of a known input or a recording of a known move (resvib "
                "identify --distance D --profile NOTATION), or give gains = [...] per mode")

    # ------------------------------------------------------------------ models
    def _matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        omega = 2.0 * math.pi * self.frequencies_hz
        n = omega.size
        column = np.ones((n, 1))
        zero = np.zeros((n, 1))
        load = (zero, -column) if self.input == "axis" else (column, zero)
        return (np.eye(n), np.diag(2.0 * self.damping_ratios * omega), np.diag(omega**2),
                *load)

    def linear_model(self) -> LinearModel:
        """The model in modal coordinates (see the module notes), built once.

        Returns
        -------
        LinearModel
            M = I, C = diag(2 zeta omega) (1/s), K = diag(omega^2) (1/s^2), the input
            ``axis`` through B2 = -1 (or ``force`` through B0 = 1), coordinates ``mode1
            ...`` and the sensors as outputs y = G eta in their displacement units.

        Raises
        ------
        ResvibError
            Where the gains are unknown (the outputs would be guesses).
        """
        self.require_gains("a model with outputs")
        if "model" not in self._cache:
            mass, damping, stiffness, b0, b2 = self._matrices()
            self._cache["model"] = LinearModel(
                mass, damping, stiffness, B0=b0, B2=b2, input_names=(self.input,),
                output_matrix=self.gain_matrix, output_names=self.outputs,
                coordinate_names=tuple(f"mode{r + 1}" for r in range(self.n_modes)),
                name=self.name, output_units=self.displacement_units,
                input_units=(self.input_unit,))
        return self._cache["model"]

    def modal_analysis(self, count: int | None = None) -> ModalResult:
        """The modal table from f and zeta alone (no gains needed).

        Parameters
        ----------
        count : int, optional
            The lowest ``count`` modes (default all).

        Returns
        -------
        ModalResult
            Natural and damped frequencies (Hz), damping ratios, half periods (s); the
            mode shapes are the unit vectors of the modal coordinates.
        """
        if "modes" not in self._cache:
            mass, damping, stiffness, _, _ = self._matrices()
            self._cache["modes"] = LinearModel(mass, damping, stiffness,
                                               name=self.name).modes()
        result = self._cache["modes"]
        if count is None:
            return result
        count = min(check_count("count", count), self.n_modes)
        shapes = result.mode_shapes[:, :count]
        return ModalResult(result.natural_frequencies_hz[:count], shapes,
                           result.eigenvalues[:count], result.damping_ratios[:count],
                           result.damped_frequencies_hz[:count],
                           None if result.modal_damping is None
                           else result.modal_damping[:count],
                           None if result.rounding_errors is None
                           else result.rounding_errors[:count])

    def motion_setup(self, timing_frequency: float | None = None, modes: int = 20
                     ) -> MotionSetup:
        """How a move of the axis (or a force profile) drives the modes (for
        :mod:`resvib.design`).

        The move is computed on the ``modes`` lowest modes, driven by the input, judged
        at the first sensor (its displacement relative to the axis; its absolute
        acceleration adds :attr:`riding_gains` times the axis' acceleration), timed by
        the damped half periods t_jh = 1/(2 f_jd) (or ``timing_frequency`` for f1).

        Parameters
        ----------
        timing_frequency : float, optional
            f1 for the notation's ``t1h``, Hz.
        modes : int
            Modes kept.

        Returns
        -------
        MotionSetup

        Raises
        ------
        ResvibError
            Where the gains are unknown.
        """
        self.require_gains("a move")
        model = self.linear_model()
        keep = min(check_count("modes", modes), self.n_modes)
        if keep < self.n_modes:
            model = LinearModel(model.M[:keep, :keep], model.C[:keep, :keep],
                                model.K[:keep, :keep], B0=model.B0[:keep], B2=model.B2[:keep],
                                input_names=model.input_names,
                                output_matrix=model.output_matrix[:, :keep],
                                output_names=model.output_names,
                                coordinate_names=model.coordinate_names[:keep],
                                name=f"{self.name} ({keep} modes)",
                                output_units=model.output_units, input_units=model.input_units)
        halves = np.array(self.modal_analysis(keep).half_periods_s, dtype=float)
        if timing_frequency is not None:
            halves[0] = 0.5 / check_positive("timing_frequency", timing_frequency)
        return MotionSetup(model, self.input, self.outputs[0], halves,
                           rotational=self.input_unit == "rad",
                           output_acceleration_gain=self.riding_gains[0])

    @classmethod
    def from_model(cls, model: LinearModel, *, input: str | None = None,
                   outputs: Sequence[str] | None = None, count: int | None = None,
                   order: int = 0, name: str | None = None) -> ModalSystem:
        """The modal model of a base-moved :class:`~resvib.model.LinearModel` (what a
        perfect modal test of it would identify), in this module's gain convention.

        With r = K^-1 B0 the coordinates' static response to a unit input (the rigid
        motion it imposes: the chain's r = 1) and the relative coordinates q - r u, the
        model is M y'' + C y' + K y = (B1 - C r) u' + (B2 - M r) u''. Where B1 = C r (the
        input acts through springs and dampers in parallel, as a chain's base does), the
        mass-normalised undamped modes phi_r give the gains
        g_kr = (c_k phi_r) (-phi_r^T (B2 - M r)) with c_k the output row, the frequencies
        and zeta_r = phi_r^T C phi_r / (2 omega_r).

        Parameters
        ----------
        model : LinearModel
            Base-moved by ``input`` (m or rad), dense.
        input : str, optional
            The moved input (default the first).
        outputs : sequence of str, optional
            The sensors (default every output).
        count : int, optional
            The lowest modes kept (default all).
        order : int
            The derivative the sensors measure (0 displacement, 1 velocity, 2
            acceleration): sets their units; the gains are the same.
        name : str, optional
            Default the model's name.

        Returns
        -------
        ModalSystem

        Raises
        ------
        ResvibError
            Where B1 != C r (the input drives the relative motion through its rate: no
            form of this convention), or an output is not in m or rad. Where the damping
            is not classical the modal damping ratios keep only the diagonal of
            Phi^T C Phi: the coupling left out is the model's non-proportionality (see
            tests/test_modal_model.py for its size on the thesis chain).
        """
        index = 0 if input is None else model.input_index(input)
        mass, damping, stiffness = model.dense_matrices()
        rigid = np.linalg.solve(stiffness, model.B0[:, index])
        rate = model.B1[:, index] - damping @ rigid
        scale = max(float(np.abs(model.B1[:, index]).max()), float(np.abs(damping).max()),
                    1e-300)
        if np.abs(rate).max() > 1e-9 * scale:
            raise ResvibError(f"input = {model.input_names[index]!r}: drives the relative "
                              "motion through its rate (B1 != C r); a modal model of this "
                              "convention takes an axis moved through springs and dampers "
                              "in parallel, or through its inertia")
        result = model.modes()
        shapes = result.mode_shapes
        keep = shapes.shape[1] if count is None else min(check_count("count", count),
                                                          shapes.shape[1])
        shapes = shapes[:, :keep]
        omega = 2.0 * math.pi * result.natural_frequencies_hz[:keep]
        participation = -shapes.T @ (model.B2[:, index] - mass @ rigid)
        zeta = np.einsum("ir,ij,jr->r", shapes, damping, shapes) / (2.0 * omega)
        names = tuple(model.output_names) if outputs is None else tuple(outputs)
        rows = np.array([model.output_row(k) for k in names])
        gains = (rows @ shapes) * participation
        units = []
        for k in names:
            unit = model.output_unit(k)
            if unit not in ("m", "rad"):
                raise ResvibError(f"outputs: {k!r} is in {unit!r}, not m or rad")
            units.append(unit + _SUFFIX[order])
        modes = tuple(ModalMode(float(f), float(z), tuple(float(g) for g in gains[:, r]))
                      for r, (f, z) in enumerate(zip(result.natural_frequencies_hz[:keep],
                                                     zeta, strict=True)))
        input_unit = model.input_unit(model.input_names[index]) or "m"
        return cls(modes, "axis", input_unit, names, tuple(units), (order,) * len(names),
                   name=model.name if name is None else name)

    # ------------------------------------------------------------------ the file
    def to_toml(self, comment: str = "") -> str:
        """The model as a ``[modal]`` model file (what ``resvib identify --out`` writes).

        Parameters
        ----------
        comment : str
            Provenance, written as comment lines at the top (how the modes were
            identified, from what, when).

        Returns
        -------
        str
            TOML text that :func:`resvib.io.parse_system` reads back to this model
            (numbers written with 17 significant digits: exact round trip).
        """
        def text(value: str) -> str:
            return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'

        def number(value: float) -> str:
            return repr(float(value))

        lines = [f"# {line}" if line else "#" for line in comment.splitlines()]
        lines += ["[modal]", f"name = {text(self.name)}", f"input = {text(self.input)}",
                  f"input_unit = {text(self.input_unit)}",
                  "outputs = [" + ", ".join(text(o) for o in self.outputs) + "]",
                  "output_units = [" + ", ".join(text(u) for u in self.output_units) + "]"]
        for mode in self.modes:
            lines += ["", "[[modal.modes]]", f"frequency = {number(mode.frequency)}",
                      f"damping = {number(mode.damping)}"]
            if mode.gains is not None:
                lines.append("gains = [" + ", ".join(number(g) for g in mode.gains) + "]")
            for key in ("frequency_uncertainty", "damping_uncertainty"):
                if getattr(mode, key) is not None:
                    lines.append(f"{key} = {number(getattr(mode, key))}")
        return "\n".join(lines) + "\n"
