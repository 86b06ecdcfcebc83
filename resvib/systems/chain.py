"""The base-excited mass-spring-damper chain (thesis section 2.2, Figure 2.1).

Mass i is joined to mass i-1 (the moving base for i = 1) by spring k_i and
damper c_i. The base displacement z acts through k1 and c1:
u = [k1 z + c1 z', 0, ..., 0] (eq. 2.24-2.25).

Chains of up to eight masses take their matrices from the SymPy-derived code in
``resvib.generated.chain``; longer chains are assembled numerically (the two are
proved equal in the tests). Transfer functions of chains of up to five masses
come from the generated polynomials; longer chains use the numeric path
(python-control on M, C, K).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_gains, check_memory, check_nonnegative, check_positive
from ..generated import chain as generated
from ..model import LinearModel, coordinate_weights

__all__ = ["Chain", "assemble_chain_matrices"]


def _tuple(name: str, values: Sequence[float], check) -> tuple[float, ...]:
    if isinstance(values, np.ndarray):
        values = values.tolist()
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise ResvibError(f"{name} = {values!r}: must be a list of numbers")
    return tuple(check(f"{name}[{i}]", v) for i, v in enumerate(values))


def assemble_chain_matrices(
    masses: Sequence[float], dampers: Sequence[float], springs: Sequence[float]
) -> tuple[np.ndarray, ...]:
    """Plain numeric assembly of M, C, K, B0, B1 (the reference for the generated code).

    Parameters
    ----------
    masses : sequence of float
        m_i, kg.
    dampers : sequence of float
        c_i, N s/m.
    springs : sequence of float
        k_i, N/m.

    Returns
    -------
    tuple of ndarray
        M (kg), C (N s/m), K (N/m), B0 (N/m) and B1 (N s/m); see :meth:`Chain.matrices`.
    """
    n = len(masses)
    mass = np.diag(np.asarray(masses, dtype=float))
    matrices = []
    for values in (dampers, springs):
        matrix = np.zeros((n, n))
        for i, value in enumerate(values):  # element i joins i-1 (base for i = 0) and i
            matrix[i, i] += value
            if i > 0:
                matrix[i - 1, i - 1] += value
                matrix[i - 1, i] -= value
                matrix[i, i - 1] -= value
        matrices.append(matrix)
    b0 = np.zeros((n, 1))
    b1 = np.zeros((n, 1))
    b0[0, 0] = springs[0]
    b1[0, 0] = dampers[0]
    return mass, matrices[0], matrices[1], b0, b1


@dataclass(frozen=True)
class Chain:
    """An n-mass base-excited chain.

    Parameters
    ----------
    masses : sequence of float
        m_i > 0, kg.
    dampers : sequence of float
        c_i >= 0, N s/m; damper i joins mass i-1 (the base for i = 1) and mass i.
    springs : sequence of float
        k_i >= 0, N/m; spring i likewise.
    name : str
        Label for reports.
    """

    masses: tuple[float, ...]
    dampers: tuple[float, ...]
    springs: tuple[float, ...]
    name: str = "chain"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        masses = _tuple("masses", self.masses, check_positive)
        dampers = _tuple("dampers", self.dampers, check_nonnegative)
        springs = _tuple("springs", self.springs, check_nonnegative)
        if not masses:
            raise ResvibError("masses = []: a chain needs at least one mass")
        check_memory(3 * 8.0 * len(masses) ** 2, f"masses: dense matrices of {len(masses)} DOF")
        for label, values in (("dampers", dampers), ("springs", springs)):
            if len(values) != len(masses):
                raise ResvibError(
                    f"{label} has {len(values)} values, masses has {len(masses)}: "
                    "the lists must have the same length"
                )
        object.__setattr__(self, "masses", masses)
        object.__setattr__(self, "dampers", dampers)
        object.__setattr__(self, "springs", springs)

    @property
    def n(self) -> int:
        """Number of masses."""
        return len(self.masses)

    @property
    def uses_generated_matrices(self) -> bool:
        """True when the matrices come from the SymPy-derived code."""
        return self.n in generated.MATRICES

    @property
    def uses_generated_transfer(self) -> bool:
        """True when the transfer functions come from the SymPy-derived code."""
        return self.n in generated.OPEN_LOOP

    def matrices(self) -> tuple[np.ndarray, ...]:
        """M, C, K, B0, B1 as arrays (generated code where available).

        Returns
        -------
        M, C, K : ndarray, shape (n, n)
            kg, N s/m and N/m.
        B0, B1 : ndarray, shape (n, 1)
            The base displacement's columns, N/m and N s/m.
        """
        if self.uses_generated_matrices:
            parts = generated.MATRICES[self.n](self.masses, self.dampers, self.springs)
            return tuple(np.array(p, dtype=float) for p in parts)
        return assemble_chain_matrices(self.masses, self.dampers, self.springs)

    def linear_model(self) -> LinearModel:
        """The chain as a :class:`LinearModel` with input ``z`` and outputs ``x1 ... xn``.

        Built once and kept: the chain and the model are both immutable, so every move,
        sweep and loop of this chain shares the model's eigensystem and solvers.

        Returns
        -------
        LinearModel
        """
        if "model" not in self._cache:
            mass, damping, stiffness, b0, b1 = self.matrices()
            names = tuple(f"x{i}" for i in range(1, self.n + 1))
            self._cache["model"] = LinearModel(
                mass, damping, stiffness, B0=b0, B1=b1, input_names=("z",),
                coordinate_names=names, name=self.name, input_units=("m",),
            )
        return self._cache["model"]

    # ---------------------------------------------------------- transfer functions
    def receptance(self, output: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """H_j1(s) = [(s^2 M + s C + K)^-1]_j1 as (num, den), descending powers of s.

        Parameters
        ----------
        output : int, optional
            1-based mass index j (default: the last mass).

        Returns
        -------
        num, den : ndarray
            Descending powers of s, den monic; H in m/N (SI coefficients).
        """
        j = self._output(output)
        if self.uses_generated_transfer:
            nums, den = generated.OPEN_LOOP[self.n](self.masses, self.dampers, self.springs)
            return _normalise(nums[j - 1], den)
        nums, den = self._numeric_receptances()
        return _normalise(nums[j - 1], den)

    def base_transfer(self, output: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """X_j(s)/Z(s) = (c1 s + k1) H_j1(s), descending powers of s.

        Parameters
        ----------
        output : int, optional
            1-based mass index j (default: the last mass).

        Returns
        -------
        num, den : ndarray
            Descending powers of s, den monic; X_j/Z is dimensionless (m/m).
        """
        num, den = self.receptance(output)
        return _normalise(np.polymul([self.dampers[0], self.springs[0]], num), den)

    def closed_loop(
        self,
        gains: Sequence[float],
        feedback: str | Sequence[float] = "average",
        output: int | None = None,
        feedback_damping: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """X_j(s)/X_r(s) under the PID loop of Figure 2.16 / eq. 2.42.

        Parameters
        ----------
        gains : (Kp, Ki, Kd)
            PID gains of G1(s) = Kp + Ki/s + Kd s (base displacement per unit error).
        feedback : str or sequence of float
            The sensed signal sum_i w_i x_i, dimensionless weights (see
            :func:`resvib.model.coordinate_weights`).
        output : int, optional
            1-based mass index j (default: the last mass).
        feedback_damping : bool
            True (physical): z acts through c1 s + k1 in the loop as well. False: the
            thesis variant with c1 in the numerator only (docs/design.md section 5).

        Returns
        -------
        (num, den) : ndarray
            Descending powers of s, den monic.
        """
        j = self._output(output)
        kp, ki, kd = check_gains(gains)
        weights = coordinate_weights(feedback, self.n)
        if self.uses_generated_transfer:
            nums, den = generated.CLOSED_LOOP[self.n](
                self.masses, self.dampers, self.springs, (kp, ki, kd), weights,
                None if feedback_damping else 0.0,
            )
            return _normalise(nums[j - 1], den)
        return self._numeric_closed_loop((kp, ki, kd), weights, j, feedback_damping)

    def closed_loop_transfer_function(self, gains: Sequence[float],
                                      feedback: str | Sequence[float] = "average",
                                      output: str | None = None,
                                      feedback_damping: bool = True):
        """X_j(s)/X_r(s) under the PID loop (:meth:`closed_loop`) as a python-control TF.

        Parameters
        ----------
        gains : (Kp, Ki, Kd)
            PID gains; all zero gives the zero transfer function over the open-loop
            denominator.
        feedback : str or sequence of float
            The sensed signal (dimensionless weights, see :meth:`closed_loop`).
        output : str, optional
            The output name ``xj`` (default the last mass); another name gives None (the
            symbolic loop is derived for the masses only).
        feedback_damping : bool
            See :meth:`closed_loop`.

        Returns
        -------
        control.TransferFunction or None
        """
        import control

        name = f"x{self.n}" if output is None else output
        if not (name.startswith("x") and name[1:].isdigit() and 1 <= int(name[1:]) <= self.n):
            return None
        mass = int(name[1:])
        if not any(gains):
            _, den = self.receptance(mass)
            return control.tf([0.0], den)
        num, den = self.closed_loop(gains, feedback, mass, feedback_damping=feedback_damping)
        return control.tf(num, den)

    def _numeric_receptances(self) -> tuple[list[np.ndarray], np.ndarray]:
        """N_i and D of H_i1 = N_i/D from M, C, K numerically (scipy ss2tf), D monic."""
        mass, damping, stiffness, _, _ = self.matrices()
        unit = np.eye(self.n)[:, :1]
        model = LinearModel(mass, damping, stiffness, B0=unit, input_names=("f1",))
        tf = model.to_transfer_function(input="f1")
        den = np.asarray(tf.den[0][0], dtype=float)
        return [np.asarray(tf.num[i][0], dtype=float) for i in range(self.n)], den

    def _numeric_closed_loop(self, gains, weights, j, feedback_damping):
        """Eq. 2.42 multiplied through by s D(s), with numeric N_i and D."""
        kp, ki, kd = gains
        nums, den = self._numeric_receptances()
        pid = np.array([kd, kp, ki])
        c1, k1 = self.dampers[0], self.springs[0]
        sensed = np.zeros(1)
        for w, num in zip(weights, nums, strict=True):
            sensed = np.polyadd(sensed, w * num)
        loop = np.polymul(np.polymul([c1 if feedback_damping else 0.0, k1], pid), sensed)
        closed_den = np.polyadd(np.polymul([1.0, 0.0], den), loop)
        closed_num = np.polymul(np.polymul([c1, k1], pid), nums[j - 1])
        return _normalise(closed_num, closed_den)

    def _output(self, output: int | None) -> int:
        j = self.n if output is None else int(output)
        if not 1 <= j <= self.n:
            raise ResvibError(f"output = {output!r}: must be a mass index 1..{self.n}")
        return j


def _normalise(num: Sequence[float], den: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Trim leading zeros and scale so that the leading denominator coefficient is 1."""
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if num.size == 0:
        num = np.zeros(1)
    # cancel an explicit common factor s^k (e.g. Ki = 0 in a loop multiplied through by s)
    while num.size > 1 and den.size > 1 and num[-1] == 0.0 and den[-1] == 0.0:
        num, den = num[:-1], den[:-1]
    return num / den[0], den / den[0]
