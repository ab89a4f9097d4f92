"""Shared helpers of jaxhsv.gas: dtype promotion, gamma validation, implicit-function inverses."""

import jax
import jax.numpy as jnp

from .._contracts.results import flag as regime_flag
from .._contracts.validate import check_range


def check_gamma(gamma):
    """Raise ValueError if a concrete ``gamma`` is not a finite number > 1."""
    check_range("gamma", gamma, 1.0, None, lo_open=True)


def as_float(*xs):
    """Convert the arguments to JAX arrays of one common floating dtype.

    Python floats are weakly typed, so ``(float32 array, 1.4)`` stays float32; integers are
    promoted to the default float dtype. Shapes are left to broadcasting.
    """
    arrs = [jnp.asarray(x) for x in xs]
    dt = jnp.result_type(*arrs)
    if not jnp.issubdtype(dt, jnp.floating):
        dt = jnp.result_type(float)
    return tuple(a.astype(dt) for a in arrs)


def regime_or(*pairs):
    """int32 flags: bitwise or of ``flag`` wherever ``cond`` for each ``(cond, flag)``."""
    out = None
    for cond, flag in pairs:
        term = regime_flag(cond, flag)
        out = term if out is None else out | term
    return out


def implicit_inverse(forward, solve):
    """Build ``x = inverse(y, gamma)`` with exact derivatives by the implicit function theorem.

    Args:
        forward: ``forward(x, gamma) -> y``, elementwise and differentiable.
        solve: ``solve(y, gamma) -> x``, any (non-differentiated) numerical solution.

    Returns:
        A ``jax.custom_jvp`` function ``inverse(y, gamma)`` whose tangent is
        dx = (dy - f_gamma dgamma)/f_x, evaluated at the solution. The rule calls ``inverse``
        itself, so higher derivatives are exact too.
    """

    @jax.custom_jvp
    def inverse(y, gamma):
        return solve(jax.lax.stop_gradient(y), jax.lax.stop_gradient(gamma))

    @inverse.defjvp
    def _jvp(primals, tangents):
        y, gamma = primals
        dy, dgamma = tangents
        x = inverse(y, gamma)
        one = jnp.ones_like(x)
        _, f_x = jax.jvp(lambda xx: forward(xx, gamma), (x,), (one,))
        _, f_g = jax.jvp(lambda gg: forward(x, gg), (gamma,), (jnp.ones_like(gamma),))
        dx = (dy - f_g * dgamma) / f_x
        return x, dx

    return inverse
