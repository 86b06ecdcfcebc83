"""Optimal PID gains by CasADi/IPOPT on the continuous closed loop (multi-start).

The closed-loop state space is a CasADi expression of (Kp, Ki, Kd)
(:func:`resvib.control.continuous.closed_loop_expressions`); its unit-step ITAE, integrated
by RK4 and chained by ``mapaccum``, is minimised by IPOPT from several starts, and every
candidate is scored by the exact criterion: the zero-order-hold-exact step response
(one matrix exponential per gain set) on a 2 ms grid. Stability is checked on the poles of
every candidate. This room imports the continuous loop, the metrics and the solvers' RK4
step.
"""

from __future__ import annotations

import functools
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.linalg

from ..errors import ResvibError, check_nonnegative, check_positive
from ..metrics import itae, settling_time, step_metrics
from ..model import as_model
from ..names import TUNE_CRITERIA
from ..parallel import chunk_slices, map_chunks
from ..signals import time_grid
from ..solvers.stepping import rk4_update
from .continuous import LoopParts, closed_loop_expressions, loop_parts
from .pid import DERIVATIVES, as_pid

__all__ = ["TUNE_BOUNDS", "TuneResult", "tune_pid"]


#: Default search box for tune_pid: (Kp, Ki, Kd) lower and upper bounds.
TUNE_BOUNDS = ((0.0, 10.0), (0.0, 20.0), (0.0, 2.0))


@dataclass(frozen=True)
class TuneResult:
    """Optimal PID gains.

    Attributes
    ----------
    Kp, Ki, Kd : float
        Gains (dimensionless, 1/s, s for a displacement loop).
    criterion : str
        'itae' or 'settling'.
    criterion_value : float
        ITAE (output units x s^2, over ``horizon``) or settling time (s) of the tuned
        loop, from the exact (python-control) step response.
    SettlingTime, Overshoot : float or None
        python-control conventions (s, percent of the final value).
    stable : bool
        Closed loop stable with the required margin.
    spectral_abscissa : float
        max Re p, 1/s.
    horizon : float
        Horizon of the criterion, s.
    starts : list of dict
        Every IPOPT start and Nelder-Mead polish: start gains, solution, solver status
        and the exact score of the solution (inf where it broke a limit or the margin).
    baseline : dict
        ``reference_gains`` (default the thesis' 0.5, 3, 0.2) and their ``itae``,
        ``settling`` (the search score), ``SettlingTime`` and ``Overshoot``.
    seconds : float
        Wall time of the tuning, s.
    """

    Kp: float
    Ki: float
    Kd: float
    criterion: str
    criterion_value: float
    SettlingTime: float | None
    Overshoot: float | None
    stable: bool
    spectral_abscissa: float
    horizon: float
    starts: list = field(default_factory=list, repr=False)
    baseline: dict = field(default_factory=dict, repr=False)
    seconds: float = 0.0

    @property
    def gains(self) -> tuple[float, float, float]:
        """(Kp, Ki, Kd), in the units of the loop (m/m, 1/s, s for the chain)."""
        return (self.Kp, self.Ki, self.Kd)

    def to_dict(self) -> dict:
        """The ``resvib tune --json`` schema.

        Returns
        -------
        dict
            ``Kp``, ``Ki``, ``Kd`` (units of the loop), ``criterion_value`` (output units
            x s^2 for ITAE, s for settling), ``SettlingTime`` (s) and ``Overshoot`` (%).
        """
        return {"Kp": self.Kp, "Ki": self.Ki, "Kd": self.Kd,
                "criterion_value": self.criterion_value, "SettlingTime": self.SettlingTime,
                "Overshoot": self.Overshoot}

    def __str__(self) -> str:
        lines = [f"PID tuned for {self.criterion}: Kp = {self.Kp:.6g}, Ki = {self.Ki:.6g}, "
                 f"Kd = {self.Kd:.6g}"]
        lines.append(f"  criterion value {self.criterion_value:.6g}, settling time "
                     + ("-" if self.SettlingTime is None else f"{self.SettlingTime:.4g} s")
                     + ", overshoot "
                     + ("-" if self.Overshoot is None else f"{self.Overshoot:.4g} %"))
        return "\n".join(lines)


