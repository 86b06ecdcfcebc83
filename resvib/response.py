"""The time response of a LinearModel: one object that carries its data and plots itself.

In the manner of python-control's ``TimeResponseData``: sample times, coordinates,
velocities, accelerations, the input signals and the model (for its names), plus the
solution method. Every solver returns one; closed loops return a subclass that adds the
loop's signals (:class:`resvib.control.loop.LoopResponse`). This room imports the model
only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import LinearModel

__all__ = ["Response"]


def _weighted(values: np.ndarray, row: np.ndarray) -> np.ndarray:
    """values @ row over the non-zero weights only (an output of a large model is sparse)."""
    nonzero = np.flatnonzero(row)
    if nonzero.size * 4 < row.size:
        return values[:, nonzero] @ row[nonzero]
    return values @ row


@dataclass(frozen=True, eq=False)
class Response:
    """Time response of a LinearModel.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample times, s.
    q, qd, qdd : ndarray, shape (N, n)
        Coordinates, their velocities and accelerations (SI units). A solver may pass
        for ``qdd`` a callable that computes the accelerations: they are then computed
        on first access of ``qdd`` (and kept), and :meth:`output_acceleration` asks the
        callable's ``along(row)`` for one output without forming them all.
    inputs : ndarray, shape (N, m)
        Input signals w at the sample times (SI units: m, rad or N).
    model : LinearModel
        The simulated model (names of inputs, outputs and coordinates).
    method : str
        The solution method.
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray = field(repr=False)
    inputs: np.ndarray
    model: LinearModel = field(repr=False)
    method: str = "exact"

    def __post_init__(self) -> None:
        if callable(self.qdd):  # computed on first access (see __getattr__)
            object.__setattr__(self, "_qdd_source", self.qdd)
            object.__delattr__(self, "qdd")

    def __getattr__(self, name: str):
        source = self.__dict__.get("_qdd_source") if name == "qdd" else None
        if source is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        value = np.asarray(source())
        object.__setattr__(self, "qdd", value)
        return value

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the model's outputs."""
        return self.model.output_names

    def output(self, name: str | None = None) -> np.ndarray:
        """Output y(t) (default: the last output), shape (N,), its units (m or rad).

        Parameters
        ----------
        name : str, optional
            One of the model's outputs; default the last.

        Returns
        -------
        ndarray, shape (N,)
            In the output's unit (m or rad).
        """
        return _weighted(self.q, self._row(name))

    def output_velocity(self, name: str | None = None) -> np.ndarray:
        """Time derivative of the output, shape (N,), per s.

        Parameters
        ----------
        name : str, optional
            One of the model's outputs; default the last.

        Returns
        -------
        ndarray, shape (N,)
            In the output's unit per s (m/s or rad/s).
        """
        return _weighted(self.qd, self._row(name))

    def output_acceleration(self, name: str | None = None) -> np.ndarray:
        """Second time derivative of the output, shape (N,), per s^2.

        Parameters
        ----------
        name : str, optional
            One of the model's outputs; default the last.

        Returns
        -------
        ndarray, shape (N,)
            In the output's unit per s^2 (m/s^2 or rad/s^2).
        """
        row = self._row(name)
        source = self.__dict__.get("_qdd_source")
        if "qdd" not in self.__dict__ and hasattr(source, "along"):
            return source.along(row)
        return self.qdd @ row

    def _row(self, name: str | None) -> np.ndarray:
        index = len(self.output_names) - 1 if name is None else self.model.output_index(name)
        return self.model.output_matrix[index]

    def to_dict(self) -> dict:
        """The histories as plain lists: time (s), every output and its acceleration.

        Returns
        -------
        dict
            ``{"model", "method", "time", "outputs": {name: [...]},
            "output_accelerations": {name: [...]}, "inputs": {name: [...]}}``.
        """
        return {
            "model": self.model.name, "method": self.method, "time": self.time.tolist(),
            "outputs": {name: self.output(name).tolist() for name in self.output_names},
            "output_accelerations": {name: self.output_acceleration(name).tolist()
                                     for name in self.output_names},
            "inputs": {name: self.inputs[:, j].tolist()
                       for j, name in enumerate(self.model.input_names)},
        }

    def plot(self, ax=None, path=None, output: str | None = None, label: str | None = None):
        """Draw one output against time on ``ax`` (a new figure without one); return ax.

        As python-control's ``TimeResponseData.plot``, with a file: ``path`` writes the
        figure (``response.plot(path="x.png")``, or ``response.plot("x.png")``).

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        output : str, optional
            One of the model's outputs; default the last.
        label : str, optional
            Legend label; default the output's name and the method.

        Returns
        -------
        matplotlib Axes
        """
        from .plot import axes, finish, target

        ax, path = target(ax, path)
        created = ax is None
        ax = axes(ax)
        name = output or self.output_names[-1]
        unit = self.model.output_unit(name)
        ax.plot(self.time, self.output(output), label=label or f"{name} ({self.method})",
                lw=1)
        ax.set(xlabel="time (s)", ylabel=f"{name} ({unit})" if unit else name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return finish(ax, path, created)

    def __str__(self) -> str:
        span = f"{self.time[0]:.6g} ... {self.time[-1]:.6g} s" if self.time.size else "empty"
        return (f"Response of {self.model.name!r} by {self.method}: {self.time.size} samples, "
                f"{span}; outputs {', '.join(self.output_names)}")
