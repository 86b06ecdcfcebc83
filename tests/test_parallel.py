"""Scale past one machine: the chunked map, executors, streamed sweeps (issue 14, item 4).

Every parallel entry point must give the serial run's numbers bit for bit: checked with a
ProcessPoolExecutor(2) and, where dask is installed, a dask LocalCluster of two worker
processes. Each case is kept to a few seconds (CI has two cores).
"""

from __future__ import annotations

import dataclasses
import threading
import time
import tracemalloc
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from resvib import ResvibError, files
from resvib.cli import main
from resvib.cli import moves as cli_module
from resvib.control.placement import placement_sweep
from resvib.control.tuning import tune_pid
from resvib.design import (
    ModalResidual,
    frequency_map,
    motion_setup,
    residual_map,
    sweep,
    sweep_histories,
    sweep_to_file,
    sweeps,
)
from resvib.files import csv_text, float_rows
from resvib.io import load_system
from resvib.notation import Grid, parse_range_spec
from resvib.parallel import chunk_slices, executor, map_chunks, worker_count
from resvib.thesis import reproduce

CHAIN = "thesis-chain"
PROFILE = "[*,0,T,2]"


@pytest.fixture(scope="module")
def chain():
    return load_system(CHAIN)


@pytest.fixture(scope="module")
def pool():
    with ProcessPoolExecutor(2) as workers:
        yield workers


def _square(x):
    return x * x


def _slow_first(x):
    time.sleep(0.05 if x == 0 else 0.0)
    return x


def _fails_at_three(x):
    if x == 3:
        raise ResvibError("three")
    return x


# ------------------------------------------------------------------ the helper
def test_map_chunks_keeps_the_order_serially_and_on_executors():
    items = list(range(23))
    assert list(map_chunks(_square, items)) == [x * x for x in items]
    with ThreadPoolExecutor(3) as threads:
        assert list(map_chunks(_slow_first, items, executor=threads)) == items
        assert list(map_chunks(_square, iter(items), executor=threads, window=1)) == \
            [x * x for x in items]


def test_map_chunks_holds_at_most_a_window_of_chunks():
    taken, live, peak = [], [0], [0]
    lock = threading.Lock()

    def chunks():
        for i in range(40):
            taken.append(i)
            yield i

    def work(x):
        with lock:
            live[0] += 1
            peak[0] = max(peak[0], live[0])
        time.sleep(0.002)
        with lock:
            live[0] -= 1
        return x

    with ThreadPoolExecutor(4) as threads:
        results = map_chunks(work, chunks(), executor=threads, window=3)
        first = next(results)
        assert first == 0 and len(taken) <= 4  # three submitted, one more after the first
        assert list(results) == list(range(1, 40))
    assert peak[0] <= 3


def test_map_chunks_raises_the_first_error_and_refuses_non_executors():
    with pytest.raises(ResvibError, match="three"):
        list(map_chunks(_fails_at_three, range(10)))
    with ThreadPoolExecutor(2) as threads, pytest.raises(ResvibError, match="three"):
        list(map_chunks(_fails_at_three, range(10), executor=threads))
    with pytest.raises(ResvibError, match="executor = 4: must be None"):
        map_chunks(_square, [1], executor=4)
    assert chunk_slices(5, 2) == [slice(0, 2), slice(2, 4), slice(4, 5)]
    assert worker_count(None) == 1


def test_the_executor_options_name_the_option_the_value_and_the_rule(monkeypatch):
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ResvibError, match=rf"--workers = {bad!r}: must be a whole "):
            with executor(workers=bad):
                pass
    with pytest.raises(ResvibError, match="--workers and --scheduler: give one"):
        with executor(workers=2, scheduler="tcp://127.0.0.1:8786"):
            pass
    with executor(workers=1) as serial, executor() as none:
        assert serial is None and none is None
    pytest.importorskip("distributed")
    with pytest.raises(ResvibError, match="--scheduler = 'not an address': must be a "):
        with executor(scheduler="not an address"):
            pass
    import builtins

    real = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name.startswith(("distributed", "dask")):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(ResvibError, match=r'pip install "resvib\[dask\]"'):
        with executor(scheduler="tcp://127.0.0.1:8786"):
            pass


@pytest.mark.parametrize("argv", [["--workers", "0"], ["--workers", "-1"],
                                  ["--workers", "x"], ["--workers", "2", "--scheduler", "a:1"]])
