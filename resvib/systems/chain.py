"""The base-excited mass-spring-damper chain (thesis section 2.2, Figure 2.1).

Mass i is joined to mass i-1 (the moving base for i = 1) by spring k_i and
damper c_i. The base displacement z acts through k1 and c1:
u = [k1 z + c1 z', 0, ..., 0] (eq. 2.24-2.25).

Chains of up to eight masses take their matrices from the SymPy-derived code in
``resvib.generated.chain``; longer chains are assembled numerically (the two are
proved equal in the tests). Transfer functions of chains of up to five masses
come from the generated polynomials; longer chains from the subtraction-free
continuant recurrence of :func:`chain_polynomials` (the two agree to round-off, and
both to exact rational arithmetic, in tests/test_transfer.py). Frequency responses
come from direct solves of the tridiagonal (s^2 M + s C + K) x = e_1, never from the
polynomials (:meth:`Chain.receptance_response`, :meth:`Chain.closed_loop_response`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from functools import partial

import numpy as np

from ..errors import ResvibError, check_gains, check_memory, check_nonnegative, check_positive
from ..generated import chain as generated
from ..model import LinearModel, coordinate_weights
from ..transfer import accurate_transfer_function

__all__ = ["Chain", "assemble_chain_matrices", "chain_polynomials"]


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


def _add(a: list, b: list) -> list:
    """a + b, coefficient lists in ascending powers of s."""
    if len(a) < len(b):
        a, b = b, a
    return [x + y for x, y in zip(a, b, strict=False)] + a[len(b):]


def _mul(a: list, b: list) -> list:
    """a b, coefficient lists in ascending powers of s (plain sums of products)."""
    out = [type(a[0] * b[0])(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] = out[i + j] + x * y
    return out


def chain_polynomials(masses: Sequence, dampers: Sequence, springs: Sequence
                      ) -> tuple[list[list], list]:
    """N_j and D of H_j1(s) = [(s^2 M + s C + K)^-1]_j1 = N_j(s)/D(s), subtraction-free.

    With e_i(s) = c_i s + k_i (element i joins mass i-1, the base for i = 1, to mass i),
    e_{n+1} = 0 and P_i the determinant of the trailing block i..n of
    A(s) = s^2 M + s C + K, the three-term continuant P_i = A_ii P_{i+1} - e_{i+1}^2
    P_{i+2} subtracts; with Q_i = P_i - e_i P_{i+1} it becomes

        P_{n+1} = Q_{n+1} = 1,   Q_i = m_i s^2 P_{i+1} + e_{i+1} Q_{i+1},
        P_i = Q_i + e_i P_{i+1},

    and D = det A = P_1, N_j = e_2 e_3 ... e_j P_{j+1}. For m, c, k >= 0 every step
    adds products of polynomials with non-negative coefficients, and a sum of
    non-negative terms keeps the relative errors of its terms: counting the roundings
    on the longest path, each coefficient of D and of every N_j is within (3 n + 1) u
    of its exact value (u = 2^-53, the unit round-off), whatever the spread of the
    parameters. The same code runs on :class:`fractions.Fraction` inputs for exact
    results.

    Parameters
    ----------
    masses, dampers, springs : sequence of float or Fraction
        m_i (kg), c_i (N s/m) and k_i (N/m), i = 1..n.

    Returns
    -------
    numerators : list of list
        N_1 ... N_n, ascending powers of s (SI: N_j in (N/m)^(j-1) times the units of
        P_{j+1}).
    denominator : list
        D = det(s^2 M + s C + K), ascending powers of s (SI).
    """
    n = len(masses)
    one = masses[0] / masses[0]
    zero = one - one
    e = [[springs[i], dampers[i]] for i in range(n)] + [[zero]]
    trailing = [[one]] * (n + 2)  # P_i at index i - 1; P_{n+1} = 1
    q = [one]  # Q_{n+1}
    for i in range(n - 1, -1, -1):
        q = _add([zero, zero] + [masses[i] * v for v in trailing[i + 1]], _mul(e[i + 1], q))
        trailing[i] = _add(q, _mul(e[i], trailing[i + 1]))
    numerators, couplings = [], [one]
    for j in range(n):
        if j > 0:
            couplings = _mul(couplings, e[j])
        numerators.append(_mul(couplings, trailing[j + 1]))
    return numerators, trailing[0]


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
            model = LinearModel(
                mass, damping, stiffness, B0=b0, B1=b1, input_names=("z",),
                coordinate_names=names, name=self.name, input_units=("m",),
            )
            model.set_exact_transfer(self._model_transfer)
            self._cache["model"] = model
        return self._cache["model"]

    def _model_transfer(self, input_index: int, output_index: int):
        """(num, den) of the linear model's x_j/z: :meth:`base_transfer` (input 0 is z)."""
        assert input_index == 0
        return self.base_transfer(output_index + 1)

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
            Descending powers of s, den monic; H in m/N (SI coefficients). Every
            coefficient is a sum of products of non-negative numbers, within
            (6 n + 3) u of the exact rational value for the subtraction-free
            :func:`chain_polynomials` (n > 5; 8.3e-15 at n = 12) and within 600 u
            (6.7e-14; at most 166 monomials of 10 factors) for the generated polynomials
            (n <= 5).
        """
        j = self._output(output)
        nums, den = self._receptances()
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
        j = self._output(output)
        nums, den = self._receptances()
        return _normalise(_mul([self.springs[0], self.dampers[0]], nums[j - 1]), den)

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

        Notes
        -----
        With non-negative gains and weights, eq. 2.42 multiplied through by s D(s) only
        adds products of non-negative polynomials: each coefficient is within
        (8 n + 18) u of the exact value (1.3e-14 at n = 12; 600 u for the generated
        sums of up to 574 monomials at n <= 5). A negative gain or
        weight makes the sums cancel, with no useful bound in floating point; such loops
        are computed in exact rational arithmetic (:class:`fractions.Fraction`, from the
        same recurrence) and rounded once, so every coefficient is the correctly rounded
        exact value.
        """
        j = self._output(output)
        kp, ki, kd = check_gains(gains)
        weights = coordinate_weights(feedback, self.n)
        signed = min(kp, ki, kd, *weights) < 0
        if self.uses_generated_transfer and not signed:
            nums, den = generated.CLOSED_LOOP[self.n](
                self.masses, self.dampers, self.springs, (kp, ki, kd), weights,
                None if feedback_damping else 0.0,
            )
            return _normalise(list(nums[j - 1])[::-1], list(den)[::-1])
        return self._numeric_closed_loop((kp, ki, kd), weights, j, feedback_damping,
                                         exact=signed)

    def receptance_response(self, s, output: int | None = None) -> np.ndarray:
        """H_j1(s) from direct solves of (s^2 M + s C + K) x = e_1 (no polynomials).

        Parameters
        ----------
        s : complex or array of complex
            Laplace variable(s), 1/s (s = 2 π j f for a frequency response).
        output : int, optional
            1-based mass index j (default: the last mass).

        Returns
        -------
        ndarray of complex
            H_j1, m/N, shaped like s. Within 1e-10 relative of an extended-precision
            solve from 0.01 Hz to 10 kHz for chains of up to 12 masses
            (tests/test_transfer.py).
        """
        j = self._output(output)
        s_arr = np.asarray(s, dtype=complex)
        return self._columns(s_arr.reshape(-1))[:, j - 1].reshape(s_arr.shape)

    def closed_loop_response(
        self,
        s,
        gains: Sequence[float],
        feedback: str | Sequence[float] = "average",
        output: int | None = None,
        feedback_damping: bool = True,
    ) -> np.ndarray:
        """X_j(s)/X_r(s) of :meth:`closed_loop` from direct solves (no polynomials).

        With x = (s^2 M + s C + K)^-1 e_1, G~ = Kd s^2 + Kp s + Ki and w the weights,
        X_j/X_r = (c1 s + k1) G~ x_j / (s + (cf s + k1) G~ w.x) (cf = c1, or 0 for the
        thesis variant); for Ki = 0 the factor s is divided out.

        Parameters
        ----------
        s : complex or array of complex
            Laplace variable(s), 1/s.
        gains, feedback, output, feedback_damping
            See :meth:`closed_loop`.

        Returns
        -------
        ndarray of complex
            X_j/X_r, dimensionless (m/m), shaped like s.
        """
        j = self._output(output)
        kp, ki, kd = check_gains(gains)
        weights = np.asarray(coordinate_weights(feedback, self.n))
        s_arr = np.asarray(s, dtype=complex)
        flat = s_arr.reshape(-1)
        x = self._columns(flat)
        c1, k1 = self.dampers[0], self.springs[0]
        cf = c1 if feedback_damping else 0.0
        if ki == 0:  # G = Kp + Kd s: no integrator to multiply through
            pid, lead = kd * flat + kp, np.ones_like(flat)
        else:
            pid, lead = (kd * flat + kp) * flat + ki, flat
        value = (c1 * flat + k1) * pid * x[:, j - 1] / (lead + (cf * flat + k1) * pid
                                                          * (x @ weights))
        return value.reshape(s_arr.shape)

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
            Its coefficients are :meth:`closed_loop`'s; calling it (and Bode data)
            evaluates :meth:`closed_loop_response`.
        """
        name = f"x{self.n}" if output is None else output
        if not (name.startswith("x") and name[1:].isdigit() and 1 <= int(name[1:]) <= self.n):
            return None
        mass = int(name[1:])
        if not any(gains):
            _, den = self.receptance(mass)
            return accurate_transfer_function([0.0], den, lambda s: np.zeros(s.shape))
        num, den = self.closed_loop(gains, feedback, mass, feedback_damping=feedback_damping)
        evaluate = partial(self.closed_loop_response, gains=gains, feedback=feedback,
                           output=mass, feedback_damping=feedback_damping)
        return accurate_transfer_function(num, den, evaluate)

    def _columns(self, s: np.ndarray) -> np.ndarray:
        """x = (s^2 M + s C + K)^-1 e_1 for each s, shape (len(s), n), m/N."""
        mass, damping, stiffness, _, _ = self.matrices()
        unit = np.zeros(self.n, dtype=complex)
        unit[0] = 1.0
        out = np.empty((s.size, self.n), dtype=complex)
        for i, si in enumerate(s):
            try:
                out[i] = np.linalg.solve(si * si * mass + si * damping + stiffness, unit)
            except np.linalg.LinAlgError:  # s is a pole (s = 0 of a chain free at the base)
                out[i] = complex(np.inf, np.nan)
        return out

    def _receptances(self) -> tuple[list, list]:
        """N_1..N_n and D of H_j1 (generated code for n <= 5, else the recurrence), cached.

        The generated lists are descending powers of s; they are returned ascending, as
        :func:`chain_polynomials` gives them.
        """
        if "receptances" not in self._cache:
            if self.uses_generated_transfer:
                nums, den = generated.OPEN_LOOP[self.n](self.masses, self.dampers,
                                                        self.springs)
                nums, den = [list(num)[::-1] for num in nums], list(den)[::-1]
            else:
                nums, den = chain_polynomials(self.masses, self.dampers, self.springs)
            self._cache["receptances"] = (nums, den)
        return self._cache["receptances"]

    def _numeric_receptances(self) -> tuple[list[np.ndarray], np.ndarray]:
        """N_i and D of H_i1 = N_i/D from :func:`chain_polynomials`, descending, D monic."""
        nums, den = chain_polynomials(self.masses, self.dampers, self.springs)
        lead = den[-1]
        return ([np.array(num[::-1]) / lead for num in nums], np.array(den[::-1]) / lead)

    def _numeric_closed_loop(self, gains, weights, j, feedback_damping, exact=False):
        """Eq. 2.42 multiplied through by s D(s) on :func:`chain_polynomials`' N_i and D
        (floats, or exact Fractions rounded once)."""
        convert = Fraction if exact else float
        m, c, k = ([convert(v) for v in values]
                   for values in (self.masses, self.dampers, self.springs))
        kp, ki, kd = (convert(g) for g in gains)
        nums, den = chain_polynomials(m, c, k)
        pid = [ki, kp, kd]
        sensed = [convert(0)]
        for w, num in zip(weights, nums, strict=True):
            sensed = _add(sensed, [convert(w) * v for v in num])
        cf = c[0] if feedback_damping else convert(0)
        closed_den = _add([convert(0)] + den, _mul(_mul([k[0], cf], pid), sensed))
        closed_num = _mul(_mul([k[0], c[0]], pid), nums[j - 1])
        if exact:
            return _normalise_exact(closed_num, closed_den)
        return _normalise(closed_num, closed_den)

    def _output(self, output: int | None) -> int:
        j = self.n if output is None else int(output)
        if not 1 <= j <= self.n:
            raise ResvibError(f"output = {output!r}: must be a mass index 1..{self.n}")
        return j


def _trim(num: list, den: list) -> tuple[list, list]:
    """Ascending lists without high-order zeros, and a common factor s^k cancelled."""
    num, den = list(num), list(den)
    while len(num) > 1 and num[-1] == 0:
        num.pop()
    while len(den) > 1 and den[-1] == 0:
        den.pop()
    # cancel an explicit common factor s^k (e.g. Ki = 0 in a loop multiplied through by s)
    while len(num) > 1 and len(den) > 1 and num[0] == 0 and den[0] == 0:
        num, den = num[1:], den[1:]
    return num, den


def _normalise(num: Sequence[float], den: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Ascending lists to descending arrays, trimmed, the denominator made monic."""
    num, den = _trim(num, den)
    lead = float(den[-1])
    with np.errstate(all="ignore"):
        out = (np.array([float(v) for v in num[::-1]]) / lead,
               np.array([float(v) for v in den[::-1]]) / lead)
    return _finite(out, len(den) - 1)


def _normalise_exact(num: list, den: list) -> tuple[np.ndarray, np.ndarray]:
    """As :func:`_normalise` for exact Fractions: divided exactly, rounded once."""
    num, den = _trim(num, den)
    lead = den[-1]
    try:
        return (np.array([float(v / lead) for v in num[::-1]]),
                np.array([float(v / lead) for v in den[::-1]]))
    except OverflowError:
        return _finite((np.array([np.inf]), np.ones(1)), len(den) - 1)


def _finite(polynomials: tuple[np.ndarray, np.ndarray], degree: int):
    if not all(np.all(np.isfinite(p)) for p in polynomials):
        raise ResvibError(f"masses: the chain's transfer function of degree {degree} has "
                          "coefficients beyond double range (1e308); use its frequency "
                          "responses (receptance_response, closed_loop_response)")
    return polynomials
