"""Test configuration: float64 on (before jax is imported), headless matplotlib."""

import os


os.environ.setdefault("JAX_ENABLE_X64", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("JAXHSV_CACHE_DIR", "off")

import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)
