"""The analytic toy model of the data/fitting tests (tests/_toy.py) checked by hand."""

import jax.numpy as jnp
import numpy as np
from _toy import RHO0, S, ToyModel

from jaxhsv._contracts.results import Regime


def test_toy_forces_by_hand():
    # one point by hand: C_L at Ma = 8 (V = 8 a(85 kft)), alpha = 0.01, delta_e = 0.02, rigid
    m = ToyModel()
    V = 8 * 980.95
    z = jnp.zeros(3)
    F = m.forces(V, 85000.0, 0.01, 0.0, z, z, 0.02, 0.5)
    cl = -0.006 * 8 + 5.8 * 0.01 + 0.75 * 0.02 + 0.06
    np.testing.assert_allclose(float(F.L), 0.5 * RHO0 * V**2 * S * cl, rtol=1e-13)
    assert int(F.regime) == 0
    F = m.forces(V, 85000.0, 0.01, 0.0, z, z, 0.02, 1.45)
    assert np.isnan(float(F.L)) and int(F.regime) == int(Regime.THERMAL_CHOKING)
