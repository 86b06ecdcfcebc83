"""The thesis' six-axis robot numbers as printed: chapter 4 (Tables 4.1, 4.3, 4.4, Fig. 4.7).

Angles in degrees, lengths as printed (cm in Table 4.1, mm in Table 4.3), times in s, RMS
accelerations in m/s^2; ``None`` where the thesis prints "-".
"""

from __future__ import annotations

__all__ = ["TABLE_4_1", "TABLE_4_3", "TABLE_4_4", "TABLE_4_4_F1", "TEXT_REDUCTIONS",
           "FIGURE_4_7", "START_DEG", "STOP_DEG", "T_MOVE", "T_RES"]

#: Table 4.1: section -> (shape, printed dimensions in cm, area cm^2, I_x cm^4, I_y cm^4).
#: Dimensions: tube (R0 inner, R1 outer); rectangle (long side, short side); box (the
#: two outer sides and the wall).
TABLE_4_1 = {
    "Member-11": ("tube", (13.25, 15.0), 155.3, 15553.0, 15553.0),
    "Member-13": ("rectangle", (8.75, 4.8), 42.0, 80.64, 267.97),
    "Member-2": ("box", (12.0, 8.54, 1.0), 37.08, 389.7, 684.76),
    "Member-31": ("rectangle", (13.75, 4.5), 61.3, 101.62, 965.34),
    "Member-32": ("box", (10.0, 10.0, 0.6), 22.56, 333.59, 333.59),
}

#: Table 4.3 (SI except the lengths, mm): the experimental system as modelled
TABLE_4_3 = {
    "youngs_modulus": 210e9,
    "densities": {"rho_11": 9217, "rho_12": 1, "rho_13": 9884, "rho_2": 12783,
                  "rho_31": 7861, "rho_32": 4556},
    "lengths_mm": {"L11": 267, "L12": 125, "L13": 230, "L2": 616, "L31": 119, "L32": 625},
    "elements": {"ne11": 267, "ne13": 230, "ne2": 616, "ne31": 119, "ne32": 625},
    "motor_masses": (13.94, 5.34, 2.42, 3.48, 1.53, 3.29),
    "joint_stiffness": 28000.0,
    "eta": 0.0, "beta": 0.001, "dt": 0.0025,
}

#: Table 4.4: first natural frequency at the stop pose, Hz: (experiment, ANSYS)
TABLE_4_4_F1 = (9.03, 9.20)

#: Table 4.4: motion -> (k of t_dec = k t_1h, RMS experiment, reduction % experiment,
#: RMS ANSYS, reduction % ANSYS); the profile is [*,0,k t1h,t_m]
TABLE_4_4 = {
    "M1_a": (1, 6.2764, None, 6.4215, None),
    "M1_b": (2, 0.69, 79.18, 0.8215, 87.21),
    "M1_c": (3, 1.1806, 75.75, 1.35, 79.78),
    "M1_d": (4, 0.7239, 88.0, 0.8503, 86.76),
    "M1_e": (5, 1.3699, 83.2, 1.5412, 76.0),
    "M1_f": (6, 0.4928, 87.16, 0.6137, 90.44),
}

#: section 4.3's text: k -> (reduction % ANSYS, reduction % experiment)
TEXT_REDUCTIONS = {2: (94.16, 90.33), 4: (86.32, 83.33)}

#: Figure 4.7: the motion parameters given to the controller (per axis: t_acc, t_dec,
#: t_m in s and the rotation in degrees)
FIGURE_4_7 = {"t_acc": 1.3929, "t_dec": 0.1071, "t_move": 1.5, "travel_deg": (60, 60, 80)}

#: start pose q_s (section 4.3), degrees
START_DEG = (0.0, -30.0, -30.0)
#: stop pose q_f (section 4.3), degrees
STOP_DEG = (60.0, 30.0, 50.0)

#: motion time (Table 4.4, Fig. 4.7), s
T_MOVE = 1.5
#: residual window (section 4.2.6), s
T_RES = 1.0
