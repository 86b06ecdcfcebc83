"""The golden copy of the reproductions: today's cell values, compared after every change,
each cell within a tolerance measured from its own round-off.

``tests/golden/reproductions.json`` holds the numbers of every cell of ``resvib reproduce
all`` (not the notes: they carry wall-clock times), computed with one BLAS thread, and for
every number its *spread*: the largest minus the smallest value over the round-off
environments of :mod:`tests.platforms` (OpenBLAS's default kernel and three others, and
NumPy with its SIMD dispatch lowered to the baseline), measured when the file was written.
A cell's tolerance follows its conditioning, not a round number:

    tolerance = max(SPREAD_FACTOR x spread,  RTOL_FLOOR x max(|value|, scale))

- the spread is what another machine's round-off does to this very number (another CPU,
  another NumPy: measured against the copy an Intel machine wrote, which failed the old
  1e-9 rule on an AMD one — docs/design.md, "Golden numbers on any machine"); ten times it
  is the default;
- the floor covers numbers whose spread happens to be zero here: RTOL_FLOOR relative to the
  value, or to the cell's declared :attr:`~resvib.thesis.reproduce.Cell.scale` where the
  value is not the magnitude its round-off follows — a difference of near-equal numbers
  (relative to its operands, which are cells of their own), a near-cancelled residual
  (relative to the un-cancelled one, its cancellation ratio being the amplification), or a
  number that is round-off by nature (an overshoot of 1e-11 %, relative to the whole step);
- where the libraries' versions move a cell more than the floor while its spread here is
  zero, :data:`VERSION_FLOORS` raises its floor to ten times the move measured against the
  oldest allowed releases (``make check-oldest``).

Every cell whose tolerance comes out looser than LOOSE_LIMIT of its value has its reason
written in :data:`REASONS` (a test checks that none is missing). A deliberate change of a
result rewrites the file in its own commit that names the cells and says why::

    .venv/bin/python -m tests.golden --write     # recompute, measure the spreads, rewrite
    .venv/bin/python -m tests.golden             # print the cells that moved

``--write`` runs the reproductions once per environment (two at a time, ~6 min).
"""

from __future__ import annotations

import functools
import json
import math
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from threadpoolctl import threadpool_limits

from . import platforms

GOLDEN = Path(__file__).parent / "golden" / "reproductions.json"
ROOT = Path(__file__).resolve().parents[1]

#: A cell's tolerance is this many times its spread over the round-off environments.
SPREAD_FACTOR = 10.0
#: The smallest tolerance, relative to the cell's value (or its declared scale): about
#: 4500 units in the last place, for numbers whose spread is zero on this machine.
RTOL_FLOOR = 1e-12
#: Relative floors above RTOL_FLOOR where the libraries' versions move a cell that the
#: round-off environments of one installation leave alone (its spread is zero here): ten
#: times the move measured between the newest releases and the oldest allowed set
#: (``make check-oldest``: NumPy 2.0.0, SciPy 1.13.0 against NumPy 2.4, SciPy 1.17), keyed
#: as :data:`REASONS`.
VERSION_FLOORS = {
    # 1.1e-12 relative: Newmark's sparse LU of the robot and the links over ~10^3 steps
    ("design-study", "Newmark RMS"): 1.1e-11,
}
#: Tolerances looser than this, relative to the value (or its declared scale), must have a
#: written reason.
LOOSE_LIMIT = 1e-9
#: The fields of a cell that are compared (published values are constants: compared exactly).
FIELDS = ((3, "computed"), (4, "thesis_reading"))

