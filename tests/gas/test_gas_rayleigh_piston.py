"""Rayleigh flow and piston theory (jaxhsv.gas).

References: Rayleigh-flow table values at M = 0.5 and 2 (NACA Report 1135 eqs. 176-183;
the same 4-digit values appear in Anderson, *Modern Compressible Flow*, Table A.3); pygasflow
1.4.1 (GPLv3, imported as a test-only oracle); paper eqs. 11-12 for piston theory and
Lighthill's (1953) second-order expansion p/p_i = 1 + gamma w/a + gamma(gamma+1)/4 (w/a)^2.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pygasflow.rayleigh as pgr
import pytest
from jax.test_util import check_grads

from jaxhsv import Regime, gas


def test_rayleigh_table_values_and_oracle():
    r = gas.rayleigh(jnp.array([0.5, 2.0, 1.0, 0.0, 1e6]))
    # 4-digit table values
    np.testing.assert_allclose(r.T0_T0star[:2], [0.6914, 0.7934], rtol=1e-4)
    np.testing.assert_allclose(r.p_pstar[:2], [1.7778, 0.3636], rtol=2e-4)
    np.testing.assert_allclose(r.T_Tstar[:2], [0.7901, 0.5289], rtol=1e-4)
    np.testing.assert_allclose(r.p0_p0star[:2], [1.1141, 1.503], rtol=2e-4)
    # M = 1 is the reference state; M = 0: p/p* = 1+gamma; M -> inf: T0/T0* -> (g^2-1)/g^2
    np.testing.assert_allclose(
        [r.T0_T0star[2], r.p_pstar[2], r.T_Tstar[2], r.p0_p0star[2]], 1.0, rtol=1e-15
    )
    np.testing.assert_allclose(r.p_pstar[3], 2.4, rtol=1e-15)
    np.testing.assert_allclose(r.T0_T0star[4], (1.4**2 - 1) / 1.4**2, rtol=1e-10)
    # live oracle on a grid, two gammas
    M = np.linspace(0.05, 8.0, 160)
    for g in (1.2, 1.4):
        ours = gas.rayleigh(M, gamma=g)
        prs, _, trs, tprs, ttrs, _, _ = pgr.get_ratios_from_mach(M, g)
        np.testing.assert_allclose(ours.p_pstar, prs, rtol=1e-13)
        np.testing.assert_allclose(ours.T_Tstar, trs, rtol=1e-13)
        np.testing.assert_allclose(ours.p0_p0star, tprs, rtol=1e-13)
        np.testing.assert_allclose(ours.T0_T0star, ttrs, rtol=1e-13)


def test_rayleigh_mach_inverse_both_branches():
    for g in (1.1, 1.3, 1.4):
        Ms = jnp.array([1.0, 1.01, 1.5, 2.5, 5.0, 20.0, 300.0])
        y = gas.rayleigh(Ms, gamma=g).T0_T0star
        np.testing.assert_allclose(gas.rayleigh_mach(y, gamma=g), Ms, rtol=1e-8)
        Mb = jnp.array([0.0, 0.05, 0.3, 0.7, 0.99, 1.0])
        yb = gas.rayleigh(Mb, gamma=g).T0_T0star
        np.testing.assert_allclose(
            gas.rayleigh_mach(yb, supersonic=False, gamma=g), Mb, rtol=1e-7, atol=1e-12
        )
    # oracle
    y = np.linspace(0.5, 0.999, 50)
    np.testing.assert_allclose(
        gas.rayleigh_mach(y),
        pgr.m_from_critical_total_temperature_ratio(y, "super", 1.4),
        rtol=1e-7,
    )
    np.testing.assert_allclose(
        gas.rayleigh_mach(y, supersonic=False),
        pgr.m_from_critical_total_temperature_ratio(y, "sub", 1.4),
        rtol=1e-7,
    )


def test_thermal_choking_flag_and_domain():
    y = jnp.array([0.8, 1.0, 1.0 + 1e-9, 1.5, 0.3, jnp.nan])
    M = gas.rayleigh_mach(y)  # concrete, out of domain: NaN, never raises
    assert np.isfinite(M[0]) and float(M[1]) == 1.0
    assert np.all(np.isnan(np.asarray(M[2:])))
    assert [int(c) for c in gas.rayleigh_mach_regime(y)] == [
        0,
        0,
        int(Regime.THERMAL_CHOKING),
        int(Regime.THERMAL_CHOKING),
        0,  # below the supersonic branch's range (M -> inf): NaN only
        int(Regime.NONFINITE_INPUT),
    ]
    assert np.isnan(jax.jit(gas.rayleigh_mach)(1.2))
    with pytest.raises(ValueError, match="M"):
        gas.rayleigh(-1.0)


def test_rayleigh_gradients():
    M = jnp.array([0.3, 0.8, 1.5, 4.0])
    check_grads(
        lambda m, g: gas.rayleigh(m, gamma=g).p0_p0star,
        (M, jnp.array([1.4, 1.2, 1.3, 1.1])),
        order=1,
        modes=("fwd", "rev"),
        eps=1e-6,
    )
    y = jnp.array([0.6, 0.8, 0.95, 0.999])
    check_grads(
        lambda yy: gas.rayleigh_mach(yy), (y,), order=1, modes=("fwd", "rev"), eps=1e-7, rtol=1e-5
    )
    # dM/dy = 1/(dy/dM) at the solution
    Mi = gas.rayleigh_mach(y)
    dy = jax.vmap(jax.grad(lambda m: gas.rayleigh(m).T0_T0star))(Mi)
    np.testing.assert_allclose(jax.vmap(jax.grad(gas.rayleigh_mach))(y), 1 / dy, rtol=1e-9)
    # finite (zero) gradient at choked points after masking
    g = jax.grad(lambda yy: jnp.nan_to_num(gas.rayleigh_mach(yy)))(1.2)
    assert np.isfinite(g)


def test_piston_full_and_linear():
    g = 1.4
    a = 1000.0
    p = 50.0
    rho = g * p / a**2  # consistent local state: a^2 = gamma p/rho
    w = jnp.array([-100.0, -1.0, 0.0, 1.0, 100.0])
    full = gas.piston_full(p, a, w, gamma=g)
    lin = gas.piston_linear(p, rho, a, w)
    np.testing.assert_allclose(full[3], p * (1 + 0.2 * 1e-3) ** 7, rtol=1e-14)
    np.testing.assert_allclose(lin, p + rho * a * w, rtol=1e-14)
    # eq. 12 is the first-order expansion of eq. 11: same value and slope at w = 0
    np.testing.assert_allclose(
        jax.grad(lambda ww: gas.piston_full(p, a, ww))(0.0), rho * a, rtol=1e-14
    )
    # second order (Lighthill): p/p_i = 1 + gamma w/a + gamma(gamma+1)/4 (w/a)^2 + O((w/a)^3)
    x = np.asarray(w) / a
    np.testing.assert_allclose(
        np.asarray(full) / p, 1 + g * x + g * (g + 1) / 4 * x**2, atol=2 * abs(x).max() ** 3
    )
    # gamma threaded
    np.testing.assert_allclose(
        gas.piston_full(p, a, 100.0, gamma=1.2), p * (1 + 0.1 * 0.1) ** 12, rtol=1e-13
    )


def test_piston_vacuum_limit_and_dtype():
    # receding faster than 2a/(gamma-1): expansion to vacuum, p = 0 with a finite gradient
    w = jnp.array([-5000.0, -6000.0, -7000.0])
    p = gas.piston_full(1.0, 1000.0, w)
    np.testing.assert_allclose(p, [0.0, 0.0, 0.0], atol=1e-100)  # w = -5a: base 0 up to round-off
    assert np.all(
        np.isfinite(np.asarray(jax.vmap(jax.grad(lambda ww: gas.piston_full(1.0, 1000.0, ww)))(w)))
    )
    assert float(gas.piston_linear(1.0, 1e-6, 1000.0, -2000.0)) < 0  # returned as computed
    w32 = jnp.asarray([1.0, -1.0], jnp.float32)
    assert gas.piston_full(jnp.float32(1.0), jnp.float32(1000.0), w32).dtype == jnp.float32
    assert (
        gas.piston_linear(jnp.float32(1.0), jnp.float32(1e-6), jnp.float32(1e3), w32).dtype
        == jnp.float32
    )
    with pytest.raises(ValueError, match="gamma"):
        gas.piston_full(1.0, 1.0, 0.0, gamma=1.0)


@pytest.mark.slow
def test_rayleigh_second_order_grads():
    M = jnp.array([0.3, 0.8, 1.5, 4.0])
    check_grads(
        lambda m, g: gas.rayleigh(m, gamma=g).p0_p0star,
        (M, jnp.array([1.4, 1.2, 1.3, 1.1])),
        order=2,
        modes=("fwd", "rev"),
        eps=1e-6,
    )
