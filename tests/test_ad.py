"""jaxhsv._compile.ad.jacfwd_columns: the forward-mode Jacobian one column per loop iteration
equals jax.jacfwd, and composes with jit, vmap, forward and reverse mode."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv._compile.ad import jacfwd_columns


def f(z):
    """R^3 -> R^2 with every entry of the Jacobian different and nonzero."""
    return jnp.stack([jnp.sin(z[0]) * z[1] ** 2 + z[2], jnp.exp(0.3 * z[0] * z[2]) - z[1] ** 3])


def jac_exact(z):
    a, b, c = z
    return np.array([[np.cos(a) * b * b, 2 * np.sin(a) * b, 1.0],
                     [0.3 * c * np.exp(0.3 * a * c), -3 * b * b, 0.3 * a * np.exp(0.3 * a * c)]])


Z = jnp.array([0.7, -1.3, 0.4])


def test_equals_the_closed_form_and_jax_jacfwd():
    J = np.asarray(jax.jit(lambda z: jacfwd_columns(f, z))(Z))
    assert J.shape == (2, 3)
    np.testing.assert_allclose(J, jac_exact(np.asarray(Z)), rtol=1e-14)
    np.testing.assert_allclose(J, np.asarray(jax.jacfwd(f)(Z)), rtol=1e-14)


def test_has_aux_returns_the_value_from_the_same_trace():
    J, (y, tag) = jacfwd_columns(lambda z: (f(z), (f(z), jnp.int32(7))), Z, has_aux=True)
    np.testing.assert_allclose(np.asarray(y), np.asarray(f(Z)), rtol=1e-15)
    assert int(tag) == 7
    np.testing.assert_allclose(np.asarray(J), jac_exact(np.asarray(Z)), rtol=1e-14)


def test_vmap_and_second_derivatives():
    Zs = jnp.stack([Z, 2 * Z, -Z])
    Jv = np.asarray(jax.vmap(lambda z: jacfwd_columns(f, z))(Zs))
    for i in range(3):
        np.testing.assert_allclose(Jv[i], jac_exact(np.asarray(Zs[i])), rtol=1e-14)
    # forward over forward and reverse over forward: d/dz of the Jacobian's (0, 1) entry
    g = lambda z: jacfwd_columns(f, z)[0, 1]  # 2 sin(a) b
    want = np.array([2 * np.cos(Z[0]) * Z[1], 2 * np.sin(Z[0]), 0.0])
    np.testing.assert_allclose(np.asarray(jax.jacfwd(g)(Z)), want, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(np.asarray(jax.grad(g)(Z)), want, rtol=1e-14, atol=1e-15)


def test_a_point_that_is_not_a_vector_is_refused():
    with pytest.raises(ValueError, match="z must be a 1-D array, got shape"):
        jacfwd_columns(f, jnp.ones((3, 1)))
