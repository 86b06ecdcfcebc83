"""Reliability at the edges (issue 12): the bad-input catalogue, files that are never lost
or half-written, signals, full disks, bounded memory and fuzzed inputs.

Every catalogue case runs the CLI in a fresh folder and asserts exit status 2, one stderr
line starting ``resvib: error:``, no traceback, nothing on stdout, and no new or changed
file (a snapshot of the folder before and after).
"""

from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from resvib.cli import main
from resvib.errors import ResvibError
from resvib.files import Outputs, check_file, check_folder
from resvib.io import SCHEMAS, parse_system
from resvib.notation import profile_from_notation

CHAIN = ("[chain]\nmasses = [1, 1, 1, 1]\ndampers = [1.5, 1.2, 0.8, 0.8]\n"
         "springs = [600, 400, 200, 200]\n")
FRAME = """[frame]
nodes = { G = [0, 0, 0], O = [0, 0, 0], A = [0, 0, 0.5] }
[[frame.sections]]
name = "s"
youngs_modulus = 210e9
shear_modulus = 80e9
density = 7850
shape = "tube"
dimensions = [0.02, 0.015]
[[frame.members]]
from = "O"
to = "A"
section = "s"
elements = 4
[[frame.supports]]
node = "G"
[[frame.joints]]
base = "G"
moving = "O"
axis = [0, 0, 1]
stiffness = 1e4
"""

MODAL = """[modal]
input = "axis"
input_unit = "m"
outputs = ["accel_x"]
output_units = ["m/s^2"]
[[modal.modes]]
frequency = 12.0
damping = 0.02
gains = [0.9]
[[modal.modes]]
frequency = 40.0
damping = 0.03
gains = [-0.1]
"""
FREE_DECAY = MODAL.replace("gains = [0.9]\n", "").replace("gains = [-0.1]\n", "")

#: model files of the catalogue: name -> text
FILES = {
    "good.toml": CHAIN,
    "unknown_table.toml": CHAIN + "[other]\nx = 1\n",
    "unknown_key.toml": CHAIN.replace("springs", "colour = 1\nsprings"),
    "malformed.toml": "[chain\nmasses = [1]\n",
    "string_mass.toml": CHAIN.replace("masses = [1, 1, 1, 1]", 'masses = ["1", 1, 1, 1]'),
    "bool_mass.toml": CHAIN.replace("masses = [1, 1, 1, 1]", "masses = [true, 1, 1, 1]"),
    "negative_mass.toml": CHAIN.replace("masses = [1, 1, 1, 1]", "masses = [-1, 1, 1, 1]"),
    "nan_mass.toml": CHAIN.replace("masses = [1, 1, 1, 1]", "masses = [nan, 1, 1, 1]"),
    "lengths.toml": CHAIN.replace("masses = [1, 1, 1, 1]", "masses = [1, 1, 1]"),
    "huge_int.toml": CHAIN.replace("masses = [1, 1, 1, 1]", f"masses = [{'9' * 400}, 1, 1, 1]"),
    "nested.toml": "[chain]\nname = " + "[" * 3000 + "]" * 3000 + "\n",
    "two_systems.toml": CHAIN + "[beam]\nlength = 1\n",
    "bad_axial.toml": "[link]\nlength = 0.5\nwidth = 0.02\nthickness = 0.003\ndensity = 7800\n"
                      "youngs_modulus = 2e11\nelements = 10\naxial = \"false\"\n",
    "beam_missing.toml": "[beam]\nyoungs_modulus = 68e9\ndensity = 2800\nlength = 0.5\n",
    "frame_parallel.toml": FRAME.replace('elements = 4', 'elements = 4\norientation = [0, 0, 2]'),
    "frame_zero_axis.toml": FRAME.replace("axis = [0, 0, 1]", "axis = [0, 0, 0]"),
    "frame_joint_apart.toml": FRAME.replace("O = [0, 0, 0]", "O = [0, 0, 0.1]"),
    "frame_no_support.toml": FRAME.replace('[[frame.supports]]\nnode = "G"\n', ""),
    "frame_coincident.toml": FRAME.replace("A = [0, 0, 0.5]", "A = [0, 0, 0]"),
    "frame_section.toml": FRAME.replace('section = "s"', 'section = "t"'),
    "frame_dims.toml": FRAME.replace("dimensions = [0.02, 0.015]", "dimensions = [0.02]"),
    "frame_elements.toml": FRAME.replace("elements = 4", "elements = 2.5"),
    "frame_from.toml": FRAME.replace('from = "O"', 'from = "Q"'),
    "frame_to.toml": FRAME.replace('to = "A"', 'to = "Q"'),
    "frame_wall.toml": FRAME.replace("dimensions = [0.02, 0.015]", "dimensions = [-0.02, 0.015]"),
    "modal.toml": MODAL,
    "decay.toml": FREE_DECAY,
    "modal_f0.toml": MODAL.replace("frequency = 40.0", "frequency = 0.0"),
    "modal_finf.toml": MODAL.replace("frequency = 40.0", "frequency = inf"),
    "modal_zeta.toml": MODAL.replace("damping = 0.03", "damping = 1.0"),
    "modal_zneg.toml": MODAL.replace("damping = 0.03", "damping = -0.01"),
    "modal_gains.toml": MODAL.replace("gains = [-0.1]", "gains = [-0.1, 0.2]"),
    "modal_some.toml": MODAL.replace("gains = [-0.1]\n", ""),
    "modal_unit.toml": MODAL.replace('output_units = ["m/s^2"]', 'output_units = ["furlong"]'),
    "modal_force_unit.toml": MODAL.replace('output_units = ["m/s^2"]', 'output_units = ["N"]'),
    "modal_units_count.toml": MODAL.replace('output_units = ["m/s^2"]',
                                            'output_units = ["m/s^2", "m"]'),
    "modal_input.toml": MODAL.replace('input = "axis"', 'input = "belt"'),
    "modal_input_unit.toml": MODAL.replace('input_unit = "m"', 'input_unit = "N"'),
    "modal_no_unit.toml": MODAL.replace('input_unit = "m"\n', ""),
    "modal_key.toml": MODAL.replace("damping = 0.02", "damping = 0.02\nq = 3"),
    "modal_no_modes.toml": MODAL.split("[[modal.modes]]")[0] + "modes = []\n",
    # recordings (resvib residual)
    "rec.csv": "time [s],a [m/s^2]\n" + "".join(f"{k / 100},{k % 3}\n" for k in range(200)),
    "rec_nounit.csv": "time [s],a\n0,1\n0.1,2\n0.2,3\n",
    "rec_nan.csv": "time [s],a [m]\n0,1\n0.1,nan\n0.2,1\n",
    "rec_back.csv": "time [s],a [m]\n0,1\n0.2,1\n0.1,1\n",
    "rec_short.csv": "time [s],a [m],b [m]\n0,1,1\n0.1,1\n",
    "rec_gap.csv": "time [s],a [m]\n" + "".join(f"{k / 100},1\n" for k in range(50)
                                                if k not in (20, 21)),
    "rec_empty.csv": "",
    "rec_klipper.csv": "##drops=0\n#time,accel_x,accel_y,accel_z\n1.000000,1,2,3\n"
                       "1.000313,1,2,3\n1.000625,1,2,3\n",
}

