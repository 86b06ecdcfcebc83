"""Work in chunks, in this process or on an Executor: one helper for every parallel loop.

The library's long loops (sweeps, residual maps, placement sweeps, pose maps, the starts
of a multi-start tuning, ``reproduce all``) cut their cases into chunks of a fixed size
and hand a pure, picklable function and the chunks to :func:`map_chunks`. Without an
executor the chunks are computed here, one after the other; with any
:class:`concurrent.futures.Executor` (a ``ProcessPoolExecutor``, or dask.distributed's
``Client(...).get_executor()``) they are submitted to it, a bounded number at a time, and
the results come back in the order of the chunks. The chunk sizes never depend on the
executor, so a parallel run computes every case with the same operations on the same
batch as the serial run: the numbers are identical.

Memory stays bounded: at most ``window`` chunks are in flight or waiting for an earlier
one, so a caller that consumes the results as they come (a sweep streamed to a file)
holds a few chunks, not the whole run. Progress is one step of the bar of
:mod:`resvib.progress` per finished chunk.

:func:`executor` builds the executor of the command line's ``--workers N`` and
``--scheduler ADDRESS``. A leaf room beside :mod:`resvib.progress`.
"""

from __future__ import annotations

import concurrent.futures as _cf
import contextlib
import os
import re
import signal
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from .errors import ResvibError
from .progress import announce, track

__all__ = ["DASK_HINT", "WORKERS_PER_CPU", "check_executor", "check_scheduler", "checkpoint",
           "chunk_slices", "deferred", "executor", "interruptible", "map_chunks", "max_workers",
           "stop_requested", "worker_count"]

T = TypeVar("T")
R = TypeVar("R")

#: How to get dask, named by every error that needs it.
DASK_HINT = 'pip install "resvib[dask]"'


def chunk_slices(count: int, size: int) -> list[slice]:
    """``count`` items cut into consecutive slices of ``size`` (the last one shorter).

    Parameters
    ----------
    count : int
        Number of items (>= 0).
    size : int
        Items per chunk (>= 1).

    Returns
    -------
    list of slice

    Examples
    --------
    >>> chunk_slices(5, 2)
    [slice(0, 2, None), slice(2, 4, None), slice(4, 5, None)]
    """
    size = max(1, int(size))
    return [slice(lo, min(lo + size, count)) for lo in range(0, int(count), size)]


def check_executor(executor) -> None:
    """Refuse anything that is neither None nor an Executor-like object (has ``submit``).

    Parameters
    ----------
    executor : concurrent.futures.Executor or None

    Raises
    ------
    ResvibError
        Naming the argument and the rule.
    """
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise ResvibError(f"executor = {executor!r}: must be None (serial) or a "
                          "concurrent.futures.Executor (ProcessPoolExecutor, or a dask "
                          "Client's get_executor())")


def worker_count(executor) -> int:
    """How many chunks the executor computes at once (1 without one).

    Parameters
    ----------
    executor : concurrent.futures.Executor or None

    Returns
    -------
    int
        ``max_workers`` of a pool, the threads of a dask cluster, else the CPU count.
    """
    if executor is None:
        return 1
    count = getattr(executor, "_max_workers", None)
    client = getattr(executor, "_client", None)
    if count is None and client is not None:
        with contextlib.suppress(Exception):
            count = sum(client.nthreads().values())
    return max(1, int(count or os.cpu_count() or 1))


