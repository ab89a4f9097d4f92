"""scripts/eigen_sensitivity.py: eigenvalue sensitivities through the trim by
AD equal central differences of re-solved trims and re-computed eigenvalues."""


import equinox as eqx
import numpy as np
import pytest
from _helpers import load_script

from jaxhsv.analysis import linearize, poles, trim
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.vehicle import calibrated_vehicle


def _load_script():
    return load_script("scripts/eigen_sensitivity.py")


def _sp_root(x_cg):
    veh = eqx.tree_at(lambda v: v.x_cg, calibrated_vehicle(), x_cg)
    m = PhysicsModel(veh)
    ev = poles(linearize(m, trim(m, mach=8.0, altitude=85000.0, throw=True)))
    return ev[np.argmax(ev.real)].real  # the unstable short-period root


@pytest.mark.slow
def test_short_period_sensitivity_to_cg_matches_resolved_trims(tmp_path):
    rows, sp, ph = _load_script().main(["--json", str(tmp_path / "s.json"), "--top", "1"])
    row = next(r for r in rows if r["parameter"] == ".x_cg")
    x0 = row["value"]
    h = 1e-4  # relative
    fd = (_sp_root(x0 * (1 + h)) - _sp_root(x0 * (1 - h))) / (2 * h)  # d Re / d ln x_cg
    assert row["short_period_dRe_dlnp"] == pytest.approx(fd, rel=1e-4)
    assert abs(fd) > 1.0  # the CG moves the short-period root strongly (not a trivial zero)
    assert sp.real > 0 and ph.real < 0  # unstable short period; phugoid stable (marginally)
    assert (tmp_path / "s.json").stat().st_size > 1000
