"""The [modal] model kind (issue 19 item 4): a machine given by its modes.

The truth is the thesis chain itself: its own modes, computed by the library, written as a
[modal] file (frequencies, damping ratios and the gains g_r = phi_4r (phi_r^T M 1) of the
judged output x4) must reproduce the chain's moves and its design table. Where the chain's
damping is proportional (C = beta K) or absent, the modal form is exact and the two agree to
round-off; the thesis chain's own dampers are not proportional, and the modal model keeps
only the diagonal of Phi^T C Phi: the agreement is then bounded by the coupling it leaves
out, kappa = max |c_rs| omega_r / |omega_r^2 - omega_s^2| (first order), measured here.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from resvib import Chain
from resvib.cli import main
from resvib.design import Limits, design, move
from resvib.errors import ResvibError
from resvib.io import load_system, parse_system
from resvib.systems.modal import ModalMode, ModalSystem

MASSES, SPRINGS = [1, 1, 1, 1], [600, 400, 200, 200]
THESIS_DAMPERS = [1.5, 1.2, 0.8, 0.8]
PROPORTIONAL = [0.003 * k for k in SPRINGS]  # C = beta K, beta = 3 ms
PROFILES = ("[*,0,2t1h,2]", "[*,0,1t1h,2]", "[0.5,*,0.5,2]", "[*,0,3t1h,2.5]")


def _modal_file(chain: Chain, tmp_path, order: int = 0):
    """The chain's modes as a [modal] file, written and read back (the file round trip
    is part of what is tested)."""
    modal = ModalSystem.from_model(chain.linear_model(), outputs=["x4"], order=order,
                                   name="chain as measured")
    path = tmp_path / "chain_modal.toml"
    path.write_text(modal.to_toml("the chain's own modes, computed by resvib"))
    return load_system(path), path


def _coupling(chain: Chain) -> float:
    """kappa of the module notes: the first-order size of the damping coupling a diagonal
    modal model leaves out (dimensionless)."""
    model = chain.linear_model()
    modes = model.modes()
    phi = modes.mode_shapes
    c = phi.T @ model.C @ phi
    w = 2 * math.pi * modes.natural_frequencies_hz
    return max(abs(c[r, s]) * w[r] / abs(w[r] ** 2 - w[s] ** 2)
               for r in range(w.size) for s in range(w.size) if r != s)


def test_the_gain_convention_is_the_contract_formula():
    """y(s)/U(s) = sum_r g_r (-s^2) / (s^2 + 2 zeta_r w_r s + w_r^2) for an axis, and
    sum_r g_r / (...) for a force, from the model's own direct solves."""
    modes = (ModalMode(3.0, 0.02, (0.7, -0.1)), ModalMode(11.0, 0.05, (0.3, 0.4)))
    s = 2j * math.pi * np.array([0.5, 2.9, 7.0, 30.0])
    for kind, unit, numerator in (("axis", "m", -s**2), ("force", "N", np.ones_like(s))):
        system = ModalSystem(modes, kind, unit, ("a", "b"), ("m/s^2", "m"), (2, 0))
        response = system.linear_model().frequency_response(s)[:, :, 0]
        for k in range(2):
            expected = sum(m.gains[k] * numerator / (s**2 + 2 * m.damping * m.omega * s
                                                      + m.omega**2) for m in modes)
            np.testing.assert_allclose(response[:, k], expected, rtol=1e-12)


def test_the_file_round_trip_is_exact(tmp_path):
    chain = Chain(MASSES, THESIS_DAMPERS, SPRINGS)
    written = ModalSystem.from_model(chain.linear_model(), outputs=["x4"], order=2)
    read, _ = _modal_file(chain, tmp_path, order=2)
    assert [(m.frequency, m.damping, m.gains) for m in read.modes] == [
        (m.frequency, m.damping, m.gains) for m in written.modes]
    assert read.output_units == ("m/s^2",) and read.output_orders == (2,)
    # a static unit move of the axis leaves the sensor at rest relative to it: sum g = 1
    assert sum(m.gains[0] for m in read.modes) == pytest.approx(1.0, abs=1e-12)


