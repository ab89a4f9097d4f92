"""Isentropic relations, Prandtl-Meyer function and its inverse, expansion by a turning angle.

References: NACA Report 1135 Table I (isentropic flow and nu, gamma = 1.4, 4 significant
digits); pygasflow tests (VT calculator values, anchors section 16 D); the PySAGAS expansion
test case recomputed in anchors 16 D; pygasflow 1.4.1 as a live test-only oracle (GPLv3:
imported only).
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from pygasflow.isentropic import m_from_prandtl_meyer_angle, prandtl_meyer_angle

from jaxhsv import Regime, gas


D = np.pi / 180
NU_MAX_14 = 130.45407685048605 * D  # (pi/2)(sqrt(6) - 1)


def test_isentropic_naca1135_table_and_pygasflow():
    r = gas.isentropic(jnp.array([0.0, 1.0, 2.0, 3.0]))
    # NACA 1135 Table I (gamma = 1.4): M = 2: p/p0 .1278, T/T0 .5556, rho/rho0 .2300, A/A* 1.688;
    # M = 3: .02722, .3571, .07623, 4.235
    np.testing.assert_allclose(r.p_p0[2:], [0.1278, 0.02722], rtol=4e-4)
    np.testing.assert_allclose(r.T_T0[2:], [0.5556, 0.3571], rtol=2e-4)
    np.testing.assert_allclose(r.rho_rho0[2:], [0.2300, 0.07623], rtol=3e-4)
    np.testing.assert_allclose(r.A_Astar[2:], [1.688, 4.235], rtol=3e-4)
    # pygasflow tests (anchors 16 D)
    np.testing.assert_allclose(r.p_p0[2:], [0.12780452, 0.02722368], atol=1e-8)
    np.testing.assert_allclose(r.A_Astar[2:], [1.6875, 4.2345679], rtol=1e-8)
    # M = 0: stagnation; M = 1: A/A* = 1, T/T0 = 2/(gamma+1)
    assert float(r.T_T0[0]) == 1.0 and np.isinf(r.A_Astar[0])
    np.testing.assert_allclose([r.A_Astar[1], r.T_T0[1]], [1.0, 2 / 2.4], rtol=1e-15)
    # the three ratios obey the perfect-gas law p/p0 = (rho/rho0)(T/T0) for any gamma
    for g in (1.1, 1.2, 5 / 3):
        q = gas.isentropic(jnp.array([0.3, 2.0, 9.0]), gamma=g)
        np.testing.assert_allclose(q.p_p0, q.rho_rho0 * q.T_T0, rtol=1e-14)


def test_mach_from_area_ratio_roundtrip_and_limits():
    M = jnp.array([1.0, 1.001, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0])
    for g in (1.05, 1.2, 1.4, 5 / 3):
        A = gas.isentropic(M, gamma=g).A_Astar
        back = gas.mach_from_area_ratio(A, gamma=g)
        # near M = 1 the inverse is conditioned as sqrt(eps): M - 1 ~ sqrt(A - 1)
        np.testing.assert_allclose(back, M, rtol=5e-12)
    np.testing.assert_allclose(gas.mach_from_area_ratio(4.2345679), 3.0, rtol=1e-8)
    with pytest.raises(ValueError, match="A_Astar"):
        gas.mach_from_area_ratio(0.9)
    assert np.isnan(jax.jit(gas.mach_from_area_ratio)(0.9))


def test_mach_from_area_ratio_gradients():
    A = jnp.array([1.2, 2.0, 6.35, 50.0])
    g = jnp.array([1.4, 1.3, 1.2, 1.1])
    check_grads(
        lambda A, g: gas.mach_from_area_ratio(A, gamma=g), (A, g), order=1, modes=("fwd", "rev")
    )
    # dM/dA = 1/(dA/dM) at the solution
    M = gas.mach_from_area_ratio(A, gamma=g)
    dA = jax.vmap(jax.grad(lambda m, gg: gas.isentropic(m, gamma=gg).A_Astar))(M, g)
    dM = jax.vmap(jax.grad(lambda a, gg: gas.mach_from_area_ratio(a, gamma=gg)))(A, g)
    np.testing.assert_allclose(dM, 1 / dA, rtol=1e-12)


def test_prandtl_meyer_reference_values():
    nu = gas.prandtl_meyer(jnp.array([1.0, 2.0, 3.0, 1e9]))
    # pygasflow tests (anchors 16 D): nu(2) = 26.3797608, nu(3) = 49.7573467 deg; NACA 1135
    # Table I: 26.38 deg at M = 2; nu(1) = 0; nu(inf) = nu_max = 130.454 deg
    np.testing.assert_allclose(nu[1:3] / D, [26.3797608, 49.7573467], rtol=3e-9)
    assert float(nu[0]) == 0.0
    np.testing.assert_allclose(nu[3], NU_MAX_14, rtol=1e-8)
    np.testing.assert_allclose(gas.nu_max(1.4), NU_MAX_14, rtol=1e-15)
    np.testing.assert_allclose(gas.inverse_prandtl_meyer(49.7573467 * D), 3.0, rtol=1e-8)


def test_inverse_prandtl_meyer_roundtrip_near_limits():
    # gamma threaded (PySAGAS' inv_pm bug dropped it), M from 1 to 1e5, nu up to nu_max
    M = jnp.array([1.0, 1.0 + 1e-6, 1.01, 1.5, 3.0, 10.0, 42.0, 43.0, 100.0, 1e3])
    for g in (1.05, 1.1, 1.2, 1.4, 5 / 3):
        nu = gas.prandtl_meyer(M, gamma=g)
        np.testing.assert_allclose(gas.inverse_prandtl_meyer(nu, gamma=g), M, rtol=1e-10)
        nm = gas.nu_max(g)
        frac = jnp.array([0.0, 1e-9, 0.5, 0.9, 0.999, 1 - 1e-6, 1 - 1e-9])
        Mx = gas.inverse_prandtl_meyer(frac * nm, gamma=g)
        assert np.all(np.isfinite(np.asarray(Mx))) and np.all(np.diff(np.asarray(Mx)) > 0)
        np.testing.assert_allclose(
            gas.prandtl_meyer(Mx, gamma=g), frac * nm, rtol=1e-13, atol=1e-15
        )


def test_inverse_prandtl_meyer_vs_pygasflow():
    # pygasflow bisects on M in [1, 100]; compare inside that bracket
    rng = np.random.default_rng(5)
    M = np.exp(rng.uniform(0.0, np.log(90.0), 400))
    for g in (1.2, 1.4):
        nu_deg = prandtl_meyer_angle(M, g)
        # rtol 1e-9: both evaluate the same formula; near M = 1 nu ~ (M-1)^1.5 loses digits
        np.testing.assert_allclose(gas.prandtl_meyer(M, gamma=g) / D, nu_deg, rtol=1e-9)
        ours = np.asarray(gas.inverse_prandtl_meyer(nu_deg * D, gamma=g))
        np.testing.assert_allclose(ours, m_from_prandtl_meyer_angle(nu_deg, g), rtol=1e-7)


def test_prandtl_meyer_gradients():
    # dnu/dM = sqrt(M^2-1)/(M(1+(gamma-1)M^2/2)): 0 (finite) at M = 1, correct elsewhere
    M = jnp.array([1.0, 1.0 + 1e-12, 1.3, 2.0, 8.0])
    d = jax.vmap(jax.grad(gas.prandtl_meyer))(M)
    np.testing.assert_allclose(
        d, np.sqrt(M**2 - 1) / (M * (1 + 0.2 * M**2)), rtol=1e-12, atol=1e-15
    )
    check_grads(
        lambda m, g: gas.prandtl_meyer(m, gamma=g),
        (M[2:], jnp.array([1.4, 1.2, 1.1])),
        order=1,
        modes=("fwd", "rev"),
        eps=1e-6,
    )
    # the inverse: dM/dnu = 1/(dnu/dM); finite everywhere in (0, nu_max), incl. large M
    nu = jnp.array([0.01, 0.5, 1.5, 0.999 * NU_MAX_14])
    dM = jax.vmap(jax.grad(gas.inverse_prandtl_meyer))(nu)
    Mn = gas.inverse_prandtl_meyer(nu)
    np.testing.assert_allclose(dM, 1 / jax.vmap(jax.grad(gas.prandtl_meyer))(Mn), rtol=1e-12)
    check_grads(
        lambda n, g: gas.inverse_prandtl_meyer(n, gamma=g),
        (nu[:3], jnp.array([1.4, 1.3, 1.2])),
        order=1,
        modes=("fwd", "rev"),
        eps=1e-6,
    )


def test_expansion_pysagas_case_and_isentropic_consistency():
    # PySAGAS test (anchors 16 D): M1 = 1.5 turned 15 deg, p1 = 101 kPa, T1 = 288 K ->
    # M2 = 2.01911, p2 = 45997.8 Pa, T2 = 230.04 K (recomputed there)
    e = gas.expansion(1.5, 15 * D)
    np.testing.assert_allclose(e.M2, 2.01911, atol=1e-5)
    np.testing.assert_allclose(e.p_ratio * 101e3, 45997.8, atol=0.1)
    np.testing.assert_allclose(e.T_ratio * 288.0, 230.04, atol=0.01)
    # constant stagnation state: ratios equal those of the isentropic relations
    M1 = jnp.array([1.2, 2.0, 5.0])
    dth = jnp.array([0.3, 0.2, 0.1])
    for g in (1.2, 1.4):
        e = gas.expansion(M1, dth, gamma=g)
        i1, i2 = gas.isentropic(M1, gamma=g), gas.isentropic(e.M2, gamma=g)
        np.testing.assert_allclose(e.p_ratio, i2.p_p0 / i1.p_p0, rtol=1e-13)
        np.testing.assert_allclose(e.rho_ratio, i2.rho_rho0 / i1.rho_rho0, rtol=1e-13)
        np.testing.assert_allclose(
            gas.prandtl_meyer(e.M2, gamma=g), gas.prandtl_meyer(M1, gamma=g) + dth, rtol=1e-13
        )
    # no turn: identity
    e0 = gas.expansion(3.0, 0.0)
    np.testing.assert_allclose(
        [e0.M2, e0.p_ratio, e0.T_ratio, e0.rho_ratio], [3.0, 1.0, 1.0, 1.0], rtol=1e-14
    )


def test_expansion_flags_and_limits():
    nu3 = float(gas.prandtl_meyer(3.0))
    M = jnp.array([3.0, 3.0, 3.0, 0.9, jnp.nan])
    dth = jnp.array([NU_MAX_14 - nu3 - 1e-6, NU_MAX_14 - nu3, 2.0, 0.1, 0.1])
    e = gas.expansion(M, dth)
    assert np.isfinite(e.M2[0]) and float(e.M2[0]) > 1e4 and float(e.p_ratio[0]) < 1e-15
    assert [int(c) for c in e.regime] == [
        0,
        int(Regime.PRANDTL_MEYER_LIMIT),
        int(Regime.PRANDTL_MEYER_LIMIT),
        int(Regime.SUBSONIC),
        int(Regime.NONFINITE_INPUT),
    ]
    assert np.all(np.isnan(np.asarray(e.p_ratio[1:])))


def test_bad_inputs_raise_and_jit_gives_nan():
    with pytest.raises(ValueError, match="M"):
        gas.prandtl_meyer(0.5)
    with pytest.raises(ValueError, match=r"nu=2\.5 rad is outside the valid range"):
        gas.inverse_prandtl_meyer(2.5)
    with pytest.raises(ValueError, match="M"):
        gas.isentropic(-0.1)
    with pytest.raises(ValueError, match="gamma"):
        gas.expansion(2.0, 0.1, gamma=1.0)
    assert np.isnan(jax.jit(gas.inverse_prandtl_meyer)(2.5))
    assert np.isnan(jax.jit(gas.prandtl_meyer)(0.5))


def test_float32():
    M = jnp.asarray([1.0, 1.5, 3.0, 10.0], jnp.float32)
    nu = gas.prandtl_meyer(M)
    assert nu.dtype == jnp.float32
    np.testing.assert_allclose(
        nu, gas.prandtl_meyer(np.asarray(M, np.float64)), rtol=2e-6, atol=1e-7
    )
    back = gas.inverse_prandtl_meyer(nu[1:])
    assert back.dtype == jnp.float32
    np.testing.assert_allclose(back, M[1:], rtol=2e-5)
    e = gas.expansion(M[1:], jnp.float32(0.2))
    assert e.M2.dtype == jnp.float32 and e.regime.dtype == jnp.int32
    np.testing.assert_allclose(
        e.p_ratio, gas.expansion(np.asarray(M[1:], np.float64), 0.2).p_ratio, rtol=2e-5
    )
    A = gas.isentropic(M[1:]).A_Astar
    np.testing.assert_allclose(gas.mach_from_area_ratio(A), M[1:], rtol=2e-5)


@pytest.mark.slow
def test_prandtl_meyer_second_order_grads():
    check_grads(
        lambda m, g: gas.prandtl_meyer(m, gamma=g),
        (jnp.array([1.3, 2.0, 8.0]), jnp.array([1.4, 1.2, 1.1])),
        order=2,
        modes=("fwd", "rev"),
        eps=1e-6,
    )
    check_grads(
        lambda n: gas.inverse_prandtl_meyer(n),
        (jnp.array([0.1, 0.5, 1.5]),),
        order=2,
        modes=("fwd", "rev"),
        eps=1e-6,
    )


def test_inverse_pm_step_count_is_converged(monkeypatch):
    # the fixed Newton step count (docs/gas.md) gives the converged root: compare with 40 steps
    import jaxhsv.gas._prandtl_meyer as P

    rng = np.random.default_rng(9)
    for g in (1.05, 1.4, 5 / 3):
        frac = np.concatenate([rng.uniform(0, 1, 300), 10 ** rng.uniform(-12, -1, 100)])
        nu = jnp.asarray(frac * gas.nu_max(g))
        _assert_step_count_converged(monkeypatch, P, "_PM_ITERS", P._inverse_pm_solve, nu, g, 40)


def _assert_step_count_converged(monkeypatch, module, attr, solve, x, g, n_ref):
    """``solve(x, g)`` with the module's fixed step count equals it with ``n_ref`` steps."""
    out = {}
    for n in (getattr(module, attr), n_ref):
        monkeypatch.setattr(module, attr, n)
        out[n] = np.asarray(jax.jit(lambda a, gg: solve(a, gg))(x, g))
    np.testing.assert_allclose(out[n_ref], list(out.values())[0], rtol=1e-14)


