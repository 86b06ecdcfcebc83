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
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from .errors import ResvibError
from .progress import announce, track

__all__ = ["DASK_HINT", "WORKERS_PER_CPU", "check_executor", "check_scheduler", "chunk_slices",
           "executor", "map_chunks", "max_workers", "worker_count"]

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
        while not state["exhausted"] and len(pending) + len(finished) < width:
            try:
                index, chunk = next(source)
            except StopIteration:
                state["exhausted"] = True
                return
            pending[executor.submit(function, chunk)] = (index, chunk)

    def completions() -> Iterator[None]:
        fill()
        while pending:
            done, _ = _cf.wait(list(pending), return_when=_cf.FIRST_COMPLETED)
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


def _limit_threads() -> None:
    """Worker initialiser: one BLAS/OpenMP thread per worker process (no oversubscription)."""
    with contextlib.suppress(Exception):
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)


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