def test_cli_rejects_bad_executor_options_in_one_line(capsys, argv):
    status = main(["sweep", CHAIN, "--distance", "0.05", "--profile", PROFILE, "--vary",
                   "t_dec=0.2:1:3", *argv])
    err = capsys.readouterr().err
    assert status == 2 and err.startswith("resvib: error: ") and err.count("\n") == 1
    assert "--workers" in err


# ------------------------------------------------------------------ grids
def test_a_grid_travels_to_a_worker_as_three_numbers():
    """Each streamed chunk pickles the Grid: its size and memory are those of three numbers,
    whatever the count (a ``__len__`` of ``count`` had tuple() preallocate that many slots:
    80 MB a chunk at 10^7 values, the two-worker slowdown)."""
    import pickle

    grid = Grid(0.1, 1.9, 10**8)
    tracemalloc.start()
    try:
        text = pickle.dumps(grid)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert pickle.loads(text) == grid and len(text) < 200
    assert peak < 100_000  # bytes; a slot per value would be 800 MB
    assert tuple(grid) == (0.1, 1.9, 10**8)


def test_grid_slices_are_linspace_bit_for_bit():
    rng = np.random.default_rng(4)
    for _ in range(300):
        lo, hi = rng.normal(size=2) * rng.choice([1e-3, 1.0, 1e3])
        n = int(rng.integers(1, 300))
        full = np.linspace(lo, hi, n)
        a = int(rng.integers(0, n + 1))
        b = int(rng.integers(a, n + 2))
        assert np.array_equal(Grid(lo, hi, n).values(), full)
        assert np.array_equal(Grid(lo, hi, n).values(a, b), full[a:b])
    name, grid = parse_range_spec("t_dec=0.1:2:1e7")
    assert name == "t_dec" and grid == Grid(0.1, 2.0, 10_000_000) and grid.count == 10**7
    with pytest.raises(ResvibError, match="N = '1.5' must be a whole number"):
        parse_range_spec("t_dec=0.1:2:1.5")


# ------------------------------------------------------------------ identical numbers
def test_sweeps_and_histories_on_processes_equal_the_serial_run(chain, pool):
    values = np.linspace(0.1, 1.9, 30_001)
    serial = sweep(chain, 0.05, PROFILE, "t_dec", values, chunk=4000)
    parallel = sweep(chain, 0.05, PROFILE, "t_dec", values, chunk=4000, executor=pool)
    assert np.array_equal(serial.rms_displacement, parallel.rms_displacement)
    assert np.array_equal(serial.rms_acceleration, parallel.rms_acceleration)
    default = sweep(chain, 0.05, PROFILE, "t_dec", values)
    np.testing.assert_allclose(default.rms_displacement, serial.rms_displacement, rtol=1e-12)
    times = np.linspace(0.0, 4.0, 201)
    a = sweep_histories(chain, 0.05, PROFILE, "t_dec", values[:200], times)
    b = sweep_histories(chain, 0.05, PROFILE, "t_dec", values[:200], times, executor=pool)
    assert np.array_equal(a, b)


def test_the_2d_design_map_on_processes_equals_the_serial_map(chain, pool):
    engine = ModalResidual(motion_setup(chain), 0.05)
    axis = np.linspace(0.05, 2.2, 90)
    serial = residual_map(engine, 2.25, axis, axis, chunk=1000)
    parallel = residual_map(engine, 2.25, axis, axis, chunk=1000, executor=pool)
    assert np.array_equal(serial.rms_displacement, parallel.rms_displacement, equal_nan=True)
    whole = residual_map(engine, 2.25, axis, axis)  # one chunk, as before the helper
    np.testing.assert_allclose(whole.rms_displacement, serial.rms_displacement, rtol=1e-12)


