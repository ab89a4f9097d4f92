"""Tests of jaxhsv.atmosphere: US76 (docs/contract.md §2), Parker's exponential model, Sutherland.

References used:
- docs/contract.md §2 check values at 85,000 ft.
- USSA-1976 layer-base pressures by geopotential altitude, as checked to rel 1e-5 in
  AeroSandbox's test suite (anchors section 16 I): 101325.0, 22632.06, 5474.889, 868.0187,
  110.9063, 66.93887, 3.956420 Pa at H = 0, 11, 20, 32, 47, 51, 71 km'.
- PDAS US76 SI table by geometric altitude (kurtsansom/pdas docs/source/atmosTable1SI.rst,
  anchors section 16 I), 4 significant digits.
- ambiance 1.3.1 (ICAO 1993 standard atmosphere, identical to US76 below 80 km; Apache-2.0) as a
  live, independent oracle. It takes geometric altitude in m and returns SI units.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from ambiance import Atmosphere

from jaxhsv import Regime, units as u
from jaxhsv.atmosphere import (
    H_MAX_FT,
    H_MIN_FT,
    exponential,
    geopotential_km,
    sutherland,
    us76,
    us76_regime,
)


R0_KM = 6356.766  # US76 effective Earth radius (anchors section 16 I, JSBSim test pattern)
LAYER_H_KM = np.array([0.0, 11.0, 20.0, 32.0, 47.0, 51.0, 71.0, 84.852])


def geometric_ft(H_km):
    """Geometric altitude [ft] of a geopotential altitude H [km']: z = r0 H/(r0 - H)."""
    return R0_KM * H_km / (R0_KM - H_km) * 1000.0 * u.M_TO_FT


def si(s):
    return dict(
        T=np.asarray(s.T) * u.RANKINE_TO_KELVIN,
        p=np.asarray(s.p) * u.PSF_TO_PA,
        rho=np.asarray(s.rho) * u.SLUG_FT3_TO_KG_M3,
        a=np.asarray(s.a) * u.FT_TO_M,
        mu=np.asarray(s.mu) * u.SLUG_FT_S_TO_PA_S,
    )


def test_spec_check_values_85kft():
    # docs/contract.md §2 check values at 85,000 ft (5 significant digits)
    s = us76(85000.0)
    np.testing.assert_allclose(s.rho, 6.7434e-5, rtol=1e-4)
    np.testing.assert_allclose(s.a, 980.95, rtol=1e-5)
    np.testing.assert_allclose(s.T, 400.42, rtol=2e-5)
    np.testing.assert_allclose(s.p, 46.350, rtol=1e-5)
    assert int(s.regime) == 0


def test_layer_base_pressures_aerosandbox():
    # USSA-1976 layer-base pressures (AeroSandbox test, anchors 16 I), rel 1e-5
    H = np.array([0.0, 11.0, 20.0, 32.0, 47.0, 51.0, 71.0])
    p_ref = np.array([101325.0, 22632.06, 5474.889, 868.0187, 110.9063, 66.93887, 3.956420])
    s = us76(geometric_ft(H))
    np.testing.assert_allclose(si(s)["p"], p_ref, rtol=1e-5)


def test_pdas_table_points():
    # PDAS SI table (geometric altitude), 4 significant digits -> rtol 5e-4 (rounding)
    z_km = np.array([0.0, 20.0, 30.0, 50.0, 86.0])
    h = z_km * 1000.0 * u.M_TO_FT
    h[-1] = H_MAX_FT  # 86 km = 282,152.2 ft; the valid range ends at 282,152 ft
    s = si(us76(h))
    np.testing.assert_allclose(s["T"], [288.1, 216.6, 226.5, 270.6, 186.9], rtol=5e-4)
    np.testing.assert_allclose(s["p"], [1.013e5, 5.529e3, 1.197e3, 79.77, 0.3732], rtol=6e-4)
    np.testing.assert_allclose(s["rho"], [1.225, 8.891e-2, 1.841e-2, 1.027e-3, 6.955e-6], rtol=5e-4)
    np.testing.assert_allclose(s["a"][[0, 2, 4]], [340.3, 301.7, 274.1], rtol=5e-4)


def test_against_ambiance_below_80km():
    # ICAO 1993 == US76 below 80 km. Differences come only from ICAO's M0 = 28.96442 (ours,
    # docs/contract.md §2: 28.9644), at most ~9e-6 in p at 71-80 km, so the 1e-5 requirement
    # holds with ~10 % margin. Breakpoints, midpoints, negative altitude and a random grid, all in
    # one call.
    H_bp = LAYER_H_KM[:-1]
    H_mid = 0.5 * (LAYER_H_KM[:-1] + LAYER_H_KM[1:])
    rng = np.random.default_rng(1976)
    z_rand = rng.uniform(-5.0, 80.0, 200)
    z_m = np.concatenate(
        [
            geometric_ft(H_bp) * u.FT_TO_M,
            geometric_ft(H_mid) * u.FT_TO_M,
            [-4999.0, -1500.0, -1.0, 79999.0],
            z_rand * 1000.0,
        ]
    )
    z_m = z_m[z_m <= 80000.0]
    ours = si(us76(z_m * u.M_TO_FT))
    ref = Atmosphere(z_m)
    np.testing.assert_allclose(ours["T"], ref.temperature, rtol=1e-12)
    np.testing.assert_allclose(ours["p"], ref.pressure, rtol=1e-5)
    np.testing.assert_allclose(ours["rho"], ref.density, rtol=1e-5)
    np.testing.assert_allclose(ours["a"], ref.speed_of_sound, rtol=1e-6)
    # Sutherland constants of docs/contract.md §1 (1.716e-5 Pa s at 273.15 K) versus the US76
    # beta = 1.458e-6: 3e-5 apart, a documented choice
    np.testing.assert_allclose(ours["mu"], ref.dynamic_viscosity, rtol=5e-5)


def test_geopotential_conversion():
    # H = r0 z/(r0 + z), r0 = 6356.766 km = 20,855,531 ft (docs/contract.md §2)
    z_ft = np.array([-16000.0, 0.0, 85000.0, 282000.0])
    z_km = z_ft * u.FT_TO_M / 1000.0
    np.testing.assert_allclose(geopotential_km(z_ft), R0_KM * z_km / (R0_KM + z_km), rtol=1e-14)
    np.testing.assert_allclose(R0_KM * 1000.0 * u.M_TO_FT, 20855531.0, atol=1.0)


def test_continuity_at_layer_boundaries():
    # values from both sides of each boundary agree to the size of the step
    hb = geometric_ft(LAYER_H_KM[1:-1])
    eps = hb * 1e-12
    lo, hi = us76(hb - eps), us76(hb + eps)
    for f in ("T", "p", "rho", "a", "mu"):
        np.testing.assert_allclose(getattr(lo, f), getattr(hi, f), rtol=1e-10)


def test_monotone_pressure_and_density():
    h = np.linspace(H_MIN_FT, H_MAX_FT, 4001)
    s = us76(h)
    assert np.all(np.diff(np.asarray(s.p)) < 0)
    assert np.all(np.diff(np.asarray(s.rho)) < 0)


def test_gradients_finite_and_match_fd():
    # everywhere in range, including exactly at the layer boundaries (one-sided there)
    rng = np.random.default_rng(0)
    h = np.concatenate(
        [rng.uniform(H_MIN_FT + 10.0, H_MAX_FT - 10.0, 64), geometric_ft(LAYER_H_KM[1:-1])]
    )

    @jax.jit
    def fields(hh):
        s = us76(hh)
        return jnp.stack([s.T, s.p, s.rho, s.a, s.mu])

    jac = jax.jit(jax.vmap(jax.jacfwd(fields)))(jnp.asarray(h))  # (n, 5)
    assert np.all(np.isfinite(np.asarray(jac)))
    # central differences away from the kinks (interior points only)
    d = 1e-2  # ft; smallest relative curvature scale is the ~20,000 ft scale height
    hi = h[:64]
    vf = jax.jit(jax.vmap(fields))
    fd = (np.asarray(vf(jnp.asarray(hi + d))) - np.asarray(vf(jnp.asarray(hi - d)))) / (2 * d)
    # atol: FD round-off eps*|f|/d, relevant only where the exact derivative is 0 (isothermal T)
    atol = 1e-10 * np.abs(np.asarray(vf(jnp.asarray(hi))))
    assert np.all(np.abs(np.asarray(jac[:64]) - fd) <= 1e-6 * np.abs(fd) + atol)
    # analytic check: dp/dh = -rho g (hydrostatic, with g = g0 (r0/(r0+z))^2)
    s = us76(hi)
    g = 9.80665 * u.M_TO_FT * (R0_KM / (R0_KM + hi * u.FT_TO_M / 1000.0)) ** 2
    np.testing.assert_allclose(np.asarray(jac[:64, 1]), -np.asarray(s.rho) * g, rtol=1e-9)


def test_float32_in_float32_out():
    h32 = jnp.asarray([0.0, 50000.0, 85000.0, 150000.0, 250000.0], jnp.float32)
    s32 = us76(h32)
    s64 = us76(np.asarray(h32, np.float64))
    for f in ("T", "p", "rho", "a", "mu"):
        assert getattr(s32, f).dtype == jnp.float32
        np.testing.assert_allclose(getattr(s32, f), getattr(s64, f), rtol=2e-5)
    assert s32.regime.dtype == jnp.int32
    assert exponential(h32).dtype == jnp.float32
    assert sutherland(jnp.float32(400.0)).dtype == jnp.float32


def test_vmap_equals_loop_and_jit():
    h = np.linspace(-10000.0, 280000.0, 5)
    vm = jax.vmap(us76)(jnp.asarray(h))
    jt = jax.jit(us76)(jnp.asarray(h))
    for i, hh in enumerate(h):
        one = us76(float(hh))
        for f in ("T", "p", "rho", "a", "mu"):
            np.testing.assert_allclose(getattr(vm, f)[i], getattr(one, f), rtol=1e-14)
            np.testing.assert_allclose(getattr(jt, f)[i], getattr(one, f), rtol=1e-14)


def test_out_of_range_raises_and_flags():
    with pytest.raises(ValueError, match=r"h_ft=300000 ft is outside the valid range"):
        us76(300000.0)
    with pytest.raises(ValueError, match="h_ft"):
        us76(-20000.0)
    with pytest.raises(ValueError, match="finite"):
        us76(np.nan)
    h = jnp.array([300000.0, 0.0, jnp.nan, -17000.0])
    s = jax.jit(us76)(h)
    assert np.isnan(s.p[0]) and np.isfinite(s.p[1]) and np.isnan(s.p[2]) and np.isnan(s.rho[3])
    assert [int(c) for c in s.regime] == [
        int(Regime.ATMOSPHERE_RANGE),
        0,
        int(Regime.NONFINITE_INPUT),
        int(Regime.ATMOSPHERE_RANGE),
    ]
    np.testing.assert_array_equal(us76_regime(h), s.regime)
    # the gradient at an invalid point is finite (zero), not NaN
    g = jax.grad(lambda hh: jnp.nan_to_num(jax.jit(us76)(hh).p))(300000.0)
    assert np.isfinite(g)


def test_exponential_parker():
    # docs/contract.md §2 [parker]: rho0 = 6.7429e-5 slug/ft^3, h0 = 85,000 ft, hs = 21,358.8 ft
    np.testing.assert_allclose(exponential(85000.0), 6.7429e-5, rtol=1e-14)
    np.testing.assert_allclose(exponential(85000.0 + 21358.8), 6.7429e-5 / np.e, rtol=1e-14)
    np.testing.assert_allclose(jax.grad(exponential)(85000.0), -6.7429e-5 / 21358.8, rtol=1e-12)
    # close to US76 at its anchor altitude (the fit was made there): 7.9e-5 relative
    np.testing.assert_allclose(exponential(85000.0), us76(85000.0).rho, rtol=1e-4)
    with pytest.raises(ValueError, match="h_ft"):
        exponential(np.inf)


def test_sutherland():
    # reference point and White (Viscous Fluid Flow, Table 1-2) S = 110.4 K law at 200 K,
    # recomputed from the formula in SI: 1.716e-5 (200/273.15)^1.5 (383.55/310.4)
    np.testing.assert_allclose(sutherland(491.67), 3.584e-7, rtol=1e-14)
    mu_si = 1.716e-5 * (200 / 273.15) ** 1.5 * (273.15 + 110.4) / (200 + 110.4)
    np.testing.assert_allclose(sutherland(360.0) * u.SLUG_FT_S_TO_PA_S, mu_si, rtol=2e-4)
    with pytest.raises(ValueError, match="T_R"):
        sutherland(-1.0)
