"""TOML model files: read a physical description and build its system.

A model file holds exactly one system table, ``[chain]``, ``[beam]`` or ``[link]``
(a rotating flexible link, :func:`resvib.systems.link.link_from_table`). Unknown
tables or keys are errors that name the key and the file. A model argument is
either a path or the name of a built-in model (``thesis-chain``,
``thesis-cantilever``, ``thesis-steel-link``, ``composite-0-90``, ``composite-45-45``).

``[beam]`` (a :class:`~resvib.systems.beam.Beam`)::

    [beam]
    youngs_modulus = 68e9   # Pa
    density = 2800          # kg/m^3
    length = 0.504          # m
    width = 0.0254          # m
    thickness = 0.0008      # m
    elements = 3
    support = "clamped"     # at x = 0: "clamped" (cantilever), "pinned" or "free"
    end_support = "free"    # at x = L (optional, default "free")
    rayleigh = [0.0, 0.0]   # optional: C = a M + b K, a (1/s), b (s)

    [beam.damping]          # optional instead of rayleigh: two target ratios
    ratios = [0.01, 0.02]
    frequencies = [2.5, 44.0]   # Hz

    [[beam.masses]]         # optional, repeatable; a node is placed there
    position = 0.504        # m from x = 0
    mass = 0.01             # kg
    rotary_inertia = 0.0    # kg m^2 (optional)

    [[beam.springs]]        # optional, repeatable: a spring to ground
    position = 0.3          # m
    stiffness = 50.0        # N/m, or N m/rad for kind = "rotational"
    kind = "translational"  # "translational" (y), "rotational" (rz) or "axial" (x)

    [[beam.forces]]         # optional, repeatable: a transverse force input (N)
    name = "F_c"
    position = 0.168        # m
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import ResvibError
from .systems.beam import Beam
from .systems.chain import Chain
from .systems.frame import rayleigh_coefficients
from .systems.link import BUILTIN_LINKS, Link, link_from_table

__all__ = ["BUILTIN_MODELS", "load_system", "resolve_model", "parse_system", "parse_document"]

#: built-in model name -> file in resvib/models/
BUILTIN_MODELS = {
    "thesis-chain": "thesis_chain.toml",
    "thesis-cantilever": "thesis_cantilever.toml",
    **BUILTIN_LINKS,
}

_CHAIN_KEYS = {"masses", "dampers", "springs", "name"}
_BEAM_KEYS = {
    "youngs_modulus", "density", "length", "width", "thickness", "elements", "support",
    "end_support", "rayleigh", "damping", "masses", "springs", "forces", "name",
}
_BEAM_REQUIRED = ("youngs_modulus", "density", "length", "width", "thickness", "elements")
_SYSTEM_TABLES = ("chain", "beam", "link")


def resolve_model(model: str | Path) -> tuple[str, str]:
    """Return (label, TOML text) for a path or a built-in model name."""
    text_name = str(model)
    if text_name in BUILTIN_MODELS:
        file = resources.files("resvib") / "models" / BUILTIN_MODELS[text_name]
        return text_name, file.read_text(encoding="utf-8")
    path = Path(model)
    if not path.is_file():
        raise ResvibError(
            f"MODEL = {text_name!r}: no such file, and not a built-in model "
            f"({', '.join(sorted(BUILTIN_MODELS))})"
        )
    try:
        return str(path), path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ResvibError(f"MODEL = {text_name!r}: cannot be read ({exc})") from None


def _check_keys(table: dict[str, Any], allowed: set[str], where: str, source: str) -> None:
    for key in table:
        if key not in allowed:
            raise ResvibError(
                f"{source}: unknown key {key!r} in [{where}] "
                f"(allowed: {', '.join(sorted(allowed))})"
            )


def parse_document(text: str, source: str = "<string>") -> dict[str, Any]:
    """The TOML document ``text`` as a dict (``source`` names it in errors)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ResvibError(f"{source}: malformed TOML ({exc})") from None


def parse_system(text: str, source: str = "<string>") -> Chain | Beam | Link:
    """Build the system described by TOML ``text`` (``source`` names it in errors)."""
    data = parse_document(text, source)
    systems = [key for key in data if key in _SYSTEM_TABLES]
    for key in data:
        if key not in _SYSTEM_TABLES:
            raise ResvibError(
                f"{source}: unknown table or key {key!r} (allowed: [chain], [beam], [link])"
            )
    if len(systems) != 1:
        raise ResvibError(
            f"{source}: must hold exactly one system table: [chain], [beam] or [link]"
        )
    kind = systems[0]
    table = data[kind]
    if not isinstance(table, dict):
        raise ResvibError(f"{source}: {kind!r} must be a table, got {table!r}")
    if kind == "beam":
        return _parse_beam(table, source)
    if kind == "link":
        return link_from_table(table, source)
    _check_keys(table, _CHAIN_KEYS, "chain", source)
    for key in ("masses", "dampers", "springs"):
        if key not in table:
            raise ResvibError(f"{source}: [chain] is missing the key {key!r}")
    return Chain(
        table["masses"], table["dampers"], table["springs"],
        name=str(table.get("name", Path(source).stem)),
    )


def _table_list(table: dict[str, Any], key: str, allowed: set[str], source: str) -> list[dict]:
    items = table.get(key, [])
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        raise ResvibError(f"{source}: 'beam.{key}' must be an array of tables [[beam.{key}]]")
    for i, item in enumerate(items):
        _check_keys(item, allowed, f"beam.{key} #{i + 1}", source)
    return items


def _parse_beam(table: dict[str, Any], source: str) -> Beam:
    _check_keys(table, _BEAM_KEYS, "beam", source)
    for key in _BEAM_REQUIRED:
        if key not in table:
            raise ResvibError(f"{source}: [beam] is missing the key {key!r}")
    masses = _table_list(table, "masses", {"position", "mass", "rotary_inertia"}, source)
    springs = _table_list(table, "springs", {"position", "stiffness", "kind"}, source)
    forces = _table_list(table, "forces", {"name", "position"}, source)
    for i, force in enumerate(forces):
        for key in ("name", "position"):
            if key not in force:
                raise ResvibError(f"{source}: [beam.forces #{i + 1}] is missing the key {key!r}")
    try:
        rayleigh = table.get("rayleigh", (0.0, 0.0))
        if "damping" in table:
            if "rayleigh" in table:
                raise ResvibError("give either rayleigh or [beam.damping], not both")
            damping = table["damping"]
            if not isinstance(damping, dict):
                raise ResvibError("'damping' must be a table [beam.damping]")
            _check_keys(damping, {"ratios", "frequencies"}, "beam.damping", source)
            rayleigh = rayleigh_coefficients(damping.get("ratios", ()),
                                             damping.get("frequencies", ()))
        if not isinstance(rayleigh, (list, tuple)):
            raise ResvibError(f"rayleigh = {rayleigh!r}: must be [a, b]")
        return Beam(
            youngs_modulus=table["youngs_modulus"], density=table["density"],
            length=table["length"], width=table["width"], thickness=table["thickness"],
            elements=table["elements"], support=table.get("support", "clamped"),
            end_support=table.get("end_support", "free"),
            masses=tuple(masses), springs=tuple(springs),
            forces=tuple((f["name"], f["position"]) for f in forces),
            rayleigh=tuple(rayleigh), name=str(table.get("name", Path(source).stem)),
        )
    except ResvibError as exc:
        raise ResvibError(f"{source}: [beam] {exc}") from None


def load_system(model: str | Path) -> Chain | Beam | Link:
    """Load a model file or built-in model name and build its system."""
    label, text = resolve_model(model)
    return parse_system(text, label)
