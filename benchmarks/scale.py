"""Scale benchmarks (issue 14, item 4): a 10^7-case sweep streamed to CSV, and dask.

1. ``resvib sweep thesis-chain ... --vary t_dec=0.1:1.9:1e7 --csv FILE`` in a child
   process, serially and with ``--workers 2``: wall time, the peak resident memory of the
   command (``VmHWM`` of ``/proc/self/status``; ``ru_maxrss`` would keep the benchmark
   parent's peak across the exec) and of its largest worker process
   (``RUSAGE_CHILDREN``), and the SHA-256 of the file (the two must be equal); in
   :data:`ROUNDS` pairs, each run once the load average is at most 0.5, the speed-up the
   median of the pairs' (targets: serial >= 10^6 cases/s, two workers >= 1.6x).
2. The same 10^7 cases on a dask ``LocalCluster`` of two worker processes
   (:func:`resvib.design.sweep_to_file` with ``Client.get_executor()``): the file's
   SHA-256 must equal the serial one.
3. A 2-D design map (:func:`resvib.design.residual_map`, 1000 x 1000 cells of
   (t_acc, t_dec) at t_m = 2.25 s) serially and on the same cluster: equal bit for bit.

Run ``python -m benchmarks.scale`` (about fifteen minutes on two cores, most of it waiting for
the load to fall; it needs
``pip install "resvib[dask]"`` for 2 and 3, skipped with a note otherwise). On its own
it replaces its own rows of ``benchmarks/results.json`` and keeps the others.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .timing import PROCESS_ENVIRONMENT, best_of, merge_section, quiet_load, record

__all__ = ["main"]

CASES = 10_000_000
ARGS = ["sweep", "thesis-chain", "--distance", "0.05", "--profile", "[*,0,T,2]",
        "--quiet", "--json"]

_CHILD = """
import json, resource, sys, time
from resvib.cli import main
start = time.perf_counter()
status = main(sys.argv[1:])
wall = time.perf_counter() - start
own = resource.getrusage(resource.RUSAGE_SELF)
workers = resource.getrusage(resource.RUSAGE_CHILDREN)
# The peak of this process' own memory: VmHWM starts afresh at exec, while ru_maxrss keeps
# the high-water mark of the process that started us (preserved across execve).
peak = [line for line in open("/proc/self/status") if line.startswith("VmHWM")]
self_kb = int(peak[0].split()[1]) if peak else own.ru_maxrss
print(json.dumps({"status": status, "wall_s": wall, "self_kb": self_kb,
                  "children_kb": workers.ru_maxrss,
                  "self_cpu_s": own.ru_utime + own.ru_stime,
                  "children_cpu_s": workers.ru_utime + workers.ru_stime}), file=sys.stderr)
"""


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 24), b""):
            digest.update(block)
    return digest.hexdigest()


def _cli_sweep(folder: Path, workers: int | None, cases: int = CASES) -> dict:
    """The CLI sweep (10^7 cases) in a child process: its figures and the file's hash."""
    target = folder / f"sweep-{workers or 1}.csv"
    extra = [] if workers is None else ["--workers", str(workers)]
    done = subprocess.run([sys.executable, "-c", _CHILD, *ARGS, "--vary",
                           f"t_dec=0.1:1.9:{cases:.0e}", "--csv", str(target), *extra],
                          capture_output=True, text=True, check=False,
                          env=PROCESS_ENVIRONMENT | {"PYTHONPATH": str(Path(__file__).parents[1])})
    figures = json.loads(done.stderr.strip().splitlines()[-1])
    if figures["status"] != 0:
        raise RuntimeError(done.stderr)
    summary = json.loads(done.stdout)
    figures |= {"sha256": _sha256(target), "bytes": target.stat().st_size,
                "cases": summary["cases"], "chunks": summary["chunks"]}
    target.unlink()
    return figures