M = "thesis-chain"
P = "[*,0,2t1h,2]"
MOVE = ("move", M, "--distance", "0.05", "--profile")
SWEEP = ("sweep", M, "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary")

#: (arguments, a fragment of the one-line message)
CATALOGUE = [
    # model files
    (("modes", "unknown_table.toml"), "unknown table or key 'other'"),
    (("modes", "unknown_key.toml"), "unknown key 'colour' in [chain]"),
    (("modes", "malformed.toml"), "malformed TOML"),
    (("modes", "string_mass.toml"), "masses = ['1', 1, 1, 1]: must be a list of numbers"),
    (("modes", "bool_mass.toml"), "masses = [True, 1, 1, 1]: must be a list of numbers"),
    (("modes", "negative_mass.toml"), "negative_mass.toml: [chain] masses[0] = -1"),
    (("modes", "nan_mass.toml"), "must be finite"),
    (("modes", "lengths.toml"), "must have the same length"),
    (("modes", "huge_int.toml"), "is too large"),
    (("modes", "nested.toml"), "nested too deeply"),
    (("modes", "two_systems.toml"), "exactly one system table"),
    (("modes", "bad_axial.toml"), "axial = 'false': must be true or false"),
    (("modes", "beam_missing.toml"), "is missing the key 'width'"),
    (("modes", "frame_parallel.toml"), "is parallel to member"),
    (("modes", "frame_zero_axis.toml"), "must be a non-zero vector"),
    (("modes", "frame_joint_apart.toml"), "two different nodes at the same point"),
    (("modes", "frame_no_support.toml"), "no supports"),
    (("modes", "frame_coincident.toml"), "the end nodes coincide"),
    (("modes", "frame_section.toml"), "section = 't': no such section"),
    (("modes", "frame_dims.toml"), "a tube needs 2 numbers"),
    (("modes", "frame_elements.toml"), "elements = 2.5: must be a whole number"),
    (("modes", "nosuch-model"), "no such file, and not a built-in model"),
    (("modes", "."), "no such file"),
    # profiles
    ((*MOVE, "[1,2]"), "must have 4 entries"),
    ((*MOVE, "[*,*,1,2]"), "at most one entry may be '*'"),
    ((*MOVE, "[1,1,1,2]"), "must equal t_acc + t_con + t_dec"),
    ((*MOVE, "[*,0,-1,2]"), "must not be negative"),
    ((*MOVE, "[*,0,2t9h,2]"), "refers to t9h"),
    ((*MOVE, "[*,0,abc,2]"), "cannot be read"),
    ((*MOVE, ""), "must have 4 entries"),
    ((*MOVE, "[*,0,1e400,2]"), "must be finite"),
    ((*MOVE, "[*,0,2,2]"), "t_acc = 0.0: must be positive"),
    # options that do not apply, or values out of range
    ((*MOVE, P, "--gamma", "0.1"), "--gamma: only for --method newmark"),
    ((*MOVE, P, "--method", "newmark", "--gamma", "-0.1"), "--gamma = -0.1: must be in [0, 1]"),
    ((*MOVE, P, "--method", "newmark", "--dt", "0"), "--dt = 0.0: must be positive"),
    ((*MOVE, P, "--method", "newmark", "--dt", "-1e-3"), "--dt = -0.001: must be positive"),
    ((*MOVE, P, "--method", "newmark", "--dt", "nan"), "--dt = nan: must be finite"),
    ((*MOVE, P, "--dt", "0.01"), "--dt: the exact method needs no step"),
    ((*MOVE, P, "--residual", "0"), "--residual = 0.0: must be positive"),
    ((*MOVE, P, "--method", "rk4", "--dt", "0.15"), "outside RK4's stability region"),
    ((*MOVE, P, "--method", "heun"), "invalid choice: 'heun'"),
    (("move", M, "--distance", "nan", "--profile", P), "--distance = nan: must be finite"),
    (("move", M, "--distance", "1e308", "--profile", P), "is too large"),
    (("move", M, "--angle", "30", "--profile", P), "--angle: only for rotating links"),
    (("move", M, "--profile", P), "--distance: required"),
    (("move", "thesis-steel-link", "--distance", "1", "--profile", P),
     "--distance: 'thesis-steel-link' is a rotating link"),
    (("move", "thesis-steel-link", "--angle", "1e308", "--profile", P), "is too large"),
    (("move", "thesis-cantilever", "--distance", "1", "--profile", P),
     "is a beam driven by forces"),
    (("move", M, "--distance", "0.05", "--to", "1,2,3", "--profile", P),
     "--to: only for [frame] models"),
    (("move", M, "--distance", "0.05", "--timing-frequency", "1", "--profile", P),
     "--timing-frequency: only for rotating links"),
    ((*MOVE, P, "--method", "newmark", "--residual", "1e7"), "needs about"),
    ((*SWEEP, "t_x=1:2:3"), "t_x"),
    ((*SWEEP, "t_dec=1:2:0"), "N = 0 must be at least"),
    ((*SWEEP, "t_dec=0.1:1:100000000000000"), "needs about"),
    (("sweep", M, "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary", "t_dec=0.1:1:3",
      "--method", "newmark"), "unrecognized arguments"),
    (("calibrate", "thesis-steel-link", "--parameter", "youngs_modulus", "--frequency", "3",
      "--mode", "0"), "--mode = 0: must be at least 1"),
    (("calibrate", "thesis-steel-link", "--parameter", "youngs_modulus", "--frequency", "3",
      "--mode", "-1"), "--mode = -1: must be at least 1"),
    (("calibrate", "thesis-steel-link", "--parameter", "youngs_modulus", "--frequency",
      "-3"), "--frequency = -3.0: must be positive"),
    (("tf", M, "--pid", "1,2"), "must be three numbers"),
    (("tf", M, "--pid", "a,b,c"), "must be three numbers"),
    (("step", M, "--pid", "1,1,1", "--dt", "0.01"), "--dt: only for --method newmark"),
    (("impulse", "thesis-cantilever", "--pid", "1,0,0", "--at", "0.1", "--method", "exact",
      "--gamma", "0.01"), "--gamma: only for --method newmark"),
    (("map", "thesis-robot", "--joint", "2=0:10:3", "--count", "0"), "--count = 0"),
    (("modes", "thesis-robot", "--pose", "1,2"), "expected 3 angles"),
    (("modes", M, "--count", "3"), "--count: only for [frame] models"),
    (("reproduce", "nosuch"), "unknown reproduction"),
    (("reproduce", "list", "--out", "rep"), "--out: 'list' writes no report"),
    # output paths, checked before the computation
    ((*MOVE, P, "--plot", "figure"), "give the file an extension"),
    ((*MOVE, P, "--plot", "figure.xyz"), "unknown plot format 'xyz'"),
    ((*MOVE, P, "--plot", "missing/figure.png"), "the folder 'missing' does not exist"),
    ((*MOVE, P, "--plot", "folder"), "is a folder; a file is needed"),
    ((*MOVE, P, "--plot", ""), "give a file name"),
    ((*SWEEP, "t_dec=0.1:1:3", "--csv", "folder"), "is a folder"),
    ((*SWEEP, "t_dec=0.1:1:3", "--csv", "missing/a.csv"), "does not exist"),
    ((*SWEEP, "t_dec=0.1:1:3", "--csv", "new.csv", "--plot", "missing/b.png"),
     "does not exist"),
    (("reproduce", "eq-2.41", "--out", "good.toml"), "is a file; a folder is needed"),
    (("reproduce", "eq-2.41", "--out", ""), "give a folder name"),
    (("reproduce", "eq-2.41", "--out", "missing/report"), "does not exist"),
    (("map", "thesis-robot", "--joint", "2=0:10:3", "--csv", "folder"), "is a folder"),
    # the option or the file key as the user typed it, never the library's parameter
    ((*MOVE, "[*,0,2t1h]"), "--profile = '[*,0,2t1h]': must have 4 entries"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "-0.2"),
     "--amax = -0.2: must be positive"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--jerk", "-1"),
     "--jerk = -1.0: must be positive"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--residual",
      "-2"), "--residual = -2.0: must be positive"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--max-residual",
      "-1"), "--max-residual = -1.0: must be positive"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--export",
      "a.txt"), "--export = 'a.txt': the extension names the format"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--method",
      "rigid", "--export", "a.cfg"), "the 'rigid' row is not shaped"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--method",
      "zvd", "--export", "a.gcode"), "Marlin's M593 runs a ZV shaper"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--export",
      "a.csv", "--rate", "-5"), "--rate = -5.0: must be positive"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--export",
      "a.cfg", "--rate", "500"), "--rate: only for a setpoint table"),
    (("design", M, "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2", "--rate", "500"),
     "--rate: the servo rate of an --export setpoint table"),
    (("move", M, "--profile-file", "malformed.toml"), "not JSON"),
    (("move", M, "--profile-file", "missing.json"), "missing.json"),
    (("shaper", "zv", "--frequency", "-1"), "--frequency = -1.0: must be positive"),
    (("shaper", "ei", "--frequency", "1", "--damping", "2"), "--damping = 2.0: must be below 1"),
    (("shaper", "foo", "--frequency", "1"), "invalid choice: 'foo'"),
    (("step", M, "--pid", "10,5,0.5", "--t-end", "-1"), "--t-end = -1.0: must be positive"),
    (("control", "thesis-steel-link", "--pid", "5", "--angle", "90", "--profile",
      "[*,0,0.1,1]", "--actuator", "velocity_loop", "--bandwidth", "-1"),
     "--bandwidth = -1.0: must be positive"),
    (("place", "thesis-cantilever", "--pid", "8,0.5,0.5", "--range", "0.1:0.9:9"),
     "--range value 6 = 0.6: the control force must act on the beam"),
    (("move", "thesis-steel-link", "--angle", "90", "--profile", "[*,0,0.1,1]",
      "--timing-frequency", "-1"), "--timing-frequency = -1.0: must be positive"),
    ((*SWEEP, "t_dec=0.5t9h:4t1h:50"), "--vary = 't_dec=0.5t9h:4t1h:50': START '0.5t9h': "
     "refers to t9h"),
    ((*SWEEP, "t_dec=0.5x:4t1h:50"), "START and STOP must be numbers of seconds or "
     "multiples of a half period"),
    (("modes", "frame_from.toml"), "[frame.members #1] from = 'Q': no such node"),
    (("modes", "frame_to.toml"), "[frame.members #1] to = 'Q': no such node"),
    (("modes", "frame_wall.toml"), "[frame.sections #1] dimensions[0] = -0.02: must be "
     "positive"),
    # [modal] model files
    (("modes", "modal_f0.toml"), "modal_f0.toml: [modal.modes #2] frequency = 0.0: must be > 0"),
    (("modes", "modal_finf.toml"), "[modal.modes #2] frequency = inf: must be finite"),
    (("modes", "modal_zeta.toml"), "[modal.modes #2] damping = 1.0: must be in [0, 1)"),
    (("modes", "modal_zneg.toml"), "[modal.modes #2] damping = -0.01: must be in [0, 1)"),
    (("modes", "modal_gains.toml"), "[modal.modes #2] gains = [-0.1, 0.2]: must give one "
     "gain per output"),
    (("modes", "modal_some.toml"), "[modal.modes #2] gains: missing while other modes"),
    (("modes", "modal_unit.toml"), "[modal] output_units[0] = 'furlong': unit 'furlong' is "
     "not known"),
    (("modes", "modal_force_unit.toml"), "output_units[0] = 'N': 'N' is not a displacement"),
    (("modes", "modal_units_count.toml"), "[modal] output_units = ['m/s^2', 'm']: must have "
     "one entry per output"),
    (("modes", "modal_input.toml"), "[modal] input = 'belt': must be one of axis, force"),
    (("modes", "modal_input_unit.toml"), "[modal] input_unit = 'N': an input 'axis' is in m "
     "or rad"),
    (("modes", "modal_no_unit.toml"), "is missing the key 'input_unit'"),
    (("modes", "modal_key.toml"), "unknown key 'q' in [modal.modes #1]"),
    (("modes", "modal_no_modes.toml"), "give at least one [[modal.modes]]"),
    (("move", "decay.toml", "--distance", "0.05", "--profile", P),
     "decay.toml: the modal model's gains are unknown (identified from a free decay)"),
    (("design", "decay.toml", "--distance", "0.05", "--vmax", "1", "--amax", "10"),
     "decay.toml: the modal model's gains are unknown"),
    (("robustness", "decay.toml", "--distance", "0.05", "--profile", P),
     "decay.toml: the modal model's gains are unknown"),
    (("sweep", "decay.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
      "t_dec=0.5t1h:4t1h:5"), "decay.toml: the modal model's gains are unknown"),
    (("move", "modal.toml", "--angle", "5", "--profile", P), "--angle: only for rotating"),
    (("shaper", "zv", "--model", "decay.toml", "--mode", "3"), "--mode = 3: the model "
     "'decay.toml' has modes 1..2"),
    (("shaper", "zv", "--model", "decay.toml", "--frequency", "3"), "give either --model or "
     "--frequency"),
    (("shaper", "zv", "--mode", "2", "--frequency", "3"), "--mode: goes with --model"),
    (("shaper", "zv"), "--frequency: required"),
    # calibrate
    (("calibrate", M, "--parameter", "springs[9]", "--frequency", "1"),
     "parameter = 'springs[9]': springs has 4 entries"),
    (("calibrate", M, "--parameter", "springs[0]=5:1", "--frequency", "1"),
     "bounds must be 0 < LO <= HI"),
    (("calibrate", M, "--parameter", "springs[0]=1:2", "--frequency", "1"),
     "must hold its start 600"),
    (("calibrate", M, "--parameter", "springs[0]", "--frequency", "1.0x"),
     "--frequency = '1.0x': F must be a number of Hz"),
    (("calibrate", M, "--parameter", "springs[0]", "--frequency", "1", "--shape", "2:1,2"),
     "--shape = '2:1,2': must be MODE:V1,V2,... for a mode given by --frequency"),
    (("calibrate", "modal.toml", "--parameter", "modal.modes[0].frequency", "--frequency",
      "1d"), "a [modal] model is its measured modes already"),
    # recordings
    (("residual", "rec_nounit.csv", "--t-move", "0", "--window", "0.1"),
     "rec_nounit.csv: channel 'a': the file states no unit; state it"),
    (("residual", "rec_nounit.csv", "--t-move", "0", "--window", "0.1", "--units", "parsec"),
     "unit 'parsec' is not known"),
    (("residual", "rec.csv", "--t-move", "1", "--units", "mm/s^2"),
     "the file states 'm/s^2', units= says 'mm/s^2': they disagree"),
    (("residual", "rec_nan.csv", "--t-move", "0", "--window", "0.1"),
     "rec_nan.csv: a is nan at sample 1"),
    (("residual", "rec_back.csv", "--t-move", "0", "--window", "0.1"),
     "the time does not increase at sample 2"),
    (("residual", "rec_short.csv", "--t-move", "0", "--window", "0.1"),
     "line 3 has 2 values for 3 columns"),
    (("residual", "rec_gap.csv", "--t-move", "0", "--window", "0.1"),
     "rec_gap.csv: a gap after sample 19"),
    (("residual", "rec_empty.csv", "--t-move", "0", "--window", "0.1"),
     "rec_empty.csv: the file is empty"),
    (("residual", "missing.csv", "--t-move", "1"), "missing.csv: no such file"),
    (("residual", "rec_klipper.csv", "--t-move", "0", "--window", "0.001", "--resample",
      "--units", "m/s^2"), "they disagree"),
    (("residual", "rec.csv", "--t-move", "1", "--window", "4"),
     "rec.csv: the residual window [1, 5] s ends after the record does (1.99 s)"),
    (("residual", "rec.csv", "--t-move", "1", "--window", "0.5", "--rest", "1.5"),
     "rest = 1.5 s: the span [0.49, 1.99] s starts before the move ends"),
    (("residual", "rec.csv", "--t-move", "-1"), "--t-move = -1.0: must not be negative"),
    (("residual", "rec.csv", "--t-move", "1", "--window", "0.5", "--channel", "b"),
     "channel = 'b': no such channel"),
    (("residual", "rec.csv", "--t-move", "1", "--window", "0.5", "--csv", "folder"),
     "--csv"),
]


