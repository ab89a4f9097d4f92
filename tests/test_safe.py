import jax
import jax.numpy as jnp
import numpy as np

from jaxhsv._contracts import results as _results
from jaxhsv._contracts.safe import safe_arcsin, safe_div, safe_log, safe_sqrt


def test_safe_sqrt_grad_finite_at_zero():
    g = jax.grad(safe_sqrt)(0.0)
    assert np.isfinite(g) and g == 0.0
    assert np.isclose(jax.grad(safe_sqrt)(4.0), 0.25)


def test_safe_log_and_div_grad_finite():
    assert np.isfinite(jax.grad(safe_log)(0.0))
    assert np.isfinite(jax.grad(lambda d: safe_div(1.0, d))(0.0))
    assert np.isclose(safe_div(3.0, 2.0), 1.5)


def test_safe_arcsin_ends():
    for x in (1.0, -1.0, 1.5):
        assert np.isfinite(jax.grad(safe_arcsin)(x))
    assert np.isclose(safe_arcsin(0.5), np.arcsin(0.5))


def test_regime_describe_and_validity():
    code = int(_results.Regime.DETACHED_SHOCK | _results.Regime.OUT_OF_FIT_RANGE)
    msgs = _results.describe(code)
    assert len(msgs) == 2 and "detached" in msgs[0]
    assert not _results.is_valid(code)
    assert _results.is_valid(int(_results.Regime.OUT_OF_FIT_RANGE))
    assert _results.describe(0) == ["ok"]
    arr = jnp.array([0, code])
    assert list(np.asarray(_results.is_valid(arr))) == [True, False]


def test_pos_pow_matches_power_and_its_gradient():
    from jaxhsv._contracts.safe import pos_pow

    x = jnp.asarray(np.geomspace(1.0, 1e4, 257))
    for c in (-2.584, 0.4 / 1.4, 3.5):
        # error bound of exp(c log x): ~|c ln x| eps from the rounding of log x, plus a few eps
        tol = (abs(c) * np.log(1e4) + 4.0) * np.finfo(float).eps
        np.testing.assert_allclose(np.asarray(pos_pow(x, c)), np.asarray(x) ** c, rtol=tol)
        g = jax.vmap(jax.grad(lambda v, c=c: pos_pow(v, c)))(x)
        np.testing.assert_allclose(np.asarray(g), c * np.asarray(x) ** (c - 1.0), rtol=1e-14)


def test_materialise_is_the_identity_with_identity_derivative():
    from jaxhsv._compile.fusion import materialise

    # (subnormals left out: XLA:CPU may flush them to zero in this kernel as in any other)
    x = jnp.asarray([1.5, -0.0, np.inf, -np.inf, np.nan, 3e-308, -1.7e308])
    for y in (jax.jit(materialise)(x), jax.jit(jax.vmap(materialise))(x)):  # vmap: the boundary
        np.testing.assert_array_equal(np.asarray(y), np.asarray(x))
        assert np.signbit(np.asarray(y)[1])
    tree = {"i": jnp.asarray([-7, 2**31 - 1], jnp.int32), "b": jnp.asarray([True, False]), "f": 2.0}
    out = materialise(tree)
    np.testing.assert_array_equal(np.asarray(out["i"]), np.asarray(tree["i"]))
    np.testing.assert_array_equal(np.asarray(out["b"]), np.asarray(tree["b"]))
    assert out["f"] == 2.0
    vb = jax.vmap(lambda i, b: materialise((i, b)))(tree["i"], tree["b"])
    np.testing.assert_array_equal(np.asarray(vb[0]), np.asarray(tree["i"]))
    np.testing.assert_array_equal(np.asarray(vb[1]), np.asarray(tree["b"]))
    g = jax.grad(lambda v: jnp.sum(jnp.sin(materialise(v * v))))(jnp.asarray([0.3, 1.2]))
    np.testing.assert_allclose(
        np.asarray(g), 2 * np.array([0.3, 1.2]) * np.cos([0.09, 1.44]), rtol=1e-15
    )
    j = jax.jacfwd(lambda v: materialise(3.0 * v))(jnp.asarray([1.0, 2.0]))
    np.testing.assert_array_equal(np.asarray(j), 3.0 * np.eye(2))


def test_materialise_is_a_kernel_boundary_in_optimised_hlo():
    """The reason materialise exists: XLA must compute a cheap chain once and store it instead
    of fusing (recomputing) it into each consumer, batched or not. A canary for XLA upgrades
    that fold it away."""
    from jaxhsv._compile.fusion import materialise

    def kernels(mat, batched):
        def g(x):
            y = mat(x * 2.0 + 1.0)
            return y[..., None] * jnp.arange(3.0) + y[..., None] ** 2

        f = jax.jit(jax.vmap(g) if batched else g)
        hlo = f.lower(jnp.ones(8)).compile().as_text()
        return hlo[hlo.index("ENTRY") :].count(" fusion(")

    assert kernels(lambda v: v, True) == 1  # without: one kernel, the chain fused into it
    assert kernels(materialise, True) == 2  # with, under vmap: the chain is its own kernel
    assert kernels(lambda v: v, False) == 1
    assert kernels(materialise, False) == 2  # and for one point (point programs)
    # a jitted function called under vmap (how the model's point programs are batched)
    inner = jax.jit(lambda v: materialise(v * 2.0 + 1.0) ** 2)
    hlo = (
        jax.jit(jax.vmap(lambda v: inner(v) * jnp.arange(3.0)))
        .lower(jnp.ones(8))
        .compile()
        .as_text()
    )
    assert hlo[hlo.index("ENTRY") :].count(" fusion(") == 2
    # derivatives under vmap and of vmap
    f = lambda v: jnp.sum(jnp.sin(materialise(v * v)))  # noqa: E731
    x = jnp.asarray([[0.3, 1.2], [0.5, -0.7]])
    np.testing.assert_allclose(
        np.asarray(jax.vmap(jax.grad(f))(x)), np.asarray(2 * x * jnp.cos(x * x)), rtol=1e-15
    )
    np.testing.assert_allclose(
        np.asarray(jax.jacfwd(lambda v: jax.vmap(f)(v))(x)).sum(),
        float(jnp.sum(2 * x * jnp.cos(x * x))),
        rtol=1e-14,
    )