def _dask_sweep(folder: Path, environ: dict) -> tuple[float, float, str, int]:
    """The 10^7-case sweep here (serially) and on a two-process LocalCluster whose nanny
    starts the workers with ``environ`` (dask's ``distributed.nanny.pre-spawn-environ``),
    both timed in this process around :func:`~resvib.design.sweep_to_file` alone:
    (serial wall s, dask wall s, sha, cases)."""
    import dask
    from distributed import Client, LocalCluster

    from resvib.design import sweep_to_file
    from resvib.io import load_system
    from resvib.notation import Grid

    chain = load_system("thesis-chain")
    target = folder / "sweep-here.csv"
    start = time.perf_counter()
    sweep_to_file(chain, 0.05, "[*,0,T,2]", "t_dec", Grid(0.1, 1.9, CASES), target)
    here = time.perf_counter() - start
    target.unlink()
    quiet_load()
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}), LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True,
            dashboard_address=None) as cluster, Client(cluster) as client:
        target = folder / "sweep-dask.csv"
        start = time.perf_counter()
        streamed = sweep_to_file(chain, 0.05, "[*,0,T,2]", "t_dec", Grid(0.1, 1.9, CASES),
                                 target, executor=client.get_executor())
        wall = time.perf_counter() - start
        sha = _sha256(target)
        target.unlink()
    return here, wall, sha, streamed.cases


def _dask(folder: Path, serial_sha: str) -> None:
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError:
        print('note: dask.distributed is not installed (pip install "resvib[dask]"); the '
              "dask rows are skipped")
        return
    from resvib.design import ModalResidual, motion_setup, residual_map
    from resvib.io import load_system

    # dask's nanny starts every worker with MALLOC_TRIM_THRESHOLD_=65536: glibc then maps
    # every array above 128 kB afresh, so a chunk's arrays are new pages; resvib computes
    # each chunk with the heap kept and trims it after (resvib.parallel._heap_kept): both
    # environments are measured
    default = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
    untrimmed = {k: v for k, v in default.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    same = True
    for label, environ in (("dask's defaults", default),
                           ("without MALLOC_TRIM_THRESHOLD_", untrimmed)):
        # each cluster from a fresh process: a second LocalCluster in the same process
        # ran the same sweep 1.7x slower (18.1 s first, 30.7 s third), whatever its workers
        quiet_load()
        done = subprocess.run(
            [sys.executable, "-m", "benchmarks.scale", "--dask-child", str(folder),
             json.dumps(environ)], capture_output=True, text=True, check=True,
            cwd=Path(__file__).parent.parent, env=PROCESS_ENVIRONMENT)
        serial_wall, wall, sha, cases = json.loads(done.stdout.strip().splitlines()[-1])
        same = same and sha == serial_sha
        print(f"10^7-case sweep_to_file on a dask LocalCluster (2 processes, {label}): "
              f"{wall:.1f} s against {serial_wall:.1f} s serially in the same process, "
              f"{serial_wall / wall:.2f}x (target >= 1x "
              f"{'met' if wall <= serial_wall else 'NOT met'}), file "
              f"{'identical to' if sha == serial_sha else 'DIFFERENT from'} the serial one")
        record("scale", f"10^7-case sweep on a dask LocalCluster ({label})", cases=cases,
               workers=2, wall_s=wall, serial_wall_s=serial_wall,
               speedup_over_serial=serial_wall / wall, sha256=sha,
               identical_to_serial=sha == serial_sha,
               worker_environ={k: str(v) for k, v in environ.items()})
    chain = load_system("thesis-chain")
    engine = ModalResidual(motion_setup(chain), 0.05)
    axis = np.linspace(0.05, 2.2, 1000)
    start = time.perf_counter()
    serial_map = residual_map(engine, 2.25, axis, axis)
    serial_map_s = time.perf_counter() - start
    with dask.config.set({"distributed.nanny.pre-spawn-environ": untrimmed}), LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True,
            dashboard_address=None) as cluster, Client(cluster) as client:
        start = time.perf_counter()
        remote_map = residual_map(engine, 2.25, axis, axis, executor=client.get_executor())
        remote_map_s = time.perf_counter() - start
    equal = bool(np.array_equal(serial_map.rms_displacement, remote_map.rms_displacement,
                                equal_nan=True))
    cells = int(np.isfinite(serial_map.rms_displacement).sum())
    print(f"2-D design map 1000 x 1000 ({cells} cells inside t_m): serial {serial_map_s:.2f} s,"
          f" dask {remote_map_s:.2f} s, {'equal' if equal else 'DIFFERENT'} bit for bit")
    record("scale", "2-D design map (residual_map 1000 x 1000) on a dask LocalCluster",
           cells=cells, serial_s=serial_map_s, dask_s=remote_map_s, bitwise_equal=equal)
    if not (same and equal):
        raise AssertionError("dask results differ from the serial run")


