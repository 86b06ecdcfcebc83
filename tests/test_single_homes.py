"""Each short formula of the modal-residual engine has one home (issue 18, item 6).

These formulas are a line or two each, too short for a duplicate scan to see, and they
were written three and four times before: the window-energy kernel T phi_1((conj(l_i) +
l_j) T), the trapezoid's peak velocity (its time at full speed 0.5 t_acc + t_con + 0.5
t_dec and the inverse, the cruise time), the uniform time grid, the rounding of a time up
to a grid (the t_end = dt ceil((t_m + t_res) / dt) rule) and the numbering of a real
system's modes with their conjugate pairs. Each detector below reads the source of
resvib (its syntax tree, generated code aside) and names every function where the
formula's shape stands; the set must be the one home (plus copies in rooms another
change is rewriting, named with the issue item that removes them, and checked to be
still there so that the list only shrinks).
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "resvib"


def _is_half(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value == 0.5


def _half_of(node: ast.AST) -> bool:
    """``0.5 * x`` (or ``x * 0.5``)."""
    return isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult) and (
        _is_half(node.left) or _is_half(node.right))


def _calls(node: ast.AST, names: set[str]) -> list[ast.Call]:
    out = []
    for sub in ast.walk(node):
        if isinstance(sub, ast.Call):
            func = sub.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in names:
                out.append(sub)
    return out


def window_kernel(node: ast.AST, function: ast.AST) -> bool:
    """``conj(l)[..., None] + l[None, ...]``, the kernel's outer sum, or ``phi(1, ...)``."""
    if isinstance(node, ast.Call) and _calls(node, {"phi"}) == [node] and node.args and \
            isinstance(node.args[0], ast.Constant) and node.args[0].value == 1:
        return True
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)):
        return False
    for side in (node.left, node.right):
        if isinstance(side, ast.Subscript) and _calls(side.value, {"conj"}) and any(
                isinstance(s, ast.Constant) and s.value is None for s in ast.walk(side.slice)):
            return True
    return False


def full_speed_time(node: ast.AST, function: ast.AST) -> bool:
    """``0.5 a + b + 0.5 c``: t_m - 0.5 t_acc - 0.5 t_dec, the denominator of v_max."""
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)
            and isinstance(node.left, ast.BinOp) and isinstance(node.left.op, ast.Add)
            and _half_of(node.left.left) and _half_of(node.right))


def cruise_time(node: ast.AST, function: ast.AST) -> bool:
    """``x - 0.5 (a + b)``: the constant-velocity time of a travel at a peak velocity."""
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Sub)
            and _half_of(node.right) and any(isinstance(s, ast.BinOp)
                                             and isinstance(s.op, ast.Add)
                                             for s in (node.right.left, node.right.right)))


def time_grid(node: ast.AST, function: ast.AST) -> bool:
    """``step * arange(...)`` in a function that counts its samples by rounding a
    quotient (round, floor or ceil of ``span / step``)."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)
            and any(_calls(side, {"arange"}) for side in (node.left, node.right))):
        return False
    return any(isinstance(sub, ast.BinOp) and isinstance(sub.op, ast.Div)
               for call in _calls(function, {"round", "floor", "ceil"}) for arg in call.args
               for sub in ast.walk(arg))


def ceil_to_grid(node: ast.AST, function: ast.AST) -> bool:
    """``s * ceil(x / s ...)``: a time rounded up to the grid of step s (t_end's rule)."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)):
        return False
    for step, other in ((node.left, node.right), (node.right, node.left)):
        if isinstance(other, ast.Call) and _calls(other, {"ceil"})[:1] == [other] and any(
                isinstance(sub, ast.BinOp) and isinstance(sub.op, ast.Div)
                and ast.unparse(sub.right) == ast.unparse(step)
                for arg in other.args for sub in ast.walk(arg)):
            return True
    return False


def _upper(node: ast.AST) -> bool:
    """``lam.imag >= 0``: the eigenvalues that stand for the modes."""
    return (isinstance(node, ast.Compare) and len(node.ops) == 1
            and isinstance(node.ops[0], ast.GtE) and isinstance(node.left, ast.Attribute)
            and node.left.attr == "imag")


def conjugate_modes(node: ast.AST, function: ast.AST) -> bool:
    """A conjugate partner searched (``argmin``/``argsort`` of something with ``conj``) or
    the modes' representatives picked (``flatnonzero(lam.imag >= 0)``, ``lam[lam.imag >=
    0]``, ``(lam.imag > 0) | (lam.imag == 0)``)."""
    if isinstance(node, ast.Call) and _calls(node, {"argmin", "argsort"})[:1] == [node]:
        return any(_calls(arg, {"conj"}) for arg in node.args)
    if isinstance(node, ast.Call) and _calls(node, {"flatnonzero", "nonzero", "where",
                                                    "argwhere"})[:1] == [node]:
        return bool(node.args) and _upper(node.args[0])
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):  # imag > 0 | == 0
        return all(isinstance(side, ast.Compare) and isinstance(side.left, ast.Attribute)
                   and side.left.attr == "imag" for side in (node.left, node.right))
    return isinstance(node, ast.Subscript) and _upper(node.slice)


