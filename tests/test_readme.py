"""The README is a user guide that works: its quickstart prints what it shows, every short
command and code block runs, every model file builds, the JSON table matches the commands,
and every repository file it names exists.

Conventions the README follows (and this test reads):

- a ``console`` block holds ``$ resvib ...`` commands, each followed by its exact output;
- a ``sh`` block holds commands that must succeed (run in a temporary folder);
- a ``python`` block runs on its own; when a ``text`` block follows it directly, that is its
  exact output;
- a ``toml`` block is a complete model file;
- ``text`` blocks elsewhere (synopses, diagrams) are not run.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shlex
from pathlib import Path

import pytest

from resvib import cli
from resvib.io import parse_system

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
FENCE = re.compile(r"^```(\w*)\n(.*?)^```$", re.S | re.M)


def _blocks() -> list[tuple[str, str, int]]:
    """(language, body, end offset) of every fenced block, in order."""
    return [(m.group(1), m.group(2), m.end()) for m in FENCE.finditer(README)]


def _output_of(index: int) -> str | None:
    """The ``text`` block directly after block ``index``, if any (its expected output)."""
    blocks = _blocks()
    if index + 1 < len(blocks) and blocks[index + 1][0] == "text":
        between = README[blocks[index][2]:README.index("```text", blocks[index][2])]
        if not between.strip():
            return blocks[index + 1][1]
    return None


def _run(line: str) -> tuple[int, str, str]:
    """Run one ``resvib ...`` command line in-process: status, stdout, stderr."""
    words = shlex.split(line)
    assert words[0] == "resvib", line
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = cli.main(words[1:])
        except SystemExit as exit_:
            status = exit_.code
    return status or 0, out.getvalue(), err.getvalue()


def _lines(language: str) -> list[str]:
    return [line for lang, body, _ in _blocks() if lang == language
            for line in body.splitlines() if line.strip()]


CONSOLE = [block for lang, block, _ in _blocks() if lang == "console"]
COMMANDS = [line for line in _lines("sh") if line.startswith("resvib ")]
PYTHON = [(i, body) for i, (lang, body, _) in enumerate(_blocks()) if lang == "python"]
TOML = [body for lang, body, _ in _blocks() if lang == "toml"]


def test_the_readme_has_what_the_test_reads():
    assert CONSOLE and len(COMMANDS) >= 15 and len(PYTHON) >= 4 and len(TOML) >= 4
    assert {"[chain]", "[beam]", "[link]", "[frame]"} <= {t.splitlines()[0] for t in TOML}


@pytest.mark.parametrize("block", CONSOLE, ids=lambda b: b.splitlines()[0][2:40])
def test_quickstart_prints_what_the_readme_shows(block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for chunk in re.split(r"^\$ ", block, flags=re.M)[1:]:
        command, _, expected = chunk.partition("\n")
        status, out, err = _run(command)
        assert status == 0, err
        assert out == expected, f"{command}: the README shows other output"


@pytest.mark.parametrize("line", COMMANDS, ids=lambda c: c[7:60])
def test_every_command_runs(line, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(line + " --quiet")
    assert status == 0, err
    assert out.strip()
    for option in ("--csv", "--plot", "--out"):  # the files a command promises exist
        words = shlex.split(line)
        if option in words:
            assert (tmp_path / words[words.index(option) + 1]).exists(), option


@pytest.mark.parametrize(("index", "code"), PYTHON, ids=[f"block{i}" for i, _ in PYTHON])
def test_every_python_block_runs(index, code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "readme"})
    expected = _output_of(index)
    if expected is not None:
        assert capsys.readouterr().out == expected


@pytest.mark.parametrize("text", TOML, ids=lambda t: t.splitlines()[0])
def test_every_model_file_builds(text):
    system = parse_system(text, "README.md")
    modes = system.linear_model().modes()
    assert modes.natural_frequencies_hz[0] > 0


def _json_table() -> list[tuple[str, list[str]]]:
    section = README.split("### JSON output", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| `(resvib [^`]+)` \| (.+) \|$", section, re.M)
    return [(command, re.findall(r"`(\w+)`", keys)) for command, keys in rows]


def test_json_table_covers_the_commands():
    commands = {command.split()[1] for command, _ in _json_table()}
    assert len(commands) >= 12


@pytest.mark.parametrize(("command", "keys"), _json_table(), ids=lambda v: str(v)[7:40])
def test_json_keys_are_the_documented_ones(command, keys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(command + " --quiet")
    assert status == 0, err
    data = json.loads(out)
    assert list(data) == keys
    assert list(data)[0] == "inputs" and data["inputs"]["command"] == command.split()[1]


def test_every_file_the_readme_names_exists():
    tops = {p.name for p in ROOT.iterdir()} - {"report"}
    named = set(re.findall(r"`([\w.-]+(?:/[\w.-]+)+)`", README))
    named |= set(re.findall(r"\]\(([\w./-]+)\)", README))
    checked = [n for n in named if n.split("/")[0] in tops and "_build" not in n]
    assert len(checked) >= 8
    missing = [n for n in checked if not (ROOT / n).exists()]
    assert not missing, missing