ROUNDS = 5


def _bench_rows() -> None:
    """The CSV rows of a 20,000-case chunk (four columns): resvib.files.float_rows against
    ``repr`` (what the stream wrote before, and the text it must equal), with orjson's own
    formatting of the same numbers as the bound."""
    import orjson

    from resvib.files import float_rows

    rng = np.random.default_rng(0)
    n = 20_000
    columns = [np.linspace(0.1, 1.9, n), rng.uniform(0.0, 0.3, n),
               10.0 ** rng.uniform(-9.0, -4.0, n), rng.uniform(0.0, 1e-3, n)]
    table = np.column_stack(columns)
    quiet_load()

    def plain():  # the rows as a user writes them (and as the stream wrote them before)
        return "".join([f"{a!r},{b!r},{c!r},{d!r}\n" for a, b, c, d in
                        zip(*(c.tolist() for c in columns), strict=True)]).encode()

    t_repr, text = best_of(plain, 5)
    t_fast, fast = best_of(lambda: float_rows(columns), 20)
    t_bound, _ = best_of(lambda: orjson.dumps(table.ravel(),
                                              option=orjson.OPT_SERIALIZE_NUMPY), 20)
    same = fast == text
    print(f"CSV rows of a 20,000-case chunk: repr {t_repr * 1e3:.1f} ms, float_rows "
          f"{t_fast * 1e3:.1f} ms ({t_repr / t_fast:.1f}x, {t_fast / n * 1e6:.2f} us a row), "
          f"{'the same bytes' if same else 'DIFFERENT bytes'}; bound: orjson's own text "
          f"{t_bound * 1e3:.1f} ms ({t_fast / t_bound:.1f}x below float_rows)")
    record("scale", "CSV rows of a 20,000-case chunk (float_rows vs repr)", baseline_s=t_repr,
           candidate_s=t_fast, ratio=t_repr / t_fast, agreement={"identical bytes": same},
           bound={"orjson.dumps s": t_bound, "candidate / bound": t_fast / t_bound})
    if not same:
        raise AssertionError("float_rows differs from repr")


def _python_kernel(_) -> float:
    total = 0
    for i in range(6_000_000):
        total += i * i
    return float(total)


def _numpy_kernel(_) -> float:
    # the size of the engine's blocks: 4 x 4 complex numbers for each of 2048 cases
    x = np.linspace(0.0, 1.0, 16 * 2048).reshape(16, 2048) * (1.0 + 1.0j)
    total = 0.0
    for _ in range(600):
        total += float(np.exp(x).real.sum())
    return total


def _machine_scaling() -> dict[str, float]:
    """How much faster two processes do four equal tasks than one process here: a pure
    Python loop, and a NumPy kernel on arrays of the engine's block size (what the
    two-worker sweep can at best gain on this machine)."""
    from concurrent.futures import ProcessPoolExecutor

    out = {}
    for name, kernel in (("python", _python_kernel), ("numpy", _numpy_kernel)):
        quiet_load()
        start = time.perf_counter()
        [kernel(i) for i in range(4)]
        serial = time.perf_counter() - start
        with ProcessPoolExecutor(2) as pool:
            list(pool.map(kernel, range(2)))
            start = time.perf_counter()
            list(pool.map(kernel, range(4)))
            out[name] = serial / (time.perf_counter() - start)
    return out


