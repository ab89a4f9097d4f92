"""Benchmark harness: compile time apart from run time, throughput, ratio against a baseline
measured in the same run, machine and versions; results printed as a table and saved as JSON.

A benchmark module ``benchmarks/bench_<topic>.py`` defines ``run(quick: bool) -> list[dict]``;
each dict is made with ``record(...)`` below.
"""

import json
import os
import platform
import re
import sys
import time

import numpy as np


def block(x):
    """Wait for every JAX array in ``x`` (a pytree) to be ready."""
    import jax

    return jax.block_until_ready(x)


def time_call(fn, *args, repeat=3, number=1):
    """Best wall time over ``repeat`` runs of ``number`` calls (seconds per call)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            out = fn(*args)
            block(out)
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def time_loop(fn, items, repeat=3, warmup=1):
    """The loop-side counterpart of ``time_call``: ``fn(*item)`` for each of ``items`` in a Python
    loop, blocking on each result; after ``warmup`` untimed calls, the best over ``repeat``
    passes of the mean seconds per item. Baselines use it so that both sides of a ratio are
    the same statistic (best of N after warm-up)."""
    items = list(items)
    for k in range(warmup):
        block(fn(*items[k % len(items)]))
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for it in items:
            block(fn(*it))
        best = min(best, (time.perf_counter() - t0) / len(items))
    return best


def time_compile(jitted, *args):
    """Seconds to lower + compile ``jitted`` for ``args``; returns (seconds, compiled)."""
    t0 = time.perf_counter()
    compiled = jitted.lower(*args).compile()
    return time.perf_counter() - t0, compiled


def _auto_meets(target, ratio):
    # the common form ">= 100x" is checked against ratio; other forms need an explicit flag
    m = re.fullmatch(r"\s*>=\s*([0-9.eE+]+)\s*x\s*", target or "")
    if m is None or ratio is None:
        return None
    return bool(ratio >= float(m.group(1)))


def record(name, *, n, run_s, compile_s=None, baseline_name=None, baseline_s=None, target=None,
           meets_target=None, same_work=True, extra=None):
    """One result row. ``ratio`` = baseline time / our time (>1 means we are faster).

    ``meets_target``: whether the row meets ``target`` (True/False; None where there is no
    target). Left None with a target of the form ``">= Nx"`` it is computed from ``ratio``; for
    any other target form the benchmark passes it. ``same_work``: False labels a row whose
    baseline does not do the same work as our side (the ``baseline`` text then says what differs).
    """
    row = {
        "name": name,
        "n": int(n),
        "compile_s": None if compile_s is None else float(compile_s),
        "run_s": float(run_s),
        "throughput_per_s": float(n / run_s) if run_s > 0 else None,
        "baseline": baseline_name,
        "baseline_s": None if baseline_s is None else float(baseline_s),
        "ratio": None if baseline_s is None else float(baseline_s / run_s),
        "target": target,
        "meets_target": None,
        "same_work": bool(same_work) if baseline_name is not None else None,
    }
    if target is not None:
        row["meets_target"] = (bool(meets_target) if meets_target is not None
                               else _auto_meets(target, row["ratio"]))
    if extra:
        row.update(extra)
    return row


def machine_info():
    import jax

    info = {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "jax": jax.__version__,
        "devices": [str(d) for d in jax.devices()],
        "x64": bool(jax.config.jax_enable_x64),
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
    }
    try:
        # 1-minute load average when the info is taken (``save``: after the topic's rows ran);
        # on a shared machine timings grow with it, so docs/performance.md prints it
        info["load_avg_1min"] = os.getloadavg()[0]
    except OSError:  # pragma: no cover
        pass
    try:
        import jaxhsv

        info["jaxhsv_xla_flags_applied"] = jaxhsv.compile_flags_applied()
    except Exception:  # pragma: no cover
        pass
    try:
        import jaxlib

        info["jaxlib"] = jaxlib.__version__
    except Exception:  # pragma: no cover
        pass
    return info


def print_table(rows):
    cols = ["name", "n", "compile_s", "run_s", "throughput_per_s", "baseline", "ratio", "target",
            "meets_target"]
    def fmt(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)
    widths = [max(len(c), *(len(fmt(r.get(c))) for r in rows)) for c in cols] if rows else []
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths)))
    for r in rows:
        print("  ".join(fmt(r.get(c)).ljust(w) for c, w in zip(cols, widths)))


def save(rows, path):
    payload = {"machine": machine_info(), "results": rows}
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(payload, f, indent=2)
    os.replace(tmp, path)


def child_main(child, run):
    """The ``__main__`` of a benchmark module whose rows run in fresh processes: ``--child NAME``
    prints one row (``child(NAME)``) as JSON on stdout for the parent; otherwise the module's
    ``run(quick=..., programs=...)`` rows (``--quick``; ``--programs NAME ...`` for some rows
    only, where ``run`` takes them)."""
    argv = sys.argv[1:]
    if len(argv) == 2 and argv[0] == "--child":
        os.environ.setdefault("JAX_ENABLE_X64", "1")
        print(json.dumps(child(argv[1])))
        return
    kw = {"quick": "--quick" in argv}
    if "--programs" in argv:
        import inspect

        if "programs" not in inspect.signature(run).parameters:
            raise SystemExit("this benchmark runs all its rows; --programs is not an option")
        kw["programs"] = argv[argv.index("--programs") + 1:]
    print(json.dumps(run(**kw), indent=1))
