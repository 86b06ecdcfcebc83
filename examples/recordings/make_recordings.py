"""Write the example recordings of this folder: two moves of the thesis chain, "measured".

Each is the exact response of resvib's built-in ``thesis-chain`` to a 0.05 m move of 2 s
(``[*,0,2t1h,2]``: the deceleration one period of mode 1; ``[*,0,t1h,2]``: half a
period), as an accelerometer on the end mass x4 would record it: the acceleration in
mm/s^2 at 250 Hz from the start of the move to 7 s, plus gravity (the sensor's axis
vertical, 9806.65 mm/s^2) and white Gaussian noise of 0.5 mm/s^2 (fixed seeds). They are
simulated, not measured: the README uses them to show ``resvib residual`` on a file whose
truth is known (``tests/test_measure_residual.py`` checks that truth).

Run from the repository: ``python examples/recordings/make_recordings.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from resvib.design import move
from resvib.io import load_system

HERE = Path(__file__).resolve().parent
#: name -> (profile, noise seed)
MOVES = {"chain_2t1h.csv": ("[*,0,2t1h,2]", 1), "chain_t1h.csv": ("[*,0,t1h,2]", 2)}
RATE = 250.0  # Hz
END = 7.0  # s
GRAVITY = 9806.65  # mm/s^2
NOISE = 0.5  # mm/s^2, standard deviation


def recording(profile: str, seed: int) -> tuple[np.ndarray, np.ndarray, object]:
    """(time in s, acceleration of x4 in mm/s^2 with gravity and noise, the move)."""
    result = move(load_system("thesis-chain"), 0.05, profile, t_res=END - 2.0,
                  dt=1.0 / RATE, history=True)
    header, rows = result.history()
    rows = np.asarray(rows)
    time = rows[:, 0]
    acceleration = rows[:, header.index("x4_acc_m_s2")] * 1e3
    noise = np.random.default_rng(seed).normal(0.0, NOISE, time.size)
    return time, acceleration + GRAVITY + noise, result


def text(time: np.ndarray, values: np.ndarray) -> str:
    """The CSV: a units header, times to 1 us, accelerations to 1e-4 mm/s^2."""
    lines = ["time [s],accel_z [mm/s^2]"]
    lines += [f"{t:.6f},{v:.4f}" for t, v in zip(time, values, strict=True)]
    return "\n".join(lines) + "\n"


def main() -> None:
    for name, (profile, seed) in MOVES.items():
        time, values, _ = recording(profile, seed)
        (HERE / name).write_text(text(time, values), encoding="utf-8")


if __name__ == "__main__":
    main()
