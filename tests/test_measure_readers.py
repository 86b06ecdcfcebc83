"""Readers of recordings (issue 19 item 1): every format, every refusal with its message."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from resvib.errors import ResvibError
from resvib.measure.readers import (
    UNIFORMITY,
    Recording,
    read_recording,
    recording_from_arrays,
)

DATA = Path(__file__).parent / "data"


def _csv(tmp_path, text, name="rec.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _klipper(time, values, stats=None) -> str:
    """A file as Klipper's adxl345.py writes it (%.6f, mm/s^2)."""
    lines = ([f"##{stats}"] if stats else []) + ["#time,accel_x,accel_y,accel_z"]
    lines += [",".join(f"{x:.6f}" for x in (t, *v)) for t, v in zip(time, values, strict=True)]
    return "\n".join(lines) + "\n"


def _refused(path, fragment, **options):
    with pytest.raises(ResvibError) as info:
        read_recording(path, **options)
    assert fragment in str(info.value), str(info.value)
    assert str(path) in str(info.value)
    return str(info.value)


# ------------------------------------------------------------------ CSV
def test_csv_with_units_in_brackets_or_parentheses_is_read_in_si(tmp_path):
    time = np.arange(5) * 0.002
    body = "".join(f"{t * 1e3:.3f},{100.0 * k},{0.5 * k}\n" for k, t in enumerate(time))
    for header in ("time [ms],accel_x [mm/s^2],x (mm)", "time (ms), accel_x (mm/s^2), x [mm]"):
        rec = read_recording(_csv(tmp_path, f"# a comment\n{header}\n{body}"))
        assert isinstance(rec, Recording) and list(rec.channels) == ["accel_x", "x"]
        assert rec.units == {"accel_x": "m/s^2", "x": "m"}
        np.testing.assert_allclose(rec.time, time, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rec.channels["accel_x"], 0.1 * np.arange(5))
        np.testing.assert_allclose(rec.channels["x"], 5e-4 * np.arange(5))
        assert rec.dt == pytest.approx(0.002, rel=1e-12)
        assert any("converted to SI" in n for n in rec.notes)


def test_a_header_without_units_needs_the_users(tmp_path):
    path = _csv(tmp_path, "time [s],accel_x\n0,1\n0.1,2\n0.2,3\n")
    _refused(path, "channel 'accel_x': the file states no unit; state it")
    rec = read_recording(path, units="g")
    np.testing.assert_allclose(rec.channels["accel_x"], 9.80665 * np.array([1, 2, 3]))
    assert read_recording(path, units="accel_x=m/s^2").units == {"accel_x": "m/s^2"}
    bare = _csv(tmp_path, "time,a [m]\n0,1\n1,2\n", "bare.csv")
    _refused(bare, "the time column 'time' states no unit")
    assert read_recording(bare, units={"time": "s"}).dt == 1.0


def test_units_that_disagree_with_the_file_or_are_unknown_are_refused(tmp_path):
    path = _csv(tmp_path, "time [s],a [mm/s^2]\n0,1\n0.1,2\n")
    _refused(path, "the file states 'mm/s^2', units= says 'm/s^2': they disagree",
             units="m/s^2")
    assert read_recording(path, units="mm/s2").units["a"] == "m/s^2"  # the same unit
    _refused(_csv(tmp_path, "time [s],a [furlong]\n0,1\n0.1,2\n", "u.csv"),
             "unit 'furlong' is not known")
    _refused(_csv(tmp_path, "time [min],a [m]\n0,1\n0.1,2\n", "m.csv"),
             "the time column 'time' has unit 'min'")
    _refused(path, "units names 'b', not a channel", units={"b": "m"})


