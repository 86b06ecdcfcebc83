"""Reproduction of the cantilever's natural frequencies (thesis 2.5.1, Table 2.6, eq. 2.48)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..errors import ResvibWarning
from ..io import load_system
from ..systems.beam import Beam, eigenvalue_parameters
from .reproduce import Reproduction, register

__all__ = [
    "thesis_cantilever",
    "fe_frequencies",
    "convergence_study",
    "EQ_2_48_FREQUENCIES_HZ",
    "EQ_2_48_PARAMETERS",
    "ELEMENT_COUNTS",
    "CONVERGENCE_COUNTS",
    "ORDER_FIT_RANGE",
]

#: Eq. 2.48 as printed: the first three bending frequencies of the cantilever, Hz.
EQ_2_48_FREQUENCIES_HZ = (2.507, 15.71, 43.99)
#: The printed "frequency parameters" 3.516, 22.03, 61.7: (beta_n L)^2.
EQ_2_48_PARAMETERS = (3.516, 22.03, 61.7)
#: Element counts of Table 2.8 (and the 504-element sweep of section 2.5.2).
ELEMENT_COUNTS = (3, 4, 9, 84, 504)
#: Element counts of the convergence figure.
CONVERGENCE_COUNTS = (2, 3, 4, 6, 9, 12, 18, 28, 42, 63, 84, 126, 168, 252, 504, 1008)


def thesis_cantilever(elements: int | None = None) -> Beam:
    """The Table 2.6 beam from the built-in model file, optionally re-meshed.

    Parameters
    ----------
    elements : int, optional
        Number of elements; default the file's.

    Returns
    -------
    Beam
    """
    beam = load_system("thesis-cantilever")
    assert isinstance(beam, Beam)
    if elements is None:
        return beam
    return Beam(
        beam.youngs_modulus, beam.density, beam.length, beam.width, beam.thickness, elements,
        beam.support, beam.end_support, name=f"{beam.name} ({elements} elements)",
    )


def fe_frequencies(elements: int, count: int = 3, axial: bool = True) -> np.ndarray:
    """The ``count`` lowest natural frequencies (Hz) of the FE cantilever.

    With ``axial=True`` (the thesis' model: three DOFs per node) the lowest modes are
    the bending ones, the first axial mode being near 2.4 kHz.

    Parameters
    ----------
    elements : int
        Number of elements.
    count : int
        Number of modes.
    axial : bool
        Keep the axial DOFs.

    Returns
    -------
    ndarray, shape (count,)
        Hz.
    """
    model = thesis_cantilever(elements).linear_model(axial=axial)
    return model.modes(count).natural_frequencies_hz


def convergence_study(counts=CONVERGENCE_COUNTS, modes: int = 3) -> tuple[np.ndarray, ...]:
    """(counts, FE frequencies (len(counts), modes), closed-form frequencies), Hz.

    Parameters
    ----------
    counts : sequence of int
        Element counts.
    modes : int
        Number of modes.

    Returns
    -------
    counts : ndarray of int
    fe : ndarray, shape (len(counts), modes)
        FE frequencies, Hz.
    exact : ndarray, shape (modes,)
        Closed-form frequencies, Hz.
    """
    counts = np.asarray(counts, dtype=int)
    exact = thesis_cantilever().analytic_frequencies(modes)
    with warnings.catch_warnings():  # the finest meshes' round-off is what the study shows
        warnings.simplefilter("ignore", ResvibWarning)
        fe = np.array([fe_frequencies(int(n), modes, axial=False) for n in counts])
    return counts, fe, exact


#: Element counts over which the convergence order is fitted (before the round-off floor).
ORDER_FIT_RANGE = (3, 42)


def _order(counts: np.ndarray, errors: np.ndarray) -> float:
    """Least-squares slope of log|error| against log(N) over ``ORDER_FIT_RANGE``."""
    low, high = ORDER_FIT_RANGE
    keep = (errors > 0) & (counts >= low) & (counts <= high)
    if keep.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(counts[keep]), np.log(errors[keep]), 1)[0])


def _figure(counts, fe, exact):
    def draw(path: Path) -> None:
        from .. import plot  # selects the Agg backend

        plt = plot.plt

        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        for j, marker in zip(range(fe.shape[1]), "osd", strict=False):
            error = np.abs(fe[:, j] / exact[j] - 1.0)
            ax.loglog(counts, np.where(error > 0, error, np.nan), marker=marker,
                      label=f"mode {j + 1} ({exact[j]:.4g} Hz)")
        ref = counts[(counts >= 3) & (counts <= 84)].astype(float)
        ax.loglog(ref, 2e-3 * (ref / 3.0) ** -4, "k--", lw=0.8, label="slope -4")
        ax.axhline(np.finfo(float).eps, color="grey", lw=0.5)
        ax.set_xlabel("number of elements")
        ax.set_ylabel("|f_FE / f_exact - 1|")
        ax.set_title("Cantilever of Table 2.6: FE frequency error (eq. 2.48)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    return draw


@register("eq-2.48", "Cantilever natural frequencies (Table 2.6 beam) against eq. 2.48")
def _eq_2_48(rep: Reproduction) -> None:
    beam = thesis_cantilever()
    beta = eigenvalue_parameters("clamped", "free", 3)
    exact = beam.analytic_frequencies(3)
    printed = np.array(EQ_2_48_PARAMETERS)
    with_printed_parameters = exact * printed / beta**2
    for j in range(3):
        rep.add("frequency parameter", f"(beta_{j + 1} L)^2", EQ_2_48_PARAMETERS[j],
                beta[j] ** 2)
    for j in range(3):
        rep.add("eq. 2.48 closed form", f"f_{j + 1} (Hz)", EQ_2_48_FREQUENCIES_HZ[j], exact[j],
                thesis_reading=with_printed_parameters[j])
    for elements in ELEMENT_COUNTS:
        computed = fe_frequencies(elements)
        for j in range(3):
            rep.add(f"FE, {elements} elements", f"f_{j + 1} (Hz)",
                    EQ_2_48_FREQUENCIES_HZ[j], computed[j])
    counts, fe, exact3 = convergence_study()
    errors = np.abs(fe / exact3 - 1.0)
    orders = [_order(counts, errors[:, j]) for j in range(3)]
    for j in range(3):
        rep.add("convergence", f"order of the f_{j + 1} error", None, orders[j])
    rep.figures["eq-2.48-convergence.png"] = _figure(counts, fe, exact3)
    fine_count = max(ELEMENT_COUNTS)
    fine = fe[list(counts).index(fine_count)]
    # the first axial mode of a clamped-free bar: c/(4 L), c = sqrt(E/rho)
    axial = math.sqrt(beam.youngs_modulus / beam.density) / (4 * beam.length)
    rep.notes += [
        f"Table 2.6 beam: E = {beam.youngs_modulus / 1e9:g} GPa, rho = {beam.density:g} "
        f"kg/m^3, L = {1e3 * beam.length:g} mm, b = {1e3 * beam.width:g} mm, "
        f"h = {1e3 * beam.thickness:g} mm (A = b h, I = b h^3/12). FE: Euler-Bernoulli frame "
        "elements with consistent mass (eq. 2.47, the textbook stiffness), axial and bending "
        "DOFs (three per node, as the thesis), clamped at x = 0; the three lowest modes are "
        f"the bending modes (the first axial one is near {axial / 1e3:.1f} kHz).",
        f"Closed form: omega_n = (beta_n L)^2/L^2 sqrt(EI/(rho A)) with the roots of "
        f"cos(beta L) cosh(beta L) = -1, beta_n L = {beta[0]:.5f}, {beta[1]:.5f}, "
        f"{beta[2]:.5f}. The thesis' 'frequency parameters' "
        f"{', '.join(f'{v:g}' for v in EQ_2_48_PARAMETERS)} are (beta_n L)^2, not beta_n.",
        f"Thesis' reading: eq. 2.48 with the printed, rounded parameters. "
        f"{EQ_2_48_PARAMETERS[2]:g} gives f_3 = {with_printed_parameters[2]:.4f} Hz, which "
        f"rounds to {with_printed_parameters[2]:.2f}, not the printed "
        f"{EQ_2_48_FREQUENCIES_HZ[2]:.2f}: the printed frequencies were computed from the "
        "unrounded roots.",
        "The FE frequencies converge from above at the rate of the Hermite cubic element, "
        f"error ~ N^-4 (fitted orders {orders[0]:.2f}, {orders[1]:.2f}, {orders[2]:.2f} for "
        f"modes 1-3 over {ORDER_FIT_RANGE[0]}-{ORDER_FIT_RANGE[1]} elements, bending-only "
        "model); 3 elements already give f_1 within "
        f"{100 * (fe[list(counts).index(3), 0] / exact3[0] - 1):.3f} %.",
        "Round-off floor: above about a hundred elements the assembled stiffness carries "
        "rounding of eps K_ii, which grows like N^4 relative to the lowest eigenvalue, so "
        f"the {fine_count}-element f_1 = {fine[0]:.9f} Hz differs from the closed form by "
        f"{fine[0] / exact3[0] - 1:.1e} (and "
        f"{fe[-1, 0] / exact3[0] - 1:.1e} at {counts[-1]} elements): numerical, not "
        "discretisation, error. The modes come from shift-invert eigsh, which stays about "
        "two orders of magnitude more accurate here than dense eigh.",
    ]
