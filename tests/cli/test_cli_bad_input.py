"""Table-driven bad input across the CLI sub-commands: every file option given
a missing and a malformed file, every number option an out-of-range or non-finite value. Each
must exit non-zero with one clear line (argparse usage errors: a usage block and then one
'error:' line), no traceback, and leave no file behind.

Cheap models only (Parker's COM), and every case is rejected before any model is compiled.
"""

import os

import pytest

from jaxhsv.cli import main


P = ["--model", "parker-com"]
MISSING = "missing.json"
MALFORMED = "malformed.json"  # written by the test: not JSON
JUNK_NPZ = "junk.npz"  # written by the test: not a zip

CASES = [
    # trim / linearize / simulate share the condition arguments
    ("trim", ["trim", *P, "--mach", "0.5"]),
    ("trim", ["trim", *P, "--mach", "nan"]),
    ("trim", ["trim", *P, "--altitude-ft", "1e7"]),
    ("trim", ["trim", *P, "--velocity-fps", "-10"]),
    ("trim", ["trim", "--model", "fitted-com", "--coeffs", MISSING]),
    ("trim", ["trim", "--model", "fitted-com", "--coeffs", MALFORMED]),
    ("linearize", ["linearize", *P, "--mach", "-3"]),
    ("linearize", ["linearize", *P, "--altitude-ft", "inf"]),
    ("linearize", ["linearize", "--model", "fitted-com", "--coeffs", MISSING]),
    ("linearize", ["linearize", "--model", "fitted-com", "--coeffs", MALFORMED]),
    ("simulate", ["simulate", *P, "--mach", "1.0"]),
    ("simulate", ["simulate", *P, "--duration", "-1"]),
    ("simulate", ["simulate", *P, "--dt", "0"]),
    ("simulate", ["simulate", *P, "--dt", "nan"]),
    ("simulate", ["simulate", *P, "--duration", "nan"]),
    ("simulate", ["simulate", *P, "--dt", "20"]),
    ("simulate", ["simulate", *P, "--amplitude", "inf"]),
    ("simulate", ["simulate", "--model", "fitted-com", "--coeffs", MALFORMED]),
    # envelope
    (
        "envelope",
        [
            "envelope",
            *P,
            "--mach",
            "7",
            "8",
            "--altitude-ft",
            "8e4",
            "9e4",
            "--grid",
            "0",
            "2",
            "--out",
            "e.npz",
        ],
    ),
    (
        "envelope",
        [
            "envelope",
            "--model",
            "fitted-com",
            "--coeffs",
            MALFORMED,
            "--mach",
            "7",
            "8",
            "--altitude-ft",
            "8e4",
            "9e4",
            "--grid",
            "2",
            "2",
            "--out",
            "e.npz",
        ],
    ),
    # database
    ("database", ["database", "--spec", MISSING, "--samples", "10", "--out", "db.npz", *P]),
    ("database", ["database", "--spec", MALFORMED, "--samples", "10", "--out", "db.npz", *P]),
    ("database", ["database", "--preset", "table1", "--samples", "0", "--out", "db.npz", *P]),
    (
        "database",
        [
            "database",
            "--preset",
            "table1",
            "--samples",
            "10",
            "--chunk-size",
            "0",
            "--out",
            "db.npz",
            *P,
        ],
    ),
    (
        "database",
        [
            "database",
            "--preset",
            "table1",
            "--samples",
            "10",
            "--speed",
            "Ma",
            "--mach",
            "0.5",
            "8",
            "--out",
            "db.npz",
            *P,
        ],
    ),
    (
        "database",
        [
            "database",
            "--preset",
            "table1",
            "--samples",
            "10",
            "--altitude",
            "1e7",
            "2e7",
            "--out",
            "db.npz",
            *P,
        ],
    ),
    # database / envelope: the multi-process options (rejected before any process starts)
    *[
        (cmd, [*base, *extra])
        for cmd, base in (
            (
                "database",
                ["database", "--preset", "table1", "--samples", "10", "--out", "db.npz", *P],
            ),
            (
                "envelope",
                [
                    "envelope",
                    *P,
                    "--mach",
                    "7",
                    "8",
                    "--altitude-ft",
                    "8e4",
                    "9e4",
                    "--grid",
                    "2",
                    "2",
                    "--out",
                    "e.npz",
                ],
            ),
        )
        for extra in (
            ["--local-processes", "0"],
            [
                "--local-processes",
                "2",
                "--coordinator",
                "127.0.0.1:1234",
                "--num-processes",
                "2",
                "--process-id",
                "0",
            ],
            ["--local-processes", "2", "--distributed"],
            ["--coordinator", "nohost", "--num-processes", "2", "--process-id", "0"],
            ["--coordinator", "127.0.0.1:99999", "--num-processes", "2", "--process-id", "0"],
            ["--coordinator", "127.0.0.1:1234", "--num-processes", "0", "--process-id", "0"],
            ["--coordinator", "127.0.0.1:1234", "--num-processes", "2", "--process-id", "2"],
            ["--coordinator", "127.0.0.1:1234", "--num-processes", "2", "--process-id", "-1"],
            ["--coordinator", "127.0.0.1:1234", "--num-processes", "2"],
            ["--distributed", "--process-id", "0"],
            ["--heartbeat-timeout", "0"],
            ["--heartbeat-timeout", "nan"],
        )
    ],
    (
        "envelope",
        [
            "envelope",
            *P,
            "--mach",
            "7",
            "8",
            "--altitude-ft",
            "8e4",
            "9e4",
            "--grid",
            "2",
            "2",
            "--out",
            "e.npz",
            "--chunk-altitudes",
            "0",
        ],
    ),
    # fit
    ("fit", ["fit", "--database", MISSING, "--out", "c.json"]),
    ("fit", ["fit", "--database", MALFORMED, "--out", "c.json"]),
    ("fit", ["fit", "--database", JUNK_NPZ, "--out", "c.json"]),
    # forces (physics-based model: every case must be rejected before it compiles)
    ("forces", ["forces", "--mach", "0.5"]),
    ("forces", ["forces", "--altitude-ft", "1e7"]),
    ("forces", ["forces", "--phi", "-1"]),
    ("forces", ["forces", "--alpha-deg", "nan"]),
]


@pytest.mark.parametrize("cmd, argv", CASES, ids=[" ".join(a) for _, a in CASES])
def test_bad_input_is_one_clear_line(cmd, argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / MALFORMED).write_text("{ this is not json")
    (tmp_path / JUNK_NPZ).write_bytes(b"PK\x03\x04 truncated")
    before = sorted(os.listdir(tmp_path))
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse usage error
        rc = exc.code
    err = capsys.readouterr().err
    assert rc not in (0, None), err
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith(f"jaxhsv {cmd}: error: ")]
    assert len(errors) == 1, err
    if not lines[0].startswith("usage:"):
        assert len(lines) == 1, err
    assert sorted(os.listdir(tmp_path)) == before
