"""The on-disk program store (jaxhsv._compile.aot): same numbers, no retrace, safe keys."""

import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv._compile import aot as _aot
from jaxhsv._compile.jit import compiled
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
    kernel = compiled(eom_jacobian, store_name="test_kernel", inline_under_trace=False)
    ref = kernel.jitted(model, x, u)
    got = kernel(model, x, u)
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    files = sorted(os.listdir(store))
    assert len(files) == 2 and files[0].startswith("test_kernel-")
    assert files[1] == files[0] + ".tree"
    mtime = os.path.getmtime(store / files[0])
    kernel(model, x + 1e-3, u)  # other values, same structure: same stored program
    assert sorted(os.listdir(store)) == files and os.path.getmtime(store / files[0]) == mtime


def test_a_new_store_gets_its_own_files(store, tmp_path):
    """The in-process memo is per store: a program already loaded from one store is written to
    the next one enabled (the CI failure of stop 17: an earlier test on the same worker had
    memoised ``fpm._build`` and the test's fresh store stayed empty)."""
    k = compiled(lambda a: a * 2.0, store_name="perstore", inline_under_trace=False)
    k(jnp.ones(2))
    assert [f for f in os.listdir(store) if f.endswith(".jaxexp")]
    other = tmp_path / "other"
    _aot.enable(other)
    np.testing.assert_allclose(k(jnp.ones(2)), 2.0)
    assert [f for f in os.listdir(other) if f.endswith(".jaxexp")]


def test_other_shapes_or_statics_get_other_keys(store):
    calls = []

    def f(a, n):
        calls.append(1)
        return a * n

    k = compiled(f, store_name="shapes", inline_under_trace=False)
    np.testing.assert_allclose(k(jnp.ones(3), 2), 2.0)
    np.testing.assert_allclose(k(jnp.ones(4), 2), 2.0)
    np.testing.assert_allclose(k(jnp.ones(3), 5), 5.0)  # a static int in the key, not baked wrong
    assert len([f for f in os.listdir(store) if f.endswith(".jaxexp")]) == 3


def test_address_in_statics_falls_back_to_jit(store):
    class Opaque:  # repr holds the object's address: cannot be keyed
        pass

    k = compiled(lambda a, o: a + 1.0, store_name="opaque", inline_under_trace=False)
    np.testing.assert_allclose(k(jnp.zeros(2), Opaque()), 1.0)
    assert os.listdir(store) == []


def test_tracer_arguments_use_the_plain_function(store):
    k = compiled(lambda a: jnp.sin(a), store_name="traced", inline_under_trace=False)
    g = jax.grad(lambda a: k(a).sum())(jnp.ones(3))
    np.testing.assert_allclose(g, np.cos(1.0))
    assert os.listdir(store) == []


def test_corrupt_file_is_rebuilt(store):
    k = compiled(lambda a: a * 3.0, store_name="corrupt", inline_under_trace=False)
    k(jnp.ones(2))
    (name,) = [f for f in os.listdir(store) if f.endswith(".jaxexp")]
    (store / name).write_bytes(b"not a program")
    k2 = compiled(lambda a: a * 3.0, store_name="corrupt", inline_under_trace=False)  # a fresh process's view: no memo
    np.testing.assert_allclose(k2(jnp.ones(2)), 3.0)
    assert (store / name).read_bytes() != b"not a program"


