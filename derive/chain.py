"""Equations of motion of an n-mass base-excited chain, by Newton and by Lagrange.

Mass i (1-based) is joined to mass i-1 by spring k_i and damper c_i; mass 0 is
the base, whose displacement z(t) is the input (thesis section 2.2, Figure 2.1).
Both derivations are carried out symbolically and compared term by term; the
mass, damping, stiffness and input matrices are then read off as Jacobians.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["ChainSymbols", "ChainEquations", "chain_symbols", "newton", "lagrange", "derive_chain"]

t = sp.Symbol("t", real=True)


class DerivationError(RuntimeError):
    """The two derivations disagree, or an equation is not of the expected form."""


@dataclass(frozen=True)
class ChainSymbols:
    """Symbols of an n-mass chain: parameters and coordinate functions of time."""

    n: int
    m: tuple[sp.Symbol, ...]
    c: tuple[sp.Symbol, ...]
    k: tuple[sp.Symbol, ...]
    x: tuple[sp.Function, ...]  # x_i(t)
    z: sp.Function  # base displacement z(t)


@dataclass(frozen=True)
class ChainEquations:
    """M q'' + C q' + K q = B0 z + B1 z' for an n-mass chain, with symbolic entries."""

    symbols: ChainSymbols
    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    B0: sp.Matrix  # input matrix of z  (n x 1)
    B1: sp.Matrix  # input matrix of z' (n x 1)


def chain_symbols(n: int) -> ChainSymbols:
    """Create the symbols m_i, c_i, k_i (positive) and x_i(t), z(t) for n masses."""
    if n < 1:
        raise ValueError(f"n = {n}: a chain needs at least one mass")
    m = sp.symbols(f"m1:{n + 1}", positive=True)
    c = sp.symbols(f"c1:{n + 1}", nonnegative=True)
    k = sp.symbols(f"k1:{n + 1}", nonnegative=True)
    x = tuple(sp.Function(f"x{i}", real=True)(t) for i in range(1, n + 1))
    z = sp.Function("z", real=True)(t)
    return ChainSymbols(n, tuple(m), tuple(c), tuple(k), x, z)


def _positions(sym: ChainSymbols) -> list[sp.Expr]:
    """x_0 = z (the base), x_1 ... x_n."""
    return [sym.z, *sym.x]


def newton(sym: ChainSymbols) -> list[sp.Expr]:
    """Residuals m_i x_i'' - (sum of spring and damper forces on mass i), eq. 2.2-2.5."""
    pos = _positions(sym)
    residuals = []
    for i in range(1, sym.n + 1):
        force = -sym.k[i - 1] * (pos[i] - pos[i - 1]) - sym.c[i - 1] * (
            pos[i].diff(t) - pos[i - 1].diff(t)
        )
        if i < sym.n:
            force += sym.k[i] * (pos[i + 1] - pos[i]) + sym.c[i] * (
                pos[i + 1].diff(t) - pos[i].diff(t)
            )
        residuals.append(sym.m[i - 1] * pos[i].diff(t, 2) - force)
    return residuals


def lagrange(sym: ChainSymbols) -> list[sp.Expr]:
    """Residuals d/dt(dL/dq'_j) - dL/dq_j - Q_j from T, V and virtual work, eq. 2.10-2.23."""
    pos = _positions(sym)
    kinetic = sum(sp.Rational(1, 2) * sym.m[i] * sym.x[i].diff(t) ** 2 for i in range(sym.n))
    potential = sum(
        sp.Rational(1, 2) * sym.k[i - 1] * (pos[i] - pos[i - 1]) ** 2 for i in range(1, sym.n + 1)
    )
    lagrangian = kinetic - potential
    # Virtual work of the dampers; the base is prescribed, so delta z = 0.
    delta = sp.symbols(f"delta1:{sym.n + 1}")
    dpos = [sp.Integer(0), *delta]
    virtual_work = sum(
        -sym.c[i - 1] * (pos[i].diff(t) - pos[i - 1].diff(t)) * (dpos[i] - dpos[i - 1])
        for i in range(1, sym.n + 1)
    )
    residuals = []
    for j in range(sym.n):
        q, qd = sym.x[j], sym.x[j].diff(t)
        generalized_force = sp.expand(virtual_work).coeff(delta[j])
        residuals.append(
            lagrangian.diff(qd).diff(t) - lagrangian.diff(q) - generalized_force
        )
    return residuals


def derive_chain(n: int) -> ChainEquations:
    """Derive the chain twice, prove Newton == Lagrange and extract M, C, K, B0, B1.

    Raises
    ------
    DerivationError
        If the two derivations differ or the equations are not linear in
        q, q', q'', z, z'.
    """
    sym = chain_symbols(n)
    by_newton = newton(sym)
    by_lagrange = lagrange(sym)
    for j, (a, b) in enumerate(zip(by_newton, by_lagrange, strict=True), start=1):
        difference = sp.expand(a - b)
        if difference != 0:
            raise DerivationError(
                f"chain n={n}: Newton and Lagrange differ in equation {j}: {difference}"
            )
    q = sp.symbols(f"q1:{n + 1}")
    qd = sp.symbols(f"qd1:{n + 1}")
    qdd = sp.symbols(f"qdd1:{n + 1}")
    zs, zd = sp.symbols("z zd")
    plain = {}
    for i in range(n):
        plain[sym.x[i].diff(t, 2)] = qdd[i]
        plain[sym.x[i].diff(t)] = qd[i]
    plain[sym.z.diff(t)] = zd
    # Replace highest derivatives first, then the functions themselves.
    eqs = [sp.expand(e.subs(plain).subs({**{sym.x[i]: q[i] for i in range(n)}, sym.z: zs}))
           for e in by_newton]
    eq = sp.Matrix(eqs)
    M = eq.jacobian(qdd)
    C = eq.jacobian(qd)
    K = eq.jacobian(q)
    B0 = -eq.jacobian([zs])
    B1 = -eq.jacobian([zd])
    rest = eq - (M * sp.Matrix(qdd) + C * sp.Matrix(qd) + K * sp.Matrix(q) - B0 * zs - B1 * zd)
    if any(sp.expand(r) != 0 for r in rest):
        raise DerivationError(f"chain n={n}: equations are not linear in q, q', q'', z, z'")
    return ChainEquations(sym, M, C, K, B0, B1)
