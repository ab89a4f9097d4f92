"""Validation of concrete arguments at public entry points (docs/contract.md §12).

Inside jit/vmap the values are tracers and these checks do nothing: the physics carries regime
codes instead. With concrete values (a user calling a public function directly) a bad argument
raises ``ValueError`` naming the argument, the offending value and the valid range.
"""

import jax
import numpy as np


def is_concrete(x) -> bool:
    """True when ``x`` (or every leaf of it) holds concrete values, not tracers."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(x))


def _fmt(v):
    a = np.asarray(v)
    if a.size == 1:
        return f"{a.item():.6g}"
    return np.array2string(a, precision=6, threshold=8)


def check_finite(name, value):
    """Raise ValueError if a concrete ``value`` holds NaN or inf."""
    if value is None or not is_concrete(value):
        return
    a = np.asarray(value)
    if not np.all(np.isfinite(a)):
        bad = a[~np.isfinite(a)] if a.ndim else a
        raise ValueError(f"{name} must be finite; got {_fmt(bad)}")


def check_range(name, value, lo=None, hi=None, *, lo_open=False, hi_open=False, unit=""):
    """Raise ValueError if a concrete ``value`` is non-finite or outside [lo, hi].

    Args:
        name: argument name used in the message.
        value: scalar or array; skipped when it is a tracer.
        lo, hi: bounds (None = unbounded).
        lo_open, hi_open: exclude the bound itself.
        unit: unit string appended to numbers in the message.
    """
    if value is None or not is_concrete(value):
        return
    check_finite(name, value)
    a = np.asarray(value, dtype=float)
    bad = np.zeros(a.shape, dtype=bool)
    if lo is not None:
        bad |= (a <= lo) if lo_open else (a < lo)
    if hi is not None:
        bad |= (a >= hi) if hi_open else (a > hi)
    if np.any(bad):
        lb = "(" if (lo_open or lo is None) else "["
        rb = ")" if (hi_open or hi is None) else "]"
        rng = f"{lb}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{rb}"
        u = f" {unit}" if unit else ""
        raise ValueError(
            f"{name}={_fmt(a[bad] if a.ndim else a)}{u} is outside the valid range {rng}{u}"
        )


def check_shape(name, value, shape):
    """Raise ValueError if ``value`` does not have ``shape`` (None entries match any size)."""
    s = np.shape(value)
    if len(s) != len(shape) or any(e is not None and e != g for e, g in zip(shape, s)):
        raise ValueError(f"{name} must have shape {shape}; got {s}")
