"""Every public object of resvib documents itself in numpydoc, with units.

The public objects are the names in each module's ``__all__`` (``resvib.generated`` is
generated code and is left out), and the public methods and properties (no leading
``_``) that public classes define in resvib. The rules:

1. **Docstring.** Every public function, class, method and property has a docstring;
   every public constant has a ``#:`` comment directly above its assignment (or a
   string literal directly below it).
2. **Parameters.** A function, method or class whose signature has parameters (``self``
   and ``cls`` aside) has a ``Parameters`` section that names every one of them (grouped
   names such as ``t_acc, t_con : float`` count; ``*args`` and ``**options`` are written
   with their stars). No entry of ``Parameters`` names a parameter that the signature
   lacks; keywords read from ``**options`` may be listed under ``Other Parameters``.
   A class may document its constructor parameters under ``Attributes`` instead.
3. **Returns.** A function or method that returns something (a return annotation other
   than ``None``, or without one a ``return value`` or ``yield`` in its body) has a
   ``Returns`` (or ``Yields``) section. Properties and ``__post_init__`` are exempt.
4. **Fields.** A public dataclass names each of its public fields under ``Parameters`` or
   ``Attributes`` (in its own docstring or in that of a resvib base class).
5. **Units.** A physical quantity states its unit. The rule applies to each documented
   parameter, attribute and return whose type (the text after ``:``, or for an untyped
   parameter its annotation) is numeric -- it names ``float``, ``complex``, ``array``,
   ``array_like``, ``ndarray``, ``scalar`` or ``number`` -- to each property annotated
   as such, and to each constant holding a float. Integers, booleans and arrays ``of
   int``/``of bool`` are counts, indices and flags and need no unit. The type or the
   description must contain a unit (:data:`UNIT_ATOMS`, alone or combined with ``/``,
   ``·``, ``*``, ``^`` or powers, e.g. ``s``, ``rad/s^2``, ``N s/m``, ``kg m²``,
   ``1/s``; parenthesised forms such as ``(m)`` count) or an explicit phrase
   (:data:`UNIT_PHRASES`: ``dimensionless``, ``(-)``, ``SI``, ``units of ...``, ...).
   Letters inside shapes (``shape (n, m)``) are not units. An entry whose description
   refers elsewhere (``See :func:`motion_setup```) takes the unit of the documentation
   it points to, which is checked there.

Failures are reported together, one line per missing item (``module.object: what``), so
the output of a failing run is the to-do list.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import importlib
import inspect
import pkgutil
import re
import textwrap
from pathlib import Path

import pytest

import resvib

MODULES = ["resvib"] + sorted(
    m.name for m in pkgutil.walk_packages(resvib.__path__, "resvib.")
    if not m.name.startswith("resvib.generated") and not m.name.endswith("__main__"))

#: The unit atoms: SI units with their common prefixes, and the few non-SI ones in use.
UNIT_ATOMS = (
    "s", "ms", "us", "µs", "min", "Hz", "kHz", "rad", "deg", "°", "m", "mm", "cm", "um",
    "µm", "km", "N", "kN", "Nm", "Pa", "kPa", "MPa", "GPa", "kg", "g", "J", "W", "dB",
    "%", "1",
)

#: Phrases that state a unit (or its absence) in words; matched case-insensitively.
UNIT_PHRASES = (
    r"\bdimensionless\b", r"\bunitless\b", r"\bnon-?dimensional\b", r"\bSI\b",
    r"\bunits? of\b", r"\bsame units?\b", r"\bunits? as\b", r"\bin the units?\b",
    r"\bin (?:seconds|radians|metres|meters|hertz|newtons|pascals|kilograms|percent)\b",
    r"\bper (?:second|metre|meter|radian)\b", r"\bseconds\b", r"\bradians?\b",
    r"\bhertz\b", r"\bdegrees?\b(?! of freedom)", r"\bper cent\b", r"\bpercent\b",
    r"\bany units?\b", r"\bbytes?\b",
    r"\b(?:output|input|signal|state|reference|coordinate|gain|loop)(?:'s)? units?\b",
)
_PHRASES = [re.compile(p, re.IGNORECASE) for p in UNIT_PHRASES[:3] + UNIT_PHRASES[4:]]
_PHRASES.append(re.compile(UNIT_PHRASES[3]))  # "SI" is case-sensitive

_POWER = r"(?:\^?\(?[-−]?[0-9]+\)?|[²³⁴⁻¹]+|\*\*[-−]?[0-9]+)?"
_ATOM = "(?:" + "|".join(re.escape(a) for a in sorted(UNIT_ATOMS, key=len, reverse=True)) + ")"
_UNIT_TOKEN = re.compile(rf"{_ATOM}{_POWER}(?:[/·*⋅]{_ATOM}{_POWER})*")
#: Shapes such as ``shape (n, m)`` or ``(2n,)``, whose letters are not units.
_SHAPE = re.compile(r"(?:shape\s*)?\((?:\s*\w+\s*,)+\s*\w*\s*\)")
_NUMBER_PREFIX = re.compile(r"^[-+]?[0-9][0-9.]*(?:e[-+]?[0-9]+)?")

_NUMERIC_TYPE = re.compile(
    r"\b(?:float|floats|complex|array|arrays|array_like|ndarray|ndarrays|scalar|number|"
    r"numbers)\b")
_DISCRETE_TYPE = re.compile(
    r"\b(?:of|dtype)\s+(?:int|ints|integer|integers|bool|bools|str)\b|"
    r"\b(?:int|integer|bool|boolean)\s+(?:array|ndarray)")
_REFERENCE = re.compile(r"^(?:see|as in|as for|same as)\b.*:(?:func|meth|class|attr|data):`",
                        re.IGNORECASE | re.DOTALL)

_SECTION_NAMES = ("Parameters", "Other Parameters", "Attributes", "Returns", "Yields",
                  "Raises", "Warns", "See Also", "Notes", "References", "Examples",
                  "Methods", "Receives")


@dataclasses.dataclass
class Entry:
    """One entry of a numpydoc section: ``names : type`` and its description."""

    names: tuple[str, ...]
    type: str
    description: str


def parse_sections(doc: str) -> dict[str, list[Entry]]:
    """The numpydoc sections of a docstring, each as its list of entries.

    A section is a title from ``_SECTION_NAMES`` underlined with dashes; an entry is an
    unindented line (``name : type``, ``a, b : type``, ``name``, or in ``Returns`` and
    ``Yields`` a bare type) followed by its indented description.
    """
    lines = inspect.cleandoc(doc).splitlines()
    sections: dict[str, list[Entry]] = {}
    current = None
    i = 0
    while i < len(lines):
        line = lines[i]
        following = lines[i + 1] if i + 1 < len(lines) else ""
        if (line.strip() in _SECTION_NAMES and re.fullmatch(r"\s*-{3,}\s*", following)):
            current = line.strip()
            sections.setdefault(current, [])
            i += 2
            continue
        if current is not None and line.strip() and not line[:1].isspace():
            header = line.strip()
            body = []
            i += 1
            while i < len(lines) and (not lines[i].strip() or lines[i][:1].isspace()):
                body.append(lines[i])
                i += 1
            description = textwrap.dedent("\n".join(body)).strip()
            if current in ("Returns", "Yields") and " : " not in header:
                sections[current].append(Entry((), header, description))
            else:
                names, _, kind = header.partition(" : ") if " : " in header else (
                    header.rstrip(":"), "", "")
                split = tuple(n.strip() for n in names.split(",") if n.strip())
                sections[current].append(Entry(split, kind.strip(), description))
            continue
        i += 1
    return sections


def states_unit(*texts: str) -> bool:
    """Whether any of the texts states a unit (a unit token or a unit phrase)."""
    for text in texts:
        text = _SHAPE.sub(" ", text)
        if any(p.search(text) for p in _PHRASES):
            return True
        for raw in re.split(r"[\s,;]+", text):
            if raw.rstrip(".,:;") in ("(-)", "[-]"):
                return True
            token = raw.strip("()[]{}.:;`'\"")
            token = _NUMBER_PREFIX.sub("", token) if token[:1].isdigit() and not \
                token.startswith("1/") else token
            if token and _UNIT_TOKEN.fullmatch(token) and token != "1":
                return True
    return False


def is_numeric(kind: str) -> bool:
    """Whether a type text names a physical (floating-point) quantity."""
    return bool(_NUMERIC_TYPE.search(kind)) and not _DISCRETE_TYPE.search(kind)


# --- collecting the public objects -----------------------------------------------------


@functools.cache
def _module_tree(name: str) -> ast.Module:
    module = importlib.import_module(name)
    return ast.parse(Path(module.__file__).read_text(encoding="utf-8"))


def _constant_comment(module_name: str, attr: str) -> tuple[str | None, str]:
    """The ``#:`` comment (or following string) of a constant, and where it is defined.

    Follows ``from .x import NAME`` re-exports to the defining module, and the lazy ones of
    a package's PEP 562 ``__getattr__`` to the submodule that holds the same object.
    """
    module = importlib.import_module(module_name)
    path = Path(module.__file__)
    tree = _module_tree(module_name)
    lines = path.read_text(encoding="utf-8").splitlines()
    body = tree.body
    for index, node in enumerate(body):
        targets = []
        if isinstance(node, ast.Assign):
            targets = [t.id for t in node.targets if isinstance(t, ast.Name)]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            targets = [node.target.id]
        if attr in targets:
            comment = []
            row = node.lineno - 2
            while row >= 0 and lines[row].lstrip().startswith("#:"):
                comment.insert(0, lines[row].lstrip()[2:].strip())
                row -= 1
            if comment:
                return " ".join(comment), module_name
            after = body[index + 1] if index + 1 < len(body) else None
            if (isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)):
                return after.value.value, module_name
            return None, module_name
        if isinstance(node, ast.ImportFrom) and any(
                (a.asname or a.name) == attr for a in node.names):
            package = module_name if path.name == "__init__.py" else module_name.rsplit(
                ".", 1)[0]
            base = package.split(".")
            if node.level:
                base = base[: len(base) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            original = next(a.name for a in node.names if (a.asname or a.name) == attr)
            return _constant_comment(origin, original)
    if path.name == "__init__.py" and "__getattr__" in vars(module):
        value = getattr(module, attr)
        for info in pkgutil.iter_modules(module.__path__, f"{module_name}."):
            submodule = importlib.import_module(info.name)
            if attr in vars(submodule) and vars(submodule)[attr] is value:
                found = _constant_comment(info.name, attr)
                if found[0] is not None or found[1] != info.name:
                    return found
    return None, module_name


def _is_routine(obj) -> bool:
    return inspect.isfunction(inspect.unwrap(obj)) if callable(obj) else False


def public_objects() -> list[tuple[str, str, object]]:
    """(kind, qualified name, object) of every public object, each once.

    Kinds: ``function``, ``class``, ``method``, ``property``, ``constant``.
    """
    out = []
    seen: set[int] = set()
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        for attr in getattr(module, "__all__", []):
            obj = getattr(module, attr)
            if inspect.ismodule(obj):
                continue
            if inspect.isclass(obj) or _is_routine(obj):
                if id(obj) in seen:
                    continue
                seen.add(id(obj))
                qualname = f"{obj.__module__}.{obj.__qualname__}"
                if inspect.isclass(obj):
                    out.append(("class", qualname, obj))
                    out.extend(_class_members(obj, seen))
                else:
                    out.append(("function", qualname, obj))
                continue
            comment, origin = _constant_comment(module_name, attr)
            key = f"{origin}.{attr}"
            if key in {q for _, q, _ in out}:
                continue
            out.append(("constant", key, (comment, obj)))
    return out


def _class_members(cls, seen: set[int]) -> list[tuple[str, str, object]]:
    out = []
    for owner in cls.__mro__:
        if not owner.__module__.startswith("resvib") or owner is object:
            continue
        for name, raw in vars(owner).items():
            if name.startswith("_") or id(raw) in seen:
                continue
            qualname = f"{owner.__module__}.{owner.__qualname__}.{name}"
            if isinstance(raw, property | functools.cached_property):
                seen.add(id(raw))
                out.append(("property", qualname, raw))
            elif isinstance(raw, staticmethod | classmethod) or inspect.isfunction(raw):
                seen.add(id(raw))
                out.append(("method", qualname, raw))
    return out


# --- the checks ------------------------------------------------------------------------


def _signature(kind: str, obj) -> list[inspect.Parameter]:
    """The documentable parameters of a routine or class (``self``/``cls`` dropped)."""
    if kind == "class":
        if "__init__" not in vars(obj) and not dataclasses.is_dataclass(obj):
            return []  # the constructor is inherited (an exception, a Protocol)
        if getattr(obj, "_is_protocol", False):
            return []
        try:
            return list(inspect.signature(obj).parameters.values())
        except (TypeError, ValueError):
            return []
    function = obj.__func__ if isinstance(obj, staticmethod | classmethod) else obj
    params = list(inspect.signature(inspect.unwrap(function)).parameters.values())
    if kind == "method" and not isinstance(obj, staticmethod) and params:
        params = params[1:]
    return params


def _doc_name(param: inspect.Parameter) -> str:
    if param.kind is inspect.Parameter.VAR_POSITIONAL:
        return "*" + param.name
    if param.kind is inspect.Parameter.VAR_KEYWORD:
        return "**" + param.name
    return param.name


def _annotation_text(annotation) -> str:
    if annotation is inspect.Parameter.empty:
        return ""
    return annotation if isinstance(annotation, str) else inspect.formatannotation(annotation)


def _returns_something(obj) -> bool:
    function = inspect.unwrap(obj.__func__ if isinstance(obj, staticmethod | classmethod)
                              else obj)
    if function.__name__ == "__post_init__":
        return False
    annotation = _annotation_text(inspect.signature(function).return_annotation)
    if annotation:
        return annotation not in ("None", "NoReturn", "typing.NoReturn")
    source = textwrap.dedent(inspect.getsource(function))
    tree = ast.parse(source).body[0]
    for node in ast.walk(tree):
        if node is not tree and isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef |
                                           ast.Lambda | ast.ClassDef):
            continue
        if isinstance(node, ast.Yield | ast.YieldFrom):
            return True
        if isinstance(node, ast.Return) and node.value is not None and not (
                isinstance(node.value, ast.Constant) and node.value.value is None):
            return True
    return False


def _unit_problems(where: str, section: str, entries: list[Entry],
                   annotations: dict[str, str]) -> list[str]:
    out = []
    for entry in entries:
        if _REFERENCE.match(entry.description):
            continue
        kind = entry.type
        if not kind and entry.names:
            kind = " ".join(annotations.get(n.lstrip("*"), "") for n in entry.names)
        if is_numeric(kind) and not states_unit(entry.type, entry.description):
            label = ", ".join(entry.names) or entry.type
            out.append(f"{where}: {section} '{label}' ({kind}) states no unit")
    return out


def _class_attributes(cls) -> set[str]:
    """Names a class's ``Attributes`` section may document."""
    names = set()
    for owner in cls.__mro__:
        if owner is object:
            continue
        names |= set(vars(owner))
        names |= set(getattr(owner, "__annotations__", {}))
        if owner.__module__.startswith("resvib"):
            try:
                source = inspect.getsource(owner)
            except (OSError, TypeError):
                continue
            names |= set(re.findall(r"\bself\.(\w+)\s*(?::[^=\n]+)?=(?!=)", source))
            names |= set(re.findall(r"object\.__setattr__\(self,\s*['\"](\w+)['\"]", source))
    return names


