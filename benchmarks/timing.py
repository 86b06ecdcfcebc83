"""The one timer the benchmarks share, and the record that becomes ``results.json``."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

__all__ = ["PROCESS_ENVIRONMENT", "RESULTS", "best_of", "environment", "quiet_load", "record",
           "write_results"]

#: Every recorded figure, in the order measured (see :func:`record`).
RESULTS: list[dict] = []


#: The environment of a benchmark's child processes: one BLAS thread, and bytecode cached
#: as an installed package has it (``PYTHONDONTWRITEBYTECODE`` would compile every module
#: of an editable install from source at every start, which no installed copy does).
PROCESS_ENVIRONMENT = {key: value for key, value in os.environ.items()
                       if key != "PYTHONDONTWRITEBYTECODE"} | {"OPENBLAS_NUM_THREADS": "1",
                                                               "OMP_NUM_THREADS": "1"}


def best_of(function: Callable[[], object], repeat: int = 3) -> tuple[float, object]:
    """(best wall-clock time of ``repeat`` calls in s, the result of the last call)."""
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def quiet_load(limit: float = 0.5, timeout: float = 180.0) -> float:
    """Wait until the one-minute load average is at most ``limit`` (or ``timeout`` s have
    passed); the load average then, for the record beside a timing."""
    deadline = time.monotonic() + timeout
    while os.getloadavg()[0] > limit and time.monotonic() < deadline:
        time.sleep(2.0)
    return os.getloadavg()[0]


def record(section: str, name: str, **fields) -> None:
    """Keep one figure for ``results.json``: times in s, ratios, agreements, bounds."""
    RESULTS.append({"section": section, "name": name, **fields})


def environment() -> dict:
    """The machine, the versions and the threads the figures were measured with."""
    versions = {}
    for package in ("resvib", "numpy", "scipy", "control", "casadi", "openseespy", "ruckig"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False, cwd=Path(__file__).parent
                                ).stdout.strip() or None
    except OSError:
        commit = None
    cpu = platform.processor() or None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        from threadpoolctl import threadpool_info

        pools = [{k: p.get(k) for k in ("internal_api", "num_threads", "version")}
                 for p in threadpool_info()]
    except Exception:  # noqa: BLE001 - informative only
        pools = []
    return {
        "machine": {"platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(),
                    "python": platform.python_version()},
        "versions": versions, "commit": commit,
        "threads": {"OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
                    "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
                    "pools": pools},
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }


def write_results(path: Path) -> None:
    """Write the environment and every recorded figure to ``path`` (JSON)."""
    path.write_text(json.dumps({"environment": environment(), "results": RESULTS}, indent=1,
                               default=float) + "\n", encoding="utf-8")


def merge_section(path: Path, section: str) -> None:
    """Replace ``section``'s rows of the results file at ``path`` with the ones recorded in
    this run and keep the others (a benchmark run on its own); its environment is kept as
    ``<section>_environment``."""
    data = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {"results": []}
    data["results"] = [r for r in data.get("results", []) if r.get("section") != section] + [
        r for r in RESULTS if r.get("section") == section]
    data.setdefault("environment", environment())
    data[f"{section}_environment"] = environment()
    path.write_text(json.dumps(data, indent=1, default=float) + "\n", encoding="utf-8")