@pytest.mark.parametrize(("text", "fragment"), [
    ("", "the file is empty"),
    ("\n  \n", "the file is empty"),
    ("# only a comment\n", "the file holds only comments"),
    ("time [s],a [m]\n", "a header but no samples"),
    ("time [s]\n0\n1\n", "has no channel"),
    ("time [s],a [m]\n0,1\n", "1 sample; a recording needs at least two"),
    ("time [s],a [m],b [m]\n0,1,2\n0.1,1\n", "line 3 has 2 values for 3 columns"),
    ("time [s],a [m],b [m]\n0,1,2\n0.1,1,\n", "line 3, column 'b' is empty"),
    ("time [s],a [m]\n0,1\n0.1,x\n", "line 3, column 'a' = 'x' is not a number"),
    ("time [s],a [m]\n0,1\n0.1,nan\n0.2,1\n", "a is nan at sample 1"),
    ("time [s],a [m]\n0,1\n0.2,1\n0.1,1\n", "the time does not increase at sample 2"),
    ("time [s],a [m]\n0,1\n0.1,1\n0.1,1\n", "the time does not increase at sample 2"),
    ("time [s],a [m],a [m]\n0,1,1\n1,1,1\n", "the header names 'a' twice"),
])
def test_every_defect_of_a_csv_is_one_clear_error(tmp_path, text, fragment):
    _refused(_csv(tmp_path, text), fragment)


def test_channels_selects_and_names_the_missing_one(tmp_path):
    path = _csv(tmp_path, "time [s],a [m],b [m]\n0,1,2\n0.1,1,2\n")
    assert list(read_recording(path, channels=["b"]).channels) == ["b"]
    _refused(path, "no channel 'c' (the file has a, b)", channels=["c"])


# ------------------------------------------------------------------ uniformity, gaps
def test_jitter_within_the_tolerance_is_uniform_beyond_it_refused(tmp_path):
    dt = 1e-3
    time = np.arange(200) * dt
    rng = np.random.default_rng(0)
    small = time + rng.uniform(-0.5, 0.5, time.size) * UNIFORMITY * dt
    rec = recording_from_arrays(small, {"a": np.sin(time)}, units="m")
    np.testing.assert_allclose(np.diff(rec.time), rec.dt, rtol=1e-9)
    assert any("read as uniform" in n for n in rec.notes)
    large = time.copy()
    large[57] += 3 * UNIFORMITY * dt
    with pytest.raises(ResvibError, match=r"sample 57 .* off the uniform grid; the sampling "
                       r"must be uniform within uniformity = 0.001"):
        recording_from_arrays(large, {"a": np.sin(time)}, units="m")
    rec = recording_from_arrays(large, {"a": np.sin(time)}, units="m", uniformity=1e-2)
    assert rec.time.size == 200


def test_a_gap_is_refused_at_its_sample_or_bridged_by_resample(tmp_path):
    time = np.delete(np.arange(100) * 0.01, [40, 41])
    values = {"a": 2.0 * time}
    with pytest.raises(ResvibError, match=r"a gap after sample 39 \(t = 0.39 s to 0.42 s, 3 "
                       r"median steps of 0.01 s: about 2 samples missing\)"):
        recording_from_arrays(time, values, units="m")
    rec = recording_from_arrays(time, values, units="m", resample=True)
    assert rec.time.size == 100 and rec.dt == pytest.approx(0.01)
    np.testing.assert_allclose(rec.channels["a"], 2.0 * rec.time, atol=1e-12)  # linear
    (note,) = rec.notes
    assert "resampled: 98 samples" in note and "1 gap bridged, the longest 0.03 s" in note


# ------------------------------------------------------------------ Klipper
def test_a_klipper_file_with_microsecond_jitter_reads_in_si(tmp_path):
    rate = 3200.0  # Klipper's default ADXL345 rate; %.6f times jitter by up to 0.5 us
    time = 1234.5 + np.arange(3200) / rate
    acc = np.column_stack([np.sin(2 * np.pi * 40 * time) * 1e3, 0 * time, 9806.65 + 0 * time])
    path = _csv(tmp_path, _klipper(time, acc), "adxl345-x.csv")
    rec = read_recording(path)
    assert list(rec.channels) == ["accel_x", "accel_y", "accel_z"]
    assert set(rec.units.values()) == {"m/s^2"}
    assert rec.time[0] == pytest.approx(1234.5) and rec.dt == pytest.approx(1 / rate, rel=1e-6)
    np.testing.assert_allclose(rec.channels["accel_z"], 9.80665)
    np.testing.assert_allclose(rec.channels["accel_x"], acc[:, 0] * 1e-3, atol=1e-9)
    assert any("Klipper raw accelerometer file" in n for n in rec.notes)
    # the same times printed to 7 digits: the file's resolution no longer covers them
    jittered = time + np.where(np.arange(time.size) == 100, 2e-6, 0.0)
    _refused(_csv(tmp_path, _klipper(jittered, acc), "j.csv"), "sample 100")


