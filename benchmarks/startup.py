"""Start-up benchmarks (issue 18): the ``resvib`` command as a whole process.

1. ``resvib --version`` against ``python -c "import numpy"``: the command starts in the
   time of the interpreter, without NumPy, SciPy or CasADi. Target: at most 1.5 x.
2. ``resvib move thesis-chain --distance 0.1 --profile "[*,0,2t1h,2]"`` (a closed-form
   move: read the model file, modal analysis, the closed-form residual, print) against
   ``python -c "import numpy, scipy.linalg"``, the least such a computation can import.
   Target: at most 2 x.

Every time is the best wall-clock time of ``REPEAT`` runs of a fresh process, the
baseline and the candidate run in turn (so that both see the same load), and the CPU time
(user + system) of the best run is printed too: on a loaded machine it is the steadier
figure. Bytecode is cached, as in an installed package (the first, untimed run of each
writes it). ``resvib`` is the console script beside the interpreter (the launcher, as a user
runs it), or the same launcher through ``python -c`` where there is none. Run
``python -m benchmarks.startup``.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

from .timing import PROCESS_ENVIRONMENT, record

__all__ = ["main"]

#: Fresh processes per figure (the best is kept).
REPEAT = 9

#: The processes' environment (one BLAS thread, bytecode cached as installed).
_ENVIRONMENT = PROCESS_ENVIRONMENT

_MOVE = ["move", "thesis-chain", "--distance", "0.1", "--profile", "[*,0,2t1h,2]"]


def _resvib() -> list[str]:
    script = Path(sys.executable).with_name("resvib")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from _resvib_launcher import main; "
            "sys.exit(main())"]


def _run(command: list[str]) -> tuple[float, float]:
    """(wall time, CPU time) of one process, s; it must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=_ENVIRONMENT)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _pair(baseline: list[str], candidate: list[str]) -> tuple[tuple[float, float], ...]:
    """Best (wall, CPU) of the baseline and of the candidate, run in turn, s."""
    for command in (baseline, candidate):  # warm the file cache (and the bytecode) first
        _run(command)
    runs: tuple[list, list] = ([], [])
    for _ in range(REPEAT):
        runs[0].append(_run(baseline))
        runs[1].append(_run(candidate))
    return tuple(min(r) for r in runs)


def _bench(name: str, baseline: tuple[str, list[str]], candidate: tuple[str, list[str]],
           target: float) -> None:
    (bname, bcommand), (cname, ccommand) = baseline, candidate
    (bwall, bcpu), (cwall, ccpu) = _pair(bcommand, ccommand)
    ratio = cwall / bwall
    print(f"{name} (target <= {target:g} x)\n"
          f"  baseline  {bname:<44} {bwall * 1e3:8.1f} ms (CPU {bcpu * 1e3:7.1f} ms)\n"
          f"  candidate {cname:<44} {cwall * 1e3:8.1f} ms (CPU {ccpu * 1e3:7.1f} ms)   "
          f"ratio {ratio:5.2f} x (CPU {ccpu / bcpu:5.2f} x), "
          f"{'met' if ratio <= target else 'MISSED'}")
    record("startup", name, baseline=bname, candidate=cname, baseline_s=bwall,
           candidate_s=cwall, baseline_cpu_s=bcpu, candidate_cpu_s=ccpu, ratio=ratio,
           target=target, met=ratio <= target, repeat=REPEAT)


def main() -> None:
    """Run the start-up benchmarks."""
    python = sys.executable
    _bench("resvib --version, whole process",
           ('python -c "import numpy"', [python, "-c", "import numpy"]),
           ("resvib --version", [*_resvib(), "--version"]), 1.5)
    _bench("closed-form move of the thesis chain, whole process",
           ('python -c "import numpy, scipy.linalg"',
            [python, "-c", "import numpy, scipy.linalg"]),
           ("resvib move thesis-chain ...", [*_resvib(), *_MOVE]), 2.0)


if __name__ == "__main__":
    main()
