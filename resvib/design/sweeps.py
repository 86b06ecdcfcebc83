"""Sweeps: the residual RMS against one profile time (a response spectrum, e.g. Figure
2.12), held in memory (:func:`sweep`), streamed to a file by the chunk
(:func:`sweep_to_file`), or as full output histories (:func:`sweep_histories`).

The residual RMS of many moves is computed by the engine's batched modal closed form
(:func:`~resvib.design.engine.trapezoid_rms`: no time stepping and no Python loop per
case), in chunks so that memory stays bounded for 10^5 cases and more, here or on an
executor's workers with the serial run's numbers. This room imports the motion, the
notation, the engine and the motion setup.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import functools
import math
import os
import shutil
import tempfile
import time as _time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..errors import ResvibError, check_count, check_memory, check_positive, check_time
from ..files import float_rows
from ..motion import MotionSetup, peak_velocity
from ..notation import profile_arrays
from ..parallel import chunk_slices, map_chunks, worker_count
from ..solvers.modal import ModalSolver
from ..text import column, fields, rate_unit
from .engine import CHUNK, drive, trapezoid_rms, unit_batch
from .setup import motion_setup

__all__ = ["StreamedSweep", "SweepResult", "sweep", "sweep_columns", "sweep_histories",
           "sweep_to_file"]


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Residual RMS for every value of one varied profile time.

    Attributes
    ----------
    parameter : str
        The varied time (t_acc, t_con, t_dec or t_move).
    values : ndarray
        Its values, s.
    times : dict of ndarray
        All four profile times of every case, s.
    v_max : ndarray
        Maximum velocity of every case (m/s or rad/s; of the first input where several
        move together).
    rms_displacement, rms_acceleration : ndarray
        Window RMS of (y - y_rest) and of y'' (output units: m or rad, and per s^2).
    notation : str
        The notation with ``T`` for the varied time.
    setup : MotionSetup or None
        What was moved.
    """

    parameter: str
    values: np.ndarray
    times: dict
    v_max: np.ndarray
    rms_displacement: np.ndarray
    rms_acceleration: np.ndarray
    notation: str = ""
    setup: MotionSetup | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """The ``resvib sweep --json`` schema.

        Returns
        -------
        dict
            ``parameter``, ``values`` (s), the four profile times of every case (s),
            ``v_max`` (m/s or rad/s) and both RMS lists (output units, and per s^2).
        """
        return {"parameter": self.parameter, "values": self.values.tolist(),
                **{key: np.asarray(self.times[key]).tolist()
                   for key in ("t_acc", "t_con", "t_dec", "t_move") if key in self.times},
                "v_max": self.v_max.tolist(),
                "rms_displacement": self.rms_displacement.tolist(),
                "rms_acceleration": self.rms_acceleration.tolist()}

    def rows(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the spectrum table: the varied time (s), v_max, both RMS.

        Returns
        -------
        header : list of str
            Column names with their units (:func:`sweep_columns`: ``t_dec_s``,
            ``v_max_m_s``, ``rms_displacement_m``, ``rms_acceleration_m_s2``).
        rows : list of list of float
            One row per case: the varied time (s), v_max (m/s or rad/s), RMS displacement
            (output units) and RMS acceleration (output units per s^2).
        """
        header = _header(self.parameter, self.setup)
        rows = [list(map(float, row)) for row in zip(
            self.values, self.v_max, self.rms_displacement, self.rms_acceleration,
            strict=True)]
        return header, rows

    def to_pandas(self):
        """The sweep as a pandas DataFrame: the columns of :meth:`rows` (pandas optional).

        Returns
        -------
        pandas.DataFrame
            One row a case: the varied time and the profile times (s), v_max and the
            RMS, each named with its unit.
        """
        from ..interop import data_frame

        return data_frame(*self.rows())

    def plot(self, ax=None, *, path=None, label: str | None = None):
        """RMS displacement and acceleration against the varied time on two axes.

        Parameters
        ----------
        ax : two matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        label : str, optional
            Legend label; default the notation.

        Returns
        -------
        The two axes.
        """
        from .. import plot

        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            _, axes = plot.plt.subplots(2, 1, figsize=(6.4, 6), sharex=True)
        axes[0].plot(self.values, self.rms_displacement, label=label or self.notation)
        axes[1].plot(self.values, self.rms_acceleration, label=label or self.notation)
        name, unit = self.output_label()
        axes[0].set_ylabel(f"residual RMS of {name} - rest ({unit})")
        axes[1].set_ylabel(f"residual RMS of {name}'' ({unit}/s²)")
        axes[1].set_xlabel(f"{self.parameter} (s)")
        return plot.finish(axes, path, created)

    def output_label(self) -> tuple[str, str]:
        """(name, unit) of the judged output, for axis labels (``("x4", "m")``).

        Returns
        -------
        (str, str)
            The output's name (``"output"`` without a setup) and unit (``m`` or ``rad``).
        """
        if self.setup is None:
            return "output", "m"
        return self.setup.output, self.setup.model.output_unit(self.setup.output) or "m"

    def __str__(self) -> str:
        _, rows = self.rows()
        names = [f"{name} ({unit.replace('^2', '²')})"
                 for name, unit in sweep_columns(self.parameter, self.setup)]
        lines = ["".join(f"{h:>24}" for h in names)]
        lines += ["".join(f"{v:>24.6g}" for v in row) for row in rows]
        return "\n".join(lines)


def sweep(system, travel, notation: str, parameter: str, values, t_res: float = 4.0,
          output: str | None = None, input: str | None = None, *,
          timing_frequency: float | None = None, modes: int = 20,
          executor=None, chunk: int = CHUNK) -> SweepResult:
    """Residual RMS versus one profile time (a response spectrum, e.g. Figure 2.12).

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`motion_setup`.
    travel : float or sequence of float
        Travel d0, m (or rad); one per input where the setup drives several.
    notation : str
        Thesis notation with ``T`` for the varied time, e.g. ``"[*,t1h,T,4]"``.
    parameter : {'t_acc', 't_con', 't_dec', 't_move'}
        The varied time.
    values : array_like, Grid or str
        Values of the varied time, s; or ``"START:STOP:N"`` with ends in s or as
        multiples of the setup's half periods (``"0.5t1h:4t1h:50"``,
        :func:`~resvib.notation.parse_grid`).
    t_res : float
        Residual window, s.
    output, input, timing_frequency, modes
        See :func:`motion_setup`.
    executor : concurrent.futures.Executor, optional
        Where the chunks of cases are computed (None: here); the numbers are those of
        the serial run (see :func:`resvib.parallel.map_chunks`).
    chunk : int
        Cases per chunk (>= 1): the batch of the closed form. The last digit of a case
        can depend on the batch it is computed in (BLAS kernels), so runs to be
        compared bit for bit use the same chunk.

    Returns
    -------
    SweepResult

    See Also
    --------
    sweep_to_file : the same sweep streamed to a file, for more cases than memory holds.
    """
    from ..notation import Grid

    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    values = _grid_values(values, setup)
    if isinstance(values, Grid):
        values = values.values()
    values = np.atleast_1d(np.asarray(values, dtype=float))
    # held per case: the value, four profile times, v_max and both RMS
    # measured about 1 kB a case with its table and JSON document (64 B in the arrays)
    check_memory(1024.0 * values.size, f"a sweep of {values.size} cases held in memory (its "
                 "table and JSON document; a --csv of more than 100000 cases is streamed)")
    if not np.all(np.isfinite(values)):
        raise ResvibError(f"values: the {parameter} values must be finite")
    t_res = check_positive("t_res", t_res)
    weights = setup.weights(travel)
    times = profile_arrays(notation, parameter, values, setup.half_periods)
    solver, row = drive(setup, weights)
    rms_d = np.empty(values.size)
    rms_a = np.empty(values.size)
    slices = chunk_slices(values.size, check_count("chunk", chunk))
    work = functools.partial(trapezoid_rms, solver, row, weights, t_res)
    chunks = ((times["t_acc"][sl], times["t_con"][sl], times["t_dec"][sl]) for sl in slices)
    for sl, (d, a) in zip(slices, map_chunks(work, chunks, executor=executor,
                                             total=len(slices), desc="cases (chunks)"),
                          strict=True):
        rms_d[sl], rms_a[sl] = d, a
    v_max = peak_velocity(next(iter(weights.values())), times["t_acc"], times["t_con"],
                          times["t_dec"])
    return SweepResult(parameter, values, times, v_max, rms_d, rms_a, notation, setup)


def _grid_values(values, setup: MotionSetup):
    """``values`` as given, or the :class:`~resvib.notation.Grid` of a ``"START:STOP:N"``
    text whose ends may be multiples of the setup's half periods."""
    if isinstance(values, str):
        from ..notation import parse_grid_spec

        return parse_grid_spec(values, "values", minimum=1,
                               half_periods=np.asarray(setup.half_periods, dtype=float))
    return values


