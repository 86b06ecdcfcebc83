"""Model files: the format and its one check, the builders, and the one way to read them.

The rooms (each imports only the ones above it in this list, and the layers below):

- :mod:`~resvib.io.schema`: the format of every table of a model file (:data:`SCHEMAS`)
  and its one key and type check, :func:`check_table`;
- :mod:`~resvib.io.builders`: each system table as its system (:func:`link_from_table`,
  :func:`frame_from_table`, ...), errors naming the file's keys;
- :mod:`~resvib.io.keys`: a number of a parsed file by its dotted key
  (``frame.joints[1].stiffness``), read and set for calibration;
- :mod:`~resvib.io.documents`: a path or a built-in name -> its TOML document -> its system
  (:func:`load_system`, :func:`model_table`); the built-in models are parsed once per
  process.

Every public name is importable from the package (``from resvib.io import load_system``),
each from its one room, loaded when first used (PEP 562). The command line and the thesis
read models only through here. CSV and atomic output files are :mod:`resvib.files`'.
"""

from __future__ import annotations

import importlib

#: The room of every public name of the package (its one home).
_HOMES = {
    **dict.fromkeys(("SCHEMAS", "check_table", "check_tables", "file_error", "is_kind"),
                    "schema"),
    **dict.fromkeys(("SYSTEM_TABLES", "beam_from_table", "chain_from_table",
                     "frame_from_table", "laminate_from_document", "laminate_from_table",
                     "link_from_table", "modal_from_table", "system_from_table"), "builders"),
    **dict.fromkeys(("BUILTIN_MODELS", "MAX_TEXT", "builtin_models", "load_system",
                     "model_table", "parse_document", "parse_system", "read_document",
                     "resolve_model", "system_table"), "documents"),
    **dict.fromkeys(("get_key", "key_table_name", "set_key"), "keys"),
}

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    room = _HOMES.get(name)
    if room is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{room}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