def _snapshot(folder: Path) -> dict[str, str]:
    out = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        out[key] = "dir" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "folder").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_catalogue_is_large():
    assert len(CATALOGUE) >= 60


@pytest.mark.parametrize(("args", "message"), CATALOGUE,
                         ids=[" ".join(a)[:60] for a, _ in CATALOGUE])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(workdir, capsys, args, message):
    before = _snapshot(workdir)
    status = main(list(args))
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == ""
    assert err.startswith("resvib: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert message in err, err
    assert _snapshot(workdir) == before


def test_no_error_leads_with_a_library_parameter(workdir, capsys):
    """The CLI names what the user typed: no catalogue message starts with a bare
    parameter name (``a_max = ...``, ``text = ...``); argparse's own ``move: argument
    --method ...`` names the command first."""
    leads = []
    for args, _ in CATALOGUE:
        main(list(args))
        message = capsys.readouterr().err.removeprefix("resvib: error: ")
        if re.match(r"[a-z_]\w*(\[\d+\])? = ", message):
            leads.append(message.strip())
    assert not leads, leads


# ---------------------------------------------------------------- files
def test_outputs_are_all_or_nothing_and_keep_the_old_file(tmp_path):
    old = tmp_path / "a.csv"
    old.write_text("old\n")
    with pytest.raises(RuntimeError):
        with Outputs() as out:
            out.write_text(old, "new\n")
            out.write_text(tmp_path / "b.csv", "b\n")
            raise RuntimeError("the computation failed after staging")
    assert old.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]
    with Outputs() as out:
        out.write_text(old, "new\n")
    assert old.read_text() == "new\n" and sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