class _Evaluator:
    """Exact step figures of the continuous loop for many gain sets (numpy, expm).

    The closed loop always carries the integrator state here (Ki may be a decision
    variable at 0); the response is the zero-order-hold-exact recursion of the
    constant unit input on the grid ``dt``.
    """

    def __init__(self, parts: LoopParts, horizon: float, dt: float, derivative: str,
                 safety: float = 1.0):
        self.parts, self.horizon, self.dt, self.derivative = parts, horizon, dt, derivative
        self.safety = safety
        self.times = time_grid(horizon, dt)

    def abscissa(self, gains) -> float:
        kp, ki, kd = gains
        a, *_ = closed_loop_expressions(self.parts, kp, ki, kd, ki != 0.0, self.derivative)
        return float(np.max(np.linalg.eigvals(a).real))

    def response(self, gains) -> tuple[np.ndarray, np.ndarray, float]:
        kp, ki, kd = gains
        a, b, c, d, *_ = closed_loop_expressions(self.parts, kp, ki, kd, True, self.derivative)
        nx = a.shape[0]
        big = np.zeros((nx + 1, nx + 1))
        big[:nx, :nx], big[:nx, nx] = a * self.dt, b.reshape(-1) * self.dt
        propagator = scipy.linalg.expm(big)
        c, d = c.reshape(-1), float(np.asarray(d).reshape(-1)[0])
        y = _held_step(propagator[:nx, :nx], propagator[:nx, nx], c, self.times.size) + d
        final = d - float(c @ np.linalg.solve(a, b.reshape(-1)))
        return self.times, y, final

    def figures(self, gains, max_overshoot) -> dict:
        gains = tuple(float(g) for g in gains)
        out = {"gains": list(gains), "itae": math.inf, "settling": math.inf,
               "SettlingTime": None, "Overshoot": None, "abscissa": self.abscissa(gains)}
        if out["abscissa"] >= 0.0 or gains[1] <= 0.0:
            return out
        t, y, final = self.response(gains)
        if not np.all(np.isfinite(y)):
            return out
        m = step_metrics(t, y, final_value=final)
        out.update(itae=itae(t, y), SettlingTime=m.SettlingTime, Overshoot=m.Overshoot)
        ok = max_overshoot is None or (m.Overshoot is not None and m.Overshoot <= max_overshoot)
        robust = settling_time(t, y, final, 0.02 * self.safety)
        out["robust_settling"] = robust
        out["settling"] = robust if (robust is not None and ok) else math.inf
        if not ok:
            out["itae"] = math.inf
        return out


#: Samples per block of :func:`_held_step` (about the square root of the 5,001 samples of
#: the exact evaluator's 10 s at 2 ms: as many blocks as samples per block).
_BLOCK = 64


