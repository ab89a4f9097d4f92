"""jaxhsv.chunked_vmap: the same results as jax.vmap for any batch length, derivatives included,
and clear errors."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import chunked_vmap


def _f(x, p):
    # a pytree output with a per-entry vector and a scalar; p is shared
    y = jnp.sin(x[0] * p["a"]) + x[1] ** 2
    return {"v": jnp.stack([y, x[0] * x[1]]), "s": jnp.exp(-x[1]) * p["b"]}, (x[0] > 0)


@pytest.mark.parametrize("n", [1, 7, 16, 17, 40, 123])
def test_equals_vmap_for_any_length(n):
    x = jnp.asarray(np.random.default_rng(n).normal(size=(n, 2)))
    p = {"a": jnp.asarray(1.3), "b": jnp.asarray(0.7)}
    ref = jax.vmap(_f, in_axes=(0, None))(x, p)
    got = jax.jit(chunked_vmap(_f, (0, None), chunk_size=16))(x, p)
    assert jax.tree_util.tree_structure(got) == jax.tree_util.tree_structure(ref)
    for a, b in zip(jax.tree_util.tree_leaves(got), jax.tree_util.tree_leaves(ref)):
        assert a.shape == b.shape and a.dtype == b.dtype
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-14, atol=0)


def test_chunks_are_a_loop_in_the_program():
    # above chunk_size the batch runs as a lax.map (a while loop over chunks of 8*k entries),
    # not as one vmap over the whole batch
    x = jnp.ones((100, 2))
    p = {"a": jnp.asarray(1.0), "b": jnp.asarray(1.0)}
    jaxpr = jax.make_jaxpr(chunked_vmap(_f, (0, None), chunk_size=16))(x, p)
    scans = [e for e in jaxpr.jaxpr.eqns if e.primitive.name == "scan"]
    assert len(scans) == 1 and scans[0].params["length"] == 7  # ceil(100/16) chunks of 16
    jaxpr = jax.make_jaxpr(chunked_vmap(_f, (0, None), chunk_size=128))(x, p)
    assert not [e for e in jaxpr.jaxpr.eqns if e.primitive.name == "scan"]


def test_gradients_equal_vmaps():
    x = jnp.asarray(np.random.default_rng(0).normal(size=(37, 2)))
    p = {"a": jnp.asarray(1.3), "b": jnp.asarray(0.7)}

    def loss(batched, x, p):
        out, _ = batched(x, p)
        return jnp.sum(out["v"] ** 2) + jnp.sum(out["s"])

    g_ref = jax.grad(loss, argnums=(1, 2))(jax.vmap(_f, in_axes=(0, None)), x, p)
    g = jax.jit(jax.grad(loss, argnums=(1, 2)), static_argnums=0)(
        chunked_vmap(_f, (0, None), chunk_size=8), x, p)
    for a, b in zip(jax.tree_util.tree_leaves(g), jax.tree_util.tree_leaves(g_ref)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-13, atol=1e-15)
    # forward mode too
    t = jax.jvp(lambda x: chunked_vmap(_f, (0, None), 8)(x, p)[0]["v"], (x,), (jnp.ones_like(x),))
    t_ref = jax.jvp(lambda x: jax.vmap(_f, in_axes=(0, None))(x, p)[0]["v"], (x,),
                    (jnp.ones_like(x),))
    np.testing.assert_allclose(np.asarray(t[1]), np.asarray(t_ref[1]), rtol=1e-13)


def test_keyword_arguments_are_shared_and_default_axes_batch_everything():
    f = lambda x, y, scale=1.0: scale * x * y  # noqa: E731
    x, y = jnp.arange(20.0), jnp.arange(20.0) + 1
    np.testing.assert_array_equal(chunked_vmap(f, chunk_size=8)(x, y, scale=2.0), 2 * x * y)


def test_physics_model_matches_plain_vmap():
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.vehicle import literature_vehicle

    model = PhysicsModel(literature_vehicle())
    rng = np.random.default_rng(3)
    n = 21
    V = jnp.asarray(rng.uniform(7500, 11000, n))
    a = jnp.asarray(rng.uniform(-0.08, 0.08, n))
    f = lambda V, a: model.forces(V, 85000.0, a, 0.0, jnp.zeros(3), jnp.zeros(3),  # noqa: E731
                                  0.1, 0.5)
    ref = jax.jit(jax.vmap(f))(V, a)
    got = jax.jit(chunked_vmap(f, chunk_size=8))(V, a)
    for k in ("L", "D", "T", "M", "N"):
        r = np.asarray(getattr(ref, k))
        np.testing.assert_allclose(np.asarray(getattr(got, k)), r, rtol=0,
                                   atol=1e-12 * np.max(np.abs(r)))
    np.testing.assert_array_equal(np.asarray(got.regime), np.asarray(ref.regime))


@pytest.mark.parametrize("kwargs, match", [
    (dict(chunk_size=0), "chunk_size must be an integer >= 1; got 0"),
    (dict(chunk_size=2.5), "chunk_size must be an integer >= 1; got 2.5"),
    (dict(chunk_size=True), "chunk_size must be an integer >= 1; got True"),
    (dict(in_axes=1), "in_axes entries must be 0 or None; got 1"),
    (dict(in_axes=(0, 2)), "in_axes entries must be 0 or None; got 2"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match.replace("(", r"\(").replace(")", r"\)")):
        chunked_vmap(lambda x, y: x, **kwargs)


def test_bad_calls():
    f = chunked_vmap(lambda x, y: x + y, in_axes=(0, 0), chunk_size=4)
    with pytest.raises(ValueError, match=r"different leading lengths: \[3, 5\]"):
        f(jnp.ones(3), jnp.ones(5))
    with pytest.raises(ValueError, match="in_axes has 2 entries for 1 arguments"):
        f(jnp.ones(3))
    with pytest.raises(ValueError, match="batched argument 1 .* has a 0-d leaf"):
        f(jnp.ones(3), jnp.float64(2.0))
    with pytest.raises(ValueError, match="at least one batched argument"):
        chunked_vmap(lambda x: x, in_axes=(None,))(jnp.ones(3))
