"""Every reproduced thesis table pinned against its published numbers.

The golden copy (``tests/golden.py``) pins today's cells against themselves; these tests pin
them against the thesis. Each test takes the printed numbers from the published data
modules (``resvib.thesis.published*``), checks that the reproduction carries them, and
compares resvib's value with a tolerance written beside the table, with its reason: where
resvib reproduces the thesis (directly or by a labelled reading) tightly, where it knowingly
does not, the documented disagreement's shape ("unstable", "a ratio above 3"). A drift of
the physics away from the thesis fails here even when the golden copy is rewritten.

The reproductions are computed once per process (``golden.reproduction``, shared with the
golden comparison), so inside the full suite these pins cost next to nothing.
"""

from __future__ import annotations

import json
import math
import re
from decimal import Decimal

import numpy as np
import pytest

from resvib.calibrate import interval_where
from resvib.errors import ResvibError
from resvib.thesis import cantilever_loop, report, reproduce
from resvib.thesis import cantilever_results as cantilever
from resvib.thesis import published as pub_chain
from resvib.thesis import published_cantilever as pub_cantilever
from resvib.thesis import published_control as pub_control
from resvib.thesis import published_link as pub_link
from resvib.thesis import published_passive as pub_passive
from resvib.thesis import published_robot as pub_robot

from . import golden


# ------------------------------------------------------------------ helpers
def half_unit(printed: float) -> float:
    """Half a unit of the last printed digit (its shortest repr), plus round-off (a printed
    0 is exact: 1e-12)."""
    if printed == 0:
        return 1e-12
    exponent = Decimal(repr(float(printed))).normalize().as_tuple().exponent
    return 0.5 * 10.0 ** int(exponent) * (1 + 1e-9)


def rounds(value, printed: float) -> bool:
    """Whether ``value`` rounds to the printed number."""
    return value is not None and abs(value - printed) <= half_unit(printed)


def within(value, printed: float, rel: float) -> bool:
    """Whether ``value`` lies within ``rel`` (relative) of the printed number."""
    return value is not None and abs(value - printed) <= rel * abs(printed)


def points(value, printed: float, bound: float) -> bool:
    """Whether a percentage lies within ``bound`` percentage points of the printed one."""
    return value is not None and abs(value - printed) <= bound


class Table:
    """The cells of one reproduction by (row, column), and the failures found in them."""

    def __init__(self, identifier: str):
        self.id = identifier
        self.cells = {(c.row, c.column): c for c in golden.reproduction(identifier).cells}
        self.failures: list[str] = []

    def cell(self, row: str, column: str, printed=None):
        """The cell; with ``printed`` check that it carries that published number."""
        matches = [c for (r, col), c in self.cells.items() if r == row and col == column]
        matches = matches or [c for (r, col), c in self.cells.items()
                              if r == row and col.startswith(column)]
        assert len(matches) == 1, f"{self.id}: no single cell {row!r} | {column!r}"
        found = matches[0]
        if printed is not None:
            assert found.published == pytest.approx(printed, rel=1e-12), (
                f"{self.id} {row} | {column}: carries {found.published}, the thesis prints "
                f"{printed}")
        return found

    def check(self, ok: bool, cell, what: str) -> None:
        """Record a failure unless ``ok``."""
        if not ok:
            self.failures.append(
                f"{cell.row} | {cell.column}: published {cell.published}, computed "
                f"{cell.computed}, reading {cell.thesis_reading} ({what})")

    def done(self) -> None:
        assert not self.failures, f"{self.id}:\n" + "\n".join(self.failures)


#: Every reproduction pinned here; the IDs without published numbers (figures the thesis
#: prints no number for, the tuning comparison) are covered by the golden copy only.
PINNED = {
    "section-2.3", "eq-2.41", "eq-2.43", "eq-2.44-2.45", "eq-2.46", "table-2.1",
    "table-2.2", "table-2.3", "figure-2.4", "figure-2.10", "figure-2.12", "table-2.4",
    "table-2.5", "eq-2.48", "table-2.7", "table-2.8", "lc-sweep", "table-2.11",
    "table-2.12", "figure-2.30", "figure-2.31", "figure-2.32", "figure-2.33", "table-3.2",
    "table-3.3", "table-3.4", "table-3.5", "table-3.6", "table-3.7", "table-3.8",
    "figure-3.6", "table-4.1", "table-4.4", "figure-4.9", "figure-4.10", "figure-4.11",
    "robot-sensitivity", "robot-f1-map", "robot-pose-updated",
}


def test_every_result_with_published_numbers_is_pinned():
    """A new reproduction that prints published numbers needs a pin here (read from the
    golden copy, which test_golden keeps equal to the computed cells)."""
    published = {key for key, cells in golden.load()["results"].items()
                 if any(c[2] is not None for c in cells)}
    registered = {key for key, _ in reproduce.ids()}
    assert published <= PINNED, f"not pinned: {sorted(published - PINNED)}"
    assert PINNED <= registered, f"pinned but not registered: {sorted(PINNED - registered)}"


# ================================================================ section 2.3
def test_section_2_3_modal_data():
    t = Table("section-2.3")
    ref = pub_chain.SECTION_2_3
    for j in range(4):
        for column, key in (("f_n (Hz)", "natural_frequencies_hz"),
                            ("f_d (Hz)", "damped_frequencies_hz")):
            c = t.cell(f"mode {j + 1}", column, ref[key][j])
            # printed to three decimals; f_n3 prints 3.899 for the computed 3.8985
            t.check(abs(c.computed - c.published) <= 1e-3, c, "within one printed unit")
        c = t.cell(f"mode {j + 1}", "zeta", ref["damping_ratios"][j])
        if j == 2:
            # the printed 0.041 does not fit the printed f_3d (docs/design.md section 5): the
            # complex eigenvalue gives 0.046
            t.check(rounds(c.computed, 0.046) and not rounds(c.computed, c.published), c,
                    "zeta_3 = 0.046, not the printed 0.041")
        else:
            t.check(rounds(c.computed, c.published), c, "rounds to the printed value")
    c = t.cell("mode 1", "t_1h", ref["t1h_s"])
    # the thesis divides by the rounded f_1d; the unrounded one is 1e-4 off
    t.check(rounds(c.thesis_reading, c.published), c, "reading rounds")
    t.check(within(c.computed, c.published, 2e-4), c, "computed within 0.02 %")
    t.done()


