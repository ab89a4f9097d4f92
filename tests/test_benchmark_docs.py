"""docs/performance.md is generated from benchmarks/results/*.json and docs/performance_notes.md
by ``python -m benchmarks.docs``; ``--check`` fails, naming the section, when the page is stale."""

import json
import os
import shutil
import subprocess
import sys

import pytest
from _helpers import ROOT


RESULTS = os.path.join(ROOT, "benchmarks", "results")


def _docs(*args):
    return subprocess.run([sys.executable, "-m", "benchmarks.docs", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


@pytest.fixture
def copy(tmp_path):
    """Temporary copies of the results folder, the notes and the committed page."""
    res = tmp_path / "results"
    shutil.copytree(RESULTS, res)
    notes = tmp_path / "notes.md"
    shutil.copy(os.path.join(ROOT, "docs", "performance_notes.md"), notes)
    page = tmp_path / "performance.md"
    shutil.copy(os.path.join(ROOT, "docs", "performance.md"), page)
    return res, notes, page


def _args(res, notes, page):
    return ["--results", str(res), "--notes", str(notes), "--page", str(page)]


def test_committed_page_is_current():
    p = _docs("--check")
    assert p.returncode == 0, p.stderr


def test_check_fails_after_a_results_number_changes(copy):
    res, notes, page = copy
    assert _docs("--check", *_args(res, notes, page)).returncode == 0
    path = res / "fpm.json"
    data = json.loads(path.read_text())
    row = data["results"][0]
    row["run_s"] *= 2.0
    row["throughput_per_s"] = row["n"] / row["run_s"]
    path.write_text(json.dumps(data, indent=2))
    p = _docs("--check", *_args(res, notes, page))
    assert p.returncode == 1
    assert "section differs: ## fpm:" in p.stderr
    assert "## compile:" not in p.stderr  # only the changed topic is named
    # regenerating makes it current again, and the new number is on the page
    assert _docs(*_args(res, notes, page)).returncode == 0
    assert _docs("--check", *_args(res, notes, page)).returncode == 0
    assert f"| `{row['name']}` |" in page.read_text()


def test_check_fails_after_the_notes_change(copy):
    res, notes, page = copy
    notes.write_text(notes.read_text() + "\n- one more note\n")
    p = _docs("--check", *_args(res, notes, page))
    assert p.returncode == 1 and "section differs: ## Notes:" in p.stderr


def test_page_without_a_results_file_and_with_a_new_topic(copy):
    res, notes, page = copy
    (res / "research.json").unlink(missing_ok=True)
    (res / "fpm_quick.json").write_text(json.dumps({"machine": {}, "results": []}))
    (res / "zz_new.json").write_text(json.dumps({
        "machine": {"cpu_count": 2, "time": "T", "load_avg_1min": 0.5},
        "results": [{"name": "r", "n": 10, "run_s": 0.5, "compile_s": 1.25, "baseline": "loop",
                     "baseline_s": 2.0, "ratio": 4.0, "same_work": False,
                     "target": ">= 3x", "meets_target": True}]}))
    assert _docs(*_args(res, notes, page)).returncode == 0
    text = page.read_text()
    assert "No results yet: `python -m benchmarks.run --only research`" in text
    assert "fpm_quick" not in text  # smoke runs are not on the page
    new = text.split("## zz_new:")[1].split("\n## ")[0]
    assert "`python -m benchmarks.run --only zz_new`" in new
    assert "| `r` | 10 | 1.25 s | 500 ms | b1: 2.00 s (other work) | 4.00x | >= 3x | yes |" in new
    assert "- b1: loop" in new and "load average 0.50" in new
    body = notes.read_text().split("-->", 1)[1].strip()  # less the notes' editing hint
    assert text.rstrip().endswith(body) and "<!-- Hand-written" not in text


def test_bad_results_folder_is_one_line_error(tmp_path):
    p = _docs("--check", "--results", str(tmp_path / "nope"))
    assert p.returncode == 2 and "--results" in p.stderr and "Traceback" not in p.stderr