def test_gains_in_a_stated_non_si_unit_are_converted_once():
    text = ('[modal]\ninput = "axis"\ninput_unit = "m"\noutputs = ["a"]\n'
            'output_units = ["mm/s^2"]\n[[modal.modes]]\nfrequency = 5.0\ndamping = 0.01\n'
            'gains = [950.0]\n')
    system = parse_system(text, "mm.toml")
    assert system.output_units == ("m/s^2",)
    assert system.modes[0].gains == (pytest.approx(0.95, rel=1e-15),)


@pytest.mark.parametrize("dampers", [PROPORTIONAL, [0.0] * 4], ids=["C=beta K", "undamped"])
def test_an_exact_modal_form_reproduces_the_chain_moves(tmp_path, dampers):
    chain = Chain(MASSES, dampers, SPRINGS)
    modal, _ = _modal_file(chain, tmp_path)
    for profile in PROFILES:
        a, b = move(chain, 0.05, profile), move(modal, 0.05, profile)
        assert b.profile.t_dec == pytest.approx(a.profile.t_dec, rel=1e-12)
        assert b.rms_displacement == pytest.approx(a.rms_displacement, rel=1e-10)
        assert b.rms_acceleration == pytest.approx(a.rms_acceleration, rel=1e-10)


def test_the_riding_accelerometer_reads_the_chain_absolute_acceleration(tmp_path):
    """During the move the sensor's absolute acceleration adds the axis' (gain 1): the
    modal model's history equals the chain's x4'' sample by sample."""
    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    modal, _ = _modal_file(chain, tmp_path, order=2)
    assert modal.riding_gains == (1.0,)
    a = move(chain, 0.05, PROFILES[0], history=True)
    b = move(modal, 0.05, PROFILES[0], history=True)
    expected = a.response.output_acceleration("x4")
    np.testing.assert_allclose(b.output_acceleration(), expected,
                               atol=1e-10 * np.abs(expected).max())


def _table_close(a, b, rtol: float) -> None:
    head_a, rows_a = a.table()
    head_b, rows_b = b.table()
    assert head_a == head_b and [r[0] for r in rows_a] == [r[0] for r in rows_b]
    for ra, rb in zip(rows_a, rows_b, strict=True):
        for key, x, y in zip(head_a, ra, rb, strict=True):
            if isinstance(x, float) and math.isfinite(x):
                # a value at round-off level (a residual cancelled to ~1e-15, a time of
                # 2e-16 s) has no digits: 1e-12 absolute (s, m, fractions)
                assert y == pytest.approx(x, rel=rtol, abs=1e-12), (ra[0], key)
            elif isinstance(x, str) and key.startswith("impulse_"):  # numbers in a cell
                assert [float(v) for v in y.split()] == pytest.approx(
                    [float(v) for v in x.split()], rel=rtol, abs=1e-12), (ra[0], key)
            else:
                assert x == y, (ra[0], key)


def test_an_exact_modal_form_reproduces_the_chain_design_table(tmp_path):
    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    modal, _ = _modal_file(chain, tmp_path)
    limits = Limits(0.2, 1.0)
    _table_close(design(chain, 0.05, limits), design(modal, 0.05, limits), rtol=1e-8)