# ================================================================ polynomials
@pytest.mark.parametrize("identifier", ["eq-2.41", "eq-2.43", "eq-2.44-2.45"])
def test_polynomials_equal_the_printed_coefficients(identifier):
    """The generated polynomials are exact in the integer data: equal to round-off, except
    eq. 2.45, printed to four significant figures (rounds)."""
    t = Table(identifier)
    expected = []
    if identifier == "eq-2.41":
        expected = [(f"H{i}1 numerator", f"s^{p}", v) for i, terms in pub_chain.EQ_2_41.items()
                    for p, v in terms.items()]
    elif identifier == "eq-2.43":
        for label, table in (("numerator", pub_chain.EQ_2_43_NUMERATOR),
                             ("denominator", pub_chain.EQ_2_43_DENOMINATOR)):
            expected += [(f"{label} s^{p}", f"[{g}]", v) for p, parts in table.items()
                         for g, v in parts.items()]
    else:
        expected = [(f"H{i}1 numerator", f"s^{p}", v) for i, terms in pub_chain.EQ_2_44.items()
                    for p, v in terms.items()]
        expected += [("D(s) (eq. 2.45)", f"s^{p}", v) for p, v in pub_chain.EQ_2_45.items()]
    assert len(expected) >= 10
    for row, column, printed in expected:
        c = t.cell(row, column, printed)
        if row.startswith("D(s)"):
            t.check(rounds(c.computed, printed), c, "rounds to four significant figures")
        else:
            t.check(c.computed == pytest.approx(printed, rel=1e-12), c, "exact")
    t.done()


def test_eq_2_46_is_a_p_only_loop_with_one_typo():
    """The reading (c1 only in the numerator, Kp = 0.5) rounds to every printed
    coefficient but the constant term, printed 3.6e10 for 3.6e12 (a factor 100); eq. 2.42
    as printed (c1 in the feedback too) misses several coefficients by more than 2 %."""
    t = Table("eq-2.46")
    missed = 0
    for label, table in (("X4(s) numerator", pub_chain.EQ_2_46_NUMERATOR),
                         ("X4(s) denominator / s", pub_chain.EQ_2_46_DENOMINATOR)):
        for p, printed in table.items():
            c = t.cell(label, f"s^{p}", printed)
            if label.endswith("/ s") and p == 0:
                t.check(c.thesis_reading == pytest.approx(100 * printed, rel=1e-12), c,
                        "the typo: 3.6e12 printed as 3.6e10")
            else:
                t.check(rounds(c.thesis_reading, printed), c, "reading rounds")
            missed += abs(c.computed / printed - 1) > 0.02
    assert missed >= 4, f"eq. 2.42 as printed misses only {missed} coefficients"
    t.done()


# ================================================================ Tables 2.1-2.3
#: Cells the single-sample reading does not round to, each with the documented reason.
SAMPLE_EXCEPTIONS = {
    ("Case5_a", "RMS (m)"): "0.00326 is a typo for 0.0026",
    ("Case1_c", "RMS (m/s^2)"): "0.2081 reads as 0.3081",
    ("Case1_d", "RMS (m/s^2)"): "0.06 stays unexplained (the sample is 0.0043)",
    ("Case1_b", "reduction (%)"): "against ten times the printed Case1_a",
    ("Case1_d", "reduction (%)"): "against ten times the printed Case1_a",
    ("Case1_c", "reduction (%)"): "unexplained: 15.38 against 15.82",
}


@pytest.mark.parametrize("identifier", ["table-2.1", "table-2.2", "table-2.3"])
def test_passive_tables_follow_the_single_sample_reading(identifier):
    """v_max rounds to the printed value; the 'RMS' columns are one sample at t_m + 1 ms:
    the displacement rounds to the printed value, the acceleration, which changes fast
    just after t_m, agrees within 1 % (about three significant figures; the five-digit
    displacements within 1e-4, the 0.01 ms to which they fix the delay); the reductions,
    from the samples rounded as printed, within 0.5 %; the exceptions are the documented
    slips. The window RMS (computed) is another quantity: it keeps only the thesis' claim
    that t_dec = 2 t_1h (one period) cancels best."""
    t = Table(identifier)
    table = pub_passive.TABLES[identifier]
    window = {}
    for case, (_notation, v_max, rms, red, acc) in table.items():
        c = t.cell(case, "v_max (m/s)", v_max)
        t.check(rounds(c.computed, v_max), c, "v_max rounds")
        c = t.cell(case, "RMS (m)", rms)
        window[case] = c.computed
        if case == "Case5_a":
            t.check(rounds(c.thesis_reading, 0.0026), c, SAMPLE_EXCEPTIONS[(case, "RMS (m)")])
        else:
            # the five-digit samples fix t* - t_m only to 1.00 +- 0.01 ms: 1e-4 relative
            t.check(rounds(c.thesis_reading, rms) or within(c.thesis_reading, rms, 1e-4), c,
                    "sample rounds")
        c = t.cell(case, "RMS (m/s^2)", acc)
        if case == "Case1_c":
            t.check(rounds(c.thesis_reading, round(acc + 0.1, 4)), c,
                    "the digit slip 0.2081 / 0.3081")
        elif case == "Case1_d":
            t.check(c.thesis_reading < acc / 10, c, "unexplained, a tenth of the printed")
        else:
            t.check(within(c.thesis_reading, acc, 0.01), c, "sample within 1 %")
        if red is not None:
            c = t.cell(case, "reduction (%)", red)
            if case in ("Case1_b", "Case1_d"):
                a = t.cell("Case1_a", "RMS (m)").published
                printed_sample = t.cell(case, "RMS (m)").published
                t.check(rounds(100 * (1 - printed_sample / (10 * a)), red), c,
                        "printed from a baseline ten times the printed Case1_a")
                t.check(not within(c.thesis_reading, red, 0.02), c, "the slip shows")
            elif case == "Case1_c":
                t.check(points(c.thesis_reading, red, 0.5), c, "unexplained, 0.5 points")
            else:
                t.check(within(c.thesis_reading, red, 0.005), c, "reduction within 0.5 %")
    for group in {case.split("_")[0] for case in table}:
        if group in ("Case1", "Case5", "Case6"):  # the t_dec = k t_1h families
            rows = {case: value for case, value in window.items() if case.startswith(group)}
            assert min(rows, key=rows.get) == f"{group}_b", (identifier, rows)
    t.done()


@pytest.mark.parametrize("identifier", ["figure-2.4", "figure-2.10"])
def test_profile_captions(identifier):
    """The captions' times follow from the thesis' t_1h (rounded f_1d): they round."""
    t = Table(identifier)
    notation, times = pub_passive.FIGURE_PROFILES[identifier]
    for name, printed in zip(("t_acc", "t_con", "t_dec", "t_m"), times, strict=True):
        c = t.cell(notation, f"{name} (s)", printed)
        t.check(rounds(c.computed, printed), c, "rounds to the caption")
    t.done()


def test_figure_2_12_minima_near_even_multiples():
    """The window-RMS spectrum's minima lie near the even multiples of t_1h the thesis
    names (within 10 %: the window RMS and the thesis' sample spectrum differ)."""
    t = Table("figure-2.12")
    for label in ("Case-5 [*,t1h,T,4]", "Case-6 [*,2t1h,T,4]"):
        for k, printed in ((1, 2.0), (2, 4.0)):
            c = t.cell(label, f"minimum {k}: t_dec / t_1h", printed)
            t.check(within(c.computed, printed, 0.10), c, "within 10 %")
    t.done()


