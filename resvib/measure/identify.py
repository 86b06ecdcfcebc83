"""Modal identification: natural frequencies, damping ratios and modal constants of a machine
from its FRFs (:func:`identify_frf`) or its free decay or output-only record
(:func:`resvib.measure.decay.identify_decay`).

From FRFs: the least-squares complex-frequency method (:mod:`resvib.measure.lscf`) at every
model order up to ``order``, its stabilisation diagram and the automatic choice of the
physical poles (:mod:`resvib.measure.stabilisation`, criteria stated there and overridable),
or the poles nearest to given frequencies; then the modal constants by LSFD with lower and
upper residuals and each pole's uncertainty (:mod:`resvib.measure.lsfd`). The estimator is
resvib's own; its tests hold it to sdypy-ema's LSCF (order 60) on real FRFs and to
synthetic truths. The result (:class:`Identification`) prints, serialises, plots its
stabilisation diagram over the FRF and the measured against the synthesised FRF, and writes
the ``[modal]`` model file (:meth:`Identification.modal_toml`) in the gain convention of
:mod:`resvib.systems.modal`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_count
from ..interop import data_frame
from ..systems.modal import ModalMode, ModalSystem
from .frf import FRFSet
from .lscf import lscf_poles
from .lsfd import lsfd, pole_uncertainty
from .stabilisation import Criteria, Diagram, diagram, poles_near, select_poles
from .units import derivative_order

__all__ = ["IdentifiedMode", "Identification", "identify_frf", "DEFAULT_ORDER"]

#: The default highest model order of the FRF estimator (pole pairs; sdypy-ema's
#: ``pol_order_high`` of its tutorial).
DEFAULT_ORDER = 60

#: The lines either side of a peak over which the synthesised FRF is compared.
PEAK_LINES = 5


@dataclass(frozen=True)
class IdentifiedMode:
    """One identified mode.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency, Hz.
    damping : float
        Damping ratio (dimensionless).
    frequency_std_hz : float
        One standard deviation of the natural frequency, Hz (NaN where not estimated).
    damping_std : float
        One standard deviation of the damping ratio (dimensionless).
    stable_orders : int
        How many model orders gave a stable pole of the mode.
    frequency_spread_hz : float
        Standard deviation of the natural frequency over those orders, Hz.
    damping_spread : float
        Standard deviation of the damping ratio over those orders (dimensionless).
    constants : ndarray of complex, shape (points,)
        The modal constants (receptance residues, (response displacement unit)/(input
        unit) times rad/s; empty for a free decay).
    fit_error : float
        Largest ``|H_synthesised - H|`` over the lines within 5 of the peak, relative to
        the largest ``|H|`` there (dimensionless; NaN for a free decay).
    """

    frequency_hz: float
    damping: float
    frequency_std_hz: float
    damping_std: float
    stable_orders: int
    frequency_spread_hz: float
    damping_spread: float
    constants: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    fit_error: float = float("nan")

    @property
    def pole(self) -> complex:
        """The pole, rad/s (``-zeta w_n + i w_n sqrt(1 - zeta^2)``)."""
        w = 2 * np.pi * self.frequency_hz
        return complex(-self.damping * w, w * np.sqrt(max(1 - self.damping**2, 0.0)))

    def gains(self) -> np.ndarray:
        """The mode's gains for a force input, m/(N s^2) (the [modal] convention).

        ``y(s) = g F(s) / (s^2 + 2 zeta w s + w^2)`` has the residue ``g / (2 i w_d)`` at
        the pole; ``g`` is the real number whose residue is nearest the measured constant
        ``A`` (``g = Re(2 i w_d A)``; the rest is the mode's complexity).

        Returns
        -------
        ndarray, shape (points,)
            In the response's displacement unit per input unit per s^2.
        """
        return (2j * self.pole.imag * self.constants).real


_TABLE = ("mode", "natural_frequency_hz", "natural_frequency_std_hz", "damping_ratio",
          "damping_ratio_std", "stable_orders", "frequency_spread_hz", "damping_spread",
          "fit_error")


@dataclass(frozen=True)
class Identification:
    """Modes identified from a measurement, with how they were found.

    Attributes
    ----------
    modes : tuple of IdentifiedMode
        By rising frequency (or in the order of the given frequencies).
    method : str
        ``"lscf"``, ``"era"`` (free decay) or ``"ssi-cov"`` (output-only).
    band : (float, float)
        The band fitted, Hz.
    order : int
        The highest model order.
    selection : str
        How the modes were chosen (``"automatic"`` or the frequencies given).
    criteria : Criteria
        The stabilisation criteria.
    diagram : Diagram
        The stabilisation diagram.
    points : tuple of str
        The measured points (FRFs) or channels.
    source : str
        What was read.
    unit : str
        The FRFs' SI unit (or the channels').
    frequency : ndarray
        The FRFs' frequency lines, Hz (the PSD's for a record).
    measured : ndarray of complex, shape (points, n)
        The FRFs (for a record: the Welch PSD, its unit squared per Hz).
    synthesised : ndarray of complex, shape (points, n)
        The identified model's FRFs, in the units of ``measured`` (empty for a record).
    notes : tuple of str
        What was done and what to know (units converted, orders cut, PSD cross-check).
    """

    modes: tuple
    method: str
    band: tuple[float, float]
    order: int
    selection: str
    criteria: Criteria
    diagram: Diagram
    points: tuple[str, ...]
    source: str
    unit: str
    frequency: np.ndarray
    measured: np.ndarray
    synthesised: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def has_gains(self) -> bool:
        """Whether the modes' gains are known (an FRF of a known force input)."""
        return self.method == "lscf" and self.unit.endswith("/N")

    def table(self) -> tuple[list[str], list[list]]:
        """(header, rows) of the modes, one row a mode (the ``--csv`` table).

        Returns
        -------
        header : list of str
            The columns of :data:`_TABLE`, then the modal constant of each point
            (``constant_re_<point>``, ``constant_im_<point>``) where there are any.
        rows : list of list
            Hz, dimensionless, counts; the constants in the receptance's unit times rad/s.
        """
        header = list(_TABLE)
        with_constants = any(m.constants.size for m in self.modes)
        if with_constants:
            for p in self.points:
                header += [f"constant_re_{p}", f"constant_im_{p}"]
        rows = []
        for j, m in enumerate(self.modes, start=1):
            row = [j, m.frequency_hz, m.frequency_std_hz, m.damping, m.damping_std,
                   m.stable_orders, m.frequency_spread_hz, m.damping_spread, m.fit_error]
            if with_constants:
                for a in m.constants:
                    row += [float(a.real), float(a.imag)]
            rows.append([float(v) if isinstance(v, (float, np.floating)) else v
                         for v in row])
        return header, rows

    def to_pandas(self):
        """The modes as a pandas DataFrame (the columns of :meth:`table`).

        Returns
        -------
        pandas.DataFrame
            One row a mode (Hz, dimensionless; pandas is optional).
        """
        return data_frame(*self.table())

    def to_dict(self) -> dict:
        """The identification as plain data (the ``--json`` schema).

        Returns
        -------
        dict
            ``modes`` (each: ``natural_frequency_hz``, ``damping_ratio``, their ``_std``,
            ``stable_orders``, the spreads over the orders, ``fit_error``, ``constants``
            as ``[re, im]`` per point in the receptance's unit times rad/s, and ``gains``
            in m/(N s^2) where known), ``method``, ``band_hz``, ``order``, ``selection``,
            ``criteria``, ``points``, ``source``, ``unit``, ``notes``.
        """
        modes = []
        for m in self.modes:
            item = {"natural_frequency_hz": m.frequency_hz, "natural_frequency_std_hz":
                    _plain(m.frequency_std_hz), "damping_ratio": m.damping,
                    "damping_ratio_std": _plain(m.damping_std),
                    "stable_orders": m.stable_orders,
                    "frequency_spread_hz": _plain(m.frequency_spread_hz),
                    "damping_spread": _plain(m.damping_spread),
                    "fit_error": _plain(m.fit_error)}
            if m.constants.size:
                item["constants"] = [[float(a.real), float(a.imag)] for a in m.constants]
            if self.has_gains:
                item["gains"] = m.gains().tolist()
            modes.append(item)
        return {"modes": modes, "method": self.method, "band_hz": list(self.band),
                "order": self.order, "selection": self.selection,
                "criteria": self.criteria.to_dict(), "points": list(self.points),
                "source": self.source, "unit": self.unit, "notes": list(self.notes)}

    @property
    def _kind(self) -> str:
        kind = "FRF" if self.method == "lscf" else "channel"
        return kind + ("s" if len(self.points) != 1 else "")

    def __str__(self) -> str:
        lines = [f"{len(self.modes)} mode(s) identified by {self.method.upper()} from "
                 f"{self.source} ({len(self.points)} {self._kind} in {self.unit}), band "
                 f"{self.band[0]:g}..{self.band[1]:g} Hz, orders 1..{self.order}, "
                 f"{self.selection}",
                 f"{'mode':>4} {'f_n (Hz)':>11} {'+/- (Hz)':>9} {'zeta':>10} {'+/-':>9} "
                 f"{'stable':>7} {'fit err':>8}"]
        orders = np.unique(self.diagram.order).size
        for j, m in enumerate(self.modes, start=1):
            lines.append(f"{j:>4} {m.frequency_hz:>11.4f} {_g(m.frequency_std_hz, 2):>9} "
                         f"{m.damping:>10.3e} {_g(m.damping_std, 2):>9} "
                         f"{m.stable_orders:>3}/{orders:<3} "
                         f"{'' if np.isnan(m.fit_error) else f'{100 * m.fit_error:.1f} %':>8}")
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def plot(self, ax=None, *, path=None):
        """The stabilisation diagram over the FRFs, and the measured against the
        synthesised FRFs (a record: the diagram over its PSD).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The two axes.
        """
        from .. import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        if created:
            _, ax = plot.plt.subplots(2, 1, figsize=(7.5, 7.5), sharex=True)
        top, bottom = ax[0], ax[1]
        f = self.frequency
        magnitude = np.abs(self.measured)
        magnitude = np.where(magnitude > 0, magnitude, np.nan)
        twin = top.twinx()
        for row in magnitude:
            twin.semilogy(f, row, color="0.75", lw=0.8)
        twin.set_ylabel(f"|H| ({self.unit})" if self.method == "lscf"
                        else f"PSD ({self.unit})^2/Hz")
        d = self.diagram
        styles = {"o": ("o", "0.6", "new"), "f": ("^", "tab:orange", "frequency stable"),
                  "d": ("s", "tab:blue", "and damping"), "s": ("+", "tab:red", "stable")}
        for status, (marker, colour, label) in styles.items():
            pick = d.status == status
            top.plot(d.frequency_hz[pick], d.order[pick], marker, color=colour, ms=4,
                     mfc="none" if marker != "+" else colour, ls="", label=label)
        for m in self.modes:
            top.axvline(m.frequency_hz, color="k", lw=0.6, ls=":")
        top.set_ylabel("model order")
        top.set_zorder(twin.get_zorder() + 1)
        top.patch.set_visible(False)
        top.legend(fontsize=7, loc="upper left")
        top.set_title(f"stabilisation diagram ({self.method.upper()}, "
                      f"{len(self.modes)} modes chosen)", fontsize=9)
        if self.synthesised.size:
            for j, name in enumerate(self.points):
                line, = bottom.semilogy(f, magnitude[j], lw=0.9, label=f"{name} measured")
                bottom.semilogy(f, np.abs(self.synthesised[j]), "--", lw=0.9,
                                color=line.get_color(), label=f"{name} synthesised")
            bottom.set_ylabel(f"|H| ({self.unit})")
        else:
            for j, name in enumerate(self.points):
                bottom.semilogy(f, magnitude[j], lw=0.9, label=f"{name} Welch PSD")
            bottom.set_ylabel(f"PSD ({self.unit})^2/Hz")
        for m in self.modes:
            bottom.axvline(m.frequency_hz, color="k", lw=0.6, ls=":")
        bottom.set_xlim(self.band)
        bottom.set_xlabel("frequency (Hz)")
        bottom.legend(fontsize=7, ncol=2)
        bottom.grid(True, which="both", alpha=0.3)
        return plot.finish(ax, path, created)

    def modal_toml(self, *, name: str = "machine (identified)", command: str = "") -> str:
        """The ``[modal]`` model file of the identified modes.

        For FRFs of a force input (unit ``.../N``) the input is ``"force"`` (N) and each
        mode's ``gains`` are :meth:`IdentifiedMode.gains`, one per FRF, in m/(N s^2): each
        FRF is an output (with a roving hammer and a fixed sensor, reciprocity makes the
        excitation points the outputs). Otherwise (a free decay) the gains are unknown and
        left out.

        Parameters
        ----------
        name : str
            The model's name.
        command : str
            The command that identified it, for the provenance comment.

        Returns
        -------
        str
            TOML text.
        """
        what = command or f"resvib.measure ({self.source})"
        response = (self.unit[1:].split(")")[0] if self.unit.startswith("(") else
                    self.unit.split("/")[0]) if self.method == "lscf" else self.unit
        comment = [f"identified by {what} ({self.method}, band {self.band[0]:g}.."
                   f"{self.band[1]:g} Hz, orders 1..{self.order}, {self.selection})"]
        if not self.has_gains:
            comment.append("the gains are unknown (identified from a free decay or a record "
                           "without a known input)")

        modes = tuple(ModalMode(m.frequency_hz, m.damping,
                                tuple(float(g) for g in m.gains()) if self.has_gains else None,
                                _plain(m.frequency_std_hz), _plain(m.damping_std))
                      for m in self.modes)
        points = tuple(self.points)
        system = ModalSystem(modes, "force" if self.has_gains else "axis",
                             "N" if self.has_gains else "m", points, (response,) * len(points),
                             (derivative_order(response),) * len(points), name=name)
        return system.to_toml("\n".join(comment))


