"""The physics model's linear-model envelope: trims, A/B/C/D, poles, modes and zeros
over a Mach x altitude grid.

Rows (the physics-based model, default vehicle, float64):
- ``envelope_fpm_<NM>x<NH>``: ``linearize_envelope`` over Mach 7-9 x 75,000-95,000 ft, in this
  process (``compile_s``: the first call, compiles included; ``run_s``: best of 2 later calls),
  with the converged share and the failure reasons. Baseline: the same work point by point in
  a Python loop -- ``trim`` then ``linearize`` (eager trim driver and ``linearize`` share one
  compiled kernel) with poles by ``numpy.linalg.eigvals`` -- best of 2 after a warm-up, timed
  on a subset of the points and scaled to the grid (``baseline_scaled_from``). The loop does
  not classify modes or compute zeros (``same_work: false`` would overstate it the other way:
  it does less), so the row says so.
- ``envelope_cli_fpm_<NM>x<NH>_cold``: ``jaxhsv envelope --model fpm ... --json`` in a fresh
  process with an empty compilation cache: what a new user waits for, end to end (no
  baseline).

``--quick``: the 4 x 3 grid only, baseline on 4 points.
"""

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks import _harness


MACH = (7.0, 9.0)
ALT = (75000.0, 95000.0)


def _grid(nm, nh):
    return np.linspace(*MACH, nm), np.linspace(*ALT, nh)


def _loop(model, pts):
    from jaxhsv.analysis import linearize, trim

    def one(m, h):
        r = trim(model, mach=float(m), altitude=float(h))
        if not bool(r.converged):
            return r.converged
        lin = linearize(model, r)
        return np.linalg.eigvals(np.asarray(lin.A))

    return one


def _load():
    return round(os.getloadavg()[0], 2)


def _api_row(model, nm, nh, n_base):
    from jaxhsv.analysis import linearize_envelope

    load0 = _load()
    machs, alts = _grid(nm, nh)
    t0 = time.perf_counter()
    env = linearize_envelope(model, machs, alts)
    first_s = time.perf_counter() - t0
    run_s = _harness.time_call(lambda: linearize_envelope(model, machs, alts), repeat=2)
    pts = [(m, h) for m in machs for h in alts]
    sub = [pts[k] for k in np.linspace(0, len(pts) - 1, min(n_base, len(pts))).astype(int)]
    base_per_pt = _harness.time_loop(_loop(model, pts), sub, repeat=2)
    fails = env.failures()
    reasons = {}
    for f in fails:
        reasons[f["reason"]] = reasons.get(f["reason"], 0) + 1
    return _harness.record(
        f"envelope_fpm_{nm}x{nh}", n=nm * nh, run_s=run_s, compile_s=first_s,
        baseline_name="Python loop of trim + linearize + numpy eigvals per point (does less: no "
                      "mode classification, no zeros), best of 2 after warm-up",
        baseline_s=base_per_pt * nm * nh, same_work=False,
        extra={"n_converged": int(env.n_converged), "converged_share": env.n_converged / (nm * nh),
               "failure_reasons": reasons, "baseline_scaled_from": len(sub),
               "load_before": load0, "load_after": _load()},
    )


def _cli_row(nm, nh):
    load0 = _load()
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, JAXHSV_CACHE_DIR=os.path.join(d, "cache"))
        out = os.path.join(d, "env.npz")
        cmd = [sys.executable, "-m", "jaxhsv", "envelope", "--model", "fpm",
               "--mach", str(MACH[0]), str(MACH[1]), "--altitude-ft", str(ALT[0]), str(ALT[1]),
               "--grid", str(nm), str(nh), "--out", out, "--json", "--quiet"]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
        wall = time.perf_counter() - t0
        if p.returncode not in (0, 1):
            raise RuntimeError(f"jaxhsv envelope failed: {p.stderr[-2000:]}")
        s = json.loads(p.stdout)
    return _harness.record(
        f"envelope_cli_fpm_{nm}x{nh}_cold", n=nm * nh, run_s=wall,
        extra={"n_converged": s["n_converged"], "converged_share": s["n_converged"] / (nm * nh),
               "command": " ".join(["jaxhsv"] + cmd[3:]), "load_before": load0,
               "load_after": _load()},
    )


def run(quick: bool) -> list[dict]:
    from jaxhsv.models.registry import get_model

    model = get_model("fpm")
    grids = [(4, 3)] if quick else [(4, 3), (20, 20)]
    rows = []
    for nm, nh in grids:
        rows.append(_api_row(model, nm, nh, 4 if quick else 12))
        rows.append(_cli_row(nm, nh))
    return rows