# ================================================================ Tables 2.4-2.5
#: Cells of the reading beyond 0.5 %, explained in the notes: (table, gains, column) ->
#: bound on the relative deviation.
CONTROL_UNRESOLVED = {
    ("table-2.4", (0.05, 0.0, 0.0), "t_s (s) analytic"): 0.017,  # 57.475 s for 56.58 s
    ("table-2.5", (0.0, 0.0, 0.0), "overshoot % Newmark"): 0.007,  # 184.0 for 182.88
    ("table-2.5", (0.05, 0.0, 0.01), "t_s (s) Newmark"): 0.03,  # 36.61 s for 35.59 s
    ("table-2.5", (0.5, 0.0, 0.01), "t_s (s) Newmark"): 0.011,  # 35.61 s for 35.24 s
}


def _label(gains) -> str:
    return f"Kp={gains[0]:g}, Ki={gains[1]:g}, Kd={gains[2]:g}"


@pytest.mark.parametrize("identifier", ["table-2.4", "table-2.5"])
def test_closed_loop_tables(identifier):
    """The thesis reading within 0.5 % (the printed rounding) except the four explained
    cells; the thesis' '-' where the reading finds none too. The physical loop shows the
    documented differences: t_s of the Kp = 0.5 rows without I and with little D of
    Table 2.4 more than 5 % shorter (c1 in the feedback), two undamped t_s more than 3 %
    longer (the two-sided band)."""
    t = Table(identifier)
    table = pub_control.TABLE_2_4 if identifier == "table-2.4" else pub_control.TABLE_2_5
    columns = {"ts": "t_s (s)", "ess": "e_ss", "rms": "RMS", "overshoot": "overshoot %"}
    checked = 0
    for entry in table:
        gains = entry["gains"]
        for metric in pub_control.TABLE_METRICS:
            if metric == "ess" and gains[1] != 0:
                continue  # PI(D) e_ss is round-off on both sides: not a cell
            for i, method in enumerate(("Newmark", "analytic")):
                column = f"{columns[metric]} {method}"
                printed = entry[metric][i]
                c = t.cell(_label(gains), column)
                if printed is None:
                    t.check(c.published is None and c.thesis_reading is None, c,
                            "the thesis' '-'")
                    continue
                assert c.published == printed
                bound = CONTROL_UNRESOLVED.get((identifier, gains, column), 0.005)
                t.check(within(c.thesis_reading, printed, bound), c, f"within {bound:.1%}")
                checked += 1
    assert checked == (46 if identifier == "table-2.4" else 38)
    if identifier == "table-2.4":
        for gains in ((0.5, 0.0, 0.0), (0.5, 0.0, 0.01)):
            for method in ("Newmark", "analytic"):
                c = t.cell(_label(gains), f"t_s (s) {method}")
                t.check(c.computed < 0.95 * c.published, c,
                        "physical loop settles > 5 % sooner")
    else:
        for gains in ((0.5, 0.0, 0.2), (0.5, 3.0, 0.2)):
            c = t.cell(_label(gains), "t_s (s) analytic")
            t.check(c.computed > 1.03 * c.published, c, "two-sided band > 3 % later")
    t.done()


# ================================================================ section 2.5
def test_eq_2_48_frequencies():
    """Parameters and closed form round to the printed values (the reading with the
    rounded parameters gives f_3 = 44.00, not 43.99); the FE frequencies converge from
    above: on 84 and 504 elements they round to eq. 2.48, on 3 to 9 elements they lie
    above it within 1.5 % (the Hermite element's N^-4 error)."""
    from resvib.thesis.beam_results import (
        ELEMENT_COUNTS,
        EQ_2_48_FREQUENCIES_HZ,
        EQ_2_48_PARAMETERS,
    )
    t = Table("eq-2.48")
    for j in range(3):
        c = t.cell("frequency parameter", f"(beta_{j + 1} L)^2", EQ_2_48_PARAMETERS[j])
        t.check(rounds(c.computed, c.published), c, "rounds")
        c = t.cell("eq. 2.48 closed form", f"f_{j + 1} (Hz)", EQ_2_48_FREQUENCIES_HZ[j])
        t.check(rounds(c.computed, c.published), c, "rounds")
        if j == 2:
            t.check(rounds(c.thesis_reading, 44.00) and not rounds(c.thesis_reading, 43.99),
                    c, "the rounded parameter gives 44.00")
        for n in ELEMENT_COUNTS:
            c = t.cell(f"FE, {n} elements", f"f_{j + 1} (Hz)", EQ_2_48_FREQUENCIES_HZ[j])
            if n >= 84:
                t.check(rounds(c.computed, c.published), c, "converged: rounds")
            else:
                t.check(c.published - half_unit(c.published) < c.computed
                        < 1.015 * c.published, c, "from above, within 1.5 %")
    t.done()


def _cantilever_rows(identifier: str) -> list[tuple[str, dict]]:
    if identifier == "table-2.7":
        return [(_label(e["gains"]), {"ts": e["ts"], "rms": e["rms"],
                                      "peak": e["overshoot_percent"]})
                for e in pub_cantilever.TABLE_2_7]
    return [(f"{e['elements']} elements, L_c = {1e3 * e['position']:g} mm",
             {"ts": e["ts"], "rms": e["rms"], "peak": e["overshoot"]})
            for e in pub_cantilever.TABLE_2_8]


@pytest.mark.parametrize("identifier", ["table-2.7", "table-2.8"])
def test_cantilever_tables(identifier):
    """Thesis reading (Newmark, dt = 20 ms, fitted gamma): stable, t_s within 0.5 %, RMS
    within 1.5 %, peak within 0.5 % of every printed cell. Computed (the same digital loop
    on the undamped beam, exact): unstable in every case (spectral radius > 1, no t_s) and
    its peaks more than 5 % above the printed ones (Newmark's damping is in them)."""
    t = Table(identifier)
    peak = "overshoot %" if identifier == "table-2.7" else "overshoot (="
    for row, printed in _cantilever_rows(identifier):
        c = t.cell(row, "t_s (s)", printed["ts"])
        t.check(within(c.thesis_reading, printed["ts"], 0.005), c, "t_s within 0.5 %")
        t.check(c.computed is None, c, "the physical loop never settles")
        c = t.cell(row, "RMS (m)", printed["rms"])
        t.check(within(c.thesis_reading, printed["rms"], 0.015), c, "RMS within 1.5 %")
        c = t.cell(row, peak, printed["peak"])
        t.check(within(c.thesis_reading, printed["peak"], 0.005), c, "peak within 0.5 %")
        t.check(c.computed > 1.05 * printed["peak"], c, "physical peak > 5 % higher")
        c = t.cell(row, "spectral radius")
        t.check(c.thesis_reading < 1.0 < c.computed, c, "reading stable, physical not")
    t.done()


