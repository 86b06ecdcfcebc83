"""The recommendation of a design table (issue 20 item 2) and Klipper's figures.

Klipper's smoothing, max_accel and remaining vibrations are checked against the published
formulas (klippy/extras/shaper_calibrate.py) on cases computed by hand and against an
independent loop-and-bisection form written here; the goal logic on real design tables of
the thesis chain, each choice checked against a brute-force reading of the rows.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from resvib import cli
from resvib.design import (
    KLIPPER_SCV,
    KLIPPER_TARGET_SMOOTHING,
    Limits,
    design,
    klipper_max_acceleration,
    klipper_smoothing,
    klipper_vibrations,
    recommend,
    row_figures,
    shaper,
    zv,
)
from resvib.io import load_system, parse_system

ONE_MODE = ('[modal]\ninput = "axis"\ninput_unit = "m"\noutputs = ["x"]\n'
            'output_units = ["m"]\n[[modal.modes]]\nfrequency = 20.0\ndamping = 0.0\n'
            'gains = [1.0]\n')


@pytest.fixture(scope="module")
def chain():
    return load_system("thesis-chain")


@pytest.fixture(scope="module")
def table(chain):
    """The README's design table: every method, v 0.1 m/s, a 0.2 m/s^2."""
    return design(chain, 0.05, Limits(0.1, 0.2))


# ------------------------------------------------------------------ Klipper's formulas
def _smoothing_loop(times, amplitudes, accel, scv):
    """Klipper's published smoothing, written as its loop (an independent form)."""
    total = sum(amplitudes)
    ts = sum(a * t for a, t in zip(amplitudes, times, strict=True)) / total
    off90 = off180 = 0.0
    for a, t in zip(amplitudes, times, strict=True):
        if t >= ts:
            off90 += a * (scv + 0.5 * accel * (t - ts)) * (t - ts)
        off180 += a * 0.5 * accel * (t - ts) ** 2
    return max(off90 * math.sqrt(2.0) / total, off180 / total)


def _bisect(ok):
    """The published bisection of find_shaper_max_accel (1e-8 resolution)."""
    left = right = 1.0
    if not ok(1e-9):
        return 0.0
    while not ok(left):
        right, left = left, left * 0.5
    if right == left:
        while ok(right):
            right *= 2.0
    while right - left > 1e-8:
        middle = 0.5 * (left + right)
        left, right = (middle, right) if ok(middle) else (left, middle)
    return left


def test_zv_smoothing_and_max_accel_by_hand():
    # undamped ZV at 50 Hz: impulses 1/2, 1/2 at 0 and T/2 (T = 20 ms), centre T/4;
    # 180 deg: a/2 (T/4)^2 = a T^2 / 32; 90 deg: sqrt(2)/2 (scv + a T/8) T/4
    one = zv(50.0)
    period = 0.02
    assert klipper_smoothing(one, 5000.0, 5.0) == pytest.approx(5000 * period ** 2 / 32,
                                                                rel=1e-13)  # 0.0625 mm
    assert klipper_smoothing(one, 0.0, 5.0) == pytest.approx(
        math.sqrt(2) / 2 * 5.0 * period / 4, rel=1e-13)
    # max accel at 0.12 mm: 180 deg gives 0.12 * 32 / T^2 = 9600 mm/s^2, 90 deg 11576
    assert klipper_max_acceleration(one, 5.0, 0.12) == pytest.approx(9600.0, rel=1e-12)
    # the same in SI (the defaults are Klipper's 5 mm/s and 0.12 mm in metres)
    assert klipper_max_acceleration(one) == pytest.approx(9.6, rel=1e-12)
    assert KLIPPER_SCV == 5e-3 and KLIPPER_TARGET_SMOOTHING == 0.12e-3


@pytest.mark.parametrize("name", ["zv", "mzv", "zvd", "ei", "2hump-ei", "3hump-ei"])
@pytest.mark.parametrize("zeta", [0.0, 0.1])
def test_smoothing_matches_the_published_loop_and_bisection(name, zeta):
    one = shaper(name, 42.0, zeta)
    times, amplitudes = one.times.tolist(), one.amplitudes.tolist()
    for accel in (0.0, 1000.0, 5000.0, 20000.0):
        assert klipper_smoothing(one, accel, 5.0) == pytest.approx(
            _smoothing_loop(times, amplitudes, accel, 5.0), rel=1e-12)
    theirs = _bisect(lambda a: _smoothing_loop(times, amplitudes, a, 5.0) <= 0.12)
    assert klipper_max_acceleration(one, 5.0, 0.12) == pytest.approx(theirs, abs=2e-8)


