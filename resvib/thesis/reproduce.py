"""The reproduction mechanism: published thesis numbers beside computed ones.

Each reproduction is a function registered under an ID (``table-2.1``,
``eq-2.41``, ...). It returns a :class:`Reproduction` whose cells pair a
published value (a reference, never a result) with the value resvib computes,
and, where the thesis computed a different quantity by a slip, the thesis'
reading of it, labelled as such.
"""

from __future__ import annotations

import functools
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

from ..errors import ResvibError

__all__ = ["Cell", "Reproduction", "check_id", "register", "ids", "run", "run_many",
           "write_report", "summary"]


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
    """

    row: str
    column: str
    published: float | None
    computed: float | None
    thesis_reading: float | None = None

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
            The fields, ``deviation`` (dimensionless) and ``reading_matches``.
        """
        return {
            "row": self.row,
            "column": self.column,
            "published": self.published,
            "computed": self.computed,
            "deviation": self.deviation,
            "thesis_reading": self.thesis_reading,
            "reading_matches": self.reading_matches,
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
    """

    id: str
    title: str
    cells: list[Cell] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    figures: dict[str, Figure] = field(default_factory=dict)

    def add(self, row: str, column: str, published, computed, thesis_reading=None) -> None:
        """Append a cell (values converted to float, None kept).

        Parameters
        ----------
        row, column : str
            Where the number sits in the thesis.
        published, computed : float or None
            The printed and the computed value, in the unit the thesis prints.
        thesis_reading : float, optional
            resvib's computation of the thesis' own reading, in the same unit.
        """
        def number(value):
            return None if value is None else float(value)

        self.cells.append(
            Cell(row, column, number(published), number(computed), number(thesis_reading))
        )

    def __str__(self) -> str:
        lines = [f"{self.id}: {self.title}",
                 f"  {'row':<22} {'column':<24} {'published':>12} {'computed':>12} {'dev':>9}"]
        for cell in self.cells:
            dev = "" if cell.deviation is None else f"{100 * cell.deviation:+.2f}%"
            pub = "" if cell.published is None else f"{cell.published:.6g}"
            com = "" if cell.computed is None else f"{cell.computed:.6g}"
            line = f"  {cell.row:<22} {cell.column:<24} {pub:>12} {com:>12} {dev:>9}"
            if cell.thesis_reading is not None:
                line += f"   thesis' reading {cell.thesis_reading:.6g}"
            lines.append(line)
        lines += [f"  note: {note}" for note in self.notes]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The ``resvib reproduce --json`` schema.

        Returns
        -------
        dict
            ``id``, ``title``, ``cells`` (:meth:`Cell.to_dict`) and ``notes``.
        """
        return {
            "id": self.id,
            "title": self.title,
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
                      c.get("thesis_reading")) for c in data["cells"]]
        return cls(data["id"], data["title"], cells, list(data.get("notes", ())))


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


def _format(value: float | None) -> str:
    if value is None:
        return "–"
    if value == 0:
        return "0"
    return f"{value:.6g}"


def _markdown(rep: Reproduction, figure_files: list[str]) -> str:
    out = [f"# {rep.id}: {rep.title}\n\n"]
    readings = any(cell.thesis_reading is not None for cell in rep.cells)
    header = "| row | column | published | computed | deviation |"
    rule = "|---|---|---|---|---|"
    if readings:
        header += " thesis' reading | reading rounds to published |"
        rule += "---|---|"
    out += [header + "\n", rule + "\n"]
    for cell in rep.cells:
        dev = "–" if cell.deviation is None else f"{100 * cell.deviation:+.2f} %"
        line = (
            f"| {cell.row} | {cell.column} | {_format(cell.published)} | "
            f"{_format(cell.computed)} | {dev} |"
        )
        if readings:
            match = {None: "–", True: "yes", False: "**no**"}[cell.reading_matches]
            line += f" {_format(cell.thesis_reading)} | {match} |"
        out.append(line + "\n")
    if rep.notes:
        out.append("\nNotes:\n\n")
        out += [f"- {note}\n" for note in rep.notes]
    for name in figure_files:  # figures are drawn, other files (CSV tables) linked
        image = name.lower().endswith((".png", ".svg", ".jpg"))
        out.append(f"\n{'!' if image else ''}[{name}]({name})\n")
    return "".join(out)


def _csv(rep: Reproduction) -> str:
    from ..io import csv_text

    keys = ("row", "column", "published", "computed", "deviation", "thesis_reading",
            "reading_matches")
    return csv_text(keys, [[cell.to_dict()[k] for k in keys] for cell in rep.cells])


