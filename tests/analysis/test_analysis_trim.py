"""Trim (docs/contract.md §10) validated on Parker's rigid COM (fully known, docs/contract.md
§9)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv.analysis import TrimCode, TrimError, trim
from jaxhsv.analysis._trim import trim_envelope
from jaxhsv.dynamics import eom
from jaxhsv.models.parker import ParkerCOM
from jaxhsv.units import DEG


V0, H0 = 7702.0808, 85000.0
# Parker et al. (2007) published trim at this condition (docs/contract.md §10).
PUBLISHED = dict(alpha=1.6443 * DEG, delta_e=12.539 * DEG, phi=0.26807)


@pytest.fixture(scope="module")
def model():
    return ParkerCOM()


@pytest.fixture(scope="module")
def res(model):
    return trim(model, velocity=V0, altitude=H0)


def test_parker_published_trim(res):
    assert bool(res.converged) and int(res.result) == TrimCode.SUCCESS
    for k, v in PUBLISHED.items():
        assert float(getattr(res, k)) == pytest.approx(v, rel=1e-3), k
    assert res.eta.shape == (0,)
    assert float(res.residual_norm) < 1e-12


def test_trim_state_is_an_equilibrium(model, res):
    # Independent of the solver's own residual: evaluate the EOM at the returned point.
    xdot = np.asarray(eom(model, res.x, res.u))
    assert np.max(np.abs(xdot[:3] / np.array([32.17, 32.17 / V0, 1.0]))) < 1e-10
    assert xdot[3] == 0.0 and abs(xdot[4]) < 1e-9  # theta = alpha, Q = 0: level flight
    assert float(res.x[1]) == float(res.x[3])


def test_from_mach_equals_from_velocity(model, res):
    r2 = trim(model, mach=float(res.mach), altitude=H0)
    np.testing.assert_allclose(r2.unknowns, res.unknowns, rtol=1e-10)


def test_guess_and_warm_start(model, res):
    r2 = trim(model, velocity=V0, altitude=H0, guess=res)
    assert bool(r2.converged) and int(r2.iterations) <= 2
    np.testing.assert_allclose(r2.unknowns, res.unknowns, rtol=1e-10)


def test_infeasible_request_reports_failure(model):
    # At 30,000 ft the drag at Mach ~7.7 needs phi above its bound (1.5): not trimmable.
    r = trim(model, velocity=V0, altitude=30000.0)
    assert not bool(r.converged)
    assert int(r.result) == TrimCode.AT_BOUND
    assert float(r.residual_norm) > 1e-3 and np.isfinite(float(r.residual_norm))
    assert r.residual_names[int(r.worst)] == "V_dot"
    assert "pinned at its bound" in r.message()
    with pytest.raises(TrimError, match="V_dot"):
        trim(model, velocity=V0, altitude=30000.0, throw=True)


def test_bad_inputs(model):
    with pytest.raises(ValueError, match="mach"):
        trim(model, mach=0.8, altitude=H0)
    with pytest.raises(ValueError, match="altitude"):
        trim(model, mach=8.0, altitude=400000.0)
    with pytest.raises(ValueError, match="guess"):
        trim(model, mach=8.0, altitude=H0, guess=jnp.zeros(5))
    with pytest.raises(ValueError, match="exactly one"):
        trim(model, mach=8.0, velocity=V0, altitude=H0)
    with pytest.raises(ValueError, match="alpha"):
        trim(model, mach=8.0, altitude=H0, guess=jnp.array([0.5, 0.1, 0.3]))
    with pytest.raises(ValueError, match="velocity"):
        trim(model, velocity=-5.0, altitude=H0)


def test_implicit_derivative_vs_resolved_trims(model):
    # d(trim)/d(mass, C_M^0, V) by the implicit function theorem (forward mode) against
    # central differences of independently re-solved trims.
    def f(theta):
        mdl = eqx.tree_at(lambda m: (m.m, m.CM_0), model, (theta[0], theta[1]))
        r = trim(mdl, velocity=theta[2], altitude=H0)
        return jnp.stack([r.alpha, r.delta_e, r.phi])

    th = jnp.array([300.0, 0.18979, V0])
    J = np.asarray(jax.jacfwd(f)(th))
    steps = np.array([1e-2, 1e-5, 1e-2])
    for j in range(3):
        e = np.zeros(3)
        e[j] = steps[j]
        fd = (np.asarray(f(th + e)) - np.asarray(f(th - e))) / (2 * steps[j])
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-5, atol=1e-12)


@pytest.mark.slow
def test_implicit_reverse_mode(model):
    g = eqx.filter_grad(lambda m: trim(m, velocity=V0, altitude=H0).phi)(model)
    h = 1e-3
    fd = (trim(ParkerCOM(m=300 + h), velocity=V0, altitude=H0).phi
          - trim(ParkerCOM(m=300 - h), velocity=V0, altitude=H0).phi) / (2 * h)
    assert float(g.m) == pytest.approx(float(fd), rel=1e-6)


def test_second_derivatives_vs_differences_of_first_derivatives(model):
    """d2(trim)/d(V, h)2 in all four mode pairs equal central differences of the gradient. The
    implicit derivative reuses the solver loop's Jacobian (``_implicit_solve``); its change
    with (V, h, z) has to enter the second derivative (``_loop_jacobian``): without it the
    Hessian was 10x too small (measured when the rule was written)."""
    def f(vh):
        r = trim(model, velocity=vh[0], altitude=vh[1])
        return r.alpha + 2.0 * r.delta_e + 3.0 * r.phi

    vh = jnp.array([V0, H0])
    g = jax.jit(jax.grad(f))
    steps = np.array([1.0, 10.0])
    fd = np.stack([(np.asarray(g(vh.at[i].add(steps[i]))) - np.asarray(g(vh.at[i].add(-steps[i]))))
                   / (2 * steps[i]) for i in range(2)], axis=1)
    for outer, inner in ((jax.jacfwd, jax.jacrev), (jax.jacfwd, jax.jacfwd),
                         (jax.jacrev, jax.jacrev), (jax.jacrev, jax.jacfwd)):
        H = np.asarray(jax.jit(outer(inner(f)))(vh))
        np.testing.assert_allclose(H, fd, rtol=1e-6, err_msg=f"{outer.__name__}/{inner.__name__}")
    assert np.all(np.abs(fd) > 1e-10)  # not a trivial zero


def test_grad_under_jit_with_a_python_float_velocity(model):
    """trim(velocity=<Python float>) inside jax.jit: the concrete Mach check runs at trace time
    (it used to fail with a TracerArrayConversionError), and jit(grad) equals eager grad."""
    p, st = eqx.partition(model, eqx.is_inexact_array)
    f = lambda q: trim(eqx.combine(q, st), velocity=V0, altitude=H0).alpha
    ga, gj = jax.grad(f)(p), jax.jit(jax.grad(f))(p)
    np.testing.assert_allclose(float(gj.CM_0), float(ga.CM_0), rtol=1e-9)
    assert abs(float(ga.CM_0)) > 1e-3


def test_float32(model, res):
    x = jnp.float32
    r = trim(model, velocity=x(V0), altitude=x(H0))
    assert r.alpha.dtype == jnp.float32 and bool(r.converged)
    np.testing.assert_allclose(r.unknowns, res.unknowns, rtol=2e-4)


def test_envelope_matches_pointwise_and_flags_infeasible(model, res, tmp_path):
    machs = np.array([float(res.mach), 7.0])
    alts = np.array([H0, 30000.0])
    env = trim_envelope(model, machs, alts)
    assert env.alpha.shape == (2, 2)
    codes = np.asarray(env.result)
    assert codes[0, 0] == 0 and codes[1, 1] == TrimCode.AT_BOUND
    np.testing.assert_allclose(env.unknowns[0, 0], res.unknowns, rtol=1e-9)
    # vmap/scan == loop of single trims
    single = trim(model, mach=7.0, altitude=H0)
    np.testing.assert_allclose(env.unknowns[1, 0], single.unknowns, rtol=1e-9)
    with pytest.raises(ValueError, match="mach"):
        trim_envelope(model, [0.5, 8.0], [H0])
    # the same grid by keyword, in airspeed: velocity= V = M a (the Mach rows' speeds)
    a = np.asarray(model.speed_of_sound(alts))
    by_v = trim_envelope(model, velocity=machs * a[0], altitude=alts[:1])
    np.testing.assert_allclose(by_v.unknowns[:, 0], env.unknowns[:, 0], rtol=1e-9)
    with pytest.raises(ValueError, match="exactly one of mach= or velocity="):
        trim_envelope(model, machs, alts, velocity=[V0])
    from jaxhsv.plotting.trim import plot_trim_map

    out = plot_trim_map(env, machs, alts, tmp_path / "map.png")
    assert out.stat().st_size > 1000
