"""Parker et al. (2007) rigid COM (docs/contract.md §9 [parker])."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv.atmosphere import exponential
from jaxhsv.models.parker import ParkerCOM, exponential_density
from jaxhsv.units import DEG


# Parker's published trim (docs/contract.md §9, §10): h = 85,000 ft, V = 7702.0808 ft/s.
V0, H0 = 7702.0808, 85000.0
A0, DE0, PHI0 = 1.6443 * DEG, 12.539 * DEG, 0.26807


def _hand_forces(V, h, a, de, phi):
    """Independent NumPy transcription of docs/contract.md §9 (the oracle for ParkerCOM.forces)."""
    rho = 6.7429e-5 * np.exp(-(h - 85000.0) / 21358.8)
    q = 0.5 * rho * V**2
    CL = 4.6773 * a + 0.76224 * de - 0.018714
    CD = 5.8224 * a**2 - 0.045315 * a + 0.81993 * de**2 + 2.7699e-4 * de + 0.010131
    CM = 6.2926 * a**2 + 2.1335 * a + 0.18979 - 1.2897 * de
    b = [-3.7693e5, -3.7225e4, 2.6814e4, -1.7277e4, 3.5542e4, -2.4216e3, 6.3785e3, -1.0090e2]
    T = ((b[0] * phi + b[1]) * a**3 + (b[2] * phi + b[3]) * a**2 + (b[4] * phi + b[5]) * a
         + (b[6] * phi + b[7]))
    return q * 17 * CL, q * 17 * CD, T, 8.36 * T + q * 17 * 17 * CM


def test_forces_match_independent_transcription():
    m = ParkerCOM()
    rng = np.random.default_rng(0)
    for _ in range(5):
        V, h = rng.uniform(7000, 9000), rng.uniform(70000, 100000)
        a, de, phi = rng.uniform(-0.05, 0.08), rng.uniform(-0.2, 0.3), rng.uniform(0.1, 1.0)
        f = m.forces(V, h, a, 0.0, jnp.zeros(0), jnp.zeros(0), de, phi)
        ref = _hand_forces(V, h, a, de, phi)
        np.testing.assert_allclose([f.L, f.D, f.T, f.M], ref, rtol=1e-12)
        assert int(f.regime) == 0 and f.N.shape == (0,)


def test_published_trim_balances_forces():
    # At the published trim the hand forces balance weight and drag to the printed precision.
    L, D, T, M = _hand_forces(V0, H0, A0, DE0, PHI0)
    assert abs(L + T * np.sin(A0) - 300 * 32.17) / (300 * 32.17) < 2e-4
    assert abs(T * np.cos(A0) - D) / D < 2e-3
    assert abs(M) / (8.36 * T) < 2e-3


def test_exponential_atmosphere_matches_shared_module():
    h = jnp.linspace(60000.0, 110000.0, 7)
    np.testing.assert_allclose(exponential_density(h), exponential(h), rtol=1e-12)
    assert float(exponential_density(85000.0)) == pytest.approx(6.7429e-5, rel=1e-12)


def test_float32_in_float32_out():
    m = ParkerCOM()
    x = jnp.float32
    f = m.forces(x(V0), x(H0), x(A0), x(0.0), jnp.zeros(0, x), jnp.zeros(0, x), x(DE0), x(PHI0))
    assert f.L.dtype == jnp.float32 and f.M.dtype == jnp.float32
    ref = _hand_forces(V0, H0, A0, DE0, PHI0)
    np.testing.assert_allclose([f.L, f.D, f.T], ref[:3], rtol=1e-5)


def test_nonfinite_input_flagged():
    f = ParkerCOM().forces(jnp.nan, H0, A0, 0.0, jnp.zeros(0), jnp.zeros(0), DE0, PHI0)
    assert int(f.regime) != 0 and np.isnan(float(f.L))


def test_bad_parameters():
    with pytest.raises(ValueError, match="unknown ParkerCOM"):
        ParkerCOM(mass=3.0)
    with pytest.raises(ValueError, match="beta"):
        ParkerCOM(beta=[1.0, 2.0])
    assert float(ParkerCOM(m=310.0).mass) == 310.0


def test_breakdown_is_a_pytree_under_jit_vmap_and_grad():
    """The typed breakdown goes through jit, vmap and grad like the forces themselves; its
    string view is the old names."""
    import jax

    from jaxhsv.models import ParkerBreakdown

    m = ParkerCOM()
    z = jnp.zeros(0)

    def f(a, V=7702.0):
        return m.forces(V, 85000.0, a, 0.0, z, z, 0.1, 0.5)

    F = jax.jit(jax.vmap(f))(jnp.linspace(-0.02, 0.04, 4))
    assert isinstance(F.breakdown, ParkerBreakdown) and F.breakdown.CL.shape == (4,)
    assert set(F.extras) == {"qbar", "CL", "CD", "CM"}
    g = jax.grad(lambda a: f(a).breakdown.CL)(0.01)
    np.testing.assert_allclose(g, (f(0.011).breakdown.CL - f(0.009).breakdown.CL) / 0.002,
                               rtol=1e-8)
