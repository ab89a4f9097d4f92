"""``jaxhsv forces`` CLI."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv.atmosphere import us76
from jaxhsv.cli import main
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.units import DEG
from jaxhsv.vehicle import literature_vehicle


def test_forces_bad_input_exit_2(capsys):
    rc = main(["forces", "--mach", "0.5", "--altitude-ft", "85000", "--alpha-deg", "1",
               "--delta-e-deg", "5", "--phi", "0.5"])
    assert rc == 2
    assert "--mach" in capsys.readouterr().err
    rc = main(["forces", "--mach", "8", "--altitude-ft", "85000", "--alpha-deg", "1",
               "--delta-e-deg", "5", "--phi", "-1", "--vehicle", "literature"])
    assert rc == 2
    assert "phi" in capsys.readouterr().err


@pytest.mark.slow
def test_forces_json_keys(capsys):
    rc = main(["forces", "--mach", "8", "--altitude-ft", "85000", "--alpha-deg", "1",
               "--delta-e-deg", "5", "--phi", "0.5", "--eta", "0.1", "0", "0",
               "--vehicle", "literature", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for k in ("L", "D", "T", "M", "N", "regime", "regime_names"):
        assert k in out
    assert len(out["N"]) == 3 and out["regime"] == 0 and out["regime_names"] == ["OK"]
    # The CLI prints what the library computes: the public model, called in-process at the same
    # point (its jitted path; the CLI's is eager), gives the same numbers.
    V = 8.0 * float(us76(85000.0).a)
    assert out["V_ft_s"] == V
    f = PhysicsModel(literature_vehicle()).forces(
        V, 85000.0, 1.0 * DEG, 0.0, jnp.asarray([0.1, 0.0, 0.0]), jnp.zeros(3), 5.0 * DEG, 0.5)
    for k in ("L", "D", "T", "M"):
        assert out[k] == pytest.approx(float(getattr(f, k)), rel=1e-10, abs=1e-9), k
    np.testing.assert_allclose(out["N"], np.asarray(f.N), rtol=1e-10, atol=1e-9)
    assert out["regime"] == int(f.regime)
