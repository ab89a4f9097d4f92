"""Compile budgets of the programs researchers compose with the public API.

Each row runs in a *fresh process* with the persistent compilation cache off, and measures the
first call as a user meets it (trace, lower, XLA compile, first run; jaxpr equations and
StableHLO lines; peak RSS):

- ``composed_value``: ``jax.jit(f)`` with f(x_cg) = max Re eig(linearize(m, trim(m, ...)).A)
  for the physics model built from the calibrated vehicle with that x_cg (Table 7 condition),
  exactly as a user writes it (XLA's default compile options);
- ``composed_jacfwd`` / ``composed_grad``: ``jax.jit(jax.jacfwd(f))`` / ``jax.jit(jax.grad(f))``;
- ``*_fast``: the same with ``compiler_options=jaxhsv.fast_compile_options()`` (docs/analysis.md);
- ``cli_sensitivity_cold`` / ``_warm``: ``jaxhsv sensitivity`` with three parameters, with an
  empty and then a warm cache (whole command, wall time).

The budgets (``TARGETS``) are the project's for these programs. The baseline of the composed
programs is the code before the trim carried its own linearisation; docs/performance.md names
it. Run: ``python -m benchmarks.run --only research`` or ``python -m benchmarks.bench_research
[--programs NAME ...]``.
"""

import json
import os
import subprocess
import sys


PROGRAMS = ("composed_value", "composed_value_fast", "composed_jacfwd", "composed_jacfwd_fast",
            "composed_grad")

#: Budgets: first call [s] and peak RSS [MB].
TARGETS = {
    "composed_value": (8.0, 1536.0), "composed_value_fast": (8.0, 1536.0),
    "composed_jacfwd": (15.0, 1536.0), "composed_jacfwd_fast": (15.0, 1536.0),
    "composed_grad": (15.0, 1536.0),
    "cli_sensitivity_cold": (20.0, None), "cli_sensitivity_warm": (5.0, None),
}


def _program(name):
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import jaxhsv
    from jaxhsv import PhysicsModel, calibrated_vehicle, linearize, trim

    veh0 = calibrated_vehicle()

    def f(x_cg):
        m = PhysicsModel(eqx.tree_at(lambda v: v.x_cg, veh0, x_cg))
        tr = trim(m, mach=8.0, altitude=85000.0)
        return jnp.max(jnp.linalg.eigvals(linearize(m, tr).A).real)

    base = name.removesuffix("_fast").removeprefix("composed_")
    g = {"value": f, "jacfwd": jax.jacfwd(f), "grad": jax.grad(f)}[base]
    kw = {"compiler_options": jaxhsv.fast_compile_options()} if name.endswith("_fast") else {}
    return jax.jit(g, **kw), (jnp.asarray(float(veh0.x_cg)),)


def child(name):
    import jax

    from benchmarks.bench_compile import _count_eqns, _peak_rss_mb, staged

    jax.config.update("jax_enable_x64", True)
    import resource

    fn, args = _program(name)
    st = staged(fn, args, 3)
    traced, lowered, best, value = st["traced"], st["lowered"], st["run_s"], st["value"]
    t0, t1, t2, t3, t4 = st["t"]
    return {"name": name, "jaxpr_eqns": _count_eqns(traced.jaxpr.jaxpr),
            "stablehlo_lines": len(lowered.as_text().splitlines()),
            "trace_s": t1 - t0, "lower_s": t2 - t1, "compile_s": t3 - t2,
            "first_call_s": t4 - t0, "run_s": best, "value": float(value),
            "peak_rss_mb": _peak_rss_mb(resource)}


def _cli_rows():
    import shutil
    import tempfile

    from benchmarks.bench_compile import _timed

    exe = os.path.join(os.path.dirname(sys.executable), "jaxhsv")
    cli = [exe] if os.path.exists(exe) else [sys.executable, "-m", "jaxhsv"]
    cmd = cli + ["sensitivity", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000",
                 "--wrt", "x_cg", "--wrt", "m", "--wrt", "c_e", "--json"]
    tmp = tempfile.mkdtemp(prefix="jaxhsv_bench_sens_")
    rows = []
    try:
        env = dict(os.environ, JAXHSV_CACHE_DIR=os.path.join(tmp, "cache"))
        env.pop("XLA_FLAGS", None)
        for kind in ("cold", "warm"):
            wall, rss = _timed(cmd, env, tmp)
            rows.append({"name": f"cli_sensitivity_{kind}", "first_call_s": wall,
                         "peak_rss_mb": rss})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return rows


def _judge(row):
    t, m = TARGETS.get(row["name"], (None, None))
    row["target"] = ((f"first call <= {t} s" if t else "")
                     + (f", rss <= {m:.0f} MB" if m else ""))
    row["meets_target"] = bool((t is None or row["first_call_s"] <= t)
                               and (m is None or row["peak_rss_mb"] <= m))
    row["load_avg_1min"] = os.getloadavg()[0]
    return row


def run(quick: bool = False, programs=None):
    names = ("composed_value_fast",) if quick else PROGRAMS
    if programs:
        names = tuple(n for n in PROGRAMS if n in programs)
    env = dict(os.environ, JAX_ENABLE_X64="1", JAXHSV_CACHE_DIR="off")
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    env.pop("XLA_FLAGS", None)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rows = []
    for name in names:
        p = subprocess.run([sys.executable, "-m", "benchmarks.bench_research", "--child", name],
                           capture_output=True, text=True, env=env, cwd=root)
        if p.returncode != 0:
            rows.append({"name": name, "error": p.stderr.strip().splitlines()[-1:]})
            continue
        row = _judge(json.loads(p.stdout.strip().splitlines()[-1]))
        rows.append(row)
        print(f"  {name:22s} eqns {row['jaxpr_eqns']:6d}  hlo {row['stablehlo_lines']:7d}  "
              f"trace {row['trace_s']:.2f}  lower {row['lower_s']:.2f}  compile "
              f"{row['compile_s']:.2f}  first call {row['first_call_s']:.2f} s  run "
              f"{row['run_s'] * 1e3:.2f} ms  rss {row['peak_rss_mb']:.0f} MB  "
              f"{'met' if row['meets_target'] else 'MISSED'}", flush=True)
    if not quick and not programs:
        for row in _cli_rows():
            rows.append(_judge(row))
            print(f"  {row['name']:22s} wall {row['first_call_s']:.2f} s  rss "
                  f"{row['peak_rss_mb']:.0f} MB  {'met' if row['meets_target'] else 'MISSED'}",
                  flush=True)
    return rows


if __name__ == "__main__":
    from benchmarks._harness import child_main

    child_main(child, run)
