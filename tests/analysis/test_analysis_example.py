"""examples/lqr_tuning.py (small settings): the LQR gain stabilises the linearisation and gradient
tuning lowers the cost on initial states it was not trained on (Parker's COM); on the FPM, its
default model, the fixed step resolves the closed loop and every rollout stays valid."""


import numpy as np
import pytest
from _helpers import load_script

from jaxhsv.analysis import linearize, trim
from jaxhsv.models.parker import ParkerCOM


def _example():
    return load_script("examples/lqr_tuning.py")


@pytest.mark.slow
def test_lqr_tuning_example_small():
    out = _example().main(["--model", "parker-com", "--batch", "3", "--duration", "2", "--dt", "0.05", "--steps", "3",
                    "--lr", "0.02", "--holdout", "8"])
    assert out["K_lqr"].shape == (2, 5)

    # The closed loop of the linearisation, rebuilt here from the library rather than taken from
    # the example: both gains stabilise it (open loop: short period at +1.69 rad/s).
    ss = linearize(ParkerCOM(), trim(ParkerCOM(), velocity=7702.0808, altitude=85000.0))
    A, B = np.asarray(ss.A), np.asarray(ss.B)
    np.testing.assert_allclose(out["A"], A, rtol=1e-12, atol=1e-12)
    assert np.max(np.linalg.eigvals(A).real) > 1.0
    for K in (out["K_lqr"], out["K_tuned"]):
        assert np.max(np.linalg.eigvals(A - B @ K).real) < -0.05

    # Tuning lowers the cost on the held-out batch (measured: 12.99 -> 10.47, 19.4 % lower with
    # these settings; assert at least 10 %), not only on the 3 training rollouts (28.4 % lower).
    assert np.isfinite(out["heldout_cost_lqr"]) and out["heldout_cost_lqr"] > 0
    assert out["heldout_cost_tuned"] < 0.9 * out["heldout_cost_lqr"]
    assert out["cost_tuned"] < 0.8 * out["cost_lqr"]


@pytest.mark.slow
def test_lqr_tuning_example_fpm_default_model():
    """The example's default model: the LQR loop through the elevator and the bending modes has
    poles near 88.5 rad/s, so the step is halved to 0.01 s (at 0.02 s the first step's
    Runge-Kutta stages left the valid region: 2 of 8 rollouts NaN from t = 0); the LQR rollouts
    are valid and one Adam step through them gives a finite, lower-or-equal cost."""
    out = _example().main(["--batch", "2", "--duration", "0.3", "--steps", "1", "--holdout", "2"])
    assert out["K_lqr"].shape == (2, 11)
    assert out["dt"] == 0.01
    A, B = out["A"], out["B"]
    cl = np.linalg.eigvals(A - B @ out["K_lqr"])
    assert np.max(cl.real) < 0 and 0.01 * np.max(np.abs(cl)) <= 1.0 < 0.02 * np.max(np.abs(cl))
    assert np.isfinite(out["cost_lqr"]) and out["cost_lqr"] > 0
    assert out["cost_tuned"] <= out["cost_lqr"]
    assert np.isfinite(out["heldout_cost_lqr"]) and np.isfinite(out["heldout_cost_tuned"])
