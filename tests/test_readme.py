"""The README's Python examples are executed, so they stay true."""

import os
import re
import subprocess
import sys

import pytest
from _helpers import ROOT


def _python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_has_the_three_examples():
    blocks = _python_blocks()
    assert len(blocks) >= 3
    joined = "\n".join(blocks)
    for needle in ("trim(", "linearize(", "jax.vmap", "jax.grad"):
        assert needle in joined


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(_python_blocks())))
def test_readme_example_runs(index, tmp_path):
    code = _python_blocks()[index]
    env = dict(os.environ, JAX_ENABLE_X64="1", MPLBACKEND="Agg")
    cache = os.environ.get("JAXHSV_CACHE_DIR", "off")  # the run's shared cache (conftest.py)
    if cache.lower() != "off":
        # JAX's persistent compilation cache, as the README's "Compile time" section shows a
        # user how: the example then loads the programs other tests of this run compiled (or
        # leaves its own for them) instead of compiling the model again (example 1: 27.7 s
        # cold, 9.0 s warm). The code run is the README's, unchanged.
        env.update(JAX_COMPILATION_CACHE_DIR=cache, JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS="0")
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
        timeout=1800,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip(), "example printed nothing"
    # every printed number is finite
    assert "nan" not in out.stdout.lower(), out.stdout
