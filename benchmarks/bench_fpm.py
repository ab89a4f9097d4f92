"""Physics-based model throughput: all effects on, random Table 1 points, f64 and f32.

Reports compile time apart from run time, points/s, the ratio against a Python loop over the
jitted single-point function (a few hundred calls timed and scaled to the batch; best of the
same number of passes after a warm-up as the batched side), XLA's FLOP
count per point and the achieved fraction of this machine's measured peak (a large f64/f32
matmul timed in the same run). Targets: the single ``jit(vmap)`` rows >= 1e5 points/s in f64 on
2 cores and compile <= 10 s, the chunked f64 rows >= 3e5 points/s; each row carries
``meets_target`` (f32 rows: the compile part only). The throughput target of the model is
>= 3e5 points/s and <= 20 kFLOP per point (f64); ``meets_throughput_target`` says whether both
hold.

Two ways to batch, both timed: ``fpm_<dtype>_n<N>`` is one ``jit(vmap(forces))`` program over
10^5-point arrays (the 10^6 batch as ten such calls), ``fpm_chunked_<dtype>_n<N>`` is
``jit(jaxhsv.chunked_vmap(forces))`` over the whole batch (the same vmap in chunks of
``chunked_vmap``'s default size inside one program; jaxhsv._compile.batch explains why it is faster).
"""

import time

import numpy as np

from benchmarks import _harness


def _points(n, dtype, seed=0):
    from jaxhsv.units import DEG

    rng = np.random.default_rng(seed)
    lo = np.array([7500, 80000, -5 * DEG, 0, -0.3, -0.03, -0.003, -3, -0.3, -0.03, -10 * DEG,
                   0.05])
    hi = np.array([11000, 95000, 5 * DEG, 0, 0.4, 0.04, 0.004, 4, 0.4, 0.04, 10 * DEG, 0.6])
    return (lo + (hi - lo) * rng.random((n, 12))).astype(dtype)


def _peak_flops(dtype, n=2048):
    import jax
    import jax.numpy as jnp

    a = jnp.ones((n, n), dtype)
    f = jax.jit(lambda x: x @ x)
    _harness.block(f(a))
    t = _harness.time_call(f, a, repeat=3)
    return 2.0 * n**3 / t


def _flops(compiled):
    """(flops, transcendentals) of XLA's cost analysis (a while loop's body counted once)."""
    try:
        ca = compiled.cost_analysis()
        if isinstance(ca, (list, tuple)):
            ca = ca[0]
        return (float(ca.get("flops", float("nan"))),
                float(ca.get("transcendentals", float("nan"))))
    except Exception:  # pragma: no cover - cost analysis not available on every backend
        return float("nan"), float("nan")


