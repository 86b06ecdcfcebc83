"""Open- and closed-loop transfer functions of a base-excited chain (thesis 2.4).

The receptance column H_i1(s) = [(s^2 M + s C + K)^-1]_i1 is obtained by a
fraction-free elimination of the tridiagonal dynamic-stiffness matrix (the
Thomas algorithm without division, i.e. continuants): no symbolic inverse and no
``cancel``. With phi_{n+1} = 1, phi_n = A_nn and
phi_i = A_ii phi_{i+1} - A_{i,i+1} A_{i+1,i} phi_{i+2},

    det A = phi_1,     (A^-1)_{i1} = (-1)^{i+1} A_21 A_32 ... A_{i,i-1} phi_{i+1} / phi_1.

Closed loop (Figure 2.16, eq. 2.42): G1 = Kp + Ki/s + Kd s acts on
e = x_r - sum_i w_i x_i and its output is the base motion z, which enters the
chain through (c1 s + k1). Multiplying through by s D(s):

    X_j/X_r = (c1 s + k1) N_j (Kd s^2 + Kp s + Ki)
              / (s D + (cf s + k1)(Kd s^2 + Kp s + Ki) sum_i w_i N_i)

with cf = c1 for the physically consistent loop; cf is a separate symbol so that
the thesis variant (damper term in the numerator only, docs/design.md section 5) can
be evaluated with cf = 0 from the same generated code.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .chain import ChainEquations, DerivationError

__all__ = ["s", "ChainTransfer", "ClosedLoop", "open_loop", "closed_loop", "GAINS"]

s = sp.Symbol("s")
Kp, Ki, Kd = sp.symbols("Kp Ki Kd")
GAINS = (Kp, Ki, Kd)
cf = sp.Symbol("cf", nonnegative=True)


@dataclass(frozen=True)
class ChainTransfer:
    """Receptance column of a chain: H_i1 = numerators[i] / denominator, Poly in s."""

    equations: ChainEquations
    numerators: tuple[sp.Poly, ...]
    denominator: sp.Poly


@dataclass(frozen=True)
class ClosedLoop:
    """X_j/X_r for every coordinate j under a PID on a weighted feedback."""

    numerators: tuple[sp.Poly, ...]
    denominator: sp.Poly
    weights: tuple[sp.Symbol, ...]


def _generators(eq: ChainEquations) -> tuple[sp.Symbol, ...]:
    sym = eq.symbols
    return (s, *sym.m, *sym.c, *sym.k)


def open_loop(eq: ChainEquations) -> ChainTransfer:
    """Receptances H_i1(s), i = 1..n, as polynomials in s and the parameters."""
    n = eq.symbols.n
    dynamic = s**2 * eq.M + s * eq.C + eq.K
    for i in range(n):
        for j in range(n):
            if abs(i - j) > 1 and dynamic[i, j] != 0:
                raise DerivationError("the chain's dynamic stiffness is not tridiagonal")
    gens = _generators(eq)

    def poly(expr: sp.Expr) -> sp.Poly:
        return sp.Poly(expr, *gens)

    phi: list[sp.Poly] = [poly(0)] * (n + 2)
    phi[n] = poly(1)  # phi_{n+1} (0-based index n)
    phi[n - 1] = poly(dynamic[n - 1, n - 1])
    for i in range(n - 2, -1, -1):
        phi[i] = poly(dynamic[i, i]) * phi[i + 1] - poly(
            dynamic[i, i + 1] * dynamic[i + 1, i]
        ) * phi[i + 2]
    numerators = []
    lower = poly(1)
    for i in range(n):
        if i > 0:
            lower = lower * poly(-dynamic[i, i - 1])  # (-1)^(i) folded into the sign
        numerators.append(lower * phi[i + 1])
    return ChainTransfer(eq, tuple(numerators), phi[0])


def closed_loop(transfer: ChainTransfer) -> ClosedLoop:
    """Closed loop of eq. 2.42 with symbolic gains, feedback weights w_i and cf."""
    eq = transfer.equations
    sym = eq.symbols
    n = sym.n
    weights = sp.symbols(f"w1:{n + 1}")
    gens = _generators(eq) + (cf, *GAINS, *weights)

    def poly(expr) -> sp.Poly:
        return sp.Poly(expr.as_expr() if isinstance(expr, sp.Poly) else expr, *gens)

    if any(eq.B0[i] != 0 or eq.B1[i] != 0 for i in range(1, n)):
        raise DerivationError("the base input must act on the first mass only")
    drive = poly(eq.B1[0] * s + eq.B0[0])
    drive_feedback = poly(cf * s + eq.B0[0])
    controller = poly(Kd * s**2 + Kp * s + Ki)
    nums = [poly(num) for num in transfer.numerators]
    feedback = poly(0)
    for w, num in zip(weights, nums, strict=True):
        feedback = feedback + poly(w) * num
    denominator = poly(s) * poly(transfer.denominator) + drive_feedback * controller * feedback
    numerators = tuple(drive * controller * num for num in nums)
    return ClosedLoop(numerators, denominator, tuple(weights))
