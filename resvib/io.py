"""TOML model files: read a physical description and build its system.

A model file holds exactly one system table (``[chain]`` for now). Unknown
tables or keys are errors that name the key and the file. A model argument is
either a path or the name of a built-in model (``thesis-chain``).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import ResvibError
from .systems.chain import Chain

__all__ = ["BUILTIN_MODELS", "load_system", "resolve_model", "parse_system"]

#: built-in model name -> file in resvib/models/
BUILTIN_MODELS = {"thesis-chain": "thesis_chain.toml"}

_CHAIN_KEYS = {"masses", "dampers", "springs", "name"}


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


def parse_system(text: str, source: str = "<string>") -> Chain:
    """Build the system described by TOML ``text`` (``source`` names it in errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ResvibError(f"{source}: malformed TOML ({exc})") from None
    systems = [key for key in data if key in {"chain"}]
    for key in data:
        if key not in {"chain"}:
            raise ResvibError(f"{source}: unknown table or key {key!r} (allowed: [chain])")
    if len(systems) != 1:
        raise ResvibError(f"{source}: must hold exactly one system table such as [chain]")
    table = data["chain"]
    if not isinstance(table, dict):
        raise ResvibError(f"{source}: 'chain' must be a table, got {table!r}")
    _check_keys(table, _CHAIN_KEYS, "chain", source)
    for key in ("masses", "dampers", "springs"):
        if key not in table:
            raise ResvibError(f"{source}: [chain] is missing the key {key!r}")
    return Chain(
        table["masses"], table["dampers"], table["springs"],
        name=str(table.get("name", Path(source).stem)),
    )


def load_system(model: str | Path) -> Chain:
    """Load a model file or built-in model name and build its system."""
    label, text = resolve_model(model)
    return parse_system(text, label)