def test_lc_sweep_optimum():
    """Thesis reading: the optimum is the printed 197 mm with t_s = 0.72 s (interpolated
    and on the grid, rounding), the continuous optimum within half a millimetre of it.
    Computed (exact, C = 0): no stable position, so no optimum; with 0.1 % damping the
    physical optimum lies elsewhere (below 197 mm) and settles later."""
    t = Table("lc-sweep")
    spec = pub_cantilever.LC_SWEEP
    row = "optimum (t_s criterion)"
    c = t.cell(row, "L_c (mm)", 1e3 * spec["optimum"])
    t.check(rounds(c.thesis_reading, c.published) and c.computed is None, c, "197 mm")
    for column in ("t_s (s, interpolated)", "t_s (s, on the"):
        c = t.cell(row, column, spec["settling_time"])
        t.check(rounds(c.thesis_reading, c.published) and c.computed is None, c, "0.72 s")
    c = t.cell("stability", "stable positions of 504")
    t.check(c.computed == 0 and c.thesis_reading > 200, c, "exact unstable everywhere")
    row = "continuous optimum (thesis reading, scipy bounded)"
    c = t.cell(row, "L_c (mm)", 1e3 * spec["optimum"])
    t.check(abs(c.thesis_reading - c.published) <= 0.5, c, "within 0.5 mm")
    c = t.cell(row, "t_s (s, interpolated)", spec["settling_time"])
    t.check(rounds(c.thesis_reading, c.published), c, "rounds")
    damped = "optimum, exact with 0.1 % damping"
    c = t.cell(damped, "L_c (mm)", 1e3 * spec["optimum"])
    t.check(c.computed < c.published - 10, c, "the damped optimum is another position")
    c = t.cell(damped, "t_s (s, interpolated)", spec["settling_time"])
    t.check(c.computed > c.published, c, "and settles later")
    t.done()


# ================================================================ section 2.6
def test_table_2_11_link_frequencies():
    """The FE model reproduces the thesis' FEM column within 0.05 %; against the
    experiment f1 agrees within 0.2 % while the FE third mode (like the thesis' FEM) lies
    10-15 % above the measured 43.08 Hz; the out-of-plane mode 2 (a clamped estimate, not
    in a planar FE) lies 5-15 % above the measured 17.85 Hz."""
    t = Table("table-2.11")
    for mode, (fem, experiment) in pub_link.TABLE_2_11.items():
        row = f"mode {mode} " + ("(out of plane)" if mode == 2 else "(in plane)")
        if fem is not None:
            c = t.cell(row, "FEM (Hz)", fem)
            t.check(within(c.computed, fem, 5e-4), c, "within 0.05 %")
        c = t.cell(row, "experiment (Hz)", experiment)
        if mode == 1:
            t.check(within(c.computed, experiment, 2e-3), c, "within 0.2 %")
        else:
            t.check(1.05 < c.computed / experiment < 1.15, c, "5-15 % above the measurement")
    t.done()


def _link_rows(identifier: str):
    """(row label, printed RMS off, {Kp: (RMS on, reduction)}) of a Table 2.12 result."""
    if identifier == "table-2.12":
        cases = range(len(pub_link.TABLE_2_12))
    else:
        cases = [{**pub_link.FIGURE_CASES, **pub_link.FIGURE_GAINS}[identifier]]
    for i in cases:
        printed, reading, off, gains = pub_link.TABLE_2_12[i]
        if identifier == "table-2.12":
            label = printed if printed == reading else f"{printed} read {reading}"
        else:
            label = reading
        yield label, off, gains


@pytest.mark.parametrize("identifier", ["table-2.12", "figure-2.30", "figure-2.31",
                                        "figure-2.32", "figure-2.33"])
def test_steel_link_control(identifier):
    """Control off (true 4 s window RMS, the * on t_con): within -5 ... +12 % of every row
    (measured -4.4 ... +11.5 %). Thesis reading (the acceleration command with the fitted
    k): reductions within 2.5 points, RMS on within 12 % (the control-off offset carries
    over). Computed (the velocity-mode servo): reductions at least 10 points below the
    printed ones and none above 20 % (small and partly negative)."""
    t = Table(identifier)
    negative = 0
    for label, off, gains in _link_rows(identifier):
        if identifier not in ("figure-2.32", "figure-2.33"):
            c = t.cell(label, "RMS control-off (m/s^2)", off)
            t.check(-0.05 <= c.computed / off - 1 <= 0.12, c, "control off -5 ... +12 %")
        for kp, (on, red) in gains.items():
            c = t.cell(label, f"RMS Kp={kp:g} (m/s^2)", on)
            t.check(within(c.thesis_reading, on, 0.12), c, "reading RMS within 12 %")
            t.check(c.computed > c.thesis_reading, c, "the servo damps less")
            if identifier == "table-2.12":
                c = t.cell(label, f"reduction Kp={kp:g} (%)", red)
                t.check(points(c.thesis_reading, red, 2.5), c, "reading within 2.5 points")
                t.check(c.computed <= min(red - 10, 20), c, "servo: small reductions")
                negative += c.computed < 0
    if identifier == "table-2.12":
        assert negative >= 3, "the velocity-mode servo's reductions are partly negative"
    t.done()


# ================================================================ chapter 3
def test_table_3_2_composite_frequencies():
    """Calibrated mode 1 equals its target (by construction); [0/90] CLT narrow within 2 %
    and plate within 3.5 % of the ANSYS f1; for [45/-45] the ANSYS f1 lies between the
    narrow beam and the plate; the calibrated modes 2-3 predict the ANSYS values within 1 %
    ([0/90]) and 7 % ([45/-45]) and the measured ones within 10 %, except [45/-45]'s third
    measured value, 57.3 Hz, probably another mode (the model gives about 36 Hz)."""
    t = Table("table-3.2")
    for layup, (label, _) in pub_link.LAYUPS.items():
        loose = 0.01 if layup == "0/90" else 0.07
        for mode, (simulation, experiment) in pub_link.TABLE_3_2[layup].items():
            row = f"{label} mode {mode}" + (" (out of plane)" if mode == 2 else "")
            narrow = t.cell(row, "simulation (Hz), CLT narrow", simulation)
            plate = t.cell(row, "simulation (Hz), CLT plate", simulation)
            fitted = t.cell(row, "simulation (Hz), E calibrated", simulation)
            measured = t.cell(row, "experiment (Hz), E calibrated", experiment)
            if mode == 1:
                for c in (fitted, measured):
                    t.check(within(c.computed, c.published, 1e-6), c, "by construction")
                if layup == "0/90":
                    t.check(within(narrow.computed, simulation, 0.02), narrow, "CLT 2 %")
                    t.check(within(plate.computed, simulation, 0.035), plate, "plate 3.5 %")
                else:
                    t.check(narrow.computed < simulation < plate.computed, narrow,
                            "ANSYS between the narrow beam and the plate")
                continue
            t.check(within(fitted.computed, simulation, loose), fitted,
                    f"prediction within {loose:.0%}")
            if (layup, mode) == ("45/-45", 3):
                t.check(measured.computed < 0.7 * experiment, measured, "another mode")
            else:
                t.check(within(measured.computed, experiment, 0.10), measured, "within 10 %")
    t.done()


