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

from .interop import data_frame, time_response
from .model import LinearModel
from .text import column

__all__ = ["Response", "TimeHistory"]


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
        return self.model.output_row(index)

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

    def _signals(self) -> tuple[dict[str, tuple[np.ndarray, str]],
                                dict[str, tuple[np.ndarray, str]]]:
        """(outputs, inputs): name -> (samples, unit); the coordinates where the model has
        no outputs."""
        model = self.model
        if self.output_names:
            outputs = {name: (self.output(name), model.output_unit(name))
                       for name in self.output_names}
        else:
            outputs = {name: (self.q[:, j], "") for j, name in
                       enumerate(model.coordinate_names or
                                 [f"q{j + 1}" for j in range(self.q.shape[1])])}
        inputs = {name: (self.inputs[:, j], model.input_unit(name))
                  for j, name in enumerate(model.input_names)}
        return outputs, inputs

    def to_pandas(self):
        """The time history as a pandas DataFrame (pandas is optional).

        Returns
        -------
        pandas.DataFrame
            Columns ``t_s``, every output, then every input, each named with its unit
            (``x4_m``, ``z_m``; a model without outputs gives its coordinates), one row a
            sample: s and SI units.
        """
        signals = [item for group in self._signals() for item in group.items()]
        return data_frame(["t_s", *(column(name, unit) for name, (_, unit) in signals)],
                          np.column_stack([self.time, *(v for _, (v, _) in signals)]))

    def to_control(self):
        """The response as python-control's ``TimeResponseData`` (imported here).

        Returns
        -------
        control.TimeResponseData
            Times in s; the outputs (or the coordinates) and the inputs by name, SI.
        """
        outputs, inputs = self._signals()
        return time_response(self.time, {k: v for k, (v, _) in outputs.items()},
                             {k: v for k, (v, _) in inputs.items()},
                             title=f"{self.model.name} ({self.method})",
                             sysname=self.model.name)

    def plot(self, ax=None, *, path=None, output: str | None = None, label: str | None = None):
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


@dataclass(frozen=True, eq=False)
class TimeHistory:
    """Named signals sampled at the same times: a time history that is not a model's state.

    The result of a computation that yields signals rather than a model's coordinates
    (the regulator of a closed loop, a controlled move); like :class:`Response` it
    serialises, prints, draws and converts itself.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample times, s.
    signals : dict of str to ndarray
        Each signal's samples, shape (N,), in its unit.
    units : dict of str to str
        Each signal's unit (``"m/s^2"``, ``"rad/s"``; ``""`` where not known).
    title : str
        What the history is, for its text and plot.
    """

    time: np.ndarray = field(repr=False)
    signals: dict = field(repr=False)
    units: dict = field(default_factory=dict)
    title: str = ""

    def output(self, name: str) -> np.ndarray:
        """The samples of one signal.

        Parameters
        ----------
        name : str
            One of :attr:`signals`.

        Returns
        -------
        ndarray, shape (N,)
            In the signal's unit (:attr:`units`).
        """
        if name not in self.signals:
            from .errors import ResvibError

            raise ResvibError(f"name = {name!r}: not a signal of this history "
                              f"({', '.join(self.signals)})")
        return self.signals[name]

    def to_dict(self) -> dict:
        """The history as plain lists.

        Returns
        -------
        dict
            ``title``, ``time`` (s), ``signals`` (name -> list, in its unit) and ``units``.
        """
        return {"title": self.title, "time": self.time.tolist(),
                "signals": {k: np.asarray(v).tolist() for k, v in self.signals.items()},
                "units": {k: self.units.get(k, "") for k in self.signals}}

    def history(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the history, as a CSV holds it.

        Returns
        -------
        header : list of str
            ``t_s``, then each signal with its unit (``sensor_m_s2``).
        rows : list of list of float
            One row per sample: s, then each signal in its unit.
        """
        header = ["t_s", *(column(k, self.units.get(k, "")) for k in self.signals)]
        return header, np.column_stack([self.time, *self.signals.values()]).tolist()

    def to_pandas(self):
        """The history as a pandas DataFrame: the columns of :meth:`history`.

        Returns
        -------
        pandas.DataFrame
            ``t_s`` and each signal with its unit, one row a sample (pandas is optional).
        """
        return data_frame(*self.history())

    def to_control(self):
        """The history as python-control's ``TimeResponseData`` (imported here).

        Returns
        -------
        control.TimeResponseData
            Times in s; every signal an output, by name, in its unit.
        """
        return time_response(self.time, self.signals, title=self.title or None)

    def plot(self, ax=None, *, path=None):
        """Each signal against time, one panel a signal (they differ in unit).

        Parameters
        ----------
        ax : sequence of matplotlib axes, optional
            One per signal (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes, one per signal.
        """
        from . import plot

        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            count = len(self.signals)
            _, axes = plot.plt.subplots(count, 1, figsize=(7.0, 2.0 + 1.6 * count),
                                        sharex=True, squeeze=False)
            axes = list(axes[:, 0])
        for one, (name, values) in zip(axes, self.signals.items(), strict=True):
            unit = self.units.get(name, "")
            one.plot(self.time, values, lw=0.9)
            one.set_ylabel(f"{name} ({unit})" if unit else name)
            one.grid(alpha=0.3)
        axes[-1].set_xlabel("time (s)")
        if self.title:
            axes[0].set_title(self.title)
        return plot.finish(axes, path, created)

    def __str__(self) -> str:
        names = ", ".join(f"{k} ({self.units[k]})" if self.units.get(k) else k
                          for k in self.signals)
        span = (f"[{self.time[0]:.6g}, {self.time[-1]:.6g}] s" if self.time.size
                else "no samples")
        return f"{self.title or 'time history'}: {self.time.size} samples on {span}; {names}"
