"""Property-based tests of the physics-based model and the trim.

- Under vmap, random *and garbage* inputs (NaN, inf, subsonic speeds, altitudes outside the
  atmosphere, absurd angles and throttles) never crash and never give a plausible-looking number
  at an invalid point: a point is finite exactly when its regime code has no INVALID bit, and an
  invalid point is NaN in every force.
- The trim at random feasible flight conditions: a converged result has a small residual that the
  equations of motion confirm independently; an unconverged one carries a non-zero code and a
  message naming the residual that failed.
"""

import numpy as np
import pytest


hypothesis = pytest.importorskip("hypothesis")
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from hypothesis import given, settings, strategies as st  # noqa: E402

from jaxhsv import units  # noqa: E402
from jaxhsv._contracts.results import INVALID  # noqa: E402
from jaxhsv.analysis import trim  # noqa: E402
from jaxhsv.dynamics import eom  # noqa: E402


BATCH = 16  # one compiled program for every example (fixed shapes)


@pytest.fixture(scope="module")
def forces(fpm_model):
    # The shared model (tests/conftest.py), built on first use like every fixture, not at import:
    # every xdist worker imports this module while collecting.
    return jax.jit(jax.vmap(lambda x: (lambda f: (jnp.concatenate(
        [jnp.stack([f.L, f.D, f.T, f.M]), f.N]), f.regime))(
        fpm_model.forces(x[0], x[1], x[2], x[3], x[4:7], x[7:10], x[10], x[11]))))

garbage = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0, 1e30, -1e30])


def _column(lo, hi):
    return st.one_of(st.floats(lo, hi), garbage)


point = st.tuples(
    _column(-500.0, 15000.0),  # V [ft/s]: includes subsonic and zero
    _column(-30000.0, 400000.0),  # h [ft]: includes outside US76
    _column(-1.0, 1.0),  # alpha [rad]
    _column(-2.0, 2.0),  # Q
    *[_column(-5.0, 5.0) for _ in range(6)],  # eta, eta_dot
    _column(-1.0, 1.0),  # delta_e
    _column(-1.0, 5.0),  # phi: includes <= 0 and far beyond choking
)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.lists(point, min_size=BATCH, max_size=BATCH))
def test_invalid_points_are_nan_with_a_flag_never_plausible(forces, rows):
    x = jnp.asarray(np.array(rows, dtype=float))
    out, regime = forces(x)  # must not raise
    out, regime = np.asarray(out), np.asarray(regime)
    invalid = (regime & int(INVALID)) != 0
    assert np.all(np.isnan(out[invalid])), "an invalid point returned a number"
    assert np.all(np.isfinite(out[~invalid])), "a valid point returned NaN/inf"
    bad_input = ~np.all(np.isfinite(np.array(rows, dtype=float)), axis=1)
    assert np.all(invalid[bad_input]), "a non-finite input was not flagged invalid"


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.floats(7.0, 10.0), st.floats(75000.0, 95000.0))
def test_trim_converged_means_small_residual_else_a_reason(fpm_model, mach, alt):
    r = trim(fpm_model, mach=mach, altitude=alt)
    if bool(r.converged):
        assert float(r.residual_norm) <= float(r.tol)
        xdot = np.asarray(eom(fpm_model, r.x, r.u))
        assert abs(xdot[0]) / units.G0 < 1e-6 and abs(xdot[2]) < 1e-6  # independent check
    else:
        assert int(r.result) != 0
        msg = r.message()
        assert "did not converge" in msg and r.residual_names[int(r.worst)] in msg
