"""Every option of every CLI command given a bad value: non-numeric, out of range (e.g. negative
where positive is needed), NaN/inf, an unknown choice, a missing input file, an output path that
cannot be written. Each must exit with status 2 and one line on stderr (``jaxhsv CMD: error:
...``), no traceback, and write nothing. A coverage check makes sure every value-taking option of
every command has a case here.

Cheap: every case is rejected before any model is compiled (in-process ``main``; the physics
model's cases fail while reading the arguments or the vehicle).
"""

import argparse
import os

import pytest

from jaxhsv.cli import build_parser, main


MISSING = "missing.json"
MALFORMED = "malformed.json"  # written by the test: not JSON
BLOCKED = "afile/out.npz"  # 'afile' is a regular file (written by the test): no folder there
BAD = {"num": "abc", "nan": "nan", "inf": "inf", "choice": "bogus"}

P = ["--model", "parker-com"]
FORCES = ["forces", "--mach", "8", "--altitude-ft", "85000", "--alpha-deg", "1",
          "--delta-e-deg", "5", "--phi", "0.4"]
ENV = ["envelope", *P, "--mach", "7", "8", "--altitude-ft", "8e4", "9e4", "--grid", "2", "2",
       "--out", "e.npz"]
DB = ["database", "--preset", "table1", "--samples", "10", "--out", "db.npz", *P]
FIT = ["fit", "--database", MISSING, "--out", "c.json"]
UNC = ["uncertainty", "--mach", "8", "--samples", "4", "--vary", "m=5"]
SENS = ["sensitivity", "--wrt", "x_cg"]


def _condition(cmd, base):
    """Cases of the condition/trim options shared by trim, linearize, simulate, sensitivity."""
    return [
        (cmd, "--model", [*base, "--model", "bogus"]),
        (cmd, "--mach", [*base, "--mach", "abc"]),
        (cmd, "--mach", [*base, "--mach", "0.5"]),
        (cmd, "--mach", [*base, "--mach", "nan"]),
        (cmd, "--velocity-fps", [*base, "--velocity-fps", "-10"]),
        (cmd, "--velocity-fps", [*base, "--velocity-fps", "inf"]),
        (cmd, "--altitude-ft", [*base, "--altitude-ft", "1e7"]),
        (cmd, "--altitude-ft", [*base, "--altitude-ft", "nan"]),
        (cmd, "--vehicle", [*base, "--model", "fpm", "--vehicle", MISSING]),
        (cmd, "--vehicle", [*base, "--model", "fpm", "--vehicle", MALFORMED]),
        (cmd, "--set", [*base, "--model", "fpm", "--set", "nosuch=1"]),
        (cmd, "--set", [*base, "--model", "fpm", "--set", "m=abc"]),
        (cmd, "--coeffs", [*base, "--model", "fitted-com", "--coeffs", MISSING]),
        (cmd, "--guess", [*base, "--guess", "1,2"]),
        (cmd, "--guess", [*base, "--guess", "a,b,c"]),
        (cmd, "--guess", [*base, "--guess", "20,0,0.5"]),
        (cmd, "--guess", [*base, "--guess", "1,5,nan"]),
        (cmd, "--max-steps", [*base, "--max-steps", "0"]),
        (cmd, "--max-steps", [*base, "--max-steps", "abc"]),
        (cmd, "--solver", [*base, "--solver", "bogus"]),
    ]


def _dist(cmd, base):
    return [
        (cmd, "--coordinator", [*base, "--coordinator", "nohost", "--num-processes", "2",
                                "--process-id", "0"]),
        (cmd, "--num-processes", [*base, "--coordinator", "127.0.0.1:1234",
                                  "--num-processes", "0", "--process-id", "0"]),
        (cmd, "--process-id", [*base, "--coordinator", "127.0.0.1:1234", "--num-processes",
                               "2", "--process-id", "-1"]),
        (cmd, "--local-processes", [*base, "--local-processes", "0"]),
        (cmd, "--heartbeat-timeout", [*base, "--heartbeat-timeout", "nan"]),
        (cmd, "--heartbeat-timeout", [*base, "--heartbeat-timeout", "-1"]),
    ]