#: concept -> (detector, its one home, copies another change is removing: where -> why).
HOMES: dict[str, tuple[Callable, str, dict[str, str]]] = {
    "window kernel": (window_kernel, "resvib.solvers.modal:window_kernel", {}),
    "full-speed time (v_max)": (full_speed_time, "resvib.motion.trapezoid:full_speed_time",
                                {}),
    "cruise time (v_max inverse)": (cruise_time, "resvib.motion.trapezoid:cruise_time", {}),
    "time grid": (time_grid, "resvib.signals:time_grid", {}),
    "t_end rule (ceil to a grid)": (ceil_to_grid, "resvib.signals:ceil_to_grid", {}),
    "conjugate-pair mode numbering": (conjugate_modes, "resvib.solvers.modal:conjugate_modes",
                                      {}),
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _visit(detector: Callable, node: ast.AST, function: ast.AST, name: str,
           found: set[str]) -> None:
    """Add the enclosing function's name (``name``) of every match below ``node``."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            _visit(detector, child, child, f"{name}.{child.name}" if name else child.name,
                   found)
        elif isinstance(child, ast.ClassDef):
            _visit(detector, child, function, f"{name}.{child.name}" if name else child.name,
                   found)
        else:
            if detector(child, function):
                found.add(name or "<module>")
            _visit(detector, child, function, name, found)


def _sites(detector: Callable) -> set[str]:
    """``module:function`` of every function (innermost) where the detector matches."""
    sites = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        if "generated" in path.relative_to(PACKAGE).parts:
            continue
        found: set[str] = set()
        tree = ast.parse(path.read_text(encoding="utf-8"))
        _visit(detector, tree, tree, "", found)
        sites |= {f"{_module_name(path)}:{name}" for name in found}
    return sites


@pytest.mark.parametrize("concept", sorted(HOMES))
def test_each_short_formula_has_one_home(concept):
    detector, home, pending = HOMES[concept]
    sites = _sites(detector)
    assert home in sites, f"{concept}: its home {home} no longer holds it"
    stale = set(pending) - sites
    assert not stale, f"{concept}: {sorted(stale)} no longer copy it; drop them from HOMES"
    copies = sites - {home} - set(pending)
    assert not copies, f"{concept}: copies of {home} in {sorted(copies)}"


@pytest.mark.parametrize("source, concept", [
    ("def f(lam, T):\n    return T * phi(1, (lam.conj()[:, None] + lam[None, :]) * T)",
     "window kernel"),
    ("def f(d, ta, tc, td):\n    return d / (0.5 * ta + tc + 0.5 * td)",
     "full-speed time (v_max)"),
    ("def f(d, v, ta, td):\n    return d / v - 0.5 * (ta + td)", "cruise time (v_max inverse)"),
    ("def f(t, dt):\n    return dt * np.arange(int(round(t / dt)) + 1)", "time grid"),
    ("def f(t, r, dt):\n    return dt * math.ceil((t + r) / dt + 1)",
     "t_end rule (ceil to a grid)"),
    ("def f(lam, k):\n    return np.argmin(np.abs(lam - lam[k].conj()))",
     "conjugate-pair mode numbering"),
])
def test_the_detectors_see_the_copies_they_were_written_for(source, concept):
    """Each detector recognises the copy the issue found (so the test above can fail)."""
    tree = ast.parse(source)
    function = tree.body[0]
    assert any(HOMES[concept][0](node, function) for node in ast.walk(function)), concept
    others = [name for name, (detector, _, _) in HOMES.items() if name != concept
              and any(detector(node, function) for node in ast.walk(function))]
    assert not others, f"{concept}'s copy also looks like {others}"