def map_chunks(function: Callable[[T], R], chunks: Iterable[T], *, executor=None,
               total: int | None = None, desc: str = "chunks",
               window: int | None = None,
               label: Callable[[T], str] | None = None) -> Iterator[R]:
    """``function(chunk)`` for every chunk, in chunk order, serially or on ``executor``.

    Parameters
    ----------
    function : callable
        A pure function of one chunk; with an executor it and the chunks must pickle (a
        module-level function, or a :func:`functools.partial` of one).
    chunks : iterable
        The work items (consumed lazily: at most ``window`` ahead of the results).
    executor : concurrent.futures.Executor, optional
        Where to compute; None computes here, one chunk after the other.
    total : int, optional
        Number of chunks, for the bar (default ``len(chunks)`` where it has one).
    desc : str
        What the bar counts.
    window : int, optional
        Chunks in flight or finished and waiting for an earlier one, at most (default
        twice :func:`worker_count`): the memory bound of a streamed run.
    label : callable, optional
        Names a chunk on a step line ``[k/total] name`` of :func:`resvib.progress.announce`
        (serial: before it starts; on an executor: when it has finished).

    Returns
    -------
    iterator
        The results, in the order of ``chunks``.

    Raises
    ------
    ResvibError
        For an executor that is not one; any error of ``function`` is raised as it is,
        after the chunks still queued are cancelled.
    """
    check_executor(executor)
    if total is None and hasattr(chunks, "__len__"):
        total = len(chunks)  # type: ignore[arg-type]
    if executor is None:
        return _serial(function, chunks, total, desc, label)
    width = max(1, int(window) if window is not None else 2 * worker_count(executor))
    if not isinstance(executor, _cf.ProcessPoolExecutor):  # dask's workers trim the heap
        function = _HeapKept(function)
    return _parallel(function, chunks, executor, total, desc, width, label)


def _serial(function, chunks, total, desc, label) -> Iterator:
    for step, chunk in enumerate(track(chunks, total=total, desc=desc), start=1):
        if label is not None:
            announce(step, total or step, label(chunk))
        yield function(chunk)


def _parallel(function, chunks, executor, total, desc, width, label) -> Iterator:
    source = enumerate(chunks)
    pending: dict[_cf.Future, tuple[int, Any]] = {}
    finished: dict[int, Any] = {}
    state = {"next": 0, "exhausted": False, "done": 0}

    def fill() -> None:
        # a pool forks its workers inside submit(): a signal raised there lands in the
        # fork's hooks, which print and drop it (the run went on, or exited 0), so it is
        # only remembered there and raised after
        with interruptible():
            with deferred():
                while not state["exhausted"] and len(pending) + len(finished) < width:
                    try:
                        index, chunk = next(source)
                    except StopIteration:
                        state["exhausted"] = True
                        break
                    pending[executor.submit(function, chunk)] = (index, chunk)
            checkpoint()

    def completions() -> Iterator[None]:
        fill()
        while pending:
            # the futures' locks are taken and given back in Python code: a signal raised
            # between two of them left one taken, and the pool's manager thread (which
            # sets the results) waited for it for ever; here it is remembered, raised after
            with interruptible():
                with deferred():
                    done, _ = _cf.wait(list(pending), timeout=_POLL,
                                       return_when=_cf.FIRST_COMPLETED)
                checkpoint()
            if not done:
                _check_workers(executor)
            for future in done:
                index, chunk = pending.pop(future)
                finished[index] = future.result()
                state["done"] += 1
                if label is not None:
                    announce(state["done"], total or state["done"], label(chunk))
                yield None

    try:
        for _ in track(completions(), total=total, desc=desc):
            while state["next"] in finished:
                yield finished.pop(state["next"])
                state["next"] += 1
            fill()
    finally:
        for future in pending:
            future.cancel()


#: glibc's mallopt parameters (malloc.h) and the heap kept while a chunk is computed.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_HEAP_KEPT = 32 * 2**20
_HEAP_LOCK = threading.Lock()
_HEAP_USERS = [0]


def _glibc(trimming: bool = True):
    """glibc (ctypes) where this process runs on it (with ``trimming``: and its environment
    sets ``MALLOC_TRIM_THRESHOLD_``), else None."""
    if trimming and "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        return None
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt, libc.malloc_trim  # noqa: B018 - both exist on glibc
    except (OSError, AttributeError):
        return None
    return libc


