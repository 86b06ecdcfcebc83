"""Reproduction of thesis section 2.4: Tables 2.4-2.5 and Figures 2.15, 2.17-2.21."""

from __future__ import annotations

import pytest

from resvib import metrics as mt
from resvib.control import PID, SampledLoop
from resvib.thesis import control_results, published_control, reproduce
from resvib.thesis.chain_results import thesis_chain

from . import golden

#: Cells the thesis reading does not reproduce within 0.5 %, each explained in the notes:
#: (table, gains, metric, column index 0 = Newmark / 1 = analytic) -> measured deviation.
UNRESOLVED = {
    ("2.4", (0.05, 0.0, 0.0), "ts", 1): 0.0158,   # 57.475 s against 56.58 s
    ("2.5", (0.0, 0.0, 0.0), "overshoot", 0): 0.0062,  # 184.0 against 182.88
    ("2.5", (0.05, 0.0, 0.01), "ts", 0): 0.0286,  # 36.61 s against 35.59 s
    ("2.5", (0.5, 0.0, 0.01), "ts", 0): 0.0105,   # 35.61 s against 35.24 s
}


@pytest.fixture(scope="module")
def tables():
    return {"2.4": control_results.table_rows(True), "2.5": control_results.table_rows(False)}


def _cells(rows):
    for row in rows:
        for metric in published_control.TABLE_METRICS:
            if metric == "ess" and row["gains"][1] != 0:
                continue  # PI(D) rows: e_ss is round-off (printed 1e-13 ... 1e-16)
            for i in range(2):
                yield row, metric, i


@pytest.mark.parametrize("table", ["2.4", "2.5"])
def test_thesis_reading_reproduces_the_tables(tables, table):
    """Every compared cell within 0.5 % (printed rounding), except the listed ones."""
    checked = 0
    for row, metric, i in _cells(tables[table]):
        printed = row["published"][metric][i]
        value = row["reading"][metric][i]
        if printed is None:
            assert value is None, (row["gains"], metric, i, value)  # the thesis' "-"
            continue
        deviation = abs(value - printed) / abs(printed)
        bound = UNRESOLVED.get((table, row["gains"], metric, i))
        if bound is None:
            assert deviation <= 0.005, (row["gains"], metric, i, value, printed)
        else:
            assert deviation <= bound + 0.001, (row["gains"], metric, i, value, printed)
        checked += 1
    assert checked == (46 if table == "2.4" else 38)


def test_thesis_variant_of_eq_2_42_is_needed_for_the_p_rows(tables):
    rows = {row["gains"]: row for row in tables["2.4"]}
    p_row = rows[(0.5, 0.0, 0.0)]
    # physical loop (c1 s + k1 in the feedback too): t_s 42.35 s against 50.64 s printed
    assert p_row["computed"]["ts"][1] < 0.9 * p_row["published"]["ts"][1]
    assert p_row["reading"]["ts"][1] == pytest.approx(p_row["published"]["ts"][1], rel=0.005)
    # e_ss does not depend on c1 (static)
    assert p_row["computed"]["ess"][1] == pytest.approx(p_row["reading"]["ess"][1], rel=1e-4)


def test_two_sided_band_fails_where_the_lower_band_fits(tables):
    rows = {row["gains"]: row for row in tables["2.5"]}
    for gains, printed in (((0.5, 0.0, 0.2), 3.465), ((0.5, 3.0, 0.2), 2.636)):
        assert rows[gains]["reading"]["ts"][1] == pytest.approx(printed, abs=0.002)
        assert rows[gains]["computed"]["ts"][1] > printed + 0.1  # two-sided band


def test_public_thesis_conventions_reproduce_table_2_4_rows():
    """The 'thesis' conventions and u = [k1 z, 0, 0, 0] give the Newmark column."""
    chain = thesis_chain()
    for entry in published_control.TABLE_2_4[4:]:  # the PD and PID rows
        response = SampledLoop(chain.linear_model(), PID(*entry["gains"]), 1e-3,
                               input_derivatives=False).run(60.0)
        m = mt.step_metrics(response.time, response.output("x4"), conventions="thesis")
        assert m.SettlingTime == pytest.approx(entry["ts"][0], rel=0.005)
        assert m.RMS == pytest.approx(entry["rms"][0], rel=0.005)
        assert m.Overshoot == pytest.approx(entry["overshoot"][0], rel=0.005)


def test_undamped_analytic_keeps_c1_in_the_numerator():
    t, y = control_results.thesis_analytic(False, (0.5, 3.0, 0.2))
    m = mt.step_metrics(t, y, conventions="thesis")
    assert m.Overshoot == pytest.approx(101.81, abs=0.01)
    t0, y0 = control_results.physical_analytic(False, (0.5, 3.0, 0.2))
    assert mt.step_metrics(t0, y0, conventions="thesis").Overshoot < 101.75  # c1 = 0


def test_reproductions_are_registered_and_draw(tmp_path):
    identifiers = dict(reproduce.ids())
    for key in ("table-2.4", "table-2.5", "figure-2.15", "figure-2.17", "figure-2.18",
                "figure-2.19", "figure-2.20", "figure-2.21", "section-2.4-tuning"):
        assert key in identifiers
    for key in ("figure-2.15", "figure-2.20"):
        rep = golden.reproduction(key)
        assert rep.cells and rep.notes
        for name, draw in rep.figures.items():
            path = tmp_path / name
            draw(path)
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert path.stat().st_size > 10_000


def test_table_reproduction_cells(tables):
    rep = golden.reproduction("table-2.4")
    columns = {cell.column for cell in rep.cells}
    assert {"t_s (s) Newmark", "t_s (s) analytic", "RMS Newmark", "overshoot % analytic"} \
        <= columns
    assert all(cell.thesis_reading is not None or cell.published is None
               or cell.column.startswith("t_s") for cell in rep.cells)
    assert any("c1 in the numerator" in note for note in rep.notes)


@pytest.mark.parametrize("run", [control_results.thesis_newmark,
                                 control_results.thesis_analytic,
                                 control_results.physical_newmark])
def test_shared_runs_are_copies_of_one_computation(run):
    """The tables and figures share each run (computed once per process): what a caller
    gets is a copy, so changing it changes no later caller's run, and the run is the one
    a fresh loop gives."""
    gains = (0.5, 3.0, 0.2)
    times, x4 = run(True, gains, 1.0)
    expected = x4.copy()
    times[:], x4[:] = -1.0, -1.0
    again_times, again = run(True, gains, 1.0)
    assert again_times[0] == 0.0 and again_times[-1] == pytest.approx(1.0)
    assert (again == expected).all() and (again != -1.0).any()
    if run is not control_results.thesis_analytic:
        loop = SampledLoop(thesis_chain(True).linear_model(), PID(*gains), 1e-3,
                           sensor="average",
                           input_derivatives=run is control_results.physical_newmark)
        assert (loop.run(1.0).output("x4") == expected).all()
