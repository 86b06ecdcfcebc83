"""The house rules as tests: no import cycles, imports only downwards through the layers
(the README's module map says the same), no room over 800 lines, result objects that
serialise and print themselves."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "resvib"
README = PACKAGE.parent / "README.md"

#: The rooms from the bottom up; a module may import its own layer or those below, never
#: above (the README's module map). Subpackages are named by a prefix.
LAYERS = (
    ("resvib.errors", "resvib.files", "resvib.interop", "resvib.names", "resvib.plot",
     "resvib.progress", "resvib.text", "resvib.parallel"),
    ("resvib.signals", "resvib.modes", "resvib.matrices", "resvib.transfer", "resvib.generated"),
    ("resvib.model",),
    ("resvib.response", "resvib.motion"),
    ("resvib.notation", "resvib.solvers"),
    ("resvib.metrics",),
    ("resvib.systems",),
    ("resvib.measure",),
    ("resvib.calibrate", "resvib.design"),
    ("resvib.control",),
    ("resvib.io",),
    ("resvib.thesis", "resvib.cli.common", "resvib.cli.travel"),
    ("resvib.cli.models", "resvib.cli.moves", "resvib.cli.control", "resvib.cli.parameters",
     "resvib.cli.reproduce", "resvib.cli.design", "resvib.cli.measure", "resvib.cli.identify"),
    ("resvib.cli", "resvib"),
)

#: No room of resvib is longer than this (lines in total, docstrings included; generated/
#: and the published-number tables aside).
MAX_LINES = 800

#: The published-number tables: data, not code, exempt from :data:`MAX_LINES`.
TABLES = re.compile(r"resvib\.thesis\.published_\w+")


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


def test_no_room_is_over_800_lines():
    lengths = {name: path.read_text(encoding="utf-8").count("\n")
               for name, path in _modules().items() if not TABLES.fullmatch(name)}
    long = [f"{name}: {n} lines" for name, n in sorted(lengths.items()) if n > MAX_LINES]
    assert not long, (f"rooms over {MAX_LINES} lines (split them by idea; a sentence saying "
                      "why a room is long does not count): " + ", ".join(long))


def test_no_room_explains_its_length():
    excuses = [name for name, path in _modules().items()
               if "This module is long because" in path.read_text(encoding="utf-8")]
    assert not excuses, f"rooms that excuse their length instead of fitting: {excuses}"


def test_every_room_says_what_it_holds():
    missing = [name for name, path in _modules().items()
               if not ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))]
    assert not missing, f"modules without a docstring: {missing}"


#: The result objects of the public computations: each serialises (``to_dict``, what
#: ``--json`` prints) and prints itself (``__str__``).
RESULTS = (
    "resvib.modes.ModalResult", "resvib.response.Response", "resvib.design.moving.MoveResult",
    "resvib.design.sweeps.SweepResult", "resvib.design.sweeps.StreamedSweep",
    "resvib.design.maps.FrequencyMap", "resvib.metrics.ResidualMetrics",
    "resvib.metrics.StepMetrics", "resvib.calibrate.Calibration",
    "resvib.calibrate.ParameterInterval",
    "resvib.control.stability.Stability", "resvib.control.step.StepResult",
    "resvib.control.tuning.TuneResult", "resvib.control.lqr.LQRResult",
    "resvib.control.impulse.ImpulseResponse", "resvib.control.placement.PlacementSweep",
    "resvib.control.placement.PlacementOptimum", "resvib.control.after_move.ControlledMove",
    "resvib.control.after_move.ThesisSchemeResult", "resvib.thesis.reproduce.Reproduction",
    "resvib.design.shapers.Shaper", "resvib.design.frequency_error.RobustnessCurve",
    "resvib.design.maps.ResidualMap", "resvib.design.table.DesignResult",
    "resvib.solvers.varying.SteppedResponse", "resvib.design.pose_updated.SensorHistory",
    "resvib.response.TimeHistory", "resvib.control.lqr.ControllerComparison",
    "resvib.control.placement.GridOptimum",
    "resvib.design.pose_updated.PoseUpdatedMove", "resvib.measure.identify.Identification",
    "resvib.calibrate.MultiCalibration", "resvib.measure.gains.GainFit",
    "resvib.measure.gains.MoveIdentification", "resvib.design.recommendation.Recommendation",
)


@pytest.mark.parametrize("path", RESULTS)
def test_result_objects_serialise_and_print_themselves(path):
    module, name = path.rsplit(".", 1)
    cls = getattr(importlib.import_module(module), name)
    assert dataclasses.is_dataclass(cls), f"{path}: not a dataclass"
    assert callable(getattr(cls, "to_dict", None)), f"{path}: no to_dict()"
    assert cls.__str__ is not object.__str__ and "__str__" in {
        k for klass in inspect.getmro(cls)[:-1] for k in vars(klass)}, f"{path}: no __str__"


def _readme_map() -> list[set[str]]:
    """The README's module map, one set of module names a line (continuation lines, which
    start with the description column, hold none)."""
    text = (PACKAGE.parent / "README.md").read_text(encoding="utf-8")
    block = text[text.index("```text\nresvib/\n") + len("```text\nresvib/\n"):]
    block = block[:block.index("```")]
    rows = []
    for line in block.splitlines():
        names = set()
        for word in line.split("   ")[0].split():
            if not (word.endswith(".py") or word.endswith("/")):
                break
            parts = word.removesuffix("/").removesuffix(".py").split("/")
            names.add(".".join(["resvib", *[p for p in parts if p != "__init__"]]))
        if names:
            rows.append(names)
    return rows


def test_the_readme_module_map_is_the_layers():
    assert _readme_map() == [set(layer) for layer in LAYERS]