def test_klippers_statistics_line_and_its_drops(tmp_path):
    time = np.delete(100 + np.arange(400) / 3200.0, [200])
    acc = np.zeros((time.size, 3))
    stats = ("drops=1,overflows=0,time_per_sample=0.000312500,start_range=0.000040,"
             "end_range=0.000040")
    path = _csv(tmp_path, _klipper(time, acc, stats), "old.csv")
    _refused(path, "a gap after sample 199")
    rec = read_recording(path, resample=True)
    assert rec.notes[0] == f"Klipper statistics: {stats}"
    assert "Klipper reports drops=1: samples were lost" in rec.notes
    assert rec.time.size == 400
    _refused(_csv(tmp_path, "##drops=0\ntime [s],a [m]\n0,1\n1,1\n", "s.csv"),
             "a Klipper statistics line (##) without Klipper's header")
    _refused(path, "disagree", units="m/s^2")


# ------------------------------------------------------------------ UFF (pyuff's files)
def test_uff_58_ascii_time_record_of_hbm_catman():
    rec = read_recording(DATA / "pyuff_catman_time_history.uff")
    assert list(rec.channels) == ["1x"] and rec.units == {"1x": "m/s^2"}  # written m/s²
    assert rec.time.size == 13 and rec.dt == pytest.approx(5e-5)
    assert rec.channels["1x"][0] == pytest.approx(-3.81956)
    assert rec.channels["1x"][-1] == pytest.approx(-5.84096)  # its incomplete last line


def test_uff_58b_binary_time_record_in_g():
    rec = read_recording(DATA / "pyuff_binary8byte_58b.uff")
    (name,) = rec.channels
    assert name == "sine 5 Hz" and rec.units[name] == "m/s^2" and rec.time.size == 250
    np.testing.assert_allclose(rec.channels[name], 9.80665 * np.sin(2 * np.pi * 5 * rec.time),
                               atol=1e-3)


def test_uff_stating_none_needs_the_users_unit(tmp_path):
    text = (DATA / "pyuff_catman_time_history.uff").read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines() if ln.startswith("         1    0    0    0"))
    path = tmp_path / "none.uff"
    path.write_text(text.replace(line, line.replace("m/s²", "NONE")), encoding="utf-8")
    _refused(path, "channel '1x': the file states no unit")
    assert read_recording(path, units="g").channels["1x"][0] == pytest.approx(
        -3.81956 * 9.80665)


def test_a_broken_uff_is_one_error(tmp_path):
    path = tmp_path / "bad.uff"
    path.write_text("    -1\n    58\ngarbage\n", encoding="utf-8")
    _refused(path, "not a readable UFF file")


# ------------------------------------------------------------------ arrays, the object
def test_arrays_are_checked_as_files_are():
    time = np.linspace(0, 1, 11)
    rec = recording_from_arrays(time, np.column_stack([time, 2 * time]), units="mm",
                                names=["p", "q"])
    np.testing.assert_allclose(rec.channels["q"], 2e-3 * time)
    with pytest.raises(ResvibError, match="channel 'a' has 3 values, the time 11"):
        recording_from_arrays(time, {"a": [1, 2, 3]}, units="m")
    with pytest.raises(ResvibError, match="channel 'a': the file states no unit"):
        recording_from_arrays(time, {"a": time}, units={})
    with pytest.raises(ResvibError, match="names has 1 entries for 2 columns"):
        recording_from_arrays(time, np.ones((11, 2)), units="m", names=["p"])


def test_a_recording_serialises_prints_draws_and_converts(tmp_path):
    time = np.linspace(0, 1, 11)
    rec = recording_from_arrays(time, {"a": time, "b": -time}, units={"a": "m", "b": "g"})
    data = rec.to_dict()
    assert data["units"] == {"a": "m", "b": "m/s^2"} and data["samples"] == 11
    assert data["channels"]["b"][1] == pytest.approx(-0.1 * 9.80665)
    assert "11 samples at dt = 0.1 s" in str(rec) and "b (m/s^2)" in str(rec)
    frame = rec.to_pandas()
    assert list(frame.columns) == ["t_s", "a_m", "b_m_s2"]
    rec.plot(path=tmp_path / "rec.png")
    assert (tmp_path / "rec.png").stat().st_size > 1000
    with pytest.raises(ResvibError, match="channel = 'c': no such channel"):
        rec.channel("c")