def test_second_process_does_not_trace_the_model(tmp_path):
    """A warm process loads the stored program: the model's Python code never runs."""
    code = textwrap.dedent(
        f"""
        import os, sys
        os.environ["JAX_ENABLE_X64"] = "1"
        import jax, jax.numpy as jnp, numpy as np
        from jaxhsv._compile import aot as _aot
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


def test_module_outputs_round_trip_and_equal_the_jit(store):
    """The physics model's vehicle precompute returns equinox modules: their tree structure is
    stored beside the program and the stored path gives the jit's arrays exactly."""
    from jaxhsv.models import fpm
    from jaxhsv.vehicle import calibrated_vehicle

    v = calibrated_vehicle()
    ref = fpm._build.jitted(v)
    got = fpm._build(v)
    assert jax.tree_util.tree_structure(got) == jax.tree_util.tree_structure(ref)
    for a, b in zip(jax.tree_util.tree_leaves(ref), jax.tree_util.tree_leaves(got)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    trees = [f for f in os.listdir(store) if f.startswith("fpm_build-") and f.endswith(".tree")]
    assert len(trees) == 1 and os.path.getsize(store / trees[0]) > 0


def test_structure_that_does_not_pickle_is_recorded_unsupported(store, monkeypatch):
    monkeypatch.setattr(_aot, "_tree_round_trips", lambda tree: None)
    k = compiled(lambda a: (a, a + 1.0), store_name="nopickle", inline_under_trace=False)
    out = k(jnp.ones(2))
    np.testing.assert_allclose(out[1], 2.0)
    (tree,) = [f for f in os.listdir(store) if f.endswith(".tree")]
    assert os.path.getsize(store / tree) == 0  # marker: later processes go straight to jit
    assert not [f for f in os.listdir(store) if f.endswith(".jaxexp")]
    k2 = compiled(lambda a: (a, a + 1.0), store_name="nopickle", inline_under_trace=False)
    np.testing.assert_allclose(k2(jnp.ones(2))[0], 1.0)


def test_envelope_program_is_stored_and_equals_the_jit(store):
    """trim_envelope's one-pass program goes through the store too (a warm process, or a
    non-zero rank of a multi-process run, loads it instead of tracing the vmapped trim)."""
    from jaxhsv.analysis import _trim, trim_envelope

    model = get_model("parker-com")
    res = trim_envelope(model, mach=[7.0, 8.0], altitude=[80000.0, 85000.0])
    (name,) = [
        f for f in os.listdir(store) if f.startswith("trim_flat_core-") and f.endswith(".jaxexp")
    ]
    assert os.path.getsize(store / name) > 0
    lo, hi = _trim.TrimBounds().arrays()
    alts = np.array([80000.0, 85000.0])
    a = np.asarray(_trim._speed_of_sound_grid(model, jnp.asarray(alts)))
    V = np.array([7.0, 8.0])[:, None] * a[None, :]  # as trim_envelope builds its grid
    h = np.broadcast_to(alts[None, :], V.shape)
    ref = _trim._flat_core.jitted(
        model, jnp.asarray(V), jnp.asarray(h), lo, hi, "lm", 100, _trim.default_tol(jnp.float64)
    )
    assert int(np.max(np.asarray(res.result))) == 0  # every point trimmed: pass 1 only
    for a, b in zip(jax.tree_util.tree_leaves(ref), jax.tree_util.tree_leaves(res)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_forces_sweep_program_is_stored_and_equals_the_jit(store):
    """The figures' shared sweep program (plotting.aero.forces_at) goes through the store."""
    from jaxhsv.plotting import aero

    model = get_model("parker-com")
    alphas = np.linspace(-0.02, 0.05, 5)
    got = aero.forces_at(model, 7846.0, 85000.0, alphas, 0.0, np.zeros(3), np.zeros(3), 0.1, 0.5)
    assert [f for f in os.listdir(store) if f.startswith("forces_at-") and f.endswith(".jaxexp")]
    pad = lambda a: jnp.asarray(np.concatenate([a, np.repeat(a[-1:], aero.SWEEP_BUCKET - 5, 0)]))
    n = aero.SWEEP_BUCKET
    ref = aero._batched().jitted(
        model,
        jnp.full(n, 7846.0),
        jnp.full(n, 85000.0),
        pad(alphas),
        jnp.zeros(n),
        jnp.zeros((n, 3)),
        jnp.zeros((n, 3)),
        jnp.full(n, 0.1),
        jnp.full(n, 0.5),
    )
    for a, b in zip(jax.tree_util.tree_leaves(ref), jax.tree_util.tree_leaves(got)):
        np.testing.assert_array_equal(np.asarray(a)[:5], np.asarray(b))
