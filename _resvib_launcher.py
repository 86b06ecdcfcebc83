"""The ``resvib`` console script's first step: interruptions are handled before any import.

The resvib package imports NumPy, SciPy, python-control, CasADi and Matplotlib at its top
(1 s on an idle machine, 3-5 s on a loaded one). A SIGINT (Ctrl-C) or a SIGTERM in that
time would print a traceback of the import machinery (40 lines). This module imports
nothing but :mod:`os`, :mod:`signal` and :mod:`sys`: it handles both signals first, then
imports :mod:`resvib.cli` and runs it, so that an interruption at any point of the
start-up or of the run ends the process with one line on stderr and the status 130
(SIGINT) or 143 (SIGTERM) (:func:`main` says how in each phase). :func:`resvib.cli.main`
uses the same :func:`on_sigterm` and :func:`interrupted` once it runs, so the two never
disagree. (Before this module runs, the interpreter imports its own ``site``; a signal in
those first milliseconds is the interpreter's to report.)

It lives outside the resvib package on purpose: importing anything inside the package
runs the package's heavy top first.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["Terminated", "interrupted", "main", "on_sigterm"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like SIGINT's KeyboardInterrupt so that the same clean-up runs."""


#: The one line of each signal, and the exit status (128 + the signal's number, as a
#: shell reports a process the signal ended)
_STOPPED = {signal.SIGINT: ("resvib: interrupted (SIGINT); no file was written or changed",
                            130),
            signal.SIGTERM: ("resvib: terminated (SIGTERM); no file was written or changed",
                             143)}


#: The signals the raising handlers below have received (numbers), for an exception that a
#: C extension raised in place of the KeyboardInterrupt it swallowed
_RECEIVED: list[int] = []


def _raise_interrupt(signum, frame) -> None:
    """SIGINT as :func:`signal.default_int_handler` raises it, remembered first."""
    _RECEIVED.append(signum)
    raise KeyboardInterrupt


def on_sigterm():
    """Turn SIGTERM into :class:`Terminated` (main thread only).

    Returns
    -------
    object
        The previous handler (to restore), or None outside the main thread.
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        _RECEIVED.append(signum)
        raise Terminated()

    return signal.signal(signal.SIGTERM, handler)


def interrupted(exc: BaseException) -> int:
    """Say in one line on stderr that the command was stopped; the exit status.

    Parameters
    ----------
    exc : KeyboardInterrupt
        SIGINT's KeyboardInterrupt, or :class:`Terminated` for SIGTERM.

    Returns
    -------
    int
        143 for SIGTERM, 130 for SIGINT.
    """
    line, status = _STOPPED[signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT]
    print(line, file=sys.stderr)
    return status


def _exit_now(signum, frame) -> None:
    """During the imports: nothing is written yet, so the process ends at once (an
    exception raised here could land in an import's clean-up callback and be ignored)."""
    line, status = _STOPPED[signum]
    os.write(2, (line + "\n").encode())
    os._exit(status)


def _signal_cause(exc: BaseException) -> KeyboardInterrupt | None:
    """The SIGINT/SIGTERM behind ``exc``: itself, or the one it was raised from or during.

    A signal that lands while a C extension initialises (Matplotlib's ``ft2font`` when a
    command imports it late) comes out as ``ImportError: initialization failed`` raised
    from the KeyboardInterrupt: that is the interruption, not an error of the command.
    """
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def main() -> int:
    """The console script: the signals handled, then resvib imported and run.

    Until :mod:`resvib.cli` is imported, SIGINT and SIGTERM end the process at once with
    their line; from then on they raise (KeyboardInterrupt, :class:`Terminated`) so that
    :func:`resvib.cli.main` removes what it has staged; once the command is done they are
    ignored (its files are in place, and the process only exits).

    Returns
    -------
    int
        The exit status of :func:`resvib.cli.main`, or 130/143 when interrupted.
    """
    for number in _STOPPED:
        signal.signal(number, _exit_now)
    from resvib.cli import main as run

    signal.signal(signal.SIGINT, _raise_interrupt)
    on_sigterm()
    try:
        status = run()
    except BaseException as exc:  # noqa: BLE001 - re-raised unless a signal caused it
        stop = _signal_cause(exc)
        if stop is None and _RECEIVED:
            # a C extension initialising when the signal came (NumPy imported late by a
            # lazy command) raises an ImportError of its own that drops the interrupt
            stop = Terminated() if _RECEIVED[-1] == signal.SIGTERM else KeyboardInterrupt()
        if stop is None:
            raise
        status = interrupted(stop)
    if status in (130, 143):
        # stopped (here or in resvib.cli.main): the staged files are removed and the line
        # is out; the interpreter's own finalisation (the libraries' exit handlers after a
        # pool's workers were ended) took up to a second more, so the process ends now
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(status)
    for number in _STOPPED:  # done: a signal now would only interrupt the exit
        signal.signal(number, signal.SIG_IGN)
    return status


if __name__ == "__main__":
    sys.exit(main())
