"""Bode plot of the thesis chain: X4/Z (base to end mass) and the receptance H41.

Both python-control objects hold the chain's exact polynomials but are evaluated (here, by
bode_plot) from direct solves of (s^2 M + s C + K) x = b, not by Horner's rule.

Run: .venv/bin/python examples/bode_h41.py [out.png]
"""

import sys

import control
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from resvib.io import load_system  # noqa: E402
from resvib.transfer import accurate_transfer_function, polynomial_condition  # noqa: E402

chain = load_system("thesis-chain")
model = chain.linear_model()
base_to_tip = model.to_transfer_function(input="z", output="x4")
receptance = accurate_transfer_function(*chain.receptance(), chain.receptance_response)
omega = 2 * np.pi * np.logspace(-1, 1.5, 2000)  # 0.1 ... 31.6 Hz, rad/s
control.bode_plot([base_to_tip, receptance], omega, Hz=True, dB=True,
                  label=["X4/Z", "H41 (m/N)"])
out = sys.argv[1] if len(sys.argv) > 1 else "bode_h41.png"
plt.savefig(out, dpi=120)
print(f"wrote {out}; resonances at", [f"{f:.3f} Hz" for f in
                                       model.modes().damped_frequencies_hz])
print("H41", polynomial_condition(*chain.receptance()))
