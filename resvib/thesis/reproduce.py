"""The reproduction mechanism: published thesis numbers beside computed ones.

Each reproduction is a function registered under an ID (``table-2.1``,
``eq-2.41``, ...). It returns a :class:`Reproduction` whose cells pair a
published value (a reference, never a result) with the value resvib computes,
and, where the thesis computed a different quantity by a slip, the thesis'
reading of it, labelled as such.
"""

from __future__ import annotations

import functools
import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

from ..errors import ResvibError

__all__ = ["Cell", "Reproduction", "check_id", "register", "ids", "run", "run_many"]


#: What a thesis reading can be (:attr:`Cell.reading_source`).
READING_SOURCES = ("model", "printed")


@dataclass(frozen=True)
class Cell:
    """One compared number.

    Attributes
    ----------
    row, column : str
        Where the number sits in the thesis table, equation or figure.
    published : float or None
        The value printed in the thesis (None where it prints none), in the unit its
        table, equation or figure states (SI unless the row or column says otherwise).
    computed : float or None
        The value resvib computes for the quantity the thesis names, in the unit of
        ``published``.
    thesis_reading : float or None
        Where the published number was computed differently by the thesis (see
        the notes), resvib's computation of that reading, for comparison; in the unit
        of ``published``.
    scale : float or None
        The magnitude that round-off in ``computed`` and ``thesis_reading`` is relative
        to, where that is not the value itself (None): the operands of a difference of
        near-equal numbers, the un-cancelled residual of a near-cancelled one, the whole
        step of an overshoot that is zero but for round-off; in the unit of ``published``.
        Only the golden comparison of the tests reads it.
    reading_source : {"model", "printed"}
        What ``thesis_reading`` is: ``"model"``, resvib's computation with its model of
        the quantity the thesis computed by a slip (a match is a model result); or
        ``"printed"``, arithmetic on the thesis' own printed numbers (a check of the
        thesis' consistency with itself, never counted as a model match).
    """

    row: str
    column: str
    published: float | None
    computed: float | None
    thesis_reading: float | None = None
    scale: float | None = None
    reading_source: str = "model"

    def __post_init__(self) -> None:
        if self.reading_source not in READING_SOURCES:
            raise ResvibError(f"reading_source = {self.reading_source!r}: must be one of "
                              f"{', '.join(READING_SOURCES)}")

    @property
    def reading_matches(self) -> bool | None:
        """Whether the thesis' reading rounds to the published value (None without one)."""
        if self.thesis_reading is None or self.published is None:
            return None
        return abs(self.thesis_reading - self.published) <= printed_half_unit(self.published)

    @property
    def deviation(self) -> float | None:
        """(computed - published)/|published|, dimensionless; None where either is missing or
        published = 0.
        """
        if self.published is None or self.computed is None or self.published == 0:
            return None
        if not (math.isfinite(self.published) and math.isfinite(self.computed)):
            return None
        return (self.computed - self.published) / abs(self.published)

    def to_dict(self) -> dict:
        """JSON-ready form.

        Returns
        -------
        dict
            The fields, ``deviation`` (dimensionless), ``reading_matches`` and
            ``reading_source``.
        """
        return {
            "row": self.row,
            "column": self.column,
            "published": self.published,
            "computed": self.computed,
            "deviation": self.deviation,
            "thesis_reading": self.thesis_reading,
            "reading_matches": self.reading_matches,
            "reading_source": self.reading_source,
        }


Figure = Callable[[Path], None]


def printed_half_unit(value: float) -> float:
    """Half a unit of the last printed digit of ``value`` (its shortest repr), plus round-off.

    ``0.0019`` -> 5e-5; ``2.6462e-04`` -> 5e-9; ``57.62`` -> 0.005.
    """
    exponent = Decimal(repr(float(value))).normalize().as_tuple().exponent
    return 0.5 * 10.0 ** int(exponent) * (1 + 1e-9)


