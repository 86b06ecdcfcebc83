"""Numbers printed in thesis section 2.4 (active control of the chain): references only.

Tables 2.4 (damped chain) and 2.5 (undamped, C = 0): one row per gain set
(Kp, Ki, Kd), each metric as a pair (Newmark, analytic); ``None`` where the thesis
prints "-". Units: t_s in s, e_ss and RMS in m per m of step, overshoot in percent.
"""

from __future__ import annotations

__all__ = ["TABLE_2_4", "TABLE_2_5", "TABLE_METRICS", "FIGURE_GAINS"]

#: Metric keys of a table row, in the printed column order.
TABLE_METRICS = ("ts", "ess", "rms", "overshoot")

#: Table 2.4: closed-loop results for the damped system.
TABLE_2_4 = [
    {"gains": (0.0, 0.0, 0.0), "ts": (57.62, 57.62), "ess": (-7.38e-4, -7.47e-4),
     "rms": (1.0483, 1.0484), "overshoot": (147.77, 147.85)},
    {"gains": (0.05, 0.0, 0.0), "ts": (57.51, 56.58), "ess": (0.9523, 0.9523),
     "rms": (0.050, 0.0499), "overshoot": (None, None)},
    {"gains": (0.5, 0.0, 0.0), "ts": (54.78, 50.64), "ess": (0.6666, 0.666),
     "rms": (0.3511, 0.3498), "overshoot": (None, None)},
    {"gains": (0.5, 0.0, 0.01), "ts": (20.76, 19.95), "ess": (0.6667, 0.6667),
     "rms": (0.3406, 0.3404), "overshoot": (None, None)},
    {"gains": (0.5, 0.0, 0.2), "ts": (2.13, 2.12), "ess": (0.6667, 0.6667),
     "rms": (0.3414, 0.3414), "overshoot": (143.00, 142.80)},
    {"gains": (0.5, 1.0, 0.2), "ts": (5.05, 5.04), "ess": (9.27e-14, 5.66e-15),
     "rms": (0.9880, 0.9880), "overshoot": (78.47, 78.21)},
    {"gains": (0.5, 3.0, 0.2), "ts": (1.63, 1.63), "ess": (2.80e-13, -2.22e-16),
     "rms": (0.9973, 0.9973), "overshoot": (82.80, 82.43)},
]

#: Table 2.5: closed-loop results for the undamped system (C = 0).
TABLE_2_5 = [
    {"gains": (0.0, 0.0, 0.0), "ts": (None, None), "ess": (None, None),
     "rms": (1.3959, 1.3999), "overshoot": (182.88, 184.06)},
    {"gains": (0.05, 0.0, 0.01), "ts": (35.59, 36.60), "ess": (0.9524, 0.9524),
     "rms": (0.0521, 0.0521), "overshoot": (None, None)},
    {"gains": (0.5, 0.0, 0.01), "ts": (35.24, 34.82), "ess": (0.6667, 0.6667),
     "rms": (0.3465, 0.3459), "overshoot": (69.47, 69.21)},
    {"gains": (0.5, 0.0, 0.2), "ts": (3.465, 3.465), "ess": (0.6667, 0.6667),
     "rms": (0.3436, 0.3435), "overshoot": (162.25, 162.02)},
    {"gains": (0.5, 1.0, 0.2), "ts": (5.096, 5.097), "ess": (-5.91e-14, 5.77e-15),
     "rms": (0.9887, 0.9887), "overshoot": (97.77, 97.49)},
    {"gains": (0.5, 3.0, 0.2), "ts": (2.632, 2.636), "ess": (-1.63e-13, -2.22e-16),
     "rms": (0.9979, 0.9979), "overshoot": (102.21, 101.81)},
]

#: Gains of Figures 2.15-2.21 (captions); figures 2.20-2.21 have panels a-c.
FIGURE_GAINS = {
    "figure-2.15": [(10.0, 5.0, 0.5)],
    "figure-2.17": [(10.0, 5.0, 0.5)],
    "figure-2.18": [(10.0, 5.0, 0.5)],
    "figure-2.19": [(10.0, 5.0, 0.5)],
    "figure-2.20": [(0.5, 0.0, 0.0), (0.5, 0.0, 0.2), (0.5, 3.0, 0.2)],
    "figure-2.21": [(0.05, 0.0, 0.01), (0.5, 0.0, 0.2), (0.5, 3.0, 0.2)],
}