def sweep_columns(parameter: str, setup: MotionSetup | None) -> list[tuple[str, str]]:
    """The quantities of a sweep's table and their units: (name, unit) per column.

    Parameters
    ----------
    parameter : str
        The varied time.
    setup : MotionSetup or None
        What is moved (its input's and output's units; None: m).

    Returns
    -------
    list of (str, str)
        The varied time (s), ``v_max`` (the input's unit per s: m/s, rad/s, N/s), and
        both RMS (the output's unit, and per s^2).
    """
    travel = "m" if setup is None else setup.input_unit
    out = "m" if setup is None else setup.model.output_unit(setup.output)
    return [(parameter, "s"), ("v_max", rate_unit(travel)), ("rms_displacement", out),
            ("rms_acceleration", rate_unit(out, 2))]


#: The columns of a sweep file, streamed or not (those of :meth:`SweepResult.rows`).
def _header(parameter: str, setup: MotionSetup | None) -> list[str]:
    return [column(name, unit) for name, unit in sweep_columns(parameter, setup)]


@dataclass(frozen=True)
class _Stream:
    """What every chunk of a streamed sweep needs (pickled to the workers)."""

    solver: ModalSolver
    row: np.ndarray
    weights: dict
    t_res: float
    notation: str
    parameter: str
    half_periods: np.ndarray
    form: str


