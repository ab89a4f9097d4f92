import jax
import jax.numpy as jnp
import numpy as np

from jaxhsv import _results
from jaxhsv._safe import safe_arcsin, safe_div, safe_log, safe_sqrt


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
