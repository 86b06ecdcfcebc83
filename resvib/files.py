"""Output files: checked before the computation, written atomically, all or nothing.

Every file resvib writes goes through :class:`Outputs`: each target gets a temporary file
in its own folder (:meth:`Outputs.stage`), the writers fill the temporary files, and only
when every one is complete are they renamed into place, with SIGINT and SIGTERM held back
during the renames (:meth:`Outputs.commit`). A failure or an interruption before that
removes the temporary files and leaves every previous file as it was. The checks
:func:`check_file` and :func:`check_folder` run before a computation starts, so a bad
``--out`` or ``--plot`` costs milliseconds, not the computation: a missing parent
folder, a folder where a file is needed (or the reverse), an unwritable place (a probe
file is created and removed: permissions do not show a root user's limits, a probe does)
and an unknown plot format are reported naming the path and the reason. Tables leave as
CSV (:func:`csv_text`, :func:`write_csv`), floats round-trip exact.

The output-path policy, one for every file: an output that is one of the command's
inputs (the same file, through a link or a hard link) or another output of the same
command is refused (:func:`check_outputs`, :meth:`Outputs.stage`); a regular file is
replaced atomically, keeping its mode (a new file gets ``0o666 & ~umask``, as ``touch``
would); a symbolic link is followed (its target replaced, the link kept); a character
device, a FIFO, a socket or ``/proc/self/fd/1`` is never replaced: what was staged is
streamed into it on commit. Every message names the path the user gave, never a
temporary name; the temporary names fit NAME_MAX whatever the target's length. The
output's size is checked against the free space of its folder (:func:`check_space`).

A leaf room beside :mod:`resvib.errors`: it imports nothing else from resvib (matplotlib
only when a plot format is checked, NumPy and orjson only when :func:`float_rows` writes).
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
from pathlib import Path

from .errors import ResvibError

__all__ = ["Outputs", "check_file", "check_folder", "check_outputs", "check_space", "csv_text",
           "float_rows", "input_files", "os_error", "plot_formats", "signals_held", "write_csv",
           "write_text"]

#: Longest extension kept on a temporary name (matplotlib picks the format by it).
_SUFFIX = 16

#: Temporary files staged for a stream (a device, a FIFO): no disk space is needed for them
_STREAM_TEMPORARIES: set[str] = set()


def os_error(exc: OSError, path: str | Path | None = None) -> ResvibError:
    """A ResvibError naming the path and the operating system's reason.

    Parameters
    ----------
    exc : OSError
        The error raised by the operating system.
    path : str or Path, optional
        The path to name (default the error's own file name).

    Returns
    -------
    ResvibError
    """
    where = path if path is not None else (exc.filename or "file")
    return ResvibError(f"{where}: {exc.strerror or exc}")


def _umask() -> int:
    """The process's umask (read from /proc where it can be, else set and restored)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: A file descriptor named as a path: always a stream (written into, even when it is a
#: regular file that the shell's redirection opened: replacing that file would lose the text)
_DESCRIPTOR = re.compile(r"^/(dev/(stdout|stderr|fd/\d+)|proc/(self|thread-self|\d+)/fd/\d+)$")


def _streamed(path: Path) -> bool:
    """Whether ``path`` (links followed) is a device, FIFO, socket or a file descriptor
    (``/dev/stdout``, ``/proc/self/fd/1``): written as a stream, never replaced."""
    if _DESCRIPTOR.match(os.path.normpath(str(path))) and os.path.exists(path):
        return True
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _identity(path: str | Path) -> tuple[int, int] | None:
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return None
    return info.st_dev, info.st_ino


def input_files(values) -> list[Path]:
    """The existing regular files among ``values`` (strings, paths or lists of them).

    Parameters
    ----------
    values : iterable
        Everything a command was given (e.g. ``vars(args).values()``).

    Returns
    -------
    list of Path
        Each existing regular file once (the files the command reads).
    """
    out: list[Path] = []
    for value in values:
        for item in value if isinstance(value, (list, tuple)) else (value,):
            if isinstance(item, (str, Path)) and str(item).strip():
                with contextlib.suppress(OSError, ValueError):
                    if os.path.isfile(item) and Path(item) not in out:
                        out.append(Path(item))
    return out


def check_outputs(outputs: dict[str, str | Path], inputs=()) -> None:
    """Refuse an output that is an input or another output (links and hard links seen).

    Parameters
    ----------
    outputs : dict of str to path
        Option (as typed, ``--csv``) -> the output path.
    inputs : iterable of path
        The files the command reads (the model, a recording, a profile file).

    Raises
    ------
    ResvibError
        Naming both options or the input, and the path.
    """
    read = [(Path(p), _identity(p), os.path.realpath(p)) for p in inputs]
    seen: dict[str, tuple[str, tuple[int, int] | None]] = {}
    for option, path in outputs.items():
        real, ident = os.path.realpath(path), _identity(path)
        for source, source_ident, source_real in read:
            if real == source_real or (ident is not None and ident == source_ident):
                raise ResvibError(f"{option} = {str(path)!r}: is the input file "
                                  f"{str(source)!r}; writing it would destroy what the "
                                  "command reads (give another file)")
        for other, (other_real, other_ident) in seen.items():
            if real == other_real or (ident is not None and ident == other_ident):
                if _streamed(Path(path)):
                    continue  # two streams into /dev/null are harmless
                raise ResvibError(f"{option} = {str(path)!r}: is also the file of {other}; "
                                  "give each output its own file")
        seen[option] = (real, ident)


def check_space(path: str | Path, nbytes: float, what: str) -> None:
    """Refuse an output of ``nbytes`` that the free space of its folder cannot hold.

    Parameters
    ----------
    path : str or Path
        The output file (a device or FIFO is a stream: not checked).
    nbytes : float
        The estimated size of the output, bytes.
    what : str
        What is written, for the message ("a streamed sweep of 1e12 cases").

    Raises
    ------
    ResvibError
        Naming the estimate, the free space and the folder.
    """
    from .errors import format_bytes

    target = Path(path)
    if _streamed(target) or os.path.realpath(target) in _STREAM_TEMPORARIES:
        return
    folder = Path(os.path.realpath(target)).parent
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if not nbytes <= free:
        raise ResvibError(f"{what}: writes about {format_bytes(nbytes)} to {str(path)!r}, "
                          f"more than the {format_bytes(free)} free in {str(folder)!r} "
                          "(free space there, or write less)")


def plot_formats() -> dict[str, str]:
    """The plot formats matplotlib can write: extension -> description.

    Returns
    -------
    dict of str to str
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backend_bases import FigureCanvasBase

    return dict(FigureCanvasBase.get_supported_filetypes())


def _probe(folder: Path, label: str, text: str) -> None:
    try:
        handle, name = tempfile.mkstemp(dir=folder, prefix=".resvib-probe-", suffix=".tmp")
        os.close(handle)
        os.unlink(name)
    except OSError as exc:
        raise ResvibError(f"{label} = {text!r}: cannot write in {str(folder)!r} "
                          f"({exc.strerror or exc})") from None


def check_file(path: str | Path, option: str = "path", plot: bool = False) -> Path:
    """Check that a file can be written at ``path`` (before the computation that fills it).

    A symbolic link is followed (its target's folder must exist); a device or a FIFO must
    be writable (it is streamed to, never replaced).

    Parameters
    ----------
    path : str or Path
        The target file.
    option : str
        The option or parameter that named it, for the message (``--csv``).
    plot : bool
        The file is a plot: its extension must be a format matplotlib writes.

    Returns
    -------
    Path

    Raises
    ------
    ResvibError
        For an empty path, an existing folder, a missing or non-folder parent, an
        unwritable folder, or a plot without a supported extension.
    """
    text = str(path)
    if not text.strip():
        raise ResvibError(f"{option} = {text!r}: give a file name")
    target = Path(text)
    if target.is_dir():
        raise ResvibError(f"{option} = {text!r}: is a folder; a file is needed")
    if plot:
        formats = plot_formats()
        suffix = target.suffix.lower().lstrip(".")
        if not suffix:
            raise ResvibError(f"{option} = {text!r}: give the file an extension for its "
                              f"format ({', '.join(sorted(formats))})")
        if suffix not in formats:
            raise ResvibError(f"{option} = {text!r}: unknown plot format {suffix!r} "
                              f"(matplotlib writes {', '.join(sorted(formats))})")
    if _streamed(target):  # a device, a FIFO: written as a stream, never replaced
        if not os.access(target, os.W_OK):
            raise ResvibError(f"{option} = {text!r}: cannot be written (permission denied)")
        return target
    parent = Path(os.path.realpath(target)).parent if target.is_symlink() else target.parent
    if not parent.exists():
        raise ResvibError(f"{option} = {text!r}: the folder {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ResvibError(f"{option} = {text!r}: {str(parent)!r} is not a folder")
    _probe(parent, option, text)
    return target


def check_folder(path: str | Path, option: str = "path") -> Path:
    """Check that a folder can be written (created if missing) at ``path``.

    Parameters
    ----------
    path : str or Path
        The target folder.
    option : str
        The option that named it, for the message (``--out``).

    Returns
    -------
    Path

    Raises
    ------
    ResvibError
        For an empty path, an existing file, a missing parent or an unwritable place.
    """
    text = str(path)
    if not text.strip():
        raise ResvibError(f"{option} = {text!r}: give a folder name")
    target = Path(text)
    if target.exists() and not target.is_dir():
        raise ResvibError(f"{option} = {text!r}: is a file; a folder is needed")
    parent = target.parent
    if not parent.is_dir():
        raise ResvibError(f"{option} = {text!r}: the folder {str(parent)!r} does not exist")
    _probe(parent, option, text)
    if target.is_dir():
        _probe(target, option, text)
    return target


@contextlib.contextmanager
def signals_held():
    """Hold SIGINT and SIGTERM back while the block runs (delivered after it).

    Yields
    ------
    None
    """
    held = {signal.SIGINT, signal.SIGTERM}
    main = threading.current_thread() is threading.main_thread()
    if main:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        if main:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


class Outputs:
    """A set of files written all or nothing, by the output-path policy of this module.

    Use as a context manager: on a normal exit the staged files are renamed into place
    (:meth:`commit`), on an exception (including KeyboardInterrupt) they are removed and
    the targets stay as they were. An error that names a temporary file is re-raised
    naming its target.

    Parameters
    ----------
    inputs : iterable of path, optional
        Files the computation reads: staging one of them is refused.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with Outputs() as out:
    ...     _ = out.stage(folder / "a.csv").write_text("x\\n1\\n")
    >>> (folder / "a.csv").read_text()
    'x\\n1\\n'
    """

    def __init__(self, inputs=()) -> None:
        self._inputs = [Path(p) for p in inputs]
        # (temporary, target as given, where it goes: the real file, or the stream)
        self._staged: list[tuple[Path, Path, Path, bool]] = []

    def stage(self, path: str | Path) -> Path:
        """A temporary file to write instead of ``path``; moved or streamed to it on commit.

        The temporary file is beside the (link-followed) target, so that the commit is a
        rename, with the target's mode (or ``0o666 & ~umask`` for a new file); for a
        device, FIFO or socket it is in the temporary folder and streamed in on commit.
        Its name keeps the target's extension (matplotlib picks the format by it) and fits
        NAME_MAX.

        Parameters
        ----------
        path : str or Path
            The target file.

        Returns
        -------
        Path
            The temporary file (created empty).

        Raises
        ------
        ResvibError
            If the target is an input or already staged, or no file can be created.
        """
        target = Path(path)
        named = {str(t): str(given) for _, given, t, _ in self._staged}
        check_outputs({**{f"output {given!r}": real for real, given in named.items()},
                       str(target): target}, self._inputs)
        stream = _streamed(target)
        real = target if stream else Path(os.path.realpath(target))
        folder = Path(tempfile.gettempdir()) if stream else real.parent
        try:
            mode = stat.S_IMODE(os.stat(real).st_mode) if not stream else 0o600
        except OSError:
            mode = 0o666 & ~_umask()
        try:
            limit = os.pathconf(folder, "PC_NAME_MAX")
        except (OSError, ValueError):
            limit = 255
        suffix = ".tmp" + (real.suffix if len(real.suffix) <= _SUFFIX else "")
        keep = max(1, limit - len(suffix) - 8 - 2)  # mkstemp adds 8 characters
        name = real.name.encode()[:keep].decode(errors="ignore") or "out"
        try:
            handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{name}.",
                                                 suffix=suffix)
            try:
                os.fchmod(handle, mode)
            finally:
                os.close(handle)
        except OSError as exc:
            raise os_error(exc, target) from None
        self._staged.append((Path(temporary), target, real, stream))
        if stream:
            _STREAM_TEMPORARIES.add(os.path.realpath(temporary))
        return Path(temporary)

    def write_text(self, path: str | Path, text: str) -> Path:
        """Stage ``text`` (UTF-8) for ``path``.

        Parameters
        ----------
        path : str or Path
        text : str

        Returns
        -------
        Path
            The target.
        """
        temporary = self.stage(path)
        try:
            with open(temporary, "w", encoding="utf-8", newline="") as stream:
                stream.write(text)
        except OSError as exc:
            raise os_error(exc, path) from None
        return Path(path)

    def commit(self) -> list[Path]:
        """Move every staged file into place (renames with signals held, then the streams).

        Returns
        -------
        list of Path
            The targets as given.
        """
        done = []
        streams = [item for item in self._staged if item[3]]
        given = None
        try:
            with signals_held():
                for temporary, given, real, stream in self._staged:
                    if not stream:
                        os.replace(temporary, real)
                        done.append(given)
            if streams:  # what was printed comes first (a stream may be stdout itself)
                import sys

                for text in (sys.stdout, sys.stderr):
                    with contextlib.suppress(AttributeError, OSError, ValueError):
                        text.flush()
            for temporary, given, _, _ in streams:  # a reader may block: signals stay on
                # appended, never truncated: /proc/self/fd/1 may be the shell's `> file`
                with open(temporary, "rb") as source, open(given, "ab") as sink:
                    shutil.copyfileobj(source, sink)
                done.append(given)
        except OSError as exc:
            self.discard()
            raise os_error(exc, given) from None
        self.discard()
        return done

    def discard(self) -> None:
        """Remove the staged files that were not committed."""
        for temporary, *_ in self._staged:
            _STREAM_TEMPORARIES.discard(os.path.realpath(temporary))
            with contextlib.suppress(OSError):
                temporary.unlink()
        self._staged = []

    def _in_user_terms(self, exc: BaseException) -> BaseException | None:
        """An OSError or ResvibError that names a temporary file, naming its target."""
        if not isinstance(exc, (OSError, ResvibError)) or isinstance(exc, BrokenPipeError):
            return None
        if isinstance(exc, OSError) and not self._staged:
            return None
        message = str(exc.strerror or exc) if isinstance(exc, OSError) else str(exc)
        where = getattr(exc, "filename", None)
        text = message if where is None else f"{where}: {message}"
        changed = False
        for temporary, given, _, _ in self._staged:
            for form in (str(temporary), temporary.name):
                if form in text:
                    text, changed = text.replace(form, str(given)), True
        if isinstance(exc, OSError) and not changed and where is None:
            text, changed = f"{', '.join(str(g) for _, g, _, _ in self._staged)}: {message}", \
                bool(self._staged)
        return ResvibError(text) if changed else None

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.commit()
            return
        renamed = self._in_user_terms(value)
        self.discard()
        if renamed is not None:
            raise renamed from None


def csv_text(header, rows) -> str:
    """CSV text of a table: a header row, then the rows (None becomes an empty cell).

    Floats are written with ``repr`` precision (round-trip exact).

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : iterable of sequences
        The rows, values as they are (numbers in the units the table's columns name).

    Returns
    -------
    str
    """
    import csv
    import io as _io

    buffer = _io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(["" if value is None else value for value in row])
    return buffer.getvalue()


def float_rows(columns) -> bytes:
    """CSV rows of float columns, every number as :func:`csv_text` writes it (``repr``).

    The same text as ``csv_text`` without its header, fast: where orjson is installed, its
    shortest round-trip digits (the digits ``repr`` picks) are put into ``repr``'s notation
    by array operations on the bytes (``e-6`` gets its second exponent digit; a decimal
    exponent of -5, which orjson writes positionally, becomes ``d.dde-05``), about 0.3 us a
    row of four numbers against 3 us for ``repr``. orjson's notation is checked against
    ``repr`` once per process on numbers of every decade (:func:`_fast_rows_agree`); where
    it differs, where orjson is absent, or for a chunk holding NaN or infinity, ``repr``
    writes the rows.

    Parameters
    ----------
    columns : sequence of array_like
        The columns, equal lengths (any units: the numbers are written as they are).

    Returns
    -------
    bytes
        ASCII: one line per row, numbers separated by commas, each line ending in a
        newline (for a file opened in binary mode).
    """
    import numpy as np

    table = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    if table.size and _fast_rows_agree() and np.isfinite(table).all():
        return _fast_rows(table)
    return _repr_rows(table)


def _repr_rows(table) -> bytes:
    """:func:`float_rows` by ``repr``: the reference."""
    line = ",".join(["%r"] * table.shape[1]) + "\n"
    return "".join([line % tuple(row) for row in table.tolist()]).encode("ascii")


def _fast_rows(table) -> bytes:
    """:func:`float_rows` by orjson's digits in ``repr``'s notation (finite numbers)."""
    import numpy as np
    import orjson

    text = orjson.dumps(np.ascontiguousarray(table).ravel(), option=orjson.OPT_SERIALIZE_NUMPY)
    u = np.frombuffer(text, np.uint8).copy()  # "[a,b,c,...]"
    zero, dot, minus, e, comma, newline = b"0.-e,\n"
    ends = np.flatnonzero(u == comma)  # where each number ends: its comma, or the "]"
    ends = np.append(ends, u.size - 1)
    starts = np.concatenate(([1], ends[:-1] + 1))
    u[ends] = comma
    u[ends[table.shape[1] - 1::table.shape[1]]] = newline
    u[0] = 0  # the "[" (bytes 0 are dropped at the end)
    # a one-digit negative exponent: e-6 -> e-06
    short = (u[ends - 3] == e) & (u[ends - 2] == minus)
    at, put = [ends[short] - 1], [np.full(int(short.sum()), zero, np.uint8)]
    # a decimal exponent of -5, written 0.0000ddd: d.dde-05 (de-05 for one digit)
    first = starts + (u[starts] == minus)
    five = np.flatnonzero(u[np.minimum(first + 5, u.size - 1)] == zero)
    for j in (4, 3, 2, 1, 0):
        five = five[u[first[five] + j] == b"0.0000"[j]]
    if five.size:
        lead, end = first[five], ends[five]
        u[lead[:, None] + np.arange(6)] = 0
        more = end - lead > 7
        at += [lead[more] + 7, np.repeat(end, 4)]
        put += [np.full(int(more.sum()), dot, np.uint8),
                np.tile(np.frombuffer(b"e-05", np.uint8), end.size)]
    at, put = np.concatenate(at), np.concatenate(put)
    if at.size:
        u = np.insert(u, at, put)
    return u[u != 0].tobytes()


@functools.cache
def _fast_rows_agree() -> bool:
    """Whether orjson is installed and :func:`_fast_rows` writes exactly ``repr``'s text on
    numbers of every decade (normal and subnormal, both signs, the notation's borders)."""
    import numpy as np

    try:
        import orjson  # noqa: F401
    except ImportError:
        return False
    rng = np.random.default_rng(0)
    decades = 10.0 ** np.arange(-323, 309, dtype=float)
    scaled = decades * rng.uniform(1, 1.79, decades.size)  # 1.79e308 is the largest
    probe = np.concatenate([decades, scaled,
                            np.nextafter(decades, 0), np.nextafter(decades, np.inf),
                            [0.0, 5e-324, 1.5, 0.1, 2.0 / 3.0]])
    probe = np.concatenate([probe, -probe])
    probe = probe[: probe.size // 3 * 3].reshape(-1, 3)
    return _fast_rows(probe) == _repr_rows(probe)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:class:`Outputs`): a temporary
    file beside it, renamed when complete, so a failure never leaves a truncated file or
    loses the previous one.

    Parameters
    ----------
    path : str or Path
    text : str

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ResvibError
        If the file cannot be written (naming the path and the reason).
    """
    with Outputs() as out:
        out.write_text(path, text)
    return Path(path)


def write_csv(path: str | Path, header, rows) -> Path:
    """Write a table as CSV (:func:`csv_text`) to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
    header, rows
        See :func:`csv_text`.

    Returns
    -------
    Path
        The file written.
    """
    return write_text(path, csv_text(header, rows))
