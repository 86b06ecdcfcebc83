"""Emit generated/chain.py: chain matrices and transfer-function coefficients."""

from __future__ import annotations

from .chain import derive_chain
from .emit import coefficient_lists, header, matrix_source, unpack, wrap
from .transfer import closed_loop, open_loop, s

__all__ = ["MATRIX_SIZES", "TRANSFER_SIZES", "module_source"]

#: chain sizes whose matrices are generated (Newton == Lagrange is proved for each)
MATRIX_SIZES = tuple(range(1, 9))
#: chain sizes whose transfer functions are generated (the expanded determinant
#: has about 2/3 4^n terms, so larger chains use the numeric path)
TRANSFER_SIZES = tuple(range(1, 6))

SUMMARY = """Base-excited n-mass chain: M q'' + C q' + K q = B0 z + B1 z' (thesis 2.2-2.4).

Derived twice (Newton's second law and Lagrange's equation) by derive/chain.py and
proved identical before emission. Every function takes sequences m, c, k (kg, N s/m,
N/m; element i joins mass i-1, the base for i = 1, to mass i) and uses only
arithmetic, so it accepts floats, NumPy arrays or CasADi symbols alike.

Polynomials are coefficient lists in descending powers of s.
"""


def _unpack_parameters(n: int) -> str:
    return (
        unpack([f"m{i}" for i in range(1, n + 1)], "m", 4)
        + unpack([f"c{i}" for i in range(1, n + 1)], "c", 4)
        + unpack([f"k{i}" for i in range(1, n + 1)], "k", 4)
    )


def _polylist(name: str, coefficients: list[str], indent: int) -> str:
    pad = " " * indent
    body = "".join(f"{pad}    {wrap(c, indent + 4)},\n" for c in coefficients)
    return f"{pad}{name} = [\n{body}{pad}]\n"


def _matrices_function(n: int) -> str:
    eq = derive_chain(n)
    out = [
        f"def matrices_{n}(m, c, k):\n",
        f'    """M, C, K, B0, B1 of the {n}-mass chain as nested lists."""\n',
        _unpack_parameters(n),
    ]
    for name in ("M", "C", "K", "B0", "B1"):
        out.append(f"    {name} = {matrix_source(getattr(eq, name), 4)}\n")
    out.append("    return M, C, K, B0, B1\n")
    return "".join(out)


def _transfer_functions(n: int) -> str:
    eq = derive_chain(n)
    transfer = open_loop(eq)
    loop = closed_loop(transfer)
    out = [
        f"def open_loop_{n}(m, c, k):\n",
        f'    """Receptances H_i1 = N_i / D, i = 1..{n}: returns (N_1..N_n, D)."""\n',
        _unpack_parameters(n),
        "    numerators = []\n",
    ]
    for num in transfer.numerators:
        out.append(_polylist("N", coefficient_lists(num, s), 4))
        out.append("    numerators.append(N)\n")
    out.append(_polylist("D", coefficient_lists(transfer.denominator, s), 4))
    out.append("    return numerators, D\n\n\n")
    weights = ", ".join(f"w{i}" for i in range(1, n + 1))
    out += [
        f"def closed_loop_{n}(m, c, k, gains, weights, cf=None):\n",
        '    """X_j/X_r for j = 1..n under z = (Kp + Ki/s + Kd s)(x_r - sum w_i x_i).\n\n',
        "    gains = (Kp, Ki, Kd); weights = (w_1..w_n); cf is the damper coefficient in the\n",
        "    feedback path (default c1, the physical loop; 0 gives the thesis variant).\n",
        '    Returns (numerators, denominator) with one numerator per coordinate."""\n',
        _unpack_parameters(n),
        "    Kp, Ki, Kd = gains\n",
        f"    {weights}{',' if n == 1 else ''} = weights\n",
        "    if cf is None:\n",
        "        cf = c1\n",
        "    numerators = []\n",
    ]
    for num in loop.numerators:
        out.append(_polylist("N", coefficient_lists(num, s), 4))
        out.append("    numerators.append(N)\n")
    out.append(_polylist("D", coefficient_lists(loop.denominator, s), 4))
    out.append("    return numerators, D\n")
    return "".join(out)


def module_source() -> str:
    """The whole text of generated/chain.py."""
    parts = [header("derive/chain.py, derive/transfer.py", SUMMARY), "\n"]
    parts.append(f"MATRIX_SIZES = {MATRIX_SIZES!r}\n")
    parts.append(f"TRANSFER_SIZES = {TRANSFER_SIZES!r}\n\n\n")
    for n in MATRIX_SIZES:
        parts.append(_matrices_function(n) + "\n\n")
    for n in TRANSFER_SIZES:
        parts.append(_transfer_functions(n) + "\n\n")
    parts.append("MATRICES = {" + ", ".join(f"{n}: matrices_{n}" for n in MATRIX_SIZES) + "}\n")
    parts.append(
        "OPEN_LOOP = {" + ", ".join(f"{n}: open_loop_{n}" for n in TRANSFER_SIZES) + "}\n"
    )
    parts.append(
        "CLOSED_LOOP = {" + ", ".join(f"{n}: closed_loop_{n}" for n in TRANSFER_SIZES) + "}\n"
    )
    return "".join(parts)