@contextlib.contextmanager
def _heap_kept():
    """glibc's usual heap while a chunk is computed on a worker that trims it, the
    environment's thresholds and a ``malloc_trim`` after.

    dask's nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (so that freed
    memory goes back to the system at once); that also fixes glibc's mmap threshold at
    128 kB, so every array of a chunk is a fresh mapping whose pages fault in: measured on
    a 10^7-case sweep, 24.9 s on a two-worker LocalCluster against 8.1 s without the
    variable. Here the thresholds are raised to 32 MB for the chunk (its arrays reuse the
    heap), then set back to the environment's values and the heap trimmed, as the
    variable intends.
    """
    libc = _glibc()
    if libc is None:
        yield
        return
    with _HEAP_LOCK:
        _HEAP_USERS[0] += 1
        if _HEAP_USERS[0] == 1:
            libc.mallopt(_M_MMAP_THRESHOLD, _HEAP_KEPT)
            libc.mallopt(_M_TRIM_THRESHOLD, _HEAP_KEPT)
    try:
        yield
    finally:
        with _HEAP_LOCK:
            _HEAP_USERS[0] -= 1
            if _HEAP_USERS[0] == 0:
                with contextlib.suppress(ValueError):
                    libc.mallopt(_M_TRIM_THRESHOLD, int(os.environ["MALLOC_TRIM_THRESHOLD_"]))
                    libc.mallopt(_M_MMAP_THRESHOLD,
                                 int(os.environ.get("MALLOC_MMAP_THRESHOLD_", 128 * 1024)))
                libc.malloc_trim(0)


class _HeapKept:
    """``function`` computed inside :func:`_heap_kept` (picklable: sent to the workers)."""

    def __init__(self, function: Callable):
        self.function = function

    def __call__(self, chunk):
        with _heap_kept():
            return self.function(chunk)


def _limit_threads() -> None:
    """Worker initialiser: one BLAS/OpenMP thread per worker process (no oversubscription),
    the signals left to the parent, and glibc's heap kept.

    A Ctrl-C reaches the whole process group: a worker ignores SIGINT (the parent stops
    the run and ends the workers, so no worker prints a traceback), and takes SIGTERM
    with the system's default action (it ends at once, also when forked from a parent
    whose handler raises in Python). The worker's mmap and trim thresholds are 32 and 64 MB
    for its life: with glibc's own (adaptive) ones, a forked worker of a 10^7-case sweep
    mapped its chunks' arrays afresh, 873,000 page faults and 2.9 s of system time against
    82,000 and 0.5 s serially (5.6 s with two workers against 6.9 s serially; 4.3-4.8 s
    with these thresholds, 34,000 page faults).
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    libc = _glibc(trimming=False)
    if libc is not None:
        libc.mallopt(_M_MMAP_THRESHOLD, _HEAP_KEPT)
        libc.mallopt(_M_TRIM_THRESHOLD, 2 * _HEAP_KEPT)
    with contextlib.suppress(Exception):
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)


#: Seconds between two looks at a pool's workers while no chunk finishes.
_POLL = 0.2


def _check_workers(pool) -> None:
    """Raise BrokenProcessPool, the workers ended, if one of a process pool's workers died.

    A worker killed while it sends its result (by the system's out-of-memory killer, or
    ended with the run) leaves the pool's result pipe in the middle of a message: the
    pool's manager thread waits for the rest for ever and never marks the chunks broken,
    and the run hung. No other executor is looked at.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    dead = [p.exitcode for p in processes if p.exitcode not in (None, 0)]
    if dead:
        from concurrent.futures.process import BrokenProcessPool

        _end_workers(pool)
        raise BrokenProcessPool(f"a worker process died (exit code {dead[0]}) and its "
                                "chunk is lost")


