"""jit at the public boundary only (STYLE: "jit only at public entry points").

`top_jit` / `top_filter_jit` compile a function when it is called with concrete values, and call
the plain Python function when any argument is being traced. Inside a larger program (the trim's
Jacobian, a rollout, a vmapped database chunk) the helpers are then inlined instead of being
nested ``pjit`` calls: same operations, same numbers, but no nested jaxprs for every
transformation to walk (issue 10; measured: XLA compile time is the same either way, tracing a
little shorter).
"""

import functools

import equinox as eqx
import jax


def _any_tracer(tree) -> bool:
    return any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(tree))


def _wrap(fn, jitted):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if _any_tracer((args, kwargs)):
            return fn(*args, **kwargs)
        return jitted(*args, **kwargs)

    wrapper.jitted = jitted
    return wrapper


def top_jit(fn=None, **jit_kwargs):
    """``jax.jit`` that inlines under a trace (module docstring)."""
    if fn is None:
        return functools.partial(top_jit, **jit_kwargs)
    return _wrap(fn, jax.jit(fn, **jit_kwargs))


def top_filter_jit(fn):
    """``equinox.filter_jit`` that inlines under a trace (module docstring)."""
    return _wrap(fn, eqx.filter_jit(fn))
