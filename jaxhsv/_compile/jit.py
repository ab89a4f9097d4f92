"""jit at the public boundary only (STYLE: "jit only at public entry points").

`top_jit` / `top_filter_jit` compile a function when it is called with concrete values, and call
the plain Python function when any argument is being traced. Inside a larger program (the trim's
Jacobian, a rollout, a vmapped database chunk) the helpers are then inlined instead of being
nested ``pjit`` calls: same operations, same numbers, but no nested jaxprs for every
transformation to walk (XLA's compile time is the same either way; tracing is shorter).

``point=True`` marks a *point program* (one flight condition, run time far below its compile
time): its top-level compile gets `jaxhsv._compile.xla.point_options` (LLVM O0 on CPU, see there). The
jitted function is made on the first concrete call, when the backend is known.
"""

import functools

import equinox as eqx
import jax


def _any_tracer(tree) -> bool:
    return any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(tree))


def _at_top_level() -> bool:
    """True when no JAX trace is active (jax's private ``trace_state_clean``; if it moves,
    assume a trace, which only costs the options)."""
    try:
        from jax._src.core import trace_state_clean

        return bool(trace_state_clean())
    except Exception:  # pragma: no cover - private API moved
        return False


class _Lazy:
    """A jitted function made on its first use with the point programs' compiler options.

    JAX accepts ``compiler_options`` on a top-level jit only; called while another function is
    being traced (with arguments that happen to be concrete, e.g. the beam's modes while a
    vehicle parameter is traced elsewhere) it is the plain jit, a nested call as before.
    """

    def __init__(self, make, kind="point"):
        self._make = make
        self._kind = kind
        self._fn = None
        self._plain = None

    def get(self):
        if self._fn is None:
            from .xla import jit_kwargs

            self._fn = self._make(jit_kwargs(self._kind))
        return self._fn

    def __call__(self, *args, **kwargs):
        if _at_top_level():
            return self.get()(*args, **kwargs)
        if self._plain is None:
            self._plain = self._make({})
        return self._plain(*args, **kwargs)


def point_jit(make):
    """``make(jit_kwargs)`` -> jitted function, with the point programs' options, made lazily."""
    return _Lazy(make)


def point_filter_jit(fn, kind="point"):
    """``equinox.filter_jit(fn)`` as a point program (`point_jit`); ``kind="bulk"``: with the
    library's batched programs' options instead (`jaxhsv._compile.xla.jit_kwargs`)."""
    return _Lazy(lambda kw: eqx.filter_jit(fn, **kw), kind)


def _wrap(fn, jitted):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if _any_tracer((args, kwargs)):
            return fn(*args, **kwargs)
        return jitted(*args, **kwargs)

    wrapper.jitted = jitted
    return wrapper


def top_jit(fn=None, *, point: bool = False, **jit_kwargs):
    """``jax.jit`` that inlines under a trace (module docstring)."""
    if fn is None:
        return functools.partial(top_jit, point=point, **jit_kwargs)
    if point:
        return _wrap(fn, point_jit(lambda kw: jax.jit(fn, **jit_kwargs, **kw)))
    return _wrap(fn, jax.jit(fn, **jit_kwargs))


def top_filter_jit(fn=None, *, point: bool = False):
    """``equinox.filter_jit`` that inlines under a trace (module docstring)."""
    if fn is None:
        return functools.partial(top_filter_jit, point=point)
    if point:
        return _wrap(fn, point_filter_jit(fn))
    return _wrap(fn, eqx.filter_jit(fn))