def test_max_accel_zero_and_unbounded():
    slow = zv(1.0)  # the scv term alone: sqrt(2)/2 * 5 mm/s * 0.25 s = 0.88 mm > 0.12 mm
    assert klipper_max_acceleration(slow, 5.0, 0.12) == 0.0
    assert klipper_max_acceleration(([0.0], [1.0]), 5.0, 0.12) == math.inf


def test_remaining_vibrations_by_hand():
    # one frequency bin: t = psd / 20, so the figure is (V - 0.05) / 0.95; the undamped ZV
    # for 20 Hz at 22 Hz leaves V = |cos(pi/2 * 1.1)| = sin(0.05 pi)
    one = zv(20.0)
    v = math.sin(0.05 * math.pi)
    assert klipper_vibrations(one, [22.0], [3.0], damping_ratios=[0.0]) == pytest.approx(
        (v - 0.05) / 0.95, rel=1e-12)
    # a spectrum, pessimised over Klipper's damping ratios, by the published formula
    freqs = np.linspace(10.0, 40.0, 61)
    psd = np.exp(-0.5 * ((freqs - 21.0) / 2.0) ** 2)
    worst = 0.0
    for dr in (0.075, 0.1, 0.15):
        omega = 2 * np.pi * freqs
        w = one.amplitudes * np.exp(np.outer(-dr * omega, one.times[-1] - one.times))
        s = (w * np.sin(np.outer(omega * math.sqrt(1 - dr ** 2), one.times))).sum(axis=1)
        c = (w * np.cos(np.outer(omega * math.sqrt(1 - dr ** 2), one.times))).sum(axis=1)
        vals = np.hypot(s, c) / one.amplitudes.sum()
        thr = psd.max() / 20
        worst = max(worst, np.maximum(vals * psd - thr, 0).sum()
                    / np.maximum(psd - thr, 0).sum())
    assert klipper_vibrations(one, freqs, psd) == pytest.approx(worst, rel=1e-12)


def test_vibration_percent_is_the_shapers_v_on_one_mode():
    """On a one-mode model the ZV row's residual over the rigid move's, at every frequency
    error, is the shaper's V (Klipper's per-frequency figure); the RMS over a window of
    80 +- 8 periods depends on the phase by at most 1/(8 pi f t_res) = 5e-4 each."""
    system = parse_system(ONE_MODE, "one.toml")
    result = design(system, 0.05, Limits(0.5, 4.0), methods=["rigid", "zv"])
    errors = result.curves["errors"]
    ratio = result.curves["zv"] / result.curves["rigid"]
    np.testing.assert_allclose(ratio, np.abs(np.cos(0.5 * np.pi * (1 + errors))), atol=1e-3)
    figures = result.recommendation.figure("zv")
    assert figures.vibration_percent == pytest.approx(
        100 * result.row("zv").rms_worst / result.row("rigid").rms_worst, rel=1e-14)
    assert figures.vibration_percent == pytest.approx(100 * math.sin(0.05 * math.pi),
                                                      abs=0.1)
    # smoothing at the rigid move's 4 m/s^2, 20 Hz: a T^2 / 32 with T = 50 ms
    assert figures.acceleration == pytest.approx(4.0, rel=1e-12)
    assert figures.smoothing == pytest.approx(4.0 * 0.05 ** 2 / 32, rel=1e-12)
    assert result.recommendation.figure("rigid").smoothing is None


def test_rotary_joint_figures_are_the_tools_at_the_reach(table):
    rotary = dataclasses.replace(table, input_unit="rad")
    for reach in (1.0, 0.4):
        for mine, theirs in zip(row_figures(rotary, reach), row_figures(table), strict=True):
            if mine.smoothing is None:
                assert theirs.smoothing is None
                continue
            shaped = table.row(mine.method).shaper
            assert mine.smoothing * reach == pytest.approx(
                klipper_smoothing(shaped, mine.acceleration * reach), rel=1e-12)
            top = klipper_max_acceleration(shaped)
            assert mine.max_acceleration * reach == pytest.approx(top, rel=1e-12)
    rec = recommend(rotary, reach=0.4)
    assert "smoothing (mrad)" in str(rec) and "at 0.4 m from the joint" in str(rec)
    assert rec.to_dict()["reach"] == 0.4 and rec.smoothing_target == pytest.approx(3e-4)
    force = dataclasses.replace(table, input_unit="N")
    assert all(one.smoothing is None for one in row_figures(force))