#: Why the cells with a loose tolerance (> LOOSE_LIMIT) are that sensitive to round-off,
#: keyed by reproduction ID or by (ID, text in the column name).
REASONS = {
    "design-study": "the designs come out of IPOPT (converged to 1e-12, so a design moves "
                    "with the round-off of the eigenvectors it starts from) and the "
                    "'vs closed form' columns are relative differences of two RMS values "
                    "that agree to 1e-3 ... 1e-9 (their operands are cells of their own)",
    "robot-f1-map": "the robot's f1 on meshes of 12.5 mm and finer carries the round-off of "
                    "an ill-conditioned K",
    "robot-sensitivity": "f1 of the 3-D frame carries the round-off of K's conditioning; "
                         "'f1 change' is a difference of near-equal frequencies (zero for "
                         "the variants f1 does not depend on), judged against f1 itself",
    "robot-pose-updated": "Newmark on the pose-updated robot re-factors 1001 ill-conditioned "
                          "matrices; the difference columns are differences of near-equal "
                          "RMS values",
    "table-4.4": "residuals of the robot cancel to a few percent at even multiples of t_1h",
    **{f"figure-4.{k}": "as table-4.4: the robot's residuals, time-stepped, and their ratios "
                        "at cancelling multiples of t_1h" for k in (9, 10, 11)},
    "table-2.7": "the cantilever loops run the full 84- and 504-element modal models, whose "
                 "dense eigenvectors move with the BLAS kernel; the unstable (physical) and "
                 "barely stable (thesis reading, rho ~ 0.9995) loops amplify that over 150 "
                 "steps",
    "table-2.8": "as table-2.7",
    "figure-2.25": "as table-2.7",
    "lc-sweep": "as table-2.7",
    ("table-2.12", "reduction"): "a reduction 100 (1 - on/off) of a few percent amplifies "
                                 "the RMS ratio's round-off by (1 - r)/r ~ 15, and the "
                                 "velocity-source loop's eigenvectors have condition numbers "
                                 "up to 5e5",
    "table-2.12": "the thesis reading uses a gain factor k fitted by least squares to the "
                  "table; the minimum of a smooth misfit fixes k only to ~sqrt(eps)",
    **{f"figure-2.{k}": "as table-2.12 (the same fitted gain factor)" for k in (30, 31, 32,
                                                                                33)},
    "section-2.4-tuning": "the tuned gains are minima of smooth costs (fixed to ~sqrt(eps)) "
                          "and the LQR overshoot is zero but for round-off (judged against "
                          "the whole step)",
    "eq-2.48": "the convergence orders are logarithms of ratios of discretisation errors "
               "that are 1e-9 of the frequencies on the finest meshes",
    ("table-2.4", "Newmark"): "the Newmark loop with gamma = 0 is marginally damped: 60 s of "
                              "steps amplify round-off",
    ("table-2.5", "Newmark"): "as table-2.4",
    **{f"figure-2.{k}": "as table-2.4 (the same Newmark loops), and the analytic step "
                        "response goes through python-control's companion realisation of a "
                        "degree-9 polynomial" for k in (15, 17, 18, 19, 20, 21)},
    **{f"table-3.{k}": "residuals at even multiples of t_1h cancel to ~1e-3 of the k = 1 "
                       "case, which amplifies the round-off of f1 and of the modes by that "
                       "ratio" for k in (4, 5, 6, 7, 8)},
}


def reason(identifier: str, column: str) -> str | None:
    """The written reason for a loose tolerance of a cell (None where there is none).

    Parameters
    ----------
    identifier : str
        The reproduction ID.
    column : str
        The cell's column.

    Returns
    -------
    str or None
    """
    for key, text in REASONS.items():
        if isinstance(key, tuple) and key[0] == identifier and key[1] in column:
            return text
    return REASONS.get(identifier)


@functools.cache
def reproduction(identifier: str):
    """One reproduction, computed once per process with one BLAS thread: shared by the
    golden comparison and the pins of ``tests/test_reproductions.py`` (read, never edit)."""
    from resvib.thesis import reproduce

    with threadpool_limits(limits=1):
        return reproduce.run(identifier)


def cells_of(rep) -> list[list]:
    """The cells of one reproduction as golden rows.

    Parameters
    ----------
    rep : Reproduction

    Returns
    -------
    list of list
        ``[row, column, published, computed, thesis_reading, scale, reading_source]`` per
        cell.
    """
    return [[c.row, c.column, c.published, c.computed, c.thesis_reading, c.scale,
             c.reading_source] for c in rep.cells]


def current_cells(ids: list[str] | None = None) -> dict[str, list[list]]:
    """The cells of the reproductions (all of them by default), with one BLAS thread."""
    from resvib.thesis import reproduce

    wanted = [i for i, _ in reproduce.ids()] if ids is None else ids
    return {identifier: cells_of(reproduction(identifier)) for identifier in wanted}


