"""Tests of jaxhsv.atmosphere (US76, exponential, Sutherland)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import Regime
from jaxhsv.atmosphere import exponential, sutherland, us76, us76_regime


def test_spec_check_values_85kft():
    # SPEC section 2 check values at 85,000 ft
    s = us76(85000.0)
    np.testing.assert_allclose(s.rho, 6.7434e-5, rtol=1e-4)
    np.testing.assert_allclose(s.a, 980.95, rtol=1e-5)
    np.testing.assert_allclose(s.T, 400.42, rtol=2e-5)
    np.testing.assert_allclose(s.p, 46.350, rtol=1e-5)
    assert int(s.regime) == 0


def test_exponential_parker():
    np.testing.assert_allclose(exponential(85000.0), 6.7429e-5, rtol=1e-14)
    np.testing.assert_allclose(exponential(85000.0 + 21358.8), 6.7429e-5 / np.e, rtol=1e-14)


def test_out_of_range_raises_and_flags():
    with pytest.raises(ValueError, match="h_ft"):
        us76(300000.0)
    with pytest.raises(ValueError, match="h_ft"):
        us76(-20000.0)
    s = jax.jit(us76)(jnp.array([300000.0, 0.0, jnp.nan]))
    assert np.isnan(s.p[0]) and np.isfinite(s.p[1]) and np.isnan(s.p[2])
    assert int(s.regime[0]) == int(Regime.ATMOSPHERE_RANGE)
    assert int(s.regime[2]) == int(Regime.NONFINITE_INPUT)
    assert int(us76_regime(-17000.0)) == int(Regime.ATMOSPHERE_RANGE)


def test_sutherland_reference_point():
    np.testing.assert_allclose(sutherland(491.67), 3.584e-7, rtol=1e-14)
