"""Emit generated/beam.py: frame-element matrices as plain arithmetic.

Every entry of the element matrices is a sum of monomials with (possibly negative)
integer powers, such as ``12*E*I/L**3``; it is printed term by term in a fixed order,
so a rerun is byte-identical.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import sympy as sp

from .beam import (
    FRAME3D_DOFS,
    PLANAR_DOFS,
    BeamDerivationError,
    derive_frame3d,
    derive_frame3d_motion,
    derive_planar,
    derive_planar_point_loads,
    derive_static_shapes,
    planar_symbols,
    textbook_frame3d,
    textbook_planar,
    verify,
    verify_frame3d_motion,
    verify_point_loads,
    verify_static_shapes,
)
from .emit import header

__all__ = ["module_source", "monomial_source", "expression_source"]

WIDTH = 96

SUMMARY = """Euler-Bernoulli frame elements (thesis eq. 2.47 / 2.50; Bathe 2014; Przemieniecki).

Stiffness and consistent mass matrices and the equivalent nodal loads of uniform
distributed loads, derived by derive/beam.py through symbolic integration of the
linear (axial, torsion) and Hermite cubic (bending) shape functions and proved equal to
the textbook closed forms before emission. Local DOFs:

    planar  (u1, v1, th1, u2, v2, th2)
    3-D     (u1, v1, w1, tx1, ty1, tz1, u2, v2, w2, tx2, ty2, tz2), tz = dv/dx, ty = -dw/dx

Arguments in SI units: E, G (Pa), A (m^2), I, Iy, Iz, J (m^4), rho (kg/m^3), Ip (polar
second moment of area for the torsional inertia rho*Ip, m^4), L (m), qx, qy, qz (N/m,
along the local axes), Px, Py (N, point forces at the local coordinate xi = x/L, the
work-equivalent loads of the same shape functions). Only arithmetic is used, so floats,
NumPy arrays or CasADi symbols are accepted. Results are nested lists.

For a frame element in a moving body frame: ``frame3d_product_ab`` = rho A L int n_a^T
n_b d(xi) (kg, kg m, kg m^2; a, b in x, y, z, the rows n_u, n_v, n_w of the centreline
displacement field), from which the gyroscopic matrix sum [w]_ab P_ab and the centrifugal
one sum ([w]^2)_ab P_ab of an angular velocity w follow; ``frame3d_linear_load`` (12 x 6,
kg, kg m) turns the accelerations (m/s^2, local axes) of the two ends of an affine
acceleration field into the consistent nodal loads; ``frame3d_geometric_stiffness`` is
the geometric stiffness per newton of axial force (1/m, 1, m).

