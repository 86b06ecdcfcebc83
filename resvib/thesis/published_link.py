"""The thesis' rotating-link numbers as printed: section 2.6 and chapter 3.

Steel link (Tables 2.10-2.12) and the composite link (Tables 3.1-3.8). Angles in
degrees and times in seconds, as printed; ``None`` where the thesis prints "-".
"""

from __future__ import annotations

__all__ = [
    "STEEL", "TABLE_2_11", "TABLE_2_12", "TABLE_2_12_TEXT_CASE_4", "STEEL_ANGLE", "FIGURE_CASES",
    "COMPOSITE", "LAYUPS", "TABLE_3_2", "TABLE_3_3", "TABLE_3_3_TEXT_CASE_3_ANGLE",
    "MOTION_TABLES", "FIGURE_GAINS",
]

#: Table 2.10 (SI): the steel link
STEEL = {
    "youngs_modulus": 200e9, "density": 7800, "length": 0.5, "width": 0.02,
    "thickness": 0.0032, "area": 64e-6, "second_moment": 54.61e-12,
    "payload_from_end": 0.015, "sensor_from_payload": 0.055, "elements": 100,
    "joint_stiffness": 16000.0, "sensor_mass": 0.054, "payload_mass": 0.62,
    "gamma": 0.005, "beta": 3.8e-4, "dt": 0.005,
}

#: Table 2.11: mode -> (FEM Hz, experiment Hz); mode 2 is out of plane (no FEM value)
TABLE_2_11 = {1: (3.166, 3.163), 2: (None, 17.850), 3: (48.250, 43.080)}

#: theta_m of every Table 2.12 case, degrees
STEEL_ANGLE = 90.0

#: Table 2.12: (printed notation, reading with the * on t_con, RMS off m/s^2,
#: {Kp: (RMS on m/s^2, reduction %)})
TABLE_2_12 = [
    ("[*,0,0.1,1]", "[*,0,0.1,1]", 12.5301,
     {10: (9.8642, 21.28), 30: (7.0428, 43.79), 45: (5.9737, 52.33)}),
    ("[*,0,0.05,1]", "[*,0,0.05,1]", 14.4543,
     {10: (11.2576, 22.12), 30: (7.8813, 45.47), 45: (6.5966, 54.36)}),
    ("[*,0.1,0.1,1]", "[0.1,*,0.1,1]", 6.2974,
     {10: (4.9633, 21.18), 30: (3.4890, 44.60), 90: (2.1187, 66.36)}),
    ("[*,0.05,0.1,1]", "[0.05,*,0.1,1]", 3.4,
     {10: (2.6681, 21.53), 30: (1.8563, 45.40), 90: (1.0972, 67.73)}),
]

#: the text's version of the fourth case, [*,0.1,0.05,1] (read as [0.1,*,0.05,1])
TABLE_2_12_TEXT_CASE_4 = ("[*,0.1,0.05,1]", "[0.1,*,0.05,1]")

#: Figures 2.30-2.31: the cases (rows of TABLE_2_12) whose sensor signal is drawn
FIGURE_CASES = {"figure-2.30": 0, "figure-2.31": 2}

#: Figures 2.32-2.33: the cases whose RMS versus Kp is drawn
FIGURE_GAINS = {"figure-2.32": 0, "figure-2.33": 2}

#: Table 3.1 (SI): the woven glass/epoxy link
COMPOSITE = {
    "E1": 23.8e9, "E2": 22.9e9, "nu12": 0.16, "G12": 3.4e9, "G2": 3.25e9,
    "density": 1780.0, "length": 0.4, "width": 0.02, "thickness": 0.002, "area": 40e-6,
    "second_moment": 13.33e-12, "payload_mass": 0.054, "payload_position": 0.32,
    "joint_stiffness": 16000.0, "beta": 4e-4, "dt": 0.001, "plies": 8,
}

#: lay-up key -> (label, ply angles bottom to top: assumed symmetric _2s)
LAYUPS = {
    "0/90": ("[0/90]", (0, 90, 0, 90, 90, 0, 90, 0)),
    "45/-45": ("[45/-45]", (45, -45, 45, -45, -45, 45, -45, 45)),
}

#: Table 3.2: lay-up -> mode -> (simulation Hz, experiment Hz)
TABLE_3_2 = {
    "0/90": {1: (3.2283, 3.2386), 2: (32.08, 30.88), 3: (45.27, 43.68)},
    "45/-45": {1: (2.6351, 2.5608), 2: (24.812, 23.5743), 3: (34.997, 57.3165)},
}

#: The text's stopping angle of Case-3, degrees (Table 3.3 prints 30)
TABLE_3_3_TEXT_CASE_3_ANGLE = 60.0

#: Table 3.3: case -> (theta_m degrees, t_m s); T_1h = 1/f/2 with f of Table 3.2
TABLE_3_3 = {"Case-1": (90.0, 2.0), "Case-2": (60.0, 2.0), "Case-3": (30.0, 2.0),
             "Case-4": (60.0, 1.0), "Case-5": (60.0, 4.0)}


def _rows(t_m: str, entries):
    out = []
    for (tc, td), values in entries:
        out.append((f"[*,{tc},{td},{t_m}]",) + values)
    return out