def test_placement_pose_map_tuning_and_reproductions_on_processes(pool):
    beam = dataclasses.replace(load_system("thesis-cantilever"), elements=9)
    positions = [0.03, 0.112, 0.2, 0.37, 0.504]
    one = placement_sweep(beam, (8.0, 0.5, 0.5), positions, gamma=0.0185, chunk=2)
    two = placement_sweep(beam, (8.0, 0.5, 0.5), positions, gamma=0.0185, chunk=2,
                          executor=pool)
    for key in ("settling_time", "rms", "peak", "spectral_radius"):
        assert np.array_equal(getattr(one, key), getattr(two, key), equal_nan=True)
    robot = load_system("thesis-robot")
    grid = {1: np.radians([-20.0, 0.0, 20.0]), 2: np.radians([0.0, 30.0])}
    pose = np.zeros(len(robot.joints))
    assert np.array_equal(frequency_map(robot, pose, grid, 2).frequencies_hz,
                          frequency_map(robot, pose, grid, 2, executor=pool).frequencies_hz)
    chain = load_system(CHAIN)
    small = {"horizon": 3.0, "starts": 1, "bounds": ((0, 2), (0.1, 5), (0, 1))}
    a = tune_pid(chain, **small)
    b = tune_pid(chain, **small, executor=pool)
    assert a.gains == b.gains and a.starts == b.starts
    ids = ["eq-2.41", "figure-2.7"]
    serial = reproduce.run_many(ids)
    parallel = reproduce.run_many(ids, pool)
    assert [r.to_dict() for r in serial] == [r.to_dict() for r in parallel]
    assert list(parallel[1].figures) == list(serial[1].figures)


# ------------------------------------------------------------------ streaming
def test_a_streamed_sweep_equals_the_in_memory_one_in_chunk_sized_memory(chain, tmp_path):
    grid = Grid(0.1, 1.9, 100_000)
    held = sweep(chain, 0.05, PROFILE, "t_dec", grid.values(), chunk=2000)
    streamed = sweep_to_file(chain, 0.05, PROFILE, "t_dec", grid, tmp_path / "s.csv",
                             chunk=2000)
    assert (tmp_path / "s.csv").read_text() == csv_text(*held.rows())
    assert streamed.cases == 100_000 and streamed.chunks == 50
    peaks = {}
    for cases in (10_000, 40_000):  # memory, where tracemalloc costs less time
        tracemalloc.start()
        sweep_to_file(chain, 0.05, PROFILE, "t_dec", Grid(0.1, 1.9, cases), tmp_path / "t.csv",
                      chunk=1000)
        peaks[cases] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    tracemalloc.start()
    sweep(chain, 0.05, PROFILE, "t_dec", Grid(0.1, 1.9, 40_000).values(), chunk=1000)
    peak_held = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    (tmp_path / "t.csv").unlink()
    best = int(np.argmin(held.rms_displacement))
    assert streamed.best_displacement == (held.values[best], held.rms_displacement[best])
    # chunk-sized: the streamed run holds one chunk (~2 kB a case) whatever the number of
    # cases; the in-memory run grows with them
    assert abs(peaks[40_000] - peaks[10_000]) < 0.1 * peaks[10_000]
    assert peaks[40_000] < 1000 * 3 * 1024 and peaks[40_000] < peak_held
    assert list(tmp_path.iterdir()) == [tmp_path / "s.csv"]


def test_a_streamed_sweep_on_processes_writes_the_same_file(chain, pool, tmp_path):
    grid = Grid(0.1, 1.9, 20_001)
    sweep_to_file(chain, 0.05, PROFILE, "t_dec", grid, tmp_path / "a.csv", chunk=3000)
    sweep_to_file(chain, 0.05, PROFILE, "t_dec", grid, tmp_path / "b.csv", chunk=3000,
                  executor=pool)
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    # the workers' spooled chunks are appended and gone, their folder with them
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]


def test_a_streamed_parquet_sweep_is_the_in_memory_table_serially_and_on_processes(
        chain, pool, tmp_path, monkeypatch):
    pq = pytest.importorskip("pyarrow.parquet")
    grid = Grid(0.1, 1.9, 20_001)
    held = sweep(chain, 0.05, PROFILE, "t_dec", grid.values(), chunk=3000)
    header, rows = held.rows()
    for name, where in (("a.parquet", None), ("b.parquet", pool)):
        streamed = sweep_to_file(chain, 0.05, PROFILE, "t_dec", grid, tmp_path / name,
                                 chunk=3000, executor=where)
        assert streamed.cases == 20_001 and streamed.chunks == 7
    first, second = (pq.read_table(tmp_path / name) for name in ("a.parquet", "b.parquet"))
    assert first.equals(second) and first.column_names == list(header)
    assert np.array_equal(np.column_stack([first.column(k).to_numpy() for k in header]),
                          np.array(rows, dtype=float))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.parquet", "b.parquet"]
    import builtins

    real = builtins.__import__

    def no_pyarrow(name, *args, **kwargs):
        if name.startswith("pyarrow"):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    with pytest.raises(ResvibError, match=r"path = '.*c.parquet': Parquet needs pyarrow "
                                          r'\(pip install "resvib\[parquet\]"\), or write CSV'):
        sweep_to_file(chain, 0.05, PROFILE, "t_dec", grid, tmp_path / "c.parquet")
    assert not (tmp_path / "c.parquet").exists()


