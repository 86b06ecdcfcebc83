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

A leaf room beside :mod:`resvib.errors`: it imports nothing else from resvib (matplotlib
only when a plot format is checked).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from pathlib import Path

from .errors import ResvibError

__all__ = ["Outputs", "check_file", "check_folder", "csv_text", "os_error", "plot_formats",
           "signals_held", "write_csv", "write_text"]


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
    parent = target.parent
    if not parent.exists():
        raise ResvibError(f"{option} = {text!r}: the folder {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ResvibError(f"{option} = {text!r}: {str(parent)!r} is not a folder")
    if plot:
        formats = plot_formats()
        suffix = target.suffix.lower().lstrip(".")
        if not suffix:
            raise ResvibError(f"{option} = {text!r}: give the file an extension for its "
                              f"format ({', '.join(sorted(formats))})")
        if suffix not in formats:
            raise ResvibError(f"{option} = {text!r}: unknown plot format {suffix!r} "
                              f"(matplotlib writes {', '.join(sorted(formats))})")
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
    """A set of files written all or nothing.

    Use as a context manager: on a normal exit the staged files are renamed into place
    (:meth:`commit`), on an exception (including KeyboardInterrupt) they are removed and
    the targets stay as they were.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with Outputs() as out:
    ...     _ = out.stage(folder / "a.csv").write_text("x\\n1\\n")
    >>> (folder / "a.csv").read_text()
    'x\\n1\\n'
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []

    def stage(self, path: str | Path) -> Path:
        """A temporary file beside ``path`` to write instead; renamed to it on commit.

        The temporary name keeps the target's extension (matplotlib picks the format by
        it).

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
            If no file can be created in the target's folder.
        """
        target = Path(path)
        folder = target.parent if str(target.parent) else Path(".")
        try:
            handle, name = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.",
                                            suffix=f".tmp{target.suffix}")
        except OSError as exc:
            raise os_error(exc, target) from None
        os.close(handle)
        self._staged.append((Path(name), target))
        return Path(name)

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
        """Rename every staged file into place (signals held); returns the targets.

        Returns
        -------
        list of Path
        """
        done = []
        with signals_held():
            try:
                for temporary, target in self._staged:
                    os.replace(temporary, target)
                    done.append(target)
            except OSError as exc:
                self.discard()
                raise os_error(exc, target) from None
            self._staged = []
        return done

    def discard(self) -> None:
        """Remove the staged files that were not committed."""
        for temporary, _ in self._staged:
            with contextlib.suppress(OSError):
                temporary.unlink()
        self._staged = []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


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
