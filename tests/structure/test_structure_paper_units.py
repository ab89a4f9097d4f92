"""eta in the paper's normalisation and the trim JSON's flexible keys."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv.atmosphere import us76
from jaxhsv.cli import main
from jaxhsv.structure import (
    PAPER_GENERALIZED_MASS,
    PAPER_MODE_SIGNS,
    eta_from_paper,
    eta_to_paper,
    generalized_mass,
    literature_beam,
    modes,
)


# The paper's Tables 6 and 7 and eq. 27, retyped here on purpose (an independent transcription
# of the numbers jaxhsv.paper holds): C_Ni = C^Ma Ma + C^a alpha + C^de delta_e
# + sum_j C^{eta_j} eta_j + C^0.
TABLE6 = (
    (-0.0003, -0.4515, -0.1517, 0.0042, 0.001, 0.0087, -0.0027),
    (-0.0006, -0.1236, -0.0869, 0.0009, -0.0012, 0.0021, 0.0015),
    (0.0005, -0.1365, -0.0527, 0.0009, 0.0003, 0.002, -0.0044),
)
ALPHA, DELTA_E = np.radians(0.5758), np.radians(7.9968)
ETA7 = np.array([-0.15266, -0.013716, -0.0019934])
OMEGA = np.array([19.7437, 47.7851, 94.8203])
S_PARKER = 17.0  # ft^2/ft, Parker et al. 2007


def _printed_com_ratios():
    st = us76(85000.0)
    V = 8.0 * float(st.a)
    qbar = 0.5 * float(st.rho) * V**2
    x = np.array([8.0, ALPHA, DELTA_E, *ETA7, 1.0])
    N = qbar * S_PARKER * np.array(TABLE6) @ x
    return N / OMEGA**2 / ETA7


def test_generalized_mass_is_the_printed_coms_common_factor():
    # The printed COM's modal equations mu omega^2 eta = N hold at Table 7 for one common mu.
    r = _printed_com_ratios()
    np.testing.assert_allclose(r, [18.675, 18.931, 18.263], rtol=2e-4)
    assert r.max() / r.min() < 1.04  # one factor for all three modes, to the tables' rounding
    assert PAPER_GENERALIZED_MASS == pytest.approx(r.mean(), rel=1e-3)


def test_conversion_preserves_the_physical_deflection():
    md = modes(literature_beam(), 3)
    eta = jnp.array([0.37, -0.1, 0.017])
    mu = jnp.array([18.0, 5.0, 2.0])
    s = jnp.array([-1.0, 1.0, -1.0])
    eta_p = eta_to_paper(eta, generalized_mass=mu, signs=s)
    xi = jnp.linspace(0.0, 100.0, 11)
    phi_p = md.phi(xi) * s * jnp.sqrt(mu)  # the target modes
    np.testing.assert_allclose(phi_p @ eta_p, md.phi(xi) @ eta, rtol=1e-13, atol=1e-15)
    dtau_p = (md.Phi1 * s * jnp.sqrt(mu)) @ eta_p
    np.testing.assert_allclose(dtau_p, md.delta_tau(eta)[0], rtol=1e-13)
    np.testing.assert_allclose(eta_from_paper(eta_p, generalized_mass=mu, signs=s), eta,
                               rtol=1e-14)
    np.testing.assert_array_equal(eta_to_paper(eta, generalized_mass=1.0, signs=1.0), eta)
    # defaults: the documented hypothesis
    np.testing.assert_allclose(
        eta_to_paper(eta), np.array(PAPER_MODE_SIGNS) * eta / np.sqrt(18.62), rtol=1e-14)
    assert eta_to_paper(eta.astype(jnp.float32)).dtype == jnp.float32


def test_named_normalizations_on_the_uniform_beam():
    # Uniform free-free beam, total mass M = 300 slug/ft: the classical modes psi(u) with
    # int_0^1 psi^2 du = 1 have |psi(0)| = 2, and phi = psi / sqrt(M), so
    # int phi^2 dxi = L / M  ->  mu("length") = M, and phi(0)^2 = 4 / M -> mu("nose") = M / 4.
    md = modes(literature_beam(), 3)
    np.testing.assert_allclose(generalized_mass(md, "length"), 300.0, rtol=1e-9)
    np.testing.assert_allclose(generalized_mass(md, "nose"), 75.0, rtol=1e-9)
    np.testing.assert_array_equal(generalized_mass(md, "mass"), 1.0)
    np.testing.assert_array_equal(generalized_mass(md, "paper-com"), 18.62)
    with pytest.raises(ValueError, match="normalization"):
        generalized_mass(md, "unit")


def test_trim_json_rigid_model_has_null_flexible_keys(capsys):
    rc = main(["trim", "--model", "parker-com", "--velocity-fps", "7702.0808", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert d["delta_tau1_deg"] is None and d["delta_tau2_deg"] is None
    assert d["eta_paper"] is None


def test_trim_json_fpm_deflections(capsys, fpm_model):
    rc = main(["trim", "--mach", "8", "--altitude-ft", "85000", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["converged"]
    md = fpm_model.modes
    eta = np.array(d["eta"])
    # Independent of Modes.dphi: one-sided finite-difference slopes of phi at the two ends.
    h = 1e-4
    s0 = (np.asarray(md.phi(h)) - np.asarray(md.phi(0.0))) / h
    sL = (np.asarray(md.phi(100.0)) - np.asarray(md.phi(100.0 - h))) / h
    assert d["delta_tau1_deg"] == pytest.approx(np.degrees(s0 @ eta), rel=1e-4)
    assert d["delta_tau2_deg"] == pytest.approx(np.degrees(sL @ eta), rel=1e-4)
    # The same signs as the paper's -2.3835 and +0.7047 deg (magnitudes differ).
    assert d["delta_tau1_deg"] < 0 < d["delta_tau2_deg"]
    np.testing.assert_allclose(d["eta_paper"], -eta / np.sqrt(18.62), rtol=1e-12)
