"""The README is a user guide that works: every command it shows prints what it shows,
every code block runs, every model file builds (and names its own keys in its errors),
the JSON and CSV tables match every command, and every repository file it names exists.
Nothing it promises is left to prose alone.

Conventions the README follows (and this test reads):

- a ``console`` block holds ``$ resvib ...`` commands, each followed by its output: text
  exactly (runs of spaces aside), numbers to the last digit printed (one unit of it either
  way, since another CPU's round-off may flip it; a number printed below 1e-12 in
  magnitude is round-off of zero and matches any such number); a line ``...`` stands for
  any number of lines left out;
- a ``sh`` block holds commands that must succeed (run in a temporary folder); a line that
  ends in ``# fast: ...`` is run in that fast form: options appended to it, or a whole
  ``resvib ...`` command of the same subcommand in its place;
- a ``python`` block runs on its own; when a ``text`` block follows it directly, that is
  its output, compared as a console block's;
- a ``toml`` block is a complete model file;
- ``text`` blocks elsewhere (synopses, diagrams) are not run;
- the tables under "### JSON output" (top-level keys; the keys of each entry of a list)
  and "### Files: CSV and figures" (CSV columns) list one command a row: each runs and
  its keys or columns are the ones listed, in order; every command that has ``--json`` or
  ``--csv`` has a row;
- a ``resvib ...`` command written inline in the prose, with no placeholder in capitals,
  runs too, unless a block or a table already runs it;
- a command that names a file of the repository by its path from the top (a recording
  such as ``examples/recordings/chain_2t1h.csv``) runs with that file copied to the same
  path in its temporary folder, and one that names a file another README command writes
  with ``--out`` (``machine.toml``) or ``--export`` (``zvd.json``) runs after that
  command, in the same folder.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import re
import shlex
import shutil
import tomllib
from pathlib import Path

import pytest

from resvib import cli
from resvib.errors import ResvibError
from resvib.io import parse_system

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
FENCE = re.compile(r"^```(\w*)\n(.*?)^```$", re.S | re.M)
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
ZERO = 1e-12  # below this in magnitude a printed number is round-off of zero
FAST = re.compile(r"\s+# fast: (.+)$")


# ------------------------------------------------------------------ reading the README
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


def _console() -> list[tuple[str, str]]:
    """(command, expected output) of every ``$ resvib`` line of the console blocks."""
    out = []
    for lang, body, _ in _blocks():
        if lang == "console":
            for chunk in re.split(r"^\$ ", body, flags=re.M)[1:]:
                command, _, expected = chunk.partition("\n")
                out.append((command, expected))
    return out


def _sh() -> list[tuple[str, str]]:
    """(line as written, line as run) of every ``resvib`` line of the sh blocks."""
    out = []
    for lang, body, _ in _blocks():
        if lang != "sh":
            continue
        for line in body.splitlines():
            if not line.startswith("resvib "):
                continue
            fast = FAST.search(line)
            written = FAST.sub("", line).strip()
            run = written
            if fast:
                form = fast.group(1).strip()
                run = form if form.startswith("resvib ") else f"{written} {form}"
                assert shlex.split(run)[1] == shlex.split(written)[1], line
            out.append((written, run))
    return out


def _section(title: str) -> str:
    return README.split(f"### {title}", 1)[1].split("\n## ", 1)[0].split("\n### ", 1)[0]


def _table(title: str, columns: int) -> list[list[str]]:
    """The rows of the tables in a section that have ``columns`` columns, the first a
    ``resvib`` command."""
    rows = []
    for line in _section(title).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if line.startswith("| `resvib ") and len(cells) == columns:
            rows.append([cells[0].strip("`")] + cells[1:])
    return rows


def _keys(cell: str) -> list[str]:
    return re.findall(r"`(\w+)`", cell)


CONSOLE = _console()
PYTHON = [(i, body) for i, (lang, body, _) in enumerate(_blocks()) if lang == "python"]
TOML = [body for lang, body, _ in _blocks() if lang == "toml"]
JSON_KEYS = [(command, _keys(keys)) for command, keys in _table("JSON output", 2)]
#: an sh line that the JSON table runs with --json (tune: 10 s) is run there, not twice
SH = [(w, r) for w, r in _sh() if f"{r} --json" not in {c for c, _ in JSON_KEYS}]
JSON_ENTRIES = [(command, _keys(key)[0], _keys(keys))
                for command, key, keys in _table("JSON output", 3)]
CSV_COLUMNS = [(command, _keys(columns)) for command, columns in
               _table("Files: CSV and figures", 2)]


# ------------------------------------------------------------------ running and comparing
def _run(line: str) -> tuple[int, str, str]:
    """Run one ``resvib ...`` command line in-process: status, stdout, stderr."""
    words = shlex.split(line)
    assert words[0] == "resvib", line
    here = Path.cwd()
    for word in words[1:]:  # the repository's files it names, copied to the same paths
        source, target = ROOT / word, here / word
        if here != ROOT and "/" in word and source.is_file() and not target.exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
    for word in words[1:]:  # a file another README command writes (--out) is written first
        writer = _writer_of(word)
        if here != ROOT and writer not in (None, line) and not (here / word).exists():
            assert _run(writer)[0] == 0, writer
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = cli.main([*words[1:], "--quiet"])
        except SystemExit as exit_:
            status = exit_.code
    return status or 0, out.getvalue(), err.getvalue()


def _writer_of(name: str) -> str | None:
    """The README command that writes ``name`` with ``--out`` or ``--export``, if one
    does."""
    for line in [c for c, _ in CONSOLE] + [line for _, line in SH]:
        words = shlex.split(line)
        for option in ("--out", "--export"):
            if option in words and words[words.index(option) + 1] == name:
                return line
    return None


def _unit(text: str) -> float:
    """One unit of the last digit of a printed number."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def _same_line(actual: str, expected: str) -> bool:
    """The text alike (runs of spaces aside) and every number to its last printed digit,
    except one the README writes ``~N``: an iteration count, which follows the machine's
    round-off (a root finder's 20 modal analyses were 22 under OPENBLAS_CORETYPE=Prescott)."""
    free = {i for i, m in enumerate(NUMBER.finditer(expected))
            if m.start() and expected[m.start() - 1] == "~"}
    expected = re.sub(r"~(?=[-+]?[\d.])", "", expected)
    words = [NUMBER.split(actual), NUMBER.split(expected)]
    if [" ".join(w.split()) for w in words[0]] != [" ".join(w.split()) for w in words[1]]:
        return False
    for i, (got, shown) in enumerate(zip(NUMBER.findall(actual), NUMBER.findall(expected),
                                         strict=True)):
        if i in free:
            continue
        a, e = float(got), float(shown)
        if abs(a) < ZERO and abs(e) < ZERO:
            continue
        if not math.isclose(a, e, rel_tol=1e-12, abs_tol=1.000001 * _unit(shown)):
            return False
    return True