def run(quick: bool = False):
    import jax
    import jax.numpy as jnp

    from jaxhsv import chunked_vmap
    from jaxhsv._compile.batch import DEFAULT_CHUNK
    from jaxhsv._contracts.results import INVALID
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.vehicle import literature_vehicle

    model = PhysicsModel(literature_vehicle())

    def one(m, x):
        f = m.forces(x[0], x[1], x[2], x[3], x[4:7], x[7:10], x[10], x[11])
        return jnp.concatenate([jnp.stack([f.L, f.D, f.T, f.M]), f.N]), f.regime

    batched = jax.jit(jax.vmap(one, in_axes=(None, 0)))
    single = jax.jit(one)
    rows = []
    sizes = [1000] if quick else [100_000, 1_000_000]
    chunk = 100_000
    for dtype in (np.float64, np.float32):
        mdl = jax.tree_util.tree_map(
            lambda a, dt=dtype: a.astype(dt) if isinstance(a, jax.Array) and jnp.issubdtype(
                a.dtype, jnp.floating) else a, model)
        peak = _peak_flops(dtype)
        nb = min(chunk, sizes[0])
        xb = jnp.asarray(_points(nb, dtype))
        t0 = time.perf_counter()
        comp = batched.lower(mdl, xb).compile()
        c_s = time.perf_counter() - t0
        flops_chunk, transc_chunk = _flops(comp)
        # Python loop baseline over the jitted single-point function
        t0 = time.perf_counter()
        c1 = single.lower(mdl, xb[0]).compile()
        c1_s = time.perf_counter() - t0
        nloop = 50 if quick else 300
        repeat = 3 if quick else 2  # passes on both sides (the 1e6 batch takes ~1 min a pass)
        per_call = _harness.time_loop(c1, [(mdl, xb[i % nb]) for i in range(nloop)],
                                      repeat=repeat)
        for n in sizes:
            xs = jnp.asarray(_points(n, dtype, seed=1))
            nchunks = max(1, n // nb)

            def run_all(xs=xs, nchunks=nchunks, comp=comp, mdl=mdl, nb=nb):
                out = None
                for k in range(nchunks):
                    out = comp(mdl, xs[k * nb:(k + 1) * nb])
                return out

            _harness.block(run_all())
            t = _harness.time_call(run_all, repeat=repeat)
            valid = int(np.sum((np.asarray(comp(mdl, xs[:nb])[1]) & int(INVALID)) == 0))
            if dtype == np.float64:
                target, met = ">=1e5 pts/s f64, compile<=10 s", n / t >= 1e5 and c_s <= 10.0
            else:
                target, met = "compile<=10 s", c_s <= 10.0
            fpp = flops_chunk / nb
            meets_tp = bool(dtype == np.float64 and n / t >= 3e5 and fpp <= 2e4)
            rows.append(_harness.record(
                f"fpm_{np.dtype(dtype).name}_n{n}", n=n, run_s=t, compile_s=c_s,
                baseline_name=f"python loop of jitted single point ({nloop} calls, best of "
                f"{repeat}, scaled)",
                baseline_s=per_call * n, target=target, meets_target=met,
                extra={"dtype": np.dtype(dtype).name, "chunk": nb,
                       "single_compile_s": c1_s, "single_call_s": per_call,
                       "flops_per_point": fpp,
                       "transcendentals_per_point": transc_chunk / nb,
                       "achieved_flops_per_s": fpp * n / t,
                       "peak_matmul_flops_per_s": peak,
                       "fraction_of_peak": fpp * n / t / peak,
                       "valid_in_first_chunk": valid, "meets_throughput_target": meets_tp}))
            # the same batch through chunked_vmap: one program for the whole batch
            t0 = time.perf_counter()
            comp_c = jax.jit(chunked_vmap(one, (None, 0))).lower(mdl, xs).compile()
            cc_s = time.perf_counter() - t0
            _harness.block(comp_c(mdl, xs))
            tc = _harness.time_call(lambda comp_c=comp_c, xs=xs, mdl=mdl: comp_c(mdl, xs),
                                    repeat=repeat)
            ref = comp(mdl, xs[:nb])[0]
            got = comp_c(mdl, xs)[0][:nb]
            scale = np.nanmax(np.abs(np.asarray(ref)), axis=0)
            diff = float(np.nanmax(np.abs(np.asarray(got) - np.asarray(ref)) / scale))
            meets_tp = bool(dtype == np.float64 and n / tc >= 3e5 and fpp <= 2e4)
            rows.append(_harness.record(
                f"fpm_chunked_{np.dtype(dtype).name}_n{n}", n=n, run_s=tc, compile_s=cc_s,
                baseline_name=f"one jit(vmap) per {nb} points (the row above, same run)",
                baseline_s=t, target=">=3e5 pts/s f64, <=20 kFLOP/point" if dtype == np.float64
                else "compile<=10 s", meets_target=meets_tp if dtype == np.float64
                else cc_s <= 10.0,
                extra={"dtype": np.dtype(dtype).name, "chunk_size": DEFAULT_CHUNK,
                       "flops_per_point": fpp, "achieved_flops_per_s": fpp * n / tc,
                       "peak_matmul_flops_per_s": peak,
                       "fraction_of_peak": fpp * n / tc / peak,
                       "max_diff_to_vmap_over_column_scale": diff,
                       "meets_throughput_target": meets_tp}))
    return rows


if __name__ == "__main__":
    import jax

    jax.config.update("jax_enable_x64", True)
    rows = run(quick=True)
    _harness.print_table(rows)