def summary(reproductions: list[Reproduction]) -> str:
    """A plain-text count of how much of the thesis is reproduced, per result.

    Parameters
    ----------
    reproductions : list of Reproduction

    Returns
    -------
    str
    """
    lines = [
        "computed vs published: cells within 0.5 %, 2 %, 10 %; thesis' reading vs published: "
        "cells that round to the printed value, and cells within 2 %",
        f"{'ID':<18} {'cells':>5} {'<=0.5%':>7} {'<=2%':>6} {'<=10%':>6} {'worst':>10} "
        f"{'reading':>9} {'read<=2%':>9}",
    ]
    for rep in reproductions:
        devs = [abs(c.deviation) for c in rep.cells if c.deviation is not None]
        worst = f"{100 * max(devs):.2f}%" if devs else "–"
        judged = [c for c in rep.cells if c.reading_matches is not None]
        reading = f"{sum(c.reading_matches for c in judged)}/{len(judged)}" if judged else "–"
        close = [c for c in judged if c.published and
                 abs(c.thesis_reading - c.published) <= 0.02 * abs(c.published)]
        near = f"{len(close)}/{len(judged)}" if judged else "–"
        lines.append(
            f"{rep.id:<18} {len(rep.cells):>5} {sum(d <= 0.005 for d in devs):>7} "
            f"{sum(d <= 0.02 for d in devs):>6} {sum(d <= 0.10 for d in devs):>6} {worst:>10} "
            f"{reading:>9} {near:>9}"
        )
    return "\n".join(lines)


_INDEX = "README.md"


def _index(reproductions: list[Reproduction]) -> str:
    order = {key: i for i, key in enumerate(_REGISTRY)}
    ordered = sorted(reproductions, key=lambda r: order.get(r.id, len(order)))
    index = ["# resvib reproduction report\n\n",
             "Published thesis values beside values computed by resvib. ",
             "Deviation = (computed - published)/|published|. `computed` is always the "
             "quantity the thesis names, computed the physically right way; where the "
             "thesis evidently computed something else (a single sample instead of an "
             "RMS, a different loop, a fitted setting), resvib's computation of that "
             "`thesis' reading` is shown beside it, and each result's notes say which "
             "cells match under which reading and why.\n\n```\n",
             summary(ordered), "\n```\n\n"]
    index += [f"- [{rep.id}]({rep.id}.md): {rep.title}\n" for rep in ordered]
    return "".join(index)


def _report_files(folder: Path) -> dict[str, tuple[Reproduction, list[str]]]:
    """The results a report folder holds: id -> (result, its files)."""
    held = {}
    for file in sorted(folder.glob("*.json")):
        try:
            data = json.loads(file.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not isinstance(data, dict) or not {"id", "title", "cells"} <= set(data):
            continue
        names = data.get("files") or [f.name for f in folder.iterdir()
                                      if f.name.startswith((f"{data['id']}.",
                                                            f"{data['id']}-"))]
        held[data["id"]] = (Reproduction.from_dict(data), list(names))
    return held


def write_report(reproductions: list[Reproduction], out_dir: str | Path) -> list[Path]:
    """Write Markdown, CSV and PNG files for each reproduction, and an index: all or nothing.

    Every file is written into a staging folder beside ``out_dir`` first. A new folder is
    then renamed into place in one step; into an existing one the files are renamed one
    by one with SIGINT and SIGTERM held back, the stale files of the recomputed results
    removed, and results already there and not recomputed are kept: the index is rebuilt
    from every result the folder then holds. A failure or an interruption before the
    renames leaves the previous report as it was.

    Parameters
    ----------
    reproductions : list of Reproduction
    out_dir : str or Path
        The report folder.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ResvibError
        If the folder cannot be written (naming it and the reason).
    """
    from ..files import check_folder, os_error, signals_held

    out = check_folder(out_dir, "out_dir")
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=out.parent))
    except OSError as exc:
        raise os_error(exc, out) from None
    try:
        held = _report_files(out) if out.is_dir() else {}
        fresh = {rep.id for rep in reproductions}
        new_files = []
        for rep in reproductions:
            files = []
            for name, draw in rep.figures.items():
                draw(staging / name)
                files.append(name)
            stem = rep.id
            (staging / f"{stem}.md").write_text(_markdown(rep, files), encoding="utf-8")
            (staging / f"{stem}.csv").write_text(_csv(rep), encoding="utf-8")
            record = rep.to_dict() | {"files": [f"{stem}.md", f"{stem}.csv", f"{stem}.json",
                                                *files]}
            (staging / f"{stem}.json").write_text(json.dumps(record, indent=2) + "\n",
                                                 encoding="utf-8")
            new_files += record["files"]
        kept = [rep for key, (rep, _) in held.items() if key not in fresh]
        (staging / _INDEX).write_text(_index(kept + list(reproductions)), encoding="utf-8")
        new_files.append(_INDEX)
        stale = {name for key, (_, names) in held.items() if key in fresh
                 for name in names} - set(new_files)
        with signals_held():
            if not out.exists():
                os.replace(staging, out)
            else:
                for name in new_files:
                    os.replace(staging / name, out / name)
                for name in stale:
                    (out / name).unlink(missing_ok=True)
    except OSError as exc:
        raise os_error(exc, out) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out / name for name in new_files]
