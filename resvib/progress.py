"""Progress of long work on stderr: a bar on a terminal, silent otherwise.

The library's long loops (sweeps in chunks, placement sweeps, multi-start tuning, pose
maps, designs, ``reproduce all``) wrap their iterables in :func:`track`. Nothing is shown
unless a caller turns it on: the command line does (:func:`configure`) when stderr is a
terminal and ``--quiet`` is not given, so scripts, pipes and CI logs stay clean; tqdm
draws the bar. :func:`announce` prints one line per step of a long sequence even
without a terminal (``make run`` names the result it is on), unless quiet.

A leaf room beside :mod:`resvib.errors`: it imports nothing else from resvib.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

__all__ = ["announce", "configure", "enabled", "track"]

T = TypeVar("T")

_STATE = {"bar": False, "lines": False}


def configure(bar: bool, lines: bool) -> None:
    """Turn the progress bar and the step lines on or off (the CLI does, once).

    Parameters
    ----------
    bar : bool
        Draw tqdm bars on stderr (stderr is a terminal).
    lines : bool
        Print one line per step of :func:`announce` (not ``--quiet``).
    """
    _STATE["bar"], _STATE["lines"] = bool(bar), bool(lines)


def enabled() -> bool:
    """Whether bars are drawn.

    Returns
    -------
    bool
    """
    return _STATE["bar"]


def track(iterable: Iterable[T], total: int | None = None, desc: str = "") -> Iterator[T]:
    """``iterable`` itself, drawn as a progress bar on stderr when bars are on.

    Parameters
    ----------
    iterable : iterable
        The work items.
    total : int, optional
        Their number, for the bar (default ``len(iterable)`` where it has one).
    desc : str
        What is counted.

    Returns
    -------
    iterator
        The items, unchanged.
    """
    if not _STATE["bar"]:
        return iter(iterable)
    from tqdm import tqdm

    return iter(tqdm(iterable, total=total, desc=desc, file=sys.stderr, leave=False,
                     dynamic_ncols=True, mininterval=0.25))


def announce(step: int, total: int, what: str) -> None:
    """One line ``[step/total] what`` on stderr, when step lines are on.

    Parameters
    ----------
    step : int
        1-based step number.
    total : int
        Number of steps.
    what : str
        The step's name.
    """
    if _STATE["lines"]:
        print(f"[{step}/{total}] {what}", file=sys.stderr, flush=True)