def _plain(value: float):
    return None if value is None or not np.isfinite(value) else float(value)


def _g(value: float, digits: int) -> str:
    return "-" if not np.isfinite(value) else f"{value:.{digits}g}"


def check_band(band, low: float, high: float, where: str = "band") -> tuple[float, float]:
    """A band ``(f1, f2)`` checked against the data's range ``[low, high]``, Hz.

    Parameters
    ----------
    band : (float, float) or None
        The band, Hz; None is the whole range.
    low, high : float
        The data's lowest and highest frequency, Hz.
    where : str
        The parameter's name for the message.

    Returns
    -------
    (float, float)
        Hz.

    Raises
    ------
    ResvibError
        Unless ``low <= f1 < f2 <= high``.
    """
    if band is None:
        return float(low), float(high)
    try:
        f1, f2 = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ResvibError(f"{where} = {band!r}: give (f1, f2) in Hz") from None
    if not (np.isfinite(f1) and np.isfinite(f2) and 0 <= f1 < f2):
        raise ResvibError(f"{where} = {band!r}: needs 0 <= f1 < f2 (Hz)")
    if f1 < low - 1e-9 * high or f2 > high * (1 + 1e-9):
        raise ResvibError(f"{where} = {f1:g}..{f2:g} Hz: outside the data's "
                          f"{low:g}..{high:g} Hz")
    return f1, f2


