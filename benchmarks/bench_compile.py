"""Compile budget of every public program (STYLE "Compile budget").

For each program -- the physics-model forces at one point, their Jacobian (``jax.jacfwd`` and the
library's column loop), the trim, the linearisation, one rollout step, a 200-step rollout and
its gradient, a database chunk -- this measures in a *fresh process* with the persistent
compilation cache off:

- jaxpr equations (counted recursively through sub-jaxprs) and StableHLO lines,
- trace, lower and XLA compile seconds (``jax.jit(f).trace(...).lower().compile()``),
- the run time (best of N after a warm-up call) and the process's peak RSS.

Then whole commands as a user runs them (`run_end_to_end`): ``jaxhsv trim`` and ``jaxhsv
linearize`` at Table 7 with an empty and a warm persistent cache, the README's twelve-line example
and ``jaxhsv reproduce --quick`` with an empty cache: wall time and peak RSS, against the project's
targets (`E2E_TARGETS`).

Run: ``python -m benchmarks.run --only compile`` (or ``python -m benchmarks.bench_compile``;
``python -m benchmarks.bench_compile --programs rollout_200 rollout_200_grad`` for some programs
only, printed, not saved).
Each program is a separate child process (``--child NAME``) so its peak RSS and its cold compile
are its own. The point programs (`POINT`) are compiled with the options the library gives them
(``jaxhsv._compile.xla.point_options``: LLVM O0 on CPU). Three pairs do the same work two ways in the same
run: ``jacfwd_forces`` (``jax.jacfwd``) and ``jac_columns_forces`` (the library's
``jaxhsv._compile.ad.jacfwd_columns``); ``forces`` / ``forces_o2`` and ``linearize`` / ``linearize_o2``
(the point options against XLA's defaults). Current results: docs/performance.md, generated
from ``benchmarks/results/compile.json`` by ``python -m benchmarks.docs``.
"""

import json
import os
import subprocess
import sys
import time


PROGRAMS = ("forces", "forces_o2", "jacfwd_forces", "jac_columns_forces", "trim", "linearize",
            "linearize_o2", "simulate_step", "rollout_200", "rollout_200_grad",
            "rollout_200_grad_fast", "database_chunk")

#: The point programs (one flight condition) that the library compiles with
#: ``jaxhsv._compile.xla.point_options`` (LLVM O0 on CPU); ``*_o2`` are the same programs at XLA's default
#: options, the same-run baseline of that choice.
POINT = ("forces", "jacfwd_forces", "jac_columns_forces", "trim", "linearize")

#: Compile budgets (seconds of XLA compile; None = no target for that program).
COMPILE_TARGETS = {"forces": 2.0, "jacfwd_forces": 4.0, "jac_columns_forces": 4.0,
                   "rollout_200_grad": 10.0}
GRAD_RATIO_TARGET = 5.0  # the rollout gradient's run time over the forward's, at most


def _count_eqns(jaxpr):
    from jax.extend.core import jaxprs_in_params

    n = 0
    for eqn in jaxpr.eqns:
        n += 1
        for sub in jaxprs_in_params(eqn.params):
            n += _count_eqns(sub)
    return n