CASES = [
    # vehicle
    ("vehicle", "--vehicle", ["vehicle", "--vehicle", MISSING]),
    ("vehicle", "--vehicle", ["vehicle", "--vehicle", MALFORMED]),
    ("vehicle", "--set", ["vehicle", "--set", "nosuch=1"]),
    ("vehicle", "--set", ["vehicle", "--set", "m=-5"]),
    ("vehicle", "--set", ["vehicle", "--set", "m=nan"]),
    ("vehicle", "--write", ["vehicle", "--write", BLOCKED]),
    ("vehicle", "--write", ["vehicle", "--write", "."]),
    ("vehicle", "--base", ["vehicle", "--base", "bogus"]),
    # forces
    ("forces", "--mach", [*FORCES, "--mach", "0.5"]),
    ("forces", "--mach", [*FORCES, "--mach", "abc"]),
    ("forces", "--altitude-ft", [*FORCES, "--altitude-ft", "1e7"]),
    ("forces", "--alpha-deg", [*FORCES, "--alpha-deg", "nan"]),
    ("forces", "--alpha-deg", [*FORCES, "--alpha-deg", "abc"]),
    ("forces", "--delta-e-deg", [*FORCES, "--delta-e-deg", "inf"]),
    ("forces", "--phi", [*FORCES, "--phi", "-1"]),
    ("forces", "--phi", [*FORCES, "--phi", "nan"]),
    ("forces", "--eta", [*FORCES, "--eta", "nan", "0", "0"]),
    ("forces", "--eta", [*FORCES, "--eta", "0", "0"]),
    ("forces", "--eta-dot", [*FORCES, "--eta-dot", "0", "inf", "0"]),
    ("forces", "--q-deg-s", [*FORCES, "--q-deg-s", "nan"]),
    ("forces", "--vehicle", [*FORCES, "--vehicle", MISSING]),
    ("forces", "--set", [*FORCES, "--set", "nosuch=1"]),
    # modes
    ("modes", "--vehicle", ["modes", "--vehicle", MISSING]),
    ("modes", "--set", ["modes", "--set", "nosuch=1"]),
    ("modes", "--out-dir", ["modes", "--out-dir", "afile"]),
    ("modes", "--out-dir", ["modes", "--out-dir", "afile/sub"]),
    # trim / linearize / simulate / sensitivity
    *_condition("trim", ["trim", *P]),
    *_condition("linearize", ["linearize", *P]),
    ("linearize", "--input", ["linearize", *P, "--input", "foo"]),
    ("linearize", "--output", ["linearize", *P, "--output", "bar"]),
    ("linearize", "--plot", ["linearize", *P, "--plot", "afile/pz.png"]),
    ("linearize", "--plot", ["linearize", *P, "--plot", "pz.nosuchformat"]),
    *_condition("simulate", ["simulate", *P]),
    ("simulate", "--duration", ["simulate", *P, "--duration", "-1"]),
    ("simulate", "--duration", ["simulate", *P, "--duration", "nan"]),
    ("simulate", "--dt", ["simulate", *P, "--dt", "0"]),
    ("simulate", "--dt", ["simulate", *P, "--dt", "abc"]),
    ("simulate", "--input", ["simulate", *P, "--input", "bogus"]),
    ("simulate", "--channel", ["simulate", *P, "--channel", "bogus"]),
    ("simulate", "--amplitude", ["simulate", *P, "--amplitude", "inf"]),
    ("simulate", "--t-on", ["simulate", *P, "--t-on", "nan"]),
    ("simulate", "--width", ["simulate", *P, "--input", "doublet", "--width", "-1"]),
    ("simulate", "--width", ["simulate", *P, "--width", "nan"]),
    ("simulate", "--csv", ["simulate", *P, "--csv", "afile/sim.csv"]),
    ("simulate", "--csv", ["simulate", *P, "--csv", "."]),
    ("simulate", "--figure", ["simulate", *P, "--figure", "afile/sim.png"]),
    ("simulate", "--figure", ["simulate", *P, "--figure", "sim.nosuchformat"]),
    ("simulate", "--feedback", ["simulate", *P, "--feedback", "bogus"]),
    ("simulate", "--lqr-max-dev", ["simulate", *P, "--lqr-max-dev", "V=10"]),
    ("simulate", "--lqr-max-dev", ["simulate", *P, "--feedback", "lqr", "--lqr-max-dev",
                                   "V=abc"]),
    ("simulate", "--lqr-max-dev", ["simulate", *P, "--feedback", "lqr", "--lqr-max-dev",
                                   "nosuch=1"]),
    *_condition("sensitivity", SENS),
    ("sensitivity", "--model", [*SENS, "--model", "parker-com"]),
    ("sensitivity", "--wrt", ["sensitivity", "--wrt", "nosuch"]),
    ("sensitivity", "--wrt", ["sensitivity", "--wrt", "x_cg", "--wrt", "x_cg"]),
    ("sensitivity", "--solver", [*SENS, "--solver", "newton"]),
    # envelope
    ("envelope", "--model", [*ENV, "--model", "bogus"]),
    ("envelope", "--mach", [*ENV, "--mach", "0.5", "8"]),
    ("envelope", "--mach", [*ENV, "--mach", "abc", "8"]),
    ("envelope", "--mach", [*ENV, "--mach", "9", "8"]),
    ("envelope", "--altitude-ft", [*ENV, "--altitude-ft", "1e7", "2e7"]),
    ("envelope", "--altitude-ft", [*ENV, "--altitude-ft", "nan", "9e4"]),
    ("envelope", "--grid", [*ENV, "--grid", "0", "2"]),
    ("envelope", "--grid", [*ENV, "--grid", "2", "abc"]),
    ("envelope", "--out", [*ENV, "--out", BLOCKED]),
    ("envelope", "--out", [*ENV, "--out", "."]),
    ("envelope", "--vehicle", [*ENV, "--model", "fpm", "--vehicle", MISSING]),
    ("envelope", "--set", [*ENV, "--set", "m=1"]),
    ("envelope", "--coeffs", [*ENV, "--model", "fitted-com", "--coeffs", MALFORMED]),
    ("envelope", "--mat", [*ENV, "--mat", "e.txt"]),
    ("envelope", "--mat", [*ENV, "--mat", "afile/e.mat"]),
    ("envelope", "--plot", [*ENV, "--plot", "maps.nosuchformat"]),
    ("envelope", "--chunk-altitudes", [*ENV, "--chunk-altitudes", "0"]),
    ("envelope", "--chunk-altitudes", [*ENV, "--chunk-altitudes", "abc"]),
    *_dist("envelope", ENV),
    # uncertainty
    ("uncertainty", "--model", [*UNC, "--model", "parker-com"]),
    ("uncertainty", "--mach", [*UNC, "--mach", "0.5"]),
    ("uncertainty", "--mach", [*UNC, "--mach", "nan"]),
    ("uncertainty", "--altitude-ft", [*UNC, "--altitude-ft", "1e7"]),
    ("uncertainty", "--samples", [*UNC, "--samples", "0"]),
    ("uncertainty", "--samples", [*UNC, "--samples", "abc"]),
    ("uncertainty", "--vary", [*UNC, "--vary", "nosuch=5"]),
    ("uncertainty", "--vary", [*UNC, "--vary", "m=-5"]),
    ("uncertainty", "--seed", [*UNC, "--seed", "abc"]),
    ("uncertainty", "--vehicle", [*UNC, "--vehicle", MISSING]),
    ("uncertainty", "--set", [*UNC, "--set", "nosuch=1"]),
    ("uncertainty", "--out", [*UNC, "--out", BLOCKED]),
    ("uncertainty", "--plot", [*UNC, "--plot", "afile/u.png"]),
    ("uncertainty", "--chunk-size", [*UNC, "--chunk-size", "0"]),
    # database
    ("database", "--preset", ["database", "--preset", "bogus", "--samples", "10", "--out",
                              "db.npz", *P]),
    ("database", "--spec", ["database", "--spec", MISSING, "--samples", "10", "--out",
                            "db.npz", *P]),
    ("database", "--samples", [*DB, "--samples", "0"]),
    ("database", "--samples", [*DB, "--samples", "abc"]),
    ("database", "--out", [*DB, "--out", BLOCKED]),
    ("database", "--seed", [*DB, "--seed", "abc"]),
    ("database", "--seed", [*DB, "--seed", "-1"]),
    ("database", "--method", [*DB, "--method", "bogus"]),
    ("database", "--speed", [*DB, "--speed", "bogus"]),
    ("database", "--mach", [*DB, "--speed", "Ma", "--mach", "0.5", "8"]),
    ("database", "--altitude", [*DB, "--altitude", "1e7", "2e7"]),
    ("database", "--altitude", [*DB, "--altitude", "nan", "9e4"]),
    ("database", "--model", [*DB, "--model", "bogus"]),
    ("database", "--vehicle", [*DB, "--model", "fpm", "--vehicle", MISSING]),
    ("database", "--set", [*DB, "--model", "fpm", "--set", "nosuch=1"]),
    ("database", "--chunk-size", [*DB, "--chunk-size", "0"]),
    *_dist("database", DB),
    # fit
    ("fit", "--database", FIT),
    ("fit", "--database", ["fit", "--database", MALFORMED, "--out", "c.json"]),
    ("fit", "--out", [*FIT[:-1], BLOCKED]),
    ("fit", "--method", [*FIT, "--method", "bogus"]),
    ("fit", "--terms", [*FIT, "--terms", "bogus"]),
    ("fit", "--terms", [*FIT, "--terms", MALFORMED]),
    ("fit", "--anchor-point", [*FIT, "--trim-anchor", "--anchor-point", "nan", "85000"]),
    ("fit", "--anchor-weight", [*FIT, "--anchor-weight", "-1"]),
    ("fit", "--vehicle", [*FIT, "--trim-anchor", "--vehicle", MISSING]),
    ("fit", "--set", [*FIT, "--trim-anchor", "--set", "nosuch=1"]),
    ("fit", "--holdout", [*FIT, "--holdout", "2"]),
    ("fit", "--holdout", [*FIT, "--holdout", "nan"]),
    ("fit", "--ridge", [*FIT, "--ridge", "-1"]),
    ("fit", "--seed", [*FIT, "--seed", "abc"]),
    # reproduce
    ("reproduce", "--out", ["reproduce", "--out", "afile"]),
    ("reproduce", "--out", ["reproduce", "--out", "afile/sub"]),
    ("reproduce", "--vehicle", ["reproduce", "--vehicle", MISSING]),
    ("reproduce", "--set", ["reproduce", "--set", "nosuch=1"]),
]


