"""``jaxhsv linearize --json``: each mode says whether it is stable.

The ``stable`` flag and ``max_real_part`` are checked against an independent eigen-decomposition
(numpy) of the A matrix printed in the same JSON, so they cannot merely echo the classifier.
"""

import json

import numpy as np
import pytest

from jaxhsv.cli import main


def _linearize(capsys, *args):
    rc = main(["linearize", *args, "--json"])
    assert rc == 0
    return json.loads(capsys.readouterr().out)


def _check_modes(d):
    lam = np.linalg.eigvals(np.asarray(d["A"]))
    assert set(d["stability"]) == {m["name"] for m in d["modes"]}
    for m in d["modes"]:
        ev = np.array([complex(*e) for e in m["eigenvalues"]])
        # every eigenvalue of the mode is an eigenvalue of A (numpy, independent of the classifier)
        for e in ev:
            assert np.min(np.abs(lam - e)) <= 1e-6 * max(1.0, abs(e)), (m["name"], e)
        assert m["max_real_part"] == pytest.approx(float(ev.real.max()), abs=0.0)
        assert m["stable"] is bool(ev.real.max() < 0)
        assert d["stability"][m["name"]] is m["stable"]


def test_parker_com_modes_say_stable(capsys):
    d = _linearize(capsys, "--model", "parker-com", "--mach", "8")
    _check_modes(d)
    # Parker's rigid COM: unstable short period (a real pole near +2.6 1/s, Parker et al. 2007)
    assert d["stability"]["short_period"] is False
    assert "phugoid" in d["stability"]


@pytest.mark.slow
def test_default_vehicle_phugoid_stability_reported(capsys):
    """Default model and vehicle (FPM, calibrated) at Table 7: the phugoid's flag is present and
    true, but its real part is within 1e-3 1/s of the axis (regression of the finding reported
    in docs/analysis.md and the report: stable, marginally; the paper finds it unstable)."""
    d = _linearize(capsys, "--mach", "8", "--altitude-ft", "85000")
    _check_modes(d)
    ph = next(m for m in d["modes"] if m["name"] == "phugoid")
    assert ph["stable"] is True
    assert -1e-3 < ph["max_real_part"] < 0
    assert d["stability"]["short_period"] is False