class _Spooled(NamedTuple):
    """A chunk's CSV rows left by a local worker in a file of the spool folder: the parent
    appends it to the output in the kernel (``os.copy_file_range``) instead of receiving
    1.3 MB a chunk through the pool's pipe and writing it again. The parent creates the
    (empty) file before it sends the chunk, and the worker only opens it: once the parent
    has removed the folder (a failed or interrupted run) no worker can leave a file."""

    values: object
    path: str


def _stream_chunk(context: _Stream, values) -> tuple[object, float, float, float, float, int]:
    """One chunk of a streamed sweep: its rows (CSV bytes or columns) and the chunk's least
    RMS displacement and acceleration with the varied value where they occur."""
    spooled = values if isinstance(values, _Spooled) else None
    if spooled is not None:
        values = spooled.values
    if isinstance(values, tuple):  # (grid, lo, hi): the values computed here
        grid, lo, hi = values
        values = grid.values(lo, hi)
    times = profile_arrays(context.notation, context.parameter, values, context.half_periods)
    rms_d, rms_a = trapezoid_rms(context.solver, context.row, context.weights, context.t_res,
                                 (times["t_acc"], times["t_con"], times["t_dec"]))
    v_max = peak_velocity(next(iter(context.weights.values())), times["t_acc"],
                          times["t_con"], times["t_dec"])
    columns = (values, v_max, rms_d, rms_a)
    if context.form == "csv":
        rows = float_rows(columns)
        if spooled is not None:
            with open(spooled.path, "r+b") as stream:  # never created here
                stream.write(rows)
            rows = _Spooled(None, spooled.path)
    else:
        rows = columns
    i, j = _nanargmin(rms_d), _nanargmin(rms_a)
    return (rows, float(values[i]), float(rms_d[i]), float(values[j]), float(rms_a[j]),
            int(values.size))