``planar_static_shape`` and ``frame3d_static_shape`` (dimensionless and m, 1/m) give the
nodal values at x = xi L of the element's field for given end DOFs: the exact static
solution of a uniform member loaded at its ends (proved so before emission), with which
the interior nodes of a finely meshed member are written relative to its ends.
"""


def _coefficient_parts(value: sp.Rational) -> tuple[str, int, int]:
    frac = Fraction(int(value.p), int(value.q))
    sign = "-" if frac < 0 else ""
    return sign, abs(frac.numerator), frac.denominator


def monomial_source(term: sp.Expr, order: Sequence[sp.Symbol]) -> tuple[str, str]:
    """(sign, text) of one monomial c * prod(s**p), p integer, symbols in ``order``."""
    coeff, rest = term.as_coeff_Mul()
    powers = rest.as_powers_dict() if rest != 1 else {}
    for base, power in powers.items():
        if base not in order or not sp.Integer(power) == power:
            raise BeamDerivationError(f"term {term}: not a monomial in {list(order)}")
    sign, numerator, denominator = _coefficient_parts(sp.Rational(coeff))
    top, bottom = [], []
    if numerator != 1 or not any(powers.get(s, 0) > 0 for s in order):
        top.append(str(numerator))
    if denominator != 1:
        bottom.append(str(denominator))
    for symbol in order:
        power = int(powers.get(symbol, 0))
        if power == 0:
            continue
        text = str(symbol) if abs(power) == 1 else f"{symbol}**{abs(power)}"
        (top if power > 0 else bottom).append(text)
    out = "*".join(top)
    if bottom:
        out += "/" + ("/".join(bottom) if len(bottom) > 1 else bottom[0])
    return sign, out


def expression_source(expr: sp.Expr, order: Sequence[sp.Symbol]) -> str:
    """Source of a sum of monomials, terms sorted by their exponent vectors."""
    expr = sp.expand(expr)
    if expr == 0:
        return "0.0"
    terms = list(sp.Add.make_args(expr))

    def key(term):
        powers = term.as_coeff_Mul()[1].as_powers_dict()
        return tuple(-int(powers.get(s, 0)) for s in order)

    pieces = [monomial_source(t, order) for t in sorted(terms, key=key)]
    first_sign, first = pieces[0]
    out = first_sign + first
    for sign, text in pieces[1:]:
        out += f" {'-' if sign else '+'} {text}"
    return out


def _matrix_source(matrix: sp.Matrix, order: Sequence[sp.Symbol], indent: int) -> str:
    pad = " " * indent
    lines = ["["]
    for i in range(matrix.rows):
        entries = [expression_source(matrix[i, j], order) for j in range(matrix.cols)]
        single = f"{pad}    [{', '.join(entries)}],"
        if len(single) <= WIDTH:
            lines.append(single)
            continue
        lines.append(f"{pad}    [")
        current = ""
        for entry in entries:
            candidate = f"{current} {entry}," if current else f"{entry},"
            if current and len(pad) + 8 + len(candidate) > WIDTH:
                lines.append(f"{pad}        {current}")
                current = f"{entry},"
            else:
                current = candidate
        lines.append(f"{pad}        {current}")
        lines.append(f"{pad}    ],")
    lines.append(f"{pad}]")
    return "\n".join(lines)


def _column_source(column: sp.Matrix, order: Sequence[sp.Symbol], indent: int) -> str:
    pad = " " * indent
    entries = [f"{pad}    {expression_source(column[i], order)}," for i in range(column.rows)]
    return "[\n" + "\n".join(entries) + f"\n{pad}]"


def _function(name: str, params: Sequence[str], doc: str, body_name: str, source: str) -> str:
    return (
        f"def {name}({', '.join(params)}):\n"
        f'    """{doc}"""\n'
        f"    {body_name} = {source}\n"
        f"    return {body_name}\n"
    )


def _checked_symbols(matrix: sp.Matrix, params: Sequence[str]) -> list[sp.Symbol]:
    symbols = planar_symbols()
    order = [symbols[p] for p in params]
    extra = matrix.free_symbols - set(order)
    if extra:
        raise BeamDerivationError(
            f"entries use {sorted(map(str, extra))}, not parameters of ({', '.join(params)})"
        )
    return order


def module_source() -> str:
    """Derive, verify against the closed forms and return the text of generated/beam.py."""
    planar = derive_planar()
    verify(planar, textbook_planar(), "planar element", PLANAR_DOFS)
    space = derive_frame3d()
    verify(space, textbook_frame3d(), "3-D element", FRAME3D_DOFS)
    point = derive_planar_point_loads()
    verify_point_loads(point, planar.f)
    motion = derive_frame3d_motion()
    verify_frame3d_motion(motion, space)
    shapes = derive_static_shapes()
    verify_static_shapes(shapes, planar, space)

    specs = [
        ("planar_stiffness", ("E", "A", "I", "L"), planar.K, "K",
         "Planar element stiffness (6 x 6), N/m, N, N m (local DOFs PLANAR_DOFS)."),
        ("planar_mass", ("rho", "A", "L"), planar.M, "M",
         "Planar element consistent mass (6 x 6), kg, kg m, kg m^2 (eq. 2.47)."),
        ("planar_loads", ("qx", "qy", "L"), planar.f, "f",
         "Equivalent nodal loads (6) of uniform loads qx, qy (N/m, local axes), N, N m."),
        ("planar_point_loads", ("Px", "Py", "xi", "L"), point, "f",
         "Nodal loads (6) of point forces Px, Py (N, local axes) at x = xi L."),
        ("frame3d_stiffness", ("E", "G", "A", "Iy", "Iz", "J", "L"), space.K, "K",
         "3-D element stiffness (12 x 12), local DOFs FRAME3D_DOFS."),
        ("frame3d_mass", ("rho", "A", "Ip", "L"), space.M, "M",
         "3-D element consistent mass (12 x 12), torsional inertia rho*Ip*L."),
        ("frame3d_loads", ("qx", "qy", "qz", "L"), space.f, "f",
         "Equivalent nodal loads (12) of uniform loads qx, qy, qz (N/m, local axes)."),
        *[(f"frame3d_product_{a}{b}", ("rho", "A", "L"), matrix, "P",
           f"Shape product rho A L int n_{a}^T n_{b} d(xi) (12 x 12) of the 3-D element.")
          for (a, b), matrix in sorted(motion.products.items())],
        ("frame3d_linear_load", ("rho", "A", "L"), motion.linear_load, "F",
         "Consistent loads (12 x 6) of an acceleration varying linearly from end 1 to 2."),
        ("frame3d_geometric_stiffness", ("A", "Ip", "L"), motion.geometric, "K",
         "3-D element geometric stiffness (12 x 12) per unit axial force (tension > 0)."),
        ("planar_static_shape", ("xi", "L"), shapes.planar, "N",
         "(u, v, th) at x = xi L (3 x 6) of the static field of the planar end DOFs."),
        ("frame3d_static_shape", ("xi", "L"), shapes.frame3d, "N",
         "(u, v, w, tx, ty, tz) at x = xi L (6 x 12) of the static field of the end DOFs."),
    ]
    parts = [header("derive/beam.py", SUMMARY), "\n"]
    names = sorted([s[0] for s in specs] + ["planar_matrices", "frame3d_matrices"])
    parts.append(f"__all__ = {['PLANAR_DOFS', 'FRAME3D_DOFS', *names]!r}\n\n")
    parts.append(f"PLANAR_DOFS = {PLANAR_DOFS!r}\n")
    parts.append(f"FRAME3D_DOFS = {FRAME3D_DOFS!r}\n\n\n")
    for name, params, matrix, body, doc in specs:
        order = _checked_symbols(matrix, params)
        source = (_matrix_source(matrix, order, 4) if matrix.cols > 1
                  else _column_source(matrix, order, 4))
        parts.append(_function(name, params, doc, body, source) + "\n\n")
    parts.append(
        "def planar_matrices(E, A, I, rho, L):\n"
        '    """(K, M) of the planar element: planar_stiffness and planar_mass."""\n'
        "    return planar_stiffness(E, A, I, L), planar_mass(rho, A, L)\n\n\n"
        "def frame3d_matrices(E, G, A, Iy, Iz, J, rho, Ip, L):\n"
        '    """(K, M) of the 3-D element: frame3d_stiffness and frame3d_mass."""\n'
        "    return frame3d_stiffness(E, G, A, Iy, Iz, J, L), frame3d_mass(rho, A, Ip, L)\n"
    )
    return "".join(parts)