# ------------------------------------------------------------------ the goal
def _brute(table, eps=None, budget=None):
    rows = table.rows
    if eps is not None:
        ok = [r for r in rows if r.rms_worst <= eps]
        return min(ok, key=lambda r: (r.profile.t_move, r.rms_worst)).method if ok else \
            min(rows, key=lambda r: r.rms_worst).method
    ok = [r for r in rows if r.profile.t_move <= budget + 1e-9]
    return min(ok, key=lambda r: (r.rms_worst, r.profile.t_move)).method if ok else \
        min(rows, key=lambda r: r.profile.t_move).method


def test_default_goal_is_the_quietest_as_short_as_the_rule(table):
    rec = table.recommendation
    assert rec.goal == "default"
    assert rec.target == table.row("rule").profile.t_move
    assert rec.method == _brute(table, budget=rec.target) == "optimal"
    assert "quietest" in rec.reason and "rule's" in rec.reason and not rec.warnings
    assert rec.figure("rigid").vibration_percent == 100.0
    assert "recommended: optimal:" in str(table)
    header, cells = table.table()
    for name, key in (("vibration_percent", "vibration_percent"), ("smoothing_m", "smoothing"),
                      ("max_acceleration_m_s2", "max_acceleration")):
        column = [line[header.index(name)] for line in cells]
        assert column == [getattr(rec.figure(r.method), key) for r in table.rows]
    data = json.loads(json.dumps(table.to_dict()))
    assert data["recommendation"]["method"] == "optimal"
    assert [r["method"] for r in data["recommendation"]["rows"]] == \
        [r.method for r in table.rows]


@pytest.mark.parametrize("eps", [5e-3, 2e-3, 1e-3, 5e-4, 1e-6])
def test_max_residual_goal(table, eps):
    rec = recommend(table, max_residual=eps)
    assert rec.goal == "max_residual" and rec.target == eps
    assert rec.method == _brute(table, eps=eps)
    met = any(r.rms_worst <= eps for r in table.rows)
    assert ("no row keeps" in rec.reason) is not met


@pytest.mark.parametrize("budget", [0.5, 1.0, 1.3, 1.5, 2.0, 3.0])
def test_max_time_goal(table, budget):
    rec = recommend(table, max_time=budget)
    assert rec.goal == "max_time" and rec.method == _brute(table, budget=budget)
    assert ("no row has" in rec.reason) is (budget < 1.0 - 1e-9)


def test_the_goal_follows_the_designs_max_residual(chain):
    result = design(chain, 0.05, Limits(0.1, 0.2), methods=["rigid", "zv", "zvd"],
                    max_residual=1e-3)
    rec = result.recommendation
    assert rec.goal == "max_residual" and rec.method == _brute(result, eps=1e-3) == "zvd"


# ------------------------------------------------------------------ the rule warning
def test_rule_worse_than_rigid_warns_on_a_constructed_table(table):
    rigid = table.row("rigid")
    worse = [dataclasses.replace(r, rms_worst=5 * rigid.rms_worst,
                                 rms_displacement=5 * rigid.rms_displacement)
             if r.method == "rule" else r for r in table.rows]
    rec = recommend(dataclasses.replace(table, rows=worse))
    assert len(rec.warnings) == 1
    assert "5 times its residual RMS and 5 times its worst" in rec.warnings[0]
    assert "warning: the thesis rule is worse" in "\n".join(rec.lines())
    assert not table.recommendation.warnings


def test_rule_worse_than_rigid_on_the_chain_at_a_lower_speed(chain):
    """v 0.05 m/s: the rigid move coasts and leaves less than the rule's longer
    deceleration (3.5 times the residual RMS, 1.24 times the worst within +-10 %)."""
    result = design(chain, 0.05, Limits(0.05, 0.2), methods=["rigid", "rule"])
    rec = result.recommendation
    assert rec.method == "rigid" and len(rec.warnings) == 1
    ratio = result.row("rule").rms_displacement / result.row("rigid").rms_displacement
    assert f"{ratio:.3g} times its residual RMS" in rec.warnings[0]


# ------------------------------------------------------------------ the command line
def test_export_writes_the_recommended_row(tmp_path, capsys):
    target = tmp_path / "move.json"
    code = cli.main(["design", "thesis-chain", "--distance", "0.05", "--vmax", "0.1",
                     "--amax", "0.2", "--method", "rigid,rule,zv", "--max-time", "1.5",
                     "--export", str(target)])
    assert code == 0
    captured = capsys.readouterr()
    assert "recommended: zv:" in captured.out
    assert "exported the zv row, the recommended row," in captured.err
    assert json.loads(target.read_text())["method"] == "zv"
