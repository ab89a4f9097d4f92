"""Smoke tests of the whole jaxhsv.gas public API: names, fields, a reference value each,
float32. Detailed tests (jit/vmap, gradients, oracles) are in tests/gas/test_gas_*.py."""

import jax.numpy as jnp
import numpy as np

from jaxhsv import Regime, gas


D = np.pi / 180


def test_reference_values_one_per_function():
    # pygasflow tests (VT calculator), anchors section 16 A/C/D
    r = gas.oblique_shock(5.0, 20 * D)
    np.testing.assert_allclose(r.beta / D, 29.8009155, rtol=1e-8)
    np.testing.assert_allclose(r.M2, 3.02215162, rtol=1e-8)
    assert bool(r.valid) and int(r.regime) == 0
    n = gas.normal_shock(2.0)
    np.testing.assert_allclose(n.p_ratio, 4.5, rtol=1e-14)
    np.testing.assert_allclose(n.M2, 0.57735026, atol=1e-8)  # table truncated to 8 d.p.
    np.testing.assert_allclose(gas.prandtl_meyer(2.0) / D, 26.3797608, rtol=1e-8)
    np.testing.assert_allclose(gas.inverse_prandtl_meyer(49.7573467 * D), 3.0, rtol=1e-8)
    np.testing.assert_allclose(gas.isentropic(2.0).p_p0, 0.12780452, rtol=1e-7)
    np.testing.assert_allclose(gas.mach_from_area_ratio(4.2345679), 3.0, rtol=1e-7)
    np.testing.assert_allclose(gas.max_deflection(3.0) / D, 34.07, atol=5e-3)
    e = gas.expansion(1.5, 15 * D)
    np.testing.assert_allclose(e.M2, 2.01911, atol=1e-5)
    R = gas.rayleigh(1.0)
    np.testing.assert_allclose([R.T0_T0star, R.p_pstar, R.T_Tstar, R.p0_p0star], 1.0, rtol=1e-14)
    np.testing.assert_allclose(gas.rayleigh_mach(gas.rayleigh(2.0).T0_T0star), 2.0, rtol=1e-12)
    np.testing.assert_allclose(gas.piston_linear(100.0, 1e-3, 1000.0, 2.0), 102.0, rtol=1e-14)
    np.testing.assert_allclose(gas.piston_full(100.0, 1000.0, 0.0), 100.0, rtol=1e-14)


def test_turn_three_branches_and_flags():
    M = jnp.array([3.0, 3.0, 3.0, 3.0, 0.5, jnp.nan])
    d = jnp.array([10 * D, 0.0, -10 * D, 40 * D, 0.1, 0.1])
    r = gas.turn(M, d)
    np.testing.assert_allclose(r.p_ratio[0], gas.oblique_shock(3.0, 10 * D).p_ratio, rtol=1e-14)
    np.testing.assert_allclose(r.p_ratio[1], 1.0, rtol=1e-14)
    np.testing.assert_allclose(r.M2[2], gas.expansion(3.0, 10 * D).M2, rtol=1e-14)
    assert [int(c) for c in r.regime] == [
        0,
        0,
        0,
        int(Regime.DETACHED_SHOCK),
        int(Regime.SUBSONIC),
        int(Regime.NONFINITE_INPUT),
    ]
    assert np.all(np.isnan(np.asarray(r.p_ratio[3:])))


def test_float32_preserved_everywhere():
    # float64 in -> float64 out is exercised by every other test (x64 is on in tests)
    dtype = jnp.float32
    M = jnp.asarray([2.0, 3.0], dtype)
    th = jnp.asarray([0.1, 0.2], dtype)
    outs = [
        gas.isentropic(M).p_p0,
        gas.mach_from_area_ratio(M),
        gas.normal_shock(M).p0_ratio,
        gas.oblique_shock(M, th).beta,
        gas.max_deflection(M),
        gas.prandtl_meyer(M),
        gas.inverse_prandtl_meyer(th),
        gas.expansion(M, th).p_ratio,
        gas.turn(M, -th).p_ratio,
        gas.rayleigh(M).p0_p0star,
        gas.rayleigh_mach(jnp.asarray([0.6, 0.9], dtype)),
        gas.piston_full(M, M * 100, th),
        gas.piston_linear(M, M, M, th),
    ]
    for o in outs:
        assert o.dtype == dtype
