"""Benchmark: the quasi-1-D scramjet (jaxhsv.propulsion.scramjet_engine) on many points.

Random flight conditions around the Mach 8, 85,000 ft trim (M 6-10, delta_fb -2..12 deg,
phi 0..0.8, T/p fixed at 85 kft), vmapped and jitted; compile time apart from run time;
float64 and float32; the ratio against a Python loop over the jitted single-point call
measured in the same run (per point, on a subset).
"""

import math
import time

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

    # baseline: Python loop over the jitted single-point function (compiled beforehand)
    single = jax.jit(one)
    M, d, phi = _points(n_loop, seed=1)
    _harness.block(single(M[0], d[0], phi[0]))
    t0 = time.perf_counter()
    for i in range(n_loop):
        _harness.block(single(M[i], d[i], phi[i]))
    loop_per_point = (time.perf_counter() - t0) / n_loop

    for dtype in (jnp.float64, jnp.float32):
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
                baseline_name="python loop over jitted single point (same run, per point x n)",
                baseline_s=loop_per_point * n,
                extra={"valid_points": valid, "loop_points_timed": n_loop},
            )
        )
    return rows