def _matches(actual: list[str], expected: list[str]) -> bool:
    """``actual`` lines against ``expected``, where a ``...`` line is any lines."""
    if "..." not in expected:
        return len(actual) == len(expected) and all(map(_same_line, actual, expected))
    cut = expected.index("...")
    head, rest = expected[:cut], expected[cut + 1:]
    if len(actual) < len(head) or not all(map(_same_line, actual[:len(head)], head)):
        return False
    return any(_matches(actual[start:], rest) for start in range(len(head), len(actual) + 1))


def _check_output(command: str, out: str, expected: str) -> None:
    got, shown = out.rstrip("\n").split("\n"), expected.rstrip("\n").split("\n")
    assert _matches(got, shown), (f"{command}: the README shows other output; it prints\n"
                                  + out)


def _files(line: str) -> list[str]:
    """The files a command promises to write (its --csv, --plot, --out and --export)."""
    words = shlex.split(line)
    return [words[words.index(o) + 1] for o in ("--csv", "--plot", "--out", "--export")
            if o in words]


def _parser_commands() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    (choices,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(choices.choices)


def _with(option: str) -> set[str]:
    """The subcommands that take ``option``."""
    return {name for name, command in _parser_commands().items()
            if any(option in action.option_strings for action in command._actions)}


# ------------------------------------------------------------------ the tests
def test_an_iteration_count_written_with_a_tilde_is_not_pinned():
    line = "x = 7.3113632e+10 gives f_1 = 2.6 Hz (target 2.6 Hz, 22 modal analyses)"
    assert _same_line(line, line.replace("22", "~20"))
    assert not _same_line(line, line.replace("22", "20"))
    assert not _same_line(line, line.replace("22", "~20").replace("7.3113632", "7.3113637"))


def test_the_readme_has_what_the_test_reads():
    assert len(CONSOLE) >= 20 and len(SH) >= 4 and len(PYTHON) >= 5 and len(TOML) >= 4
    assert {"[chain]", "[beam]", "[link]", "[frame]"} <= {t.splitlines()[0] for t in TOML}
    assert len(JSON_KEYS) >= 20 and len(JSON_ENTRIES) >= 5 and len(CSV_COLUMNS) >= 12
    assert any(FAST.search(line) for lang, body, _ in _blocks() if lang == "sh"
               for line in body.splitlines())


def test_the_comparison_can_fail():
    """Numbers beyond their last printed digit, other words and missing lines all fail."""
    assert _same_line("  RMS  0.000813498 m", "RMS 0.000813499 m")  # one unit: round-off
    assert not _same_line("RMS 0.000813501 m", "RMS 0.000813498 m")
    assert not _same_line("RMS 0.000813498 m", "RMS 0.000813498 mm")
    assert not _same_line("t 2.5", "t 2.5 3")
    assert _same_line("error -8.88178e-16 m", "error 2.22045e-16 m")  # zero's round-off
    assert not _same_line("error 1e-6 m", "error 2.22045e-16 m")
    assert _matches(["a", "b", "c", "d"], ["a", "...", "d"])
    assert not _matches(["a", "b", "c"], ["a", "...", "d"])
    assert not _matches(["a", "b"], ["a", "b", "c"])


@pytest.mark.parametrize(("command", "expected"), CONSOLE, ids=[c[7:60] for c, _ in CONSOLE])
def test_every_console_command_prints_what_the_readme_shows(command, expected, tmp_path,
                                                             monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(command)
    assert status == 0, err
    _check_output(command, out, expected)
    for name in _files(command):
        assert (tmp_path / name).exists(), name


@pytest.mark.parametrize(("written", "line"), SH, ids=[w[7:60] for w, _ in SH])
def test_every_sh_command_runs(written, line, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(line)
    assert status == 0, err
    assert out.strip()
    for name in _files(line):  # the files a command promises exist
        assert (tmp_path / name).exists(), name


@pytest.mark.parametrize(("index", "code"), PYTHON, ids=[f"block{i}" for i, _ in PYTHON])
def test_every_python_block_runs(index, code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "readme"})
    expected = _output_of(index)
    if expected is not None:
        _check_output(f"python block {index}", capsys.readouterr().out, expected)


@pytest.mark.parametrize("text", TOML, ids=lambda t: t.splitlines()[0])
def test_every_model_file_builds(text):
    system = parse_system(text, "README.md")
    modes = system.linear_model().modes()
    assert modes.natural_frequencies_hz[0] > 0


def _scalars(table, path=()):
    """(path, value) of every number and string of a parsed model file."""
    if isinstance(table, dict):
        for key, value in table.items():
            yield from _scalars(value, (*path, key))
    elif isinstance(table, list) and table and isinstance(table[0], dict):
        for i, value in enumerate(table):
            yield from _scalars(value, (*path, i))
    elif not isinstance(table, bool):
        yield path, table


def _dumps(data: dict) -> str:
    """A parsed model file as TOML again (tables, arrays of tables, scalars and lists)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = []

    def emit(table, name):
        plain = {k: v for k, v in table.items() if not isinstance(v, (dict, list))
                 or (isinstance(v, list) and not (v and isinstance(v[0], dict)))}
        lines.append(f"[{name}]")
        lines.extend(f"{k} = {value(v)}" for k, v in plain.items())
        for k, v in table.items():
            if isinstance(v, dict):
                emit(v, f"{name}.{k}")
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    lines.append(f"[[{name}.{k}]]")
                    lines.extend(f"{kk} = {value(vv)}" for kk, vv in item.items())

    (kind,) = data
    emit(data[kind], kind)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text", TOML, ids=lambda t: t.splitlines()[0])
def test_a_bad_value_is_named_by_the_key_the_file_wrote(text):
    """Every number of every README model file, made negative, and every name made
    unknown: the error is one the file's own key names (``[frame.members #1] from``,
    ``[link.sensor] position``), never a builder's parameter (``start``, ``sensor_mass``)."""
    data = tomllib.loads(text)
    named = 0
    for path, original in _scalars(data):
        if path[-1] == "name" or path[-2:-1] == ("nodes",):
            continue  # labels, and coordinates (a node's table names it)
        bad = "nowhere" if isinstance(original, str) else -1.0
        copy = tomllib.loads(text)
        table = copy
        for key in path[:-1]:
            table = table[key]
        table[path[-1]] = [bad] * len(original) if isinstance(original, list) else bad
        try:
            parse_system(_dumps(copy), "model.toml").linear_model()
        except ResvibError as error:
            message = str(error)
            key = str(path[-1])
            assert re.search(rf"(\] |^){re.escape(key)}(\[\d+\])? = ", message.split(": ", 1)[1]), \
                (path, message)
            named += 1
    assert named >= 3


def test_json_table_covers_every_command():
    assert {shlex.split(c)[1] for c, _ in JSON_KEYS} == _with("--json")


@pytest.mark.parametrize(("command", "keys"), JSON_KEYS, ids=[c[7:60] for c, _ in JSON_KEYS])
def test_json_keys_are_the_documented_ones(command, keys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(command.replace("FILE", "out.csv"))
    assert status == 0, err
    data = json.loads(out)
    assert list(data) == keys
    assert list(data)[0] == "inputs" and data["inputs"]["command"] == shlex.split(command)[1]


@pytest.mark.parametrize(("command", "key", "keys"), JSON_ENTRIES,
                         ids=[c[7:60] for c, _, _ in JSON_ENTRIES])
def test_json_list_entries_are_the_documented_ones(command, key, keys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(command)
    assert status == 0, err
    entries = json.loads(out)[key]
    assert entries and all(list(entry) == keys for entry in entries)


def test_csv_table_covers_every_command():
    assert {shlex.split(c)[1] for c, _ in CSV_COLUMNS} == _with("--csv")


@pytest.mark.parametrize(("command", "columns"), CSV_COLUMNS,
                         ids=[c[7:60] for c, _ in CSV_COLUMNS])
def test_csv_columns_are_the_documented_ones(command, columns, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = _run(command.replace("FILE", "out.csv"))
    assert status == 0, err
    header = (tmp_path / "out.csv").read_text(encoding="utf-8").splitlines()[0]
    assert header.split(",") == columns


def _ci_recipes() -> set[str]:
    """The ``resvib ...`` commands of the Makefile targets that ``.ci/run`` makes: CI runs
    each of them there, from a fresh clone (``make run``: ``reproduce all --workers 2 --out
    report``, about 200 s of CPU, which ``make test`` would otherwise compute a second
    time after the golden test's own reproductions)."""
    targets = re.findall(r"^make (\S+)$", (ROOT / ".ci" / "run").read_text(), re.MULTILINE)
    makefile = (ROOT / "Makefile").read_text()
    found = set()
    for target in targets:
        recipe = re.search(rf"^{re.escape(target)}:.*\n((?:\t.*\n)+)", makefile, re.MULTILINE)
        for line in recipe.group(1).splitlines() if recipe else []:
            if line.strip().startswith("$(BIN)/resvib "):
                found.add(line.strip().removeprefix("$(BIN)/"))
    return found


def test_the_readme_s_reproduce_all_is_what_ci_runs():
    """The one prose command left to CI (``make run``) is the README's, word for word."""
    assert "resvib reproduce all --workers 2 --out report" in _ci_recipes()
    assert "`resvib reproduce all --workers 2 --out report`" in FENCE.sub("", README)


def _prose_commands() -> list[str]:
    """The concrete ``resvib ...`` commands written inline in the prose that no block or
    table runs (a word in capitals, or ``...``, is a placeholder: not concrete), nor CI's
    ``make`` targets (:func:`_ci_recipes`)."""
    prose = FENCE.sub("", README)
    tested = ({c for c, _ in CONSOLE} | {w for w, _ in _sh()} | {c for c, _ in JSON_KEYS}
              | {c for c, _, _ in JSON_ENTRIES} | {c for c, _ in CSV_COLUMNS}
              | _ci_recipes())
    spans = set(re.findall(r"`(resvib [^`]+)`", prose))
    return sorted(s for s in spans - tested
                  if "..." not in s and not re.search(r"\b[A-Z]{2,}\b", s))


def test_prose_commands_are_found():
    assert "resvib models show composite-0-90" in _prose_commands()


@pytest.mark.parametrize("command", _prose_commands(), ids=lambda c: c[7:60])
def test_every_prose_command_runs(command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(command)
    assert status == 0, err
    assert out.strip()


def test_every_file_the_readme_names_exists():
    tops = {p.name for p in ROOT.iterdir()} - {"report"}
    named = set(re.findall(r"`([\w.-]+(?:/[\w.-]+)+)`", README))
    named |= set(re.findall(r"\]\(([\w./-]+)\)", README))
    checked = [n for n in named if n.split("/")[0] in tops and "_build" not in n]
    assert len(checked) >= 8
    missing = [n for n in checked if not (ROOT / n).exists()]
    assert not missing, missing
