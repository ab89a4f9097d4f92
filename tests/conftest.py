"""Test configuration: float64 on (before jax is imported), headless matplotlib, and one
persistent XLA compilation cache shared by the pytest-xdist workers and the CLI subprocesses of a
run, so the large physics-model programs compile once per run (not once per process).
"""

import os
import pathlib


os.environ.setdefault("JAX_ENABLE_X64", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
_cache = os.environ.get(
    "JAXHSV_TEST_CACHE_DIR", str(pathlib.Path(__file__).resolve().parents[1] / ".jax_cache")
)
if _cache.lower() == "off":
    os.environ.setdefault("JAXHSV_CACHE_DIR", "off")
else:
    os.environ.setdefault("JAXHSV_CACHE_DIR", _cache)  # read by the CLI (jaxhsv.cli)

import jaxhsv  # noqa: E402,F401,I001  (applies its XLA compile flag before any backend starts)
import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)
if _cache.lower() != "off":
    os.makedirs(_cache, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", _cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
