"""Forward-mode Jacobians that compile small: one column per loop iteration.

``jax.jacfwd`` pushes all n tangent directions through the model at once (``vmap`` over the
tangent), so every operation of the linearised model carries an extra batch axis. XLA:CPU then
compiles each fused kernel for that axis, and for the physics model's ~13 directions the
compile time grows much faster than the graph. ``jacfwd_columns`` linearises ``f`` once
(``jax.linearize``: the primal and its residuals are computed once) and maps the linear function
over the columns of the identity with ``lax.map``: the loop body holds one copy of the tangent
program with no batch axis. The numbers are those of ``jax.jacfwd`` to rounding (the same
derivative rules; only XLA's fusion and summation order differ: 1e-14 relative on A and B).
It composes with ``jit``, ``vmap``, ``jvp``/``jacfwd`` (forward over forward) and reverse mode.
The compile is less than half that of ``jax.jacfwd`` for the EOM Jacobian, vmapped or not, and
for its ``jax.jvp`` with respect to the vehicle, at about the same run time
(``python -m benchmarks.run --only compile`` times both; docs/performance.md).
"""

import jax
import jax.numpy as jnp


def jacfwd_columns(f, z, *, has_aux=False):
    """Jacobian of ``f`` at a 1-D array ``z`` by forward mode, one column per loop iteration.

    Args:
        f: function of one 1-D array returning one array (and, with ``has_aux``, a pair
            ``(out, aux)``).
        z: 1-D array, the point.
        has_aux: as ``jax.jacfwd``: return ``(J, aux)`` with ``aux`` from the same trace.

    Returns:
        ``J`` of shape ``out.shape + z.shape`` (``jax.jacfwd``'s layout), or ``(J, aux)``.
    """
    z = jnp.asarray(z)
    if z.ndim != 1:
        raise ValueError(f"z must be a 1-D array, got shape {z.shape}")
    if has_aux:
        _, f_lin, aux = jax.linearize(f, z, has_aux=True)
    else:
        _, f_lin = jax.linearize(f, z)
    cols = jax.lax.map(f_lin, jnp.eye(z.shape[0], dtype=z.dtype))  # (n, *out.shape)
    J = jnp.moveaxis(cols, 0, -1)
    return (J, aux) if has_aux else J
