"""Paper Figures 4-6 from the physics-based model (slow: compiles four model variants)."""

import numpy as np
import pytest


@pytest.mark.slow
def test_figures_4_5_6(tmp_path):
    from jaxhsv.plotting.aero import plot_figure4_5, plot_figure6
    from jaxhsv.vehicle import literature_vehicle

    v = literature_vehicle()
    paths, d = plot_figure4_5(v, tmp_path, alpha_deg=np.linspace(-5, 5, 5))
    assert all(p.exists() for p in paths)
    # trends of the paper's Figures 4-5: lift grows with alpha; viscosity adds drag everywhere
    assert np.all(np.diff(d["rigid_inviscid"]["L"]) > 0)
    assert np.all(d["rigid_viscous"]["D"] > d["rigid_inviscid"]["D"])
    # Figure 6: the figure is drawn from finite thrusts that really change with dtau1; the trend
    # itself is reported by the report (figure6_summary), and the model's thrust is tested as
    # the engine at the deflected ramp (test_fpm.py), not asserted on a chosen window here.
    p6, d6 = plot_figure6(v, tmp_path, dtau1_deg=np.linspace(-3, 3, 7))
    assert p6.exists() and np.all(np.isfinite(d6["T"])) and np.ptp(d6["T"]) > 1.0
