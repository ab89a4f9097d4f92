"""The code blocks of README.md and docs/*.md stay true: every fenced block either runs here or
is marked illustrative by an HTML comment ``<!-- illustrative -->`` on the line before it.

- ```python blocks of docs/*.md run in a subprocess (float64, the suite's compilation cache);
  README's run in tests/test_readme.py.
- ```json blocks parse.
- shell blocks (```bash, ```sh, ```console, or no language) whose commands all start with
  ``jaxhsv `` run one after another in one empty folder; each command must exit 0. Blocks that
  build the physics-based model are slow-marked, the cheap ones run in the fast suite.

A block that is none of these (another program, a usage synopsis with ``[--option]``
placeholders) has to be marked illustrative; test_every_block_runs_or_is_illustrative says
which.
"""

import json
import os
import re
import shlex
import subprocess
import sys

import pytest
from _helpers import ROOT


ILLUSTRATIVE = "<!-- illustrative -->"
_FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.S | re.M)
_SHELL = {"", "bash", "sh", "shell", "console"}
# a usage synopsis, not a command line: [--opt], {a,b}, a|b, FILE / DIR / ... placeholders
_SYNOPSIS = re.compile(r"\[-|\{[\w,-]+\}|\w\|\w|\.\.\.|…|\b(FILE|DIR|SPEC|NAME=VALUE)\b")
# what makes a Python block or a command slow: building and compiling the physics-based model
_SLOW_PY = ("PhysicsModel", "vehicle_sweep", "get_model", "trim(", "linearize(", "sensitivity(",
            "simulate(", "scramjet_engine")
_COM = re.compile(r"--model[ =](paper-com|parker-com|fitted-com|fitted-com-extended)\b")


def _doc_files():
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _blocks():
    """(file, line, language, code, illustrative) for every fenced block."""
    out = []
    for path in _doc_files():
        text = path.read_text()
        for m in _FENCE.finditer(text):
            before = text[: m.start()].rstrip().rsplit("\n", 1)[-1].strip()
            line = text.count("\n", 0, m.start()) + 1
            lang = m.group(1).strip().lower()
            out.append((path.relative_to(ROOT).as_posix(), line, lang, m.group(2),
                        before == ILLUSTRATIVE))
    return out


def _commands(lang, code):
    """The command lines of a shell block (continuations joined, comments dropped; for
    ```console only the ``$ `` lines)."""
    lines, cur = [], ""
    for raw in code.splitlines():
        if lang == "console" and not cur:  # a command starts at a prompt, the rest is output
            if not raw.startswith("$ "):
                continue
            raw = raw[2:]
        cur += raw.rstrip()
        if cur.endswith("\\"):
            cur = cur[:-1] + " "
            continue
        cmd = " ".join(re.sub(r"(^|\s)#.*$", "", cur).split())
        cur = ""
        if cmd:
            lines.append(cmd)
    return lines


def _kind(block):
    """'illustrative', 'readme-python', 'python', 'json', 'shell', or why it is none."""
    path, _, lang, code, illustrative = block
    if illustrative:
        return "illustrative"
    if lang == "python":
        return "readme-python" if path == "README.md" else "python"
    if lang == "json":
        return "json"
    if lang in _SHELL:
        cmds = _commands(lang, code)
        if not cmds:
            return "a shell block without commands"
        for cmd in cmds:
            if not cmd.startswith("jaxhsv "):
                return f"runs {cmd.split()[0]!r}, not jaxhsv"
            if _SYNOPSIS.search(cmd):
                return f"a usage synopsis ({cmd[:60]!r})"
        return "shell"
    return f"a ```{lang} block"


def _is_slow(block):
    _, _, lang, code, _ = block
    if lang == "python":
        return any(s in code for s in _SLOW_PY)
    if lang not in _SHELL:
        return False
    for cmd in _commands(lang, code):
        words = cmd.split()
        cheap = words[1:2] == ["vehicle"] or "--help" in words or _COM.search(cmd)
        if not cheap:
            return True
    return False


def _params(kind):
    return [
        pytest.param(b, id=f"{b[0]}:{b[1]}", marks=[pytest.mark.slow] if _is_slow(b) else [])
        for b in _blocks()
        if _kind(b) == kind
    ]


