"""Paper Figures 4-6 from the physics-based model (slow: compiles the sweep program, and the
inviscid model at single points for the check of the inviscid curves)."""

import numpy as np
import pytest


@pytest.mark.slow
def test_figures_4_5_6(tmp_path):
    from jaxhsv.atmosphere import us76
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.plotting.aero import (
        ALT_FT,
        DELTA_E_DEG,
        ETA_DOT_FLEX,
        ETA_T7,
        MACH,
        PHI,
        plot_figure4_5,
        plot_figure6,
    )
    from jaxhsv.units import DEG
    from jaxhsv.vehicle import literature_vehicle, with_options

    v = literature_vehicle()
    paths, d = plot_figure4_5(v, tmp_path, alpha_deg=np.linspace(-5, 5, 5))
    assert all(p.exists() for p in paths)
    # trends of the paper's Figures 4-5: lift grows with alpha; viscosity adds drag everywhere
    assert np.all(np.diff(d["rigid_inviscid"]["L"]) > 0)
    assert np.all(d["rigid_viscous"]["D"] > d["rigid_inviscid"]["D"])
    # The inviscid curves come from the viscous model's own breakdown (one compiled program for
    # the four curves): they equal the inviscid model (viscous=False) itself, at two alphas.
    inv = PhysicsModel(with_options(v, viscous=False, unsteady=True))
    Vt = MACH * float(us76(ALT_FT).a)
    for i in (0, 3):
        for case, eta, eta_dot in (("rigid_inviscid", np.zeros(3), np.zeros(3)),
                                   ("flexible_inviscid", np.asarray(ETA_T7),
                                    np.asarray(ETA_DOT_FLEX))):
            f = inv.forces(Vt, ALT_FT, d["alpha_deg"][i] * DEG, 0.0, eta, eta_dot,
                           DELTA_E_DEG * DEG, PHI)
            for q in ("L", "D"):
                assert float(getattr(f, q)) == pytest.approx(d[case][q][i], rel=1e-12), (case, q)
    # Figure 6: the figure is drawn from finite thrusts that really change with dtau1; the trend
    # itself is reported by the report (figure6_summary), and the model's thrust is tested as
    # the engine at the deflected ramp (test_fpm.py), not asserted on a chosen window here.
    p6, d6 = plot_figure6(v, tmp_path, dtau1_deg=np.linspace(-3, 3, 7))
    assert p6.exists() and np.all(np.isfinite(d6["T"])) and np.ptp(d6["T"]) > 1.0