def load(path: Path = GOLDEN) -> dict:
    """The golden file: ``results`` (cells by reproduction ID), ``spread`` (per cell, the
    spread of its computed value and of its thesis reading) and ``environments``."""
    return json.loads(path.read_text(encoding="utf-8"))


def version_floor(identifier: str, column: str) -> float:
    """The relative floor of a cell: :data:`VERSION_FLOORS` where it names the cell, else
    :data:`RTOL_FLOOR`.

    Parameters
    ----------
    identifier : str
        The reproduction ID.
    column : str
        The cell's column.

    Returns
    -------
    float
    """
    for (key, fragment), floor in VERSION_FLOORS.items():
        if key == identifier and fragment in column:
            return max(floor, RTOL_FLOOR)
    return RTOL_FLOOR


def tolerance(value: float, spread: float | None, scale: float | None,
              floor: float = RTOL_FLOOR) -> float:
    """The absolute tolerance of one number (see the module docstring).

    Parameters
    ----------
    value : float
        The golden value.
    spread : float or None
        Its measured spread over the round-off environments (None: not measured).
    scale : float or None
        The cell's declared round-off scale (None: the value).
    floor : float
        The relative floor (:func:`version_floor`).

    Returns
    -------
    float
    """
    magnitude = max(abs(value), abs(scale) if scale is not None else 0.0)
    return max(SPREAD_FACTOR * (spread or 0.0), floor * magnitude)


def _close(a, b, tol: float) -> bool:
    if a is None or b is None:
        return a is b
    if math.isinf(a) or math.isinf(b) or math.isnan(a) or math.isnan(b):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b or abs(a - b) <= tol


def differences(golden: dict, current: dict[str, list[list]]) -> list[str]:
    """One line per cell (or structure) that differs beyond its tolerance.

    Parameters
    ----------
    golden : dict
        :func:`load`'s document.
    current : dict
        :func:`current_cells`' cells.

    Returns
    -------
    list of str
    """
    cells, spreads = golden["results"], golden["spread"]
    lines = []
    if list(cells) != list(current):
        lines.append(f"reproduction IDs or their order differ: golden {list(cells)}, now "
                     f"{list(current)}")
    for identifier in cells:
        if identifier not in current:
            continue
        old, new = cells[identifier], current[identifier]
        if [c[:2] for c in old] != [c[:2] for c in new]:
            lines.append(f"{identifier}: the rows/columns of the cells differ")
            continue
        if [c[5:] for c in old] != [c[5:] for c in new]:
            lines.append(f"{identifier}: the cells' scales or reading sources differ")
        for a, b, spread in zip(old, new, spreads[identifier], strict=True):
            if a[2] != b[2] and not (a[2] is not None and b[2] is not None
                                     and math.isnan(a[2]) and math.isnan(b[2])):
                lines.append(f"{identifier} | {a[0]} | {a[1]} | published: golden {a[2]!r}, "
                             f"now {b[2]!r}")
            for (k, name), s in zip(FIELDS, spread, strict=True):
                tol = None if a[k] is None else tolerance(a[k], s, a[5],
                                                           version_floor(identifier, a[1]))
                if not _close(a[k], b[k], tol or 0.0):
                    lines.append(f"{identifier} | {a[0]} | {a[1]} | {name}: golden {a[k]!r}, "
                                 f"now {b[k]!r} (tolerance {tol:.1e})" if tol is not None
                                 else f"{identifier} | {a[0]} | {a[1]} | {name}: golden "
                                      f"{a[k]!r}, now {b[k]!r}")
    return lines


def loose_without_reason(golden: dict) -> list[str]:
    """Cells whose tolerance exceeds LOOSE_LIMIT of their value and that have no written
    reason in :data:`REASONS`.

    Parameters
    ----------
    golden : dict
        :func:`load`'s document.

    Returns
    -------
    list of str
    """
    lines = []
    for identifier, rows in golden["results"].items():
        for cell, spread in zip(rows, golden["spread"][identifier], strict=True):
            for (k, name), s in zip(FIELDS, spread, strict=True):
                value = cell[k]
                if value is None or not math.isfinite(value):
                    continue
                tol = tolerance(value, s, cell[5], version_floor(identifier, cell[1]))
                magnitude = max(abs(value), abs(cell[5]) if cell[5] is not None else 0.0)
                if tol > LOOSE_LIMIT * magnitude and reason(identifier, cell[1]) is None:
                    lines.append(f"{identifier} | {cell[0]} | {cell[1]} | {name}: tolerance "
                                 f"{tol:.1e} on {value!r}")
    return lines