@dataclass
class Reproduction:
    """A reproduced thesis result: cells, notes and figures to draw.

    Attributes
    ----------
    id : str
        The reproduction's ID (e.g. ``"table-2.1"``).
    title : str
        What it reproduces.
    cells : list of Cell
        The compared numbers.
    notes : list of str
        Remarks for the report.
    figures : dict of str to Figure
        Files to write beside the result by file name: figures (PNG, drawn into the
        report) and tables (CSV, linked).
    fitted : list of str
        Every parameter fitted to the thesis' own numbers that some cell of this result
        depends on, each a sentence naming it, its value and what it was fitted to; shown
        first wherever the result appears (text, Markdown report, JSON).
    """

    id: str
    title: str
    cells: list[Cell] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    figures: dict[str, Figure] = field(default_factory=dict)
    fitted: list[str] = field(default_factory=list)

    def add(self, row: str, column: str, published, computed, thesis_reading=None,
            scale=None, reading_source: str = "model") -> None:
        """Append a cell (values converted to float, None kept).

        Parameters
        ----------
        row, column : str
            Where the number sits in the thesis.
        published, computed : float or None
            The printed and the computed value, in the unit the thesis prints.
        thesis_reading : float, optional
            resvib's computation of the thesis' own reading, in the same unit.
        scale : float, optional
            The magnitude round-off in this cell is relative to (:attr:`Cell.scale`), in
            the same unit.
        reading_source : {"model", "printed"}
            What the reading is (:attr:`Cell.reading_source`).
        """
        def number(value):
            return None if value is None else float(value)

        self.cells.append(
            Cell(row, column, number(published), number(computed), number(thesis_reading),
                 number(scale), reading_source)
        )

    def __str__(self) -> str:
        lines = [f"{self.id}: {self.title}"]
        lines += [f"  fitted: {text}" for text in self.fitted]
        lines.append(
            f"  {'row':<22} {'column':<24} {'published':>12} {'computed':>12} {'dev':>9}")
        for cell in self.cells:
            dev = "" if cell.deviation is None else f"{100 * cell.deviation:+.2f}%"
            pub = "" if cell.published is None else f"{cell.published:.6g}"
            com = "" if cell.computed is None else f"{cell.computed:.6g}"
            line = f"  {cell.row:<22} {cell.column:<24} {pub:>12} {com:>12} {dev:>9}"
            if cell.thesis_reading is not None:
                what = ("the printed numbers' own arithmetic" if cell.reading_source ==
                        "printed" else "thesis' reading")
                line += f"   {what} {cell.thesis_reading:.6g}"
            lines.append(line)
        lines += [f"  note: {note}" for note in self.notes]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The ``resvib reproduce --json`` schema.

        Returns
        -------
        dict
            ``id``, ``title``, ``fitted`` (the parameters fitted to the thesis' numbers),
            ``cells`` (:meth:`Cell.to_dict`) and ``notes``.
        """
        return {
            "id": self.id,
            "title": self.title,
            "fitted": list(self.fitted),
            "cells": [cell.to_dict() for cell in self.cells],
            "notes": list(self.notes),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Reproduction:
        """The result back from its :meth:`to_dict` (as a report folder holds it).

        Parameters
        ----------
        data : dict
            ``id``, ``title``, ``cells`` and ``notes``.

        Returns
        -------
        Reproduction
            Without figures.
        """
        cells = [Cell(c["row"], c["column"], c["published"], c["computed"],
                      c.get("thesis_reading"),
                      reading_source=c.get("reading_source", "model")) for c in data["cells"]]
        return cls(data["id"], data["title"], cells, list(data.get("notes", ())),
                   fitted=list(data.get("fitted", ())))


_REGISTRY: dict[str, tuple[str, Callable[[], Reproduction]]] = {}


def register(identifier: str, title: str):
    """Decorator: register a reproduction function under ``identifier``.

    Parameters
    ----------
    identifier : str
        The reproduction's ID.
    title : str
        What it reproduces.

    Returns
    -------
    callable
        The decorator; it returns the decorated function unchanged.
    """

    def decorate(function: Callable[[Reproduction], None]):
        def build() -> Reproduction:
            result = Reproduction(identifier, title)
            function(result)
            return result

        _REGISTRY[identifier] = (title, build)
        return function

    return decorate


def ids() -> list[tuple[str, str]]:
    """(ID, title) of every registered reproduction, in thesis order (that of the imports
    in :mod:`resvib.thesis`).

    Returns
    -------
    list of (str, str)
    """
    return [(key, value[0]) for key, value in _REGISTRY.items()]


def check_id(identifier: str) -> str:
    """``identifier`` if it is registered.

    Parameters
    ----------
    identifier : str
        A reproduction ID.

    Returns
    -------
    str

    Raises
    ------
    ResvibError
        For an unknown ID (the message lists the known ones).
    """
    if identifier not in _REGISTRY:
        known = ", ".join(_REGISTRY)
        raise ResvibError(f"ID = {identifier!r}: unknown reproduction (known: {known}, all)")
    return identifier


def run(identifier: str) -> Reproduction:
    """Compute one reproduction.

    Parameters
    ----------
    identifier : str
        A registered ID (see :func:`ids`).

    Returns
    -------
    Reproduction

    Raises
    ------
    ResvibError
        For an unknown ID.
    """
    return _REGISTRY[check_id(identifier)][1]()


def run_many(identifiers: list[str], executor=None, figures: bool = True,
             progress: bool = True) -> list[Reproduction]:
    """Compute several reproductions, in order, here or on an executor's workers.

    Parameters
    ----------
    identifiers : list of str
        Registered IDs (see :func:`ids`).
    executor : concurrent.futures.Executor, optional
        Where each reproduction runs, one per task (None: here, one after the other);
        the cells are those of the serial run.
    figures : bool
        On an executor, draw every result's figures on its worker (they come back as
        the files' bytes, written by :func:`write_report`); without, they are dropped.
        Serially they stay drawn on demand.
    progress : bool
        A step line ``[k/n] ID`` per reproduction (before it starts, serially; when it
        has finished, on an executor).

    Returns
    -------
    list of Reproduction

    Raises
    ------
    ResvibError
        For an unknown ID (before any is computed).
    """
    from ..parallel import map_chunks

    for identifier in identifiers:
        check_id(identifier)
    function = run if executor is None else functools.partial(_run_drawn, figures)
    label = (lambda identifier: identifier) if progress and len(identifiers) > 1 else None
    return list(map_chunks(function, list(identifiers), executor=executor,
                           desc="reproductions", label=label))


@dataclass(frozen=True)
class _Drawn:
    """A figure drawn on a worker: its file's bytes, written where the report wants it."""

    content: bytes

    def __call__(self, path: Path) -> None:
        Path(path).write_bytes(self.content)


def _run_drawn(figures: bool, identifier: str) -> Reproduction:
    """:func:`run` with the figures drawn here into bytes (a result that pickles)."""
    rep = run(identifier)
    drawn = {}
    if figures:
        with tempfile.TemporaryDirectory(prefix="resvib-figures-") as folder:
            for name, draw in rep.figures.items():
                target = Path(folder) / name
                draw(target)
                drawn[name] = _Drawn(target.read_bytes())
    rep.figures = drawn
    return rep
