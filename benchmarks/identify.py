"""Identification benchmarks (issue 19): resvib's LSCF against sdypy-ema's on the same FRFs,
and ERA on a long free decay.

1. The three real accelerances of tests/data (1001 lines each, band 10..1000 Hz, orders
   1..60): ``identify_frf`` (reading excluded; LSCF, the stabilisation diagram, the
   automatic choice, LSFD and the uncertainties) against sdypy-ema's ``get_poles`` (LSCF
   alone, order 60) where it is installed. Target: under 1 s.
2. A free decay of 1e5 samples (the thesis chain after a move, 100 s at 1 kHz, 20 dB of
   white noise, band 0.3..10 Hz): ``identify_decay``. Target: under 2 s.

Run ``python -m benchmarks.identify`` (one BLAS thread).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .timing import best_of, record

__all__ = ["main"]

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"


def bench_frf() -> None:
    from resvib.measure.frf import read_frfs
    from resvib.measure.identify import identify_frf

    frf = read_frfs([DATA / f"meas_point_{i}.txt" for i in (1, 2, 3)], unit="(m/s^2)/N",
                    frequency_axis=(0, 1))
    seconds, result = best_of(lambda: identify_frf(frf, band=(10, 1000)), repeat=5)
    print(f"identify_frf, 3 x 1001 lines, orders 1..60: {seconds:.3f} s "
          f"({len(result.modes)} modes; target < 1 s)")
    fields = {"seconds": seconds, "target_s": 1.0}
    try:
        from sdypy import EMA
    except ImportError:
        print("  sdypy-ema not installed: no baseline")
    else:
        def peer():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = EMA.Model(frf=frf.values, freq=frf.frequency, lower=10, upper=1000,
                                  pol_order_high=60, frf_form="accelerance")
                model.get_poles(show_progress=False)
        base, _ = best_of(peer, repeat=5)
        print(f"  sdypy-ema get_poles (LSCF alone, order 60): {base:.3f} s")
        fields["baseline_s"] = base
    record("identify", "identify_frf 3 x 1001 lines, orders 1..60", **fields)


def bench_decay() -> None:
    import resvib
    from resvib.measure.decay import identify_decay
    from resvib.notation import profile_from_notation

    model = resvib.load_system("thesis-chain").linear_model()
    profile = profile_from_notation("[*,0,t1h,2]", 0.1, model.half_periods())
    response = resvib.simulate(model, {"z": profile}, t_end=profile.t_move + 100.0,
                               dt=1e-3, method="exact")
    after = response.time >= profile.t_move
    t = response.time[after][:100_000] - response.time[after][0]
    y = response.output_acceleration("x4")[after][:100_000]
    y = y + np.random.default_rng(1).standard_normal(y.size) * np.sqrt(np.mean(y**2)) / 10
    seconds, result = best_of(lambda: identify_decay(t, y, band=(0.3, 10.0)), repeat=3)
    print(f"identify_decay, {t.size} samples: {seconds:.3f} s ({len(result.modes)} modes; "
          "target < 2 s)")
    record("identify", "identify_decay 1e5 samples", seconds=seconds, target_s=2.0)


def main() -> None:
    """Run the identification benchmarks."""
    bench_frf()
    bench_decay()


if __name__ == "__main__":
    main()