def test_table_3_3_motion_cases():
    """t_m as printed, theta_m back from the printed omega_max (four decimals: within
    5e-5), T_1h of the calibrated links equal to 1/(2 f1) (by construction); the CLT
    narrow-beam prediction of T_1h is 1.7 % off for [0/90] and 18 % for [45/-45]."""
    t = Table("table-3.3")
    for case, (angle, t_m) in pub_link.TABLE_3_3.items():
        c = t.cell(case, "t_m (s)", t_m)
        t.check(c.computed == t_m, c, "equal")
        c = t.cell(case, "theta_m (deg)", angle)
        t.check(within(c.computed, angle, 5e-5), c, "from the four printed decimals")
    for layup, (label, _) in pub_link.LAYUPS.items():
        f_sim, f_exp = pub_link.TABLE_3_2[layup][1]
        for column, f in (("T_1h simulation (s)", f_sim), ("T_1h experiment (s)", f_exp)):
            c = t.cell(label, column, 0.5 / f)
            t.check(within(c.computed, c.published, 1e-6), c, "by construction")
        c = t.cell(label, "T_1h simulation (s), CLT narrow", 0.5 / f_sim)
        bound = (0.01, 0.03) if layup == "0/90" else (0.15, 0.20)
        t.check(bound[0] < abs(c.computed / c.published - 1) < bound[1], c,
                f"CLT off by {bound[0]:.0%}-{bound[1]:.0%}")
    t.done()


@pytest.mark.parametrize("identifier", sorted(pub_link.MOTION_TABLES))
def test_composite_motion_tables(identifier):
    """omega_max: the reading (timed with the measured f1) rounds to every printed value
    but Table 3.8's [0/90] trapezoidal rows (0.4681 printed for 0.4861, transposed digits),
    and the model's own f1 (computed) misses the [45/-45] trapezoidal ones by > 0.2 %.
    The RMS and reduction cells are not judged by bands here: the golden copy pins every
    one of them, the reproduction's notes state every deviation from the printed value
    column by column (test_chapter_3_deviations_are_stated), and docs/thesis.md states
    their ranges (test_docs_state_the_chapter_3_deviations). What is a claim is checked:
    t_dec = 2 t_1h leaves the least RMS in every group, by the model and by the thesis."""
    t = Table(identifier)
    case, layups = pub_link.MOTION_TABLES[identifier]
    for layup, rows in layups.items():
        label = pub_link.LAYUPS[layup][0]
        groups: dict[str, list] = {}
        for notation, omega, rms_exp, _red_exp, rms_sim, _red_sim in rows:
            row = f"{label} {notation}"
            c = t.cell(row, "omega_max (rad/s)", omega)
            if identifier == "table-3.8" and layup == "0/90" and notation.startswith(
                    "[*,2t1h,"):
                t.check(rounds(c.thesis_reading, 0.4861), c, "0.4681 is 0.4861 transposed")
            else:
                t.check(rounds(c.thesis_reading, omega), c, "reading rounds")
            if layup == "45/-45" and notation.startswith("[*,2t1h"):
                t.check(not within(c.computed, omega, 0.002), c, "own f1 misses omega_max")
            sim = t.cell(row, "RMS simulation (m/s^2)", rms_sim)
            exp = t.cell(row, "RMS experiment (m/s^2)", rms_exp)
            groups.setdefault(notation.split(",")[1], []).append((notation, sim, exp))
        for members in groups.values():
            if len(members) < 2:
                continue
            for field in ("published", "thesis_reading", "computed"):
                best = min(members, key=lambda m, f=field: getattr(m[1], f))
                t.check(best[0].split(",")[2] == "2t1h", best[1],
                        f"least simulation RMS ({field}) at 2t1h")
            best = min(members, key=lambda m: m[2].computed)
            t.check(best[0].split(",")[2] == "2t1h", best[2], "least predicted RMS at 2t1h")
    t.done()


def _chapter_3_ranges() -> dict[str, tuple[float, float]]:
    """The deviation ranges over Tables 3.4-3.8 by the notes' column names, and the
    cancelling rows' range as "cancelling"."""
    from resvib.thesis import composite_results as composite

    ranges: dict[str, list[float]] = {}
    for identifier in pub_link.MOTION_TABLES:
        cells = golden.reproduction(identifier).cells
        for column, field, name, unit in composite._SUMMARISED:
            for value, row in composite.deviations(cells, column, field, unit):
                key = "cancelling" if unit == "%" and composite.cancelled(row) else name
                ranges.setdefault(key, []).append(value)
    return {key: (min(v), max(v)) for key, v in ranges.items()}


def test_chapter_3_deviations_are_stated():
    """Each motion table's notes state the range of every column's deviation, computed."""
    from resvib.thesis import composite_results as composite

    for identifier in pub_link.MOTION_TABLES:
        rep = golden.reproduction(identifier)
        assert composite.deviation_summary(rep.cells) in rep.notes
        for _, _, name, _ in composite._SUMMARISED:
            assert name in composite.deviation_summary(rep.cells), (identifier, name)


def test_docs_state_the_chapter_3_deviations():
    """docs/thesis.md states the deviations of Tables 3.4-3.8 as they are computed (the
    ranges over the five tables, rounded as printed there), so it cannot drift."""
    from pathlib import Path

    text = " ".join((Path(__file__).parents[1] / "docs" / "thesis.md").read_text(
        encoding="utf-8").split())
    for name, (low, high) in _chapter_3_ranges().items():
        unit = "points" if "reduction" in name else "%"
        stated = f"{name} {low:+.1f} to {high:+.1f} {unit}"
        assert stated in text, f"docs/thesis.md does not state: {stated}"


def test_figure_3_6_lowest_rms_at_two_half_periods():
    """The lowest RMS of each curve lies at t_dec = 2 T_1h, within one grid step (0.025)."""
    t = Table("figure-3.6")
    for label, _ in pub_link.LAYUPS.values():
        for name in ("triangular [*,0,T,2]", "trapezoidal [*,2t1h,T,2]"):
            c = t.cell(f"{label} {name}", "t_dec of the lowest RMS / T_1h", 2.0)
            t.check(abs(c.computed - 2.0) <= 0.025 + 1e-9, c, "one grid step")
    t.done()


# ================================================================ chapter 4
def test_table_4_1_sections():
    """Areas and second moments follow from the printed dimensions within 0.5 %, except
    Member-31, whose printed row follows from a 13.75 x 4.46 cm rectangle (the reading,
    within 0.05 %): from the printed 4.5 cm it is 0.9-2.8 % off."""
    t = Table("table-4.1")
    for name, (_shape, dims, area, i_x, i_y) in pub_robot.TABLE_4_1.items():
        row = f"{name} {' x '.join(f'{d:g}' for d in dims)} cm"
        for column, printed in (("area", area), ("I_x", i_x), ("I_y", i_y)):
            c = t.cell(row, column, printed)
            if name == "Member-31":
                t.check(within(c.thesis_reading, printed, 5e-4), c, "13.75 x 4.46 cm")
                t.check(not within(c.computed, printed, 0.005), c, "4.5 cm is rounded")
            else:
                t.check(within(c.computed, printed, 0.005), c, "within 0.5 %")
    t.done()


