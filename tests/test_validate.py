import jax
import numpy as np
import pytest

from jaxhsv._contracts.validate import check_finite, check_range, check_shape


def test_check_range_message_names_argument_value_and_range():
    with pytest.raises(ValueError, match=r"mach=0\.5 is outside the valid range \(1, inf\)"):
        check_range("mach", 0.5, lo=1.0, lo_open=True)
    check_range("mach", 2.0, lo=1.0, lo_open=True)


def test_check_range_nan_and_tracer():
    with pytest.raises(ValueError, match="must be finite"):
        check_range("h", np.nan, lo=0.0)
    # inside jit the check is silent (regime codes take over)
    jax.jit(lambda x: (check_range("x", x, lo=10.0), x)[1])(1.0)


def test_check_finite_and_shape():
    with pytest.raises(ValueError, match="eta must have shape"):
        check_shape("eta", np.zeros(2), (3,))
    with pytest.raises(ValueError, match="inf"):
        check_finite("p", np.array([1.0, np.inf]))
