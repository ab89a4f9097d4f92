"""Benchmark: the quasi-1-D scramjet (jaxhsv.propulsion.scramjet_engine) on many points.

Random flight conditions around the Mach 8, 85,000 ft trim (M 6-10, delta_fb -2..12 deg,
phi 0..0.8, T/p fixed at 85 kft), vmapped and jitted; compile time apart from run time;
float64 and float32; the ratio against a Python loop over the jitted single-point call in the
same dtype, measured in the same run (per point, on a subset). Both sides are best of 3 after a
warm-up (``_harness.time_call`` / ``_harness.time_loop``).
"""

import math

import numpy as np

from benchmarks import _harness


def _points(n, seed=0):
    rng = np.random.default_rng(seed)
    M = rng.uniform(6.0, 10.0, n)
    d = rng.uniform(-2.0, 12.0, n) * math.pi / 180
    phi = rng.uniform(0.0, 0.8, n)
    return M, d, phi


def run(quick: bool):
    import jax
    import jax.numpy as jnp

    from jaxhsv.propulsion import LITERATURE_ENGINE, scramjet_engine

    def one(M, d, phi):
        r = scramjet_engine(M, 46.35, 400.42, d, phi, **LITERATURE_ENGINE)
        return r.thrust, r.mdot, r.regime

    batched = jax.jit(jax.vmap(one))
    n = 10_000 if quick else 1_000_000
    n_loop = 50 if quick else 300
    rows = []

    single = jax.jit(one)
    for dtype in (jnp.float64, jnp.float32):
        # baseline: Python loop over the jitted single-point function in the same dtype
        # (compiled by the warm-up call), best of 3 passes as on our side
        pts = [tuple(jnp.asarray(a, dtype) for a in p) for p in zip(*_points(n_loop, seed=1))]
        loop_per_point = _harness.time_loop(single, pts, repeat=3)
        M, d, phi = (jnp.asarray(a, dtype) for a in _points(n))
        compile_s, compiled = _harness.time_compile(batched, M, d, phi)
        run_s = _harness.time_call(compiled, M, d, phi, repeat=3)
        out = compiled(M, d, phi)
        valid = int(np.sum(np.asarray(out[2]) == 0))
        rows.append(
            _harness.record(
                f"scramjet_engine vmap {jnp.dtype(dtype).name}",
                n=n,
                run_s=run_s,
                compile_s=compile_s,
                baseline_name=f"python loop over jitted single point, {jnp.dtype(dtype).name} "
                "(same run, best of 3, per point x n)",
                baseline_s=loop_per_point * n,
                extra={"valid_points": valid, "loop_points_timed": n_loop},
            )
        )
    return rows