def _m1_rows():
    for i, (motion, row) in enumerate(pub_robot.TABLE_4_4.items()):
        yield i, f"{motion} [*,0,{row[0]}t1h,1.5]", row


def test_table_4_4_robot():
    """The model as assumed gives f1 far below the printed (the joint springs dominate;
    K_m is calibrated by one named factor, between 2 and 4). With it: even k (t_dec a
    whole number of periods) within 20 % of the ANSYS and 25 % of the experiment RMS;
    odd k more than 3 times the printed (the strong cancellation at even k is reproduced,
    the printed odd rows are not). The reading (the reductions the printed RMS column
    implies) rounds to the ANSYS reductions except M1_c (78.98 for 79.78); it matches no
    experiment reduction (none within 0.05 points, three off by more than 4), nor the
    text's 94.16/90.33 and 86.32/83.33."""
    t = Table("table-4.4")
    for column, index in (("ANSYS", 1), ("experiment", 0)):
        c = t.cell("f1 at the stop pose (Hz)", f"{column}, model as assumed",
                   pub_robot.TABLE_4_4_F1[index])
        t.check(c.computed < 0.7 * c.published, c, "uncalibrated f1 far below")
    far = 0
    for column, rms_field, red_field, even_bound in (("ANSYS", 3, 4, 0.20),
                                                     ("experiment", 1, 2, 0.25)):
        factor = float(t.cell("M1_a [*,0,1t1h,1.5]", f"RMS {column}").column.split(" x ")[1])
        assert 2.0 < factor < 4.0, factor
        for i, row, printed in _m1_rows():
            c = t.cell(row, f"RMS {column}", printed[rms_field])
            if printed[0] % 2 == 0:
                t.check(within(c.computed, c.published, even_bound), c,
                        f"even k within {even_bound:.0%}")
            else:
                t.check(c.computed > 3 * c.published, c, "odd k more than 3 times")
            if i:
                c = t.cell(row, f"reduction {column}", printed[red_field])
                # the reading is arithmetic on the printed RMS column, labelled so
                t.check(c.reading_source == "printed", c, "printed arithmetic")
                if column == "ANSYS" and not row.startswith("M1_c"):
                    t.check(points(c.thesis_reading, c.published, 0.01), c, "implied")
                elif column == "ANSYS":
                    t.check(not points(c.thesis_reading, c.published, 0.5), c, "a slip")
                else:
                    t.check(not points(c.thesis_reading, c.published, 0.05), c, "not implied")
                    far += not points(c.thesis_reading, c.published, 4.0)
                if printed[0] % 2 == 0:
                    t.check(c.computed > 95.0, c, "even k cancel almost all")
    assert far >= 3, f"only {far} experiment reductions far from the printed RMS column's"
    for k, texts in pub_robot.TEXT_REDUCTIONS.items():
        for column, value in zip(("ANSYS", "experiment"), texts, strict=True):
            c = t.cell(f"text: {k}t1h", f"reduction {column}", value)
            t.check(not points(c.thesis_reading, value, 0.3), c, "the text matches neither")
            t.check(c.reading_source == "printed", c, "printed arithmetic")
    t.done()


def test_printed_arithmetic_is_not_counted_as_a_model_match():
    """The summary counts a reading as a model match only where the model computed it;
    Table 4.4's readings (arithmetic on the printed RMS column) stand in their own column."""
    rep = golden.reproduction("table-4.4")
    printed = [c for c in rep.cells if c.reading_source == "printed"]
    assert printed and all(c.thesis_reading is not None for c in printed)
    line = report.summary([rep]).splitlines()[-1].split()
    reading, near, arithmetic = line[-4], line[-3], line[-2]
    assert reading == near == "–"
    assert arithmetic == f"{sum(c.reading_matches for c in printed)}/{len(printed)}"
    assert "printed arithmetic" in report._markdown(rep, [])


@pytest.mark.parametrize("identifier, k", [("figure-4.9", 1), ("figure-4.10", 2)])
def test_robot_example_signals(identifier, k):
    """The ANSYS-calibrated model's RMS: k = 2 within 25 % of both printed columns, k = 1
    more than 3 times them (as in Table 4.4)."""
    t = Table(identifier)
    printed = next(row for row in pub_robot.TABLE_4_4.values() if row[0] == k)
    for column, value in (("RMS ANSYS", printed[3]), ("RMS experiment", printed[1])):
        c = t.cell(f"[*,0,{k}t1h,1.5]", column, value)
        if k % 2 == 0:
            t.check(within(c.computed, value, 0.25), c, "within 25 %")
        else:
            t.check(c.computed > 3 * value, c, "more than 3 times")
    t.done()


def test_figure_4_11_even_multiples_cancel():
    """The first minimum of the RMS lies at t_dec = 2 t_1h (within one grid step, 0.025);
    the computed even-to-odd ratios are less than a third of the printed ones (the printed
    odd rows are far lower than any linear model of the frozen pose gives)."""
    t = Table("figure-4.11")
    for column, rms_field in (("ANSYS", 3), ("experiment", 1)):
        c = t.cell(column, "first local minimum", 2.0)
        t.check(abs(c.computed - 2.0) <= 0.025 + 1e-9, c, "at 2 t_1h")
        for even, odd in ((2, 3), (4, 5)):
            rows = list(pub_robot.TABLE_4_4.values())
            ratio = rows[even - 1][rms_field] / rows[odd - 1][rms_field]
            c = t.cell(column, f"RMS({even}t1h)/RMS({odd}t1h)", ratio)
            t.check(c.computed < ratio / 3, c, "computed ratio < a third of the printed")
    t.done()


def test_robot_pose_updated_against_the_frozen_pose():
    """Time-stepped at 2.5 ms: the frozen Newmark within 2.5 % of the frozen closed form;
    the pose-updated within 5 % of the frozen where the residual is large (odd k) and
    above it where the first mode cancels (even k, the pose change uncancels it); the
    published ANSYS column stands beside: even k within 70 %, odd k more than 3 times."""
    t = Table("robot-pose-updated")
    for _, row, printed in _m1_rows():
        exact = t.cell(row, "frozen pose, closed form", printed[3])
        frozen = t.cell(row, "frozen pose, Newmark", printed[3])
        updated = t.cell(row, "pose-updated, Newmark", printed[3])
        gap = t.cell(row, "pose-updated - frozen")
        t.check(within(frozen.computed, exact.computed, 0.025), frozen, "Newmark converged")
        t.check(gap.computed == pytest.approx(
            100 * (updated.computed / frozen.computed - 1), rel=1e-9), gap, "the gap")
        if printed[0] % 2:
            t.check(abs(gap.computed) < 5.0, gap, "odd k: within 5 %")
            t.check(updated.computed > 3 * printed[3], updated, "odd k far above")
        else:
            t.check(gap.computed > 0.0, gap, "even k: above the frozen")
            t.check(within(updated.computed, printed[3], 0.7), updated, "even k within 70 %")
    t.done()