def _nanargmin(values: np.ndarray) -> int:
    return 0 if np.all(np.isnan(values)) else int(np.nanargmin(values))


@dataclass(frozen=True)
class StreamedSweep:
    """A sweep written to a file by the chunk: where it went and its best cases.

    Attributes
    ----------
    path : str
        The file written (CSV or Parquet), the columns of :meth:`SweepResult.rows`.
    parameter : str
        The varied time.
    cases : int
        Rows written.
    chunks : int
        Chunks computed (each one step of the progress bar).
    best_displacement, best_acceleration : tuple of float
        (value of the varied time (s), least RMS displacement (output units)) and the same
        for the RMS acceleration (output units per s^2).
    seconds : float
        Wall time, s.
    """

    path: str
    parameter: str
    cases: int
    chunks: int
    best_displacement: tuple[float, float]
    best_acceleration: tuple[float, float]
    seconds: float

    def to_dict(self, timings: bool = False) -> dict:
        """The ``resvib sweep --csv FILE --stream --json`` schema.

        Parameters
        ----------
        timings : bool, optional
            Add ``seconds``, the wall-clock time of the sweep (s); without it the document
            is the same bytes on every run.

        Returns
        -------
        dict
            ``file``, ``parameter``, ``cases``, ``chunks``, the best cases (s and output
            units), and ``seconds`` (s) with ``timings``.
        """
        return {"file": self.path, "parameter": self.parameter, "cases": self.cases,
                "chunks": self.chunks,
                "best_displacement": {self.parameter: self.best_displacement[0],
                                      "rms_displacement": self.best_displacement[1]},
                "best_acceleration": {self.parameter: self.best_acceleration[0],
                                      "rms_acceleration": self.best_acceleration[1]},
                } | ({"seconds": self.seconds} if timings else {})

    def __str__(self) -> str:
        p = self.parameter
        return (f"sweep of {self.cases} cases ({self.chunks} chunks) written to {self.path}\n"
                + fields([("least RMS displacement", f"{self.best_displacement[1]:.6g} at "
                           f"{p} = {self.best_displacement[0]:.6g} s"),
                          ("least RMS acceleration", f"{self.best_acceleration[1]:.6g} at "
                           f"{p} = {self.best_acceleration[0]:.6g} s"),
                          ("wall time", self.seconds, "s")]))