def test_a_full_disk_leaves_the_old_file_and_names_the_path(tmp_path, monkeypatch):
    old = tmp_path / "a.csv"
    old.write_text("old\n")
    real_open = open

    def full(path, *args, **kwargs):
        if str(path).endswith(".tmp.csv"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr("builtins.open", full)
    with pytest.raises(ResvibError, match=r"a.csv: No space left on device"):
        with Outputs() as out:
            out.write_text(old, "new\n")
    monkeypatch.undo()
    assert old.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_a_failed_rename_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)

    def denied(source, target):
        raise OSError(errno.EACCES, os.strerror(errno.EACCES), str(target))

    monkeypatch.setattr(os, "replace", denied)
    status = main(["sweep", M, "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
                   "t_dec=0.2:1:3", "--csv", "a.csv"])
    _, err = capsys.readouterr()
    assert status == 2 and "a.csv: Permission denied" in err and err.count("\n") == 1
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_checks_name_the_rule():
    with pytest.raises(ResvibError, match="cannot write in"):
        check_file("/proc/resvib-test.csv", "--csv")
    with pytest.raises(ResvibError, match="is a file"):
        check_folder(__file__, "--out")


def test_one_result_into_an_existing_report_keeps_the_others(tmp_path, capsys):
    report = tmp_path / "report"
    assert main(["reproduce", "eq-2.41", "--out", str(report)]) == 0
    assert main(["reproduce", "section-2.3", "--out", str(report)]) == 0
    assert main(["reproduce", "eq-2.41", "--out", str(report)]) == 0
    capsys.readouterr()
    index = (report / "README.md").read_text()
    assert "[eq-2.41](eq-2.41.md)" in index and "[section-2.3](section-2.3.md)" in index
    assert index.index("section-2.3](") < index.index("eq-2.41](")  # thesis order
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no staging left