def _inherited_names(cls) -> set[str]:
    """Names documented under Parameters or Attributes by the resvib base classes."""
    names = set()
    for base in cls.__mro__[1:]:
        if base.__module__.startswith("resvib") and inspect.getdoc(base):
            sections = parse_sections(inspect.getdoc(base))
            names |= {n for s in ("Parameters", "Attributes")
                      for e in sections.get(s, []) for n in e.names}
    return names


def check(kind: str, qualname: str, obj) -> list[str]:
    """Every rule broken by one public object, as readable lines."""
    if kind == "constant":
        comment, value = obj
        if not comment:
            return [f"{qualname}: constant without a '#:' comment"]
        if isinstance(value, float) and not states_unit(comment):
            return [f"{qualname}: float constant whose comment states no unit"]
        return []
    if kind == "property":
        doc = inspect.getdoc(obj)
        if not doc:
            return [f"{qualname}: property without a docstring"]
        getter = obj.fget if isinstance(obj, property) else obj.func
        annotation = _annotation_text(inspect.signature(getter).return_annotation)
        if is_numeric(annotation.replace("np.", "")) and not states_unit(doc):
            return [f"{qualname}: property ({annotation}) states no unit"]
        return []

    doc = inspect.getdoc(obj.__func__ if isinstance(obj, staticmethod | classmethod)
                         else obj)
    if kind == "class" and doc == inspect.getdoc(object):
        doc = None
    if not doc:
        return [f"{qualname}: no docstring"]
    problems = []
    sections = parse_sections(doc)
    params = _signature(kind, obj)
    annotations = {p.name: _annotation_text(p.annotation) for p in params}
    documented = {n for e in sections.get("Parameters", []) for n in e.names}
    other = {n for e in sections.get("Other Parameters", []) for n in e.names}
    attributes = {n for e in sections.get("Attributes", []) for n in e.names}
    wanted = [_doc_name(p) for p in params]
    inherited = _inherited_names(obj) if kind == "class" else set()
    covered = documented | other | (attributes | inherited if kind == "class" else set())
    if wanted and not sections.get("Parameters") and not (
            kind == "class" and sections.get("Attributes")):
        problems.append(f"{qualname}: no Parameters section (signature: {', '.join(wanted)})")
    else:
        missing = [n for n in wanted if n not in covered]
        if missing:
            problems.append(f"{qualname}: parameters not documented: {', '.join(missing)}")
    extra = sorted(documented - set(wanted))
    if extra:
        problems.append(f"{qualname}: documents parameters the signature lacks: "
                        f"{', '.join(extra)}")
    if other and not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        extra_other = sorted(other - set(wanted))
        if extra_other:
            problems.append(f"{qualname}: Other Parameters without a ** parameter: "
                            f"{', '.join(extra_other)}")
    if kind == "class":
        if dataclasses.is_dataclass(obj):
            described = set(attributes) | documented | inherited
            fields = [f.name for f in dataclasses.fields(obj) if not f.name.startswith("_")]
            undocumented = [f for f in fields if f not in described]
            if undocumented:
                problems.append(f"{qualname}: fields not documented: {', '.join(undocumented)}")
        unknown = sorted(attributes - _class_attributes(obj))
        if unknown:
            problems.append(f"{qualname}: documents attributes the class lacks: "
                            f"{', '.join(unknown)}")
    elif _returns_something(obj) and not (sections.get("Returns") or sections.get("Yields")):
        problems.append(f"{qualname}: no Returns section")
    for section in ("Parameters", "Other Parameters", "Attributes", "Returns", "Yields"):
        problems += _unit_problems(qualname, section, sections.get(section, []), annotations)
    return problems


