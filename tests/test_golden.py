"""Every reproduced cell equals the golden copy within its measured tolerance (tests/golden.py
says how and why), and the comparison is one that a real change fails."""

import dataclasses
import math

from resvib.thesis import passive_results, reproduce

from . import golden


def test_reproductions_equal_the_golden_copy():
    lines = golden.differences(golden.load(), golden.current_cells())
    assert not lines, "cells moved:\n" + "\n".join(lines[:40])


def test_every_loose_tolerance_has_its_reason():
    lines = golden.loose_without_reason(golden.load())
    assert not lines, "loose tolerances without a written reason:\n" + "\n".join(lines[:40])


def test_the_golden_copy_is_whole():
    document = golden.load()
    assert document["environments"][0] == "default" and len(document["environments"]) >= 4
    for identifier, cells in document["results"].items():
        assert len(document["spread"][identifier]) == len(cells)
        for cell, spread in zip(cells, document["spread"][identifier], strict=True):
            for (k, _), s in zip(golden.FIELDS, spread, strict=True):
                finite = cell[k] is not None and math.isfinite(cell[k])
                assert finite == (s is not None), (identifier, cell)


def test_the_comparison_can_fail():
    document = golden.load()
    moved = {key: [list(c) for c in value] for key, value in document["results"].items()}
    first = moved["section-2.3"][0]
    first[3] *= 1 + 1e-8
    assert golden.differences(document, moved)
    moved["section-2.3"][0][3] = document["results"]["section-2.3"][0][3]
    moved["table-2.8"][0][3] = 12345.0
    assert golden.differences(document, moved)


def test_a_change_of_one_physical_parameter_by_1e_5_fails(monkeypatch):
    chain = passive_results.thesis_chain()
    springs = list(chain.springs)
    springs[3] *= 1 + 1e-5  # k4, N/m
    changed = dataclasses.replace(chain, springs=tuple(springs))
    monkeypatch.setattr(passive_results, "thesis_chain", lambda damped=True: changed)
    document = golden.load()
    subset = {"results": {"table-2.1": document["results"]["table-2.1"]},
              "spread": {"table-2.1": document["spread"]["table-2.1"]}}
    lines = golden.differences(subset, {"table-2.1": golden.cells_of(reproduce.run("table-2.1"))})
    # the RMS columns all move; a handful of cells (v_max, t_a) do not depend on k4
    assert len(lines) > 20, lines
