"""Normal and oblique shocks, maximum deflection (jaxhsv.gas, docs/contract.md §3).

References:
- NACA Report 1135 (Ames Research Staff, 1953), Tables II (normal shock) and the theta-beta-M
  chart, via scikit-aero's tests (anchors section 16 B/C) and the standard table values.
- pygasflow's tests (values from the Virginia Tech compressible-flow calculator; anchors 16 A/C).
- pygasflow 1.4.1 as a live, test-only oracle (GPLv3: imported here, never copied).
- Analytic limits: beta = 90 deg is the normal shock, theta -> 0 is the Mach wave, M -> inf.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from pygasflow.shockwave import beta_from_mach_theta
from pygasflow.solvers import oblique_shockwave_solver

from jaxhsv import Regime, gas


D = np.pi / 180
FIELDS = ("beta", "M2", "p_ratio", "rho_ratio", "T_ratio", "p0_ratio")


def stack(r, fields=FIELDS):
    return np.stack([np.asarray(getattr(r, f)) for f in fields])


# ---------------------------------------------------------------- published reference values


def test_oblique_reference_table_pygasflow_vt():
    # anchors 16 A: (M, theta, gamma) -> beta, M2, p2/p1, rho2/rho1, T2/T1, p02/p01 (weak)
    cases = [
        (5.0, 20.0, 1.4, 29.8009155, 3.02215162, 7.03740958, 3.31541762, 2.12263141, 0.50507023),
        (2.0, 20.0, 1.4, 53.4229405, 1.21021838, 2.84286270, 2.04200572, 1.39219135, 0.89291398),
        (5.0, 20.0, 1.2, 27.749065268990808, 3.639365388144191, 5.821366457731361,
         3.866215696475352, 1.5057014183244946, 0.49956474525543926),
    ]  # fmt: skip
    for M, th, g, beta, *rest in cases:
        r = gas.oblique_shock(jnp.array([M]), jnp.array([th * D]), gamma=g)
        got = stack(r)[:, 0]
        want = np.array([beta * D, *rest])
        # the tabulated numbers have 9 significant digits (except the gamma = 1.2 row)
        np.testing.assert_allclose(got, want, rtol=2e-8)


def test_oblique_more_reference_values():
    # anchors 16 A: weak M2 and beta from theta (pygasflow tests, VT calculator)
    M = jnp.array([3.0, 5.0, 5.0, 3.0, 4.0])
    th = jnp.array([10.0, 10.0, 20.0, 20.0, 20.0]) * D
    r = gas.oblique_shock(M, th)
    np.testing.assert_allclose(r.M2[:3], [2.50500068, 3.99916193, 3.02215165], rtol=2e-8)
    np.testing.assert_allclose(r.beta[3:] / D, [37.76363415, 32.46389685], rtol=2e-9)
    # theta from beta: M = 3, beta = 20 -> 0.77333743 deg; M = 4, beta = 20 -> 7.44422029 deg
    th_b = gas.deflection_from_wave_angle(jnp.array([3.0, 4.0]), jnp.array([20.0, 20.0]) * D)
    np.testing.assert_allclose(th_b / D, [0.77333743, 7.44422029], rtol=2e-8)


def test_max_deflection_naca1135_and_pygasflow():
    # anchors 16 B (scikit-aero tests, NACA 1135 chart; 4 significant digits) and 16 A
    # (pygasflow: theta_max by minimize_scalar -- its beta* is good to ~1e-7 only).
    M = jnp.array([1.4, 1.9, 2.2, 3.0, 1e7, 2.5, 3.5])
    th = gas.max_deflection(M) / D
    bs = gas.max_deflection_wave_angle(M) / D
    np.testing.assert_allclose(th[:5], [9.427, 21.17, 26.1, 34.07, 45.58], rtol=6e-4)
    np.testing.assert_allclose(bs[:5], [67.72, 64.78, 64.62, 65.24, 67.79], rtol=2e-4)
    np.testing.assert_allclose(th[5:], [29.79744066429195, 36.86701013], rtol=1e-10)
    np.testing.assert_allclose(bs[5:], [64.78216996529343, 65.68861403], rtol=2e-7)
    # M -> inf closed form: sin^2 beta* = (gamma+1)/(2 gamma)
    np.testing.assert_allclose(bs[4] * D, np.arcsin(np.sqrt(2.4 / 2.8)), rtol=1e-7)


def test_max_deflection_is_the_maximum():
    # theta(beta) from the explicit relation is maximal at beta* (independent check of eq. 168)
    for M, g in [(1.3, 1.4), (3.0, 1.4), (8.0, 1.2), (2.0, 1.1)]:
        b = np.linspace(np.arcsin(1 / M), np.pi / 2, 200001)
        th = np.asarray(gas.deflection_from_wave_angle(M, b, gamma=g))
        np.testing.assert_allclose(th.max(), gas.max_deflection(M, gamma=g), rtol=1e-9)
        np.testing.assert_allclose(
            b[th.argmax()], gas.max_deflection_wave_angle(M, gamma=g), atol=2e-5
        )


def test_normal_shock_reference_values():
    # anchors 16 C: pygasflow tests (gamma 1.4 and 1.1) and scikit-aero (NACA 1135 Table II)
    M = jnp.array([2.0, 5.0, 1.5, 3.0])
    r = gas.normal_shock(M)
    got = stack(r, ("M2", "p_ratio", "rho_ratio", "T_ratio", "p0_ratio"))
    np.testing.assert_allclose(
        got[:, 0], [0.57735026, 4.5, 2.66666666, 1.6875, 0.72087386], atol=1e-8
    )
    np.testing.assert_allclose(got[:, 1], [0.41522739, 29.0, 5.0, 5.8, 0.06171631], atol=1e-8)
    np.testing.assert_allclose(got[:4, 2], [0.7011, 2.4583, 1.8621, 1.3202], atol=6e-5)
    np.testing.assert_allclose(got[:4, 3], [0.4752, 10.3333, 3.8571, 2.6790], atol=6e-5)
    r11 = gas.normal_shock(2.0, gamma=1.1)
    np.testing.assert_allclose(
        [r11.M2, r11.p_ratio, r11.rho_ratio, r11.T_ratio, r11.p0_ratio],
        [0.52522573, 4.14285714, 3.5, 1.18367346, 0.64825952],
        atol=1e-8,
    )


def test_regression_rho_ratio_and_normal_M2_formulas():
    # Regression guard (anchors 19.3): two released versions of an open-source hypersonic panel
    # code shipped a wrong rho2/rho1 and a wrong normal-shock M2. Check both against the
    # closed forms written independently here, for several gammas.
    M = np.linspace(1.0, 20.0, 39)
    for g in (1.1, 1.2, 1.4, 5.0 / 3.0):
        r = gas.normal_shock(M, gamma=g)
        np.testing.assert_allclose(r.rho_ratio, (g + 1) * M**2 / ((g - 1) * M**2 + 2), rtol=1e-14)
        M2_ref = np.sqrt((1 + 0.5 * (g - 1) * M**2) / (g * M**2 - 0.5 * (g - 1)))
        np.testing.assert_allclose(r.M2, M2_ref, rtol=1e-14)
        # Rankine-Hugoniot consistency: T2/T1 = (p2/p1)/(rho2/rho1); mass flux rho u continuity
        np.testing.assert_allclose(r.T_ratio, r.p_ratio / r.rho_ratio, rtol=1e-14)
        np.testing.assert_allclose(r.M2 * np.sqrt(r.T_ratio) * r.rho_ratio, M, rtol=1e-13)


def test_normal_shock_limits():
    # M1 -> inf: M2 -> sqrt((gamma-1)/(2 gamma)), rho2/rho1 -> (gamma+1)/(gamma-1) (anchors 16 C)
    for g in (1.1, 1.4, 5.0 / 3.0):
        r = gas.normal_shock(1e6, gamma=g)
        np.testing.assert_allclose(r.M2, np.sqrt((g - 1) / (2 * g)), rtol=1e-10)
        np.testing.assert_allclose(r.rho_ratio, (g + 1) / (g - 1), rtol=1e-10)
    # M1 = 1: the identity
    r = gas.normal_shock(1.0)
    np.testing.assert_allclose(
        [r.M2, r.p_ratio, r.rho_ratio, r.T_ratio, r.p0_ratio], 1.0, rtol=1e-15
    )


# ---------------------------------------------------------------------- analytic limits


def test_beta_90_reproduces_normal_shock():
    # beta = 90 deg gives zero deflection, and the oblique-shock ratios are the normal-shock
    # ratios at Mn1 = M1 sin(beta) (on random weak shocks)
    M = np.array([1.5, 2.0, 5.0, 20.0])
    np.testing.assert_allclose(gas.deflection_from_wave_angle(M, np.pi / 2), 0.0, atol=1e-15)
    th = 0.7 * np.asarray(gas.max_deflection(M))
    r = gas.oblique_shock(M, th)
    n = gas.normal_shock(M * np.sin(np.asarray(r.beta)))
    for f in ("p_ratio", "rho_ratio", "T_ratio", "p0_ratio"):
        np.testing.assert_allclose(getattr(r, f), getattr(n, f), rtol=1e-13)
    np.testing.assert_allclose(r.M2 * np.sin(r.beta - th), n.M2, rtol=1e-13)


def test_mach_angle_limit_theta_to_zero():
    M = np.array([1.05, 1.5, 2.0, 5.0, 30.0])
    for th in (0.0, 1e-12, 1e-8):
        r = gas.oblique_shock(M, np.full_like(M, th))
        # beta - mu = O(theta), dbeta/dtheta = (gamma+1) M^2 / (4 (M^2-1)) at theta = 0
        slope = 2.4 * M**2 / (4 * (M**2 - 1))
        np.testing.assert_allclose(r.beta, np.arcsin(1 / M) + slope * th, rtol=1e-12, atol=1e-15)
        # p - 1 carries the round-off of p (eps ~ 2e-16) as an absolute error
        np.testing.assert_allclose(
            r.p_ratio - 1, 1.4 * M**2 * th / np.sqrt(M**2 - 1), rtol=1e-6, atol=1e-15
        )
        assert np.all(np.asarray(r.valid))
    np.testing.assert_allclose(gas.oblique_shock(M, 0.0 * M).M2, M, rtol=1e-13)


def test_hypersonic_limits():
    # M -> inf at fixed theta: density ratio bounded by (gamma+1)/(gamma-1); beta tends to the
    # strong-shock-limit relation tan(theta) = 2 cot(beta) sin^2(beta)/(gamma + cos 2 beta)
    th = np.array([5.0, 20.0, 40.0]) * D
    r = gas.oblique_shock(np.full(3, 1e5), th)
    b = np.asarray(r.beta)
    np.testing.assert_allclose(
        np.tan(th), 2 / np.tan(b) * np.sin(b) ** 2 / (1.4 + np.cos(2 * b)), rtol=1e-8
    )
    assert np.all(np.asarray(r.rho_ratio) < 6.0)


# ------------------------------------------------------------- invariants and the oracle


@pytest.fixture(scope="module")
def grid():
    rng = np.random.default_rng(2024)
    n = 3000
    M = np.exp(rng.uniform(np.log(1.02), np.log(40.0), n))
    g = rng.choice([1.1, 1.2, 1.3, 1.4, 5.0 / 3.0], n)
    frac = np.concatenate(
        [
            rng.uniform(0, 1, n - 1000),
            10 ** rng.uniform(-12, -1, 500),
            1 - 10 ** rng.uniform(-9, -2, 500),
        ]
    )
    th = frac * np.asarray(gas.max_deflection(M, gamma=jnp.asarray(g)))
    r = gas.oblique_shock(M, th, gamma=jnp.asarray(g))
    return M, th, g, frac, r


def test_residual_of_theta_beta_M(grid):
    # our beta satisfies the explicit theta-beta-M relation to round-off everywhere (incl. the
    # extremes of the range, where the closed-form cubic alone is only sqrt(eps) accurate)
    M, th, g, frac, r = grid
    assert np.all(np.asarray(r.valid))
    back = np.asarray(gas.deflection_from_wave_angle(M, r.beta, gamma=jnp.asarray(g)))
    np.testing.assert_allclose(back, th, rtol=1e-12, atol=1e-15)
    # weak branch: between the Mach angle and beta*
    bs = np.asarray(gas.max_deflection_wave_angle(M, gamma=jnp.asarray(g)))
    assert np.all(np.asarray(r.beta) >= np.arcsin(1 / M) - 1e-15)
    assert np.all(np.asarray(r.beta) <= bs + 1e-15)


def test_against_pygasflow_oracle(grid):
    # pygasflow's closed form (unpolished) loses digits near theta = 0 and theta_max (the
    # double roots); compare where it is well conditioned, and per gamma.
    M, th, g, frac, r = grid
    sel = (frac > 1e-4) & (frac < 1 - 1e-6)
    for gg in np.unique(g):
        m = sel & (g == gg)
        ref = oblique_shockwave_solver(
            "mu", M[m], "theta", th[m] / D, gamma=gg, flag="weak", to_dict=True
        )
        np.testing.assert_allclose(np.asarray(r.beta)[m] / D, ref["beta"], rtol=1e-7)
        np.testing.assert_allclose(np.asarray(r.M2)[m], ref["md"], rtol=1e-6)
        for f, k in (
            ("p_ratio", "pr"),
            ("rho_ratio", "dr"),
            ("T_ratio", "tr"),
            ("p0_ratio", "tpr"),
        ):
            np.testing.assert_allclose(np.asarray(getattr(r, f))[m], ref[k], rtol=1e-7)
    # and beta_from_mach_theta directly on a well-conditioned subset
    m = (frac > 1e-2) & (frac < 0.99) & (g == 1.4)
    np.testing.assert_allclose(
        np.asarray(r.beta)[m], beta_from_mach_theta(M[m], th[m] / D, 1.4)["weak"] * D, rtol=1e-9
    )


def test_total_pressure_never_rises_entropy_rises(grid):
    M, th, g, frac, r = grid
    p0 = np.asarray(r.p0_ratio)
    # round-off: p0 = exp((gamma ln rho - ln p)/(gamma-1)) amplifies eps by 1/(gamma-1) <= 10
    assert np.all(p0 <= 1.0 + 1e-14)
    # s2 - s1 = cp ln(T2/T1) - R ln(p2/p1) >= 0, i.e. gamma/(gamma-1) ln T - ln p >= 0, and it
    # equals -R ln(p02/p01)
    ds = g / (g - 1) * np.log(np.asarray(r.T_ratio)) - np.log(np.asarray(r.p_ratio))
    assert np.all(ds >= -1e-13)
    np.testing.assert_allclose(ds, -np.log(p0), atol=1e-12)
    assert np.all(np.asarray(r.p_ratio) >= 1.0)
    assert np.all(np.asarray(r.rho_ratio) < (g + 1) / (g - 1))


def test_weak_branch_supersonic_up_to_the_sonic_wave_angle(grid):
    # The weak branch is supersonic behind the shock only up to the sonic wave angle beta_s, which
    # lies just below beta* (theta_max); between beta_s and beta* the weak branch has M2 < 1.
    # beta_s in closed form (the M2 = 1 root of the oblique-shock relations, a quadratic in
    # sin^2 beta), computed here independently of jaxhsv.gas and checked just below:
    M, th, g, frac, r = grid
    s2 = ((g + 1) / 4 * M**2 - (3 - g) / 4
          + np.sqrt((g + 1) * ((g + 1) / 16 * M**4 + (g - 3) / 8 * M**2 + (g + 9) / 16))) / (g * M**2)
    beta_s = np.arcsin(np.sqrt(s2))
    # the closed form is the sonic point: normal-shock relations at beta_s give M2 = 1
    mn1 = M * np.sin(beta_s)
    mn2 = np.sqrt((1 + (g - 1) / 2 * mn1**2) / (g * mn1**2 - (g - 1) / 2))
    th_s = np.asarray(gas.deflection_from_wave_angle(M, beta_s, gamma=jnp.asarray(g)))
    np.testing.assert_allclose(mn2 / np.sin(beta_s - th_s), 1.0, atol=1e-12)
    beta, M2 = np.asarray(r.beta), np.asarray(r.M2)
    below, above = beta < beta_s - 1e-9, beta > beta_s + 1e-9
    assert below.sum() > 2000 and above.sum() > 100  # both sides are exercised by the grid
    assert np.all(M2[below] > 1.0) and np.all(M2[above] < 1.0)


# ------------------------------------------------------------------------- gradients


@pytest.mark.slow  # AD vs central differences below covers the default run
def test_check_grads_f64():
    M = jnp.array([2.0, 5.0, 1.3, 10.0])
    t = jnp.array([0.1, 0.3, 0.05, 0.6])
    g = jnp.array([1.4, 1.2, 1.67, 1.1])
    f = lambda M, t, g: gas.oblique_shock(M, t, gamma=g).p_ratio
    check_grads(f, (M, t, g), order=1, modes=("fwd", "rev"), atol=1e-6, rtol=1e-6)


@pytest.mark.slow
def test_check_grads_second_order_f64():
    # the custom_jvp rule calls the solver itself, so second derivatives are exact too
    M = jnp.array([2.0, 5.0, 1.3, 10.0])
    t = jnp.array([0.1, 0.3, 0.05, 0.6])
    g = jnp.array([1.4, 1.2, 1.67, 1.1])
    f = lambda M, t, g: gas.oblique_shock(M, t, gamma=g).p_ratio
    check_grads(f, (M, t, g), order=2, modes=("fwd", "rev"), atol=1e-6, rtol=1e-6)


def test_gradients_vs_central_differences():
    rng = np.random.default_rng(7)
    M = np.exp(rng.uniform(np.log(1.1), np.log(20.0), 40))
    g = rng.uniform(1.1, 1.67, 40)
    th = rng.uniform(0.02, 0.95, 40) * np.asarray(gas.max_deflection(M, gamma=jnp.asarray(g)))

    def outs(M, th, g):
        r = gas.oblique_shock(M, th, gamma=g)
        return jnp.stack([r.beta, r.M2, r.p_ratio, r.rho_ratio, r.T_ratio, r.p0_ratio])

    jac = jax.vmap(jax.jacfwd(outs, argnums=(0, 1, 2)))(M, th, g)
    for k, (x, h) in enumerate(((M, 1e-6), (th, 1e-7), (g, 1e-6))):
        args_p = [M, th, g]
        args_m = [M, th, g]
        args_p[k] = x + h
        args_m[k] = x - h
        fd = (np.asarray(outs(*args_p)) - np.asarray(outs(*args_m))).T / (2 * h)
        np.testing.assert_allclose(np.asarray(jac[k]), fd, rtol=2e-5, atol=1e-7)


def test_gradient_at_zero_deflection_is_linear_theory():
    # d(p2/p1)/dtheta at theta = 0+ = gamma M^2/sqrt(M^2 - 1) (Ackeret), finite beta gradient
    M = jnp.array([1.2, 2.0, 5.0, 20.0])
    dp = jax.vmap(jax.grad(lambda m, t: gas.oblique_shock(m, t).p_ratio, argnums=1))(M, 0.0 * M)
    np.testing.assert_allclose(dp, 1.4 * M**2 / np.sqrt(M**2 - 1), rtol=1e-12)
    db = jax.vmap(jax.grad(lambda m, t: gas.oblique_shock(m, t).beta, argnums=(0, 1)))(M, 0.0 * M)
    # beta(theta = 0) = asin(1/M): dbeta/dM = -1/(M sqrt(M^2-1))
    np.testing.assert_allclose(db[0], -1 / (M * np.sqrt(M**2 - 1)), rtol=1e-12)
    np.testing.assert_allclose(db[1], 2.4 * M**2 / (4 * (M**2 - 1)), rtol=1e-12)


def test_gradient_finite_at_invalid_points():
    # detached, theta < 0, subsonic, NaN: values NaN, gradients of the NaN-masked value finite
    M = jnp.array([2.0, 2.0, 0.8, 2.0])
    th = jnp.array([0.6, -0.1, 0.1, jnp.nan])
    f = lambda m, t: jnp.nan_to_num(gas.oblique_shock(m, t).p_ratio)
    g = jax.vmap(jax.grad(f, argnums=(0, 1)))(M, th)
    assert np.all(np.isfinite(np.asarray(g)))


# --------------------------------------------------------------- flags, dtype, vmap, errors


def test_invalid_points_flagged_never_raise():
    M = jnp.array([2.0, 2.0, 1.0, 0.5, jnp.inf, 2.0])
    th = jnp.array([30 * D, -0.01, 0.1, 0.1, 0.1, jnp.nan])
    r = gas.oblique_shock(M, th)  # concrete, out of domain: flags, does not raise
    assert not np.any(np.asarray(r.valid))
    assert np.all(np.isnan(stack(r)))
    assert [int(c) for c in r.regime] == [
        int(Regime.DETACHED_SHOCK),
        int(Regime.DETACHED_SHOCK),  # theta < 0 is not an attached compression
        int(Regime.SUBSONIC),
        int(Regime.SUBSONIC),
        int(Regime.NONFINITE_INPUT),
        int(Regime.NONFINITE_INPUT),
    ]
    # exactly at theta_max: attached (the double root), finite
    tm = gas.max_deflection(3.0)
    r = gas.oblique_shock(3.0, tm)
    assert bool(r.valid)
    np.testing.assert_allclose(r.beta, gas.max_deflection_wave_angle(3.0), rtol=1e-7)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="gamma"):
        gas.oblique_shock(2.0, 0.1, gamma=1.0)
    with pytest.raises(ValueError, match="gamma"):
        gas.max_deflection(2.0, gamma=0.9)
    with pytest.raises(ValueError, match=r"M1=0.5 is outside the valid range \[1, inf\)"):
        gas.normal_shock(0.5)
    with pytest.raises(ValueError, match="M1"):
        gas.normal_shock(np.nan)
    # under jit the same inputs give NaN instead
    assert np.isnan(jax.jit(gas.normal_shock)(0.5).p_ratio)


def test_float32_accuracy_and_dtype():
    rng = np.random.default_rng(3)
    M = np.exp(rng.uniform(np.log(1.05), np.log(30.0), 500)).astype(np.float32)
    frac = np.concatenate([rng.uniform(0.0, 0.99, 400), 10 ** rng.uniform(-9, -2, 100)])
    th = (frac * np.asarray(gas.max_deflection(M.astype(np.float64)))).astype(np.float32)
    r32 = gas.oblique_shock(M, th)
    r64 = gas.oblique_shock(M.astype(np.float64), th.astype(np.float64))
    for f in FIELDS:
        assert getattr(r32, f).dtype == jnp.float32
        # f32: 1e-5 relative everywhere up to 0.99 theta_max (p0 loses a digit to exp/log)
        np.testing.assert_allclose(getattr(r32, f), getattr(r64, f), rtol=3e-5)
    assert gas.normal_shock(jnp.float32(2.0)).M2.dtype == jnp.float32


@pytest.mark.slow  # turn's vmap/loop test covers the shared code path in the default run
def test_vmap_loop_jit_agree():
    M = np.array([1.5, 3.0, 7.0])
    th = np.array([0.05, 0.3, 0.5])
    vm = jax.vmap(gas.oblique_shock)(M, th)
    jt = jax.jit(gas.oblique_shock)(M, th)
    for i in range(3):
        one = gas.oblique_shock(float(M[i]), float(th[i]))
        for f in FIELDS:
            np.testing.assert_allclose(getattr(vm, f)[i], getattr(one, f), rtol=1e-14)
            np.testing.assert_allclose(getattr(jt, f)[i], getattr(one, f), rtol=1e-14)


def test_newton_step_count_is_converged(monkeypatch):
    # the fixed step count of the polish (docs/gas.md) must give the converged root: compare
    # with 12 steps over theta/theta_max from 1e-12 to 1 - 1e-9, in float64 and float32
    import jaxhsv.gas._shocks as S

    rng = np.random.default_rng(8)
    M = np.exp(rng.uniform(np.log(1.01), np.log(50.0), 1500))
    frac = np.concatenate(
        [
            rng.uniform(0, 1, 500),
            1 - 10 ** rng.uniform(-9, -1, 500),
            10 ** rng.uniform(-12, -1, 500),
        ]
    )
    th = frac * np.asarray(gas.max_deflection(M))
    tt = np.tan(th)

    def solve(n, dt):
        monkeypatch.setattr(S, "_N_NEWTON", n)
        f = jax.jit(lambda a, b: S._weak_y_solve(a, b, 1.4))  # fresh trace per call
        return np.asarray(f(jnp.asarray(M, dt), jnp.asarray(tt, dt)), np.float64)

    n0 = S._N_NEWTON
    y, y12 = solve(n0, jnp.float64), solve(12, jnp.float64)
    # within 1e-6 of theta_max the root is a near-double root: 2e-12 differences there
    np.testing.assert_allclose(y, y12, rtol=5e-12, atol=1e-300)
    m = frac < 0.99
    y32, y32_12 = solve(n0, jnp.float32), solve(12, jnp.float32)
    np.testing.assert_allclose(y32[m], y32_12[m], rtol=2e-6)