def test_a_failing_report_leaves_the_previous_one(tmp_path, monkeypatch, capsys):
    from resvib.thesis import reproduce

    report = tmp_path / "report"
    assert main(["reproduce", "figure-2.4", "--out", str(report)]) == 0
    before = _snapshot(report)
    original = reproduce.run

    def broken(identifier):
        result = original(identifier)
        for name in list(result.figures):
            result.figures[name] = lambda path: (_ for _ in ()).throw(OSError(
                errno.ENOSPC, os.strerror(errno.ENOSPC), str(path)))
        return result

    monkeypatch.setattr(reproduce, "run", broken)
    status = main(["reproduce", "figure-2.4", "--out", str(report)])
    _, err = capsys.readouterr()
    assert status == 2 and "No space left on device" in err
    assert _snapshot(report) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def _console_script() -> list[str]:
    """The installed ``resvib`` script, or its launcher run as a module."""
    script = Path(sys.executable).with_name("resvib")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "_resvib_launcher"]


def _importing(process, timeout: float = 30.0) -> None:
    """Wait until the process has begun the heavy imports (NumPy's extension is mapped):
    the console script's handlers are in place from then on. Where /proc does not exist,
    wait 0.3 s."""
    maps = Path(f"/proc/{process.pid}/maps")
    if not maps.parent.exists():
        time.sleep(0.3)
        return
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if "numpy" in maps.read_text():
                return
        except OSError:
            pass
        time.sleep(0.002)
    raise AssertionError("the process never began to import NumPy")


@pytest.mark.parametrize(("sig", "status", "delay"), [
    (signal.SIGINT, 130, 0.3), (signal.SIGINT, 130, 0.0), (signal.SIGTERM, 143, 0.3)])