def _programs(name):
    """(jitted function, args, n points per call) for a program name."""
    import jax
    import jax.numpy as jnp

    from jaxhsv.analysis import trim
    from jaxhsv.analysis._trim import TrimBounds, _make_solver, _trim_core, default_tol
    from jaxhsv.dynamics import eom_jacobian, simulate
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.vehicle import calibrated_vehicle

    model = PhysicsModel(calibrated_vehicle())
    z3 = jnp.zeros(3)
    pt = (jnp.float64(7847.64), jnp.float64(85000.0), jnp.float64(0.01), jnp.float64(0.0),
          z3 + 0.01, z3 + 0.01, jnp.float64(0.14), jnp.float64(0.52))

    def forces(V, h, a, Q, e, ed, d, p):
        f = model.forces(V, h, a, Q, e, ed, d, p)
        return f.L, f.D, f.T, f.M, f.N, f.regime

    if name in ("forces", "forces_o2"):
        return _jit(forces, name), pt, 1
    if name in ("jacfwd_forces", "jac_columns_forces"):
        # the same Jacobian two ways: jax.jacfwd (vmapped tangents) and the library's
        # jaxhsv._compile.ad.jacfwd_columns (one column per lax.map iteration), which the trim and
        # linearize kernel uses
        from jaxhsv._compile.ad import jacfwd_columns

        jac = jax.jacfwd if name == "jacfwd_forces" else lambda g: lambda z: jacfwd_columns(g, z)

        def jf(V, h, a, Q, e, ed, d, p):
            z = jnp.concatenate([jnp.stack([V, a, Q, d, p]), e, ed])

            def g(z):
                f = model.forces(z[0], h, z[1], z[2], z[5:8], z[8:11], z[3], z[4])
                return jnp.concatenate([jnp.stack([f.L, f.D, f.T, f.M]), f.N])
            return jac(g)(z)
        return _jit(jf, name), pt, 1
    if name == "trim":
        lo, hi = TrimBounds().arrays()
        V = jnp.float64(7847.64)
        h = jnp.float64(85000.0)
        g = jnp.full((6,), jnp.nan)
        return _arrays_jit(lambda m, V, h, g: _trim_core.__wrapped__(
            m, V, h, g, lo, hi, _make_solver(None), 100, default_tol(jnp.float64)),
            (model, V, h, g), name)
    tr = trim(model, mach=8.0, altitude=85000.0)
    x0, u0 = tr.x, tr.u
    if name in ("linearize", "linearize_o2"):
        return _arrays_jit(eom_jacobian, (model, x0, u0), name)
    if name in ("simulate_step", "rollout_200", "rollout_200_grad", "rollout_200_grad_fast"):
        n_steps = 1 if name == "simulate_step" else 200

        def roll(de):
            r = simulate(model, x0, 0.01 * n_steps, dt=0.01,
                         inputs=u0 + jnp.stack([de, jnp.zeros_like(de)]))
            return r.xs
        if name in ("rollout_200_grad", "rollout_200_grad_fast"):
            # _fast: as a user would jit it with jaxhsv.fast_compile_options() (README)
            import jaxhsv

            loss = lambda de: jnp.sum(roll(de)[-1, :5] ** 2)
            kw = ({"compiler_options": jaxhsv.fast_compile_options()}
                  if name.endswith("_fast") else {})
            return jax.jit(jax.grad(loss), **kw), (jnp.float64(0.001),), 1
        return jax.jit(roll), (jnp.float64(0.001),), 1
    if name == "database_chunk":
        from jaxhsv.data import design as dsg
        from jaxhsv.data.generate import _setup

        design = dsg.table1(method="halton", seed=0)
        n = 4096
        _, _, _, runner = _setup(model, design, n, n, None, None, None, None)
        pts = design.points(n, 0, n)
        x = jax.device_put(runner._design_arrays(pts, n), runner.batch)
        return runner._jit, (runner.params, x), n
    raise ValueError(name)


def staged(fn, args, repeat):
    """Trace, lower, compile and run the jitted ``fn`` on ``args`` stage by stage: the stages'
    objects, their start/end times ``t`` (trace start, lower start, compile start, first run
    start, first run end), the first call's result and the best of ``repeat`` later runs."""
    import jax

    t = [time.perf_counter()]
    traced = fn.trace(*args)
    t.append(time.perf_counter())
    lowered = traced.lower()
    t.append(time.perf_counter())
    compiled = lowered.compile()
    t.append(time.perf_counter())
    value = jax.block_until_ready(compiled(*args))
    t.append(time.perf_counter())
    best = float("inf")
    for _ in range(repeat):
        s = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        best = min(best, time.perf_counter() - s)
    return {"traced": traced, "lowered": lowered, "compiled": compiled, "t": t,
            "value": value, "run_s": best}


def child(name, repeat=5):
    import resource

    import jax

    jax.config.update("jax_enable_x64", True)
    fn, args, npts = _programs(name)
    st = staged(fn, args, repeat)
    traced, lowered, compiled, best = st["traced"], st["lowered"], st["compiled"], st["run_s"]
    t0, t1, t2, t3 = st["t"][:4]
    extra = {}
    if name in ("rollout_200_grad", "rollout_200_grad_fast"):
        extra = _ratio_to_forward(compiled, args)
    cost = compiled.cost_analysis()
    if isinstance(cost, list):
        cost = cost[0] if cost else {}
    flops = float(cost.get("flops", float("nan"))) if cost else float("nan")
    return {
        "name": name,
        "jaxpr_eqns": _count_eqns(traced.jaxpr.jaxpr),
        "stablehlo_lines": len(lowered.as_text().splitlines()),
        "trace_s": t1 - t0,
        "lower_s": t2 - t1,
        "compile_s": t3 - t2,
        "run_s": best,
        "n": npts,
        "flops_per_call": flops,
        "peak_rss_mb": _peak_rss_mb(resource),
        **extra,
    }


