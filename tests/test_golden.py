"""Every reproduced cell equals the golden copy (tests/golden.py says how and why)."""

from . import golden


def test_reproductions_equal_the_golden_copy():
    lines = golden.differences(golden.load(), golden.current_cells())
    assert not lines, "cells moved:\n" + "\n".join(lines[:40])


def test_the_comparison_can_fail():
    cells = golden.load()
    moved = {key: [list(c) for c in value] for key, value in cells.items()}
    first = moved["section-2.3"][0]
    first[3] *= 1 + 1e-8
    assert golden.differences(cells, moved)
    moved["section-2.3"][0][3] = cells["section-2.3"][0][3]
    moved["table-2.8"][0][3] = 12345.0
    assert golden.differences(cells, moved)
