"""Benchmarks of database generation (with writing) and of fitting, optax versus exact.

Rows:
- ``database_<model>_<N>``: ``generate_to_file`` of N Table 1 samples (scrambled Halton,
  chunks of 8192, each written to disk, assembled, checksummed), in a fresh subprocess so that
  ``peak_rss_mb`` (``resource.getrusage``) is this run's alone. Models: the paper curve-fit COM
  for 10^5 and 10^6 samples (to show memory flat in N), and the physics-based model (FPM) on
  fewer samples (it is ~1000x more expensive per point; samples/s is the number to compare).
  Baseline: the same model evaluated point by point with a jitted single-point function (a
  Python loop, all of L, D, T, M, N per point), extrapolated to N. It writes nothing, so these
  rows are labelled ``same_work: false``. Both sides are best of ``repeat`` (3) after a warm-up:
  the generation is run ``repeat`` times in the child (``compile_s`` from the first run,
  ``run_s`` the best), the loop with ``_harness.time_loop``.
- ``fit_optax_<N>`` / ``fit_lstsq_<N>``: all seven forces of eq. 30 fitted on the 10^6-sample
  database; optax (Adam then L-BFGS on the residuals, cross-check off) vs the exact solve;
  ``max_rel_diff`` their agreement. Times are of a second call (compile excluded; reported
  apart).

``--quick`` shrinks N to 2e4 (COM) and 512 (FPM).
"""

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks import _harness


_CHILD = r"""
import os, sys, json, time, resource
os.environ.setdefault("JAX_ENABLE_X64", "1")
import jax
jax.config.update("jax_enable_x64", True)
sys.path.insert(0, {root!r})
import numpy as np
from jaxhsv.data import generate_to_file, table1
from jaxhsv.cli._database import make_model
model = make_model({model!r})
design = table1(seed=0)
from benchmarks import _harness
reps = [generate_to_file(model, design, {n}, out={out!r}, chunk_size={chunk}, progress=False)
        for _ in range({repeat})]
rep = reps[0]  # compile time of the first run; run time: best of the runs
run_s = min(r.run_s for r in reps)
# baseline: one point at a time through a jitted single-point function (every force output)
import jax.numpy as jnp
p = design.points({n_base})
z = lambda i, pre: jnp.asarray([p[pre + "1"][i], p[pre + "2"][i], p[pre + "3"][i]])[: model.n_modes]
def _all(V, h, a, e, ed, de, ph):
    F = model.forces(V, h, a, 0.0, e, ed, de, ph)
    return F.L, F.D, F.T, F.M, F.N
f = jax.jit(_all)
items = [(p["V"][i], p["h"][i], p["alpha"][i], z(i, "eta"), z(i, "eta_dot"), p["delta_e"][i],
          p["phi"][i]) for i in range({n_base})]
base = _harness.time_loop(f, items, repeat={repeat})
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps(dict(compile_s=rep.compile_s, run_s=run_s, n_invalid=rep.n_invalid,
                      n_devices=rep.n_devices, peak_rss_mb=rss, base_per_sample_s=base,
                      file_mb=os.path.getsize({out!r}) / 2**20)))
"""


def _gen_row(model, n, tmp, chunk=8192, n_base=200, repeat=3):
    out = os.path.join(tmp, f"db_{model}_{n}.npz")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    code = _CHILD.format(root=root, model=model, n=n, out=out, chunk=chunk, n_base=n_base,
                         repeat=repeat)
    env = dict(os.environ, JAX_ENABLE_X64="1")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if p.returncode != 0:
        return None, _harness.record(
            f"database_{model}_{n}", n=n, run_s=float("nan"), extra={"error": p.stderr[-500:]}
        )
    r = json.loads(p.stdout.strip().splitlines()[-1])
    row = _harness.record(
        f"database_{model}_{n}",
        n=n,
        run_s=r["run_s"],
        compile_s=r["compile_s"],
        baseline_name=f"jitted single-point Python loop, all forces (best of {repeat}, extrapolated); "
        "evaluation only: no chunk files, no assembly, no checksum",
        baseline_s=r["base_per_sample_s"] * n,
        same_work=False,
        extra={
            "model": model,
            "peak_rss_mb": r["peak_rss_mb"],
            "n_invalid": r["n_invalid"],
            "n_devices": r["n_devices"],
            "file_mb": r["file_mb"],
            "includes": "evaluation + chunk files + final assembly with SHA-256",
            "repeat": repeat,
        },
    )
    return out, row


def _fit_rows(path, n):
    import jax

    from jaxhsv.data import load_database
    from jaxhsv.fitting import fit

    db = load_database(path)
    rows = []
    res = {}
    for method in ("lstsq", "optax"):
        t0 = time.perf_counter()
        fit(db, method=method, cross_check=False)
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        cs = fit(db, method=method, cross_check=False)
        jax.block_until_ready(cs.values)
        run = time.perf_counter() - t0
        res[method] = (cs, run, first)
    per_force = {}
    for f in res["lstsq"][0].forces:
        a = np.asarray(res["optax"][0].values_of(f))
        b = np.asarray(res["lstsq"][0].values_of(f))
        per_force[f] = float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
    vals = np.asarray(list(per_force.values()))
    diff = float(np.max(vals)) if np.all(np.isfinite(vals)) else float("nan")
    iters = {f: res["optax"][0].stats[f]["optax"]["iterations"] for f in res["optax"][0].forces}
    for method in ("optax", "lstsq"):
        cs, run, first = res[method]
        extra = {
            "forces": len(cs.forces),
            "max_rel_diff_optax_vs_lstsq": diff,
            "rel_diff_per_force": per_force,
            "first_call_s": first,
        }
        if method == "optax":
            extra["lbfgs_iterations"] = iters
            extra["converged"] = all(cs.stats[f]["optax"]["converged"] for f in cs.forces)
        rows.append(
            _harness.record(
                f"fit_{method}_{n}",
                n=n,
                run_s=run,
                compile_s=max(first - run, 0.0),
                baseline_name=None if method == "lstsq" else "fit_lstsq (exact)",
                baseline_s=None if method == "lstsq" else res["lstsq"][1],
                extra=extra,
            )
        )
    return rows


def run(quick: bool = False) -> list:
    n_com = [20_000] if quick else [100_000, 1_000_000]
    n_fpm = 512 if quick else 20_000
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        last = None
        for n in n_com:
            path, row = _gen_row("paper-com", n, tmp)
            rows.append(row)
            last = (path, n) if path else last
        _, row = _gen_row("fpm", n_fpm, tmp, chunk=2048, n_base=20)
        rows.append(row)
        if last:
            rows += _fit_rows(*last)
    return rows


if __name__ == "__main__":
    os.environ.setdefault("JAX_ENABLE_X64", "1")
    import jax

    jax.config.update("jax_enable_x64", True)
    rows = run(quick="--quick" in sys.argv)
    _harness.print_table(rows)
    for r in rows:
        print(json.dumps({k: r[k] for k in r if k not in ("name",)} | {"name": r["name"]}))
