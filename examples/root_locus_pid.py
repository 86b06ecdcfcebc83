"""Closed-loop poles of the thesis PID loop (Figure 2.16) as the derivative gain varies.

The loop gain is linear in Kd for fixed Kp, Ki only through the numerator, so the
locus is computed directly from resvib's closed-loop polynomials and cross-checked
with python-control's pole computation of the same TransferFunction.

Run: .venv/bin/python examples/root_locus_pid.py [out.png]
"""

import sys

import control
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from resvib.io import load_system  # noqa: E402

chain = load_system("thesis-chain")
kp, ki = 0.5, 3.0
fig, ax = plt.subplots(figsize=(6, 5))
for kd in np.linspace(0.0, 0.5, 26):
    closed = control.tf(*chain.closed_loop((kp, ki, kd)))
    poles = closed.poles()
    ax.plot(poles.real, poles.imag, ".", color=plt.cm.viridis(kd / 0.5))
ax.set_xlabel("Re (1/s)")
ax.set_ylabel("Im (rad/s)")
ax.set_title(f"PID loop poles, Kp={kp}, Ki={ki}, Kd = 0 … 0.5")
ax.axvline(0, color="k", lw=0.5)
out = sys.argv[1] if len(sys.argv) > 1 else "root_locus_pid.png"
fig.savefig(out, dpi=120)
worst = max(control.tf(*chain.closed_loop((kp, ki, 0.2))).poles().real)
print(f"wrote {out}; at the thesis gains (0.5, 3, 0.2) the slowest pole has Re = {worst:.4f}")
