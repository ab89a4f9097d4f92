"""Per-kernel run time of the vmapped physics model, mapped to source lines
(docs/performance.md, "Notes: kernels of the vmapped model").

    JAX_ENABLE_X64=1 python scripts/kernel_profile.py [--points 100000] [--top 25]

Compiles ``jit(vmap(forces))`` over random Table 1 points (the throughput benchmark's points),
runs it under ``jax.profiler.trace``, sums each XLA kernel's time over the calls and prints the
kernels with the largest share, each with the source lines its fused operations come from (the
optimised HLO's stack-frame tables), then the time grouped by source file. Also prints XLA's
FLOP count per point and, per point, the elements of every elementwise operation by source line
(``--ops``): a cheap operation that XLA duplicates into many kernels shows up there as a count
far above what the code asks for. Kernel times are summed over XLA's threads (two here), so
their total exceeds the wall time.
"""

import argparse
import collections
import glob
import os
import re
import sys
import tempfile
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402


jax.config.update("jax_enable_x64", True)
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.bench_fpm import _points  # noqa: E402
from jaxhsv.models.fpm import PhysicsModel  # noqa: E402
from jaxhsv.vehicle import literature_vehicle  # noqa: E402


def _frames(hlo):
    """stack_frame_id -> list of (file, function, line), innermost first."""
    files, funcs, locs, frames, sec = {}, {}, {}, {}, None
    for line in hlo.splitlines():
        if line in ("FileNames", "FunctionNames", "FileLocations", "StackFrames"):
            sec = line
            continue
        if sec and not re.match(r"^\d+ ", line):
            sec = None
        if sec == "FileNames":
            i, n = line.split(" ", 1)
            files[int(i)] = n.strip('"')
        elif sec == "FunctionNames":
            i, n = line.split(" ", 1)
            funcs[int(i)] = n.strip('"')
        elif sec == "FileLocations":
            m = re.match(r"(\d+) \{file_name_id=(\d+) function_name_id=(\d+) line=(\d+)", line)
            locs[int(m[1])] = (files[int(m[2])], funcs[int(m[3])], int(m[4]))
        elif sec == "StackFrames":
            m = re.match(r"(\d+) \{file_location_id=(\d+)(?: parent_frame_id=(\d+))?", line)
            frames[int(m[1])] = (int(m[2]), int(m[3]) if m[3] else 0)

    def chain(fid):
        out, seen = [], set()
        while fid and fid in frames and fid not in seen:
            seen.add(fid)
            loc, fid = frames[fid]
            out.append(locs[loc])
        return out

    return chain


