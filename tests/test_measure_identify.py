"""Modal identification (issue 19 items 2, 3): FRF readers, resvib's LSCF against sdypy-ema
on pyuff's real accelerances, against synthetic truths, and the ``identify`` command."""

from __future__ import annotations

import json
import re
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import find_peaks

from resvib.errors import ResvibError
from resvib.measure.frf import frf_from_arrays, read_frf_text, read_frf_uff, read_frfs
from resvib.measure.identify import identify_frf

DATA = Path(__file__).parent / "data"
FILES = [DATA / f"meas_point_{i}.txt" for i in (1, 2, 3)]
UNIT = "(m/s^2)/N"
BAND = (10.0, 1000.0)


@pytest.fixture(scope="module")
def frfs():
    return read_frfs(FILES, unit=UNIT, frequency_axis=(0.0, 1.0))


@pytest.fixture(scope="module")
def identified(frfs):
    return identify_frf(frfs, band=BAND)


@pytest.fixture(scope="module")
def sdypy(identified, frfs):
    """sdypy-ema's LSCF (order 60) on the same files, its poles chosen near ours."""
    pytest.importorskip("sdypy.EMA")
    from sdypy import EMA

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = EMA.Model(frf=frfs.values, freq=frfs.frequency, lower=BAND[0], upper=BAND[1],
                          pol_order_high=60, frf_form="accelerance")
        model.get_poles(show_progress=False)
        model.select_closest_poles([m.frequency_hz for m in identified.modes])
    return np.array(model.nat_freq), np.array(model.nat_xi)


def test_the_text_files_read_as_three_frfs(frfs):
    assert frfs.values.shape == (3, 1001)
    assert frfs.unit == "(m/s^2)/N" and frfs.derivative_order == 2
    assert frfs.points == ("meas_point_1", "meas_point_2", "meas_point_3")
    assert frfs.frequency[0] == 0.0 and frfs.frequency[-1] == 1000.0
    first = complex(FILES[0].read_text().split()[1])
    assert frfs.values[0, 1] == first


def test_automatic_choice_finds_every_peak_and_nothing_else(identified, frfs):
    # the truth: every peak of the summed magnitude standing out of its surroundings
    total = np.abs(frfs.values).sum(axis=0)
    inside = (frfs.frequency >= BAND[0]) & (frfs.frequency <= BAND[1])
    peaks, _ = find_peaks(np.where(inside, total, 0), prominence=10 * np.median(total))
    found = np.array([m.frequency_hz for m in identified.modes])
    assert len(peaks) == 6
    assert found.size == peaks.size
    assert np.all(np.abs(found - frfs.frequency[peaks]) <= 1.0)


def test_frequencies_and_damping_agree_with_sdypy_ema(identified, sdypy):
    f_peer, zeta_peer = sdypy
    f = np.array([m.frequency_hz for m in identified.modes])
    zeta = np.array([m.damping for m in identified.modes])
    assert np.all(np.abs(f - f_peer) <= 5e-4 * f_peer), np.abs(f / f_peer - 1)
    assert np.all(np.abs(zeta - zeta_peer) <= 0.25 * zeta_peer), zeta / zeta_peer - 1


def test_damping_of_the_three_frfs_agrees_within_the_reported_uncertainty(frfs, identified):
    singles = [identify_frf(frf_from_arrays(frfs.frequency, frfs.values[j], unit=UNIT),
                            band=BAND, frequencies=[m.frequency_hz for m in identified.modes])
               for j in range(3)]
    for r in range(len(identified.modes)):
        zeta = np.array([s.modes[r].damping for s in singles])
        std = np.array([s.modes[r].damping_std for s in singles])
        assert np.all(np.isfinite(std)) and np.all(std > 0)
        for a in range(3):
            for b in range(a + 1, 3):
                assert abs(zeta[a] - zeta[b]) <= 2 * np.hypot(std[a], std[b]), (r, zeta, std)


def test_the_synthesised_frf_matches_within_8_percent_near_each_peak(identified):
    # stated error: |H_synthesised - H| over the 5 lines either side of each peak, relative
    # to the largest |H| there (measured: 0.9 .. 5.4 %)
    errors = [m.fit_error for m in identified.modes]
    assert max(errors) < 0.08, errors


def test_the_data_cannot_establish_the_damping_and_it_is_said(identified):
    bandwidths = [2 * m.damping * m.frequency_hz for m in identified.modes]
    assert 0.04 < min(bandwidths) and max(bandwidths) < 0.3
    assert any("do not establish their damping" in n for n in identified.notes)


