"""Reproductions of the 4-DOF chain's modal data and polynomials (thesis 2.2-2.4)."""

from __future__ import annotations

import functools

import numpy as np

from ..generated import chain as generated
from ..io import load_system
from ..model import coordinate_weights
from ..notation import profile_from_notation
from ..systems.chain import Chain
from . import published
from .reproduce import Reproduction, register

__all__ = ["thesis_chain"]


def thesis_chain(damped: bool = True) -> Chain:
    """The chain of Figure 2.1 from the built-in model file (C = 0 if not ``damped``), built
    once per process (a frozen system: its model and modes are computed once too).

    Parameters
    ----------
    damped : bool
        Keep the dampers.

    Returns
    -------
    Chain
    """
    return _thesis_chain(bool(damped))


@functools.cache
def _thesis_chain(damped: bool) -> Chain:
    if damped:
        return load_system("thesis-chain")
    chain = thesis_chain(True)
    return Chain(chain.masses, [0.0] * chain.n, chain.springs, name=chain.name + " (C = 0)")


def _coefficient(coefficients, power: int) -> float:
    """Coefficient of s**power in a descending coefficient list."""
    index = len(coefficients) - 1 - power
    return float(coefficients[index]) if 0 <= index < len(coefficients) else 0.0


@register("section-2.3", "Natural frequencies, damping ratios and half periods of the chain")
def _section_2_3(rep: Reproduction) -> None:
    modes = thesis_chain().linear_model().modes()
    ref = published.SECTION_2_3
    for j in range(4):
        rep.add(f"mode {j + 1}", "f_n (Hz)", ref["natural_frequencies_hz"][j],
                modes.natural_frequencies_hz[j])
    for j in range(4):
        rep.add(f"mode {j + 1}", "zeta", ref["damping_ratios"][j], modes.damping_ratios[j])
    for j in range(4):
        rep.add(f"mode {j + 1}", "f_d (Hz)", ref["damped_frequencies_hz"][j],
                modes.damped_frequencies_hz[j])
    rounded_f1d = round(float(modes.damped_frequencies_hz[0]), 3)
    thesis_t1h = 0.5 / rounded_f1d
    rep.add("mode 1", "t_1h = 1/(2 f_1d) (s)", ref["t1h_s"], modes.half_periods_s[0],
            thesis_reading=thesis_t1h)
    # the captions' t_acc of [*,0,t1h,2] and [*,t1h,t1h,4] with that t_1h
    captions = [profile_from_notation(n, 1.0, [thesis_t1h]).t_acc
                for n in ("[*,0,t1h,2]", "[*,t1h,t1h,4]")]
    # Which damping ratio would the printed f_3d imply?  |lambda_3| is computed.
    omega3 = abs(modes.eigenvalues[2])
    f3d_from_printed_zeta = omega3 * np.sqrt(1 - ref["damping_ratios"][2] ** 2) / (2 * np.pi)
    rep.notes += [
        "zeta_j = -Re(lambda_j)/|lambda_j| and f_jd = Im(lambda_j)/(2 pi) from the complex "
        "eigenvalues of the state matrix (the damping is not proportional).",
        f"The printed zeta_3 = {ref['damping_ratios'][2]:g} does not fit the printed f_3d = "
        f"{ref['damped_frequencies_hz'][2]:g} Hz: with the "
        f"computed |lambda_3|/(2 pi) = {omega3 / (2 * np.pi):.5f} Hz it would give "
        f"f_3d = {f3d_from_printed_zeta:.4f} Hz; the computed zeta_3 = "
        f"{modes.damping_ratios[2]:.4f} gives {modes.damped_frequencies_hz[2]:.4f} Hz.",
        f"t_1h: the thesis' reading divides by the rounded f_1d = {rounded_f1d} Hz "
        f"({thesis_t1h:.6f} s, which gives its t_a = {captions[0]:.4f} s and "
        f"{captions[1]:.4f} s of [*,0,t1h,2] and [*,t1h,t1h,4]); resvib uses the unrounded "
        "f_1d.",
    ]


@register("eq-2.41", "Undamped receptance numerators H_i1(s) of the chain (C = 0)")
def _eq_2_41(rep: Reproduction) -> None:
    chain = thesis_chain(damped=False)
    nums, _ = generated.OPEN_LOOP[4](chain.masses, chain.dampers, chain.springs)
    for i, terms in published.EQ_2_41.items():
        for power in range(len(nums[i - 1]) - 1, -1, -1):
            computed = _coefficient(nums[i - 1], power)
            if power in terms or computed != 0:
                rep.add(f"H{i}1 numerator", f"s^{power}", terms.get(power, 0.0), computed)
    rep.notes.append("Coefficients of the generated (SymPy-derived) polynomials, "
                     "denominator D(s) = det(s^2 M + K) with m_i = "
                     f"{', '.join(f'{m:g}' for m in chain.masses)} kg.")


def _gain_parts(polynomial_of_gains, power: int) -> dict[str, float]:
    """Split the s^power coefficient of a polynomial linear in (Kp, Ki, Kd)."""
    base = _coefficient(polynomial_of_gains((0.0, 0.0, 0.0)), power)
    parts = {"1": base}
    for name, gains in (("Kp", (1.0, 0.0, 0.0)), ("Ki", (0.0, 1.0, 0.0)),
                        ("Kd", (0.0, 0.0, 1.0))):
        parts[name] = _coefficient(polynomial_of_gains(gains), power) - base
    return parts