def test_an_interrupt_during_the_start_up_is_one_line(tmp_path, sig, status, delay):
    """Ctrl-C (or SIGTERM) while the console script still imports NumPy, SciPy,
    python-control and CasADi (1 s idle, 3-5 s loaded): one line and 130 (143), not the
    import machinery's traceback. The signal is sent ``delay`` after NumPy's import began
    (the interpreter's own first milliseconds, before any resvib code runs, are not
    resvib's to handle)."""
    process = subprocess.Popen(
        [*_console_script(), "reproduce", "all", "--quiet"], cwd=tmp_path,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    _importing(process)
    time.sleep(delay)
    process.send_signal(sig)
    out, err = process.communicate(timeout=60)
    assert process.returncode == status, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    stopped = "interrupted (SIGINT)" if sig == signal.SIGINT else "terminated (SIGTERM)"
    assert err == f"resvib: {stopped}; no file was written or changed\n"
    assert out == "" and not list(tmp_path.iterdir())


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_leave_no_partial_output(tmp_path, sig, status):
    report = tmp_path / "report"
    report.mkdir()
    (report / "README.md").write_text("the previous report\n")
    process = subprocess.Popen(
        [*_console_script(), "reproduce", "all", "--out", str(report), "--quiet"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"})
    time.sleep(4.0)  # past the imports, inside the computation
    process.send_signal(sig)
    out, err = process.communicate(timeout=60)
    assert process.returncode == status, err
    assert err.startswith("resvib: ") and err.count("\n") == 1 and "Traceback" not in err
    assert (report / "README.md").read_text() == "the previous report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert [p.name for p in report.iterdir()] == ["README.md"]


# ---------------------------------------------------------------- no silent garbage
def test_non_finite_results_are_errors_not_nan(capsys, monkeypatch):
    from resvib import design

    real = design.move

    def nan_move(*args, **kwargs):
        result = real(*args, **kwargs)
        object.__setattr__(result, "rms_acceleration", math.nan)
        return result

    monkeypatch.setattr(design, "move", nan_move)
    status = main([*MOVE, P, "--json"])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and "rms_acceleration is nan: not a finite number" in err


def test_memory_is_refused_fast_and_the_limit_can_be_set(monkeypatch):
    from resvib import Chain, simulate

    model = Chain([1, 1], [1, 1], [1, 1]).linear_model()
    with pytest.raises(ResvibError, match="needs about .* more than the limit"):
        simulate(model, {}, 1e6, 1e-3)  # estimated, refused before any array is made
    monkeypatch.setenv("RESVIB_MEMORY_LIMIT", "1M")
    with pytest.raises(ResvibError, match=r"limit of 1 MB"):
        simulate(model, {}, 100.0, 1e-3)
    monkeypatch.setenv("RESVIB_MEMORY_LIMIT", "lots")
    with pytest.raises(ResvibError, match="RESVIB_MEMORY_LIMIT = 'lots'"):
        simulate(model, {}, 1.0, 1e-3)


def test_indefinite_stiffness_is_one_rule():
    from resvib.model import LinearModel

    with pytest.raises(ResvibError, match="statically unstable"):
        LinearModel(np.eye(2), np.zeros((2, 2)), np.array([[1.0, 2.0], [2.0, 1.0]]))


def test_nan_initial_state_and_gains_are_refused():
    from resvib import Chain, simulate
    from resvib.errors import check_gains

    model = Chain([1], [1], [1]).linear_model()
    with pytest.raises(ResvibError, match="initial_state: must be finite"):
        simulate(model, {}, 1.0, 0.1, initial_state=[math.nan, 0.0])
    with pytest.raises(ResvibError, match="initial_state: must be finite"):
        simulate(model, {}, 1.0, 0.1, method="newmark", initial_state=[math.nan, 0.0])
    with pytest.raises(ResvibError, match="Kp = nan"):
        check_gains((math.nan, 0, 0))


# ---------------------------------------------------------------- fuzzing
_NOTATION_ALPHABET = "[]*,0123456789.th -e+nai"


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=_NOTATION_ALPHABET, max_size=24),
       st.floats(allow_nan=True, allow_infinity=True))
def test_fuzzed_notation_gives_a_profile_or_a_resvib_error(text, distance):
    try:
        profile = profile_from_notation(text, distance, np.array([0.5, 0.25]))
    except ResvibError:
        return
    assert all(math.isfinite(v) and v >= 0 for v in (profile.t_acc, profile.t_con,
                                                      profile.t_dec))
    assert profile.t_acc > 0 and profile.t_dec > 0 and math.isfinite(profile.distance)


_VALUES = st.one_of(
    st.integers(min_value=-10**30, max_value=10**30), st.floats(allow_nan=True),
    st.booleans(), st.text(max_size=6), st.lists(st.floats(allow_nan=True), max_size=4),
    st.lists(st.integers(-3, 3), max_size=4), st.dictionaries(st.text(max_size=4),
                                                              st.integers(), max_size=2))


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if value != value else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, (int, str)):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return "{ " + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) \
        + " }"


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["chain", "beam", "link", "frame", "modal"]), st.data())
def test_fuzzed_model_files_give_a_system_or_a_resvib_error(kind, data):
    keys = list(SCHEMAS[kind])
    chosen = data.draw(st.lists(st.sampled_from(keys + ["unknown"]), max_size=8, unique=True))
    lines = [f"[{kind}]"] + [f"{key} = {_toml_value(data.draw(_VALUES))}" for key in chosen]
    text = "\n".join(lines) + "\n"
    try:
        system = parse_system(text, "fuzz.toml")
    except ResvibError:
        return
    if kind == "modal" and not system.gains_known:
        assert system.modal_analysis().natural_frequencies_hz.size >= 1
        return
    assert system.linear_model().n_dof >= 1


_VALID = {
    "modal": {"input": "axis", "input_unit": "m", "outputs": ["a"], "output_units": ["m/s^2"],
              "modes": [{"frequency": 10.0, "damping": 0.01, "gains": [1.0]}]},
    "chain": {"masses": [1, 1], "dampers": [0.5, 0.5], "springs": [100, 100]},
    "beam": {"youngs_modulus": 68e9, "density": 2800, "length": 0.5, "width": 0.02,
             "thickness": 0.001, "elements": 4},
    "link": {"length": 0.5, "width": 0.02, "thickness": 0.003, "density": 7800,
             "youngs_modulus": 2e11, "elements": 4, "joint_stiffness": 16000},
}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(sorted(_VALID)), st.data())
def test_one_fuzzed_value_in_a_valid_file_gives_a_system_or_a_resvib_error(kind, data):
    table = dict(_VALID[kind])
    key = data.draw(st.sampled_from(sorted(SCHEMAS[kind])))
    table[key] = data.draw(_VALUES)
    text = f"[{kind}]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in table.items())
    try:
        model = parse_system(text, "fuzz.toml").linear_model()
        frequencies = model.modes(1).natural_frequencies_hz
    except ResvibError:
        return
    assert model.n_dof >= 1 and np.all(np.isfinite(frequencies))


