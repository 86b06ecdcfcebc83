"""Maps over a grid: the residual RMS over (t_acc, t_dec) at a fixed motion time with a
mode's zero-residual curves (:func:`residual_map`), and the natural frequencies over
poses of a posable system (:func:`frequency_map`, a workspace map).

Both are computed by the chunk, here or on an executor's workers (the serial run's
numbers, :func:`resvib.parallel.map_chunks`). This room imports the engine.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_count, check_finite, check_positive
from ..parallel import chunk_slices, map_chunks
from .engine import CHUNK, ModalResidual, trapezoid_rms, trapezoid_spectrum

__all__ = ["FrequencyMap", "ResidualMap", "frequency_map", "residual_map"]


# ---------------------------------------------------------------- residual maps
@dataclass(frozen=True, eq=False)
class ResidualMap:
    """Residual RMS over a grid of (t_acc, t_dec) at a fixed motion time.

    Attributes
    ----------
    t_acc, t_dec : ndarray
        The grid axes, s.
    t_move : float
        The motion time, s (t_con = t_m - t_acc - t_dec; NaN where negative).
    rms_displacement : ndarray, shape (len(t_dec), len(t_acc))
        Residual window RMS of the judged output (output units: m or rad), NaN outside
        t_acc + t_dec <= t_m.
    spectrum : ndarray of complex, shape (len(t_dec), len(t_acc))
        J / d0 of mode :attr:`mode` (dimensionless): its zero curves Re = 0 and Im = 0
        cross where that mode's residual is exactly zero.
    mode : int
        The mode of :attr:`spectrum`.
    output : str
        The judged output.
    """

    t_acc: np.ndarray
    t_dec: np.ndarray
    t_move: float
    rms_displacement: np.ndarray
    spectrum: np.ndarray
    mode: int
    output: str

    def to_dict(self) -> dict:
        """Plain data: axes (s), ``t_move`` (s), RMS (output units, None outside), mode.

        Returns
        -------
        dict
            ``t_acc``, ``t_dec``, ``t_move`` (s), ``rms_displacement`` (rows per t_dec,
            output units; None outside the triangle), ``mode`` and ``output``.
        """
        rms = [[None if not np.isfinite(v) else float(v) for v in row]
               for row in self.rms_displacement]
        return {"t_acc": self.t_acc.tolist(), "t_dec": self.t_dec.tolist(),
                "t_move": self.t_move, "rms_displacement": rms, "mode": self.mode,
                "output": self.output}

    def plot(self, ax=None, *, path=None, marks: dict | None = None):
        """log10 RMS as filled contours, the zero curves of mode j's spectrum on top.

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        marks : dict of str to (t_acc, t_dec), optional
            Designs to mark (s).

        Returns
        -------
        The axes.
        """
        from .. import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        if created:
            _, ax = plot.plt.subplots(figsize=(6.4, 5.2))
        level = np.log10(np.where(self.rms_displacement > 0, self.rms_displacement, np.nan))
        filled = ax.contourf(self.t_acc, self.t_dec, level, 30, cmap="viridis")
        ax.figure.colorbar(filled, ax=ax, label=f"log10 residual RMS of {self.output}")
        inside = np.isfinite(self.rms_displacement)
        for part, style in ((self.spectrum.real, "-"), (self.spectrum.imag, "--")):
            ax.contour(self.t_acc, self.t_dec, np.where(inside, part, np.nan), [0.0],
                       colors="white", linestyles=style, linewidths=1.0)
        for name, (ta, td) in (marks or {}).items():
            ax.plot(ta, td, "o", ms=6, label=name)
        ax.set_xlabel("t_acc (s)")
        ax.set_ylabel("t_dec (s)")
        ax.set_title(f"t_m = {self.t_move:g} s; white: Re J = 0 (solid), Im J = 0 (dashed), "
                     f"mode {self.mode}", fontsize=9)
        if marks:
            ax.legend(fontsize=8)
        return plot.finish(ax, path, created)

    def __str__(self) -> str:
        best = np.nanargmin(self.rms_displacement)
        row, col = np.unravel_index(best, self.rms_displacement.shape)
        return (f"residual map at t_m = {self.t_move:g} s over {self.t_acc.size} x "
                f"{self.t_dec.size} (t_acc, t_dec): smallest RMS "
                f"{self.rms_displacement[row, col]:.6g} at t_acc {self.t_acc[col]:.6g} s, "
                f"t_dec {self.t_dec[row]:.6g} s")


def residual_map(engine: ModalResidual, t_move: float, t_acc, t_dec, mode: int = 1, *,
                 executor=None, chunk: int | None = None) -> ResidualMap:
    """Residual RMS over (t_acc, t_dec) at fixed t_m, with mode j's zero curves.

    Parameters
    ----------
    engine : ModalResidual
        The setup, travel and window.
    t_move : float
        Motion time, s.
    t_acc, t_dec : array_like
        Grid axes, s (> 0).
    mode : int
        The mode whose spectrum's zero curves are drawn.
    executor : concurrent.futures.Executor, optional
        Where the chunks of grid cells are computed (None: here); the numbers are those
        of the serial run with the same chunk (see :func:`resvib.parallel.map_chunks`).
    chunk : int, optional
        Cells per chunk (default that of :func:`resvib.design.sweep`).

    Returns
    -------
    ResidualMap
    """
    t_move = check_positive("t_move", t_move)
    ta = np.asarray(t_acc, dtype=float)
    td = np.asarray(t_dec, dtype=float)
    if np.any(ta <= 0) or np.any(td <= 0):
        raise ResvibError("t_acc and t_dec must be positive")
    mode = engine.check_modes([mode])[0]
    grid_a, grid_d = np.meshgrid(ta, td)
    tc = t_move - grid_a - grid_d
    inside = tc >= 0
    rms = np.full(grid_a.shape, np.nan)
    cells = grid_a[inside], tc[inside], grid_d[inside]
    slices = chunk_slices(cells[0].size, CHUNK if chunk is None else check_count("chunk", chunk))
    work = functools.partial(trapezoid_rms, engine.solver, engine.output_row, engine.weights,
                             engine.t_res)
    parts = map_chunks(work, (tuple(c[sl] for c in cells) for sl in slices), executor=executor,
                       total=len(slices), desc="map cells (chunks)")
    values = [part[0] for part in parts]
    rms[inside] = np.concatenate(values) if values else np.empty(0)
    lam = engine.eigenvalues[engine.first_index(mode)]
    return ResidualMap(ta, td, t_move, rms, trapezoid_spectrum(lam, grid_a, np.maximum(tc, 0),
                                                               grid_d), mode,
                       engine.setup.output)


# ---------------------------------------------------------------- pose maps
@dataclass(frozen=True, eq=False)
class FrequencyMap:
    """Natural frequencies over a grid of poses (a workspace map of a posable system).

    Attributes
    ----------
    pose : ndarray
        The angles of the joints not varied, rad (one per joint).
    joints : tuple of int
        The varied joints, 0-based, in grid-axis order.
    values : tuple of ndarray
        The angles of each varied joint, rad.
    frequencies_hz : ndarray, shape (len(values[0]), ..., count)
        The ``count`` lowest undamped natural frequencies at every grid pose, Hz.
    name : str
        The system's name.
    """

    pose: np.ndarray
    joints: tuple[int, ...]
    values: tuple[np.ndarray, ...]
    frequencies_hz: np.ndarray
    name: str = ""

    @property
    def f1(self) -> np.ndarray:
        """The lowest frequency at every grid pose, Hz."""
        return self.frequencies_hz[..., 0]

    def rows(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows): the varied angles (deg) and the frequencies (Hz), one row a pose.

        Returns
        -------
        header : list of str
            ``theta{j}_deg`` of the varied joints, then ``f1_hz`` ... ``f{count}_hz``.
        rows : list of list of float
            One row per grid pose (degrees and Hz).
        """
        count = self.frequencies_hz.shape[-1]
        header = [f"theta{j + 1}_deg" for j in self.joints] + [f"f{k + 1}_hz"
                                                                for k in range(count)]
        grids = np.meshgrid(*[np.degrees(v) for v in self.values], indexing="ij")
        flat = self.frequencies_hz.reshape(-1, count)
        rows = [[float(g.ravel()[i]) for g in grids] + flat[i].tolist()
                for i in range(flat.shape[0])]
        return header, rows

    def to_dict(self) -> dict:
        """The ``resvib map --json`` schema.

        Returns
        -------
        dict
            ``pose_deg`` (the fixed angles), ``joints`` (1-based), ``values_deg`` (one list
            per varied joint) and ``frequencies_hz`` (nested lists, grid shape x count).
        """
        return {"model": self.name, "pose_deg": np.degrees(self.pose).tolist(),
                "joints": [j + 1 for j in self.joints],
                "values_deg": [np.degrees(v).tolist() for v in self.values],
                "frequencies_hz": self.frequencies_hz.tolist()}

    def to_pandas(self):
        """The map as a pandas DataFrame: the columns of :meth:`rows` (pandas optional).

        Returns
        -------
        pandas.DataFrame
            One row a pose: the varied angles (deg) and the frequencies (Hz).
        """
        from ..interop import data_frame

        return data_frame(*self.rows())

    def plot(self, ax=None, *, path=None):
        """f1 against the varied angle (one joint) or as a filled contour map (two).

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes.
        """
        from .. import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        ax = plot.axes(ax)
        names = [f"θ{j + 1} (deg)" for j in self.joints]
        if len(self.joints) == 1:
            ax.plot(np.degrees(self.values[0]), self.f1, marker=".")
            ax.set_xlabel(names[0])
            ax.set_ylabel("f1 (Hz)")
        else:
            x, y = (np.degrees(v) for v in self.values[:2])
            field = ax.contourf(x, y, self.f1.reshape(x.size, y.size, -1)[..., 0].T, levels=20)
            ax.figure.colorbar(field, ax=ax, label="f1 (Hz)")
            ax.set_xlabel(names[0])
            ax.set_ylabel(names[1])
        fixed = ", ".join(f"θ{j + 1} = {np.degrees(a):.4g}°" for j, a in enumerate(self.pose)
                          if j not in self.joints)
        ax.set_title(f"{self.name}: f1 over poses" + (f" ({fixed})" if fixed else ""))
        ax.grid(True, alpha=0.3)
        return plot.finish(ax, path, created)

    def __str__(self) -> str:
        header, rows = self.rows()
        lines = ["".join(f"{h:>14}" for h in header)]
        lines += ["".join(f"{v:>14.6g}" for v in row) for row in rows]
        return "\n".join(lines)


