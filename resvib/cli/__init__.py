"""The ``resvib`` console script: parse, call the library, print.

Every command takes ``--help``. Bad input prints one line ``resvib: error: ...``
on stderr and exits with status 2, without a traceback and without writing
partial output. A number computed but in doubt (a :class:`~resvib.errors.ResvibWarning`)
prints one line ``resvib: warning: ...`` on stderr; the command goes on.

One module per family of commands, each adding its commands to the parser
(``add_commands``) and running them: :mod:`~resvib.cli.models` (models, modes, tf),
:mod:`~resvib.cli.moves` (move, sweep, map), :mod:`~resvib.cli.control` (step, tune,
impulse, place, control), :mod:`~resvib.cli.parameters` (laminate, calibrate),
:mod:`~resvib.cli.reproduce`, :mod:`~resvib.cli.design` (design, shaper, robustness) and
:mod:`~resvib.cli.identify` (identify); :mod:`~resvib.cli.measure` (residual);
what they share is in :mod:`~resvib.cli.common` and :mod:`~resvib.cli.travel`. Building
the parser imports no NumPy: every ``choices`` list is a tuple of :mod:`resvib.names`,
and each command imports the library when it runs, so ``resvib --version`` and ``--help``
start in the time of the interpreter, and CasADi loads only for the commands that solve
with it.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import warnings
from collections.abc import Sequence

from _resvib_launcher import interrupted, on_sigterm

from ..errors import ResvibError, ResvibWarning, memory_limit, time_limits
from ..files import Outputs, check_file, check_folder, check_outputs, input_files, os_error
from ..progress import configure
from . import control, design, identify, measure, models, moves, parameters, reproduce
from .common import user_terms

__all__ = ["build_parser", "main"]

#: The families of commands, in the order ``resvib --help`` lists their commands.
_FAMILIES = (models, moves, control, parameters, reproduce, design, identify, measure)

_NUMBER = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
_NEGATIVE = re.compile(rf"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?([,:]{_NUMBER})*$")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and a ResvibError.

    A value that starts with a minus sign and is a number, a comma list of numbers or a
    range (``-1e-3``, ``-30,0,0``, ``-0.3:0.3:61``) is a value, not an option.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE

    def error(self, message: str):  # noqa: D401 - argparse API
        command = self.prog.removeprefix("resvib").strip()
        raise ResvibError(f"{command}: {message}" if command else message)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``resvib`` command.

    Returns
    -------
    argparse.ArgumentParser
        With every command; each parsed command's ``run`` runs it.
    """
    from .. import __version__

    parser = _Parser(prog="resvib", description="Residual vibration of flexible machines "
                     "moved by velocity profiles: models, moves, sweeps, control and the "
                     "thesis reproductions. MODEL is a TOML model file or a built-in model "
                     "name (resvib models).")
    parser.add_argument("--version", action="version", version=f"resvib {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for family in _FAMILIES:
        family.add_commands(sub)
    for command in sub.choices.values():
        command.add_argument("--quiet", action="store_true",
                             help="no progress on stderr (bars are drawn only on a terminal)")
        command.set_defaults(option_names={  # dest -> what the user types, for the errors
            action.dest: action.option_strings[-1] if action.option_strings
            else action.metavar or action.dest.upper()
            for action in command._actions if action.dest != "help"})
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (2 on bad input).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status.
    """
    previous = on_sigterm()
    args = None
    _printable(sys.stdout)
    _printable(sys.stderr)
    if "matplotlib" not in sys.modules:  # the command line draws files only, never windows:
        os.environ["MPLBACKEND"] = "agg"  # a bogus or GUI MPLBACKEND does not apply
    try:
        args = build_parser().parse_args(argv)
        memory_limit()  # an unreadable RESVIB_MEMORY_LIMIT (or _TIME_LIMIT) is the
        time_limits()  # environment's error, before any model is read
        quiet = getattr(args, "quiet", False)
        configure(bar=sys.stderr.isatty() and not quiet, lines=not quiet)
        inputs = _check_outputs(args)
        with Outputs(inputs) as outputs, warnings.catch_warnings():  # renamed in at the end
            warnings.showwarning = _show_warning
            args.outputs = outputs
            return args.run(args)
    except ResvibError as exc:
        print(f"resvib: error: {user_terms(str(exc), args)}", file=sys.stderr)
        return 2
    except MemoryError:
        print("resvib: error: out of memory (the computation needed more than the process "
              "may hold; ask for fewer cases, samples or elements, or raise the limit: "
              "ulimit -v, RESVIB_MEMORY_LIMIT)", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        if type(exc).__name__ != "BrokenProcessPool":  # concurrent.futures' (not imported)
            raise
        print("resvib: error: a worker process died (killed by the system, e.g. out of "
              "memory); try fewer --workers or a smaller request", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `resvib ... | head`
        return 0
    except OSError as exc:
        print(f"resvib: error: {os_error(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM as Terminated: one line
        return interrupted(exc)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one labelled line on stderr: a ResvibWarning as it is, another (NumPy's
    RuntimeWarning, a library's) with its category and where it came from."""
    if issubclass(category, ResvibWarning):
        print(f"resvib: warning: {message}", file=sys.stderr)
    else:
        text = " ".join(str(message).split())
        print(f"resvib: warning: {category.__name__}: {text} (from {filename}:{lineno}; "
              "the numbers printed may be affected)", file=sys.stderr)


#: argparse dest -> the option of every output file (checked before the computation)
_OUTPUT_FILES = {"csv": "--csv", "plot": "--plot", "export": "--export", "model_out": "--out"}


def _check_outputs(args) -> list:
    """Every output path is checked before the computation (not after it): writable, not
    one of the command's inputs, not another output (:func:`resvib.files.check_outputs`).
    Returns the input files (every existing file the command was given)."""
    outputs = {}
    for dest, option in _OUTPUT_FILES.items():
        value = getattr(args, dest, None)
        if value is not None:
            check_file(value, option, plot=dest == "plot")
            outputs[option] = value
    if getattr(args, "out", None) is not None:
        check_folder(args.out, "--out")
    given = {key: value for key, value in vars(args).items()
             if key not in _OUTPUT_FILES and key not in ("out", "option_names")}
    inputs = input_files(given.values())
    check_outputs(outputs, inputs)
    return inputs


def _printable(stream) -> None:
    """A text stream that cannot encode every character (an ASCII terminal, LANG=C)
    replaces them instead of failing with UnicodeEncodeError."""
    encoding = (getattr(stream, "encoding", None) or "").lower().replace("-", "")
    if encoding not in ("utf8", "utf16", "utf32") and hasattr(stream, "reconfigure"):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (ValueError, OSError):  # a stream already written to in another way
            pass
