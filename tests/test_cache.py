"""jaxhsv.enable_compilation_cache: private folders only, nothing read from an untrusted one."""

import os
import subprocess
import sys
import warnings

import jax
import pytest

from jaxhsv import enable_compilation_cache
from jaxhsv._compile import aot as _aot
from jaxhsv._compile.cache import trusted_dir


@pytest.fixture
def restore():
    before = (jax.config.jax_compilation_cache_dir, _aot.store_dir())
    yield
    jax.config.update("jax_compilation_cache_dir", before[0])
    _aot.enable(before[1])


def test_new_cache_folder_is_private_and_used(tmp_path, restore):
    path = tmp_path / "c"
    assert enable_compilation_cache(path) == str(path)
    assert (os.stat(path).st_mode & 0o777) == 0o700
    assert (os.stat(path / "exported").st_mode & 0o777) == 0o700
    assert jax.config.jax_compilation_cache_dir == str(path)
    assert _aot.store_dir() == str(path / "exported")


def test_off_means_no_cache(restore):
    assert enable_compilation_cache("off") is None


@pytest.mark.parametrize("mode", [0o777, 0o775, 0o757])
def test_group_or_world_writable_folder_is_refused(tmp_path, restore, mode):
    path = tmp_path / "shared"
    path.mkdir()
    os.chmod(path, mode)
    store = _aot.store_dir()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert enable_compilation_cache(path) is None
    assert len(caught) == 1 and "writable by group or others" in str(caught[0].message)
    assert _aot.store_dir() == store  # nothing switched to the untrusted folder
    assert trusted_dir(str(path)) is not None


def test_planted_program_in_a_world_writable_cache_is_not_run(tmp_path):
    """A world-writable cache with a planted pickle: the CLI warns once and never loads it."""
    cache = tmp_path / "cache"
    (cache / "exported").mkdir(parents=True)
    os.chmod(cache, 0o777)
    marker = tmp_path / "pwned"
    payload = (f"import os\nclass P:\n    def __reduce__(self):\n        return (os.system, "
               f"('touch {marker}',))\n")
    script = payload + ("import pickle, sys\nfor n in ('a.pkl', 'a.jaxexp.tree'):\n"
                        f"    pickle.dump(P(), open(r'{cache / 'exported'}/' + n, 'wb'))\n")
    subprocess.run([sys.executable, "-c", script], check=True)
    env = dict(os.environ, JAXHSV_CACHE_DIR=str(cache))
    proc = subprocess.run([sys.executable, "-m", "jaxhsv", "trim", "--model", "parker-com",
                           "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert not marker.exists()
    lines = [ln for ln in proc.stderr.splitlines() if "warning" in ln]
    assert len(lines) == 1 and "writable by group or others" in lines[0]