def frequency_map(system, pose: Sequence[float], joints: dict[int, Sequence[float]],
                  count: int = 1, *, executor=None) -> FrequencyMap:
    """The ``count`` lowest natural frequencies over a grid of poses.

    Parameters
    ----------
    system : a posable system
        Anything with ``natural_frequencies(count, angles)`` (a
        :class:`~resvib.systems.frame3d.Frame3D`).
    pose : sequence of float
        Angles of every joint, rad; the varied joints' entries are replaced by the grid.
    joints : dict of int to sequence of float
        0-based joint -> its angles, rad (one or two joints; the grid is their product).
    count : int
        Frequencies kept per pose.
    executor : concurrent.futures.Executor, optional
        Where the poses are computed, a few at a time (None: here); the system must
        pickle.

    Returns
    -------
    FrequencyMap

    Raises
    ------
    ResvibError
        For a system without poses, a joint it does not have, an empty grid or more than
        two varied joints.
    """
    if not hasattr(system, "joints") or not hasattr(system, "natural_frequencies"):
        raise ResvibError(f"{getattr(system, 'name', system)!r}: has no joints to pose")
    base = np.array([check_finite(f"pose[{j}]", a) for j, a in enumerate(pose)])
    if base.size != len(system.joints):
        raise ResvibError(f"pose = {tuple(pose)!r}: expected {len(system.joints)} angles")
    if not 1 <= len(joints) <= 2:
        raise ResvibError(f"joints = {sorted(joints)!r}: vary one or two joints")
    order = tuple(joints)
    values = []
    for j in order:
        if not 0 <= j < base.size:
            raise ResvibError(f"joint = {j + 1}: the system has joints 1..{base.size}")
        grid = np.atleast_1d(np.asarray(joints[j], dtype=float))
        if grid.size == 0 or not np.all(np.isfinite(grid)):
            raise ResvibError(f"joint {j + 1}: give finite angles")
        values.append(grid)
    shape = tuple(v.size for v in values)
    poses = np.repeat(base[None, :], int(np.prod(shape)), axis=0)
    for j, grid in zip(order, np.meshgrid(*values, indexing="ij"), strict=True):
        poses[:, j] = grid.ravel()
    slices = chunk_slices(poses.shape[0], _POSES)
    work = functools.partial(_pose_chunk, system, int(count))
    parts = map_chunks(work, (poses[sl] for sl in slices), executor=executor,
                       total=len(slices), desc=f"poses (chunks of {_POSES})")
    out = np.concatenate(list(parts)).reshape(shape + (count,))
    return FrequencyMap(base, order, tuple(values), out, getattr(system, "name", ""))


#: Poses per chunk of a frequency map (each pose is one eigenproblem).
_POSES = 8


def _pose_chunk(system, count: int, poses: np.ndarray) -> np.ndarray:
    """The ``count`` lowest frequencies (Hz) at each pose (rad) of one chunk."""
    return np.array([system.natural_frequencies(count, angles, cache=False)
                     for angles in poses]).reshape(len(poses), count)