def _ratio_to_forward(grad, args, repeat=15):
    """The gradient's run time over the forward rollout's, both compiled in this process and
    timed alternately (best of ``repeat`` each; medians too). Two processes can land in
    different speed phases of a 2-core XLA runtime: with the default thunk scheduler the same
    rollout can run 1.5x slower in one process than in another (docs/performance.md, "Notes:
    threads"), so a ratio of two processes' best times can mix a fast forward with a slow
    gradient."""
    import statistics

    import jax

    fwd, fargs, _ = _programs("rollout_200")
    fwd = fwd.lower(*fargs).compile()
    jax.block_until_ready(fwd(*fargs))
    tf, tg = [], []
    for _ in range(repeat):
        s = time.perf_counter()
        jax.block_until_ready(fwd(*fargs))
        tf.append(time.perf_counter() - s)
        s = time.perf_counter()
        jax.block_until_ready(grad(*args))
        tg.append(time.perf_counter() - s)
    return {"forward_run_s": min(tf), "grad_run_s_alternating": min(tg),
            "ratio_to_forward": min(tg) / min(tf),
            "ratio_to_forward_median": statistics.median(tg) / statistics.median(tf)}


def _peak_rss_mb(resource):
    """This process's peak RSS. VmHWM belongs to the process image since exec; ru_maxrss
    would include the parent's size at fork (Linux keeps it across exec)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _jit(f, name):
    """``jax.jit(f)`` with the compiler options the library gives this program: a point
    program's (``jaxhsv._compile.xla.point_options``) for the names in `POINT`, XLA's defaults else."""
    import jax

    from jaxhsv._compile.xla import point_jit_kwargs

    return jax.jit(f, **(point_jit_kwargs() if name in POINT else {}))


def _arrays_jit(f, args, name=""):
    """`_jit` of ``f`` with every array leaf of ``args`` (the model included) a traced
    argument and the rest static, as ``eqx.filter_jit`` compiles it in the library."""
    import equinox as eqx

    dyn, static = eqx.partition(args, eqx.is_array)
    return _jit(lambda d: f(*eqx.combine(d, static)), name), (dyn,), 1


#: Budgets for whole commands (wall seconds, cold = empty persistent cache).
E2E_TARGETS = {
    "cli_trim_cold": 15.0, "cli_trim_warm": 4.0, "cli_linearize_cold": 15.0,
    "cli_linearize_warm": 4.0, "readme_example": 25.0, "reproduce_quick_cold": 60.0,
}
RSS_TARGETS_MB = {"cli_trim_cold": 1536.0, "readme_example": 1536.0}


def _readme_example(root):
    """The README's "Python in twelve lines" block, as a user would paste it."""
    text = open(os.path.join(root, "README.md")).read()
    block = text.split("## Python in twelve lines", 1)[1].split("```python", 1)[1]
    return block.split("```", 1)[0]


