"""The command line starts without the heavy libraries (issue 18): ``resvib --version``
loads neither NumPy, SciPy nor CasADi; ``--help`` and ``models`` load neither CasADi nor
SciPy's optimisers; a closed-form move of the thesis chain no CasADi. Each is checked in a
fresh interpreter (``sys.modules`` after :func:`resvib.cli.main`), so the verdict does
not depend on what the test session imported before. The times are the benchmark's
(``benchmarks/startup.py``), never a test's."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from resvib import names

_PROBE = """
import contextlib, io, json, sys
from resvib.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        status = main({argv!r})
    except SystemExit as exc:
        status = exc.code
print(json.dumps({{"status": status, "modules": sorted(sys.modules)}}))
"""


def _loaded(*argv: str) -> set[str]:
    result = subprocess.run([sys.executable, "-c", _PROBE.format(argv=list(argv))],
                            capture_output=True, text=True, check=True)
    data = json.loads(result.stdout.strip().splitlines()[-1])
    assert data["status"] == 0, result.stderr
    return set(data["modules"])


def _present(modules: set[str], *roots: str) -> list[str]:
    return sorted(m for m in modules if any(m == r or m.startswith(r + ".") for r in roots))


def test_version_loads_no_numpy_scipy_or_casadi():
    assert _present(_loaded("--version"), "numpy", "scipy", "casadi") == []


@pytest.mark.parametrize("argv", [("--help",), ("move", "--help"), ("models",),
                                  ("models", "--json")])
def test_help_and_models_load_no_optimiser_and_no_casadi(argv):
    assert _present(_loaded(*argv), "scipy.optimize", "casadi", "control") == []


def test_a_closed_form_move_loads_no_casadi():
    modules = _loaded("move", "thesis-chain", "--distance", "0.1", "--profile", "[*,0,2t1h,2]")
    assert "numpy" in modules  # the probe sees what a command loads
    assert _present(modules, "casadi", "scipy.optimize", "control", "matplotlib") == []


def test_the_probe_can_fail():
    assert "casadi" in _loaded("move", "thesis-chain", "--distance", "0.1", "--profile",
                               "[*,0,2t1h,2]", "--method", "rk4")


def test_import_resvib_is_lazy():
    code = ("import sys, resvib; before = 'numpy' in sys.modules; resvib.Chain; "
            "print(before, 'numpy' in sys.modules, 'resvib.systems.chain' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True", "True"]


def test_names_are_the_library_tables():
    """The import-light names are the ones the library's own tables hold."""
    from resvib.design import SHAPERS
    from resvib.solvers.stepping import INTEGRATORS

    assert tuple(SHAPERS) == names.SHAPER_NAMES
    assert names.SOLVER_METHODS == ("exact", *INTEGRATORS)
    assert set(names.SHAPER_ALIASES.values()) <= set(SHAPERS)
    assert set(names.MOTOR_ACTUATORS) < set(names.ACTUATORS)


def test_names_module_is_import_light():
    code = ("import json, sys, resvib.names; "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('resvib'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert json.loads(out) == ["resvib", "resvib.names"]
