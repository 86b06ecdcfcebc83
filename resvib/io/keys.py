"""Keys of a model file as calibration addresses them: ``frame.joints[1].stiffness``.

A dotted key names a number of a parsed model file, an entry of an array of tables by its
0-based index (the file's own messages count its tables from 1: :func:`key_table_name`
translates); :func:`get_key` reads it, :func:`set_key` writes it. Only plain dicts and
lists are touched: the builders check the file afterwards.
"""

from __future__ import annotations

import math
import re

from ..errors import ResvibError

__all__ = ["get_key", "key_table_name", "set_key"]

_KEY = re.compile(r"(?P<name>[A-Za-z_][\w-]*)(?:\[(?P<index>\d+)\])?$")


def _path(key: str) -> list[tuple[str, int | None]]:
    """``frame.joints[1].stiffness`` -> [(frame, None), (joints, 1), (stiffness, None)]."""
    parts = []
    for part in key.split("."):
        match = _KEY.match(part.strip())
        if match is None:
            raise ResvibError(f"parameter = {key!r}: must be dotted keys, an array of tables "
                              "indexed from 0, e.g. frame.joints[1].stiffness")
        parts.append((match["name"], None if match["index"] is None else int(match["index"])))
    return parts


def key_table_name(key: str) -> str:
    """How a model file's messages name a parameter key: ``frame.joints[1].stiffness`` ->
    ``[frame.joints #2] stiffness`` (the index is 0-based, the file's tables 1-based).

    Parameters
    ----------
    key : str
        A dotted key (see :func:`get_key`).

    Returns
    -------
    str
    """
    parts = _path(key)
    tables, last = parts[:-1], parts[-1][0]
    if not tables:
        return last
    names = ".".join(name for name, _ in tables)
    index = tables[-1][1]
    return f"[{names}{'' if index is None else f' #{index + 1}'}] {last}"


def _locate(document: dict, key: str, kind: str | None):
    parts = _path(key)
    if kind is not None and parts[0] != (kind, None):
        parts = [(kind, None)] + parts
    node = document
    for depth, (name, index) in enumerate(parts):
        last = depth == len(parts) - 1
        if not isinstance(node, dict) or name not in node:
            raise ResvibError(f"parameter = {key!r}: the model file has no key "
                              f"{'.'.join(n for n, _ in parts[:depth + 1])!r}")
        if index is not None:
            items = node[name]
            if not isinstance(items, list) or not 0 <= index < len(items):
                count = len(items) if isinstance(items, list) else 0
                raise ResvibError(f"parameter = {key!r}: {name} has {count} entries "
                                  f"(indices 0..{count - 1})")
            if last:
                return items, index
            node = items[index]
        elif last:
            return node, name
        else:
            node = node[name]
    raise AssertionError("unreachable")


def get_key(document: dict, key: str, kind: str | None = None) -> float:
    """The number at a dotted key of a parsed model file.

    Parameters
    ----------
    document : dict
        The parsed TOML document (or a system table with ``kind`` None).
    key : str
        Dotted keys; an entry of an array of tables by its 0-based index
        (``frame.joints[1].stiffness``, ``link.laminate.ply.E1``); a key without its
        system table (``youngs_modulus``) is looked for in ``kind``'s table.
    kind : str, optional
        The system table (``frame``, ``link``, ...).

    Returns
    -------
    float
        In the key's SI unit.

    Raises
    ------
    ResvibError
        For a key the file does not have, or a value that is not a positive number.
    """
    holder, slot = _locate(document, key, kind)
    value = holder[slot]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value > 0):
        raise ResvibError(f"parameter = {key!r}: is {value!r}, not a positive number")
    return float(value)


def set_key(document: dict, key: str, value: float, kind: str | None = None) -> None:
    """Set the number at a dotted key of a parsed model file (see :func:`get_key`).

    Parameters
    ----------
    document : dict
        The parsed TOML document, changed in place.
    key : str
        See :func:`get_key`.
    value : float
        In the key's SI unit.
    kind : str, optional
        The system table.
    """
    get_key(document, key, kind)
    holder, slot = _locate(document, key, kind)
    holder[slot] = float(value)