def _synthetic(zetas, frequencies, noise=0.0, seed=0):
    f = np.arange(0.0, 501.0)
    s = 2j * np.pi * f
    h = np.zeros((2, f.size), complex)
    shapes = np.array([[1.0, 0.6, -0.8], [0.5, -1.0, 0.7]])
    for fn, zeta, shape in zip(frequencies, zetas, shapes.T, strict=True):
        w = 2 * np.pi * fn
        h += shape[:, None] * 1e3 * s**2 / (s**2 + 2 * zeta * w * s + w**2)
    if noise:
        rng = np.random.default_rng(seed)
        scale = noise * np.sqrt(np.mean(np.abs(h)**2))
        h += scale * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
    return frf_from_arrays(f, h, unit=UNIT)


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_the_estimator_bias_on_synthetic_frfs_at_1_hz_lines(noise):
    # the independent truth: three modes at zeta = 2e-4 between 1 Hz lines (bandwidths
    # 0.05..0.14 Hz), exact and with 1 % complex Gaussian noise (fixed seed)
    truth_f, truth_z = np.array([123.37, 251.81, 347.55]), np.array([2e-4, 2.2e-4, 1.8e-4])
    result = identify_frf(_synthetic(truth_z, truth_f, noise), band=(5, 500))
    f = np.array([m.frequency_hz for m in result.modes])
    z = np.array([m.damping for m in result.modes])
    assert f.size == 3
    # measured with noise over seeds 0..4: f within 3e-5, zeta within 5.4 %
    assert np.all(np.abs(f / truth_f - 1) < (1e-8 if not noise else 5e-5))
    assert np.all(np.abs(z / truth_z - 1) < (1e-5 if not noise else 0.1))


# --- readers -------------------------------------------------------------------------------


def test_readers_refuse_defects_with_one_clear_error(tmp_path):
    text = tmp_path / "h.txt"
    text.write_text("(1+1j)\n(2-1j)\n(3+0j)\n(4+2j)\n")
    with pytest.raises(ResvibError, match="states no unit"):
        read_frf_text(text, frequency_axis=(0, 1), unit=None)
    with pytest.raises(ResvibError, match="no frequency axis"):
        read_frf_text(text, frequency_axis=None, unit=UNIT)
    with pytest.raises(ResvibError, match="not an FRF's ratio"):
        read_frf_text(text, frequency_axis=(0, 1), unit="m/s^2")
    bad = tmp_path / "bad.txt"
    bad.write_text("(1+1j)\nnan\n(3+0j)\n(4+2j)\n")
    with pytest.raises(ResvibError, match="NaN"):
        read_frf_text(bad, frequency_axis=(0, 1), unit=UNIT)
    words = tmp_path / "words.txt"
    words.write_text("(1+1j)\nhello\n")
    with pytest.raises(ResvibError, match="line 2"):
        read_frf_text(words, frequency_axis=(0, 1), unit=UNIT)
    with pytest.raises(ResvibError, match="must be as many"):
        frf_from_arrays(np.arange(5.0), np.ones(4), unit=UNIT)
    short = tmp_path / "short.txt"
    short.write_text("(1+1j)\n(2-1j)\n(3+0j)\n(4+2j)\n(5+0j)\n")
    with pytest.raises(ResvibError, match="another frequency axis"):
        read_frfs([text, short], unit=UNIT, frequency_axis=(0, 1))


def test_units_are_converted_to_si_and_said(tmp_path):
    text = tmp_path / "h.txt"
    text.write_text("1 1\n2 -1\n3 0\n4 2\n")
    frf = read_frf_text(text, frequency_axis=(10, 0.5), unit="g/N")
    assert frf.unit == "(m/s^2)/N"
    assert frf.values[0, 0] == pytest.approx(9.80665 * (1 + 1j))
    assert frf.frequency.tolist() == [10, 10.5, 11, 11.5]
    assert any("converted" in n for n in frf.notes)


def test_uff_58_frfs_round_trip_through_pyuff(tmp_path, frfs):
    pyuff = pytest.importorskip("pyuff")
    path = tmp_path / "frf.uff"
    sets = [pyuff.prepare_58(func_type=4, rsp_node=1, rsp_dir=1, ref_node=j + 1, ref_dir=1,
                             data=frfs.values[j], x=frfs.frequency, id1="test",
                             abscissa_spec_data_type=18, ordinate_spec_data_type=12,
                             orddenom_spec_data_type=13, abscissa_spacing=1,
                             ordinate_axis_units_lab=label[0], orddenom_axis_units_lab=label[1])
            for j, label in enumerate([("m/s^2", "N")] * 3)]
    pyuff.UFF(str(path)).write_sets(sets, "add")
    frf = read_frf_uff(path)
    assert frf.unit == "(m/s^2)/N" and frf.points[2] == "rsp11/ref31"
    assert np.allclose(frf.values, frfs.values, rtol=1e-10, atol=1e-12)
    with pytest.raises(ResvibError, match="the file states"):
        read_frf_uff(path, unit="m/N")
    none = tmp_path / "none.uff"
    pyuff.UFF(str(none)).write_sets([pyuff.prepare_58(
        func_type=4, rsp_node=1, rsp_dir=1, ref_node=1, ref_dir=1, data=frfs.values[0],
        x=frfs.frequency, id1="x", abscissa_spacing=1, abscissa_spec_data_type=18,
        ordinate_spec_data_type=12, orddenom_spec_data_type=13)], "add")
    with pytest.raises(ResvibError, match="states no unit"):
        read_frf_uff(none)
    assert read_frf_uff(none, unit=UNIT).unit == UNIT


