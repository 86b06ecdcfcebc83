"""The golden copy of the reproductions: today's cell values, compared after every change.

``tests/golden/reproductions.json`` holds the numbers of every cell of ``resvib reproduce
all`` (not the notes: they carry wall-clock times), computed with one BLAS thread. The
architecture step (issue 9) and every later refactor must leave them unchanged; a
deliberate change of a result rewrites the file in its own commit that names the cells and
says why::

    .venv/bin/python -m tests.golden --write     # rewrite the golden copy
    .venv/bin/python -m tests.golden             # print the cells that moved
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from threadpoolctl import threadpool_limits

GOLDEN = Path(__file__).parent / "golden" / "reproductions.json"

#: Relative tolerance of a well-conditioned cell.
RTOL = 1e-9
#: Looser tolerances where a result amplifies round-off, keyed by reproduction ID or by
#: (ID, field), with the reason:
#: - the cantilever loops of section 2.5 run the full 84- and 504-element modal models,
#:   whose dense eigenvectors move by ~1e-9 between BLAS builds and thread counts; the loops
#:   that are unstable (the physical column) or barely stable (the thesis reading,
#:   rho ~ 0.9995) amplify that over 150 steps (measured 3e-9 between one and two threads);
#: - the steel link's thesis reading uses k fitted by least squares to Table 2.12: the
#:   minimum of a smooth misfit fixes k only to about sqrt(eps) ~ 1e-8 relative, so
#:   round-off in the misfit moves k and these cells by up to ~1e-7 (measured 7e-8);
#: - Table 2.12's computed reductions 100 (1 - on/off) of a few percent amplify the
#:   relative round-off of the RMS ratio by (1 - r)/r ~ 15, and the velocity-source loop's
#:   eigenvectors have condition numbers up to 5e5 (measured 1.6e-9 after an equivalent
#:   rewrite of the modal damping, phi^T C phi by columns instead of the full product);
#: - the robot's f1 on meshes of 12.5 mm and finer carries the round-off of an
#:   ill-conditioned K (cond ~ 1e12 at 12.5 mm: 1.6e-7 change from 25 mm is round-off).
LOOSE = {
    "robot-f1-map": 1e-7,
    "table-2.7": 1e-7,
    "table-2.8": 1e-7,
    "figure-2.25": 1e-7,
    "lc-sweep": 1e-7,
    ("table-2.12", "thesis_reading"): 1e-6,
    ("table-2.12", "computed"): 1e-8,
    **{(f"figure-2.{k}", "thesis_reading"): 1e-6 for k in (30, 31, 32, 33)},
}


def tolerance(identifier: str, name: str) -> float:
    """The relative tolerance of one field ("published", "computed", "thesis_reading")."""
    return LOOSE.get((identifier, name), LOOSE.get(identifier, RTOL))


def current_cells(ids: list[str] | None = None) -> dict[str, list[list]]:
    """The cells of the reproductions (all of them by default), with one BLAS thread."""
    from resvib.thesis import reproduce

    wanted = [i for i, _ in reproduce.ids()] if ids is None else ids
    out = {}
    with threadpool_limits(limits=1):
        for identifier in wanted:
            rep = reproduce.run(identifier)
            out[identifier] = [[c.row, c.column, c.published, c.computed, c.thesis_reading]
                               for c in rep.cells]
    return out


def load() -> dict[str, list[list]]:
    """The golden cells by reproduction ID."""
    return json.loads(GOLDEN.read_text(encoding="utf-8"))["results"]


def _close(a, b, rtol: float) -> bool:
    if a is None or b is None:
        return a is b
    if math.isinf(a) or math.isinf(b) or math.isnan(a) or math.isnan(b):
        return a == b or (math.isnan(a) and math.isnan(b))
    return abs(a - b) <= rtol * max(abs(a), abs(b)) or a == b


def differences(golden: dict, current: dict) -> list[str]:
    """One line per cell (or structure) that differs beyond its tolerance."""
    lines = []
    if list(golden) != list(current):
        lines.append(f"reproduction IDs or their order differ: golden {list(golden)}, now "
                     f"{list(current)}")
    for identifier in golden:
        if identifier not in current:
            continue
        old, new = golden[identifier], current[identifier]
        if [c[:2] for c in old] != [c[:2] for c in new]:
            lines.append(f"{identifier}: the rows/columns of the cells differ")
            continue
        for a, b in zip(old, new, strict=True):
            for k, name in ((2, "published"), (3, "computed"), (4, "thesis_reading")):
                if not _close(a[k], b[k], tolerance(identifier, name)):
                    lines.append(f"{identifier} | {a[0]} | {a[1]} | {name}: golden {a[k]!r}, "
                                 f"now {b[k]!r}")
    return lines


def write(cells: dict[str, list[list]], about: str) -> None:
    """Rewrite the golden file, one cell per line (readable diffs)."""
    lines = ["{", f' "about": {json.dumps(about)},', ' "results": {']
    ids = list(cells)
    for i, identifier in enumerate(ids):
        lines.append(f"  {json.dumps(identifier)}: [")
        rows = [json.dumps(c) for c in cells[identifier]]
        lines += [f"   {r}{',' if j < len(rows) - 1 else ''}" for j, r in enumerate(rows)]
        lines.append("  ]" + ("," if i < len(ids) - 1 else ""))
    lines += [" }", "}"]
    GOLDEN.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(argv: list[str]) -> int:
    current = current_cells()
    if "--write" in argv:
        about = json.loads(GOLDEN.read_text(encoding="utf-8"))["about"]
        write(current, about)
        print(f"wrote {GOLDEN}")
        return 0
    lines = differences(load(), current)
    print("\n".join(lines) or "every cell equals the golden copy")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
