"""Package-level checks: the curated API imports, creates no JAX arrays at import time (so a
late ``jax_enable_x64`` still holds), and the CLI lists every sub-command."""

import subprocess
import sys


def test_late_x64_is_respected_after_import():
    code = (
        "import os; os.environ.pop('JAX_ENABLE_X64', None)\n"
        "import jaxhsv, jax\n"
        "jax.config.update('jax_enable_x64', True)\n"
        "import jax.numpy as jnp\n"
        "s = jaxhsv.us76(jnp.asarray(85000.0))\n"
        "print(s.rho.dtype)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "float64"


def test_public_api_names():
    import jaxhsv

    for name in ("trim", "linearize", "PhysicsModel", "ParkerCOM", "paper_com", "fitted_com",
                 "calibrated_vehicle", "modes", "us76", "simulate", "generate", "fit",
                 "Regime", "describe", "get_model"):
        assert hasattr(jaxhsv, name), name


def test_cli_lists_every_command():
    out = subprocess.run([sys.executable, "-m", "jaxhsv", "--help"], capture_output=True,
                         text=True, check=True)
    for cmd in ("forces", "modes", "trim", "linearize", "simulate", "database", "fit",
                "reproduce"):
        assert cmd in out.stdout, cmd
