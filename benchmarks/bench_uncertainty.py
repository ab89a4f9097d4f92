"""Uncertainty sweeps: trim + linear model + eigenvalues of the physics model over a batch of
vehicles (docs/analysis.md, "Uncertainty sweeps").

Each row runs in a fresh process with the persistent compilation cache and the program store
off, so its time is a first call as a new user meets it (trace, lower, compile and run):

- ``sweep_jit_vmap_200``: the program a user writes -- ``jax.jit(jax.vmap(f))`` of
  ``PhysicsModel(v)``, ``trim``, ``linearize`` and ``jnp.linalg.eigvals`` over 200 vehicles
  (x_cg +-1 %, m +-5 %, beam.ei +-10 %), one call. Also the number of batched LAPACK calls in
  its compiled program and whether they are ordered (``lapack_calls_ordered``): unordered ones
  can deadlock jaxlib 0.10.2's CPU pool (docs/performance.md).
- ``sweep_api_200``: ``vehicle_sweep`` of the same 200 vehicles (chunks of 64: trim, modes
  classified in JAX), first call.
- ``cli_uncertainty_1000_cold``: ``jaxhsv uncertainty --samples 1000`` with three ``--vary``
  and ``JAXHSV_CACHE_DIR=off``, wall time end to end.

Targets: the API's first call <= 15 s and <= 1.5 GB peak RSS; the cold CLI run <= 60 s. The
rows record the 1-minute load average (``load_avg_1min``): on a shared machine the compile time
grows with it.
"""

import json
import os
import subprocess
import sys
import time


VARY = {"x_cg": 1.0, "m": 5.0, "beam.ei": 10.0}
TARGETS = {"sweep_api_200": (15.0, 1536.0), "cli_uncertainty_1000_cold": (60.0, None)}


def _peak_rss():
    """(VmHWM of this process [MB], resource.getrusage ru_maxrss [MB])."""
    import resource

    hwm = None
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    hwm = float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return hwm, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(name, n=200):
    import jaxhsv  # noqa: I001  (first: its XLA flags before the backend starts)
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    from jaxhsv.analysis import sample_vehicles, vehicle_sweep
    from jaxhsv.vehicle import calibrated_vehicle

    smp = sample_vehicles(calibrated_vehicle(), VARY, n, seed=0)
    extra = {}
    t0 = time.perf_counter()
    if name == "sweep_jit_vmap_200":
        from jaxhsv.analysis._sweep import lapack_calls_ordered

        def one(v):
            m = jaxhsv.PhysicsModel(v)
            r = jaxhsv.trim(m, mach=8.0, altitude=85000.0)
            ss = jaxhsv.linearize(m, r)
            return r.result, r.alpha, jnp.linalg.eigvals(ss.A)

        f = jax.jit(jax.vmap(one))
        compiled = f.lower(smp.vehicles).compile()
        res, alpha, lam = jax.block_until_ready(compiled(smp.vehicles))
        first = time.perf_counter() - t0
        t1 = time.perf_counter()
        jax.block_until_ready(compiled(smp.vehicles))
        extra["run_s"] = time.perf_counter() - t1
        n_calls, ordered = lapack_calls_ordered(compiled.as_text())
        extra.update(batched_lapack_calls=n_calls, lapack_calls_ordered=ordered,
                     n_converged=int(np.sum(np.asarray(res) == 0)))
    else:
        out = vehicle_sweep(smp.vehicles, mach=8.0, altitude=85000.0, progress=False)
        first = time.perf_counter() - t0
        t1 = time.perf_counter()
        vehicle_sweep(smp.vehicles, mach=8.0, altitude=85000.0, progress=False)
        extra["run_s"] = time.perf_counter() - t1
        extra.update(n_converged=out.n_converged, batched_lapack_calls=1,
                     lapack_calls_ordered=True)
    hwm, maxrss = _peak_rss()
    return {"name": name, "n": n, "first_call_s": first, "peak_rss_mb": hwm,
            "ru_maxrss_mb": maxrss, **extra}


def _cli_cold():
    import tempfile

    from benchmarks.bench_compile import _timed

    exe = os.path.join(os.path.dirname(sys.executable), "jaxhsv")
    cli = [exe] if os.path.exists(exe) else [sys.executable, "-m", "jaxhsv"]
    args = ["uncertainty", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000",
            "--samples", "1000", "--json", "--quiet"]
    for k, v in VARY.items():
        args += ["--vary", f"{k}={v:g}"]
    env = dict(os.environ, JAXHSV_CACHE_DIR="off")
    env.pop("XLA_FLAGS", None)
    with tempfile.TemporaryDirectory(prefix="jaxhsv_bench_unc_") as tmp:
        wall, rss = _timed(cli + args + ["--out", os.path.join(tmp, "u.npz")], env, tmp)
    return {"name": "cli_uncertainty_1000_cold", "n": 1000, "first_call_s": wall,
            "peak_rss_mb": rss}


def run(quick: bool = False):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, JAX_ENABLE_X64="1", JAXHSV_CACHE_DIR="off")
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    env.pop("XLA_FLAGS", None)
    rows = []
    names = ("sweep_api_200",) if quick else ("sweep_jit_vmap_200", "sweep_api_200")
    for name in names:
        load = os.getloadavg()[0]
        try:
            # A deadlocked pool idles forever: give the child a deadline.
            p = subprocess.run([sys.executable, "-m", "benchmarks.bench_uncertainty", "--child",
                                name], capture_output=True, text=True, env=env, cwd=root,
                               timeout=600)
        except subprocess.TimeoutExpired:
            rows.append({"name": name, "error": "no result after 600 s (hung?)",
                         "load_avg_1min": load})
            continue
        if p.returncode != 0:
            rows.append({"name": name, "error": p.stderr.strip().splitlines()[-1:],
                         "load_avg_1min": load})
            continue
        row = json.loads(p.stdout.strip().splitlines()[-1])
        row["load_avg_1min"] = load
        rows.append(row)
    if not quick:
        load = os.getloadavg()[0]
        row = _cli_cold()
        row["load_avg_1min"] = load
        rows.append(row)
    for r in rows:
        t = TARGETS.get(r["name"])
        if t and "error" not in r:
            r["target"] = f"first call <= {t[0]} s" + (f", rss <= {t[1]:.0f} MB" if t[1] else "")
            r["meets_target"] = bool(r["first_call_s"] <= t[0]
                                     and (t[1] is None or r["peak_rss_mb"] <= t[1]))
        r["run_s"] = r.get("run_s", r.get("first_call_s", 0.0))
        print(f"  {r['name']:28s} " + ("ERROR " + str(r["error"]) if "error" in r else
              f"first call {r['first_call_s']:6.2f} s  rss {r['peak_rss_mb']:6.0f} MB  "
              f"load {r['load_avg_1min']:.2f}  {r.get('target', '')}"), flush=True)
    return rows


if __name__ == "__main__":
    from benchmarks._harness import child_main

    child_main(child, run)