@pytest.mark.parametrize("identifier, row, column", [
    ("robot-sensitivity", "as assumed (the model file)", "f1 at the stop pose (Hz)"),
    ("robot-f1-map", "stop pose [60, 30, 50]", "f1 (Hz)"),
])
def test_robot_f1_as_assumed(identifier, row, column):
    """The model as assumed: f1 at the stop pose 0.5-0.7 of the printed ANSYS 9.20 Hz
    (the same value as Table 4.4's uncalibrated row)."""
    t = Table(identifier)
    c = t.cell(row, column, pub_robot.TABLE_4_4_F1[1])
    t.check(0.5 * c.published < c.computed < 0.7 * c.published, c, "0.5-0.7 of 9.20 Hz")
    same = Table("table-4.4").cell("f1 at the stop pose (Hz)", "ANSYS, model as assumed")
    t.check(c.computed == pytest.approx(same.computed, rel=1e-9), c, "as in Table 4.4")
    t.done()


# ================================================================ fits at run time
def test_interval_where_scans_and_bisects():
    found = interval_where(lambda x: 0.3 <= x <= 0.71, 0.5, 0.1, 1e-3, parameter="g")
    assert found.low == pytest.approx(0.3, abs=1e-3) and found.high == pytest.approx(0.71,
                                                                                     abs=1e-3)
    assert found.below < 0.3 <= found.low and found.high <= 0.71 < found.above
    assert found.above - found.high <= 1e-3 and found.low - found.below <= 1e-3
    assert found.midpoint == pytest.approx(0.505, abs=1e-3)
    assert json.loads(json.dumps(found.to_dict()))["midpoint"] == found.midpoint
    assert "g in [" in str(found)
    bounded = interval_where(lambda x: x >= 0.3, 0.5, 0.1, 1e-3, bounds=(0.0, 1.0))
    assert bounded.high == 1.0 and bounded.above is None
    with pytest.raises(ResvibError, match="does not hold at the start"):
        interval_where(lambda x: False, 0.5, 0.1, 1e-3)
    with pytest.raises(ResvibError, match="tolerance"):
        interval_where(lambda x: True, 0.5, 0.1, 0.2)
    with pytest.raises(ResvibError, match="still holds"):
        interval_where(lambda x: True, 0.5, 0.1, 0.01, max_steps=5)


def test_cantilever_gamma_is_fitted_to_the_optimum_on_every_position():
    """The fitted interval brackets docs/design.md's 0.018-0.019 reading within a tolerance,
    the reading uses its midpoint, and its ends, found on the candidate positions, hold on
    all 504: the full sweeps at both ends reproduce the printed optimum (just outside, the
    candidate sweeps already fail, and a failure among candidates fails on all). The
    notes print the interval and the cells that fixed it."""
    fit = cantilever_loop.reading_gamma_fit()
    interval = fit["interval"]
    assert interval is not None, "no gamma near the start reproduces the optimum"
    assert 0.0175 < interval.below < interval.low < 0.0185 < interval.high < interval.above
    assert interval.above < 0.0195 and interval.high - interval.low < 0.002
    assert max(interval.low - interval.below, interval.above - interval.high) <= \
        cantilever_loop.GAMMA_TOLERANCE
    assert cantilever_loop.reading_gamma() == interval.midpoint == fit["gamma"]
    for gamma in (interval.low, interval.high):
        full = cantilever_loop.sweep_with(tuple(sorted(dict(cantilever_loop.SETTINGS["reading"],
                                                   gamma=gamma).items())))
        assert full.positions.size == pub_cantilever.LC_SWEEP["count"]
        assert cantilever_loop.reproduces_optimum(full), gamma
    for outside in (fit["below"], fit["above"]):
        assert not cantilever_loop.reproduces_optimum(outside)
    fitted = " ".join(golden.reproduction("lc-sweep").fitted)
    assert f"[{interval.low:.5f}, {interval.high:.5f}]" in fitted
    assert "the cells that fix it" in fitted and "L_c = 197 mm" in fitted
    for identifier in ("table-2.7", "table-2.8", "figure-2.25"):
        assert golden.reproduction(identifier).fitted == golden.reproduction("lc-sweep").fitted
    table_notes = " ".join(golden.reproduction("table-2.7").notes)
    assert f"{interval.midpoint:.5f}" in table_notes


@pytest.mark.parametrize("identifier", ["table-2.7", "table-2.8"])
def test_cantilever_tables_do_not_narrow_gamma(identifier):
    """At both ends of the interval the reading still meets the tables' tolerances (t_s
    0.5 %, RMS 1.5 %, peak 0.5 %): the table cells fit the whole interval."""
    interval = cantilever_loop.reading_gamma_fit()["interval"]
    rows = (cantilever.table_2_7_rows() if identifier == "table-2.7"
            else cantilever.table_2_8_rows())
    for gamma in (interval.low, interval.high):
        for row in rows:
            run = cantilever_loop.case(row["elements"], row["position"], row["gains"], "reading",
                                  gamma=gamma)
            printed = row["published"]
            assert within(run.settling_time_interpolated, printed["ts"], 0.005), (gamma, row)
            assert within(run.rms, printed["rms"], 0.015), (gamma, row)
            assert within(run.peak, printed["peak"], 0.005), (gamma, row)


def test_link_gain_is_fitted_at_run_time():
    """The steel link's k: fitted by least squares to the twelve printed reductions, near
    0.156 1/s (docs/design.md), and printed in the notes with its misfit."""
    from resvib.thesis import link_results

    k, misfit = link_results.fitted_acceleration_gain()
    assert 0.14 < k < 0.17 and misfit < 1.5
    notes = " ".join(golden.reproduction("table-2.12").notes)
    assert f"k = {k:.4f} 1/s" in notes and math.isfinite(misfit)


def test_pins_can_fail():
    """A cell moved off its published value is caught."""
    t = Table("table-2.7")
    c = t.cell(_label(pub_cantilever.TABLE_2_7[0]["gains"]), "t_s (s)")
    assert not within(c.thesis_reading * 1.01, c.published, 0.005)
    t.check(False, c, "deliberate")
    with pytest.raises(AssertionError, match="deliberate"):
        t.done()
    assert np.isfinite(c.thesis_reading)


