"""The signed-turning-angle primitive ``jaxhsv.gas.turn`` used by the panel aerodynamics.

Independent checks: the branches equal oblique_shock / expansion; the linear (Ackeret) slope of
p2/p1 from both sides of delta = 0; Busemann's second-order coefficient, which shock and
expansion share (Anderson, *Modern Compressible Flow*, sec. 9.8; Liepmann & Roshko, sec. 4.16):
    p2/p1 - 1 = C1 delta + C2 delta^2 + O(delta^3),
    C1 = gamma M^2/sqrt(M^2-1), C2 = gamma M^2 ((gamma+1) M^4 - 4(M^2-1)) / (4 (M^2-1)^2).
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from jaxhsv import Regime, gas


D = np.pi / 180
FIELDS = ("M2", "p_ratio", "T_ratio", "rho_ratio", "p0_ratio", "beta")


def c1(M, g):
    return g * M**2 / np.sqrt(M**2 - 1)


def c2(M, g):
    return g * M**2 * ((g + 1) * M**4 - 4 * (M**2 - 1)) / (4 * (M**2 - 1) ** 2)


def test_branches_equal_the_primitives():
    M = jnp.array([1.5, 3.0, 8.0, 3.0, 8.0, 2.0])
    d = jnp.array([0.1, 0.3, 0.5, -0.2, -0.6, 0.0])
    for g in (1.2, 1.4):
        r = gas.turn(M, d, gamma=g)
        sh = gas.oblique_shock(M[:3], d[:3], gamma=g)
        ex = gas.expansion(M[3:5], -d[3:5], gamma=g)
        # rtol 1e-12: the same formulas, fused differently by XLA inside turn's jit
        for f in ("M2", "p_ratio", "T_ratio", "rho_ratio", "p0_ratio", "beta"):
            np.testing.assert_allclose(getattr(r, f)[:3], getattr(sh, f), rtol=1e-12)
        for f in ("M2", "p_ratio", "T_ratio", "rho_ratio"):
            np.testing.assert_allclose(getattr(r, f)[3:5], getattr(ex, f), rtol=1e-12)
        np.testing.assert_allclose(r.p0_ratio[3:], 1.0, rtol=0)
        # delta <= 0: beta is the Mach angle (leading wave of the fan / the delta -> 0 shock)
        np.testing.assert_allclose(r.beta[3:], np.arcsin(1 / M[3:]), rtol=1e-14)
        np.testing.assert_allclose(
            [r.M2[5], r.p_ratio[5], r.T_ratio[5], r.rho_ratio[5]], [2.0, 1, 1, 1], rtol=1e-14
        )
        assert np.all(np.asarray(r.regime) == 0)


def test_continuous_and_second_order_through_zero():
    M = np.array([1.3, 2.0, 5.0, 10.0])
    for g in (1.2, 1.4):
        for d in (1e-9, 1e-4, 1e-3, 1e-2):
            pp = np.asarray(gas.turn(M, np.full(4, d), gamma=g).p_ratio)
            pm = np.asarray(gas.turn(M, np.full(4, -d), gamma=g).p_ratio)
            # first order (odd part) and second order (even part): shock and expansion agree
            # odd part: C1 delta + O(delta^3); allow the cubic term generously
            err = np.abs((pp - pm) / (2 * d) / c1(M, g) - 1)
            assert np.all(err <= 1e-6 + 25 * d**2), err
            even = 0.5 * (pp + pm) - 1.0
            if d >= 1e-4:
                # even part = C2 delta^2 + O(delta^3) (the cubic terms of shock and expansion
                # differ), so the relative error must shrink like delta: measured <= 0.29 delta
                err2 = np.abs(even / d**2 / c2(M, g) - 1)
                assert np.all(err2 <= 0.5 * d), err2


@jax.jit
def turn_jacobian(M, d, g):
    """d(M2, p, T, rho)/d(M1, delta) per point, nan-masked values -> 0 (one compile)."""

    def outs(m, dd, gg):
        r = gas.turn(m, dd, gamma=gg)
        return jnp.nan_to_num(jnp.stack([r.M2, r.p_ratio, r.T_ratio, r.rho_ratio]))

    return jax.vmap(jax.jacfwd(outs, argnums=(0, 1)))(M, d, g)


def test_one_sided_derivatives_at_zero_equal_linear_theory():
    # 7 points: the same shape as the flags test, so turn_jacobian compiles once
    M = jnp.array([1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 20.0])
    for g in (1.1, 1.4):
        gg = jnp.full_like(M, g)
        J = {d0: turn_jacobian(M, jnp.full_like(M, d0), gg) for d0 in (0.0, 1e-10, -1e-10)}
        for dM, dd in J.values():
            # dp/ddelta = gamma M^2/sqrt(M^2-1) at 0 and from both sides
            np.testing.assert_allclose(dd[:, 1], c1(np.asarray(M), g), rtol=1e-8)
            assert np.all(np.isfinite(np.asarray(dM))) and np.all(np.isfinite(np.asarray(dd)))
            # T, rho, M2 slopes: the same from both sides
            np.testing.assert_allclose(dd, J[0.0][1], rtol=1e-6)
        # dp/dM at delta = 0 is 0 (both branches give the freestream)
        np.testing.assert_allclose(J[0.0][0][:, 1], 0.0, atol=1e-12)


def test_jacobian_vs_central_differences_both_branches():
    # AD (turn_jacobian, already compiled for 7 points) vs central differences of turn
    M = jnp.array([2.0, 4.0, 6.0, 1.5, 3.0, 8.0, 1.2])
    d = jnp.array([0.2, -0.3, 0.05, -0.1, 0.4, -0.02, -0.25])
    g = jnp.full_like(M, 1.4)
    dM, dd = turn_jacobian(M, d, g)

    def vals(m, dl):
        r = gas.turn(m, dl)
        return np.stack(
            [np.asarray(getattr(r, f)) for f in ("M2", "p_ratio", "T_ratio", "rho_ratio")]
        ).T

    h = 1e-6
    np.testing.assert_allclose(
        dM, (vals(M + h, d) - vals(M - h, d)) / (2 * h), rtol=1e-6, atol=1e-9
    )
    np.testing.assert_allclose(
        dd, (vals(M, d + h) - vals(M, d - h)) / (2 * h), rtol=1e-6, atol=1e-9
    )


@pytest.mark.slow
def test_check_grads_both_branches():
    M = jnp.array([2.0, 4.0, 6.0, 1.5])
    d = jnp.array([0.2, -0.3, 0.05, -0.1])
    g = jnp.array([1.4, 1.2, 1.3, 1.1])
    check_grads(
        lambda m, dd, g: gas.turn(m, dd, gamma=g).p_ratio,
        (M, d, g),
        order=1,
        modes=("rev",),
        eps=1e-6,
    )


@pytest.mark.slow
def test_check_grads_both_branches_all_fields():
    M = jnp.array([2.0, 4.0, 6.0, 1.5])
    d = jnp.array([0.2, -0.3, 0.05, -0.1])
    g = jnp.array([1.4, 1.2, 1.3, 1.1])
    # The three fields stacked into one output: check_grads projects it on random tangents and
    # cotangents, so a wrong derivative of any one field fails, and one set of programs is
    # compiled instead of three; jitted, so they are compiled rather than dispatched op by op
    # (cold, one run each: one jitted function per field 25.5 s, stacked 17.3 s).
    check_grads(
        jax.jit(lambda m, dd, g: jnp.stack(
            [getattr(gas.turn(m, dd, gamma=g), f) for f in ("M2", "T_ratio", "rho_ratio")])),
        (M, d, g),
        order=2,
        modes=("fwd", "rev"),
        eps=1e-6,
    )


def test_flags_nan_and_never_raise():
    nu3 = float(gas.prandtl_meyer(3.0))
    M = jnp.array([3.0, 3.0, 1.0, 0.7, jnp.nan, 3.0, -jnp.inf])
    d = jnp.array([40 * D, -(gas.nu_max() - nu3) - 0.01, 0.1, -0.1, 0.1, jnp.inf, jnp.nan])
    r = gas.turn(M, d)  # concrete and out of domain: flags only
    assert [int(c) for c in r.regime] == [
        int(Regime.DETACHED_SHOCK),
        int(Regime.PRANDTL_MEYER_LIMIT),
        int(Regime.SUBSONIC),
        int(Regime.SUBSONIC),
        int(Regime.NONFINITE_INPUT),
        int(Regime.NONFINITE_INPUT),
        int(Regime.NONFINITE_INPUT),
    ]
    for f in FIELDS:
        assert np.all(np.isnan(np.asarray(getattr(r, f))))
    # gradients at invalid points (NaN masked by the caller) are finite, so a batch with a few
    # bad points does not poison the gradient of the rest
    g = turn_jacobian(M, d, jnp.full_like(M, 1.4))
    assert np.all(np.isfinite(np.asarray(g[0]))) and np.all(np.isfinite(np.asarray(g[1])))
    with pytest.raises(ValueError, match="gamma"):
        gas.turn(3.0, 0.1, gamma=0.5)


def test_invariants_random():
    rng = np.random.default_rng(11)
    M = np.exp(rng.uniform(np.log(1.05), np.log(25.0), 2000))
    tmax = np.asarray(gas.max_deflection(M))
    room = gas.nu_max() - np.asarray(gas.prandtl_meyer(M))  # expansion room before vacuum
    u = rng.uniform(-1.0, 1.0, 2000)
    d = np.where(u > 0, u * tmax, 0.999 * u * room)
    # plus a sweep in delta at M = 4 (pressure must rise monotonically), in the same call
    dd = np.linspace(-0.5, 0.9, 300) * float(gas.max_deflection(4.0))
    rr = gas.turn(np.concatenate([M, np.full_like(dd, 4.0)]), np.concatenate([d, dd]))
    r = jax.tree_util.tree_map(lambda a: a[:2000], rr)
    pp = np.asarray(rr.p_ratio[2000:])
    comp = d > 0
    assert np.all(np.asarray(r.regime) == 0)
    p0 = np.asarray(r.p0_ratio)
    assert np.all(p0[comp] <= 1.0 + 1e-15) and np.all(p0[~comp] == 1.0)
    p = np.asarray(r.p_ratio)
    assert np.all(p[comp] > 1.0) and np.all(p[~comp] <= 1.0)
    assert np.all(np.diff(pp) > 0)


def test_float32_and_vmap_loop():
    M = jnp.asarray([2.0, 3.0, 6.0], jnp.float32)
    d = jnp.asarray([0.1, -0.2, 0.0], jnp.float32)
    r = gas.turn(M, d)
    vm = jax.vmap(gas.turn)(np.asarray(M, np.float64), np.asarray(d, np.float64))
    for f in FIELDS:
        assert getattr(r, f).dtype == jnp.float32
        np.testing.assert_allclose(getattr(r, f), getattr(vm, f), rtol=2e-5)
    assert r.regime.dtype == jnp.int32
    for i in range(3):
        one = gas.turn(float(M[i]), float(d[i]))
        for f in FIELDS:
            np.testing.assert_allclose(getattr(vm, f)[i], getattr(one, f), rtol=1e-14)


def test_turn_with_pair_equals_turn_of_each_face():
    # one shock and one expansion per +-d pair (the elevator's two faces): the same
    # values as turn() of every face, and the same derivatives, also at d = 0 exactly, where the
    # -d face takes the shock branch at zero deflection (beta has a kink there, as in turn())
    from jaxhsv.gas._turn import turn_with_pair

    M = jnp.asarray(7.3)
    singles = jnp.asarray([0.05, -0.08, 0.0])
    for d in (0.0, 0.07, -0.07, 1e-9, -1e-9, 0.9, -0.9, jnp.nan):
        d = jnp.asarray(d)
        got = turn_with_pair(M, singles, d[None])
        ref = gas.turn(M, jnp.concatenate([singles, jnp.stack([d, -d])]))
        for f in FIELDS:
            np.testing.assert_allclose(np.asarray(getattr(got, f)), np.asarray(getattr(ref, f)),
                                       rtol=1e-13, atol=1e-15, err_msg=f"{f} at d={d}")
        np.testing.assert_array_equal(np.asarray(got.regime), np.asarray(ref.regime))
        if not np.isfinite(d) or abs(float(d)) > 0.5:
            continue
        for f in FIELDS[:-1]:  # derivatives in d and in M of every field but beta
            jg = jax.jacfwd(lambda d, M, f=f: getattr(turn_with_pair(M, singles, d[None]), f)[3:],
                            argnums=(0, 1))(d, M)
            jr = jax.jacfwd(lambda d, M, f=f: getattr(gas.turn(M, jnp.stack([d, -d])), f),
                            argnums=(0, 1))(d, M)
            for a, b in zip(jg, jr):
                np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-9, atol=1e-12,
                                           err_msg=f"d {f}/d(d, M) at d={d}")