# rows: (notation, omega_max rad/s, RMS exp, reduction exp %, RMS sim, reduction sim %)
_CASE1 = {
    "0/90": _rows("2", [
        (("0", "t1h"), (1.5708, 3.3822, None, 3.4070, None)),
        (("0", "2t1h"), (1.5708, 0.3660, 89.18, 0.3302, 90.31)),
        (("0", "3t1h"), (1.5708, 1.2713, 62.41, 1.3157, 61.38)),
        (("0", "4t1h"), (1.5708, 0.4681, 86.16, 0.3973, 88.34)),
        (("0", "5t1h"), (1.5708, 0.7882, 76.70, 0.7870, 76.90)),
        (("0", "6t1h"), (1.5708, 0.5904, 82.54, 0.5029, 85.24)),
        (("2t1h", "t1h"), (1.3607, 3.2170, None, 3.4082, None)),
        (("2t1h", "2t1h"), (1.3607, 0.4214, 86.90, 0.3483, 89.78)),
        (("2t1h", "3t1h"), (1.3607, 1.1183, 65.24, 1.1377, 66.62)),
        (("2t1h", "4t1h"), (1.3607, 0.5103, 84.14, 0.4408, 87.07)),
        (("2t1h", "5t1h"), (1.3607, 0.6911, 78.52, 0.6791, 80.07)),
        (("2t1h", "6t1h"), (1.3607, 0.6409, 80.08, 0.6053, 82.24)),
    ]),
    "45/-45": _rows("2", [
        (("0", "t1h"), (1.5708, 3.0127, None, 3.2621, None)),
        (("0", "2t1h"), (1.5708, 0.1988, 93.40, 0.1579, 95.19)),
        (("0", "3t1h"), (1.5708, 1.1638, 61.37, 1.2348, 62.15)),
        (("0", "4t1h"), (1.5708, 0.2324, 92.29, 0.1920, 94.11)),
        (("0", "5t1h"), (1.5708, 0.8859, 70.59, 0.9344, 71.36)),
        (("0", "6t1h"), (1.5708, 0.3041, 89.91, 0.2618, 91.97)),
        (("2t1h", "t1h"), (1.3142, 2.5769, None, 2.6775, None)),
        (("2t1h", "2t1h"), (1.3142, 0.2133, 91.72, 0.2356, 91.20)),
        (("2t1h", "3t1h"), (1.3142, 1.0539, 59.10, 1.1543, 56.87)),
        (("2t1h", "4t1h"), (1.3142, 0.2680, 89.60, 0.2547, 90.48)),
        (("2t1h", "5t1h"), (1.3142, 0.9313, 63.86, 1.0683, 60.09)),
        (("2t1h", "6t1h"), (1.3142, 0.4265, 83.45, 0.4420, 83.49)),
    ]),
}


def _four(t_m: str, tri_w, trap_w, values):
    """The four rows of Tables 3.5-3.8 for one lay-up."""
    (a, b, c, d) = values
    return _rows(t_m, [
        (("0", "t1h"), (tri_w,) + a), (("0", "2t1h"), (tri_w,) + b),
        (("2t1h", "t1h"), (trap_w,) + c), (("2t1h", "2t1h"), (trap_w,) + d),
    ])


#: Tables 3.4-3.8: id -> (case, {lay-up: rows})
MOTION_TABLES = {
    "table-3.4": ("Case-1", _CASE1),
    "table-3.5": ("Case-2", {
        "0/90": _four("2", 1.0472, 0.9071, (
            (2.4853, None, 2.6208, None), (0.2797, 88.75, 0.2214, 91.55),
            (1.9615, None, 2.1339, None), (0.2885, 85.29, 0.2335, 89.06))),
        "45/-45": _four("2", 1.0472, 0.8761, (
            (2.0408, None, 2.1767, None), (0.1323, 93.52, 0.1055, 95.15),
            (1.6815, None, 1.8415, None), (0.1336, 92.05, 0.1130, 93.86))),
    }),
    "table-3.6": ("Case-3", {
        "0/90": _four("2", 0.5236, 0.4536, (
            (1.2369, None, 1.3081, None), (0.1454, 88.24, 0.1126, 91.39),
            (0.9709, None, 1.0646, None), (0.1493, 84.62, 0.1183, 88.89))),
        "45/-45": _four("2", 0.5236, 0.4381, (
            (1.0476, None, 1.0888, None), (0.0657, 93.73, 0.0532, 95.11),
            (0.8846, None, 0.9211, None), (0.0626, 92.92, 0.0568, 93.83))),
    }),
    "table-3.7": ("Case-4", {
        "0/90": _four("1", 2.0944, 1.6003, (
            (5.0065, None, 5.2005, None), (0.7907, 84.21, 0.7361, 85.85),
            (3.9831, None, 3.8011, None), (1.0641, 73.28, 1.0164, 73.26))),
        "45/-45": _four("1", 2.0944, 1.5062, (
            (3.9405, None, 4.0680, None), (1.2206, 69.02, 1.2491, 69.29),
            (3.0008, None, 3.1908, None), (2.1651, 27.85, 2.4422, 23.46))),
    }),
    "table-3.8": ("Case-5", {
        "0/90": _four("4", 0.5236, 0.4681, (
            (1.2568, None, 1.3295, None), (0.0459, 96.37, 0.0222, 98.33),
            (1.0508, None, 1.0707, None), (0.045, 95.72, 0.0218, 97.96))),
        "45/-45": _four("4", 0.5236, 0.4770, (
            (1.0118, None, 1.0422, None), (0.0711, 92.97, 0.0629, 93.96),
            (0.9158, None, 0.9487, None), (0.0821, 91.04, 0.0635, 93.31))),
    }),
}
