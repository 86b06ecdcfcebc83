"""Reading model files: a path or a built-in name, its TOML document, its system.

One path for every model file, from the command line and the thesis alike:
:func:`resolve_model` (a file or a built-in name) -> :func:`parse_document` (TOML, at most
:data:`MAX_TEXT` characters) -> :func:`system_table` (exactly one system table) ->
:func:`~resvib.io.builders.system_from_table`. The built-in models are read and parsed
once per process (:func:`read_document` hands out copies); nothing in a file is ever
evaluated.
"""

from __future__ import annotations

import copy
import functools
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import ResvibError
from ..systems.beam import Beam
from ..systems.chain import Chain
from ..systems.frame3d import Frame3D
from ..systems.link import BUILTIN_LINKS, Link
from .builders import SYSTEM_TABLES, system_from_table

__all__ = ["BUILTIN_MODELS", "MAX_TEXT", "builtin_models", "load_system", "model_table",
           "parse_document", "parse_system", "read_document", "resolve_model",
           "system_table"]

#: built-in model name -> file in resvib/models/
BUILTIN_MODELS = {
    "thesis-chain": "thesis_chain.toml",
    "thesis-cantilever": "thesis_cantilever.toml",
    "thesis-robot": "thesis_robot.toml",
    **BUILTIN_LINKS,
}

#: Largest model file, characters (a 1e5-node frame is about 5e6).
MAX_TEXT = 10_000_000


def builtin_models() -> list[dict[str, str]]:
    """The built-in models: name, system kind, file and the first line of its comment.

    Returns
    -------
    list of dict
        ``name``, ``kind`` (chain, beam, link, frame), ``file`` and ``description``.
    """
    out = []
    for name, file in BUILTIN_MODELS.items():
        text = resolve_model(name)[1]
        comment = next((line.lstrip("# ").strip() for line in text.splitlines()
                        if line.startswith("#") and line.lstrip("# ").strip()), "")
        kind = next(iter(_builtin_document(name)))
        out.append({"name": name, "kind": kind, "file": f"resvib/models/{file}",
                    "description": comment})
    return out


def resolve_model(model: str | Path) -> tuple[str, str]:
    """Return (label, TOML text) for a path or a built-in model name.

    Parameters
    ----------
    model : str or Path
        A file, or a name of :data:`BUILTIN_MODELS`.

    Returns
    -------
    label : str
        The built-in name, or the path.
    text : str
        The file's TOML text.

    Raises
    ------
    ResvibError
        If it is neither a file nor a built-in name, or cannot be read.
    """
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
        size = path.stat().st_size
        if size > 4 * MAX_TEXT:  # refused by its size, before it is read
            raise ResvibError(f"MODEL = {text_name!r}: a file of {size} bytes; a model file "
                              f"holds at most {MAX_TEXT} characters")
        return str(path), path.read_text(encoding="utf-8-sig")  # a byte-order mark is fine
    except (OSError, UnicodeDecodeError) as exc:
        raise ResvibError(f"MODEL = {text_name!r}: cannot be read ({exc})") from None


def parse_document(text: str, source: str = "<string>") -> dict[str, Any]:
    """The TOML document ``text`` as a dict (``source`` names it in errors).

    Parameters
    ----------
    text : str
        TOML text.
    source : str
        Names the document in errors.

    Returns
    -------
    dict

    Raises
    ------
    ResvibError
        For malformed TOML.
    """
    if len(text) > MAX_TEXT:
        raise ResvibError(f"{source}: {len(text)} characters; a model file holds at most "
                          f"{MAX_TEXT}")
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark (Windows editors)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ResvibError(f"{source}: malformed TOML ({exc})") from None
    except RecursionError:
        raise ResvibError(f"{source}: nested too deeply (arrays or tables inside each other "
                          "hundreds of levels deep)") from None


@functools.cache
def _builtin_document(name: str) -> dict[str, Any]:
    """The parsed document of a built-in model, read once (never handed out: see
    :func:`read_document`)."""
    return parse_document(resolve_model(name)[1], name)


def read_document(model: str | Path) -> tuple[str, dict[str, Any]]:
    """(label, parsed TOML document) of a model file or a built-in model name.

    Parameters
    ----------
    model : str or Path
        A TOML file, or a name of :data:`BUILTIN_MODELS` (read and parsed once per
        process).

    Returns
    -------
    label : str
        The built-in name, or the path.
    document : dict
        The document, the caller's own copy.

    Raises
    ------
    ResvibError
        If it is neither a file nor a built-in name, cannot be read or is malformed.
    """
    if str(model) in BUILTIN_MODELS:
        return str(model), copy.deepcopy(_builtin_document(str(model)))
    label, text = resolve_model(model)
    return label, parse_document(text, label)


def system_table(document: dict[str, Any], source: str = "<string>") -> tuple[str, dict]:
    """The one system table of a model file's document: (kind, table).

    Parameters
    ----------
    document : dict
        The parsed document (:func:`parse_document`).
    source : str
        Names the document in errors.

    Returns
    -------
    kind : str
        ``chain``, ``beam``, ``link``, ``frame`` or ``modal``.
    table : dict
        The table as parsed (SI units), checked by the builder.

    Raises
    ------
    ResvibError
        For an unknown table, or not exactly one system table.
    """
    for key in document:
        if key not in SYSTEM_TABLES:
            raise ResvibError(f"{source}: unknown table or key {key!r} (allowed: "
                              + ", ".join(f"[{kind}]" for kind in SYSTEM_TABLES) + ")")
    if len(document) != 1:
        raise ResvibError(f"{source}: must hold exactly one system table: [chain], [beam], "
                          "[link], [frame] or [modal]")
    kind, table = next(iter(document.items()))
    return kind, table


def model_table(model: str | Path, kind: str | None = None) -> dict:
    """The system table of a model file or built-in model, to edit and build (the thesis'
    variants of its models).

    Parameters
    ----------
    model : str or Path
        A TOML file, or a name of :data:`BUILTIN_MODELS`.
    kind : str, optional
        The kind the table must be (``link``, ``frame``, ...).

    Returns
    -------
    dict
        The table as parsed (SI units), the caller's own copy.

    Raises
    ------
    ResvibError
        As :func:`read_document` and :func:`system_table`, or for a table of another kind.
    """
    label, document = read_document(model)
    found, table = system_table(document, label)
    if kind is not None and found != kind:
        raise ResvibError(f"MODEL = {label!r}: holds a [{found}] table, not [{kind}]")
    return table


def parse_system(text: str, source: str = "<string>") -> Chain | Beam | Link | Frame3D:
    """Build the system described by TOML ``text`` (``source`` names it in errors).

    Parameters
    ----------
    text : str
        TOML text with exactly one ``[chain]``, ``[beam]``, ``[link]`` or ``[frame]`` table
        (SI units).
    source : str
        Names the document in errors; its stem is a system's default name.

    Returns
    -------
    Chain, Beam, Link or Frame3D

    Raises
    ------
    ResvibError
        For an unknown, missing or invalid table.
    """
    return system_from_table(*system_table(parse_document(text, source), source), source)


def load_system(model: str | Path) -> Chain | Beam | Link | Frame3D:
    """Load a model file or built-in model name and build its system.

    Parameters
    ----------
    model : str or Path
        A TOML model file, or a name of :data:`BUILTIN_MODELS`.

    Returns
    -------
    Chain, Beam, Link or Frame3D
    """
    label, document = read_document(model)
    return system_from_table(*system_table(document, label), label)
