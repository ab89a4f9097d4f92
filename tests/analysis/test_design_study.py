"""examples/design_study.py (--quick): SLSQP on exact design sensitivities and on finite
differences of re-solved trims; the results file against a fresh trim of the final vehicle, the
two first gradients against each other, and the failure path (docs/design_study.md)."""

import json

import numpy as np
import pytest
from _helpers import load_script

from jaxhsv.analysis import classify_modes, linearize, trim
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.units import RAD
from jaxhsv.vehicle import apply_overrides, calibrated_vehicle


def _example():
    return load_script("examples/design_study.py")


def _strict(text):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


@pytest.mark.slow
def test_quick_study_json(tmp_path):
    out = tmp_path / "study.json"
    _example().main(["--quick", "--json", str(out)])
    res = _strict(out.read_text())
    exact, fd = res["runs"]
    assert (exact["method"], fd["method"]) == ("exact", "fd")
    names = res["problem"]["parameters"]
    assert len(names) == 2
    for r in (exact, fd):
        assert r["iterations"] >= 1 and r["trims"] >= 1 and r["failed_trims"] == 0
    assert exact["sensitivity_calls"] == exact["trims"] >= 2
    assert fd["sensitivity_calls"] == 0
    # Forward differences: at least one extra trim per parameter per gradient.
    assert fd["trims"] >= exact["trims"] + len(names)

    # The exact run lowers phi, or ends feasible (scaled constraints c >= 0).
    c = exact["constraints_final"]["scaled_c"]
    assert exact["objective_final"] < exact["objective_start"] or min(c) >= -1e-6

    # First gradients at the calibrated vehicle: exact vs forward differences of re-solved
    # trims (recomputed here from the two gradients, not the script's own summary).
    ge, gf = exact["first_gradient"], fd["first_gradient"]
    assert ge["z"] == gf["z"] == [1.0] * len(names)
    for a, b in [(ge["objective"], gf["objective"])] + list(zip(ge["constraints"],
                                                                 gf["constraints"])):
        a, b = np.asarray(a), np.asarray(b)
        assert np.max(np.abs(a - b)) <= 1e-4 * np.max(np.abs(b)), (a, b)
    assert abs(ge["objective"][0]) > 0.1  # x_cg has real leverage on phi (not a zero gradient)

    # The reported final design, rebuilt and trimmed from scratch: same phi, short period
    # root and elevator, and inside the bounds.
    p = exact["parameters_final"]
    for n in names:
        lo = res["problem"]["nominal"][n] * (1 - res["problem"]["bounds_relative"][n])
        hi = res["problem"]["nominal"][n] * (1 + res["problem"]["bounds_relative"][n])
        assert lo - 1e-9 <= p[n] <= hi + 1e-9
    m = PhysicsModel(apply_overrides(calibrated_vehicle(), p))
    tr = trim(m, mach=8.0, altitude=85000.0, throw=True)
    by = {md.name: md for md in classify_modes(linearize(m, tr))}
    assert float(tr.phi) == pytest.approx(exact["objective_final"], rel=1e-9)
    assert float(tr.delta_e) * RAD == pytest.approx(exact["constraints_final"]["delta_e_deg"],
                                                    rel=1e-7, abs=1e-9)
    sp = max(e.real for e in by["short_period"].eigenvalues)
    assert sp == pytest.approx(exact["constraints_final"]["short_period_unstable"], rel=1e-7,
                               abs=1e-9)


def test_a_vehicle_out_of_range_is_counted_not_raised():
    mod = _example()
    prob = mod.Problem(("x_cg", "tau_1L"), "fd", sp_max=1.0)
    # tau_1L = 10 x 6.2 deg leaves its valid range (0, 30) deg: no model, no trim, no exception.
    z = np.array([1.0, 10.0])
    assert prob.fun(z) == mod.FAIL_OBJECTIVE
    np.testing.assert_array_equal(prob.cons(z), np.full(3, mod.FAIL_CONSTRAINT))
    assert prob.counts["failed_trims"] == 1 and prob.counts["trims"] == 0  # cached: once
    assert "tau_1L" in prob.failures[0]["message"]
    assert prob.failures[0]["z"] == [1.0, 10.0]
