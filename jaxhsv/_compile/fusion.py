"""Kernel boundaries for XLA's fusion pass.

XLA fuses a cheap elementwise producer (add, multiply, compare, select, ...; sin and cos count as
cheap too) into *every* consumer kernel that reads it, recomputing it there, and it does so
through broadcasts: a per-point value read by a per-node kernel is recomputed once per node. In
the vmapped physics model the validity logic of each stage (the sanitising selects, regime
flags and NaN masks of the atmosphere, the five surface turns and the engine) was recomputed in
dozens of kernels, once per node in the per-node ones.

`materialise` marks a stage's outputs as a kernel boundary. It computes the exact identity
max(x, -inf) as a *reduction* over a padded pair (NaN stays NaN; only subnormals may be flushed
to zero, as XLA:CPU may do in any kernel). XLA does not fuse a reduction into its consumers, so
the values are computed once and stored. What did not work (checked on optimised HLO and run
times): ``max(x, x)`` (folded away by XLA's simplifier), ``lax.optimization_barrier`` (removed
before fusion on CPU) and a division by a runtime 1 (divisions are "expensive", but XLA still
fuses them into elementwise consumers, so the duplication stays).
The derivative is the identity (a custom JVP), so autodiff graphs carry no extra operations and
no tie-splitting of the max. The boundary writes and reads its values twice (the padded pair),
so it pays where a chain would otherwise be recomputed in many kernels, not for its own sake.

The boundary is unconditional: it pays in programs for one flight condition as much as under
``vmap``. There the per-node work (the aftbody's mode table at its 16 plume-graded nodes) and
values read by several kernels (the regime mask that NaN-fills each output) would be
recomputed in each consumer too: without the boundaries the optimised HLO of one EOM evaluation
holds several fused instructions per traced equation, its JVP several times more. With them
the EOM, its JVP and VJP evaluate faster and a rollout's gradient compiles faster
(``benchmarks/bench_compile.py`` times these programs; docs/performance.md).
"""

import jax
import jax.numpy as jnp
from jax import lax


def _store_one(x):
    # max(x, lowest) over a padded pair. max(x, x) would not do: XLA's simplifier folds it away
    # (checked on the optimised HLO of a small program, as it would a sum with zero).
    if jnp.issubdtype(x.dtype, jnp.bool_):
        low, red = False, lax.reduce_or
    else:
        low = -jnp.inf if jnp.issubdtype(x.dtype, jnp.floating) else jnp.iinfo(x.dtype).min
        red = lax.reduce_max
    pair = lax.pad(x[None], jnp.asarray(low, x.dtype), [(0, 1, 0)] + [(0, 0, 0)] * x.ndim)
    return red(pair, axes=(0,))


@jax.custom_jvp
def _store(leaves):
    return [_store_one(x) for x in leaves]


@_store.defjvp
def _store_jvp(primals, tangents):
    (leaves,), (dots,) = primals, tangents
    return _store(leaves), dots


def materialise(tree):
    """The same values, each array leaf computed once as a kernel of its own (module docstring).

    Non-array leaves pass through.
    """
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    idx = [i for i, x in enumerate(leaves) if isinstance(x, jax.Array)]
    if idx:
        stored = _store([leaves[i] for i in idx])
        for i, v in zip(idx, stored):
            leaves[i] = v
    return jax.tree_util.tree_unflatten(treedef, leaves)