def main() -> None:
    """Measure and print the scale figures (and record them for results.json).

    The serial and the two-worker sweep are measured in :data:`ROUNDS` pairs, each run
    started once the load average is at most 0.5 (:func:`benchmarks.timing.quiet_load`);
    the speed-up is the median of the pairs' ratios.
    """
    with tempfile.TemporaryDirectory(prefix="resvib-scale-") as name:
        folder = Path(name)
        _bench_rows()
        _cli_sweep(folder, 2, 200_000)  # the bytecode written, the files cached
        pairs = []
        for _ in range(ROUNDS):
            pair = []
            for workers in (None, 2):
                load = quiet_load()
                pair.append(_cli_sweep(folder, workers) | {"load": load})
            pairs.append(tuple(pair))
        ratios = [s["wall_s"] / p["wall_s"] for s, p in pairs]
        middle = sorted(range(ROUNDS), key=ratios.__getitem__)[ROUNDS // 2]
        serial, parallel = pairs[middle]
        for label, fig in (("serial", serial), ("--workers 2", parallel)):
            print(f"10^7-case sweep --csv ({label}): {fig['wall_s']:.1f} s "
                  f"({CASES / fig['wall_s'] / 1e6:.2f}e6 cases/s), peak RSS "
                  f"{fig['self_kb'] / 1024:.0f} MB (command), {fig['children_kb'] / 1024:.0f}"
                  f" MB (largest worker), {fig['bytes'] / 1e6:.0f} MB of CSV; CPU "
                  f"{fig['self_cpu_s']:.1f} s (command) + {fig['children_cpu_s']:.1f} s "
                  f"(workers); load average {fig['load']:.2f} on {os.cpu_count()} cores")
        same = all(s["sha256"] == p["sha256"] == serial["sha256"] for s, p in pairs)
        rate = CASES / serial["wall_s"]
        print(f"  the files are {'identical' if same else 'DIFFERENT'}; speed-up "
              f"{ratios[middle]:.2f}x (median of {ROUNDS} pairs: "
              f"{', '.join(f'{r:.2f}' for r in ratios)}); target >= 1.6x "
              f"{'met' if ratios[middle] >= 1.6 else 'NOT met'}; serial "
              f"{rate / 1e6:.2f}e6 cases/s, target >= 1e6 "
              f"{'met' if rate >= 1e6 else 'NOT met'}")
        for label, fig in (("serial", serial), ("workers 2", parallel)):
            record("scale", f"10^7-case sweep streamed to CSV ({label})",
                   cases=fig["cases"], chunks=fig["chunks"], wall_s=fig["wall_s"],
                   cases_per_s=CASES / fig["wall_s"],
                   peak_rss_mb=fig["self_kb"] / 1024,
                   largest_worker_rss_mb=fig["children_kb"] / 1024 if label != "serial"
                   else None, cpu_command_s=fig["self_cpu_s"],
                   cpu_workers_s=fig["children_cpu_s"], load_average=fig["load"],
                   csv_bytes=fig["bytes"], sha256=fig["sha256"])
        scaling = _machine_scaling()
        print(f"  this machine's two-process scaling of equal tasks: pure Python "
              f"{scaling['python']:.2f}x, NumPy on 2048-case blocks {scaling['numpy']:.2f}x")
        record("scale", "10^7-case sweep: workers 2 against serial",
               speedup=ratios[middle], speedups=ratios, identical_files=same,
               machine_scaling=scaling,
               target=">= 1.6x (paired, load <= 0.5); serial >= 1e6 cases/s")
        if not same:
            raise AssertionError("the parallel file differs from the serial one")
        _dask(folder, serial["sha256"])


if __name__ == "__main__":
    if sys.argv[1:2] == ["--dask-child"]:  # one dask sweep (_dask): (wall s, sha, cases)
        import distributed  # noqa: F401 - registers dask's distributed config

        print(json.dumps(_dask_sweep(Path(sys.argv[2]), json.loads(sys.argv[3]))))
    else:
        main()
        merge_section(Path(__file__).parent / "results.json", "scale")