def test_the_spool_of_an_interrupted_stream_on_processes_is_removed(chain, pool, tmp_path,
                                                                     monkeypatch):
    real, calls = sweeps._append, []

    def interrupted(target, path):
        calls.append(path)
        if len(calls) == 2:
            raise KeyboardInterrupt
        real(target, path)

    monkeypatch.setattr(sweeps, "_append", interrupted)
    (tmp_path / "old.csv").write_text("kept\n")
    with pytest.raises(KeyboardInterrupt):
        sweep_to_file(chain, 0.05, PROFILE, "t_dec", Grid(0.1, 1.9, 20_000),
                      tmp_path / "old.csv", chunk=2000, executor=pool)
    assert len(calls) == 2 and all(".resvib-spool-" in path for path in calls)
    # the workers still computing when the run stopped find no file to write: none is left
    list(pool.map(time.sleep, [0.3, 0.3]))  # both workers past the stopped run's chunks
    assert list(tmp_path.iterdir()) == [tmp_path / "old.csv"]
    assert (tmp_path / "old.csv").read_text() == "kept\n"


def test_a_spooled_chunk_is_appended_also_where_the_kernel_cannot_copy(tmp_path, monkeypatch):
    source, target = tmp_path / "chunk.csv", tmp_path / "out.csv"
    source.write_bytes(b"1.5,2.5\n" * 10_000)

    def refused(*args):
        raise OSError(18, "Invalid cross-device link")

    monkeypatch.setattr(sweeps.os, "copy_file_range", refused)
    with open(target, "wb") as stream:
        stream.write(b"x,y\n")
        stream.flush()
        sweeps._append(stream.fileno(), str(source))
    assert target.read_bytes() == b"x,y\n" + b"1.5,2.5\n" * 10_000 and not source.exists()


def test_chunks_on_a_trimming_worker_keep_the_heap_and_give_it_back(monkeypatch):
    """dask's workers run with MALLOC_TRIM_THRESHOLD_: each chunk is computed with glibc's
    thresholds raised, set back to the environment's and the heap trimmed after it."""
    from resvib import parallel

    calls = []

    class Libc:
        def mallopt(self, parameter, value):
            calls.append(("mallopt", parameter, value))

        def malloc_trim(self, pad):
            calls.append(("malloc_trim", pad))

    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    monkeypatch.delenv("MALLOC_MMAP_THRESHOLD_", raising=False)
    monkeypatch.setattr(parallel, "_glibc", Libc)
    with ThreadPoolExecutor(1) as threads:  # not a process pool: the chunks are wrapped
        assert list(map_chunks(_square, range(3), executor=threads)) == [0, 1, 4]
    kept = [("mallopt", -3, 32 * 2**20), ("mallopt", -1, 32 * 2**20)]
    given_back = [("mallopt", -1, 65536), ("mallopt", -3, 128 * 1024), ("malloc_trim", 0)]
    assert calls == (kept + given_back) * 3 and parallel._HEAP_USERS == [0]
    sent = []
    monkeypatch.setattr(parallel, "_parallel", lambda function, *rest: iter(sent.append(
        function) or ()))
    with ProcessPoolExecutor(1) as processes:  # resvib's own workers: the function as it is
        list(map_chunks(_square, range(3), executor=processes))
        list(map_chunks(_square, range(3), executor=ThreadPoolExecutor(1)))
    assert sent[0] is _square and isinstance(sent[1], parallel._HeapKept)
    calls.clear()
    monkeypatch.undo()
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")  # the real glibc, where it runs
    with ThreadPoolExecutor(2) as threads:
        assert list(map_chunks(_square, range(50), executor=threads)) == [
            x * x for x in range(50)]
    assert calls == [] and parallel._HEAP_USERS == [0]


def test_an_interrupted_stream_leaves_no_partial_file(chain, tmp_path, monkeypatch):
    real, calls = sweeps._stream_chunk, []

    def interrupted(context, values):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(context, values)

    monkeypatch.setattr(sweeps, "_stream_chunk", interrupted)
    (tmp_path / "old.csv").write_text("kept\n")
    with pytest.raises(KeyboardInterrupt):
        sweep_to_file(chain, 0.05, PROFILE, "t_dec", Grid(0.1, 1.9, 10_000),
                      tmp_path / "old.csv", chunk=1000)
    assert list(tmp_path.iterdir()) == [tmp_path / "old.csv"]
    assert (tmp_path / "old.csv").read_text() == "kept\n"


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1,
                max_size=60), st.integers(1, 5))
