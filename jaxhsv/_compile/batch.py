"""`chunked_vmap`: ``jax.vmap`` in cache-sized chunks, inside one compiled program.

XLA:CPU evaluates a vmapped model kernel by kernel, each over the whole batch. For the physics
model that is several hundred kernels whose intermediate arrays are the batch size times up to
a few hundred doubles a point: at 10⁵ points they are far larger than a CPU's last-level cache,
so every kernel streams its operands from main memory, and the program's large temporary
buffer is fresh memory on every call. ``lax.map`` over chunks of a few thousand points runs the
same kernels on cache-resident arrays and reuses one small buffer, which is faster for the
physics model's forces (``python -m benchmarks.run --only fpm`` compares both;
docs/performance.md).

The chunks are evened out (``ceil(n / chunk_size)`` chunks of equal length, a multiple of 8)
and the batch is padded up to them by repeating its last entry (valid inputs,
so no spurious regime flags; the padded rows are dropped, so they contribute nothing to
gradients), which keeps one chunk body in the program: ``lax.map(..., batch_size=)`` would add
a second, separately compiled body for the remainder.
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np


#: Default chunk (ours): the physics model's throughput is flat over a wide range of chunk sizes
#: (benchmarks/bench_fpm.py); 8,192 keeps its temporary buffer near a typical L3 cache size.
DEFAULT_CHUNK = 8192


def chunked_vmap(fn, in_axes=0, chunk_size: int = DEFAULT_CHUNK):
    """``jax.vmap(fn, in_axes)``, evaluated ``chunk_size`` entries at a time.

    Same results as ``jax.vmap(fn, in_axes)`` (to rounding: XLA may vectorise a different batch
    length differently), for batches of any length; batches no longer than ``chunk_size`` are
    one plain ``vmap``. Use it under ``jax.jit`` (the chunks are a ``lax.map`` inside the
    program); it differentiates like ``vmap``.

    Args:
        fn: function of one entry; its outputs may be any pytree of arrays.
        in_axes: ``0`` or ``None``, or a tuple of them with one per positional argument (0 =
            batched along the leading axis, None = shared by every entry). Keyword arguments
            are not batched.
        chunk_size: entries per chunk (>= 1).

    Returns:
        The batched function; outputs have the batch on their leading axis, as with ``vmap``.

    Raises:
        ValueError: a bad ``chunk_size`` or ``in_axes``; when the batched function is called,
            batched arguments of different lengths or without a leading axis.
    """
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) \
            or chunk_size < 1:
        raise ValueError(f"chunk_size must be an integer >= 1; got {chunk_size!r}")
    chunk = int(chunk_size)

    def check_axis(a):
        if a not in (0, None):
            raise ValueError(f"in_axes entries must be 0 or None; got {a!r}")

    if isinstance(in_axes, (tuple, list)):
        for a in in_axes:
            check_axis(a)
    else:
        check_axis(in_axes)

    @functools.wraps(fn)
    def batched(*args, **kwargs):
        axes = tuple(in_axes) if isinstance(in_axes, (tuple, list)) else (in_axes,) * len(args)
        if len(axes) != len(args):
            raise ValueError(f"in_axes has {len(axes)} entries for {len(args)} arguments")
        which = [i for i, a in enumerate(axes) if a == 0]
        if not which:
            raise ValueError("chunked_vmap needs at least one batched argument (in_axes 0)")
        sizes = set()
        for i in which:
            for x in jax.tree_util.tree_leaves(args[i]):
                if np.ndim(x) == 0:
                    raise ValueError(f"batched argument {i} (in_axes 0) has a 0-d leaf; batched "
                                     "arguments need a leading batch axis")
                sizes.add(int(np.shape(x)[0]))
        if len(sizes) != 1:
            raise ValueError(f"batched arguments have different leading lengths: {sorted(sizes)}")
        n = sizes.pop()
        one = functools.partial(_call_one, fn, axes, kwargs)
        shared = tuple(None if a == 0 else x for a, x in zip(axes, args))
        if n <= chunk:
            return jax.vmap(one, in_axes=(0, None))(tuple(args[i] for i in which), shared)
        # as many chunks as chunk_size asks for, evened out (a multiple of 8 entries each, so
        # that XLA's vector loops have no scalar remainder): at most 8 padded rows a chunk
        n_chunks = math.ceil(n / chunk)
        size = 8 * math.ceil(n / (8 * n_chunks))
        n_chunks = math.ceil(n / size)
        pad = n_chunks * size - n

        def split(x):
            x = jnp.asarray(x)
            if pad:
                x = jnp.concatenate([x, jnp.repeat(x[-1:], pad, axis=0)], axis=0)
            return x.reshape((n_chunks, size) + x.shape[1:])

        batched_args = jax.tree_util.tree_map(split, tuple(args[i] for i in which))
        out = jax.lax.map(lambda b: jax.vmap(one, in_axes=(0, None))(b, shared), batched_args)
        return jax.tree_util.tree_map(
            lambda y: y.reshape((n_chunks * size,) + y.shape[2:])[:n], out)

    return batched


def _call_one(fn, axes, kwargs, batched_args, shared):
    it = iter(batched_args)
    args = [next(it) if a == 0 else s for a, s in zip(axes, shared)]
    return fn(*args, **kwargs)