def test_negative_option_values_parse(capsys):
    assert main(["tf", M, "--pid", "-5,3,0.2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["den"][0] == 1.0
    assert main(["move", M, "--distance", "-0.05", "--profile", P, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["inputs"]["distance"] == -0.05


# ================================================================ issue 21, sections 1, 4, 5:
# the output-path policy, admission before the computation, one line for every bad input
FRAME_BIG = FRAME.replace("elements = 4", "elements = 100000")
FRAME_INF = FRAME.replace("elements = 4", "elements = inf")
FRAME_RATIOS = "[frame.damping]\nratios = [0.01, 0.01]\nfrequencies = [1, 10]\n"
FRAME_NO_SUPPORT = FRAME.replace('[[frame.supports]]\nnode = "G"\n', "") + FRAME_RATIOS
FRAME_SWAPPED = FRAME.replace('base = "G"\nmoving = "O"', 'base = "O"\nmoving = "G"') \
    + FRAME_RATIOS
Q = ("move", "good.toml", "--distance", "0.05", "--profile", P)
ROBUST = ("robustness", "good.toml", "--distance", "0.05", "--profile", P)

#: (files to write, arguments, a fragment of the one-line message, environment)
CATALOGUE_21 = [
    # 1. an output that is an input, or another output
    ({}, (*Q, "--csv", "good.toml"), "--csv = 'good.toml': is the input file 'good.toml'", {}),
    ({}, (*Q, "--csv", "./good.toml"), "is the input file", {}),
    ({}, ("sweep", "good.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
          "t_dec=0.1:1:3", "--csv", "good.toml"), "is the input file", {}),
    ({}, ("design", "good.toml", "--distance", "0.05", "--vmax", "0.1", "--amax", "0.2",
          "--csv", "good.toml"), "is the input file", {}),
    ({}, (*Q, "--csv", "a.png", "--plot", "a.png"), "--plot = 'a.png': is also the file of "
     "--csv", {}),
    ({}, ("residual", "rec.csv", "--t-move", "1", "--window", "0.5", "--csv", "rec.csv"),
     "is the input file 'rec.csv'", {}),
    # 4. refused before it runs, naming the limit
    ({}, ("sweep", "good.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
          "t_dec=0.1:1:1000000000000", "--csv", "big.csv"),
     "a streamed sweep of 1000000000000 cases (4 columns): writes about", {}),
    ({}, ("sweep", "good.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
          "t_dec=0.1:1:1000000000000", "--csv", "/dev/null"), "a streamed sweep of "
     "1000000000000 cases: takes at least 11.6 d, more than the limit of 1 d", {}),
    ({}, ("modes", "good.toml"), "RESVIB_TIME_LIMIT = 'x': must be a positive number",
     {"RESVIB_TIME_LIMIT": "x"}),
    ({}, ("modes", "good.toml"), "error: RESVIB_MEMORY_LIMIT = 'lots'",
     {"RESVIB_MEMORY_LIMIT": "lots"}),
    # 1e5 elements of 5 um on a 2 cm tube: built sparse (no n x n output matrix) in seconds,
    # then M's factorisation loses its positive pivots to round-off, said in one line
    ({"big.toml": FRAME_BIG}, ("modes", "big.toml"), "lost its positive pivots to "
     "round-off: use fewer, longer elements", {}),
    ({}, ("sweep", "good.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
          "t_dec=0.1:1:200000", "--json"), "limit of 64 MB (RESVIB_MEMORY_LIMIT = 64M",
     {"RESVIB_MEMORY_LIMIT": "64M"}),
    ({}, (*ROBUST, "--errors", "-0.5:0.5:200000"), "a robustness curve of 200000 errors: "
     "needs about", {"RESVIB_MEMORY_LIMIT": "64M"}),
    ({}, ("move", "thesis-robot", "--to", "30,0,0", "--profile", "[*,0,0.2,0.5]",
          "--pose-model", "updated", "--dt", "1e-6"), "a pose-updated move of 4.5e+06 steps",
     {}),
    ({}, ("sweep", "good.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
          "t_dec=0.1:1:30", "--workers", "1000000"), "--workers = 1000000: at most", {}),
    ({}, ("sweep", "good.toml", "--distance", "0.05", "--profile", "[*,0,T,2]", "--vary",
          "t_dec=0.1:1:30", "--scheduler", "127.0.0.1"), "--scheduler = '127.0.0.1': must be "
     "a scheduler address [tcp://]HOST:PORT", {}),
    # 5. one line, the right table, nothing computed from nothing
    ({"inf.toml": FRAME_INF}, ("modes", "inf.toml"), "[frame.members #1] elements = inf: "
     "must be a whole number", {}),
    ({}, ("map", "thesis-robot", "--joint", "2=0:10:3", "--count", "100000"),
     "--count = 100000: the frame has 495 degrees of freedom", {}),
    ({}, ("robustness", "good.toml", "--distance", "0", "--profile", P),
     "--distance = 0.0: must not be zero", {}),
    ({}, ("move", "thesis-robot", "--to", "0,0,0", "--profile", P), "equals the start pose",
     {}),
    ({"ns.toml": FRAME_NO_SUPPORT}, ("modes", "ns.toml"), "ns.toml: [frame] the frame has 1 "
     "joints but no supports", {}),
    ({"sw.toml": FRAME_SWAPPED}, ("modes", "sw.toml"), "sw.toml: [frame] joint 0", {}),
]


@pytest.mark.parametrize(("files", "args", "message", "env"), CATALOGUE_21,
                         ids=[" ".join(a)[:60] for _, a, _, _ in CATALOGUE_21])
def test_issue_21_bad_input_is_one_line_exit_2_and_writes_nothing(workdir, capsys, monkeypatch,
                                                                  files, args, message, env):
    for name, text in files.items():
        (workdir / name).write_text(text)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    before = _snapshot(workdir)
    status = main(list(args))
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == "" and "Traceback" not in err
    assert err.startswith("resvib: error: ") and err.count("\n") == 1, err
    assert message in err, err  # the admission's own message: refused before it ran
    assert _snapshot(workdir) == before


def _move_csv(path, folder: Path) -> int:
    return main(["move", str(folder / "good.toml"), "--distance", "0.05", "--profile", P,
                 "--csv", str(path)])


def test_a_link_is_followed_and_the_mode_kept(workdir, capsys):
    target = workdir / "target.csv"
    target.write_text("old\n")
    target.chmod(0o640)
    (workdir / "link.csv").symlink_to("target.csv")
    assert _move_csv(workdir / "link.csv", workdir) == 0
    assert (workdir / "link.csv").is_symlink()
    assert target.read_text().startswith("t_s,") and (target.stat().st_mode & 0o777) == 0o640
    old = os.umask(0o022)
    try:
        assert _move_csv(workdir / "new.csv", workdir) == 0
    finally:
        os.umask(old)
    assert ((workdir / "new.csv").stat().st_mode & 0o777) == 0o644  # not mkstemp's 600
    capsys.readouterr()


def test_a_fifo_and_a_device_are_streamed_not_replaced(workdir, capsys):
    import threading

    fifo = workdir / "fifo"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    assert _move_csv(fifo, workdir) == 0
    reader.join(10)
    assert got and got[0].startswith(b"t_s,") and fifo.is_fifo()
    assert _move_csv("/dev/null", workdir) == 0
    assert Path("/dev/null").is_char_device()
    assert not [p for p in workdir.iterdir() if p.name.startswith(".")]  # no staging left
    capsys.readouterr()


def test_a_long_file_name_is_accepted(workdir, capsys):
    name = "x" * 246 + ".csv"  # 250 characters: legal; its temporary name must fit too
    assert _move_csv(workdir / name, workdir) == 0
    assert main(["move", "good.toml", "--distance", "0.05", "--profile", P, "--plot",
                 name + ".png"]) == 0
    assert (workdir / name).is_file() and (workdir / (name + ".png")).is_file()
    capsys.readouterr()


def test_a_full_disk_names_the_users_path_not_the_temporary_file(tmp_path):
    with pytest.raises(ResvibError, match=r"^.*out\.csv: No space left on device$"):
        with Outputs() as out:
            out.stage(tmp_path / "out.csv")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert list(tmp_path.iterdir()) == []


def test_a_model_file_is_refused_by_its_size_before_it_is_read(workdir, capsys, monkeypatch):
    big = workdir / "huge.toml"
    with open(big, "wb") as stream:  # sparse: 300 MB on paper, nothing on the disk
        stream.truncate(300 * 2**20)
    read_text = Path.read_text

    def guarded(self, *args, **kwargs):
        assert self.name != "huge.toml", "the 300 MB file was read"
        return read_text(self, *args, **kwargs)

    monkeypatch.setattr(Path, "read_text", guarded)
    assert main(["modes", "huge.toml"]) == 2
    assert "MODEL = 'huge.toml': a file of 314572800 bytes" in capsys.readouterr().err


def test_a_memory_error_is_one_line(workdir, capsys, monkeypatch):
    from resvib.cli import models

    monkeypatch.setattr(models, "_cmd_modes", lambda args: (_ for _ in ()).throw(MemoryError))
    parser_status = main(["modes", M])
    err = capsys.readouterr().err
    assert parser_status == 2 and err.startswith("resvib: error: out of memory")
    assert err.count("\n") == 1


def test_a_byte_order_mark_is_accepted(workdir, capsys):
    (workdir / "bom.toml").write_bytes(b"\xef\xbb\xbf" + CHAIN.encode())
    assert main(["modes", "bom.toml"]) == 0
    capsys.readouterr()


def test_the_memory_limit_names_the_address_space_limit(monkeypatch):
    import resource

    from resvib.errors import check_memory, memory_limits

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    monkeypatch.setattr(resource, "getrlimit", lambda which: (2**30, hard)
                        if which == resource.RLIMIT_AS else (soft, hard))
    assert any("RLIMIT_AS" in name for _, name in memory_limits())
    with pytest.raises(ResvibError, match="RLIMIT_AS"):
        check_memory(2.0**31, "a test")


def test_ascii_stdout_a_bogus_backend_and_stdout_as_the_csv(tmp_path):
    """One run: an ASCII-only stdout, MPLBACKEND=bogus, and --csv /proc/self/fd/1 with
    stdout redirected to a regular file (the text and the CSV both end up in it)."""
    env = dict(os.environ, PYTHONIOENCODING="ascii", MPLBACKEND="bogus")
    printed = tmp_path / "printed.txt"
    with open(printed, "w") as stdout:
        done = subprocess.run([*_console_script(), "move", M, "--distance", "0.05",
                               "--profile", P, "--plot", str(tmp_path / "a.png"), "--csv",
                               "/proc/self/fd/1"], env=env, stdout=stdout,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    text = printed.read_text()
    assert "m/s\\xb2" in text and "\nt_s,x1_m," in text and "Traceback" not in done.stderr
    assert (tmp_path / "a.png").is_file()


def test_a_library_warning_is_one_labelled_line(workdir, capsys, monkeypatch):
    import warnings

    from resvib.cli import models

    def noisy(args):
        warnings.warn("invalid value encountered in divide", RuntimeWarning, stacklevel=1)
        print("answer")
        return 0

    monkeypatch.setattr(models, "_cmd_modes", noisy)
    assert main(["modes", M]) == 0
    out, err = capsys.readouterr()
    assert out == "answer\n" and err.count("\n") == 1
    assert err.startswith("resvib: warning: RuntimeWarning: invalid value encountered")


def test_a_dead_worker_is_one_line(workdir, capsys, monkeypatch):
    from concurrent.futures.process import BrokenProcessPool

    from resvib.cli import models

    monkeypatch.setattr(models, "_cmd_modes",
                        lambda args: (_ for _ in ()).throw(BrokenProcessPool("gone")))
    assert main(["modes", M]) == 2
    err = capsys.readouterr().err
    assert err.startswith("resvib: error: a worker process died") and err.count("\n") == 1
