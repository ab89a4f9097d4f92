"""jaxhsv._compile.xla: the compile flag is applied only when it is safe and wanted."""

import importlib

import pytest


@pytest.fixture
def xla(monkeypatch):
    mod = importlib.import_module("jaxhsv._compile.xla")
    monkeypatch.setattr(mod, "_applied", False)
    monkeypatch.setattr(mod, "_backend_initialised", lambda: False)
    monkeypatch.setattr(mod, "_jaxlib_version", lambda: mod.TESTED_JAXLIB[0])
    monkeypatch.delenv("JAXHSV_XLA_FLAGS", raising=False)
    monkeypatch.setenv("XLA_FLAGS", "--xla_force_host_platform_device_count=4")
    return mod


def test_appends_to_existing_flags(xla, monkeypatch):
    import os

    assert xla.apply()
    assert os.environ["XLA_FLAGS"] == (
        "--xla_force_host_platform_device_count=4 "
        "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1000000")
    assert xla.compile_flags_applied()


@pytest.mark.parametrize("value", ["0", "off", "false", "No"])
def test_opt_out(xla, monkeypatch, value):
    import os

    monkeypatch.setenv("JAXHSV_XLA_FLAGS", value)
    assert not xla.apply()
    assert os.environ["XLA_FLAGS"] == "--xla_force_host_platform_device_count=4"


def test_user_setting_wins(xla, monkeypatch):
    """Backend extra options of the user's own are left alone (the flag is not added)."""
    import os

    mine = "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=5"
    monkeypatch.setenv("XLA_FLAGS", mine)
    assert not xla.apply()
    assert os.environ["XLA_FLAGS"] == mine
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=false")  # another option
    assert xla.apply()
    assert os.environ["XLA_FLAGS"] == "--xla_cpu_use_fusion_emitters=false " + xla.FLAGS[0]


def test_untested_jaxlib_gets_no_flag(xla, monkeypatch):
    """XLA aborts on an unknown flag, so an untested jaxlib must get none."""
    monkeypatch.setattr(xla, "_jaxlib_version", lambda: (99, 0))
    assert not xla.apply()
    monkeypatch.setattr(xla, "_jaxlib_version", lambda: None)
    assert not xla.apply()


def test_no_effect_after_backend_start(xla, monkeypatch):
    """Too late to apply: a warning says which flags were lost and how to get them."""
    monkeypatch.setattr(xla, "_backend_initialised", lambda: True)
    with pytest.warns(RuntimeWarning, match="small_while_loop_byte_threshold.*Import jaxhsv"):
        assert not xla.apply()
    monkeypatch.setenv("JAXHSV_XLA_FLAGS", "0")  # opted out: silent
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not xla.apply()


def test_applied_in_the_test_process():
    """The suite itself runs with the flag (conftest imports jaxhsv before any computation)."""
    import os

    import jaxhsv

    if jaxhsv._compile.xla._jaxlib_version() in jaxhsv._compile.xla.TESTED_JAXLIB and os.environ.get(
            "JAXHSV_XLA_FLAGS", "1") not in ("0", "off", "false"):
        for flag in jaxhsv._compile.xla.FLAGS:
            assert flag in os.environ.get("XLA_FLAGS", "")


# --- per-program compiler options of the point programs ------------------------------------


def test_point_options_on_cpu_and_opt_out(monkeypatch):
    from jaxhsv._compile import xla as _xla

    monkeypatch.delenv("JAXHSV_XLA_FLAGS", raising=False)
    monkeypatch.setattr(_xla, "_jaxlib_version", lambda: _xla.TESTED_JAXLIB[0])
    assert _xla.point_options() == {"xla_backend_optimization_level": 0,
                                    "xla_cpu_use_fusion_emitters": False}
    monkeypatch.setattr(_xla, "_jaxlib_version", lambda: (99, 0))
    assert _xla.point_options() is None
    monkeypatch.setattr(_xla, "_jaxlib_version", lambda: _xla.TESTED_JAXLIB[0])
    monkeypatch.setenv("JAXHSV_XLA_FLAGS", "0")
    assert _xla.point_options() is None


def test_point_program_is_compiled_with_the_options(monkeypatch):
    """The options reach XLA: an option XLA does not know makes the compile fail."""
    import jax.numpy as jnp

    from jaxhsv._compile import xla as _xla
    from jaxhsv._compile.jit import compiled

    monkeypatch.setattr(_xla, "point_options", lambda: {"xla_no_such_option_jaxhsv": 1})

    @compiled(kind="point", filter=False)
    def f(x):
        return x * 2.0

    with pytest.raises(Exception, match="xla_no_such_option_jaxhsv"):
        f(jnp.ones(3))