def _held_step(ad: np.ndarray, bd: np.ndarray, c: np.ndarray, count: int) -> np.ndarray:
    """c x_k for k < ``count`` of x_{k+1} = A x_k + b from x_0 = 0, in blocks of samples.

    Within a block starting at sample j, c x_{j+r} = (c A^r) x_j + c x_r, with the rows
    c A^r (r < B) and the first block's c x_r computed once; x_{j+B} = A^B x_j + x_B.
    So the Python loop runs count / B times instead of count times (the recursion one
    sample at a time took 10 ms of the 11 ms of an exact evaluation at 5,001 samples);
    the sums are reassociated, a round-off change of the order of the recursion's own.

    Parameters
    ----------
    ad : ndarray, shape (n, n)
        A, the state transition over one sample (dimensionless).
    bd : ndarray, shape (n,)
        b, the state change of one sample of the unit input (state units).
    c : ndarray, shape (n,)
        The output row (output units per state unit).
    count : int
        Samples.

    Returns
    -------
    ndarray, shape (count,)
        Output units.
    """
    block = min(_BLOCK, max(count, 1))
    rows = np.empty((block, c.size))
    rows[0] = c
    for r in range(1, block):
        rows[r] = rows[r - 1] @ ad
    forced = np.empty((block + 1, c.size))  # x_r of the first block, r <= B
    forced[0] = 0.0
    for r in range(block):
        forced[r + 1] = ad @ forced[r] + bd
    power = np.linalg.matrix_power(ad, block)
    own = forced[:block] @ c  # c x_r, r < B
    out = np.empty(-(-count // block) * block)
    x = np.zeros(c.size)
    for start in range(0, out.size, block):
        out[start:start + block] = rows @ x + own
        x = power @ x + forced[block]
    return out[:count]


def _itae_solver(parts, horizon, h, max_overshoot, derivative):
    """IPOPT on the ITAE of the RK4-discretised closed loop; gains are the variables.

    The closed-loop state space is a CasADi expression of (Kp, Ki, Kd); RK4 steps of
    ``h`` seconds are chained by ``mapaccum``; |e| is smoothed as sqrt(e^2 + 1e-8);
    an overshoot limit becomes the path constraints y_k <= 1 + limit/100.
    """
    p = ca.SX.sym("p", 3)
    a, b, c, d, *_ = closed_loop_expressions(parts, p[0], p[1], p[2], True, derivative)
    nx = a.shape[0]
    x = ca.SX.sym("x", nx)
    tk = ca.SX.sym("t")

    x_next = rk4_update(lambda state: a @ state + b, x, h)
    y_next = c @ x_next + d
    e = 1.0 - y_next
    integrand = (tk + h) * ca.sqrt(e**2 + 1e-8) * h
    step = ca.Function("step", [ca.vertcat(x, tk), p],
                       [ca.vertcat(x_next, tk + h), integrand, y_next])
    steps = int(round(horizon / h))
    gains = ca.MX.sym("gains", 3)  # MX keeps the mapaccum a single call node
    out = step.mapaccum("run", steps)(ca.DM.zeros(nx + 1), ca.repmat(gains, 1, steps))
    nlp = {"x": gains, "f": ca.sum2(out[1])}
    bounds_g = None
    if max_overshoot is not None:
        nlp["g"] = out[2].T
        bounds_g = (-np.inf * np.ones(steps), (1.0 + max_overshoot / 100.0) * np.ones(steps))
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": 60,
            "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-6,
            "ipopt.acceptable_tol": 1e-4, "ipopt.sb": "yes"}
    return ca.nlpsol("tune_itae", "ipopt", nlp, opts), bounds_g


def _score(key: str, margin: float, fig: dict) -> float:
    """The criterion of a candidate's figures, infinite without the stability margin."""
    return fig[key] if fig["abscissa"] <= -margin else math.inf


def _grid_figures(evaluator: _Evaluator, max_overshoot: float | None,
                  points: list[tuple[float, float, float]]) -> list[dict]:
    """The figures of a chunk of (Kp, Ki, Kd) gain sets (the bracketing grid)."""
    return [evaluator.figures(gains, max_overshoot) for gains in points]


def _polish(exact: _Evaluator, score, max_overshoot: float | None, lbx: np.ndarray,
            ubx: np.ndarray, horizon: float, gains: list[float]) -> dict:
    """Nelder-Mead on the exact criterion from ``gains``; the figures of its result."""
    import scipy.optimize

    def objective(g):
        value = score(exact.figures(np.clip(g, lbx, ubx), max_overshoot))
        return value if math.isfinite(value) else 1e3 * horizon

    found = scipy.optimize.minimize(objective, gains, method="Nelder-Mead",
                                    options={"maxfev": 120, "xatol": 1e-4, "fatol": 1e-4})
    return exact.figures(np.clip(found.x, lbx, ubx), max_overshoot)


def _ipopt_start(parts, horizon: float, max_overshoot: float | None, derivative: str,
                 lbx: np.ndarray, ubx: np.ndarray, exact: _Evaluator, start: dict
                 ) -> tuple[dict, dict, str]:
    """One start of the multi-start: IPOPT from ``start`` (re-solved with a tighter limit
    if the 10 ms grid missed the peak); the exact figures of the start and the solution,
    and IPOPT's status. Builds its own solver (50 ms), so that it runs on any worker."""
    solver, bounds_g = _itae_solver(parts, horizon, 1e-2, max_overshoot, derivative)
    x0, limit = start["gains"], max_overshoot
    for _ in range(4):
        args = {"x0": x0, "lbx": lbx, "ubx": ubx}
        if bounds_g is not None:
            args.update(lbg=bounds_g[0], ubg=(1.0 + limit / 100.0) * np.ones_like(bounds_g[1]))
        try:
            solution = np.asarray(solver(**args)["x"], dtype=float).reshape(-1)
            status = solver.stats()["return_status"]
        except RuntimeError as error:  # IPOPT failure: keep the start
            solution, status = np.asarray(start["gains"], dtype=float), str(error)
        solution = np.clip(solution, lbx, ubx)
        fig_solution = exact.figures(solution, max_overshoot)
        if (max_overshoot is None or fig_solution["Overshoot"] is None
                or fig_solution["Overshoot"] <= max_overshoot):
            break
        limit -= fig_solution["Overshoot"] - max_overshoot + 0.02
        x0 = solution
    return exact.figures(start["gains"], max_overshoot), fig_solution, status


def _axis(lo: float, hi: float, points: int, include_zero: bool) -> np.ndarray:
    """Geometric grid over [max(lo, hi/100), hi], with 0 in front where lo = 0."""
    low = max(lo, hi / 100.0)
    values = np.geomspace(low, hi, points - (1 if include_zero and lo == 0.0 else 0))
    return np.concatenate([[0.0], values]) if include_zero and lo == 0.0 else values


def tune_pid(
    system,
    criterion: str = "itae",
    max_overshoot: float | None = None,
    feedback: str | Sequence[float] = "average",
    *,
    actuator: str | None = None,
    output: str | None = None,
    horizon: float = 10.0,
    bounds: Sequence[tuple[float, float]] = TUNE_BOUNDS,
    starts: int = 4,
    margin: float = 0.5,
    derivative: str = "error",
    input_derivatives: bool = True,
    reference_gains: Sequence[float] = (0.5, 3.0, 0.2),
    settling_safety: float = 0.9,
    executor=None,
) -> TuneResult:
    """PID gains (Kp, Ki, Kd >= 0) minimising ITAE or settling time, by CasADi/IPOPT.

    Parameters
    ----------
    system : LinearModel or a system with linear_model()
        The plant.
    criterion : {'itae', 'settling'}
        'itae': the integral of t |1 - y| dt over ``horizon`` for a unit step (output
        units x s^2). 'settling': the settling time (python-control conventions, 2 %
        band), s.
    max_overshoot : float, optional
        Overshoot limit, percent of the final value (either criterion).
    feedback : str or sequence of float
        The sensor: an output name or dimensionless coordinate weights (see
        :meth:`resvib.LinearModel.weights`).
    actuator, output
        See :func:`pid_newmark`.
    horizon : float
        Criterion horizon, s (> the settling times of interest).
    bounds : three (low, high)
        Search box of (Kp, Ki, Kd); lows >= 0.
    starts : int
        Number of IPOPT starts from the bracketing grid (6 x 6 x 6, geometric in each
        gain, 0 included for Kp and Kd): the best point of each Kd level, the best
        levels first (so that the starts lie in different basins), plus
        ``reference_gains``.
    margin : float
        Required stability margin: every pole Re p <= -margin, 1/s. The default 0.5
        (time constants <= 2 s) rejects designs whose zeros nearly cancel a slow,
        lightly damped pole: the reference then hardly excites it, so a finite-horizon
        ITAE looks excellent while any disturbance rings for tens of seconds.
    derivative, input_derivatives
        Loop structure (see :func:`closed_loop_statespace`).
    reference_gains : (Kp, Ki, Kd)
        Gains to beat (the thesis' hand-picked 0.5, 3, 0.2): one extra start, and the
        ``baseline`` of the result.
    settling_safety : float
        For 'settling': the search minimises the last exit from a band of
        settling_safety x 2 % (default 1.8 %), so that no later peak grazes the 2 %
        edge. Without it the optimum sits on a jump of the criterion, and the Newmark
        discretisation or a 0.1 % model change moves the last exit to a later peak
        (measured: 1.58 s exact, 1.68 s by Newmark at 0.5 ms). ``criterion_value`` and
        ``SettlingTime`` are the 2 % settling time of the result.
    executor : concurrent.futures.Executor, optional
        Where the IPOPT starts run, one per task (None: here, one after the other); the
        result is that of the serial run.

    Returns
    -------
    TuneResult
        The best candidate by the exact criterion (matrix-exponential step response
        on a 2 ms grid), stable with the margin.

    Raises
    ------
    ResvibError
        For bad parameters, or if no gain set in the box is stable with the margin
        (and meets the overshoot limit).

    Notes
    -----
    The NLP integrates the closed-loop state space, a CasADi expression of the gains,
    with RK4 at 10 ms (``mapaccum``) and minimises the smoothed ITAE, the overshoot
    limit as path constraints (tightened and re-solved if the 10 ms grid missed the
    true peak). Stability is checked outside by the poles of every candidate: an
    unstable loop, or one with a pole right of -margin, is never accepted. Settling
    time is piecewise smooth with jumps in the gains (the last band exit hops from
    one peak to another), so for 'settling' the IPOPT ITAE solutions are candidates
    only. Finally the exact criterion, with the margin and the overshoot limit as
    hard limits, is minimised locally by Nelder-Mead from the best two candidates.
    Every candidate (starts, IPOPT solutions, polished points) is scored by the exact
    criterion and the best wins, so the result is never worse than
    ``reference_gains`` when they lie in the box.
    """

    started = _time.perf_counter()
    if criterion not in TUNE_CRITERIA:
        raise ResvibError(f"criterion = {criterion!r}: must be 'itae' or 'settling'")
    if max_overshoot is not None:
        max_overshoot = check_positive("max_overshoot", max_overshoot)
    horizon = check_positive("horizon", horizon)
    margin = check_nonnegative("margin", margin)
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ResvibError(f"starts = {starts!r}: must be an integer >= 1")
    try:
        box = [tuple(float(v) for v in pair) for pair in bounds]
    except (TypeError, ValueError):
        raise ResvibError(f"bounds = {bounds!r}: must be three (low, high) pairs") from None
    if len(box) != 3 or any(len(pair) != 2 for pair in box):
        raise ResvibError(f"bounds = {bounds!r}: must be three (low, high) pairs")
    for name, (lo, hi) in zip(("Kp", "Ki", "Kd"), box, strict=True):
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
            raise ResvibError(
                f"bounds[{name}] = ({lo}, {hi}): must be finite with 0 <= low < high"
            )
    reference_gains = as_pid(reference_gains).gains
    if derivative not in DERIVATIVES:
        raise ResvibError(f"derivative = {derivative!r}: must be one of {', '.join(DERIVATIVES)}")
    parts = loop_parts(as_model(system), feedback, actuator, output, input_derivatives)
    safety = check_positive("settling_safety", settling_safety)
    if safety > 1.0:
        raise ResvibError(f"settling_safety = {safety!r}: must be in (0, 1]")
    exact = _Evaluator(parts, horizon, 2e-3, derivative, safety)
    key = "itae" if criterion == "itae" else "settling"
    lbx = np.array([lo for lo, _ in box])
    ubx = np.array([hi for _, hi in box])

    score = functools.partial(_score, key, margin)

    # bracketing pass: a coarse geometric grid over the box
    coarse = _Evaluator(parts, horizon, 1e-2, derivative, safety)
    axes = (_axis(*box[0], 6, True), _axis(*box[1], 6, False), _axis(*box[2], 6, True))
    points = [(kp, ki, kd) for kp in axes[0] for ki in axes[1] for kd in axes[2]]
    work = functools.partial(_grid_figures, coarse, max_overshoot)
    grid = [fig for part in map_chunks(work, [points[sl] for sl in chunk_slices(len(points), 36)],
                                       executor=executor, desc="bracketing grid (chunks)")
            for fig in part]
    # diverse starts: the best grid point of each Kd level, the best levels first
    best_per_level: dict[float, dict] = {}
    for g in grid:
        level = g["gains"][2]
        if math.isfinite(score(g)) and (level not in best_per_level
                                        or score(g) < score(best_per_level[level])):
            best_per_level[level] = g
    chosen = sorted(best_per_level.values(), key=score)[: int(starts)]
    inside = bool(np.all(np.asarray(reference_gains) >= lbx)
                  and np.all(np.asarray(reference_gains) <= ubx))
    if inside:
        chosen.append(coarse.figures(reference_gains, max_overshoot))
    if not any(math.isfinite(score(g)) for g in chosen):
        raise ResvibError(
            f"bounds = {box}: no gain set on the search grid is stable with margin "
            f"{margin} 1/s" + ("" if max_overshoot is None
                               else f" and overshoot <= {max_overshoot} %")
        )
    work = functools.partial(_ipopt_start, parts, horizon, max_overshoot, derivative, lbx,
                             ubx, exact)
    candidates, record = [], []
    for fig_start, fig_solution, status in map_chunks(work, chosen, executor=executor,
                                                      desc="IPOPT starts"):
        candidates += [fig_start, fig_solution]
        record.append({"start": fig_start["gains"], "solution": fig_solution["gains"],
                       "status": status, "exact": score(fig_solution)})
    # local polish of the exact criterion (stability margin and overshoot as hard
    # limits) from the two best candidates: settling time is not smooth enough for
    # IPOPT, and an IPOPT solution outside the margin is rejected, not repaired
    seeds = [c for c in sorted(candidates, key=score)[:2] if math.isfinite(score(c))]
    work = functools.partial(_polish, exact, score, max_overshoot, lbx, ubx, horizon)
    polished = list(map_chunks(work, [c["gains"] for c in seeds], executor=executor,
                               desc="Nelder-Mead polish"))
    for candidate, fig in zip(seeds, polished, strict=True):
        record.append({"start": candidate["gains"], "solution": fig["gains"],
                       "status": "Nelder-Mead on the exact criterion", "exact": score(fig)})
    candidates += polished
    best = min(candidates, key=score)
    if not math.isfinite(score(best)):
        raise ResvibError("tune_pid: no candidate met the stability margin and the limits")
    baseline = exact.figures(reference_gains, max_overshoot)
    kp, ki, kd = best["gains"]
    value = best["itae"] if criterion == "itae" else best["SettlingTime"]
    return TuneResult(
        Kp=kp, Ki=ki, Kd=kd, criterion=criterion, criterion_value=float(value),
        SettlingTime=best["SettlingTime"], Overshoot=best["Overshoot"],
        stable=bool(best["abscissa"] <= -margin), spectral_abscissa=best["abscissa"],
        horizon=horizon, starts=record,
        baseline={"gains": list(reference_gains), "itae": baseline["itae"],
                  "settling": baseline["settling"],
                  "SettlingTime": baseline["SettlingTime"],
                  "Overshoot": baseline["Overshoot"]},
        seconds=_time.perf_counter() - started,
    )