def sweep_to_file(system, travel, notation: str, parameter: str, values, path,
                  t_res: float = 4.0, output: str | None = None, input: str | None = None, *,
                  timing_frequency: float | None = None, modes: int = 20,
                  executor=None, chunk: int = CHUNK, format: str | None = None
                  ) -> StreamedSweep:
    """A sweep streamed to a file by the chunk: bounded memory for 10^7 cases and more.

    The same cases, numbers and columns as :func:`sweep` and :meth:`SweepResult.rows`
    (the CSV equals ``csv_text(*sweep(...).rows())`` byte for byte), but no chunk is
    held after it is written: memory is a few chunks (about 2 kB per case of a chunk
    in flight), whatever the number of cases. The file is written all or nothing (a
    temporary file beside ``path``, renamed when complete; an error or an interruption
    leaves no partial file).

    Parameters
    ----------
    system, travel, notation, parameter, t_res, output, input, timing_frequency, modes
        See :func:`sweep`.
    values : array_like, Grid or str
        The varied time's values, s; a :class:`~resvib.notation.Grid` (``START:STOP:N``,
        or its text as :func:`sweep` reads it) is computed by the chunk, never held
        whole.
    path : str or Path
        The file: ``.parquet`` writes Parquet (needs pyarrow: the ``parquet`` extra),
        anything else CSV.
    executor : concurrent.futures.Executor, optional
        Where the chunks are computed (see :func:`resvib.parallel.map_chunks`); the
        rows are written in order as they arrive.
    chunk : int
        Cases per chunk (>= 1).
    format : {'csv', 'parquet'}, optional
        Default by the file's extension.

    Returns
    -------
    StreamedSweep
    """
    from ..files import Outputs, check_space, os_error
    from ..notation import Grid

    started = _time.perf_counter()
    chunk = check_count("chunk", chunk)
    form = format or ("parquet" if str(path).lower().endswith(".parquet") else "csv")
    if form not in ("csv", "parquet"):
        raise ResvibError(f"format = {format!r}: must be 'csv' or 'parquet'")
    if form == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ResvibError(f"path = {str(path)!r}: Parquet needs pyarrow "
                              '(pip install "resvib[parquet]"), or write CSV') from None
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    values = _grid_values(values, setup)
    if isinstance(values, Grid):
        count = int(values.count)
        ends = np.array([values.start, values.stop])
        grid = values
        chunks = ((grid, lo, min(lo + chunk, count)) for lo in range(0, count, chunk))
    else:
        values = np.atleast_1d(np.asarray(values, dtype=float))
        count = values.size
        ends = np.array([np.min(values), np.max(values)]) if count else values
        chunks = (values[sl] for sl in chunk_slices(count, chunk))
    total = -(-count // chunk)
    if count == 0 or not np.all(np.isfinite(ends)):
        raise ResvibError(f"values: the {parameter} values must be finite, at least one")
    # memory: per case of a chunk in flight, the profile batch, modal states and rows
    # (measured 2 kB a case, whatever the number of cases)
    check_memory(2048.0 * chunk * max(2, worker_count(executor)),
                 f"a streamed sweep in chunks of {chunk} cases")
    t_res = check_positive("t_res", t_res)
    weights = setup.weights(travel)
    profile_arrays(notation, parameter, ends, setup.half_periods)  # affine: the ends decide
    solver, row = drive(setup, weights)
    context = _Stream(solver, row, weights, t_res, notation, parameter,
                      np.asarray(setup.half_periods, dtype=float), form)
    spool = None
    # the output's size, before a byte is written: at least 12 characters a CSV number
    # (repr of a float is 17-24; 4 bytes a compressed Parquet number), a lower bound
    header = _header(parameter, setup)
    check_space(path, float(count) * len(header) * (12 if form == "csv" else 4),
                f"a streamed sweep of {count} cases ({len(header)} columns)")
    # its time: measured 3 us of CPU a case (5 us wall on two shared cores); 1 us bounds it
    check_time(1e-6 * count / max(1, worker_count(executor)),
               f"a streamed sweep of {count} cases")
    best_d, best_a = (math.nan, math.inf), (math.nan, math.inf)
    written = 0
    with Outputs() as outputs:
        temporary = outputs.stage(path)
        try:
            if form == "csv" and isinstance(executor, concurrent.futures.ProcessPoolExecutor):
                # local workers: their rows are spooled beside the output
                spool = tempfile.mkdtemp(prefix=".resvib-spool-", dir=temporary.parent)
                chunks = _spooled(chunks, spool)
            results = map_chunks(functools.partial(_stream_chunk, context), chunks,
                                 executor=executor, total=total, desc="cases (chunks)")
            with _writer(temporary, form, header) as write:
                for rows, vd, d, va, a, size in results:
                    write(rows)
                    written += size
                    if d < best_d[1]:
                        best_d = (vd, d)
                    if a < best_a[1]:
                        best_a = (va, a)
        except OSError as exc:
            raise os_error(exc, path) from None
        finally:
            if spool is not None:
                shutil.rmtree(spool, ignore_errors=True)
    return StreamedSweep(str(path), parameter, written, total, best_d, best_a,
                         _time.perf_counter() - started)


@contextlib.contextmanager
def _writer(path, form: str, header: list[str]):
    """A function writing one chunk's rows to ``path`` (CSV text, or Parquet columns)."""
    if form == "csv":  # the rows come as ASCII bytes (float_rows) or spooled
        with open(path, "wb") as stream:
            stream.write((",".join(header) + "\n").encode("utf-8"))

            def write(rows):
                if isinstance(rows, _Spooled):
                    stream.flush()
                    _append(stream.fileno(), rows.path)
                else:
                    stream.write(rows)

            yield write
        return
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pa.schema([(name, pa.float64()) for name in header])
    with pq.ParquetWriter(str(path), schema) as parquet:
        yield lambda columns: parquet.write_table(
            pa.table(dict(zip(header, columns, strict=True)), schema=schema))


def _spooled(chunks, folder: str):
    """Each chunk with the empty file of ``folder`` its worker writes its rows to."""
    for chunk in chunks:
        handle, name = tempfile.mkstemp(suffix=".csv", dir=folder)
        os.close(handle)
        yield _Spooled(chunk, name)


def _append(target: int, path: str) -> None:
    """Append the file ``path`` to the open file ``target`` in the kernel, and remove it."""
    with open(path, "rb") as source:
        left = os.fstat(source.fileno()).st_size
        try:
            while left > 0:
                done = os.copy_file_range(source.fileno(), target, left)
                if done == 0:  # the kernel copies nothing more: the rest as below
                    raise OSError("copy_file_range copied nothing")
                left -= done
        except OSError:  # a file system without copy_file_range: through user space
            source.seek(-left, os.SEEK_END)
            with open(target, "wb", closefd=False) as sink:
                shutil.copyfileobj(source, sink)
    os.unlink(path)


def sweep_histories(system, travel, notation: str, parameter: str, values,
                    timepts: np.ndarray, output: str | None = None,
                    input: str | None = None, *, executor=None) -> np.ndarray:
    """Full output histories y(t) of every case of a sweep, shape (cases, len(timepts)).

    Same cases as :func:`sweep`; the exact modal solution on the given times (s),
    computed in chunks of cases. Only the output is kept (8 bytes per sample).

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`motion_setup`.
    travel : float or sequence of float
        Travel d0 of the driven input (m, or rad for a joint); one per driven input.
    notation : str
        The profile with ``T`` for the varied time, e.g. ``"[*,0,T,2]"``.
    parameter : str
        The varied time (t_acc, t_con, t_dec or t_move).
    values : array_like
        Its values, s.
    timepts : ndarray
        Output times, s.
    output, input : str, optional
        See :func:`motion_setup`.
    executor : concurrent.futures.Executor, optional
        Where the chunks of cases are computed (None: here).

    Returns
    -------
    ndarray, shape (cases, len(timepts))
        y(t), output units (m or rad).
    """
    values = np.atleast_1d(np.asarray(values, dtype=float))
    setup = motion_setup(system, input=input, output=output)
    model = setup.model
    weights = setup.weights(travel)
    times = profile_arrays(notation, parameter, values, setup.half_periods)
    solver, row = drive(setup, weights)
    timepts = np.asarray(timepts, dtype=float)
    check_memory(8.0 * values.size * timepts.size,
                 f"{values.size} histories of {timepts.size} samples")
    out = np.empty((values.size, timepts.size))
    chunk = max(1, 2_000_000 // max(1, timepts.size * model.n_dof))
    state_row = np.concatenate([row, np.zeros(model.n_dof)])  # y = row . q on x = [q, q']
    slices = chunk_slices(values.size, chunk)
    work = functools.partial(_history_chunk, solver, state_row, weights, timepts)
    chunks = ((times["t_acc"][sl], times["t_con"][sl], times["t_dec"][sl]) for sl in slices)
    for sl, part in zip(slices, map_chunks(work, chunks, executor=executor, total=len(slices),
                                           desc="histories (chunks)"), strict=True):
        out[sl] = part
    return out


def _history_chunk(solver: ModalSolver, state_row: np.ndarray, weights: dict[str, float],
                   timepts: np.ndarray,
                   chunk: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """The output histories of one chunk of trapezoids, shape (cases, len(timepts)), in
    the output's unit (m or rad): only the requested row is formed."""
    batch = unit_batch(weights, *chunk)
    return solver.outputs(batch, timepts, state_row)[:, :, 0]
