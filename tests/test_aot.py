"""The on-disk program store (jaxhsv._aot): same numbers, no retrace, safe keys."""

import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import _aot
from jaxhsv.dynamics._eom import eom_jacobian
from jaxhsv.models.registry import get_model


@pytest.fixture
def store(tmp_path):
    before = _aot.store_dir()
    _aot.enable(tmp_path / "exported")
    yield tmp_path / "exported"
    _aot.enable(before)


def _state(model):
    x = jnp.array([7846.0, 0.01, 0.0, 0.01, 85000.0] + [0.0] * (2 * model.n_modes))
    u = jnp.array([0.1, 0.5])
    return x, u


def test_exported_equals_jit_and_is_written_once(store):
    model = get_model("parker-com")
    x, u = _state(model)
    kernel = _aot.exported(eom_jacobian, "test_kernel")
    ref = kernel.jitted(model, x, u)
    got = kernel(model, x, u)
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    files = sorted(os.listdir(store))
    assert len(files) == 1 and files[0].startswith("test_kernel-")
    mtime = os.path.getmtime(store / files[0])
    kernel(model, x + 1e-3, u)  # other values, same structure: same stored program
    assert sorted(os.listdir(store)) == files and os.path.getmtime(store / files[0]) == mtime


def test_other_shapes_or_statics_get_other_keys(store):
    calls = []

    def f(a, n):
        calls.append(1)
        return a * n

    k = _aot.exported(f, "shapes")
    np.testing.assert_allclose(k(jnp.ones(3), 2), 2.0)
    np.testing.assert_allclose(k(jnp.ones(4), 2), 2.0)
    np.testing.assert_allclose(k(jnp.ones(3), 5), 5.0)  # a static int in the key, not baked wrong
    assert len(os.listdir(store)) == 3


def test_address_in_statics_falls_back_to_jit(store):
    class Opaque:  # repr holds the object's address: cannot be keyed
        pass

    k = _aot.exported(lambda a, o: a + 1.0, "opaque")
    np.testing.assert_allclose(k(jnp.zeros(2), Opaque()), 1.0)
    assert os.listdir(store) == []


def test_tracer_arguments_use_the_plain_function(store):
    k = _aot.exported(lambda a: jnp.sin(a), "traced")
    g = jax.grad(lambda a: k(a).sum())(jnp.ones(3))
    np.testing.assert_allclose(g, np.cos(1.0))
    assert os.listdir(store) == []


def test_corrupt_file_is_rebuilt(store):
    k = _aot.exported(lambda a: a * 3.0, "corrupt")
    k(jnp.ones(2))
    (name,) = os.listdir(store)
    (store / name).write_bytes(b"not a program")
    k2 = _aot.exported(lambda a: a * 3.0, "corrupt")  # a fresh process's view: no memo
    np.testing.assert_allclose(k2(jnp.ones(2)), 3.0)
    assert (store / name).read_bytes() != b"not a program"


def test_second_process_does_not_trace_the_model(tmp_path):
    """A warm process loads the stored program: the model's Python code never runs."""
    code = textwrap.dedent(
        f"""
        import os, sys
        os.environ["JAX_ENABLE_X64"] = "1"
        import jax, jax.numpy as jnp, numpy as np
        from jaxhsv import _aot
        _aot.enable({str(tmp_path)!r})
        from jaxhsv.models import parker
        from jaxhsv.models.registry import get_model
        from jaxhsv.dynamics._eom import eom_jacobian_jit
        n = [0]
        orig = parker.ParkerCOM.forces
        def counted(self, *a, **k):
            n[0] += 1
            return orig(self, *a, **k)
        parker.ParkerCOM.forces = counted
        m = get_model("parker-com")
        x = jnp.array([7846.0, 0.01, 0.0, 0.01, 85000.0] + [0.0] * (2 * m.n_modes))
        out = eom_jacobian_jit(m, x, jnp.array([0.1, 0.5]))
        np.save({str(tmp_path / "A")!r} + sys.argv[1], np.asarray(out[1]))
        print(n[0])
        """
    )
    env = dict(os.environ, JAX_ENABLE_X64="1")
    runs = [
        subprocess.run(
            [sys.executable, "-c", code, str(i)],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        for i in (1, 2)
    ]
    for r in runs:
        assert r.returncode == 0, r.stderr[-2000:]
    assert int(runs[0].stdout.split()[-1]) >= 1  # first process traced the model
    assert int(runs[1].stdout.split()[-1]) == 0  # second process did not
    np.testing.assert_array_equal(np.load(tmp_path / "A1.npy"), np.load(tmp_path / "A2.npy"))