def test_the_thesis_chain_within_its_non_proportionality(tmp_path):
    """The thesis chain's dampers are not proportional (kappa = 0.015): the modal model
    reproduces its moves and its design table within kappa (measured: 2.3e-4 on the
    cancelled [*,0,2t1h,2], 1e-5 on the others, 3.4e-4 at most in the table)."""
    chain = Chain(MASSES, THESIS_DAMPERS, SPRINGS)
    kappa = _coupling(chain)
    assert 0.01 < kappa < 0.02
    modal, _ = _modal_file(chain, tmp_path)
    worst = 0.0
    for profile in PROFILES:
        a, b = move(chain, 0.05, profile), move(modal, 0.05, profile)
        for x, y in ((a.rms_displacement, b.rms_displacement),
                     (a.rms_acceleration, b.rms_acceleration)):
            worst = max(worst, abs(y / x - 1))
    assert 1e-7 < worst < kappa  # not exact (the coupling is real), but within kappa
    limits = Limits(0.2, 1.0)
    _table_close(design(chain, 0.05, limits), design(modal, 0.05, limits), rtol=kappa)


def test_the_cli_takes_the_modal_file(tmp_path, capsys):
    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    _, path = _modal_file(chain, tmp_path, order=2)
    assert main(["modes", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    frequencies = chain.linear_model().modes().natural_frequencies_hz
    np.testing.assert_allclose(data["natural_frequencies_hz"], frequencies, rtol=1e-12)
    assert data["gain_units"] == ["m/m"] and len(data["gains"]) == 4
    assert main(["move", str(path), "--distance", "0.05", "--profile", PROFILES[0],
                 "--json"]) == 0
    moved = json.loads(capsys.readouterr().out)
    expected = move(chain, 0.05, PROFILES[0])
    assert moved["rms_acceleration"] == pytest.approx(expected.rms_acceleration, rel=1e-10)
    assert moved["output"] == "x4"
    assert main(["robustness", str(path), "--distance", "0.05", "--profile", PROFILES[0],
                 "--errors", "-0.1:0.1:3"]) == 0
    assert main(["sweep", str(path), "--distance", "0.05", "--profile", "[*,0,T,2]",
                 "--vary", "t_dec=0.5t1h:4t1h:4"]) == 0
    capsys.readouterr()


def test_unknown_gains_serve_modes_and_shapers_only(tmp_path, capsys):
    text = ('[modal]\ninput = "axis"\ninput_unit = "m"\noutputs = ["accel_x"]\n'
            'output_units = ["m/s^2"]\n[[modal.modes]]\nfrequency = 12.5\ndamping = 0.02\n'
            'frequency_uncertainty = 0.01\n')
    path = tmp_path / "decay.toml"
    path.write_text(text)
    system = load_system(path)
    assert not system.gains_known
    with pytest.raises(ResvibError, match="decay.toml: the modal model's gains are unknown"):
        system.linear_model()
    assert main(["modes", str(path)]) == 0
    assert "gains unknown" in capsys.readouterr().out
    assert main(["shaper", "zv", "--model", str(path), "--json"]) == 0
    shaper = json.loads(capsys.readouterr().out)
    damped = 12.5 * math.sqrt(1 - 0.02**2)
    assert shaper["times"][1] == pytest.approx(0.5 / damped, rel=1e-12)


def test_a_rotary_axis_moves_by_angle_and_a_force_by_its_size():
    rotary = ModalSystem((ModalMode(4.0, 0.01, (0.3,)),), "axis", "rad", ("tip",),
                         ("m/s^2",), (2,))
    setup = rotary.motion_setup()
    assert setup.rotational and setup.gains == (0.0,)  # the radius is not in the model
    result = move(rotary, math.radians(30), "[*,0,2t1h,2]")
    assert result.rms_displacement > 0
    force = ModalSystem((ModalMode(4.0, 0.01, (1e-3,)),), "force", "N", ("x",), ("m",), (0,))
    assert force.motion_setup().input_unit == "N"
    assert move(force, 10.0, "[*,0,2t1h,2]").to_dict()["input_unit"] == "N"


# ---------------------------------------------------------------- gains from a known move
def _recording(chain: Chain, t_start: float, noise: float = 0.0, seed: int = 19):
    """The chain's x4 absolute acceleration (its exact solver) over a 6 s record at 500 Hz
    that starts 12 s into the clock, the move [*,0,1t1h,1.5] of 5 cm starting t_start
    after the first sample, plus gravity on the sensor axis and white noise of a fixed
    seed (noise: its RMS as a fraction of the signal's, 0.1 = 20 dB)."""
    from resvib.notation import profile_from_notation
    from resvib.solvers import exact

    model = chain.linear_model()
    profile = profile_from_notation("[*,0,1t1h,1.5]", 0.05, model.half_periods(),
                                    start=t_start)
    t = np.arange(0.0, 6.0, 2e-3)
    a = exact(model, {"z": profile}, t).output_acceleration("x4")
    rng = np.random.default_rng(seed)
    return t + 12.0, a + 9.80665 + rng.normal(0.0, noise * np.sqrt(np.mean(a**2)), a.size)


def test_gains_from_a_recorded_move_are_the_chain_modes():
    from resvib.measure.gains import fit_gains

    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    truth = ModalSystem.from_model(chain.linear_model(), outputs=["x4"], order=2)
    expected = np.array([m.gains[0] for m in truth.modes])
    time, values = _recording(chain, 0.4)
    fit = fit_gains(time, values * 1e3, truth.frequencies_hz, truth.damping_ratios, 0.05,
                    "[*,0,1t1h,1.5]", t_start=0.4, unit="mm/s^2")
    np.testing.assert_allclose(fit.gains, expected, rtol=1e-9, atol=1e-12)
    assert fit.offset == pytest.approx(9.80665, rel=1e-9)
    assert fit.relative_residual < 1e-9 and fit.condition < 10


def test_gains_from_a_noisy_recording_are_within_their_standard_errors():
    from resvib.measure.gains import fit_gains

    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    truth = ModalSystem.from_model(chain.linear_model(), outputs=["x4"], order=2)
    expected = np.array([m.gains[0] for m in truth.modes])
    time, values = _recording(chain, 0.4, noise=0.1)
    fit = fit_gains(time, values, truth.frequencies_hz, truth.damping_ratios, 0.05,
                    "[*,0,1t1h,1.5]", t_start=0.4)
    assert np.all(np.abs(fit.gains - expected) < 4 * fit.standard_errors)
    # the two modes that carry the move are resolved to about 1 %
    assert np.all(fit.standard_errors[:2] < 0.01 * np.abs(expected[:2]))
    assert fit.relative_residual == pytest.approx(0.1, rel=0.1)  # the noise, not a misfit


def test_the_fitted_model_file_moves_like_the_chain():
    from resvib.measure.gains import modal_model_from_move

    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    truth = ModalSystem.from_model(chain.linear_model(), outputs=["x4"], order=2)
    time, values = _recording(chain, 0.4)
    text = modal_model_from_move(time, values, truth.frequencies_hz, truth.damping_ratios,
                                 0.05, "[*,0,1t1h,1.5]", t_start=0.4, output="accel_x",
                                 comment="synthetic")
    assert "residual RMS" in text.splitlines()[1]
    modal = parse_system(text, "fitted.toml")
    a, b = move(chain, 0.05, PROFILES[0]), move(modal, 0.05, PROFILES[0])
    assert b.rms_acceleration == pytest.approx(a.rms_acceleration, rel=1e-8)


def test_modes_a_recording_cannot_tell_apart_are_refused():
    from resvib.measure.gains import fit_gains

    chain = Chain(MASSES, PROPORTIONAL, SPRINGS)
    time, values = _recording(chain, 0.4)
    with pytest.raises(ResvibError, match="cannot separate the 2 modes' gains: the regression "
                       "has rank 2 of 3"):
        fit_gains(time, values, [1.0, 1.0 + 1e-10], [0.01, 0.01], 0.05, "[*,0,1t1h,1.5]",
                  t_start=0.4)
    with pytest.raises(ResvibError, match="after the record"):
        fit_gains(time, values, [1.0], [0.01], 0.05, "[*,0,1t1h,1.5]", t_start=5.0)