# ---------------------------------------------------------------- measuring the spread
def _dump(path: str) -> None:
    """Write this process's cells to ``path`` (run once per environment by :func:`measure`)."""
    Path(path).write_text(json.dumps(current_cells()), encoding="utf-8")


def _cells_in(label: str, extra: dict[str, str], folder: str) -> tuple[str, dict]:
    handle, out = tempfile.mkstemp(suffix=".json", dir=folder)
    os.close(handle)
    proc = subprocess.run([sys.executable, "-m", "tests.golden", "--dump", out], cwd=ROOT,
                          env=platforms.child_environment(extra), capture_output=True,
                          text=True)
    if proc.returncode:
        raise RuntimeError(f"{label}: {proc.stderr[-2000:]}")
    return label, json.loads(Path(out).read_text(encoding="utf-8"))


def measure() -> tuple[dict, dict, list[str]]:
    """The cells in the default environment, their spreads, and the environments' labels.

    Returns
    -------
    cells : dict
        Cells by reproduction ID (the default environment's values).
    spread : dict
        ``[spread of computed, spread of thesis_reading]`` per cell (None where absent).
    labels : list of str
    """
    envs = [("default", {})] + platforms.environments()
    with tempfile.TemporaryDirectory() as folder, ThreadPoolExecutor(2) as pool:
        runs = dict(pool.map(lambda e: _cells_in(*e, folder), envs))
    base = runs["default"]
    spread = {}
    for identifier, rows in base.items():
        spread[identifier] = []
        for j in range(len(rows)):
            pair = []
            for k, _ in FIELDS:
                values = [runs[label][identifier][j][k] for label, _ in envs]
                finite = [v for v in values if v is not None and math.isfinite(v)]
                pair.append(max(finite) - min(finite) if len(finite) == len(values) else None)
            spread[identifier].append(pair)
    return base, spread, [label for label, _ in envs]


def write(cells: dict, spread: dict, labels: list[str], about: str) -> None:
    """Rewrite the golden file, one cell per line (readable diffs).

    Parameters
    ----------
    cells, spread : dict
        As :func:`measure` returns them.
    labels : list of str
        The environments the spreads were measured over.
    about : str
        The file's description.
    """
    lines = ["{", f' "about": {json.dumps(about)},',
             f' "environments": {json.dumps(labels)},']
    for key, table in (("results", cells), ("spread", spread)):
        lines.append(f' "{key}": {{')
        ids = list(table)
        for i, identifier in enumerate(ids):
            lines.append(f"  {json.dumps(identifier)}: [")
            rows = [json.dumps(c) for c in table[identifier]]
            lines += [f"   {r}{',' if j < len(rows) - 1 else ''}" for j, r in enumerate(rows)]
            lines.append("  ]" + ("," if i < len(ids) - 1 else ""))
        lines.append(" }" + ("," if key == "results" else ""))
    lines.append("}")
    GOLDEN.write_text("\n".join(lines) + "\n", encoding="utf-8")


ABOUT = ("Every cell of `resvib reproduce all` with one BLAS thread, and its spread over the "
         "round-off environments; compared by tests/test_golden.py within tolerances "
         "measured from the spreads (tests/golden.py says how). Rewrite with "
         "`.venv/bin/python -m tests.golden --write` in a commit of its own that names the "
         "cells and says why.")


def main(argv: list[str]) -> int:
    if argv[:1] == ["--dump"]:
        _dump(argv[1])
        return 0
    if "--write" in argv:
        cells, spread, labels = measure()
        write(cells, spread, labels, ABOUT)
        print(f"wrote {GOLDEN} (spreads over {', '.join(labels)})")
        return 0
    lines = differences(load(), current_cells())
    print("\n".join(lines) or "every cell equals the golden copy")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