def test_every_reproduction_named_in_the_documents_exists():
    """A reproduction ID in backticks in the README, docs/ or a built-in model file (the
    robot's file once named a `table-4.1-sensitivity` that does not exist) is registered."""
    import re
    from pathlib import Path

    root = Path(__file__).parents[1]
    files = [root / "README.md", *sorted((root / "docs").glob("*.md")),
             *sorted((root / "resvib" / "models").glob("*.toml"))]
    pattern = re.compile(r"`(?:resvib reproduce )?((?:table|figure|eq|section|robot|design|lc)"
                         r"-[a-z0-9.-]*[a-z0-9])`")
    registered = {key for key, _ in reproduce.ids()}
    # a TOML comment may break a name in backticks over two lines: join them first
    named = {(path.name, m) for path in files
             for m in pattern.findall(re.sub(r"\n#?\s*", " ", path.read_text(encoding="utf-8")))}
    assert named, "no reproduction named anywhere: the pattern is wrong"
    missing = sorted(f"{name}: {key}" for name, key in named if key not in registered)
    assert not missing, missing


# ================================================================ the README's summary
def _cells(identifier: str, column: str, row_prefix: str = ""):
    return [c for c in golden.reproduction(identifier).cells
            if c.column.startswith(column) and c.row.startswith(row_prefix)]


def summary_facts() -> dict[str, str]:
    """Every number of the README's reproduction summary, computed from the reproductions
    and formatted as the README prints it."""
    facts = {}
    devs = [abs(c.deviation) for c in _cells("section-2.3", "f_") if c.deviation is not None]
    facts["chain f"] = f"frequencies within {100 * max(devs):.2f} %"
    judged = [c for i in ("table-2.1", "table-2.2", "table-2.3")
              for c in golden.reproduction(i).cells if c.reading_matches is not None]
    facts["samples"] = (f"{sum(c.reading_matches for c in judged)} of {len(judged)} cells "
                        "round to that sample")
    delays = golden.reproduction("table-2.1").fitted[0]
    facts["delay"] = delays[delays.index("(from "):delays.index(" ms)") + 4]
    for identifier in ("table-2.4", "table-2.5"):
        judged = [c for c in golden.reproduction(identifier).cells
                  if c.thesis_reading is not None and c.published]
        close = [c for c in judged
                 if abs(c.thesis_reading - c.published) <= 0.005 * abs(c.published)]
        facts[identifier] = f"{len(close)}/{len(judged)}"
    off = _cells("table-2.12", "RMS control-off")
    facts["link off"] = (f"{100 * min(c.deviation for c in off):+.1f} to "
                         f"{100 * max(c.deviation for c in off):+.1f} %")
    physical = [c.computed for c in _cells("table-2.12", "reduction")]
    facts["link physical"] = f"{min(physical):+.0f} to {max(physical):+.0f} %"
    from resvib.thesis.link_results import fitted_acceleration_gain

    k, misfit = fitted_acceleration_gain()
    facts["link k"] = f"k = {k:.4f} 1/s (misfit {misfit:.2f} points)"
    f1 = _cells("table-4.4", "", "f1 at the stop pose")
    facts["robot f1"] = (f"f1 {f1[0].computed:.2f} Hz against {f1[0].published:.2f} Hz "
                         f"({100 * f1[0].deviation:+.1f} %)")
    for column in ("ANSYS", "experiment"):
        rms = _cells("table-4.4", f"RMS {column}")
        factor = rms[0].column.split(" x ")[1]
        even = [c.deviation for c, k in zip(rms, range(1, 7), strict=True) if k % 2 == 0]
        odd = [1 + c.deviation for c, k in zip(rms, range(1, 7), strict=True) if k % 2]
        facts[f"robot {column}"] = (
            f"K_m x {factor}: even k {100 * min(even):+.1f} to {100 * max(even):+.1f} %, "
            f"odd k {min(odd):.1f} to {max(odd):.1f} times")
    clt = [_cells("table-3.2", "simulation (Hz), CLT narrow", f"{label} mode 1")[0].deviation
           for label, _ in pub_link.LAYUPS.values()]
    facts["clt"] = f"CLT alone: {100 * clt[0]:+.1f} % and {100 * clt[1]:+.1f} %"
    published = [c.published for c in _cells("table-2.12", "reduction")]
    facts["link printed"] = f"printed {min(published):.0f}–{max(published):.0f} %"
    ranges = _chapter_3_ranges()
    sim, exp = ranges["RMS simulation, thesis' timing"], ranges["RMS experiment (prediction)"]
    facts["chapter 3"] = (
        f"simulation RMS {sim[0]:+.1f} to {sim[1]:+.1f} % with the thesis' timing, predicted "
        f"experiment RMS {exp[0]:+.1f} to {exp[1]:+.1f} %, cancelling rows up to "
        f"{ranges['cancelling'][0]:.0f} %")
    notes = " ".join(golden.reproduction("design-study").notes)
    less = [int(x) for x in re.findall(r"\((\d+) % less\)", notes)]
    facts["design"] = f"{min(less)}–{max(less)} % quieter"
    shear = [-c.computed for c in golden.reproduction("robot-sensitivity").cells
             if c.row.startswith("Timoshenko")]
    facts["shear"] = (f"lower f1 by {shear[0]:.3f} %, f2 by {shear[1]:.3f} % and f3 by "
                      f"{shear[2]:.3f} %")
    printed = [c for c in golden.reproduction("table-4.4").cells
               if c.reading_source == "printed"]
    facts["robot printed"] = (f"{sum(c.reading_matches for c in printed)} of {len(printed)} "
                              "printed reductions")
    return facts


def test_readme_summary_states_what_is_computed():
    """The README's reproduction summary says what is short as well as what matches, with
    numbers computed here from the reproductions (so it cannot drift)."""
    from pathlib import Path

    text = " ".join((Path(__file__).parents[1] / "README.md").read_text(
        encoding="utf-8").split())
    start = text.index("## The thesis, reproduced")
    section = text[start:text.index("## For contributors", start)]
    missing = [f"{key}: {value}" for key, value in summary_facts().items()
               if value not in section]
    assert not missing, "the README's summary does not state:\n" + "\n".join(missing)


def test_design_study_names_every_row_and_figure_by_its_case():
    """Each row of the design study is labelled '<case>: <method>' and each case draws its
    own figure and table (a shadowed loop variable once labelled 245 rows 'Newmark: ...'
    and wrote the five cases' files over one another)."""
    from resvib.thesis.design_results import STUDY_CASES

    rep = golden.reproduction("design-study")
    cases = {row.split(": ", 1)[0] for row in (c.row for c in rep.cells)}
    assert cases == set(STUDY_CASES)
    slugs = {"".join(ch if ch.isalnum() else "-" for ch in name).strip("-").replace("--", "-")
             for name in STUDY_CASES}
    for slug in slugs:
        assert {f"design-study-{slug}.png", f"design-study-{slug}.csv"} <= set(rep.figures)
    notes = " ".join(rep.notes)
    assert all(f"{name}: optimal t_m" in notes for name in STUDY_CASES)
    assert notes.count(": optimal t_m") == len(STUDY_CASES)