def _commands():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return set(sub.choices)


# Only the commands this installation registers (a command module not built yet is skipped).
CASES = [c for c in CASES if c[0] in _commands()]


def _value_options():
    """(command, option) of every option that takes a value, from the parser itself."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = set()
    for cmd, sp in sub.choices.items():
        for a in sp._actions:
            if a.option_strings and a.nargs != 0 and a.dest != "help":
                out.add((cmd, a.option_strings[-1]))
    return out


def test_every_option_has_a_bad_value_case():
    covered = {(cmd, opt) for cmd, opt, _ in CASES}
    assert sorted(_value_options() - covered) == []


@pytest.mark.parametrize("cmd, opt, argv", CASES, ids=[" ".join(a) for _, _, a in CASES])
def test_bad_option_value_is_one_line(cmd, opt, argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / MALFORMED).write_text("{ this is not json")
    (tmp_path / "afile").write_text("a file, not a folder")
    before = sorted(os.listdir(tmp_path))
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse
        rc = exc.code
    out = capsys.readouterr()
    assert rc == 2, out.err
    assert "Traceback" not in out.err
    lines = [ln for ln in out.err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"jaxhsv {cmd}: error: "), out.err
    assert sorted(os.listdir(tmp_path)) == before
    if cmd == "fit" and opt != "--database":  # its own option's error, not the missing file
        assert "--database" not in lines[0], lines[0]
