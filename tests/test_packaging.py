"""Packaging: the built-in models ship as package data, the floors of pyproject.toml are the
oldest set `make check-oldest` installs, and (opt-in, ``RESVIB_PACKAGE_BUILD=1``, run by
``make check-package``) the wheel carries the models and the sdist what its tests need."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from importlib import metadata, resources
from pathlib import Path

import pytest

import resvib
from resvib.io import BUILTIN_MODELS

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"
OLDEST = ROOT / ".ci" / "oldest-constraints.txt"


def test_builtin_models_are_package_data():
    folder = resources.files("resvib") / "models"
    shipped = {entry.name for entry in folder.iterdir() if entry.name.endswith(".toml")}
    assert set(BUILTIN_MODELS.values()) <= shipped
    for file in BUILTIN_MODELS.values():
        assert (folder / file).read_text(encoding="utf-8").strip()
    assert (resources.files("resvib") / "py.typed").is_file()


def test_every_subpackage_is_packaged():
    listed = set(tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["tool"]["setuptools"]
                 ["packages"])
    package = ROOT / "resvib"
    found = {"resvib"} | {"resvib." + ".".join(init.parent.relative_to(package).parts)
                          for init in package.rglob("__init__.py") if init.parent != package}
    found |= {"resvib.generated"}  # generated/ is mapped into the package (package-dir)
    assert found == listed, (f"not packaged: {sorted(found - listed)}; "
                             f"stale: {sorted(listed - found)}")


def test_version_is_written_once():
    assert re.fullmatch(r"\d+\.\d+\.\d+", resvib.__version__)
    assert metadata.version("resvib") == resvib.__version__
    if PYPROJECT.is_file():
        project = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))
        assert "version" not in project["project"]
        assert project["project"]["dynamic"] == ["version"]
        assert project["tool"]["setuptools"]["dynamic"]["version"] == {
            "attr": "resvib.__version__"}


def test_the_console_script_is_the_launcher_and_it_imports_nothing_heavy():
    """``resvib`` runs _resvib_launcher.main, which handles SIGINT and SIGTERM before it
    imports resvib (whose top imports NumPy, SciPy, python-control and CasADi)."""
    if PYPROJECT.is_file():
        scripts = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["project"]["scripts"]
        assert scripts == {"resvib": "_resvib_launcher:main"}
    entry = [e for e in metadata.entry_points(group="console_scripts") if e.name == "resvib"]
    assert [e.value for e in entry] == ["_resvib_launcher:main"]
    result = subprocess.run(
        [sys.executable, "-c", "import sys, _resvib_launcher; print(sorted({m.split('.')[0] "
         "for m in sys.modules} & {'numpy', 'scipy', 'control', 'casadi', 'resvib'}))"],
        capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def _floors() -> dict[str, str]:
    project = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["project"]
    out = {}
    for requirement in project["dependencies"]:
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)>=([0-9.]+)", requirement)
        assert match, f"{requirement!r}: a floor and no cap, e.g. numpy>=2.0"
        out[match[1].lower()] = match[2]
    return out


@pytest.mark.skipif(not OLDEST.is_file(), reason="no .ci/oldest-constraints.txt")
def test_oldest_constraints_are_the_floors():
    pinned = {}
    for line in OLDEST.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = line.split("==")
            pinned[name.lower()] = version
    floors = _floors()
    assert set(pinned) == set(floors)
    for name, floor in floors.items():
        padded = floor + ".0" * (2 - floor.count("."))
        assert pinned[name] == padded, (name, floor, pinned[name])


def test_license_metadata():
    if not PYPROJECT.is_file():
        pytest.skip("no pyproject.toml")
    project = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["project"]
    assert project["license"] == "MIT"
    assert project["license-files"] == ["LICENSE"]
    assert "MIT License" in (ROOT / "LICENSE").read_text(encoding="utf-8")


BUILD = pytest.mark.skipif(not os.environ.get("RESVIB_PACKAGE_BUILD"),
                           reason="slow (builds the wheel and sdist): make check-package")


@BUILD
def test_wheel_and_sdist_carry_what_they_need(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    subprocess.run([python, "-m", "pip", "install", "--quiet", "build"], check=True)
    subprocess.run([python, "-m", "build", "--outdir", str(tmp_path / "dist"), str(ROOT)],
                   check=True, capture_output=True)
    wheel = next((tmp_path / "dist").glob("resvib-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for file in BUILTIN_MODELS.values():
        assert f"resvib/models/{file}" in names
    assert {"resvib/py.typed", "resvib/generated/chain.py",
            "resvib/generated/beam.py", "_resvib_launcher.py"} <= names  # the console script
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    sdist = next((tmp_path / "dist").glob("resvib-*.tar.gz"))
    with tarfile.open(sdist) as archive:
        members = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    needed = {"LICENSE", "Makefile", "pyproject.toml", "tests/golden/reproductions.json",
              "tests/conftest.py", "derive/__main__.py", "generated/chain.py",
              "examples/bode_h41.py", "benchmarks/run.py", "resvib/py.typed",
              "_resvib_launcher.py",
              ".ci/oldest-constraints.txt"}
    needed |= {f"resvib/models/{file}" for file in BUILTIN_MODELS.values()}
    needed |= {f"tests/{p.name}" for p in (ROOT / "tests").glob("test_*.py")}
    assert needed <= members, sorted(needed - members)