def test_area_ratio_step_count_is_converged(monkeypatch):
    # the fixed Newton step count of the area-ratio inverse gives the converged root: compare
    # with 30 steps (relative 1e-14 away from the sonic point, where the conditioning is
    # eps/(M - 1))
    import jaxhsv.gas._isentropic as I

    rng = np.random.default_rng(11)
    A = jnp.asarray(np.exp(rng.uniform(np.log(1.01), np.log(1e8), 600)))
    for g in (1.05, 1.4, 5 / 3):
        _assert_step_count_converged(monkeypatch, I, "_N_AREA", I._solve_area_ratio, A, g, 30)


def test_static_gamma_inverse_pm_equals_the_converged_root(monkeypatch):
    # the Python-float-gamma solver (fitted start + 1 Halley step, used by the FPM's turns) gives
    # the root of 40 Halley steps from the asymptotic starts, over nu/nu_max from 1e-15 to
    # 1 - 1e-9; its derivative is 1/(dnu/dM)
    import jaxhsv.gas._prandtl_meyer as P

    monkeypatch.setattr(P, "_PM_ITERS", 40)
    rng = np.random.default_rng(19)
    for g in (1.05, 1.2, 1.4, 5 / 3):
        frac = np.concatenate([rng.uniform(0, 1, 400), 10 ** rng.uniform(-15, -1, 100),
                               1 - 10 ** rng.uniform(-9, -1, 100), [0.5, 1e-300]])
        nu = jnp.asarray(frac * gas.nu_max(g))
        ref = np.asarray(jax.jit(lambda a, gg: P._inverse_pm_solve(a, gg))(nu, g))
        got = np.asarray(jax.jit(lambda a, g=g: P._inverse_pm_static(a, g))(nu))
        # relative 1e-14 in M, plus the problem's own conditioning near the limit,
        # eps nu_max/(nu_max - nu) (the two solvers' roots differ by rounding there)
        tol = 1e-14 + 8 * np.finfo(float).eps / (1 - frac)
        err = np.abs(got - ref) / ref
        assert np.all(err <= tol), (g, float(np.max(err / tol)))
    # the derivative: exact inverse-function rule, against the traced solver's
    nu = jnp.asarray([0.1, 0.5, 1.2])
    d = jax.vmap(jax.grad(lambda a: P._inverse_pm_static(a, 1.4)))(nu)
    d_ref = jax.vmap(jax.grad(lambda a: P._inverse_pm(a, 1.4)))(nu)
    np.testing.assert_allclose(np.asarray(d), np.asarray(d_ref), rtol=1e-12)


def test_static_pow_equals_power():
    import jaxhsv.gas._prandtl_meyer as P

    x = jnp.asarray(np.linspace(0.01, 5.0, 101))
    for c in (3.5, 2.5, 0.5, 1.0, 4.0, 7.5, 0.3, 1.0 / 0.67):
        np.testing.assert_allclose(np.asarray(P._static_pow(x, c)), np.asarray(x) ** c,
                                   rtol=8e-16 * max(1.0, abs(c) * 4))
