"""The reproduction report: one Markdown table, CSV and JSON file per result, the figures,
an index, and the plain-text summary of how much of the thesis is reproduced.

Written all or nothing (:func:`write_report`); :mod:`resvib.thesis.reproduce` computes the results.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from .reproduce import Reproduction, ids

__all__ = ["summary", "write_report"]


def _format(value: float | None) -> str:
    if value is None:
        return "–"
    if value == 0:
        return "0"
    return f"{value:.6g}"


def _markdown(rep: Reproduction, figure_files: list[str]) -> str:
    out = [f"# {rep.id}: {rep.title}\n\n"]
    if rep.fitted:
        out.append("Fitted to the thesis' own numbers (every cell that depends on them says "
                   "so only here):\n\n")
        out += [f"- {text}\n" for text in rep.fitted]
        out.append("\n")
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
            source = " (printed arithmetic)" if (cell.reading_source == "printed" and
                                                 cell.thesis_reading is not None) else ""
            line += f" {_format(cell.thesis_reading)}{source} | {match} |"
        out.append(line + "\n")
    if rep.notes:
        out.append("\nNotes:\n\n")
        out += [f"- {note}\n" for note in rep.notes]
    for name in figure_files:  # figures are drawn, other files (CSV tables) linked
        image = name.lower().endswith((".png", ".svg", ".jpg"))
        out.append(f"\n{'!' if image else ''}[{name}]({name})\n")
    return "".join(out)


def _csv(rep: Reproduction) -> str:
    from ..files import csv_text

    keys = ("row", "column", "published", "computed", "deviation", "thesis_reading",
            "reading_matches", "reading_source")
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
        "computed vs published: cells within 0.5 %, 2 %, 10 %; thesis' reading (resvib's "
        "model computing what the thesis computed) vs published: cells that round to the "
        "printed value, and cells within 2 %; printed: cells where the thesis' own printed "
        "numbers, combined as it says, give its printed value (a check of the thesis, not a "
        "model match); fitted: parameters fitted to the thesis' numbers",
        f"{'ID':<18} {'cells':>5} {'<=0.5%':>7} {'<=2%':>6} {'<=10%':>6} {'worst':>10} "
        f"{'reading':>9} {'read<=2%':>9} {'printed':>8} {'fitted':>6}",
    ]
    for rep in reproductions:
        devs = [abs(c.deviation) for c in rep.cells if c.deviation is not None]
        worst = f"{100 * max(devs):.2f}%" if devs else "–"
        judged = [c for c in rep.cells if c.reading_matches is not None
                  and c.reading_source == "model"]
        reading = f"{sum(c.reading_matches for c in judged)}/{len(judged)}" if judged else "–"
        close = [c for c in judged if c.published and
                 abs(c.thesis_reading - c.published) <= 0.02 * abs(c.published)]
        near = f"{len(close)}/{len(judged)}" if judged else "–"
        arithmetic = [c for c in rep.cells if c.reading_matches is not None
                      and c.reading_source == "printed"]
        printed = (f"{sum(c.reading_matches for c in arithmetic)}/{len(arithmetic)}"
                   if arithmetic else "–")
        lines.append(
            f"{rep.id:<18} {len(rep.cells):>5} {sum(d <= 0.005 for d in devs):>7} "
            f"{sum(d <= 0.02 for d in devs):>6} {sum(d <= 0.10 for d in devs):>6} {worst:>10} "
            f"{reading:>9} {near:>9} {printed:>8} {len(rep.fitted) or '–':>6}"
        )
    return "\n".join(lines)


_INDEX = "README.md"


def _index(reproductions: list[Reproduction]) -> str:
    order = {key: i for i, (key, _) in enumerate(ids())}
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