def test_the_fast_csv_rows_are_repr_for_any_float(numbers, width):
    """float_rows (orjson's digits put into repr's notation) is csv_text's text exactly."""
    numbers = numbers * width
    table = np.array(numbers, dtype=float).reshape(-1, width)
    text = csv_text(["x"] * width, table.tolist()).encode()
    assert float_rows(table.T) == text.split(b"\n", 1)[1]


def test_the_fast_csv_rows_at_the_notation_borders_and_when_they_cannot_serve(monkeypatch):
    pytest.importorskip("orjson")
    rng = np.random.default_rng(1)
    decades = 10.0 ** np.arange(-12, 18, dtype=float)
    numbers = np.concatenate([decades, np.nextafter(decades, 0), np.nextafter(decades, 1e300),
                              decades * rng.uniform(1, 10, decades.size), [0.0, -0.0, 5e-324],
                              10.0 ** rng.uniform(-320, 308, 5000)])
    numbers = np.concatenate([numbers, -numbers])[:, None]
    assert files._fast_rows_agree()
    assert files._fast_rows(numbers) == files._repr_rows(numbers)
    expected = "".join(f"{x!r}\n" for x in numbers[:, 0].tolist()).encode()
    assert float_rows([numbers[:, 0]]) == expected
    # NaN and infinity (orjson writes null): the chunk by repr
    special = [np.array([np.nan, np.inf]), np.array([1e-5, -np.inf])]
    assert float_rows(special) == b"nan,1e-05\ninf,-inf\n"
    # a notation the check does not accept: repr writes every chunk
    monkeypatch.setattr(files, "_fast_rows", lambda table: b"differs")
    assert not files._fast_rows_agree.__wrapped__()
    files._fast_rows_agree.cache_clear()
    try:
        assert float_rows([numbers[:, 0]]) == expected
    finally:
        monkeypatch.undo()
        files._fast_rows_agree.cache_clear()


def test_the_cli_streams_a_large_sweep_to_csv(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli_module, "STREAM_CASES", 100)
    base = ["sweep", CHAIN, "--distance", "0.05", "--profile", PROFILE,
            "--vary", "t_dec=0.2:1.5:1e3"]
    assert main([*base, "--csv", str(tmp_path / "s.csv"), "--workers", "2", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"cases": 1000' in out and '"file": ' in out
    monkeypatch.setattr(cli_module, "STREAM_CASES", 10**6)
    assert main([*base, "--csv", str(tmp_path / "m.csv")]) == 0
    assert (tmp_path / "s.csv").read_bytes() == (tmp_path / "m.csv").read_bytes()
    monkeypatch.setattr(cli_module, "STREAM_CASES", 100)
    status = main([*base, "--csv", str(tmp_path / "p.csv"), "--plot", str(tmp_path / "p.png")])
    assert status == 2 and "--plot: a sweep of 1000 cases" in capsys.readouterr().err
    assert not (tmp_path / "p.csv").exists()


# ------------------------------------------------------------------ dask
@pytest.fixture(scope="module")
def dask_executor():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client.get_executor()


def test_a_dask_cluster_gives_the_serial_numbers(chain, dask_executor, tmp_path):
    values = np.linspace(0.1, 1.9, 20_001)
    serial = sweep(chain, 0.05, PROFILE, "t_dec", values, chunk=3000)
    remote = sweep(chain, 0.05, PROFILE, "t_dec", values, chunk=3000, executor=dask_executor)
    assert np.array_equal(serial.rms_displacement, remote.rms_displacement)
    assert np.array_equal(serial.rms_acceleration, remote.rms_acceleration)
    engine = ModalResidual(motion_setup(chain), 0.05)
    axis = np.linspace(0.05, 2.2, 80)
    assert np.array_equal(residual_map(engine, 2.25, axis, axis, chunk=1000).rms_displacement,
                          residual_map(engine, 2.25, axis, axis, chunk=1000,
                                       executor=dask_executor).rms_displacement,
                          equal_nan=True)
    grid = Grid(0.1, 1.9, 20_001)
    sweep_to_file(chain, 0.05, PROFILE, "t_dec", grid, tmp_path / "d.csv", chunk=3000,
                  executor=dask_executor)
    assert (tmp_path / "d.csv").read_text() == csv_text(*serial.rows())