def _end_workers(pool: _cf.ProcessPoolExecutor) -> None:
    """Terminate a pool's worker processes now (SIGTERM, then SIGKILL after 1 s), and
    release the pool's manager thread.

    ``shutdown`` alone waits for the chunks that are running (a reproduction can take
    minutes): a stopped command must end within a second, its workers with it. A worker
    ended while it sent its result leaves half a message in the result pipe, which the
    manager thread would wait to complete for ever (and ``shutdown`` with it): this
    process's copy of the pipe's writing end is closed, the last one once the workers
    are gone, so that the manager reads the end of the file and stops.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(1.0)
            if process.is_alive():
                process.kill()
                process.join(1.0)
    with contextlib.suppress(Exception):
        pool._result_queue._writer.close()


#: Worker processes allowed per CPU this process may run on (more only queue up).
WORKERS_PER_CPU = 4

_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z][a-z0-9+.-]*)://)?(?P<host>\[[0-9a-fA-F:.]+\]|"
                      r"[^\s:/\[\]]+):(?P<port>\d{1,5})/?$")


def max_workers() -> tuple[int, str]:
    """The most worker processes ``--workers`` may start, and the limit that sets it.

    :data:`WORKERS_PER_CPU` per CPU the process may run on, and at most half the
    processes ``RLIMIT_NPROC`` (``ulimit -u``) still allows.

    Returns
    -------
    (int, str)
        The count and the limit's name.
    """
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    bound = (WORKERS_PER_CPU * cpus, f"{WORKERS_PER_CPU} per CPU, {cpus} CPUs")
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_NPROC)[0]
        if soft != resource.RLIM_INFINITY and soft // 2 < bound[0]:
            bound = (max(1, soft // 2), f"half the process limit RLIMIT_NPROC = {soft}; "
                     "ulimit -u")
    except (ImportError, OSError, ValueError):
        pass
    return bound


def check_scheduler(scheduler: str, option: str = "--scheduler") -> str:
    """A scheduler address as ``[scheme://]host:port`` (refused at once without a port).

    Parameters
    ----------
    scheduler : str
        As given.
    option : str
        How it is named in the message.

    Returns
    -------
    str
        The address, stripped.
    """
    text = str(scheduler).strip()
    match = _ADDRESS.match(text)
    if match is None or not 1 <= int(match["port"]) <= 65535:
        raise ResvibError(f"{option} = {scheduler!r}: must be a scheduler address "
                          "[tcp://]HOST:PORT with a port in 1..65535, such as "
                          "tcp://127.0.0.1:8786")
    return text


@contextlib.contextmanager
def executor(workers: int | None = None, scheduler: str | None = None,
             option_names: tuple[str, str] = ("--workers", "--scheduler")):
    """The executor of ``--workers N`` or ``--scheduler ADDRESS`` (None: serial).

    Parameters
    ----------
    workers : int, optional
        Worker processes of a :class:`concurrent.futures.ProcessPoolExecutor` (>= 1; 1 or
        None computes serially in this process).
    scheduler : str, optional
        Address of a dask.distributed scheduler (``tcp://host:8786``); the executor is
        its client's ``get_executor()``.
    option_names : (str, str)
        How the two are named in error messages.

    Yields
    ------
    concurrent.futures.Executor or None
        Shut down (the client closed) when the block ends.

    Raises
    ------
    ResvibError
        For both given, a worker count below 1, dask missing (naming
        ``pip install "resvib[dask]"``) or a scheduler that cannot be reached.
    """
    name_w, name_s = option_names
    if workers is not None and scheduler is not None:
        raise ResvibError(f"{name_w} and {name_s}: give one of them, not both (local "
                          "processes, or a dask scheduler's workers)")
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ResvibError(f"{name_w} = {workers!r}: must be a whole number >= 1 "
                              "(1 computes serially)")
        if workers == 1:
            yield None
            return
        bound, why = max_workers()
        if workers > bound:
            raise ResvibError(f"{name_w} = {workers}: at most {bound} worker processes "
                              f"({why}); more would only queue up")
        pool = _cf.ProcessPoolExecutor(workers, initializer=_limit_threads)
        try:
            yield pool
        except BaseException:  # an error, Ctrl-C or SIGTERM: the workers' chunks are void
            # the pool's manager thread fails on the ended workers (Python 3.11 marks the
            # cancelled chunks broken and raises): its traceback is noise, not news
            manager = getattr(pool, "_executor_manager_thread", None)
            hook = threading.excepthook

            def quiet(args) -> None:
                if args.thread is not manager:
                    hook(args)

            threading.excepthook = quiet
            try:
                _end_workers(pool)
                pool.shutdown(wait=True, cancel_futures=True)
            finally:
                threading.excepthook = hook
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    if scheduler is None:
        yield None
        return
    text = check_scheduler(scheduler, name_s)
    try:
        from distributed import Client
    except ImportError:
        raise ResvibError(f"{name_s}: needs dask.distributed ({DASK_HINT})") from None
    try:
        client = Client(text, timeout=10, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - dask raises OSError, TimeoutError, ValueError ...
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ResvibError(f"{name_s} = {scheduler!r}: no dask scheduler reachable there "
                          f"({reason}); give an address such as tcp://127.0.0.1:8786"
                          ) from None
    try:
        yield client.get_executor()
    finally:
        client.close()



#: The signals an :func:`interruptible` block has caught (numbers), and how deep the
#: blocks are nested (the outermost one installs and restores the handlers).
_caught: list[int] = []
_depth = [0]
_deferring = [0]


def stop_requested() -> bool:
    """Whether an :func:`interruptible` block has caught SIGINT or SIGTERM (for a solver's
    iteration callback, which stops the solver cleanly when it returns true).

    Returns
    -------
    bool
    """
    return bool(_caught)


@contextlib.contextmanager
def deferred():
    """Inside an :func:`interruptible` block: a signal here is only remembered, not raised.

    For a call into a C solver that checks Python's signals and would turn a raised
    KeyboardInterrupt into a warning of its own (CasADi prints one line per call); the
    solver's iteration callback asks :func:`stop_requested` and ends the solve, and
    :func:`checkpoint` after the call raises.

    Returns
    -------
    contextlib.AbstractContextManager
        The block (it yields nothing).
    """
    _deferring[0] += 1
    try:
        yield
    finally:
        _deferring[0] -= 1


def checkpoint() -> None:
    """Raise KeyboardInterrupt if an :func:`interruptible` block has caught a signal.

    Called after each call of a C solver that may have swallowed the interruption (a
    CasADi ``nlpsol``), so that a multi-start loop stops instead of going on to its next
    start.
    """
    if _caught:
        raise KeyboardInterrupt


@contextlib.contextmanager
def interruptible():
    """SIGINT and SIGTERM that reach through a C solver that swallows Python's exceptions.

    CasADi checks for signals inside ``nlpsol``/IPOPT (and its other functions) and turns
    the KeyboardInterrupt that Python's handler raises into an exception of its own,
    which it reports as a warning and a status (``NonIpopt_Exception_Thrown``): the
    interruption is lost, and a multi-start design goes on to its next start. Inside this
    block (a ``with`` or a decorator) a signal is remembered, and raised as
    KeyboardInterrupt except within :func:`deferred` (around the solver call, whose
    iteration callback asks :func:`stop_requested`); :func:`checkpoint`, called after each
    solver call, raises KeyboardInterrupt once one came; at the end of the block the
    handlers in force before are restored and the signal is raised again, so that the
    caller's own handler sees it (SIGTERM as resvib's ``Terminated`` on the command line,
    SIGINT as KeyboardInterrupt, the default action where there is no handler). An ignored
    signal stays ignored; outside the main thread (where signals are not delivered) it
    does nothing.

    Returns
    -------
    contextlib.AbstractContextManager
        The block (it yields nothing; usable as a decorator).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _depth[0]:  # inside another block: its handlers are in force
        _depth[0] += 1
        try:
            yield
        finally:
            _depth[0] -= 1
        return

    def remember(signum, frame):
        _caught.append(signum)
        if not _deferring[0]:
            raise KeyboardInterrupt

    # an ignored signal stays ignored (a pool worker leaves SIGINT to its parent)
    previous = {number: signal.signal(number, remember)
                for number in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(number) is not signal.SIG_IGN}
    _depth[0] = 1
    try:
        yield
    finally:
        _depth[0] = 0
        for number, handler in previous.items():
            signal.signal(number, handler if handler is not None else signal.SIG_DFL)
        if _caught:
            number = _caught[0]
            _caught.clear()
            signal.raise_signal(number)
