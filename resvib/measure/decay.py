"""Modes of a free decay or an output-only record: the eigensystem realisation algorithm
(ERA; Juang and Pappa, 1985) with Welch PSD peaks as a cross-check.

A free decay ``y_k = C A^k x_0`` is its own impulse-like response; an output-only record
driven by broadband noise has output correlations ``R_k = E[y_{t+k} y_t^T]`` of the same
form, and ERA on them is the covariance-driven stochastic subspace method (SSI-cov, as in
pyOMA). Either sequence fills a block Hankel matrix ``H_0``; its leading singular vectors
(the eigenvectors of the Gram matrix ``H_0 H_0^T``, cheap for long records) give the
observability matrix ``O = U S^(1/2)`` at every order at once (nested truncations), and
``A = O_up^+ O_down`` (its shift invariance) gives the discrete poles ``z``, the continuous
``p = log(z) / dt``. Before that the record is low-pass filtered and decimated to about four
samples per period of the band's top (:func:`scipy.signal.resample_poly`) so that the Hankel
matrix spans several periods of the lowest mode. Each pole's vector is its complex amplitude
in every channel at the first sample (normalisation-free), which the stabilisation compares
across orders (:mod:`resvib.measure.stabilisation`). The stability measure of a mode is the
spread of its natural frequency and damping over the stable orders.

The Welch PSD (:func:`scipy.signal.welch`) is computed beside it; every identified mode
without a PSD peak within two of its bins is named in the notes, as is every strong PSD peak
(within 20 dB of the largest) that no mode explains.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg
import scipy.signal

from ..errors import ResvibError, check_count
from .identify import Identification, IdentifiedMode, check_band
from .lscf import PoleSet
from .stabilisation import Criteria, diagram, poles_near, select_poles

__all__ = ["DECAY_KINDS", "identify_decay", "identify_recording"]

#: What a record is: a free decay (ERA on the samples) or an output-only record
#: (ERA on the output correlations, SSI-cov).
DECAY_KINDS = ("decay", "ambient")

#: The default highest model order of the time-domain estimator (pole pairs).
DEFAULT_DECAY_ORDER = 20


def _uniform(time: np.ndarray, where: str) -> float:
    if time.ndim != 1 or time.size < 16:
        raise ResvibError(f"{where}: the time axis must be one row of at least 16 samples")
    if not np.all(np.isfinite(time)):
        raise ResvibError(f"{where}: the time axis holds NaN or infinite values")
    steps = np.diff(time)
    dt = float(np.median(steps))
    if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-3 * dt:
        raise ResvibError(f"{where}: the sampling is not uniform within 0.1 % (steps "
                          f"{steps.min():.6g}..{steps.max():.6g} s)")
    return dt


def _realisation(sequence: np.ndarray, rows: int, order: int, dt: float):
    """Poles and vectors of every order 1..order from a (n, channels) sequence."""
    n, ch = sequence.shape
    columns = n - rows
    hankel = np.lib.stride_tricks.sliding_window_view(sequence, (rows, ch))[:columns, 0]
    hankel = hankel.reshape(columns, rows * ch).T                 # (rows ch, columns)
    gram = hankel @ hankel.T
    values, vectors = scipy.linalg.eigh(gram)
    values, vectors = values[::-1], vectors[:, ::-1]
    states = min(2 * order, rows * ch - ch)
    values = np.maximum(values[:states], values[0] * 1e-30)
    obs = vectors[:, :states] * np.sqrt(np.sqrt(values))
    x0 = (vectors[:, :states].T @ hankel[:, 0]) / np.sqrt(np.sqrt(values))
    orders, poles, vecs = [], [], []
    for k in range(1, states // 2 + 1):
        o = obs[:, :2 * k]
        a = np.linalg.lstsq(o[:-ch], o[ch:], rcond=None)[0]
        z, psi = np.linalg.eig(a)
        keep = (z.imag > 0) & (np.abs(z) > 0)
        amplitude = np.linalg.solve(psi, x0[:2 * k])
        shapes = (o[:ch] @ psi) * amplitude[None, :]
        orders.append(k)
        poles.append(np.log(z[keep]) / dt)
        vecs.append(shapes[:, keep])
    return np.array(orders), poles, vecs


def identify_decay(time, values, *, kind: str = "decay", band=None, order: int | None = None,
                   frequencies=None, criteria: Criteria | None = None,
                   channels: Sequence[str] | None = None, unit: str = "1",
                   source: str = "array") -> Identification:
    """Identify the modes of a free decay or an output-only record.

    Parameters
    ----------
    time : array_like, shape (n,)
        Sample times, s (uniform within 0.1 %).
    values : array_like, shape (n,) or (n, channels)
        The channels' samples, in the units of ``unit``.
    kind : {"decay", "ambient"}
        A free decay (ERA on the samples) or an output-only record (on its correlations).
    band : (float, float), optional
        The band, Hz (default 0 Hz to the Nyquist frequency).
    order : int, optional
        The highest model order, pole pairs (default 20).
    frequencies : sequence of float, optional
        Approximate natural frequencies, Hz, instead of the automatic choice.
    criteria : Criteria, optional
        The stabilisation and selection criteria.
    channels : sequence of str, optional
        The channel names.
    unit : str
        The channels' SI unit (for the PSD's label).
    source : str
        What the samples came from.

    Returns
    -------
    Identification
        Method ``"era"`` or ``"ssi-cov"``; no modal constants or gains (the input is
        unknown); the uncertainty is the spread over the stable orders.

    Raises
    ------
    ResvibError
        For non-uniform sampling, NaN, a bad band or order, or no stable mode.
    """
    if kind not in DECAY_KINDS:
        raise ResvibError(f"kind = {kind!r}: use one of {', '.join(DECAY_KINDS)}")
    criteria = criteria or Criteria()
    order = check_count("order", DEFAULT_DECAY_ORDER if order is None else order)
    t = np.asarray(time, dtype=float)
    y = np.asarray(values, dtype=float)
    y = y[:, None] if y.ndim == 1 else y
    if y.ndim != 2 or y.shape[0] != t.size:
        raise ResvibError(f"{source}: {y.shape[0]} samples for {t.size} times; they must "
                          "be as many")
    if not np.all(np.isfinite(y)):
        raise ResvibError(f"{source}: the record holds NaN or infinite values")
    dt = _uniform(t, source)
    nyquist = 0.5 / dt
    f1, f2 = check_band(band, 0.0, nyquist)
    names = tuple(channels) if channels is not None else tuple(
        f"channel_{j}" for j in range(1, y.shape[1] + 1))
    notes = []
    q = max(1, int(np.floor(nyquist / (2.0 * f2))))
    work = y - y.mean(axis=0) if kind == "ambient" else y
    if q > 1:
        work = scipy.signal.resample_poly(work, 1, q, axis=0)
        notes.append(f"decimated by {q} to {1 / (q * dt):.6g} Hz before the realisation")
    step = q * dt
    if kind == "ambient":
        n = work.shape[0]
        spectrum = np.fft.rfft(work, n=2 * n, axis=0)
        lags = min(n // 2, 4 * 2 * order + 64)
        sequence = np.fft.irfft(spectrum * np.conj(spectrum[:, :1]), axis=0)[:lags] / n
    else:
        sequence = work
    rows = max(2 * order // work.shape[1] + 2, int(np.ceil(2 / (f1 * step))) if f1 > 0
               else 0, 2 * order + 2)
    rows = min(rows, sequence.shape[0] // 2)
    if rows * work.shape[1] < 2 * order + work.shape[1]:
        raise ResvibError(f"order = {order}: the record is too short for it (at most "
                          f"{(rows * work.shape[1] - work.shape[1]) // 2})")
    orders, poles, vecs = _realisation(sequence, rows, order, step)
    method = "era" if kind == "decay" else "ssi-cov"
    d = diagram(PoleSet(orders, poles, vecs, method, (f1, f2)), criteria)
    if frequencies is None:
        chosen = select_poles(d, criteria)
        selection = (f"modes chosen automatically (stable in >= "
                     f"{100 * criteria.stable_orders:g} % of the orders)")
    else:
        chosen = poles_near(d, [float(v) for v in frequencies], criteria)
        selection = "modes nearest to " + ", ".join(f"{float(v):g}" for v in frequencies) \
            + " Hz"
    if not chosen:
        raise ResvibError(f"{source}: no mode is stable in >= "
                          f"{100 * criteria.stable_orders:g} % of orders 1..{order} in "
                          f"{f1:g}..{f2:g} Hz; narrow the band to the modes (--band) or "
                          "choose them with --frequencies")
    modes = tuple(IdentifiedMode(c.frequency_hz, c.damping, c.frequency_spread_hz,
                                 c.damping_spread, c.stable_orders, c.frequency_spread_hz,
                                 c.damping_spread) for c in chosen)
    notes.append("uncertainty: the spread over the stable orders")
    segment = min(y.shape[0], max(256, 2 ** int(np.floor(np.log2(y.shape[0] / 4)))))
    fw, psd = scipy.signal.welch(y, fs=1 / dt, nperseg=segment, axis=0)
    psd = psd.T
    inside = (fw >= f1) & (fw <= f2)
    total = psd.sum(axis=0)
    peaks, _ = scipy.signal.find_peaks(np.where(inside, total, 0))
    bin_hz = fw[1] - fw[0]
    for m in modes:
        if not peaks.size or np.min(np.abs(fw[peaks] - m.frequency_hz)) > 2 * bin_hz:
            notes.append(f"{m.frequency_hz:.5g} Hz: no Welch PSD peak within 2 bins "
                         f"({2 * bin_hz:.3g} Hz)")
    strong = peaks[total[peaks] >= 0.01 * total[peaks].max()] if peaks.size else peaks
    for k in strong:
        if all(abs(fw[k] - m.frequency_hz) > 2 * bin_hz for m in modes):
            notes.append(f"Welch PSD peak at {fw[k]:.4g} Hz (within 20 dB of the largest) "
                         "matches no identified mode")
    return Identification(modes, method, (f1, f2), int(orders.max()), selection, criteria, d,
                          names, source, unit, fw, psd, np.zeros((0, 0), complex),
                          tuple(notes))


def identify_recording(paths, *, units=None, kind: str = "decay", band=None,
                       order: int | None = None, frequencies=None,
                       criteria: Criteria | None = None) -> Identification:
    """Identify the modes of recorded time histories (read by
    :func:`resvib.measure.readers.read_recording`).

    Parameters
    ----------
    paths : sequence of path
        One recording (its channels identified together).
    units : str or dict, optional
        The channels' units where the file states none.
    kind : {"decay", "ambient"}
        A free decay or an output-only record.
    band : (float, float), optional
        Hz.
    order : int, optional
        The highest model order, pole pairs.
    frequencies : sequence of float, optional
        Approximate natural frequencies, Hz.
    criteria : Criteria, optional
        The stabilisation and selection criteria.

    Returns
    -------
    Identification

    Raises
    ------
    ResvibError
        For more than one recording, or a recording the reader refuses.
    """
    paths = list(paths)
    if len(paths) != 1:
        raise ResvibError("identify: give one recording (its channels are identified "
                          "together)")
    try:
        from .readers import read_recording
    except ImportError:
        raise ResvibError(f"{paths[0]}: reading time histories needs "
                          "resvib.measure.readers (issue 19 item 1)") from None
    rec = read_recording(paths[0], units=units)
    names = tuple(rec.channels)
    unit = ", ".join(dict.fromkeys(rec.units[n] for n in names))
    result = identify_decay(rec.time, np.column_stack([rec.channels[n] for n in names]),
                            kind=kind, band=band, order=order, frequencies=frequencies,
                            criteria=criteria, channels=names, unit=unit,
                            source=str(paths[0]))
    return result