def _own_line(chain, sf):
    fr = [c for c in chain(int(sf)) if "/jaxhsv/" in c[0]]
    return f"{os.path.basename(fr[0][0])}:{fr[0][2]}" if fr else None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--ops", action="store_true", help="elementwise ops per point by line")
    ap.add_argument("--chunk", type=int, default=0,
                    help="evaluate by jaxhsv.chunked_vmap in chunks of about this many points; "
                    "0: one vmap")
    a = ap.parse_args(argv)

    model = PhysicsModel(literature_vehicle())

    def one(m, x):
        f = m.forces(x[0], x[1], x[2], x[3], x[4:7], x[7:10], x[10], x[11])
        return jnp.concatenate([jnp.stack([f.L, f.D, f.T, f.M]), f.N]), f.regime

    xb = jnp.asarray(_points(a.points, np.float64))
    t0 = time.perf_counter()
    if a.chunk:
        from jaxhsv import chunked_vmap

        fn = jax.jit(chunked_vmap(one, (None, 0), a.chunk))
    else:
        fn = jax.jit(jax.vmap(one, in_axes=(None, 0)))
    comp = fn.lower(model, xb).compile()
    print(f"compile {time.perf_counter() - t0:.2f} s")
    ca = comp.cost_analysis()
    ca = ca[0] if isinstance(ca, (list, tuple)) else ca
    print(
        f"XLA cost analysis: {ca['flops'] / a.points:.0f} FLOP, "
        f"{ca.get('transcendentals', 0) / a.points:.0f} transcendentals a point"
    )
    jax.block_until_ready(comp(model, xb))
    best = min(_timed(comp, model, xb) for _ in range(3))
    print(f"run {best:.3f} s = {a.points / best:.3g} points/s")

    hlo = comp.as_text()
    chain = _frames(hlo)
    comps, cur = {}, None
    for line in hlo.splitlines():
        m = re.match(r"^%?([\w.-]+) .*\{$", line) if not line.startswith(" ") else None
        if m and "(" in line:
            cur = comps.setdefault(m[1], [])
            continue
        if line.startswith("}"):
            cur = None
        elif cur is not None:
            cur.append(line)
    calls = {}
    for lines in comps.values():
        for ln in lines:
            m = re.match(r"\s*(?:ROOT )?%([\w.-]+) = (\S+) [\w-]+\(.*calls=%([\w.-]+)", ln)
            if m:
                calls[m[1]] = (m[3], m[2])

    def sources(name, depth=0):
        c = collections.Counter()
        for ln in comps.get(name, []):
            op = re.search(r"= \S+ ([\w-]+)\(", ln)
            sf = re.search(r"stack_frame_id=(\d+)", ln)
            if (
                op
                and sf
                and op[1]
                not in ("parameter", "constant", "broadcast", "bitcast", "slice", "concatenate")
            ):
                own = _own_line(chain, sf[1])
                if own:
                    c[own] += 1
            sub = re.search(r"calls=%([\w.-]+)", ln)
            if sub and depth < 3:
                c.update(sources(sub[1], depth + 1))
        return c

    with tempfile.TemporaryDirectory() as d:
        with jax.profiler.trace(d):
            for _ in range(2):
                jax.block_until_ready(comp(model, xb))
        pd = jax.profiler.ProfileData.from_file(
            glob.glob(os.path.join(d, "**", "*.xplane.pb"), recursive=True)[0]
        )
    times = collections.Counter()
    for plane in pd.planes:
        for line in plane.lines:
            for ev in line.events:
                if not ev.name.startswith(
                    (
                        "$",
                        "ThunkExecutor",
                        "while",
                        "PjitFunction",
                        "CommonPjRt",
                        "SlinkyThreadPool",
                    )
                ):
                    times[ev.name] += ev.duration_ns / 2e6  # ms per call
    total = sum(times.values())
    print(f"\n{len(times)} kernels, {total:.0f} ms of kernel time a call (summed over threads)")
    by_file = collections.Counter()
    for name, ms in times.most_common():
        src = sources(calls[name][0]) if name in calls else collections.Counter()
        files = collections.Counter()
        for k, v in src.items():
            files[k.split(":")[0]] += v
        n = sum(files.values())
        for f, v in files.items():
            by_file[f] += ms * v / n
        if not files:
            by_file["(no jaxhsv source) " + name.split(".")[0]] += ms
    print(f"\n{'ms':>7} {'%':>5}  kernel, output shape, source lines (ops)")
    for name, ms in times.most_common(a.top):
        cc, shape = calls.get(name, (None, ""))
        src = sources(cc) if cc else collections.Counter()
        lines = ", ".join(f"{k} x{v}" for k, v in src.most_common(4))
        print(f"{ms:7.1f} {100 * ms / total:5.1f}  {name} {shape[:28]}  {lines}")
    print(f"\n{'ms':>7} {'%':>5}  source file (kernel time split by op count)")
    for f, ms in by_file.most_common(20):
        print(f"{ms:7.1f} {100 * ms / total:5.1f}  {f}")

    if a.ops:
        per = collections.Counter()
        skip = {
            "parameter",
            "broadcast",
            "fusion",
            "bitcast",
            "copy",
            "transpose",
            "slice",
            "concatenate",
            "constant",
            "get-tuple-element",
            "tuple",
            "reshape",
            "iota",
            "dynamic-slice",
            "gather",
            "reduce",
            "dot",
            "convert",
            "pad",
        }
        for ln in hlo.splitlines():
            m = re.search(r"= f\d+\[([^\]]*)\]\S* ([\w-]+)\(", ln)
            sf = re.search(r"stack_frame_id=(\d+)", ln)
            if not m or m[2] in skip or not sf:
                continue
            dims = [int(x) for x in m[1].split(",") if x]
            el = float(np.prod(dims)) if dims else 1.0
            el = el / a.points if a.points in dims else el
            per[(m[2], _own_line(chain, sf[1]) or "?")] += el
        print("\nelementwise ops a point, by source line")
        for (op, src), n in per.most_common(40):
            print(f"{n:9.0f}  {op:22s} {src}")


def _timed(comp, model, xb):
    t0 = time.perf_counter()
    jax.block_until_ready(comp(model, xb))
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
