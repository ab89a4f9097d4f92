"""jaxhsv._compile.jit.compiled: inlined under a trace or a nested jit, as asked; bad options
named. (Which compiler options reach which program: tests/test_xla_flags.py; the program store:
tests/test_aot.py.)"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv._compile.jit import compiled


def _nested_jits(fn, x):
    return sum(e.primitive.name in ("jit", "pjit") for e in jax.make_jaxpr(fn)(x).eqns)


@pytest.mark.parametrize("kind", [None, "point", "bulk"])
@pytest.mark.parametrize("filt", [True, False])
def test_inlined_under_a_trace_unless_asked_not_to(kind, filt):
    f = lambda x: jnp.sin(x) * 2.0
    inl = compiled(f, kind=kind, filter=filt)
    nest = compiled(f, kind=kind, filter=filt, inline_under_trace=False)
    assert _nested_jits(lambda x: inl(x) + 1.0, 0.3) == 0
    assert _nested_jits(lambda x: nest(x) + 1.0, 0.3) == 1
    x = jnp.arange(3.0)
    np.testing.assert_array_equal(np.asarray(inl(x)), np.asarray(nest(x)))
    np.testing.assert_array_equal(np.asarray(inl(x)), np.asarray(jax.jit(f)(x)))


def test_decorator_keeps_the_function_and_its_static_arguments():
    @compiled(filter=False, static_argnames=("n",))
    def f(x, n):
        return x ** n

    assert f.__name__ == "f" and f.__wrapped__(2.0, 3) == 8.0
    assert float(f(jnp.float64(2.0), n=3)) == 8.0


def test_bad_options_are_named():
    with pytest.raises(ValueError, match="kind='fast'"):
        compiled(jnp.sin, kind="fast")
    with pytest.raises(ValueError, match="store_name="):
        compiled(jnp.sin, store_name="x", filter=False)
