"""Numbers as printed in the thesis (Yavuz 2016): references, never results.

Polynomials are {power of s: coefficient}. Where the thesis prints a typo, the
printed value is kept here and the reproduction says so.
"""

from __future__ import annotations

__all__ = ["SECTION_2_3", "EQ_2_41", "EQ_2_43_NUMERATOR", "EQ_2_43_DENOMINATOR", "EQ_2_44",
           "EQ_2_44_SCALE", "EQ_2_45", "EQ_2_46_NUMERATOR", "EQ_2_46_DENOMINATOR",
           "EQ_2_46_CAPTION_GAINS"]

#: Section 2.2.3 / 2.3: modal properties of the 4-DOF chain.
SECTION_2_3 = {
    "natural_frequencies_hz": [1.042, 2.738, 3.899, 5.652],
    "damping_ratios": [0.011, 0.029, 0.041, 0.052],
    "damped_frequencies_hz": [1.042, 2.737, 3.894, 5.644],
    # Figure 2.4 caption t_i = [1.5202, 0, 0.4798, 2]: t_dec = t_1h
    "t1h_s": 0.4798,
}

#: Eq. 2.41: numerators of H_i1(s) for C = 0 (denominator D(s) not printed).
EQ_2_41 = {
    1: {6: 1, 4: 1200, 2: 360000, 0: 16000000},
    2: {4: 400, 2: 240000, 0: 16000000},
    3: {2: 80000, 0: 16000000},
    4: {0: 16000000},
}

#: Eq. 2.43 (C = 0, c1 = 0, average feedback): the closed-loop polynomials with
#: symbolic gains, as {power: {gain monomial: coefficient}}, "1" = constant part.
EQ_2_43_NUMERATOR = {2: {"Kd": 96e8}, 1: {"Kp": 96e8}, 0: {"Ki": 96e8}}
#: Eq. 2.43: the denominator, in the same form as :data:`EQ_2_43_NUMERATOR`.
EQ_2_43_DENOMINATOR = {
    9: {"1": 1},
    8: {"Kd": 150},
    7: {"1": 2200, "Kp": 150},
    6: {"Kd": 24e4, "Ki": 150},
    5: {"1": 14e5, "Kp": 24e4},
    4: {"Kd": 102e6, "Ki": 24e4},
    3: {"1": 28e7, "Kp": 102e6},
    2: {"Kd": 96e8, "Ki": 102e6},
    1: {"1": 96e8, "Kp": 96e8},
    0: {"Ki": 96e8},
}

#: Eq. 2.44-2.45 (damped chain): the printed polynomials are 250 times N_i and D.
EQ_2_44_SCALE = 250
#: Eq. 2.44: 250 N_i(s) of each mass i, as {mass: {power of s: coefficient}} (SI).
EQ_2_44 = {
    1: {6: 250, 5: 1100, 4: 301200, 3: 660192, 2: 90160000, 1: 44000000, 0: 4000000000},
    2: {5: 300, 4: 100720, 3: 420192, 2: 60160000, 1: 44000000, 0: 4000000000},
    3: {4: 240, 3: 140192, 2: 20160000, 1: 44000000, 0: 4000000000},
    4: {3: 192, 2: 160000, 1: 44000000, 0: 4000000000},
}
#: Eq. 2.45: 250 D(s), as {power of s: coefficient} (SI).
EQ_2_45 = {
    8: 250, 7: 1775, 6: 553810, 5: 2.333e6, 4: 3.524e8, 3: 7.074e8, 2: 7.016e10,
    1: 3.24e10, 0: 2.4e12,
}

#: Eq. 2.46 as printed ("Kp = 10, Ki = 5, Kd = 0.5", damped chain): X_4(s) =
#: numerator / (s * denominator); the constant term of the denominator prints 3.6e10.
EQ_2_46_NUMERATOR = {4: 144, 3: 177600, 2: 8.1e7, 1: 1.62e10, 0: 1.2e12}
#: Eq. 2.46: the gains its caption names (Kp, Ki, Kd); the printed polynomials are not theirs.
EQ_2_46_CAPTION_GAINS = (10.0, 5.0, 0.5)
#: Eq. 2.46: the printed denominator, as {power of s: coefficient} (SI).
EQ_2_46_DENOMINATOR = {
    8: 250, 7: 1775, 6: 572560, 5: 2.438e6, 4: 3.825e8, 3: 7.989e8, 2: 8.296e10, 1: 4.56e10,
    0: 3.6e10,
}
