"""The house rules as tests: no import cycles, imports only downwards through the layers,
rooms of a readable size, result objects that serialise and print themselves."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "resvib"

#: The rooms from the bottom up; a module may import its own layer or those below, never
#: above (the README's module map). Subpackages are named by a prefix.
LAYERS = (
    ("resvib.errors", "resvib.files", "resvib.plot", "resvib.progress", "resvib.text",
     "resvib.parallel"),
    ("resvib.signals", "resvib.modes", "resvib.generated"),
    ("resvib.model",),
    ("resvib.response", "resvib.motion"),
    ("resvib.notation", "resvib.solvers", "resvib.shaping"),
    ("resvib.metrics",),
    ("resvib.systems",),
    ("resvib.calibrate", "resvib.design", "resvib.robustness", "resvib.optimal",
     "resvib.motion_design"),
    ("resvib.control",),
    ("resvib.io",),
    ("resvib.thesis", "resvib.cli", "resvib"),
)

#: Modules longer than this must say at their top why (``This module is long because``).
MAX_LINES = 550


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """resvib modules imported by a module (module level and inside functions; not under
    ``if TYPE_CHECKING``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            targets = [f"{origin}.{alias.name}" if f"{origin}.{alias.name}" in known
                       else origin for alias in node.names]
        else:
            continue
        out |= {t for t in targets if t.startswith("resvib") and t in known and t != name}
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules) | {"resvib.generated"}
    return {name: _imports(name, path, known) for name, path in modules.items()}


def _layer(name: str) -> int:
    best = None
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if name == prefix or name.startswith(prefix + "."):
                if best is None or len(prefix) > best[1]:
                    best = (index, len(prefix))
    assert best is not None, f"{name} is in no layer of LAYERS"
    return best[0]


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                cycles.append(stack[stack.index(target):] + [target])
            elif target not in state:
                visit(target, stack + [target])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_imports_go_down_the_layers():
    wrong = [f"{a} (layer {_layer(a)}) imports {b} (layer {_layer(b)})"
             for a, targets in _graph().items() for b in targets if _layer(b) > _layer(a)]
    assert not wrong, "\n".join(wrong)


def test_the_layer_check_can_fail():
    assert _layer("resvib.control.loop") > _layer("resvib.design")
    assert _layer("resvib.signals") < _layer("resvib.model")


def test_long_modules_say_why():
    unexplained = []
    for name, path in _modules().items():
        lines = path.read_text(encoding="utf-8").count("\n")
        doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
        if lines > MAX_LINES and "This module is long because" not in doc:
            unexplained.append(f"{name}: {lines} lines")
    assert not unexplained, "long modules without a reason at the top: " + ", ".join(
        unexplained)


def test_every_room_says_what_it_holds():
    missing = [name for name, path in _modules().items()
               if not ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))]
    assert not missing, f"modules without a docstring: {missing}"


#: The result objects of the public computations: each serialises (``to_dict``, what
#: ``--json`` prints) and prints itself (``__str__``).
RESULTS = (
    "resvib.modes.ModalResult", "resvib.response.Response", "resvib.design.MoveResult",
    "resvib.design.SweepResult", "resvib.metrics.ResidualMetrics",
    "resvib.metrics.StepMetrics", "resvib.calibrate.Calibration",
    "resvib.calibrate.ParameterInterval",
    "resvib.control.stability.Stability", "resvib.control.step.StepResult",
    "resvib.control.tuning.TuneResult", "resvib.control.lqr.LQRResult",
    "resvib.control.impulse.ImpulseResponse", "resvib.control.placement.PlacementSweep",
    "resvib.control.placement.PlacementOptimum", "resvib.control.after_move.ControlledMove",
    "resvib.control.after_move.ThesisSchemeResult", "resvib.thesis.reproduce.Reproduction",
    "resvib.shaping.Shaper", "resvib.robustness.RobustnessCurve",
    "resvib.optimal.ResidualMap", "resvib.motion_design.DesignResult",
    "resvib.solvers.varying.SteppedResponse", "resvib.systems.frame3d_motion.SensorHistory",
    "resvib.systems.frame3d_motion.PoseUpdatedMove",
)


@pytest.mark.parametrize("path", RESULTS)
def test_result_objects_serialise_and_print_themselves(path):
    module, name = path.rsplit(".", 1)
    cls = getattr(importlib.import_module(module), name)
    assert dataclasses.is_dataclass(cls), f"{path}: not a dataclass"
    assert callable(getattr(cls, "to_dict", None)), f"{path}: no to_dict()"
    assert cls.__str__ is not object.__str__ and "__str__" in {
        k for klass in inspect.getmro(cls)[:-1] for k in vars(klass)}, f"{path}: no __str__"
