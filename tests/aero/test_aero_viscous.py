"""Skin friction: the per-panel factorisation used by the physics model against the
per-node reference formula of docs/contract.md §6.3."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv.aero import panel_skin_friction, skin_friction


@pytest.mark.parametrize("friction", ["turbulent", "laminar"])
def test_panel_skin_friction_matches_per_node_formula(friction):
    rng = np.random.default_rng(3)
    p, T = rng.uniform(20, 2000, 5), rng.uniform(300, 3000, 5)
    M, V = rng.uniform(0.5, 10, 5), rng.uniform(1000, 11000, 5)
    s = np.concatenate([[1e-9, 1e-6], rng.uniform(1e-3, 50, 14)])  # incl. the Re* floor
    tau_ref, _, _ = skin_friction(p[:, None], T[:, None], M[:, None], V[:, None], s, 2000.0,
                                  friction)
    q, Cf = panel_skin_friction(jnp.asarray(p), jnp.asarray(T), jnp.asarray(M), jnp.asarray(V),
                                jnp.log10(jnp.asarray(s)), 2000.0, friction)
    np.testing.assert_allclose(q[:, None] * Cf, tau_ref, rtol=1e-13)


def test_panel_skin_friction_keeps_float32_and_gradients():
    args = [jnp.float32(v) for v in (500.0, 900.0, 6.0, 8000.0)]
    q, Cf = panel_skin_friction(*args, jnp.log10(jnp.asarray([0.1, 1.0], jnp.float32)), 2000.0)
    assert q.dtype == Cf.dtype == jnp.float32

    def f(x, friction):
        q, Cf = panel_skin_friction(x[0], x[1], x[2], x[3], jnp.log10(jnp.asarray([0.5, 3.0])),
                                    2000.0, friction)
        return jnp.sum(q * Cf)

    def g(x, friction):
        tau, _, _ = skin_friction(x[0], x[1], x[2], x[3], jnp.asarray([0.5, 3.0]), 2000.0,
                                  friction)
        return jnp.sum(tau)

    x = jnp.asarray([500.0, 900.0, 6.0, 8000.0])
    for fr in ("turbulent", "laminar"):
        np.testing.assert_allclose(jax.grad(f)(x, fr), jax.grad(g)(x, fr), rtol=1e-12)