# --- the result and the [modal] file --------------------------------------------------------


def test_the_result_serialises_prints_and_writes_a_modal_model(identified, tmp_path):
    data = json.loads(json.dumps(identified.to_dict()))
    assert len(data["modes"]) == 6 and len(data["modes"][0]["gains"]) == 3
    assert "mode" in str(identified) and "LSCF" in str(identified)
    text = identified.modal_toml(command="resvib identify test")
    # a document of the data alone: no date or clock in it, the same bytes on every run
    assert not re.search(r"\d{4}-\d{2}-\d{2}", text)
    model = tomllib.loads(text)["modal"]
    assert model["input"] == "force" and model["input_unit"] == "N"
    assert model["output_units"] == ["m/s^2"] * 3
    mode = identified.modes[1]
    entry = model["modes"][1]
    assert entry["frequency"] == mode.frequency_hz and entry["damping"] == mode.damping
    # the gain reproduces the receptance residue's real-mode part: g / (2 i w_d) ~ A
    g = np.array(entry["gains"])
    residue = g / (2j * mode.pole.imag)
    assert np.allclose(residue.imag, mode.constants.imag, rtol=1e-12)
    header, rows = identified.table()
    assert header[0] == "mode" and len(rows) == 6
    axes = identified.plot(path=tmp_path / "id.png")
    assert (tmp_path / "id.png").stat().st_size > 0 and len(axes) == 2


# --- free decays: resvib's exact solver plus noise at 20 dB -----------------------------------


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_free_decay_of_the_thesis_chain_gives_its_modes(seed):
    import resvib
    from resvib.measure.decay import identify_decay
    from resvib.notation import profile_from_notation

    model = resvib.load_system("thesis-chain").linear_model()
    modes = model.modes()
    profile = profile_from_notation("[*,0,t1h,2]", 0.1, model.half_periods())
    response = resvib.simulate(model, {"z": profile}, t_end=profile.t_move + 10.0, dt=1e-3,
                               method="exact")
    after = response.time >= profile.t_move
    t = response.time[after] - response.time[after][0]
    y = response.output_acceleration("x4")[after]
    # each mode's share of the ring-down amplitude, by a linear fit of the true modes
    w, z = 2 * np.pi * modes.natural_frequencies_hz, modes.damping_ratios
    columns = []
    for wi, zi in zip(w, z, strict=True):
        e, wd = np.exp(-zi * wi * t), wi * np.sqrt(1 - zi**2)
        columns += [e * np.cos(wd * t), e * np.sin(wd * t)]
    c = np.linalg.lstsq(np.array(columns).T, y, rcond=None)[0]
    share = np.hypot(c[0::2], c[1::2]) / np.hypot(c[0::2], c[1::2]).max()
    carrying = np.nonzero(share >= 0.15)[0]
    assert carrying.size >= 2
    rng = np.random.default_rng(seed)
    noisy = y + rng.standard_normal(y.size) * np.sqrt(np.mean(y**2)) / 10   # SNR 20 dB
    result = identify_decay(t, noisy, band=(0.3, 10.0), unit="m/s^2")
    found = np.array([m.frequency_hz for m in result.modes])
    for j in carrying:
        k = int(np.argmin(np.abs(found - modes.natural_frequencies_hz[j])))
        assert abs(found[k] / modes.natural_frequencies_hz[j] - 1) < 2e-3
        assert abs(result.modes[k].damping / z[j] - 1) < 0.15
    toml = tomllib.loads(result.modal_toml())["modal"]
    assert "gains" not in toml["modes"][0] and toml["output_units"] == ["m/s^2"]


# --- the command ------------------------------------------------------------------------------


def test_the_identify_command_writes_its_files_and_refuses_in_one_line(tmp_path, capsys):
    from resvib import cli

    files = [str(p) for p in FILES]
    base = [*files, "--frequency-axis", "0:1", "--band", "10:1000"]
    assert cli.main(["identify", *base, "--quiet"]) == 2
    assert "states no unit" in capsys.readouterr().err
    assert cli.main(["identify", *base, "--units", UNIT, "--out", files[0], "--quiet"]) == 2
    assert "is the input file" in capsys.readouterr().err
    out = tmp_path / "machine.toml"
    assert cli.main(["identify", *base, "--units", UNIT, "--out", str(out), "--csv",
                     str(tmp_path / "modes.csv"), "--frequencies", "142,687",
                     "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "modes nearest to 142, 687 Hz" in printed
    model = tomllib.loads(out.read_text())["modal"]
    assert [round(m["frequency"]) for m in model["modes"]] == [142, 687]
    assert (tmp_path / "modes.csv").read_text().startswith("mode,natural_frequency_hz")
    assert cli.main(["identify", *base, "--units", UNIT, "--select", "bogus=1",
                     "--quiet"]) == 2
    assert "unknown criterion" in capsys.readouterr().err