def _timed(cmd, env, cwd):
    """Wall seconds and peak RSS [MB] of one command. The RSS comes from GNU time where it
    exists: a child forked from this (large) process would report this process's size too
    (Linux keeps ru_maxrss across exec), a child of the small ``time`` process does not."""
    import tempfile

    gnu_time = "/usr/bin/time"
    rss_file = tempfile.mktemp(prefix="jaxhsv_rss_")
    full = ([gnu_time, "-f", "%M", "-o", rss_file] + cmd) if os.path.exists(gnu_time) else cmd
    t0 = time.perf_counter()
    p = subprocess.Popen(full, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    err = p.stderr.read()
    p.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{cmd[:3]} failed: {err.strip().splitlines()[-1:]}")
    try:
        with open(rss_file) as f:
            rss = float(f.read().split()[-1]) / 1024.0
        os.remove(rss_file)
    except (OSError, ValueError, IndexError):
        rss = usage.ru_maxrss / 1024.0
    return wall, rss


def run_end_to_end():
    """Whole commands as a user runs them: the CLI trim and linearize at Table 7 with an empty
    and then a warm persistent cache, the README example (no persistent cache, as pasted),
    ``jaxhsv reproduce --quick`` with an empty cache."""
    import shutil
    import tempfile

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = os.path.join(os.path.dirname(sys.executable), "jaxhsv")
    cli = [exe] if os.path.exists(exe) else [sys.executable, "-m", "jaxhsv"]
    cond = ["--model", "fpm", "--mach", "8", "--altitude-ft", "85000", "--json"]
    rows = []
    tmp = tempfile.mkdtemp(prefix="jaxhsv_bench_e2e_")
    try:
        base = dict(os.environ)
        base.pop("XLA_FLAGS", None)
        for cmd in ("trim", "linearize"):
            env = dict(base, JAXHSV_CACHE_DIR=os.path.join(tmp, f"cache_{cmd}"))
            for kind in ("cold", "warm"):
                wall, rss = _timed(cli + [cmd] + cond, env, tmp)
                rows.append({"name": f"cli_{cmd}_{kind}", "wall_s": wall, "peak_rss_mb": rss})
        script = os.path.join(tmp, "readme_example.py")
        with open(script, "w") as f:
            f.write(_readme_example(root))
        wall, rss = _timed([sys.executable, script], dict(base, JAXHSV_CACHE_DIR="off"), tmp)
        rows.append({"name": "readme_example", "wall_s": wall, "peak_rss_mb": rss})
        env = dict(base, JAXHSV_CACHE_DIR=os.path.join(tmp, "cache_reproduce"))
        wall, rss = _timed(cli + ["reproduce", "--quick", "--out", os.path.join(tmp, "rq")],
                           env, tmp)
        rows.append({"name": "reproduce_quick_cold", "wall_s": wall, "peak_rss_mb": rss})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for r in rows:
        t = E2E_TARGETS.get(r["name"])
        m = RSS_TARGETS_MB.get(r["name"])
        r["target"] = (f"wall <= {t} s" if t else "") + (f", rss <= {m:.0f} MB" if m else "")
        r["meets_target"] = bool((t is None or r["wall_s"] <= t)
                                 and (m is None or r["peak_rss_mb"] <= m))
        r["load_avg_1min"] = os.getloadavg()[0]
        print(f"  {r['name']:22s} wall {r['wall_s']:6.2f} s  rss {r['peak_rss_mb']:6.0f} MB  "
              f"{r['target']}: {'met' if r['meets_target'] else 'MISSED'}", flush=True)
    return rows


def run(quick: bool = False, programs=None):
    rows = []
    names = PROGRAMS if not quick else ("forces", "jacfwd_forces", "jac_columns_forces", "trim")
    if programs:
        names = tuple(n for n in PROGRAMS if n in programs)
    env = dict(os.environ, JAX_ENABLE_X64="1", JAXHSV_CACHE_DIR="off")
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    for name in names:
        p = subprocess.run([sys.executable, "-m", "benchmarks.bench_compile", "--child", name],
                           capture_output=True, text=True, env=env,
                           cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        if p.returncode != 0:
            rows.append({"name": name, "error": p.stderr.strip().splitlines()[-1:]})
            continue
        row = json.loads(p.stdout.strip().splitlines()[-1])
        tgt = COMPILE_TARGETS.get(name)
        row["target"] = None if tgt is None else f"compile <= {tgt} s"
        row["meets_target"] = None if tgt is None else bool(row["compile_s"] <= tgt)
        if name == "rollout_200_grad":  # compile <= 10 s and run <= 5x the forward
            row["target"] += f", run <= {GRAD_RATIO_TARGET}x the forward (same process)"
            row["meets_target"] = bool(row["meets_target"]
                                       and row["ratio_to_forward"] <= GRAD_RATIO_TARGET)
        row["load_avg_1min"] = os.getloadavg()[0]
        row["xla_flags"] = "jaxhsv default (jaxhsv._compile.xla.FLAGS)"
        row["compiler_options"] = ("point program: jaxhsv._compile.xla.POINT_OPTIONS" if name in POINT
                                   else "XLA default")
        rows.append(row)
        ratio = (f"  {row['ratio_to_forward']:.2f}x the forward ({row['forward_run_s'] * 1e3:.1f} ms,"
                 f" same process)" if "ratio_to_forward" in row else "")
        print(f"  {name:18s} eqns {row['jaxpr_eqns']:6d}  hlo {row['stablehlo_lines']:6d}  "
              f"trace {row['trace_s']:.2f}  lower {row['lower_s']:.2f}  "
              f"compile {row['compile_s']:.2f} s  run {row['run_s'] * 1e3:.3f} ms  "
              f"rss {row['peak_rss_mb']:.0f} MB{ratio}", flush=True)
    if not quick and not programs:
        rows += run_end_to_end()
    return rows


if __name__ == "__main__":
    from benchmarks._harness import child_main

    child_main(child, run)
