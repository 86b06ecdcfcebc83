"""Tables 2.1-2.3 of the thesis (passive control by motion profiles), as printed.

Rows: case -> (notation, v_max m/s, "RMS" m, reduction %, "RMS" m/s^2); None where
the thesis prints "-". The "RMS" columns are single samples (docs/design.md section 5).
"""

from __future__ import annotations

__all__ = ["TABLE_2_1", "TABLE_2_2", "TABLE_2_3", "DISTANCE", "TABLES", "FIGURE_PROFILES",
           "INTEGRATOR_STEP"]

#: travel d0 of every case, m
DISTANCE = 0.05

#: Table 2.1 (t_con = 0), rows as in the module notes.
TABLE_2_1 = {
    "Case1_a": ("[*,0,t1h,2]", 0.05, 0.0078, None, 0.2856),
    "Case1_b": ("[*,0,2t1h,2]", 0.05, 2.6462e-04, 99.66, 0.0336),
    "Case1_c": ("[*,0,3t1h,2]", 0.05, 0.0066, 15.82, 0.2081),
    "Case1_d": ("[*,0,4t1h,2]", 0.05, 0.0019, 97.56, 0.06),
    "Case2_a": ("[*,0,t2h,2]", 0.05, 0.0049, None, 0.0575),
    "Case2_b": ("[*,0,2t2h,2]", 0.05, 0.0085, None, 0.4052),
    "Case2_c": ("[*,0,3t2h,2]", 0.05, 0.0066, None, 0.2237),
    "Case2_d": ("[*,0,4t2h,2]", 0.05, 0.0028, None, 0.1298),
    "Case3_a": ("[*,0,t3h,2]", 0.05, 0.0033, None, 0.0123),
    "Case3_b": ("[*,0,2t3h,2]", 0.05, 0.0069, None, 0.2160),
    "Case3_c": ("[*,0,3t3h,2]", 0.05, 0.0086, None, 0.4015),
    "Case3_d": ("[*,0,4t3h,2]", 0.05, 0.0072, None, 0.2481),
    "Case4_a": ("[*,0,t4h,2]", 0.05, 0.0022, None, 0.0045),
    "Case4_b": ("[*,0,2t4h,2]", 0.05, 0.0047, None, 0.05),
    "Case4_c": ("[*,0,3t4h,2]", 0.05, 0.0071, None, 0.2396),
    "Case4_d": ("[*,0,4t4h,2]", 0.05, 0.0085, None, 0.4016),
}

#: Table 2.2 (t_con = t1h), rows as in the module notes.
TABLE_2_2 = {
    "Case5_a": ("[*,t1h,t1h,4]", 0.0223, 0.00326, None, 0.0882),
    "Case5_b": ("[*,t1h,2t1h,4]", 0.0223, 3.4567e-04, 86.70, 0.0065),
    "Case5_c": ("[*,t1h,3t1h,4]", 0.0223, 7.2362e-04, 72.17, 0.0294),
    "Case5_d": ("[*,t1h,4t1h,4]", 0.0223, 5.3773e-04, 79.32, 0.0179),
}

#: Table 2.3 (t_con = 2 t1h), rows as in the module notes.
TABLE_2_3 = {
    "Case6_a": ("[*,2t1h,t1h,4]", 0.0202, 0.0027, None, 0.1005),
    "Case6_b": ("[*,2t1h,2t1h,4]", 0.0202, 1.4489e-04, 94.63, 0.0153),
    "Case6_c": ("[*,2t1h,3t1h,4]", 0.0202, 0.0013, 51.85, 0.0511),
    "Case6_d": ("[*,2t1h,4t1h,4]", 0.0202, 2.106e-04, 92.20, 0.0116),
}

#: The three tables by reproduction ID.
TABLES = {"table-2.1": TABLE_2_1, "table-2.2": TABLE_2_2, "table-2.3": TABLE_2_3}

#: Figures 2.4 and 2.10: the profile of the caption and its printed t_i = [t_acc, t_con,
#: t_dec, t_m], s (timed with the thesis' t_1h from the rounded f_1d).
FIGURE_PROFILES = {
    "figure-2.4": ("[*,0,t1h,2]", (1.5202, 0.0, 0.4798, 2.0)),
    "figure-2.10": ("[*,t1h,t1h,4]", (3.0403, 0.4798, 0.4798, 4.0)),
}

#: Figures 2.8-2.9: the step of the thesis' Newmark and Runge-Kutta runs, s.
INTEGRATOR_STEP = 0.0088