def test_point_program_inside_a_trace_with_concrete_arguments():
    """JAX refuses compiler options on a nested jit; a point program called while something
    else is traced (its own arguments concrete) runs as a plain nested jit, same result."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    from jaxhsv._compile.jit import compiled

    @compiled(kind="point")
    def g(x):
        return jnp.sin(x) + 1.0

    c = jnp.arange(3.0)
    top = g(c)
    inner = jax.jit(lambda y: g(c) * y)(2.0)
    np.testing.assert_allclose(np.asarray(inner), 2.0 * np.asarray(top), rtol=1e-15)


def test_fast_compile_options_for_a_users_jit(monkeypatch):
    """The public helper gives the point options (or {}) and a user's jit accepts them."""
    import jax
    import jax.numpy as jnp

    import jaxhsv
    from jaxhsv._compile import xla as _xla

    monkeypatch.setattr(_xla, "_jaxlib_version", lambda: _xla.TESTED_JAXLIB[0])
    monkeypatch.delenv("JAXHSV_XLA_FLAGS", raising=False)
    assert jaxhsv.fast_compile_options() == _xla.POINT_OPTIONS
    f = jax.jit(lambda x: jnp.cos(x) * 3.0, compiler_options=jaxhsv.fast_compile_options())
    assert float(f(0.0)) == 3.0
    monkeypatch.setenv("JAXHSV_XLA_FLAGS", "off")
    assert jaxhsv.fast_compile_options() == {}


def test_top_level_detection():
    """`_at_top_level` relies on jax's private trace_state_clean; if a jax upgrade moves it, the
    point programs silently lose their options, so this fails then."""
    import jax

    from jaxhsv._compile.jit import _at_top_level

    assert _at_top_level()
    seen = []
    jax.jit(lambda x: seen.append(_at_top_level()) or x)(1.0)
    assert seen == [False]


def test_bulk_options_reach_the_library_batch_programs(monkeypatch):
    """The library's batched programs (envelope cores, database chunks) take `bulk_options`:
    the classic emitter only, none when opted out; a ``compiled(kind="bulk", store_name=...)``
    program is compiled with them (an option XLA does not know makes its compile fail)."""
    import jax.numpy as jnp

    from jaxhsv._compile import xla as _xla
    from jaxhsv._compile.jit import compiled

    monkeypatch.delenv("JAXHSV_XLA_FLAGS", raising=False)
    monkeypatch.setattr(_xla, "_jaxlib_version", lambda: _xla.TESTED_JAXLIB[0])
    assert _xla.bulk_options() == {"xla_cpu_use_fusion_emitters": False}
    assert _xla.jit_kwargs("bulk") == {"compiler_options": _xla.BULK_OPTIONS}
    monkeypatch.setenv("JAXHSV_XLA_FLAGS", "0")
    assert _xla.bulk_options() is None and _xla.jit_kwargs("bulk") == {}
    monkeypatch.delenv("JAXHSV_XLA_FLAGS")
    monkeypatch.setattr(_xla, "bulk_options", lambda: {"xla_no_such_option_jaxhsv_bulk": 1})
    f = compiled(lambda x: x * 3.0, kind="bulk", store_name="test_bulk_options_probe",
                 inline_under_trace=False)
    with pytest.raises(Exception, match="xla_no_such_option_jaxhsv_bulk"):
        f(jnp.ones(3))


def test_bulk_compile_options_for_a_users_jit(monkeypatch, fpm_model):
    """The public helper gives the batched programs' options (or {}), and a user's jit of the
    vmapped FPM forces accepts them with the same numbers as XLA's defaults."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxhsv
    from jaxhsv._compile import xla as _xla

    monkeypatch.setattr(_xla, "_jaxlib_version", lambda: _xla.TESTED_JAXLIB[0])
    monkeypatch.delenv("JAXHSV_XLA_FLAGS", raising=False)
    assert jaxhsv.bulk_compile_options() == _xla.BULK_OPTIONS
    m = fpm_model
    V = jnp.array([7800.0, 8000.0])
    args = (V, jnp.full(2, 85000.0), jnp.array([0.01, 0.02]), jnp.zeros(2), jnp.zeros((2, 3)),
            jnp.zeros((2, 3)), jnp.array([0.1, 0.12]), jnp.array([0.5, 0.6]))
    f = lambda *a: m.forces(*a).L
    a = jax.jit(jax.vmap(f), compiler_options=jaxhsv.bulk_compile_options())(*args)
    b = jax.jit(jax.vmap(f))(*args)
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-12)
    monkeypatch.setenv("JAXHSV_XLA_FLAGS", "off")
    assert jaxhsv.bulk_compile_options() == {}
