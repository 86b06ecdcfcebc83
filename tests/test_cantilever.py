"""Active control of the cantilever and the actuator placement (thesis 2.5.2, Tables 2.7-2.8,
Figure 2.25, the L_c sweep): resvib.control.placement and its reproductions."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from resvib import Beam, LinearModel, ResvibError
from resvib.control import PID, SampledLoop, impulse
from resvib.control import placement as cv
from resvib.files import csv_text
from resvib.io import load_system
from resvib.notation import parse_grid
from resvib.signals import PiecewisePolynomial
from resvib.solvers import exact
from resvib.solvers.sampled import modal_exact_maps
from resvib.solvers.stepping import newmark_coefficients
from resvib.thesis import cantilever_results as results

from . import golden

GAINS = (8.0, 0.5, 0.5)
DT = 0.02


def beam(elements: int, **kw) -> Beam:
    """The built-in Table 2.6 cantilever with ``elements`` elements (and other changes)."""
    return dataclasses.replace(load_system("thesis-cantilever"), elements=elements, **kw)


def literal_newmark(model, gains, dt, gamma, steps, impulse=1.0):
    """y_tip of the impulse-then-regulate loop by the one-step map on the nodal model."""
    phi, _ = SampledLoop(model, PID(*gains), dt, sensor="tip_y", actuator="F_c", gamma=gamma,
                         input_derivatives=False).one_step_map()
    a = newmark_coefficients(dt, gamma)
    n = model.n_dof
    x = np.zeros(phi.shape[0])  # [q, q', q'', S, d, z_n, z_{n-1}, z_{n-2}]: control 0 at step 1
    x[:n] = np.linalg.solve(a[0] * model.M + model.K,
                            impulse * model.B0[:, model.input_index("F_tip")])
    x[2 * n: 3 * n] = a[0] * x[:n]
    x[n: 2 * n] = a[7] * x[2 * n: 3 * n]
    row = model.output_matrix[model.output_index("tip_y")]
    y = [0.0, row @ x[:n]]
    for _ in range(steps - 1):
        x = phi @ x
        y.append(row @ x[:n])
    return np.array(y)


# ------------------------------------------------------------ the loop itself
@pytest.mark.parametrize("elements, position, gamma", [(3, 0.168, 0.005), (9, 0.112, 0.0185)])
def test_modal_loop_equals_the_newmark_map_on_the_nodal_model(elements, position, gamma):
    """The full modal run is the literal Newmark + PID on the nodal FE model (axial DOFs in)."""
    b = beam(elements)
    model = b.linear_model(force_at=position, axial=True)
    reference = literal_newmark(model, GAINS, DT, gamma, 150)
    run = impulse.impulse_response(b, GAINS, position, gamma=gamma, load="node")
    np.testing.assert_allclose(run.tip, reference, rtol=0, atol=1e-10 * np.abs(reference).max())
    report = SampledLoop(model, PID(*GAINS), DT, sensor="tip_y", actuator="F_c", gamma=gamma,
                         input_derivatives=False).stability()
    assert run.spectral_radius == pytest.approx(report.margin, abs=1e-10)


def test_exact_method_replays_through_the_exact_solver():
    """The control force of an 'exact' run, fed back open loop through simulate.exact on
    the nodal model (tip pulse and control force linear between samples), gives the same tip."""
    b = beam(3)
    run = impulse.impulse_response(b, GAINS, 0.168, method="exact", load="node")
    model = b.linear_model(force_at=0.168, axial=False)
    t = run.time
    pulse = PiecewisePolynomial([0.0, DT, 2 * DT, t[-1] + DT],
                                [[0.0, 1.0 / DT], [1.0, -1.0 / DT], [0.0, 0.0]])
    u = run.control
    slopes = np.append(np.diff(u) / DT, 0.0)
    control = PiecewisePolynomial(np.append(t, t[-1] + DT), np.column_stack([u, slopes]))
    replay = exact(model, {"F_tip": pulse, "F_c": control}, t).output("tip_y")
    np.testing.assert_allclose(run.tip, replay, rtol=0, atol=1e-9 * np.abs(replay).max())


@pytest.mark.parametrize("omega, zeta", [(3.0, 0.0), (15.7, 0.02), (276.0, 0.0), (5e4, 0.0),
                                         (40.0, 1.7), (40.0, 1.0), (0.0, 0.0)])
def test_exact_step_closed_form_equals_the_matrix_exponential(omega, zeta):
    import scipy.linalg

    k, c = np.array([omega**2]), np.array([2 * zeta * omega])
    a, p, q = modal_exact_maps(k, c, DT, "linear")
    aug = np.zeros((4, 4))
    aug[:2, :2] = np.array([[0.0, DT], [-k[0] * DT, -c[0] * DT]])
    aug[1, 2], aug[2, 3] = DT, 1.0
    big = scipy.linalg.expm(aug) if omega < 1e3 else None
    if big is None:  # expm loses digits at omega dt = 1e3: undamped closed form instead
        th = omega * DT
        ref_a = np.array([[math.cos(th), math.sin(th) / omega],
                          [-omega * math.sin(th), math.cos(th)]])
        np.testing.assert_allclose(a[0], ref_a, rtol=1e-12, atol=1e-12 * omega)
        assert abs(np.linalg.det(a[0]) - 1.0) < 1e-12
        return
    np.testing.assert_allclose(a[0], big[:2, :2], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(p[0], big[:2, 2] - big[:2, 3], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(q[0], big[:2, 3], rtol=1e-9, atol=1e-15)


def test_truncated_stability_matches_the_whole_spectrum():
    """32 modes plus residual flexibility give the spectral radius of all 168 modes."""
    b = beam(84)
    for method, gamma in (("newmark", 0.0185), ("newmark", 0.0), ("exact", 0.0)):
        for x in (0.05, 0.197, 0.3, 0.504):
            full = impulse.impulse_response(b, GAINS, x, method=method, gamma=gamma,
                                       stability_modes=None, t_end=0.1)
            cut = impulse.impulse_response(b, GAINS, x, method=method, gamma=gamma, t_end=0.1)
            assert cut.stability_modes == 32 and full.stability_modes == 168
            assert cut.spectral_radius == pytest.approx(full.spectral_radius, abs=1e-8)
    # without the residual flexibility of the dropped modes the error would be ~1e-6
    plant = impulse.beam_plant(b)
    rows = b.load_vectors(0.3) @ b.bending_model().modal(None)[1]
    sub = LinearModel(np.eye(32), plant.C[:32, :32], plant.K[:32, :32])
    sensor = plant.output_matrix[plant.output_index("tip_y")][:32]
    bare = SampledLoop(sub, PID(*GAINS), DT, actuator_loads=rows[:, :32], sensor=sensor,
                       input_derivatives=False).stability().margin
    whole = impulse.impulse_response(b, GAINS, 0.3, stability_modes=None, t_end=0.1)
    assert abs(bare - whole.spectral_radius) > 1e-8


def test_consistent_load_gives_the_exact_static_deflection():
    """A point force between nodes: tip deflection P a^2 (3L - a) / (6 EI), exactly."""
    b = beam(3)
    ei = b.youngs_modulus * b.second_moment
    model = b.bending_model()
    row = model.output_matrix[model.output_index("tip_y")]
    for a in (0.05, 0.1, 0.168, 0.3, 0.504):
        f = b.load_vectors(a)[0]
        deflection = row @ np.linalg.solve(model.K, f)
        assert deflection == pytest.approx(a**2 * (3 * 0.504 - a) / (6 * ei), rel=1e-9)
    assert b.applied_positions([0.05, 0.1], "node").tolist() == pytest.approx([0.0, 0.168])


def test_thesis_reading_reproduces_tables_2_7_and_2_8():
    rows = results.table_2_7_rows() + results.table_2_8_rows()
    assert len(rows) == 11
    for row in rows:
        printed, reading = row["published"], row["runs"]["reading"]
        assert reading.stable, row["gains"]
        assert reading.settling_time_interpolated == pytest.approx(printed["ts"], rel=0.005)
        assert reading.settling_time == pytest.approx(printed["ts"], rel=0.016)
        assert reading.rms == pytest.approx(printed["rms"], rel=0.015)
        assert reading.peak == pytest.approx(printed["peak"], rel=0.005)
        # the physically faithful loop (exact, C = 0) is unstable in every case ...
        computed = row["runs"]["computed"]
        assert 1.0 < computed.spectral_radius < 1.003 and computed.settling_time is None
        assert computed.worst_mode in (3, 4)
        # ... and 0.1 % structural damping stabilises it
        assert row["runs"]["damped"].stable


def test_design_md_claims():
    """docs/design.md section 5: gamma = 0.005 full model unstable; two modes reproduce t_s;
    the literal scheme at 1 ms is unstable; the continuous loop has mode 2 unstable."""
    row = results.table_2_8_rows()[0]  # 3 elements, 168 mm
    assert 1.01 < row["runs"]["gamma-0.005"].spectral_radius < 1.013
    two = row["runs"]["two-mode"]
    assert two.stable and two.settling_time == pytest.approx(0.98)
    assert row["runs"]["literal"].spectral_radius > 1.02
    for key in ("reading", "computed"):
        assert row["small_step"][key].spectral_radius > 1.01
    poles = row["continuous"]
    worst = poles[np.argmax(poles.real)]
    assert worst.real > 10.0 and 90.0 < worst.imag < 100.0  # mode 2, about 15 Hz


def test_sweep_reproduces_the_197_mm_optimum_and_its_gamma_window():
    b = beam(504)
    positions = np.arange(150, 256) * 1e-3
    for gamma, expected in ((0.018, 197), (0.019, 197), (0.0175, None), (0.02, 207)):
        sweep = cv.placement_sweep(b, GAINS, positions, gamma=gamma, load="node")
        best = sweep.optimum("settling")
        assert np.all(sweep.stable)
        if expected is None:
            assert round(1e3 * best.position) != 197
        else:
            assert round(1e3 * best.position) == expected
        if expected == 197:
            assert best.SettlingTime == pytest.approx(0.72) and best.tied == [0.197]
    edge = cv.placement_sweep(b, GAINS, [0.26, 0.261], gamma=0.0185, load="node")
    assert edge.stable.tolist() == [True, False]


def test_sweep_equals_single_runs_and_serialises(tmp_path):
    b = beam(9)
    positions = [0.03, 0.112, 0.2, 0.37, 0.504]
    sweep = cv.placement_sweep(b, GAINS, positions, gamma=0.0185, chunk=2)
    for i, x in enumerate(positions):
        one = impulse.impulse_response(b, GAINS, x, gamma=0.0185)
        assert sweep.rms[i] == pytest.approx(one.rms, rel=1e-12)
        assert sweep.peak[i] == pytest.approx(one.peak, rel=1e-12)
        assert sweep.spectral_radius[i] == pytest.approx(one.spectral_radius, rel=1e-12)
        assert sweep.stable[i] == one.stable
        if one.settling_time is None:
            assert math.isnan(sweep.settling_time[i])
        else:
            assert sweep.settling_time[i] == one.settling_time
    data = json.loads(json.dumps(sweep.to_dict()))
    assert len(data["results"]) == 5 and data["optimum_settling"]["position"] in positions
    text = csv_text(*sweep.table())
    lines = text.strip().splitlines()
    assert [name.removesuffix(f"_{cv.CSV_UNITS[key]}") for name, key in zip(
        lines[0].split(","), cv.CSV_COLUMNS, strict=True)] == list(cv.CSV_COLUMNS)
    assert lines[0].startswith("position_m,applied_position_m,SettlingTime_s,")
    assert len(lines) == 6
    sweep.plot(path=tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").stat().st_size > 1000


def test_impulse_summary_schema_and_control_off():
    b = beam(3)
    summary = impulse.impulse_response(b, GAINS, 0.168, gamma=0.0185, load="node").summary()
    assert set(summary) == {"SettlingTime", "rms", "peak_displacement", "stable",
                            "spectral_radius"}
    assert summary["stable"] is True and summary["SettlingTime"] == pytest.approx(1.0)
    json.dumps(impulse.impulse_response(b, GAINS, 0.168).to_dict())
    off = impulse.impulse_response(b, (0, 0, 0), 0.168, method="exact")
    assert off.spectral_radius == pytest.approx(1.0, abs=1e-12) and not off.stable
    assert off.settling_time is None and np.all(off.control == 0)


def test_damping_from_the_beam_and_uniform_ratio():
    rayleigh = beam(9, rayleigh=(0.5, 1e-5))
    plant = impulse.beam_plant(rayleigh)
    omega2 = np.diag(plant.K)
    np.testing.assert_allclose(np.diag(plant.C), 0.5 + 1e-5 * omega2, rtol=1e-8)
    uniform = impulse.beam_plant(beam(9), damping_ratio=0.01)
    np.testing.assert_allclose(np.diag(uniform.C), 0.02 * np.sqrt(np.diag(uniform.K)))
    assert impulse.beam_plant(beam(9)) is impulse.beam_plant(beam(9))  # built once, cached
    assert impulse.beam_plant(beam(9), modes=2).n_dof == 2


def test_continuous_optimisation_is_stable_and_beats_the_grid():
    b = beam(84)
    options = dict(gamma=0.005, modes=2)
    best = cv.optimise_placement(b, GAINS, criterion="rms", bounds=(0.1, 0.25), grid=16,
                                 **options)
    assert best.figures["stable"] and best.value <= best.grid_value
    assert best.bracket[0] <= best.position <= best.bracket[1]
    assert best.position not in np.linspace(0.1, 0.25, 16)
    tuned = cv.optimise_placement(b, GAINS, criterion="rms", bounds=(0.1, 0.25), grid=16,
                                  vary_gains=True, **options)
    assert tuned.value <= best.value + 1e-12 and tuned.figures["stable"]
    json.dumps(tuned.to_dict())


def test_bad_input_names_parameter_value_and_rule():
    b = beam(3)
    with pytest.raises(ResvibError, match=r"at = 0\.6.*0 < x <= L = 0\.504"):
        impulse.impulse_response(b, GAINS, 0.6)
    with pytest.raises(ResvibError, match=r"at = 0\.0.*support where y is fixed"):
        impulse.impulse_response(b, GAINS, 0.0)
    with pytest.raises(ResvibError, match=r"positions\[1\] = -0\.1"):
        cv.placement_sweep(b, GAINS, [0.1, -0.1])
    with pytest.raises(ResvibError, match="at = nan"):
        impulse.impulse_response(b, GAINS, float("nan"))
    with pytest.raises(ResvibError, match="gains"):
        impulse.impulse_response(b, (1, 2), 0.1)
    with pytest.raises(ResvibError, match="method = 'rk4'"):
        impulse.impulse_response(b, GAINS, 0.1, method="rk4")
    with pytest.raises(ResvibError, match="load = 'nearest'"):
        impulse.impulse_response(b, GAINS, 0.1, load="nearest")
    with pytest.raises(ResvibError, match="dt = 0"):
        impulse.impulse_response(b, GAINS, 0.1, dt=0)
    with pytest.raises(ResvibError, match="gamma = -0.1"):
        impulse.impulse_response(b, GAINS, 0.1, gamma=-0.1)
    with pytest.raises(ResvibError, match="t_end = 0.02"):
        impulse.impulse_response(b, GAINS, 0.1, t_end=0.02)
    with pytest.raises(ResvibError, match="band = 1.5"):
        impulse.impulse_response(b, GAINS, 0.1, band=1.5)
    with pytest.raises(ResvibError, match=r"modes = 7: must be None \(all\) or 1 \.\.\. 6"):
        impulse.impulse_response(b, GAINS, 0.1, modes=7)
    with pytest.raises(ResvibError, match="damping_ratio = -1"):
        impulse.impulse_response(b, GAINS, 0.1, damping_ratio=-1)
    with pytest.raises(ResvibError, match="range = '0.1:0.5'"):
        parse_grid("0.1:0.5", "range")
    with pytest.raises(ResvibError, match=r"bounds = \(0\.3, 0\.2\)"):
        cv.optimise_placement(b, GAINS, bounds=(0.3, 0.2))
    with pytest.raises(ResvibError, match="end_support = 'pinned'"):
        impulse.beam_plant(beam(3, end_support="pinned"))
    with pytest.raises(TypeError):
        impulse.impulse_response(b, GAINS, 0.1, dtt=0.01)
    assert parse_grid("0.001:0.504:504")[[0, 196, -1]].tolist() == pytest.approx(
        [0.001, 0.197, 0.504])


# ----------------------------------------------------------- reproductions
def test_reproductions_run_and_draw(tmp_path):
    reps = {rid: golden.reproduction(rid) for rid in ("table-2.7", "table-2.8", "figure-2.25",
                                                "lc-sweep")}
    cells = {(c.row, c.column): c for c in reps["lc-sweep"].cells}
    optimum = cells[("optimum (t_s criterion)", "L_c (mm)")]
    assert optimum.published == 197 and optimum.thesis_reading == 197
    assert optimum.computed is None  # no stable position without damping
    grid = cells[("optimum (t_s criterion)", "t_s (s, on the 20 ms grid)")]
    assert grid.reading_matches
    table = reps["table-2.7"]
    assert len(table.cells) == 12
    assert sum(c.reading_matches is True for c in table.cells) >= 1
    assert all(c.computed is None for c in table.cells if c.column == "t_s (s)")
    assert any("not asymptotically stable" in n for n in table.notes)
    for rid in ("figure-2.25", "lc-sweep"):
        for name, draw in reps[rid].figures.items():
            draw(tmp_path / name)
            assert (tmp_path / name).stat().st_size > 1000
