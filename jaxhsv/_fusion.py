"""Kernel boundaries for XLA's fusion pass (issue 10).

XLA fuses a cheap elementwise producer (add, multiply, compare, select, ...; sin and cos count as
cheap too) into *every* consumer kernel that reads it, recomputing it there, and it does so
through broadcasts: a per-point value read by a per-node kernel is recomputed once per node. In
the vmapped physics model the validity logic of each stage (the sanitising selects, regime
flags and NaN masks of the atmosphere, the five surface turns and the engine) was recomputed in
dozens of kernels, once per node in the per-node ones.

`materialise` marks a stage's outputs as a kernel boundary. It computes the exact identity
max(x, -inf) as a *reduction* over a stacked pair (NaN stays NaN; only subnormals may be flushed to zero, as XLA:CPU may do in any kernel), and XLA never duplicates a reduction into its
consumers (``InstructionFusion::IsExpensive``: reductions are expensive), so the values are
computed once and stored. ``lax.optimization_barrier`` would say the same thing but XLA:CPU
removes it before fusion. The derivative is the identity (a custom JVP), so autodiff graphs
carry no extra operations and no tie-splitting of the max.
"""

import jax
import jax.numpy as jnp


@jax.custom_jvp
def _store(x):
    # max(x, lowest) over a stacked pair. max(x, x) would not do: XLA's simplifier folds it away
    # (checked on the optimised HLO of a small program, as for a sum with zero it would not be).
    if jnp.issubdtype(x.dtype, jnp.bool_):
        return jnp.any(jnp.stack([x, jnp.zeros_like(x)], axis=-1), axis=-1)
    low = -jnp.inf if jnp.issubdtype(x.dtype, jnp.floating) else jnp.iinfo(x.dtype).min
    return jnp.max(jnp.stack([x, jnp.full_like(x, low)], axis=-1), axis=-1)


@_store.defjvp
def _store_jvp(primals, tangents):
    (x,), (t,) = primals, tangents
    return _store(x), t


def materialise(tree):
    """The same values, each array leaf computed once as a kernel of its own (module docstring).

    Non-array leaves pass through.
    """

    def one(x):
        return _store(x) if isinstance(x, jax.Array) else x

    return jax.tree_util.tree_map(one, tree)