def identify_frf(frf: FRFSet, *, band=None, order: int = DEFAULT_ORDER, frequencies=None,
                 criteria: Criteria | None = None) -> Identification:
    """Identify the modes of a set of FRFs (LSCF poles, LSFD modal constants).

    Parameters
    ----------
    frf : FRFSet
        The FRFs (:mod:`resvib.measure.frf`).
    band : (float, float), optional
        The band fitted, Hz (default the FRFs' whole axis above 0 Hz).
    order : int
        The highest model order, pole pairs (default 60).
    frequencies : sequence of float, optional
        Approximate natural frequencies, Hz: the modes nearest to them instead of the
        automatic choice.
    criteria : Criteria, optional
        The stabilisation and selection criteria (default the stated ones).

    Returns
    -------
    Identification

    Raises
    ------
    ResvibError
        For a bad band or order, no stable mode, or a given frequency without a pole.
    """
    criteria = criteria or Criteria()
    order = check_count("order", order)
    f = frf.frequency
    positive = f[f > 0]
    if positive.size < 4:
        raise ResvibError(f"{frf.source}: fewer than 4 frequency lines above 0 Hz")
    band = check_band(band, positive[0], f[-1])
    poles = lscf_poles(f, frf.values, band=band, order=order)
    d = diagram(poles, criteria)
    if frequencies is None:
        chosen = select_poles(d, criteria)
        selection = (f"modes chosen automatically (stable in >= "
                     f"{100 * criteria.stable_orders:g} % of the orders)")
    else:
        targets = [float(v) for v in frequencies]
        chosen = poles_near(d, targets, criteria)
        selection = "modes nearest to " + ", ".join(f"{v:g}" for v in targets) + " Hz"
    if not chosen:
        raise ResvibError(f"{frf.source}: no mode is stable in >= "
                          f"{100 * criteria.stable_orders:g} % of orders 1..{order} in "
                          f"{band[0]:g}..{band[1]:g} Hz; raise --order, or choose the "
                          "modes with --frequencies or --select stable_orders=...")
    p = np.array([c.pole for c in chosen])
    fit = lsfd(f, frf.values, p, derivative_order=frf.derivative_order, band=band)
    sf, sz = pole_uncertainty(f, frf.values, p, fit, derivative_order=frf.derivative_order,
                              lines=PEAK_LINES)
    modes = []
    for r, c in enumerate(chosen):
        k = int(np.argmin(np.abs(f - c.frequency_hz)))
        near = slice(max(k - PEAK_LINES, 0), k + PEAK_LINES + 1)
        ok = f[near] > 0
        err = np.abs(fit.synthesised[:, near][:, ok] - frf.values[:, near][:, ok]).max()
        modes.append(IdentifiedMode(c.frequency_hz, c.damping, float(sf[r]), float(sz[r]),
                                    c.stable_orders, c.frequency_spread_hz, c.damping_spread,
                                    fit.constants[:, r],
                                    float(err / np.abs(frf.values[:, near][:, ok]).max())))
    notes = list(frf.notes)
    df = np.diff(f).min()
    narrow = [2 * m.damping * m.frequency_hz for m in modes
              if 2 * m.damping * m.frequency_hz < df]
    if narrow:
        notes.append(f"{len(narrow)} of {len(modes)} modes have half-power bandwidths "
                     f"({min(narrow):.2g}..{max(narrow):.2g} Hz) below the line spacing "
                     f"({df:g} Hz): these data do not establish their damping ratios")
    top = int(poles.orders.max())
    return Identification(tuple(modes), "lscf", band, top, selection, criteria, d,
                          frf.points, frf.source, frf.unit, f, frf.values, fit.synthesised,
                          tuple(notes))
