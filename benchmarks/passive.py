"""Passive-control benchmarks: each figure against what a user would write.

Baselines timed in the same run: ``scipy.integrate.solve_ivp`` with a plain right-hand
side (z and z' of the trapezoid written by hand, no resvib call inside), python-control's
``forced_response`` on the same state space, the plain NumPy complex-modal closed form
(:class:`PlainClosedForm`, exact like resvib's) and, for many cases on one grid, the
same closed form on a basis e^{lam t} shared by every case (:class:`SharedBasisClosedForm`);
agreements against a CVODES run at rtol 1e-12 or between the exact pairs (limit 1e-7),
bounds (memory for histories, flops for the metric-only spectrum) and the targets of
issue 14 ("closed forms near the bound"), each printed as met or not.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import scipy.integrate

from resvib import Chain
from resvib.design import sweep, sweep_histories
from resvib.notation import profile_from_notation
from resvib.solvers import simulate

from .timing import best_of, record

__all__ = ["main"]

MODEL = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200]).linear_model()
TIMES = np.arange(6001) * 1e-3
T_RES = 4.0  # s, the residual window of the sweeps


def trapezoid_pieces(profile) -> tuple[np.ndarray, np.ndarray]:
    """Breaks (s) and ascending local coefficients of z(t) of a trapezoidal move, by hand."""
    d, ta, tc, td = profile.distance, profile.t_acc, profile.t_con, profile.t_dec
    v = d / (0.5 * ta + tc + 0.5 * td)
    za, zc = 0.5 * v * ta, 0.5 * v * ta + v * tc
    breaks = np.array([0.0, ta, ta + tc, ta + tc + td])
    coefficients = np.array([[0.0, 0.0, 0.5 * v / ta], [za, v, 0.0],
                             [zc, v, -0.5 * v / td], [d, 0.0, 0.0]])
    return breaks, coefficients


def plain_rhs_solve_ivp(profile, rtol=1e-8):
    """What a user writes: solve_ivp with a plain right-hand side (z, z' by hand)."""
    a = MODEL.state_matrix()
    n = MODEL.n_dof
    minv = np.linalg.inv(MODEL.M)
    g0, g1 = minv @ MODEL.B0[:, 0], minv @ MODEL.B1[:, 0]
    breaks, c = trapezoid_pieces(profile)

    def rhs(t, x):
        p = min(int(np.searchsorted(breaks, t, side="right")) - 1, 3)
        tau = t - breaks[p]
        z = c[p, 0] + tau * (c[p, 1] + tau * c[p, 2])
        zd = c[p, 1] + 2.0 * tau * c[p, 2]
        dx = a @ x
        dx[n:] += g0 * z + g1 * zd
        return dx

    return scipy.integrate.solve_ivp(rhs, (0, TIMES[-1]), np.zeros(2 * n), t_eval=TIMES,
                                     rtol=rtol, atol=1e-12, method="RK45").y[3]


class PlainClosedForm:
    """What a user writes with NumPy: the complex-modal closed form of x' = A x + B z.

    Set up once (eigen-decomposition of the proper realisation); each call is exact
    for the piecewise-quadratic z of a trapezoidal move: on a piece,
    eta(tau) = e^{lam tau} eta_p + beta sum_k c_k I_k, I_k = int_0^tau e^{lam (tau - s)} s^k ds
    (I_0 = (e^{lam tau} - 1)/lam, I_k = (k I_{k-1} - tau^k)/lam).
    """

    def __init__(self, model) -> None:
        a, b, c, d = model.state_space_matrices()
        self.lam, vectors = np.linalg.eig(a)
        self.beta = np.linalg.solve(vectors, b[:, 0])
        self.row = c[model.output_index("x4")] @ vectors
        self.d = float(d[model.output_index("x4"), 0])

    def __call__(self, profile, times) -> np.ndarray:
        lam, beta = self.lam, self.beta
        breaks, c = trapezoid_pieces(profile)
        eta = np.zeros(lam.size, dtype=complex)
        y = np.empty(times.size)
        ends = np.append(breaks[1:], np.inf)
        for p, (start, end) in enumerate(zip(breaks, ends, strict=True)):
            inside = (times >= start) & (times < end)
            tau = np.append(times[inside] - start, end - start if np.isfinite(end) else 0.0)
            e = np.exp(np.outer(tau, lam))
            i0 = (e - 1.0) / lam
            i1 = (i0 - tau[:, None]) / lam
            i2 = (2.0 * i1 - tau[:, None] ** 2) / lam
            states = e * eta + beta * (c[p, 0] * i0 + c[p, 1] * i1 + c[p, 2] * i2)
            z = c[p, 0] + tau * (c[p, 1] + tau * c[p, 2])
            y[inside] = (states[:-1] @ self.row).real + self.d * z[:-1]
            eta = states[-1]
        return y


class SharedBasisClosedForm(PlainClosedForm):
    """What a user writes with NumPy for many cases on one grid: the same closed form with
    the basis e^{lam t} computed once and shared by every case and piece.

    On a piece that starts at s, I_0 = (e^{lam tau} - 1)/lam, I_1 = (I_0 - tau)/lam and
    I_2 = (2 I_1 - tau^2)/lam make eta(t) = e^{lam tau} a + (a polynomial in tau), and
    e^{lam tau} = E(t) e^{-lam s} with E = exp(outer(times, lam)) shared: each case and
    piece costs one matrix-vector product on its slice of samples and a quadratic.
    """

    def histories(self, profiles, times) -> np.ndarray:
        """x4 of every profile at ``times`` (increasing), shape (len(profiles), N)."""
        lam, beta, row = self.lam, self.beta, self.row
        inv = 1.0 / lam
        basis = np.exp(np.outer(times, lam))  # shared by all cases
        out = np.empty((len(profiles), times.size))
        for i, profile in enumerate(profiles):
            breaks, c = trapezoid_pieces(profile)
            c0, c1, c2 = c[:, :1], c[:, 1:2], c[:, 2:3]
            q = np.stack([c0 * inv + c1 * inv**2 + 2 * c2 * inv**3,
                          c1 * inv + 2 * c2 * inv**2, c2 * inv], axis=1)  # (P, 3, modes)
            # y = Re(row E(t) e^{-lam s} a) + k0 + k1 tau + k2 tau^2 on every piece
            k = self.d * c - (q @ (row * beta)).real
            starts = np.searchsorted(times, breaks, side="left")
            ends = np.append(starts[1:], times.size)
            eta = np.zeros(lam.size, dtype=complex)
            for p, start in enumerate(breaks):
                amplitude = eta + beta * q[p, 0]
                lo, hi = starts[p], ends[p]
                if hi > lo:
                    tau = times[lo:hi] - start
                    y = (basis[lo:hi] @ (row * amplitude * np.exp(-lam * start))).real
                    out[i, lo:hi] = y + (k[p, 0] + tau * (k[p, 1] + tau * k[p, 2]))
                if p + 1 < breaks.size:
                    length = breaks[p + 1] - start
                    eta = np.exp(lam * length) * amplitude - beta * (
                        q[p, 0] + length * (q[p, 1] + length * q[p, 2]))
        return out


def plain_forced_response(profile):
    """python-control's forced_response on the proper realisation, z sampled at 1 ms."""
    import control

    system = MODEL.to_statespace()
    breaks, c = trapezoid_pieces(profile)
    p = np.minimum(np.searchsorted(breaks, TIMES, side="right") - 1, 3)
    tau = TIMES - breaks[p]
    z = c[p, 0] + tau * (c[p, 1] + tau * c[p, 2])
    return control.forced_response(system, TIMES, z).outputs[MODEL.output_index("x4")]


def _relative(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def bench_single_case() -> None:
    """One Table 2.1 case, 6 s at 1 ms: resvib exact against what a user would write."""
    profile = profile_from_notation("[*,0,t1h,2]", 0.05, MODEL.half_periods())
    closed = PlainClosedForm(MODEL)
    reference = simulate(MODEL, {"z": profile}, 6.0, 1e-3, method="cvodes", rtol=1e-12,
                         atol=1e-15).output()
    t_exact, ex = best_of(lambda: simulate(MODEL, {"z": profile}, 6.0, 1e-3).output(), 20)
    runs = {
        "solve_ivp RK45 rtol 1e-8, plain rhs": best_of(lambda: plain_rhs_solve_ivp(profile), 3),
        "control.forced_response": best_of(lambda: plain_forced_response(profile), 5),
        "plain NumPy modal closed form": best_of(lambda: closed(profile, TIMES), 20),
    }
    err_exact = _relative(ex, reference)
    # bound: writing what the Response holds (t, q, q' of 4 coordinates, the input)
    t_write, _ = best_of(lambda: np.full((TIMES.size, 10), 1.0), 20)
    print("one Table 2.1 case, x4 at 6001 samples (reference: CVODES rtol 1e-12)")
    print(f"  candidate resvib exact (modal)              {t_exact * 1e3:9.3f} ms   "
          f"error {err_exact:.1e} (relative to the peak)")
    for name, (seconds, y) in runs.items():
        error = _relative(y, reference)
        print(f"  baseline  {name:<36} {seconds * 1e3:9.3f} ms   error {error:.1e}   "
              f"ratio {seconds / t_exact:6.2f} (baseline / resvib)")
        fields = {}
        if name == "plain NumPy modal closed form":
            pair = _relative(ex, y)
            fields = {"target": "ratio >= 0.667 (resvib within 1.5x of the closed form)",
                      "bound": {"write the Response's arrays s": t_write,
                                "candidate / bound": t_exact / t_write}}
            print(f"  agreement resvib exact vs plain closed form (both exact): {pair:.1e} "
                  "(limit 1e-7)")
            print(f"  bound     writing the Response's 0.5 MB     {t_write * 1e3:9.3f} ms   "
                  f"(memory; resvib at {t_exact / t_write:.0f}x it)")
            print(f"  target    ratio >= 0.667 (within 1.5x)      ratio {seconds / t_exact:.2f}"
                  f"   {'met' if seconds / t_exact >= 1 / 1.5 else 'NOT met'}")
            assert pair < 1e-7, pair
        record("passive", f"single case vs {name}", baseline_s=seconds, candidate_s=t_exact,
               ratio=seconds / t_exact, agreement={"baseline vs reference": error,
                                                   "resvib vs reference": err_exact,
                                                   **({"resvib vs plain closed form": pair}
                                                      if fields else {})}, **fields)
    assert err_exact < 1e-7, err_exact


def bench_sweep_histories() -> None:
    """1000-case t_dec sweep with full histories against the baselines."""
    values = np.linspace(0.1, 1.9, 1000)
    profiles = [profile_from_notation(f"[*,0,{float(v)!r},2]", 0.05, MODEL.half_periods())
                for v in values]
    closed = PlainClosedForm(MODEL)
    shared = SharedBasisClosedForm(MODEL)
    ivp_sample = range(0, 1000, 100)
    started = time.perf_counter()
    for i in ivp_sample:
        plain_rhs_solve_ivp(profiles[i])
    per_ivp = (time.perf_counter() - started) / len(ivp_sample)
    sample = range(0, 1000, 10)
    t_plain, plain = best_of(lambda: [closed(profiles[i], TIMES) for i in sample], 2)
    per_plain = t_plain / len(sample)
    t_shared, basis = best_of(lambda: shared.histories(profiles, TIMES), 5)
    t_batch, histories = best_of(lambda: sweep_histories(MODEL, 0.05, "[*,0,T,2]", "t_dec",
                                                       values, TIMES), 5)
    assert histories.shape == (1000, TIMES.size)
    pair = max(_relative(histories[i], y) for i, y in zip(sample, plain, strict=True))
    pair_shared = max(_relative(histories[i], basis[i]) for i in range(values.size))
    t_write, _ = best_of(lambda: np.full((1000, TIMES.size), 1.0), 5)
    ratio = t_shared / t_batch
    print("1000-case t_dec sweep with full histories (6001 samples each)")
    print(f"  baseline  loop of solve_ivp (plain rhs)    {per_ivp * 1000:9.3f} s   "
          f"(10 cases timed, scaled)   ratio {per_ivp * 1000 / t_batch:7.1f}")
    print(f"  baseline  loop of the plain closed form    {per_plain * 1000:9.3f} s   "
          f"(100 cases timed, scaled)  ratio {per_plain * 1000 / t_batch:7.2f}")
    print(f"  baseline  shared-basis NumPy closed form   {t_shared:9.3f} s   "
          f"(all 1000 cases)           ratio {ratio:7.2f}")
    print(f"  candidate resvib sweep_histories           {t_batch:9.3f} s   agreement with "
          f"the plain closed form {pair:.1e}, the shared basis {pair_shared:.1e} (limit 1e-7)")
    print(f"  bound     writing the 48 MB result         {t_write:9.3f} s   (memory; "
          f"resvib at {t_batch / t_write:.1f}x it)")
    print(f"  target    ratio >= 0.5 against the shared basis (within 2x)   ratio {ratio:.2f}"
          f"   {'met' if ratio >= 0.5 else 'NOT met'}")
    bound = {"write result s": t_write, "candidate / bound": t_batch / t_write}
    record("passive", "sweep_histories vs loop of solve_ivp", baseline_s=per_ivp * 1000,
           candidate_s=t_batch, ratio=per_ivp * 1000 / t_batch, bound=bound)
    record("passive", "sweep_histories vs loop of plain closed form",
           baseline_s=per_plain * 1000, candidate_s=t_batch, ratio=per_plain * 1000 / t_batch,
           agreement={"resvib vs plain closed form": pair}, bound=bound)
    record("passive", "sweep_histories vs shared-basis closed form", baseline_s=t_shared,
           candidate_s=t_batch, ratio=ratio,
           agreement={"resvib vs shared-basis closed form": pair_shared}, bound=bound,
           target="ratio >= 0.5 (resvib within 2x of the shared-basis closed form)")
    assert pair < 1e-7 and pair_shared < 1e-7, (pair, pair_shared)


def _gflops() -> float:
    """Measured double-precision rate of one core (dgemm 1000^3), GFLOP/s."""
    a = np.random.default_rng(0).standard_normal((1000, 1000))
    seconds, _ = best_of(lambda: a @ a, 3)
    return 2e9 / seconds / 1e9


def _exponentials_per_case(call, cases: int) -> float:
    """Complex exponentials (np.exp elements) the metric takes per case, counted on a run."""
    count = [0]
    real_exp = np.exp

    def counting(x, *args, **kwargs):
        x = np.asarray(x)
        if np.iscomplexobj(x):
            count[0] += x.size
        return real_exp(x, *args, **kwargs)

    np.exp = counting  # the library calls np.exp through the module: every call counted
    try:
        call()
    finally:
        np.exp = real_exp
    return count[0] / cases


def _exp_rate() -> float:
    """Measured complex128 np.exp throughput of one core, exponentials/s."""
    z = np.random.default_rng(1).standard_normal(1_000_000) * (-0.05 + 1j)
    seconds, _ = best_of(lambda: np.exp(z), 5)
    return z.size / seconds


def bench_metric_spectrum() -> None:
    """Metric-only spectrum: cases per second of the closed-form residual RMS."""
    values = np.linspace(0.05, 1.95, 100_000)
    t_metric, result = best_of(lambda: sweep(MODEL, 0.05, "[*,0,T,2]", "t_dec", values), 5)
    few = values[::100]  # 1000 cases: the fixed cost of a call shows
    t_few, _ = best_of(lambda: sweep(MODEL, 0.05, "[*,0,T,2]", "t_dec", few), 50)
    closed = PlainClosedForm(MODEL)
    sample = values[::1000]
    fine = np.arange(0, 12001) * 5e-4  # 0.5 ms to 6 s: every move (2 s) and its window

    def plain_metric():
        out = []
        for v in sample:
            profile = profile_from_notation(f"[*,0,{float(v)!r},2]", 0.05, MODEL.half_periods())
            y = closed(profile, fine)
            t_m = profile.t_acc + profile.t_con + profile.t_dec
            inside = (fine >= t_m) & (fine <= t_m + T_RES)
            deviation = y[inside] - 0.05
            out.append(np.sqrt(np.trapezoid(deviation**2, fine[inside]) / T_RES))
        return np.array(out)

    t_plain, plain = best_of(plain_metric, 2)
    resvib_rms = result.rms_displacement[::1000]
    agreement = _relative(resvib_rms, plain)
    rate, plain_rate, few_rate = values.size / t_metric, sample.size / t_plain, few.size / t_few
    gflops = _gflops()
    bound = gflops * 1e9 / 3e3  # about 3e3 flops a case (4 modes, closed-form window energy)
    # the second bound: complex exponentials, as taken (block tables on a uniform sweep) and
    # as a direct evaluation would take them (one per mode and phase: 3 x 4 a case)
    per_case = _exponentials_per_case(
        lambda: sweep(MODEL, 0.05, "[*,0,T,2]", "t_dec", values), values.size)
    exp_rate = _exp_rate()
    direct = 3 * MODEL.n_dof
    exp_bound = exp_rate / max(per_case, 1e-300)
    print("metric-only spectrum (residual RMS of x4 over 4 s after the move)")
    print(f"  baseline  plain closed-form history + RMS {plain_rate:12.0f} cases/s")
    print(f"  candidate resvib, 10^5 cases              {rate:12.0f} cases/s   ratio "
          f"{rate / plain_rate:7.0f}; agreement with the sampled (0.5 ms trapezoid) RMS "
          f"{agreement:.1e} (limit 1e-4: the trapezoid rule's own error)")
    print(f"  candidate resvib, 10^3 cases (one call)   {few_rate:12.0f} cases/s   ratio "
          f"{few_rate / plain_rate:7.0f}")
    print(f"  bound     ~3e3 flops a case at {gflops:.0f} GFLOP/s   {bound:12.0f} cases/s   "
          f"(resvib at {bound / rate:.1f}x below it)")
    print(f"  bound     {per_case:.2f} complex exp a case at {exp_rate / 1e6:.0f}e6/s"
          f" {exp_bound:12.0f} cases/s   (direct: {direct} a case, "
          f"{exp_rate / direct:.0f} cases/s; the block tables of a uniform sweep take "
          f"{per_case:.2f})")
    print(f"  target    >= 2e6 cases/s on one core        {rate:12.0f} cases/s   "
          f"{'met' if rate >= 2e6 else 'NOT met'} (10^3 cases: "
          f"{'met' if few_rate >= 2e6 else 'not met'})")
    record("passive", "metric spectrum", baseline_cases_per_s=plain_rate,
           candidate_cases_per_s=rate, ratio=rate / plain_rate,
           agreement={"closed-form RMS vs sampled RMS": agreement},
           bound={"cases_per_s": bound, "gflops": gflops, "bound / candidate": bound / rate,
                  "exp_cases_per_s": exp_bound, "exp_per_case": per_case,
                  "exp_per_s": exp_rate, "exp_direct_cases_per_s": exp_rate / direct},
           target=">= 2e6 cases/s on one core")
    record("passive", "metric spectrum, 1000 cases a call", baseline_cases_per_s=plain_rate,
           candidate_cases_per_s=few_rate, ratio=few_rate / plain_rate,
           bound={"cases_per_s": bound, "bound / candidate": bound / few_rate},
           target=">= 2e6 cases/s on one core")
    assert agreement < 1e-4, agreement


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
    record("passive", "metric sweep peak memory", baseline_mb=peaks[2],
           candidate_mb=peaks[100_000], target="< 1024 MB")


def main() -> None:
    """Run the passive-control benchmarks."""
    for bench in (bench_single_case, bench_sweep_histories, bench_metric_spectrum, bench_memory):
        bench()


if __name__ == "__main__":
    main()
