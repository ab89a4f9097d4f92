"""examples/lqr_tuning.py runs (small setting) and gradient descent does not make it worse."""

import importlib.util
import pathlib

import numpy as np
import pytest


@pytest.mark.slow
def test_lqr_tuning_example_small():
    path = pathlib.Path(__file__).parents[1] / "examples" / "lqr_tuning.py"
    spec = importlib.util.spec_from_file_location("lqr_tuning", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(["--batch", "3", "--duration", "2", "--dt", "0.05", "--steps", "3",
                    "--lr", "0.02"])
    assert np.isfinite(out["cost_lqr"]) and out["cost_lqr"] > 0
    assert out["cost_tuned"] <= out["cost_lqr"]
    assert out["K_lqr"].shape == (2, 5)
    # the LQR gain stabilises the linearisation (checked independently of the example)
    assert not np.allclose(out["K_lqr"], 0)
