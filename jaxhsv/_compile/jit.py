"""`compiled`: the one way the library jits a program (STYLE: "jit only at public entry points").

Three choices, each a keyword:

- ``kind``: which compiler options the program's top-level compile gets (`jaxhsv._compile.xla`).
  ``None``: XLA's defaults. ``"point"``: a *point program* (one flight condition, run time far
  below its compile time), compiled with `xla.point_options` (LLVM O0 on CPU, see there).
  ``"bulk"``: one of the library's batched physics-model programs, with `xla.bulk_options`.
  JAX accepts ``compiler_options`` on a top-level jit only, so the options are asked for on
  the first call at top level (when the backend is known); a call made while another function
  is being traced (with arguments that happen to be concrete, e.g. the beam's modes while a
  vehicle parameter is traced elsewhere) is the plain jit, a nested call.
- ``inline_under_trace`` (default on): with any traced argument, call the Python function
  itself instead of a nested jit. Inside a larger program (the trim's Jacobian, a rollout, a
  vmapped database chunk) the function is then inlined instead of being a nested ``pjit``:
  same operations, same numbers, but no nested jaxprs for every transformation to walk (XLA's
  compile time is the same either way; tracing is shorter). Off: a nested jit, as
  ``equinox.filter_jit`` itself does.
- ``store_name``: serve the program from the on-disk store of exported programs when it is on
  (`jaxhsv._compile.aot`; the CLI and ``jaxhsv.enable_compilation_cache`` turn it on), keyed
  by this name; otherwise the same jit.

``filter=True`` (default) compiles with ``equinox.filter_jit`` (array leaves traced, the rest
static); ``filter=False`` with ``jax.jit(fn, **jit_kwargs)`` (every argument traced unless named
static), for the elementwise gas, atmosphere and engine functions that take Python floats.
Used as ``compiled(fn, ...)`` or as a decorator ``@compiled(...)``.
"""

import functools

import equinox as eqx
import jax


KINDS = (None, "point", "bulk")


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
    """A jitted function made on its first top-level use with the compiler options of ``kind``
    (module docstring); below a trace, the plain jit."""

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


def _inline(fn, jitted):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if _any_tracer((args, kwargs)):
            return fn(*args, **kwargs)
        return jitted(*args, **kwargs)

    wrapper.jitted = jitted
    return wrapper


def compiled(fn=None, *, kind: str | None = None, store_name: str | None = None,
             inline_under_trace: bool = True, filter: bool = True, **jit_kwargs):
    """``fn`` jitted as a library program (module docstring for every keyword).

    ``jit_kwargs`` go to ``jax.jit`` / ``equinox.filter_jit`` (e.g. ``static_argnames`` with
    ``filter=False``). The result has ``.jitted``, the jit it calls, when it wraps one.
    """
    if fn is None:
        return functools.partial(compiled, kind=kind, store_name=store_name,
                                 inline_under_trace=inline_under_trace, filter=filter,
                                 **jit_kwargs)
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r} must be one of {KINDS}")
    if store_name is not None:
        if not filter or jit_kwargs:
            raise ValueError("store_name= keys an equinox.filter_jit program: it takes neither "
                             "filter=False nor jit keyword arguments")
        from .aot import stored

        return stored(fn, store_name, kind=kind, inline_under_trace=inline_under_trace)
    if filter:
        make = lambda kw: eqx.filter_jit(fn, **jit_kwargs, **kw)
    else:
        make = lambda kw: jax.jit(fn, **jit_kwargs, **kw)
    jitted = _Lazy(make, kind) if kind else make({})
    return _inline(fn, jitted) if inline_under_trace else jitted
