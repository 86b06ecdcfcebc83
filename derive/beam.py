"""Euler-Bernoulli frame elements by symbolic integration of their shape functions.

Planar element (thesis eq. 2.47 / 2.50, Bathe 2014), local DOFs
``(u1, v1, th1, u2, v2, th2)``: axial displacement u with the linear shape functions
N1 = 1 - xi, N2 = xi; transverse displacement v with the Hermite cubics
H1 = 1 - 3 xi^2 + 2 xi^3, H2 = L (xi - 2 xi^2 + xi^3), H3 = 3 xi^2 - 2 xi^3,
H4 = L (xi^3 - xi^2); th = dv/dx; xi = x/L. Then

    K = int_0^L (EA N_u'^T N_u' + EI N_v''^T N_v'') dx,
    M = int_0^L rho A (N_u^T N_u + N_v^T N_v) dx,
    f = int_0^L (q_x N_u^T + q_y N_v^T) dx

(consistent mass, no rotary inertia of the section; uniform distributed loads q_x,
q_y in N/m along the local axes).

3-D element, local DOFs ``(u1, v1, w1, tx1, ty1, tz1, u2, ...)``: axial u (EA), bending
in the x-y plane (v, tz = dv/dx; E Iz), bending in the x-z plane (w, ty = -dw/dx;
E Iy), torsion tx with linear shape functions (G J stiffness, rho Ip polar mass).

Each result is compared with the textbook closed form written out below (Przemieniecki
1968; Logan, *A First Course in the Finite Element Method*; Bathe 2014). The thesis'
eq. 2.47 prints the mass matrix correctly but garbles the last two stiffness rows
(docs/design.md section 5); the textbook stiffness is used. The thesis' eq. 2.50 load
vector prints +q L^2/12 at the far node: the integral gives -q L^2/12.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = [
    "BeamDerivationError",
    "ElementMatrices",
    "PLANAR_DOFS",
    "FRAME3D_DOFS",
    "planar_symbols",
    "derive_planar",
    "derive_frame3d",
    "derive_frame3d_motion",
    "derive_static_shapes",
    "verify_static_shapes",
    "StaticShapes",
    "textbook_geometric_stiffness",
    "verify_frame3d_motion",
    "FrameMotionIntegrals",
    "textbook_planar",
    "textbook_frame3d",
    "verify",
]

xi = sp.Symbol("xi", real=True)

#: Local DOF names of the planar element.
PLANAR_DOFS = ("u1", "v1", "th1", "u2", "v2", "th2")
#: Local DOF names of the 3-D element.
FRAME3D_DOFS = ("u1", "v1", "w1", "tx1", "ty1", "tz1", "u2", "v2", "w2", "tx2", "ty2", "tz2")


class BeamDerivationError(RuntimeError):
    """A derived element matrix differs from its textbook closed form."""


@dataclass(frozen=True)
class ElementMatrices:
    """Stiffness K, consistent mass M and distributed-load vector f of one element."""

    K: sp.Matrix
    M: sp.Matrix
    f: sp.Matrix


def planar_symbols() -> dict[str, sp.Symbol]:
    """The positive symbols E, G, A, I, Iy, Iz, J, Ip, rho, L, the loads qx, qy, qz, the
    point forces Px, Py and the local coordinate xi = x/L."""
    names = ("E", "G", "A", "I", "Iy", "Iz", "J", "Ip", "rho", "L")
    out = {name: sp.Symbol(name, positive=True) for name in names}
    out.update({name: sp.Symbol(name, real=True) for name in ("qx", "qy", "qz", "Px", "Py")})
    out["xi"] = xi
    return out


def _integrate01(expr: sp.Expr) -> sp.Expr:
    """int_0^1 expr d(xi) for an expression polynomial in xi (exact, term by term)."""
    poly = sp.Poly(sp.expand(expr), xi)
    total = sp.Integer(0)
    for (power,), coeff in poly.terms():
        total += coeff / (power + 1)
    return sp.expand(total)


def _outer_integral(row_a: sp.Matrix, row_b: sp.Matrix, factor: sp.Expr) -> sp.Matrix:
    """factor * int_0^1 row_a^T row_b d(xi), symmetric when row_a == row_b."""
    n = row_a.cols
    out = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            if row_a[i] == 0 or row_b[j] == 0:
                continue
            out[i, j] = sp.expand(factor * _integrate01(row_a[i] * row_b[j]))
    return out


def _load_integral(row: sp.Matrix, factor: sp.Expr) -> sp.Matrix:
    """factor * int_0^1 row^T d(xi) as a column."""
    return sp.Matrix([sp.expand(factor * _integrate01(entry)) for entry in row])


def _hermite(length: sp.Symbol) -> list[sp.Expr]:
    return [
        1 - 3 * xi**2 + 2 * xi**3,
        length * (xi - 2 * xi**2 + xi**3),
        3 * xi**2 - 2 * xi**3,
        length * (xi**3 - xi**2),
    ]


def _linear() -> list[sp.Expr]:
    return [1 - xi, xi]


def _row(size: int, entries: dict[int, sp.Expr]) -> sp.Matrix:
    row = sp.zeros(1, size)
    for index, value in entries.items():
        row[index] = value
    return row


def derive_planar() -> ElementMatrices:
    """K, M, f of the planar frame element (6 DOF) from its shape functions."""
    s = planar_symbols()
    E, A, I, rho, L, qx, qy = (s[k] for k in ("E", "A", "I", "rho", "L", "qx", "qy"))
    n1, n2 = _linear()
    h1, h2, h3, h4 = _hermite(L)
    n_u = _row(6, {0: n1, 3: n2})
    n_v = _row(6, {1: h1, 2: h2, 4: h3, 5: h4})
    d_u = n_u.diff(xi) / L  # d/dx = (1/L) d/dxi
    dd_v = n_v.diff(xi, 2) / L**2
    # dx = L dxi
    K = _outer_integral(d_u, d_u, E * A * L) + _outer_integral(dd_v, dd_v, E * I * L)
    M = _outer_integral(n_u, n_u, rho * A * L) + _outer_integral(n_v, n_v, rho * A * L)
    f = _load_integral(qx * n_u, L) + _load_integral(qy * n_v, L)
    return ElementMatrices(K, M, f)


def derive_frame3d() -> ElementMatrices:
    """K, M, f of the 3-D frame element (12 DOF) from its shape functions."""
    s = planar_symbols()
    E, G, A, Iy, Iz, J, Ip, rho, L = (
        s[k] for k in ("E", "G", "A", "Iy", "Iz", "J", "Ip", "rho", "L")
    )
    qx, qy, qz = s["qx"], s["qy"], s["qz"]
    n1, n2 = _linear()
    h1, h2, h3, h4 = _hermite(L)
    # DOF order: u1 v1 w1 tx1 ty1 tz1 | u2 v2 w2 tx2 ty2 tz2
    n_u = _row(12, {0: n1, 6: n2})
    n_v = _row(12, {1: h1, 5: h2, 7: h3, 11: h4})  # tz = +dv/dx
    n_w = _row(12, {2: h1, 4: -h2, 8: h3, 10: -h4})  # ty = -dw/dx
    n_t = _row(12, {3: n1, 9: n2})
    d_u = n_u.diff(xi) / L
    dd_v = n_v.diff(xi, 2) / L**2
    dd_w = n_w.diff(xi, 2) / L**2
    d_t = n_t.diff(xi) / L
    K = (
        _outer_integral(d_u, d_u, E * A * L)
        + _outer_integral(dd_v, dd_v, E * Iz * L)
        + _outer_integral(dd_w, dd_w, E * Iy * L)
        + _outer_integral(d_t, d_t, G * J * L)
    )
    M = (
        _outer_integral(n_u, n_u, rho * A * L)
        + _outer_integral(n_v, n_v, rho * A * L)
        + _outer_integral(n_w, n_w, rho * A * L)
        + _outer_integral(n_t, n_t, rho * Ip * L)
    )
    f = _load_integral(qx * n_u, L) + _load_integral(qy * n_v, L) + _load_integral(qz * n_w, L)
    return ElementMatrices(K, M, f)


@dataclass(frozen=True)
class FrameMotionIntegrals:
    """Shape integrals of the 3-D element for a moving reference frame (local axes).

    ``products[(a, b)] = rho A L int_0^1 n_a^T n_b d(xi)`` for a, b in "xyz" (a <= b),
    with n_x = n_u, n_y = n_v, n_z = n_w the rows of the centreline displacement field;
    ``linear_load`` (12 x 6) is ``rho A L int_0^1 [n_u; n_v; n_w]^T [N1 I, N2 I] d(xi)``,
    the consistent load of an acceleration field that varies linearly from end 1 to
    end 2; ``geometric`` is the geometric stiffness per unit axial force N (tension
    positive), ``(1/L) int (n_v,xi^T n_v,xi + n_w,xi^T n_w,xi) d(xi) + (Ip/A)(1/L) int
    n_t,xi^T n_t,xi d(xi)`` (the axial u'^2 term is left out, as in Przemieniecki).
    """

    products: dict
    linear_load: sp.Matrix
    geometric: sp.Matrix


def _frame3d_rows(length: sp.Symbol) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """Rows n_u, n_v, n_w, n_t of the 3-D element's shape functions (FRAME3D_DOFS)."""
    n1, n2 = _linear()
    h1, h2, h3, h4 = _hermite(length)
    return (_row(12, {0: n1, 6: n2}), _row(12, {1: h1, 5: h2, 7: h3, 11: h4}),
            _row(12, {2: h1, 4: -h2, 8: h3, 10: -h4}), _row(12, {3: n1, 9: n2}))


def derive_frame3d_motion() -> FrameMotionIntegrals:
    """The shape integrals of a frame element in a rotating body frame.

    A body turning with angular velocity w (local components) adds to the element's
    equations ``2 G(w) u' + (G(w') + S(w)) u`` with ``G(w) = sum_ab [w]_ab P_ab`` and
    ``S(w) = sum_ab ([w]^2)_ab P_ab``, P_ab the ``products``, and the rigid-body
    acceleration field, affine along the element, loads it through ``linear_load``.
    """
    s = planar_symbols()
    A, Ip, rho, L = s["A"], s["Ip"], s["rho"], s["L"]
    n1, n2 = _linear()
    n_u, n_v, n_w, n_t = _frame3d_rows(L)
    rows = {"x": n_u, "y": n_v, "z": n_w}
    products = {(a, b): _outer_integral(rows[a], rows[b], rho * A * L)
                for a in "xyz" for b in "xyz" if a <= b}
    field = sp.Matrix.vstack(n_u, n_v, n_w)  # 3 x 12
    ends = sp.Matrix.hstack(n1 * sp.eye(3), n2 * sp.eye(3))  # 3 x 6
    integrand = field.T * ends
    linear_load = integrand.applyfunc(lambda e: sp.expand(rho * A * L * _integrate01(e)))
    d_v, d_w, d_t = (r.diff(xi) for r in (n_v, n_w, n_t))
    geometric = (_outer_integral(d_v, d_v, 1 / L) + _outer_integral(d_w, d_w, 1 / L)
                 + _outer_integral(d_t, d_t, Ip / (A * L)))
    return FrameMotionIntegrals(products, linear_load, geometric)


@dataclass(frozen=True)
class StaticShapes:
    """Nodal values at x = xi L of an element's field in terms of its end DOFs.

    ``planar`` (3 x 6): (u, v, th) at xi; ``frame3d`` (6 x 12): (u, v, w, tx, ty, tz) at
    xi, th = tz = dv/dx and ty = -dw/dx, in the local DOF order of each element. Linear
    (axial, twist) and Hermite cubic (bending) fields are the exact static solutions of a
    uniform Euler-Bernoulli member loaded at its ends only, so a node placed there with
    these values carries no interior force, whatever the mesh (:func:`verify_static_shapes`).
    """

    planar: sp.Matrix
    frame3d: sp.Matrix


def derive_static_shapes() -> StaticShapes:
    """The static (Guyan) shapes of the planar and 3-D elements from their own rows."""
    L = planar_symbols()["L"]
    n1, n2 = _linear()
    h1, h2, h3, h4 = _hermite(L)
    n_u = _row(6, {0: n1, 3: n2})
    n_v = _row(6, {1: h1, 2: h2, 4: h3, 5: h4})
    planar = sp.Matrix.vstack(n_u, n_v, n_v.diff(xi) / L).applyfunc(sp.expand)
    u, v, w, t = _frame3d_rows(L)
    frame3d = sp.Matrix.vstack(u, v, w, t, -w.diff(xi) / L, v.diff(xi) / L).applyfunc(sp.expand)
    return StaticShapes(planar, frame3d)


def _scaled(element: sp.Matrix, length: sp.Expr) -> sp.Matrix:
    return element.subs(planar_symbols()["L"], length)


def _vanishes(matrix: sp.Matrix) -> bool:
    """Every entry, a rational function of xi and the element's symbols, is zero."""
    return all(sp.expand(sp.fraction(sp.together(entry))[0]) == 0 for entry in matrix)


def verify_static_shapes(shapes: StaticShapes, planar: ElementMatrices,
                         space: ElementMatrices) -> None:
    """Stop unless the shapes interpolate the ends and are exact for statics.

    For a node at xi splitting the element into two (lengths xi L and (1 - xi) L), the
    node's rows of the two elements' stiffness applied to [u_a, N(xi) [u_a; u_b], u_b]
    vanish identically (no interior force), and N-stacked, the two elements' stiffness is
    the one element's of length L: the change of coordinates u_k = N(xi) [u_a; u_b] + w_k
    makes the stiffness block-diagonal, ends (one element of length L) and interior.
    """
    L = planar_symbols()["L"]
    for label, shape, element in (("planar", shapes.planar, planar.K),
                                  ("3-D", shapes.frame3d, space.K)):
        d = shape.rows
        eye = sp.eye(2 * d)
        for value, block in ((0, eye[:d, :]), (1, eye[d:, :])):
            if (shape.subs(xi, value) - block).applyfunc(sp.expand) != sp.zeros(d, 2 * d):
                raise BeamDerivationError(f"{label} static shape: not the end values at "
                                          f"xi = {value}")
        left, right = _scaled(element, xi * L), _scaled(element, (1 - xi) * L)
        two = sp.zeros(3 * d, 3 * d)
        two[:2 * d, :2 * d] += left
        two[d:, d:] += right
        expand = sp.Matrix.vstack(eye[:d, :], shape, eye[d:, :])  # (3d x 2d)
        interior = (two * expand)[d:2 * d, :]
        if not _vanishes(interior):
            raise BeamDerivationError(f"{label} static shape: carries an interior force")
        ends = expand.T * two * expand - element
        if not _vanishes(ends):
            raise BeamDerivationError(f"{label} static shape: the two elements' end stiffness "
                                      "is not the one element's")


def textbook_geometric_stiffness() -> sp.Matrix:
    """Przemieniecki's geometric stiffness of the space frame for N = 1 (no axial term)."""
    s = planar_symbols()
    A, Ip, L = s["A"], s["Ip"], s["L"]
    K = sp.zeros(12, 12)

    def put(i, j, value):
        K[i, j] = value
        K[j, i] = value

    g = 1 / (30 * L)
    for (i, j), value in {  # x-y plane: v1, tz1, v2, tz2
        (1, 1): 36, (1, 5): 3 * L, (1, 7): -36, (1, 11): 3 * L,
        (5, 5): 4 * L**2, (5, 7): -3 * L, (5, 11): -L**2,
        (7, 7): 36, (7, 11): -3 * L, (11, 11): 4 * L**2,
    }.items():
        put(i, j, g * value)
    for (i, j), value in {  # x-z plane: w1, ty1, w2, ty2 (ty = -dw/dx)
        (2, 2): 36, (2, 4): -3 * L, (2, 8): -36, (2, 10): -3 * L,
        (4, 4): 4 * L**2, (4, 8): 3 * L, (4, 10): -L**2,
        (8, 8): 36, (8, 10): 3 * L, (10, 10): 4 * L**2,
    }.items():
        put(i, j, g * value)
    put(3, 3, Ip / (A * L)), put(9, 9, Ip / (A * L)), put(3, 9, -Ip / (A * L))
    return K


def verify_frame3d_motion(integrals: FrameMotionIntegrals, element: ElementMatrices) -> None:
    """Stop unless the motion integrals agree with the element they belong to.

    sum_a P_aa plus the torsional inertia is the consistent mass; a uniform acceleration
    field loads like the uniform distributed load rho A a; the geometric stiffness is
    Przemieniecki's, annihilates rigid translations and is symmetric; P_ba = P_ab^T.
    """
    s = planar_symbols()
    rho, A, Ip, L = s["rho"], s["A"], s["Ip"], s["L"]
    p = integrals.products
    n_t = _frame3d_rows(L)[3]
    mass = p[("x", "x")] + p[("y", "y")] + p[("z", "z")] + _outer_integral(n_t, n_t, rho * Ip * L)
    _check_equal("motion integrals: sum of P_aa + torsion", mass, element.M, FRAME3D_DOFS)
    for axis, q in zip("xyz", (s["qx"], s["qy"], s["qz"]), strict=True):
        column = integrals.linear_load[:, "xyz".index(axis)] \
            + integrals.linear_load[:, 3 + "xyz".index(axis)]
        expected = element.f.subs({s["qx"]: 0, s["qy"]: 0, s["qz"]: 0, q: rho * A})
        _check_equal(f"uniform acceleration along local {axis}", column,
                     expected.applyfunc(sp.expand), FRAME3D_DOFS)
    _check_equal("geometric stiffness", integrals.geometric, textbook_geometric_stiffness(),
                 FRAME3D_DOFS)
    modes = []
    for d in ("u", "v", "w"):
        mode = [sp.Integer(0)] * 12
        mode[FRAME3D_DOFS.index(f"{d}1")] = mode[FRAME3D_DOFS.index(f"{d}2")] = 1
        modes.append(mode)
    _check_rigid_body("geometric stiffness", integrals.geometric, modes, FRAME3D_DOFS)


def derive_planar_point_loads() -> sp.Matrix:
    """Work-equivalent nodal loads (6) of point forces Px (axial), Py (transverse) at xi.

    f = Px N_u(xi)^T + Py N_v(xi)^T with the element's own shape functions: the linear
    axial ones and the Hermite cubics, so a static point load gives the exact nodal
    displacements.
    """
    s = planar_symbols()
    L, px, py = s["L"], s["Px"], s["Py"]
    n1, n2 = _linear()
    h1, h2, h3, h4 = _hermite(L)
    column = px * _row(6, {0: n1, 3: n2}) + py * _row(6, {1: h1, 2: h2, 4: h3, 5: h4})
    return sp.Matrix([sp.expand(entry) for entry in column])


def verify_point_loads(point: sp.Matrix, distributed: sp.Matrix) -> None:
    """Stop unless the point loads integrate to the uniform-load vector and sit on the nodes
    at xi = 0 and xi = 1."""
    s = planar_symbols()
    smeared = sp.Matrix([_integrate01(entry.subs({s["Px"]: s["qx"] * s["L"],
                                                   s["Py"]: s["qy"] * s["L"]}))
                         for entry in point])
    if (smeared - distributed).applyfunc(sp.expand) != sp.zeros(6, 1):
        raise BeamDerivationError("point loads do not integrate to the uniform-load vector")
    for value, node in ((0, 0), (1, 3)):
        at = point.subs(xi, value)
        expected = sp.zeros(6, 1)
        expected[node], expected[node + 1] = s["Px"], s["Py"]
        if (at - expected).applyfunc(sp.expand) != sp.zeros(6, 1):
            raise BeamDerivationError(f"a point load at xi = {value} is not a nodal load")


# ------------------------------------------------------------- textbook closed forms
def textbook_planar() -> ElementMatrices:
    """The closed forms: eq. 2.47's mass matrix and the textbook stiffness and loads."""
    s = planar_symbols()
    E, A, I, rho, L, qx, qy = (s[k] for k in ("E", "A", "I", "rho", "L", "qx", "qy"))
    a = E * A / L
    b = E * I / L**3
    K = sp.Matrix([
        [a, 0, 0, -a, 0, 0],
        [0, 12 * b, 6 * b * L, 0, -12 * b, 6 * b * L],
        [0, 6 * b * L, 4 * b * L**2, 0, -6 * b * L, 2 * b * L**2],
        [-a, 0, 0, a, 0, 0],
        [0, -12 * b, -6 * b * L, 0, 12 * b, -6 * b * L],
        [0, 6 * b * L, 2 * b * L**2, 0, -6 * b * L, 4 * b * L**2],
    ])
    M = rho * A * L / 420 * sp.Matrix([  # eq. 2.47 as printed
        [140, 0, 0, 70, 0, 0],
        [0, 156, 22 * L, 0, 54, -13 * L],
        [0, 22 * L, 4 * L**2, 0, 13 * L, -3 * L**2],
        [70, 0, 0, 140, 0, 0],
        [0, 54, 13 * L, 0, 156, -22 * L],
        [0, -13 * L, -3 * L**2, 0, -22 * L, 4 * L**2],
    ])
    f = sp.Matrix([qx * L / 2, qy * L / 2, qy * L**2 / 12,
                   qx * L / 2, qy * L / 2, -qy * L**2 / 12])
    return ElementMatrices(K, M, f)


def textbook_frame3d() -> ElementMatrices:
    """Przemieniecki's 12 x 12 space-frame stiffness and consistent mass (no shear)."""
    s = planar_symbols()
    E, G, A, Iy, Iz, J, Ip, rho, L = (
        s[k] for k in ("E", "G", "A", "Iy", "Iz", "J", "Ip", "rho", "L")
    )
    qx, qy, qz = s["qx"], s["qy"], s["qz"]
    K = sp.zeros(12, 12)
    M = sp.zeros(12, 12)

    def put(matrix, i, j, value):
        matrix[i, j] = value
        matrix[j, i] = value

    a, t = E * A / L, G * J / L
    bz, by = E * Iz / L**3, E * Iy / L**3
    put(K, 0, 0, a), put(K, 6, 6, a), put(K, 0, 6, -a)
    put(K, 3, 3, t), put(K, 9, 9, t), put(K, 3, 9, -t)
    # x-y plane: v1 = 1, tz1 = 5, v2 = 7, tz2 = 11
    for (i, j), value in {
        (1, 1): 12, (1, 5): 6 * L, (1, 7): -12, (1, 11): 6 * L,
        (5, 5): 4 * L**2, (5, 7): -6 * L, (5, 11): 2 * L**2,
        (7, 7): 12, (7, 11): -6 * L, (11, 11): 4 * L**2,
    }.items():
        put(K, i, j, bz * value)
    # x-z plane: w1 = 2, ty1 = 4, w2 = 8, ty2 = 10 (ty = -dw/dx flips the coupling signs)
    for (i, j), value in {
        (2, 2): 12, (2, 4): -6 * L, (2, 8): -12, (2, 10): -6 * L,
        (4, 4): 4 * L**2, (4, 8): 6 * L, (4, 10): 2 * L**2,
        (8, 8): 12, (8, 10): 6 * L, (10, 10): 4 * L**2,
    }.items():
        put(K, i, j, by * value)
    m = rho * A * L / 420
    put(M, 0, 0, 140 * m), put(M, 6, 6, 140 * m), put(M, 0, 6, 70 * m)
    mt = rho * Ip * L / 6
    put(M, 3, 3, 2 * mt), put(M, 9, 9, 2 * mt), put(M, 3, 9, mt)
    for (i, j), value in {
        (1, 1): 156, (1, 5): 22 * L, (1, 7): 54, (1, 11): -13 * L,
        (5, 5): 4 * L**2, (5, 7): 13 * L, (5, 11): -3 * L**2,
        (7, 7): 156, (7, 11): -22 * L, (11, 11): 4 * L**2,
    }.items():
        put(M, i, j, m * value)
    for (i, j), value in {
        (2, 2): 156, (2, 4): -22 * L, (2, 8): 54, (2, 10): 13 * L,
        (4, 4): 4 * L**2, (4, 8): -13 * L, (4, 10): -3 * L**2,
        (8, 8): 156, (8, 10): 22 * L, (10, 10): 4 * L**2,
    }.items():
        put(M, i, j, m * value)
    f = sp.Matrix([
        qx * L / 2, qy * L / 2, qz * L / 2, 0, -qz * L**2 / 12, qy * L**2 / 12,
        qx * L / 2, qy * L / 2, qz * L / 2, 0, qz * L**2 / 12, -qy * L**2 / 12,
    ])
    return ElementMatrices(K, M, f)


def _check_equal(label: str, derived: sp.Matrix, reference: sp.Matrix, dofs) -> None:
    if derived.shape != reference.shape:
        raise BeamDerivationError(
            f"{label}: derived shape {derived.shape} != textbook shape {reference.shape}"
        )
    for i in range(derived.rows):
        for j in range(derived.cols):
            difference = sp.expand(derived[i, j] - reference[i, j])
            if difference != 0:
                where = f"[{dofs[i]}, {dofs[j]}]" if derived.cols > 1 else f"[{dofs[i]}]"
                raise BeamDerivationError(
                    f"{label}{where}: derived {derived[i, j]} differs from the textbook "
                    f"closed form {reference[i, j]} by {difference}"
                )


def _check_rigid_body(label: str, K: sp.Matrix, modes: list[list[sp.Expr]], dofs) -> None:
    """K annihilates every rigid-body motion (strain-free element)."""
    for mode in modes:
        residual = (K * sp.Matrix(mode)).applyfunc(sp.expand)
        if any(r != 0 for r in residual):
            raise BeamDerivationError(
                f"{label}: K does not annihilate the rigid-body motion "
                f"{dict(zip(dofs, mode, strict=True))}"
            )


def verify(derived: ElementMatrices, reference: ElementMatrices, name: str, dofs) -> None:
    """Stop with :class:`BeamDerivationError` unless derived == textbook, entry by entry.

    Also checks symmetry of K and M, that K annihilates the rigid-body motions and
    that M carries the element mass rho A L in every translation.
    """
    _check_equal(f"{name} stiffness K", derived.K, reference.K, dofs)
    _check_equal(f"{name} mass M", derived.M, reference.M, dofs)
    _check_equal(f"{name} load vector f", derived.f, reference.f, dofs)
    for label, matrix in (("K", derived.K), ("M", derived.M)):
        if (matrix - matrix.T).applyfunc(sp.expand) != sp.zeros(*matrix.shape):
            raise BeamDerivationError(f"{name} {label} is not symmetric")
    s = planar_symbols()
    L = s["L"]
    n = len(dofs)
    half = n // 2
    translations = [d for d in ("u", "v", "w") if f"{d}1" in dofs]
    modes = []
    for d in translations:  # a rigid translation moves both nodes alike
        mode = [sp.Integer(0)] * n
        mode[dofs.index(f"{d}1")] = 1
        mode[dofs.index(f"{d}2")] = 1
        modes.append(mode)
        mass = sp.expand((sp.Matrix(mode).T * derived.M * sp.Matrix(mode))[0])
        if sp.expand(mass - s["rho"] * s["A"] * L) != 0:
            raise BeamDerivationError(
                f"{name} M: a rigid translation in {d} carries {mass}, not rho*A*L"
            )
    # rigid rotation about z: v = x, tz (or th) = 1 at both nodes
    rot = "th" if "th1" in dofs else "tz"
    mode = [sp.Integer(0)] * n
    mode[dofs.index("v2")] = L
    mode[dofs.index(f"{rot}1")] = 1
    mode[dofs.index(f"{rot}2")] = 1
    modes.append(mode)
    if "w1" in dofs:  # rotation about y: w = -x, ty = 1
        mode = [sp.Integer(0)] * n
        mode[dofs.index("w2")] = -L
        mode[dofs.index("ty1")] = 1
        mode[dofs.index("ty2")] = 1
        modes.append(mode)
        mode = [sp.Integer(0)] * n  # rigid twist
        mode[dofs.index("tx1")] = 1
        mode[dofs.index("tx2")] = 1
        modes.append(mode)
    assert half * 2 == n
    _check_rigid_body(f"{name} stiffness K", derived.K, modes, dofs)
