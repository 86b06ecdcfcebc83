"""Matplotlib figures: the Agg backend, one way to save, and the thesis' figure layouts.

A leaf room: it imports only :mod:`resvib.files` (atomic writes) and the errors, so every
result object's ``plot`` method can use :func:`axes` and :func:`save`; the ``plot_*``
functions draw the layouts of the reproduction figures from result objects passed in.

Every result that draws has the signature of python-control's ``TimeResponseData.plot``
with a file added: ``plot(ax=None, *, path=None, ...)`` (everything after ``ax`` by
keyword). ``ax`` is where to draw (an Axes, or
a sequence of Axes for a figure of several panels; default a new figure), ``path`` a file
to write the figure to, atomically, in the format its extension names (a file name
given as ``ax`` is taken as ``path``: ``result.plot("x.png")``); the result returns what
it drew on. :func:`target` and :func:`finish` are those two steps, in one place.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .files import Outputs  # noqa: E402

__all__ = ["axes", "figure_of", "finish", "plot_move", "plot_profile", "plot_spectrum",
           "save", "target"]


def save(fig, path: str | Path, close: bool = True) -> None:
    """Lay out, write ``fig`` to ``path`` (PNG at 110 dpi, or the extension's format) and
    close it; atomically (a temporary file renamed when complete).

    Parameters
    ----------
    fig : matplotlib Figure
    path : str or Path
    close : bool
        Close the figure afterwards (a figure the caller made and still draws on stays).
    """
    fig.tight_layout()
    try:
        with Outputs() as out:
            temporary = out.stage(path)
            suffix = Path(path).suffix.lstrip(".").lower() or "png"
            fig.savefig(temporary, dpi=110, format=suffix)
    finally:
        if close:
            plt.close(fig)


def target(ax, path):
    """``(ax, path)`` of a result's ``plot(ax=None, *, path=None)``: a file name given as
    ``ax`` is the path; the path is checked before anything is drawn.

    Parameters
    ----------
    ax : matplotlib Axes, sequence of Axes, str, Path or None
        Where to draw, or the file.
    path : str or Path, optional
        The file.

    Returns
    -------
    (Axes or None, Path or None)

    Raises
    ------
    ResvibError
        For a file given twice, or one that cannot be written in a format matplotlib
        writes (see :func:`resvib.files.check_file`).
    """
    from .errors import ResvibError
    from .files import check_file

    if isinstance(ax, (str, os.PathLike)):
        if path is not None:
            raise ResvibError(f"ax = {str(ax)!r}: a file name; give the file once, as path")
        ax, path = None, ax
    return ax, (None if path is None else check_file(path, "path", plot=True))


def figure_of(drawn):
    """The figure of what a plot drew on: an Axes or a sequence of Axes.

    Parameters
    ----------
    drawn : matplotlib Axes or sequence of Axes

    Returns
    -------
    matplotlib Figure
    """
    first = drawn if hasattr(drawn, "figure") else np.ravel(drawn)[0]
    return first.figure


def finish(drawn, path, created: bool = True):
    """Write the figure of ``drawn`` to ``path`` if one is given; return ``drawn``.

    Parameters
    ----------
    drawn : matplotlib Axes or sequence of Axes
        What the plot drew on.
    path : str or Path, optional
        The file (from :func:`target`); None writes nothing.
    created : bool
        The plot made the figure itself: it is closed once written.

    Returns
    -------
    matplotlib Axes or sequence of Axes
        ``drawn``.
    """
    if path is not None:
        save(figure_of(drawn), path, close=created)
    return drawn


def plot_profile(path: str | Path, profile, title: str = "", samples: int = 1000) -> None:
    """Velocity and displacement of a motion profile (as Figures 2.4 and 2.10).

    Parameters
    ----------
    path : str or Path
        Where to write the figure.
    profile : motion profile
        The profile (drawn in m/s and m).
    title : str
        Figure title.
    samples : int
        Number of sample times.
    """
    t = np.linspace(0.0, profile.start + profile.t_move * 1.1, samples)
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    axes[0].plot(t, profile.velocity(t))
    axes[0].set_ylabel("velocity (m/s)")
    axes[1].plot(t, profile.position(t))
    axes[1].set_ylabel("displacement (m)")
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    save(fig, path)


def plot_move(path: str | Path, responses: Sequence, labels: Sequence[str], t_move: float,
              output: str | None = None, residual_only: bool = False, title: str = "",
              profile=None) -> None:
    """Displacement and acceleration of an output for one or more responses.

    With ``residual_only`` the rest position is subtracted and only t >= t_m is
    shown (as Figures 2.6, 2.7, 2.9, 2.11); ``profile`` adds the input velocity.

    Parameters
    ----------
    path : str or Path
        Where to write the figure.
    responses : sequence of Response
    labels : sequence of str
        One legend label per response.
    t_move : float
        End of the motion t_m, s.
    output : str, optional
        The output drawn; default the last.
    residual_only : bool
        Draw only t >= t_m, the rest position subtracted.
    title : str
        Figure title.
    profile : motion profile, optional
        Adds a panel with its velocity.
    """
    rows = 3 if profile is not None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(6.4, 2.4 * rows + 0.6), sharex=True)
    for response, label in zip(responses, labels, strict=True):
        t = response.time
        y = response.output(output)
        a = response.output_acceleration(output)
        if residual_only:
            keep = t >= t_move - 1e-12
            rest = response.model.rest_output(response.inputs[-1], output)
            t, y, a = t[keep], y[keep] - rest, a[keep]
        axes[0].plot(t, y, label=label, lw=1)
        axes[1].plot(t, a, label=label, lw=1)
    name = output or responses[0].output_names[-1]
    unit = responses[0].model.output_unit(name) or "output unit"
    axes[0].set_ylabel(f"{name}{' - rest' if residual_only else ''} ({unit})")
    axes[1].set_ylabel(f"{name}'' ({unit}/s²)")
    if profile is not None:
        t = np.linspace(0, responses[0].time[-1], 2000)
        axes[2].plot(t, profile.velocity(t), color="k", lw=1)
        axes[2].set_ylabel("input velocity (m/s)")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    save(fig, path)


def plot_spectrum(path: str | Path, sweeps: Sequence, labels: Sequence[str],
                  half_period: float | None = None, title: str = "") -> None:
    """RMS of the residual vibration versus the varied time (as Figure 2.12).

    Parameters
    ----------
    path : str or Path
        Where to write the figure.
    sweeps : sequence of SweepResult
    labels : sequence of str
        One legend label per sweep.
    half_period : float, optional
        t_1h, s: marks its multiples k t_1h with dotted lines.
    title : str
        Figure title.
    """
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 6), sharex=True)
    for result, label in zip(sweeps, labels, strict=True):
        axes[0].plot(result.values, result.rms_displacement, label=label)
        axes[1].plot(result.values, result.rms_acceleration, label=label)
    if half_period:
        top = max(float(np.max(r.values)) for r in sweeps)
        for k in range(1, int(top / half_period) + 1):
            for ax in axes:
                ax.axvline(k * half_period, color="grey", ls=":", lw=0.8)
            axes[0].annotate(f"{k}t1h", (k * half_period, 1), xycoords=("data", "axes fraction"),
                             fontsize=7, ha="center", va="bottom")
        axes[0].plot([], [], color="grey", ls=":", lw=0.8,
                     label=f"multiples k t1h of the half period t1h = {half_period:.4g} s")
    label = getattr(sweeps[0], "output_label", None)
    name, unit = label() if label is not None else ("output", "m")
    axes[0].set_ylabel(f"residual RMS of {name} - rest ({unit})")
    axes[1].set_ylabel(f"residual RMS of {name}'' ({unit}/s²)")
    axes[1].set_xlabel(f"{sweeps[0].parameter} (s)")
    axes[0].set_title(title, pad=14)
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    save(fig, path)


def axes(ax=None):
    """``ax`` itself, or the axes of a new figure (for the result objects' ``plot``).

    Parameters
    ----------
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    if ax is not None:
        return ax
    _, ax = plt.subplots(figsize=(6.4, 4))
    return ax
