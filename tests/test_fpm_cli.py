"""``jaxhsv forces`` CLI (issue 4)."""

import json

import pytest

from jaxhsv.cli import main


def test_forces_bad_input_exit_2(capsys):
    rc = main(["forces", "--mach", "0.5", "--altitude-ft", "85000", "--alpha-deg", "1",
               "--delta-e-deg", "5", "--phi", "0.5"])
    assert rc == 2
    assert "--mach" in capsys.readouterr().err
    rc = main(["forces", "--mach", "8", "--altitude-ft", "85000", "--alpha-deg", "1",
               "--delta-e-deg", "5", "--phi", "-1", "--vehicle", "literature"])
    assert rc == 2
    assert "phi" in capsys.readouterr().err


@pytest.mark.slow
def test_forces_json_keys(capsys):
    rc = main(["forces", "--mach", "8", "--altitude-ft", "85000", "--alpha-deg", "1",
               "--delta-e-deg", "5", "--phi", "0.5", "--eta", "0.1", "0", "0",
               "--vehicle", "literature", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for k in ("L", "D", "T", "M", "N", "regime", "regime_names"):
        assert k in out
    assert len(out["N"]) == 3 and out["regime"] == 0 and out["regime_names"] == ["OK"]
    assert 5000 < out["L"] < 20000 and out["D"] > 0