@register("eq-2.43", "Closed-loop polynomials with symbolic PID gains (C = 0, average feedback)")
def _eq_2_43(rep: Reproduction) -> None:
    chain = thesis_chain(damped=False)
    weights = coordinate_weights("average", chain.n)

    def loop(gains):
        return generated.CLOSED_LOOP[4](chain.masses, chain.dampers, chain.springs,
                                        gains, weights)

    def numerator(gains):
        return loop(gains)[0][3]

    def denominator(gains):
        return loop(gains)[1]

    for label, function, table in (("numerator", numerator, published.EQ_2_43_NUMERATOR),
                                   ("denominator", denominator,
                                    published.EQ_2_43_DENOMINATOR)):
        for power in range(9, -1, -1):
            parts = _gain_parts(function, power)
            printed = table.get(power, {})
            for gain in ("1", "Kp", "Ki", "Kd"):
                if gain in printed or parts[gain] != 0:
                    rep.add(f"{label} s^{power}", f"[{gain}]", printed.get(gain, 0.0),
                            parts[gain])
    rep.notes += [
        "Each coefficient is linear in the gains; [1] is the gain-free part, [Kp] the "
        "factor of Kp, and so on.",
        "The printed eq. 2.43 is the closed-loop transfer function H_CL(s) = X_4(s)/X_r(s) "
        "itself: X_4(s) for a step needs a further factor 1/s (docs/design.md section 5).",
    ]


@register("eq-2.44-2.45", "Damped receptance numerators H_i1(s) and D(s), printed x250")
def _eq_2_44(rep: Reproduction) -> None:
    chain = thesis_chain()
    nums, den = generated.OPEN_LOOP[4](chain.masses, chain.dampers, chain.springs)
    scale = published.EQ_2_44_SCALE
    for i, terms in published.EQ_2_44.items():
        for power in sorted(terms, reverse=True):
            rep.add(f"H{i}1 numerator", f"s^{power}", terms[power],
                    scale * _coefficient(nums[i - 1], power))
    for power in sorted(published.EQ_2_45, reverse=True):
        rep.add("D(s) (eq. 2.45)", f"s^{power}", published.EQ_2_45[power],
                scale * _coefficient(den, power))
    rep.notes.append(
        f"The printed polynomials are {scale} x N_i(s) and {scale} x det(s^2 M + s C + K) "
        f"(m_i = {', '.join(f'{m:g}' for m in chain.masses)} kg); eq. 2.45 is printed to four "
        "significant figures."
    )


@register("eq-2.46", "Closed-loop X4(s) of the damped chain as printed (a P-only loop, x250)")
def _eq_2_46(rep: Reproduction) -> None:
    chain = thesis_chain()
    weights = coordinate_weights("average", chain.n)
    scale = published.EQ_2_44_SCALE
    gains = (0.5, 0.0, 0.0)  # what the printed coefficients are (not the caption's gains)

    def loop(feedback_damping: bool):
        nums, den = generated.CLOSED_LOOP[4](chain.masses, chain.dampers, chain.springs, gains,
                                             weights, None if feedback_damping else 0.0)
        # the loop polynomials carry a factor s (Ki = 0): drop it, X4 = H_CL / s
        return nums[3][:-1], den[:-1]

    physical, variant = loop(True), loop(False)
    # the numerator's leading coefficient is linear in Kp: the printed one fixes Kp
    top = max(published.EQ_2_46_NUMERATOR)
    per_kp = scale * _coefficient(physical[0], top) / gains[0]
    implied_kp = published.EQ_2_46_NUMERATOR[top] / per_kp
    for label, table, index in (("numerator", published.EQ_2_46_NUMERATOR, 0),
                                ("denominator / s", published.EQ_2_46_DENOMINATOR, 1)):
        for power in sorted(table, reverse=True):
            rep.add(f"X4(s) {label}", f"s^{power}", table[power],
                    scale * _coefficient(physical[index], power),
                    thesis_reading=scale * _coefficient(variant[index], power))
    caption = published.EQ_2_46_CAPTION_GAINS
    constant = published.EQ_2_46_DENOMINATOR[0]
    rep.notes += [
        f"The printed polynomials are not those of Kp = {caption[0]:g}, Ki = {caption[1]:g}, "
        f"Kd = {caption[2]:g} (the caption): they are a P-only loop with Kp = {gains[0]:g} "
        f"(the numerator's s^{top} coefficient, printed {published.EQ_2_46_NUMERATOR[top]:g},"
        f" is {per_kp:.6g} x Kp, which fixes Kp = {implied_kp:.6g}), scaled by {scale} like "
        "eq. 2.44-2.45.",
        "computed: eq. 2.42 as printed (c1 s + k1 in the numerator and the feedback path); "
        "thesis' reading: c1 s + k1 in the numerator only, which matches every printed "
        f"coefficient except the constant term, printed {constant:.2g} for "
        f"{scale * _coefficient(variant[1], 0):.2g} (a typo: {scale} x (k1 k2 k3 k4 + k1 Kp "
        f"k2 k3 k4) = {scale * _coefficient(variant[1], 0):.2g}).",
    ]