# --- the tests -------------------------------------------------------------------------


def test_every_public_object_is_documented_with_units():
    objects = public_objects()
    problems = [line for kind, name, obj in objects for line in check(kind, name, obj)]
    assert not problems, (f"{len(problems)} documentation problems in {len(objects)} public "
                          "objects:\n" + "\n".join(problems))


def test_the_collection_reaches_every_kind():
    kinds = {kind for kind, _, _ in public_objects()}
    names = {name for _, name, _ in public_objects()}
    assert kinds == {"function", "class", "method", "property", "constant"}
    assert "resvib.solvers.simulate" in names
    assert "resvib.model.LinearModel.modes" in names
    assert "resvib.thesis.link_results.steel_link" in names  # behind functools.cache
    assert not any(name.startswith("resvib.generated") for name in names)


@pytest.mark.parametrize("text, expected", [
    ("End time and output step, s.", True),
    ("Travel d0 (m, or rad for a joint).", True),
    ("Peak velocity (m/s or rad/s).", True),
    ("Acceleration, m/s^2.", True),
    ("Damping matrix, N s/m.", True),
    ("Rotary inertia, kg m².", True),
    ("Decay rate, 1/s.", True),
    ("Step 1e-3s.", True),
    ("Damping ratio (dimensionless).", True),
    ("Gain (-).", True),
    ("Matrices in SI units.", True),
    ("In the units of the output.", True),
    ("Peak |y| (output units).", True),
    ("The model's transfer function H(s).", False),
    ("A system with a modes method.", False),
    ("Damping ratio.", False),
    ("Its second time derivative.", False),
    ("Number of samples.", False),
    ("Fibre angle, degrees.", True),
    ("Two degrees of freedom per node.", False),
])
def test_the_unit_rule(text, expected):
    assert states_unit(text) is expected


@pytest.mark.parametrize("kind, expected", [
    ("float", True), ("array_like, shape (n,)", True), ("ndarray", True),
    ("float or None, optional", True), ("int", False), ("bool", False), ("str", False),
    ("ndarray of int", False), ("sequence of str", False), ("LinearModel", False),
])
def test_what_counts_as_numeric(kind, expected):
    assert is_numeric(kind) is expected


def test_the_checker_can_fail():
    def bad(model, t_end: float, *args, **options) -> float:
        """Summary.

        Parameters
        ----------
        model : LinearModel
        t_end : float
            End time.
        gamma : float
            Not a parameter, s.
        """

    def good(model, t_end: float, *args, **options) -> float:
        """Summary.

        Parameters
        ----------
        model : LinearModel
        t_end : float
            End time, s.
        *args, **options
            Passed on.

        Returns
        -------
        float
            A rate, 1/s.
        """

    problems = check("function", "bad", bad)
    assert any("not documented: *args, **options" in p for p in problems)
    assert any("lacks: gamma" in p for p in problems)
    assert any("no Returns" in p for p in problems)
    assert any("'t_end' (float) states no unit" in p for p in problems)
    assert check("function", "good", good) == []