def _env():
    env = dict(os.environ, JAX_ENABLE_X64="1", MPLBACKEND="Agg")
    cache = os.environ.get("JAXHSV_CACHE_DIR", "off")  # the run's shared cache (conftest.py)
    if cache.lower() != "off":  # as tests/test_readme.py: load what other tests compiled
        env.update(JAX_COMPILATION_CACHE_DIR=cache, JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS="0")
    return env


def test_every_block_runs_or_is_illustrative():
    blocks = _blocks()
    assert len(blocks) > 10  # the scan finds the blocks
    bad = [f"{b[0]}:{b[1]}: {_kind(b)}" for b in blocks
           if _kind(b) not in ("illustrative", "readme-python", "python", "json", "shell")]
    assert bad == [], ("run these in the tests or mark them with " + ILLUSTRATIVE
                       + " on the line before the fence:\n" + "\n".join(bad))
    kinds = {_kind(b) for b in blocks}
    assert {"python", "json", "shell", "illustrative"} <= kinds, kinds


def test_classifier():
    """The classification itself: a synopsis, another program and a marked block."""
    assert _kind(("d.md", 1, "", "jaxhsv trim --model parker-com --json\n", False)) == "shell"
    assert _kind(("d.md", 1, "", "jaxhsv modes [--json]\n", False)).startswith("a usage")
    assert _kind(("d.md", 1, "bash", "make test\n", False)) == "runs 'make', not jaxhsv"
    assert _kind(("d.md", 1, "", "make test\n", True)) == "illustrative"
    assert _commands("console", "$ jaxhsv trim \\\n  --json  # note\n{...}\n") == [
        "jaxhsv trim --json"]
    assert not _is_slow(("d.md", 1, "", "jaxhsv trim --model parker-com\n", False))
    assert _is_slow(("d.md", 1, "", "jaxhsv trim --mach 8\n", False))
    text = "x\n\n" + ILLUSTRATIVE + "\n```python\nraise SystemExit(1)\n```\n"
    m = _FENCE.search(text)
    assert text[: m.start()].rstrip().rsplit("\n", 1)[-1].strip() == ILLUSTRATIVE


@pytest.mark.parametrize("block", _params("python"))
def test_docs_python_block_runs(block, tmp_path):
    path, line, _, code, _ = block
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, f"{path}:{line}\n{out.stderr[-3000:]}"


@pytest.mark.parametrize("block", _params("json"))
def test_docs_json_block_parses(block):
    path, line, _, code, _ = block
    try:
        json.loads(code)
    except json.JSONDecodeError as exc:
        pytest.fail(f"{path}:{line}: {exc}")


@pytest.mark.parametrize("block", _params("shell"))
def test_docs_cli_block_runs(block, tmp_path):
    path, line, lang, code, _ = block
    for cmd in _commands(lang, code):
        argv = [sys.executable, "-m", "jaxhsv", *shlex.split(cmd)[1:]]
        out = subprocess.run(argv, cwd=tmp_path, env=_env(), capture_output=True, text=True,
                             timeout=1800)
        assert out.returncode == 0, f"{path}:{line}: {cmd}\n{out.stderr[-3000:]}"
        assert out.stdout.strip() or any(tmp_path.iterdir()), f"{cmd}: no output"


def test_vehicle_docstring_nozzle_area_ratio():
    """The Vehicle docstring's A_n is the default the code uses (and docs/model.md's table)."""
    from jaxhsv.vehicle import Vehicle, calibrated_vehicle, literature_vehicle

    doc = re.search(r"A_n: .*?\[ours ([0-9.]+)", Vehicle.__doc__, flags=re.S)
    assert doc, "Vehicle docstring has no A_n entry"
    table = re.search(r"^\| A_n \| \*\*([0-9.]+)\*\*", (ROOT / "docs" / "model.md").read_text(),
                      flags=re.M)
    assert table, "docs/model.md has no A_n row"
    for veh in (literature_vehicle(), calibrated_vehicle()):
        assert float(doc.group(1)) == float(table.group(1)) == float(veh.A_n)
