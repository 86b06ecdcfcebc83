"""Passive-control benchmarks (issue: motion profiles, integrators, spectra)."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import scipy.integrate

from resvib import Chain
from resvib.design import sweep, sweep_histories
from resvib.notation import profile_from_notation
from resvib.signals import forcing, input_signals
from resvib.solvers import simulate

from .timing import best_of

__all__ = ["main"]

MODEL = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200]).linear_model()
TIMES = np.arange(6001) * 1e-3


def _solve_ivp(profile, rtol=1e-8):
    a = MODEL.state_matrix()
    n = MODEL.n_dof
    signals = input_signals(MODEL, {"z": profile})
    minv = np.linalg.inv(MODEL.M)

    def rhs(t, x):
        dx = a @ x
        dx[n:] += minv @ forcing(MODEL, signals, t)[0]
        return dx

    return scipy.integrate.solve_ivp(rhs, (0, TIMES[-1]), np.zeros(2 * n), t_eval=TIMES,
                                     rtol=rtol, atol=1e-12, method="RK45")




def bench_single_case() -> None:
    """One Table 2.1 case, full 6 s response at 1 ms: exact vs solve_ivp RK45 (rtol 1e-8)."""
    profile = profile_from_notation("[*,0,t1h,2]", 0.05, MODEL.half_periods())
    t_ivp, ivp = best_of(lambda: _solve_ivp(profile), 2)
    t_exact, ex = best_of(lambda: simulate(MODEL, {"z": profile}, 6.0, 1e-3))
    reference = simulate(MODEL, {"z": profile}, 6.0, 1e-3, method="cvodes", rtol=1e-12,
                         atol=1e-15).output()
    err_ivp = np.max(np.abs(ivp.y[3] - reference))
    err_exact = np.max(np.abs(ex.output() - reference))
    print("one Table 2.1 case, 6001 samples of the full state")
    print(f"  baseline  solve_ivp RK45 rtol 1e-8   {t_ivp * 1e3:9.2f} ms  "
          f"max error {err_ivp:.2e} m")
    print(f"  candidate resvib exact (modal)       {t_exact * 1e3:9.2f} ms  max error "
          f"{err_exact:.2e} m   speed-up {t_ivp / t_exact:7.1f}x (target >= 20x)")


def bench_sweep_histories() -> None:
    """1000-case t_dec sweep with full histories vs a loop of solve_ivp (timed on 10 cases)."""
    values = np.linspace(0.1, 1.9, 1000)
    sample = values[:: 100]
    start = time.perf_counter()
    for value in sample:
        _solve_ivp(profile_from_notation(f"[*,0,{float(value)!r},2]", 0.05,
                                         MODEL.half_periods()))
    per_case = (time.perf_counter() - start) / sample.size
    t_batch, histories = best_of(lambda: sweep_histories(MODEL, 0.05, "[*,0,T,2]", "t_dec",
                                                       values, TIMES), 2)
    assert histories.shape == (1000, TIMES.size)
    print("1000-case t_dec sweep with full histories (6001 samples each)")
    print(f"  baseline  loop of solve_ivp          {per_case * 1000:9.2f} s   (10 cases timed, "
          "scaled to 1000)")
    print(f"  candidate batched modal histories    {t_batch:9.3f} s   speed-up "
          f"{per_case * 1000 / t_batch:7.1f}x (target >= 100x)")


def bench_metric_spectrum() -> None:
    """Metric-only spectrum: cases per second of the closed-form residual RMS."""
    values = np.linspace(0.05, 1.95, 100_000)
    t_metric, _ = best_of(lambda: sweep(MODEL, 0.05, "[*,0,T,2]", "t_dec", values))
    single = profile_from_notation("[*,0,t1h,2]", 0.05, MODEL.half_periods())
    t_one, _ = best_of(lambda: simulate(MODEL, {"z": single}, 6.0, 1e-3))
    print("metric-only spectrum, 10^5 cases")
    print(f"  baseline  one exact history + RMS     {1 / t_one:12.0f} cases/s")
    print(f"  candidate closed-form residual RMS    {values.size / t_metric:12.0f} cases/s   "
          f"speed-up {t_one * values.size / t_metric:9.0f}x (target >= 1e5 cases/s)")


def bench_memory() -> None:
    """Peak memory allocated by a 10^5-case metric-only sweep (tracemalloc, NumPy included).

    (ru_maxrss of a child process is not used: on Linux it inherits the parent's peak.)
    """
    peaks = {}
    for n in (2, 100_000):
        values = np.linspace(0.05, 1.95, n)
        tracemalloc.start()
        sweep(MODEL, 0.05, "[*,0,T,2]", "t_dec", values)
        peaks[n] = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    print("peak memory allocated by a metric-only sweep (tracemalloc)")
    print(f"  baseline  2 cases                   {peaks[2]:9.2f} MB")
    print(f"  candidate 10^5 cases                {peaks[100_000]:9.2f} MB   ratio "
          f"{peaks[100_000] / peaks[2]:7.1f} (target < 1024 MB)")


def main() -> None:
    """Run the passive-control benchmarks."""
    for bench in (bench_single_case, bench_sweep_histories, bench_metric_spectrum, bench_memory):
        bench()


if __name__ == "__main__":
    main()
