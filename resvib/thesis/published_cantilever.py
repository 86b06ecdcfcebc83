"""Numbers printed in thesis section 2.5.2 (active control of the cantilever): references only.

Table 2.7 (closed-loop results for different gains) prints no L_c and no element count;
its third row equals the 3-element, L_c = 168 mm row of Table 2.8 and the caption of
Figure 2.25 names L_c = 168 mm, so it is read as the 3-element model with the control
force at 168 mm. Its "Overshoot %" column is the peak tip displacement in metres times
100 (Table 2.8 prints the same quantity in metres: 11.42 there is 0.1142 here).

Units: t_s in s, RMS in m, peak in m, positions in m, gains Kp in N/m, Ki in N/(m s),
Kd in N s/m (a force per metre of tip displacement).
"""

from __future__ import annotations

__all__ = ["TABLE_2_7", "TABLE_2_7_ELEMENTS", "TABLE_2_7_POSITION", "TABLE_2_8",
           "TABLE_2_8_GAINS", "FIGURE_2_25", "LC_SWEEP"]

#: Table 2.7: (Kp, Ki, Kd), t_s (s), RMS (m), "Overshoot %" (= 100 x peak |y_tip| in m).
TABLE_2_7 = [
    {"gains": (3.0, 0.0, 0.3), "ts": 1.421, "rms": 0.029, "overshoot_percent": 13.49},
    {"gains": (5.0, 0.0, 0.4), "ts": 1.116, "rms": 0.0247, "overshoot_percent": 12.39},
    {"gains": (8.0, 0.5, 0.5), "ts": 0.985, "rms": 0.0223, "overshoot_percent": 11.42},
]
#: The model Table 2.7 is read for (see the module notes).
TABLE_2_7_ELEMENTS = 3
#: Position of the control force that Table 2.7 is read for, m.
TABLE_2_7_POSITION = 0.168

#: Gains of Table 2.8, Figure 2.25 and the L_c sweep.
TABLE_2_8_GAINS = (8.0, 0.5, 0.5)
#: Table 2.8: element count, L_c (m), t_s (s), RMS (m), "Overshoot" (peak |y_tip|, m).
TABLE_2_8 = [
    {"elements": 3, "position": 0.168, "ts": 0.985, "rms": 0.0223, "overshoot": 0.114},
    {"elements": 4, "position": 0.126, "ts": 1.77, "rms": 0.0307, "overshoot": 0.1332},
    {"elements": 9, "position": 0.112, "ts": 2.229, "rms": 0.035, "overshoot": 0.1393},
    {"elements": 84, "position": 0.126, "ts": 1.77, "rms": 0.0307, "overshoot": 0.1332},
    {"elements": 84, "position": 0.168, "ts": 0.985, "rms": 0.0223, "overshoot": 0.1142},
    {"elements": 504, "position": 0.126, "ts": 1.77, "rms": 0.0307, "overshoot": 0.1332},
    {"elements": 504, "position": 0.168, "ts": 0.985, "rms": 0.0223, "overshoot": 0.1142},
    {"elements": 504, "position": 0.197, "ts": 0.72, "rms": 0.0192, "overshoot": 0.1069},
]

#: Figure 2.25: control off and on, L_c = 168 mm, Kp = 8, Ki = 0.5, Kd = 0.5 (no numbers).
FIGURE_2_25 = {"position": 0.168, "gains": (8.0, 0.5, 0.5)}

#: The optimal-location search of section 2.5.2: 504 elements, L_c = 1, 2, ..., 504 mm;
#: the program suggested 197 mm, where the tip settles at 0.72 s.
LC_SWEEP = {"elements": 504, "start": 0.001, "stop": 0.504, "count": 504,
            "optimum": 0.197, "settling_time": 0.72}
