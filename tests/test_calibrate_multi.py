"""Calibrating a model to its machine (issue 19 item 5): several parameters, addressed as
keys of the model file, against several measured frequencies (damped or undamped) and mode
shapes by MAC, by bounded least squares, with the conditioning of the fit.

Truths: a chain whose springs are recovered from its own modes; the thesis robot's three
joint stiffnesses against its one measured F1d (9.03 Hz), which must say it is
underdetermined (rank 1 of 3); the composite [0/90] link against Table 3.2, whose one
modulus reproduces the thesis reproduction's own calibration.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from resvib import Chain
from resvib.calibrate import ModeTarget, calibrate_model, mac
from resvib.cli import main
from resvib.errors import ResvibError
from resvib.io import (
    get_key,
    key_table_name,
    read_document,
    set_key,
    system_from_table,
    system_table,
)
from resvib.thesis import published_link, published_robot
from resvib.thesis.composite_results import composite_link

CHAIN = {"chain": {"masses": [1, 1, 1, 1], "dampers": [1.5, 1.2, 0.8, 0.8],
                   "springs": [600, 400, 200, 200]}}


def _chain_builder(document):
    def build(values):
        trial = copy.deepcopy(document)
        for key, value in values.items():
            set_key(trial, key, value, "chain")
        return system_from_table("chain", trial["chain"], "chain.toml").linear_model()
    return build


def test_keys_address_arrays_of_tables_and_name_the_file_table():
    label, document = read_document("thesis-robot")
    assert get_key(document, "frame.joints[1].stiffness") == 28000.0
    set_key(document, "joints[1].stiffness", 3e4, "frame")
    assert document["frame"]["joints"][1]["stiffness"] == 3e4
    assert document["frame"]["joints"][0]["stiffness"] == 28000.0
    assert key_table_name("frame.joints[1].stiffness") == "[frame.joints #2] stiffness"
    assert key_table_name("link.laminate.ply.E1") == "[link.laminate.ply] E1"
    for key, message in (("frame.joints[7].stiffness", "joints has 3 entries"),
                         ("frame.colour", "has no key 'frame.colour'"),
                         ("frame.name", "not a positive number"),
                         ("frame.joints[x].stiffness", "must be dotted keys")):
        with pytest.raises(ResvibError, match=message.replace("[", r"\[")):
            get_key(document, key)
    chain = copy.deepcopy(CHAIN)
    set_key(chain, "springs[2]", 250.0, "chain")
    assert chain["chain"]["springs"] == [600, 400, 250.0, 200]


def test_a_chain_springs_are_recovered_from_its_modes():
    """Four springs from four measured frequencies and two mode shapes: determined (rank
    4), recovered to the precision of the frequencies."""
    truth = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [650, 380, 230, 190]).linear_model()
    modes = truth.modes()
    targets = [ModeTarget(j + 1, float(modes.natural_frequencies_hz[j])) for j in range(4)]
    targets[0] = ModeTarget(1, float(modes.natural_frequencies_hz[0]),
                            shape=tuple(-3.0 * modes.mode_shapes[:, 0]))
    targets[1] = ModeTarget(2, float(modes.damped_frequencies_hz[1]), damped=True,
                            shape=tuple(modes.mode_shapes[:, 1]))
    keys = [f"springs[{i}]" for i in range(4)]
    result = calibrate_model(_chain_builder(CHAIN),
                             {k: get_key(CHAIN, k, "chain") for k in keys}, targets)
    assert result.determined and result.rank == 4
    np.testing.assert_allclose(result.values, [650, 380, 230, 190], rtol=1e-7)
    np.testing.assert_allclose(result.macs[:2], 1.0, atol=1e-12)
    assert np.all(np.abs(result.residuals) < 1e-10)
    assert "rank 4 of 4" in str(result) and "UNDERDETERMINED" not in str(result)


def test_two_springs_against_one_frequency_are_underdetermined():
    keys = ["springs[0]", "springs[1]"]
    result = calibrate_model(_chain_builder(CHAIN),
                             {k: get_key(CHAIN, k, "chain") for k in keys},
                             [ModeTarget(1, 1.1)])
    assert result.rank == 1 and not result.determined and math.isinf(result.condition)
    assert result.frequencies_hz[0] == pytest.approx(1.1, rel=1e-9)
    (combination,) = result.undetermined()
    assert set(combination) == set(keys)
    assert "UNDERDETERMINED: the data fix 1 combination(s) of the 2" in str(result)


def test_a_damped_target_is_the_damped_frequency():
    keys = ["springs[3]"]
    damped = calibrate_model(_chain_builder(CHAIN), {keys[0]: 200.0},
                             [ModeTarget(1, 1.05, damped=True)])
    undamped = calibrate_model(_chain_builder(CHAIN), {keys[0]: 200.0}, [ModeTarget(1, 1.05)])
    model = _chain_builder(CHAIN)({keys[0]: float(damped.values[0])})
    assert model.modes().damped_frequencies_hz[0] == pytest.approx(1.05, rel=1e-10)
    assert damped.values[0] > undamped.values[0]  # f_d < f_n: a stiffer spring


def test_bounds_hold_and_are_reported():
    result = calibrate_model(_chain_builder(CHAIN), {"springs[3]": 200.0},
                             [ModeTarget(1, 1.3)], {"springs[3]": (150.0, 210.0)})
    assert result.values[0] == pytest.approx(210.0) and result.at_bounds == ("springs[3]",)
    assert "at a bound" in str(result) and "cannot match every target" in str(result)
    with pytest.raises(ResvibError, match="must hold its start"):
        calibrate_model(_chain_builder(CHAIN), {"springs[3]": 200.0}, [ModeTarget(1, 1.3)],
                        {"springs[3]": (250.0, 300.0)})


def test_mac_is_scale_and_sign_free():
    assert mac([1, 2, 3], [-2, -4, -6]) == pytest.approx(1.0)
    assert mac([1, 0], [0, 1]) == 0.0


@pytest.fixture(scope="module")
def robot_fit():
    label, document = read_document("thesis-robot")
    kind, _ = system_table(document, label)
    stop = np.radians(published_robot.STOP_DEG)
    keys = [f"frame.joints[{j}].stiffness" for j in range(3)]

    def build(values):
        trial = copy.deepcopy(document)
        for key, value in values.items():
            set_key(trial, key, value)
        return system_from_table(kind, trial[kind], label).linear_model(stop)

    target = ModeTarget(1, published_robot.TABLE_4_4_F1[0], damped=True)
    return build, calibrate_model(build, {k: get_key(document, k) for k in keys}, [target])


def test_the_robot_joints_against_its_measured_f1d_are_underdetermined(robot_fit):
    build, result = robot_fit
    assert result.rank == 1 and len(result.parameters) == 3 and not result.determined
    assert result.frequencies_hz[0] == pytest.approx(9.03, rel=1e-9)
    model = build(dict(zip(result.parameters, result.values.tolist(), strict=True)))
    assert model.modes(1).damped_frequencies_hz[0] == pytest.approx(9.03, rel=1e-9)
    # at the stop pose f1 does not involve joint 1 at all: its sensitivity is zero
    jacobian_row = result.singular_values[0] * result.directions[0]
    assert abs(jacobian_row[0]) < 1e-6 < abs(jacobian_row[1])
    text = str(result)
    assert "rank 1 of 3" in text and "UNDERDETERMINED" in text


def _composite(layup: str):
    model = "composite-0-90" if layup == "0/90" else "composite-45-45"
    label, document = read_document(model)
    document["link"].pop("calibrate_frequency")

    def build(values):
        trial = copy.deepcopy(document)
        for key, value in values.items():
            set_key(trial, key, value)
        return system_from_table("link", trial["link"], label).bending_model()

    def link(values):
        trial = copy.deepcopy(document)
        for key, value in values.items():
            set_key(trial, key, value)
        return system_from_table("link", trial["link"], label)

    return document, build, link


@pytest.mark.parametrize(("layup", "key"), [("0/90", "link.laminate.ply.E1"),
                                            ("45/-45", "link.laminate.ply.G12")])
def test_one_ply_modulus_reproduces_the_thesis_calibration(layup, key):
    """The ply modulus that carries the bending (E1 of [0/90], G12 of [45/-45]) against
    the measured f1 of Table 3.2 gives the link the thesis reproduction's calibrated
    effective modulus (the same bending stiffness)."""
    document, build, link = _composite(layup)
    f1 = published_link.TABLE_3_2[layup][1][1]
    result = calibrate_model(build, {key: get_key(document, key)}, [ModeTarget(1, f1)])
    assert result.determined and abs(result.residuals[0]) < 1e-10
    fitted = link({key: float(result.values[0])})
    assert fitted.youngs_modulus == pytest.approx(
        composite_link(layup, "experiment").youngs_modulus, rel=1e-8)


def test_a_modulus_the_frequency_hardly_sees_is_undetermined():
    """E1 of the [45/-45] plies barely moves its bending stiffness (d f/f per d E1/E1 is
    4e-4): against f1 it is not determined (rank 0 of 1), and the fit says so."""
    document, build, _ = _composite("45/-45")
    key = "link.laminate.ply.E1"
    result = calibrate_model(build, {key: get_key(document, key)},
                             [ModeTarget(1, published_link.TABLE_3_2["45/-45"][1][1])])
    assert result.rank == 0 and result.singular_values[0] < 1e-3
    assert "UNDERDETERMINED" in str(result)


def test_two_ply_moduli_against_the_in_plane_modes_are_not_told_apart():
    """E1 and E2 against the measured in-plane f1 and f3 of [0/90]: both move the bending
    stiffness alone, so the data fix one combination (rank 1 of 2), and no modulus gives
    the measured f3/f1 (the beam model's ratio differs by about 3.5 %)."""
    document, build, _ = _composite("0/90")
    exp = published_link.TABLE_3_2["0/90"]
    keys = ["link.laminate.ply.E1", "link.laminate.ply.E2"]
    targets = [ModeTarget(1, exp[1][1]), ModeTarget(2, exp[3][1])]
    result = calibrate_model(build, {k: get_key(document, k) for k in keys}, targets)
    assert result.rank == 1 and not result.determined
    assert 0.01 < np.max(np.abs(result.residuals)) < 0.03


def test_the_cli_keeps_one_parameter_and_fits_several(capsys):
    assert main(["calibrate", "thesis-cantilever", "--parameter", "youngs_modulus",
                 "--frequency", "2.6", "--json"]) == 0
    old = json.loads(capsys.readouterr().out)
    assert old["inputs"] == {"command": "calibrate", "model": "thesis-cantilever",
                             "parameter": "youngs_modulus", "frequency_hz": 2.6, "mode": 1}
    assert main(["calibrate", "thesis-chain", "--parameter", "chain.springs[0]=100:1000",
                 "--parameter", "springs[3]", "--frequency", "1.0d", "--frequency",
                 "4:5.5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["inputs"]["parameter"] == ["chain.springs[0]=100:1000", "springs[3]"]
    assert [t["mode"] for t in data["targets"]] == [1, 4]
    assert data["targets"][0]["damped"] and not data["targets"][1]["damped"]
    assert data["parameters"][0]["lower"] == 100.0 and data["rank"] == 2
    assert max(abs(t["residual"]) for t in data["targets"]) < 1e-9
