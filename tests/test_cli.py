"""The resvib command line: JSON schemas, errors, no partial output."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from resvib.cli import main
from resvib.io import load_system

THESIS_TOML = """[chain]
masses  = [1, 1, 1, 1]
dampers = [1.5, 1.2, 0.8, 0.8]
springs = [600, 400, 200, 200]
"""


def run(capsys, *args):
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


def test_modes_json_schema_and_values(capsys, tmp_path):
    path = tmp_path / "chain.toml"
    path.write_text(THESIS_TOML)
    status, out, _ = run(capsys, "modes", str(path), "--json")
    assert status == 0
    data = json.loads(out)
    assert list(data) == ["inputs", "natural_frequencies_hz", "damping_ratios",
                          "damped_frequencies_hz", "half_periods"]
    assert data["inputs"] == {"command": "modes", "model": str(path)}
    np.testing.assert_allclose(data["natural_frequencies_hz"], [1.042, 2.738, 3.899, 5.652],
                               rtol=1e-3)
    np.testing.assert_allclose(data["half_periods"],
                               0.5 / np.array(data["damped_frequencies_hz"]))


def test_modes_table_for_builtin(capsys):
    status, out, _ = run(capsys, "modes", "thesis-chain")
    assert status == 0 and "1.04203" in out and "5.65208" in out


def test_tf_json_is_monic_and_matches_library(capsys):
    status, out, _ = run(capsys, "tf", "thesis-chain", "--pid", "0.5,3,0.2", "--json")
    data = json.loads(out)
    assert status == 0 and data["den"][0] == 1.0 and len(data["den"]) == 10

    num, den = load_system("thesis-chain").closed_loop(
        (0.5, 3, 0.2))
    np.testing.assert_allclose(data["num"], num)
    status, out, _ = run(capsys, "tf", "thesis-chain", "--json")
    data = json.loads(out)
    assert data["num"] == pytest.approx([0.768, 640, 176000, 1.6e7])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["modes", "missing.toml"], "MODEL = 'missing.toml': no such file"),
        (["tf", "thesis-chain", "--pid", "1,2"], "--pid = '1,2'"),
        (["tf", "thesis-chain", "--pid", "1,2,3", "--feedback", "1,1"], "has 2 weights"),
        (["reproduce", "table-9.9"], "ID = 'table-9.9': unknown"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_errors_are_one_line_and_exit_2(capsys, args, message):
    status, out, err = run(capsys, *args)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err and err.startswith("resvib: error: ")


def test_bad_model_file_errors(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(THESIS_TOML.replace("springs", "sprigns"))
    status, _, err = run(capsys, "modes", str(bad))
    assert status == 2 and "unknown key 'sprigns'" in err and str(bad) in err
    bad.write_text("[chain\nmasses = [1]")
    status, _, err = run(capsys, "modes", str(bad))
    assert status == 2 and "malformed TOML" in err
    bad.write_text(THESIS_TOML.replace("[1, 1, 1, 1]", "[1, 0, 1, 1]"))
    status, _, err = run(capsys, "modes", str(bad))
    assert status == 2 and "masses[1] = 0" in err


def test_reproduce_json_and_report(capsys, tmp_path):
    status, out, _ = run(capsys, "reproduce", "eq-2.41", "--json")
    data = json.loads(out)
    assert status == 0 and data["inputs"]["id"] == "eq-2.41" and "id" not in data
    assert set(data["cells"][0]) >= {"row", "column", "published", "computed", "deviation"}
    assert all(c["deviation"] == 0 for c in data["cells"] if c["published"])
    # `make run` (CI) reproduces everything; here two results and their files
    for identifier in ("section-2.3", "figure-2.4"):
        status, out, _ = run(capsys, "reproduce", identifier, "--out", str(tmp_path / "report"))
        assert status == 0
    files = {p.name for p in (tmp_path / "report").iterdir()}
    assert {"README.md", "section-2.3.md", "section-2.3.csv", "figure-2.4.json",
            "figure-2.4.png"} <= files


def test_reproduce_error_writes_nothing(capsys, tmp_path):
    status, _, _ = run(capsys, "reproduce", "nope", "--out", str(tmp_path / "r"))
    assert status == 2 and not (tmp_path / "r").exists()


def test_console_script_help():
    for command in ([], ["modes"], ["tf"], ["reproduce"]):
        result = subprocess.run([sys.executable, "-m", "resvib.cli", *command, "--help"],
                                capture_output=True, text=True, check=True)
        assert "usage: resvib" in result.stdout


def test_step_command(capsys):
    status, out, _ = run(capsys, "step", "thesis-chain", "--pid", "0.5,3,0.2", "--json")
    data = json.loads(out)
    assert status == 0 and list(data)[:14] == [
        "inputs", "RiseTime", "SettlingTime", "SettlingMin", "SettlingMax", "Overshoot",
        "Undershoot", "Peak", "PeakTime", "SteadyStateValue", "steady_state_error", "rms",
        "stable", "poles"]
    assert data["inputs"]["pid"] == [0.5, 3.0, 0.2]
    assert data["stable"] and 1.0 < data["SettlingTime"] < 2.5
    status, out, _ = run(capsys, "step", "thesis-chain", "--pid", "0.5,3,5", "--method",
                         "newmark", "--json")
    data = json.loads(out)
    assert data["stable"] is False and data["SettlingTime"] is None
    assert data["spectral_radius"] > 1
    # `tune thesis-chain --json` (10 s of CPU) runs once, in tests/test_readme.py's JSON
    # table, which checks these keys in order


def test_link_commands(capsys):
    status, out, _ = run(capsys, "move", "thesis-steel-link", "--angle", "90", "--profile",
                         "[*,0,2t1h,2]", "--json")
    data = json.loads(out)
    assert status == 0 and data["omega_max"] == pytest.approx(np.pi / 2 / (2 - 0.5 * 2))
    assert data["timing_frequency_hz"] == pytest.approx(3.1666, abs=1e-3)
    status, out, _ = run(capsys, "move", "composite-0-90", "--angle", "90", "--profile",
                         "[*,0,2t1h,2]", "--timing-frequency", "3.2386", "--json")
    assert json.loads(out)["t_dec"] == pytest.approx(1 / 3.2386)
    status, out, _ = run(capsys, "control", "thesis-steel-link", "--pid", "0.5", "--angle", "90",
                         "--profile", "[*,0,t1h,1]", "--json")
    data = json.loads(out)
    assert status == 0 and data["stability"]["stable"] and data["rms_on"] < data["rms_off"]
    status, out, _ = run(capsys, "laminate", "composite-0-90", "--json")
    assert status == 0 and json.loads(out)["thickness"] == pytest.approx(0.002)
    status, out, _ = run(capsys, "calibrate", "thesis-cantilever", "--parameter",
                         "youngs_modulus", "--frequency", "2.6", "--json")
    data = json.loads(out)
    assert data["frequency_hz"] == pytest.approx(2.6, rel=1e-8)
    assert data["value"] == pytest.approx(68e9 * (2.6 / 2.50743) ** 2, rel=1e-3)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["move", "thesis-steel-link", "--profile", "[*,0,t1h,1]"], "give --angle DEG"),
        (["move", "thesis-chain", "--profile", "[*,0,t1h,1]"], "--distance: required"),
        (["control", "thesis-chain", "--pid", "1", "--angle", "9", "--profile", "[*,0,t1h,1]"],
         "control needs a [link] model"),
        (["calibrate", "thesis-cantilever", "--parameter", "colour", "--frequency", "2"],
         "parameter = 'colour'"),
    ],
)
def test_link_command_errors(capsys, args, message):
    status, _, err = run(capsys, *args)
    assert status == 2 and message in err and err.count("\n") == 1


def test_impulse_and_place_commands(capsys, tmp_path):
    status, out, _ = run(capsys, "impulse", "thesis-cantilever", "--pid", "8,0.5,0.5", "--at",
                         "0.168", "--json")
    data = json.loads(out)
    assert status == 0 and set(data) == {"inputs", "SettlingTime", "rms", "peak_displacement",
                                         "stable", "spectral_radius"}
    # the physical (gamma = 0) 50 Hz loop is unstable, so it never settles
    assert data["stable"] is False and data["SettlingTime"] is None
    status, out, _ = run(capsys, "impulse", "thesis-cantilever", "--pid", "8,0.5,0.5", "--at",
                         "0.168", "--gamma", "0.0185", "--load", "node", "--json")
    data = json.loads(out)
    assert data["stable"] and data["SettlingTime"] == pytest.approx(0.985, abs=0.03)
    beam = tmp_path / "beam.toml"
    beam.write_text((Path(__file__).parent.parent / "resvib" / "models" /
                     "thesis_cantilever.toml").read_text().replace("elements = 3",
                                                                    "elements = 84"))
    csv_file = tmp_path / "place.csv"
    status, out, _ = run(capsys, "place", str(beam), "--pid", "8,0.5,0.5", "--range",
                         "0.150:0.240:16", "--gamma", "0.0185", "--load", "node", "--json",
                         "--csv", str(csv_file))
    assert status == 0 and len(csv_file.read_text().splitlines()) == 17
    status, _, err = run(capsys, "impulse", "thesis-chain", "--pid", "1,1,1", "--at", "0.1")
    assert status == 2 and "needs a [beam] model" in err


def _subcommands():
    import argparse

    from resvib.cli import build_parser

    parser = build_parser()
    (choices,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return sorted(choices.choices.items())


@pytest.mark.parametrize(("name", "command"), _subcommands(), ids=lambda v: str(v)[:12])
def test_every_option_has_help_without_markup(name, command):
    """The CLI's rules as reflection: each option and argument explains itself, MODEL is
    documented where it is taken, and help text is plain (no reStructuredText)."""
    for action in command._actions:
        if action.dest == "help":
            continue
        assert action.help and action.help.strip(), f"{name} {action.option_strings or action.dest}"
    text = command.format_help()
    for markup in ("``", ":func:", ":class:", ":mod:", ":math:"):
        assert markup not in text, (name, markup)
    assert not re.search(r"^\s*\.\. \w+::", text, re.M), name  # a directive
    if any(a.metavar == "MODEL" for a in command._actions):
        assert "built-in model" in text


def test_a_force_moved_by_a_profile_is_reported_as_a_force(capsys, tmp_path):
    """A beam's force input is not a distance: its final value in N, its peak rate in N/s,
    in the text, the JSON and the sweep's CSV header (from LinearModel.input_units)."""
    from resvib import design

    beam = load_system("thesis-cantilever")
    assert beam.linear_model().input_units == ("N",)
    assert load_system("thesis-chain").linear_model().input_unit("z") == "m"
    move = ("move", "thesis-cantilever", "--input", "F_tip", "--distance", "2", "--profile",
            "[*,0,t1h,2]")
    status, out, _ = run(capsys, *move)
    assert status == 0 and re.search(r"^  force +2 N$", out, re.M)
    assert re.search(r"^  rate_max +\S+ N/s$", out, re.M)
    assert "distance" not in out and "v_max" not in out
    status, out, _ = run(capsys, *move, "--json")
    data = json.loads(out)
    assert data["travel"] == 2.0 and data["input_unit"] == "N"
    assert data["rate_max"] == pytest.approx(design.move(beam, 2.0, "[*,0,t1h,2]",
                                                         input="F_tip").profile.v_max)
    assert "distance" not in data and "v_max" not in data
    path = tmp_path / "sweep.csv"
    status, _, _ = run(capsys, "sweep", "thesis-cantilever", "--input", "F_tip", "--distance",
                       "1", "--profile", "[*,0,T,2]", "--vary", "t_dec=0.5t1h:2t1h:3", "--csv",
                       str(path))
    assert status == 0
    assert path.read_text().splitlines()[0] == ("t_dec_s,v_max_N_s,rms_displacement_m,"
                                                "rms_acceleration_m_s2")


def test_every_list_result_is_an_object_with_results(capsys):
    for args, entry in ((("models",), {"name", "kind", "file", "description"}),
                        (("reproduce", "list"), {"id", "title"})):
        status, out, _ = run(capsys, *args, "--json")
        data = json.loads(out)
        assert status == 0 and list(data) == ["inputs", "results"]
        assert data["inputs"]["command"] == args[0] and set(data["results"][0]) == entry


@pytest.mark.parametrize(("name", "command"), _subcommands(), ids=lambda v: str(v)[:12])
def test_every_default_is_stated_in_the_help(name, command):
    """An option with a default says it in its --help (impulse's 0.02 s control period)."""
    import argparse

    for action in command._actions:
        default = action.default
        if (default in (None, False, argparse.SUPPRESS) or not action.option_strings
                or action.dest in ("help", "option_names")):
            continue
        text = f"{default:g}" if isinstance(default, float) else str(default)
        assert text in (action.help or ""), (name, action.option_strings, default)


def test_impulse_help_states_the_control_period(capsys):
    from resvib.cli import build_parser

    text = build_parser()._subparsers._group_actions[0].choices["impulse"].format_help()
    assert "control period" in text and "(0.02" in " ".join(text.split())
