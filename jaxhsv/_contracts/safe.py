"""Gradient-safe elementwise helpers.

The "double where": when one branch of ``jnp.where`` is singular (sqrt at 0, log at 0, division by
zero), its NaN/inf derivative leaks into the gradient even where the other branch is selected.
The cure is to feed the singular branch a safe dummy input wherever it is not selected. Each
helper here is tested at its singular point (tests/test_safe.py).
"""

import jax.numpy as jnp


def double_where(cond, x, safe):
    """``x`` where ``cond`` else ``safe`` -- use to sanitise the input of a singular branch.

    Args:
        cond: boolean array.
        x: the value to pass through where ``cond`` holds.
        safe: a value at which the downstream function is smooth, used elsewhere.
    """
    return jnp.where(cond, x, jnp.asarray(safe, dtype=jnp.result_type(x)))


def safe_sqrt(x):
    """sqrt(x) for x > 0, 0 for x <= 0, with zero (finite) gradient for x <= 0."""
    pos = x > 0
    return jnp.where(pos, jnp.sqrt(double_where(pos, x, 1.0)), jnp.zeros_like(x))


def safe_log(x):
    """log(x) for x > 0, -inf-free: returns log(tiny) for x <= 0 with zero gradient there."""
    tiny = jnp.finfo(jnp.result_type(x, jnp.float32)).tiny
    pos = x > tiny
    return jnp.where(pos, jnp.log(double_where(pos, x, 1.0)), jnp.log(tiny))


def safe_div(num, den):
    """num/den where den != 0, else 0; the gradient stays finite at den = 0."""
    nz = den != 0
    return jnp.where(nz, num / double_where(nz, den, 1.0), jnp.zeros_like(num * den))


def safe_arcsin(x):
    """arcsin clipped to [-1, 1] with finite gradient at the ends (gradient 0 outside)."""
    inside = jnp.abs(x) < 1
    xs = double_where(inside, x, 0.0)
    return jnp.where(inside, jnp.arcsin(xs), jnp.sign(x) * (jnp.pi / 2))


def nan_where(bad, x):
    """Replace ``x`` by NaN where ``bad`` (used to mark invalid points inside jit)."""
    return jnp.where(bad, jnp.nan, x)


def pos_pow(x, c):
    """x**c for x > 0 and a constant c, as exp(c log x).

    XLA:CPU's float64 ``power`` is a slower routine than an ``exp`` and a ``log`` together
    (``benchmarks/bench_gas.py`` runs the gas functions that use it); the relative error of the
    composite is ~|c ln x| eps, at the level of the power's own rounding for the exponents used
    here.
    """
    return jnp.exp(c * jnp.log(x))
