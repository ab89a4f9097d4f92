"""Freeze golden outputs of the physics-based model (restructured code must not change the results).

Writes tests/data/golden_fpm.npz: forces/moment/N/extras at random points over the Table 1
ranges (eta, eta_dot non-zero), at points next to every regime switch (shock/expansion on the
upper surface, nacelle and elevator faces, thermal choking, elevator detachment), the Table 7
trim, A and B there, and a small database. Run with the code whose results are to be frozen:

    JAX_ENABLE_X64=1 python scripts/freeze_golden.py [--out tests/data/golden_fpm.npz]

``--trim-only`` writes only the trim and A, B (``tests/data/golden_fpm_trim.npz``).

The shipped files were written from a checkout of commit 9070b43 (the model before the restructuring
for compile time): ``golden_fpm.npz`` as it was, ``golden_fpm_cheb96.npz`` with that checkout's
``N_CHEB`` mode-table size raised from 48 to 96 (tests/models/test_fpm_golden.py says why).
``golden_fpm_trim.npz`` was written with ``--trim-only`` by the code that ties the structure's
mass to the vehicle's m (the older files' trim belongs to a vehicle whose structure carried
300 slug/ft under a 319.59 slug/ft rigid body; the test module docstring explains how the
older files are still compared).
"""

import argparse
import os
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from jaxhsv.analysis import linearize, trim  # noqa: E402
from jaxhsv.data import design as dsg  # noqa: E402
from jaxhsv.data.generate import generate  # noqa: E402
from jaxhsv.models.fpm import PhysicsModel  # noqa: E402
from jaxhsv.vehicle import calibrated_vehicle, geometry  # noqa: E402


def golden_points(model, seed=20261215):
    """(n, 11) columns V, h, alpha, Q, delta_e, phi, eta(3), eta_dot(3) -> dict of arrays."""
    rng = np.random.default_rng(seed)
    n = 64
    V = rng.uniform(7500.0, 11000.0, n)
    h = rng.uniform(70000.0, 100000.0, n)
    alpha = np.radians(rng.uniform(-5.0, 5.0, n))
    Q = rng.uniform(-0.05, 0.05, n)
    de = np.radians(rng.uniform(-20.0, 20.0, n))
    phi = rng.uniform(0.05, 1.5, n)
    eta = rng.uniform(-1.0, 1.0, (n, 3)) * np.array([0.5, 0.2, 0.05])
    eta_dot = rng.uniform(-1.0, 1.0, (n, 3)) * np.array([2.0, 1.0, 0.5])
    cols = [V, h, alpha, Q, de, phi, eta, eta_dot]

    # Points next to each regime switch, at a base point with non-zero eta, eta_dot.
    veh = model.vehicle
    geo = geometry(veh)
    e0 = np.array([0.1, -0.05, 0.01])
    ed0 = np.array([0.3, -0.2, 0.1])
    Phi1 = float(np.asarray(model.modes.Phi1) @ e0)
    Phi2 = float(np.asarray(model.modes.Phi2) @ e0)
    V0, h0 = 7846.0, 85000.0
    extra = []

    def add(a, d, p, Vx=V0):
        extra.append((Vx, h0, a, 0.0, d, p, e0, ed0))

    eps = (1e-7, -1e-7, 1e-4, -1e-4)
    a_up = float(veh.tau_1U) - Phi1          # upper surface: shock <-> expansion
    a_na = -float(geo.eps_n)                  # nacelle underside
    for s in eps:
        add(a_up + s, np.radians(5.0), 0.5)
        add(a_na + s, np.radians(5.0), 0.5)
        add(np.radians(1.0), -(np.radians(1.0) + Phi2) + s, 0.5)   # elevator faces
    # thermal choking: phi_choke at the base point from the model's own diagnostics
    f = model.forces(V0, h0, np.radians(1.0), 0.0, e0, ed0, np.radians(5.0), 0.3)
    pc = float(f.breakdown.engine.phi_choke)
    for s in (1e-7, -1e-7, 1e-4, -1e-4):
        add(np.radians(1.0), np.radians(5.0), pc * (1.0 + s))
    # elevator windward shock detachment, found by bisection in delta_e at alpha = 10 deg
    lo, hi = np.radians(10.0), np.radians(29.9)
    a_big = np.radians(10.0)
    det = lambda d: int(model.forces(V0, h0, a_big, 0.0, e0, ed0, d, 0.5).regime) & 2
    if det(hi):
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if det(mid) else (mid, hi)
        for s in (1e-7, -1e-7, 1e-4, -1e-4):
            add(a_big, 0.5 * (lo + hi) + s, 0.5)
    # low Mach (about 3 and 2): detached bow/elevator shocks and inlet switches across alpha
    for Vx in (3000.0, 2000.0):
        for a in np.radians(np.linspace(-15.0, 25.0, 9)):
            for d in np.radians((0.0, 15.0)):
                add(a, d, 0.3, Vx=Vx)
    ex = list(zip(*extra))
    out = {}
    names = ["V", "h", "alpha", "Q", "delta_e", "phi", "eta", "eta_dot"]
    for k, c, e in zip(names, cols, ex):
        out[k] = np.concatenate([np.asarray(c), np.asarray(e)], axis=0)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None,
                    help="default tests/data/golden_fpm.npz (tests/data/golden_fpm_trim.npz "
                         "with --trim-only)")
    ap.add_argument("--trim-only", action="store_true",
                    help="only the Table 7 trim and A, B there")
    args = ap.parse_args()
    if args.out is None:
        args.out = f"tests/data/golden_fpm{'_trim' if args.trim_only else ''}.npz"
    t0 = time.perf_counter()
    model = PhysicsModel(calibrated_vehicle())
    if args.trim_only:
        out = _trim_golden(model, t0)
        _save(out, args.out, t0)
        return
    pts = golden_points(model)
    fn = jax.jit(jax.vmap(lambda V, h, a, Q, e, ed, d, p: model.forces(V, h, a, Q, e, ed, d, p)))
    f = fn(*(jnp.asarray(pts[k]) for k in ("V", "h", "alpha", "Q", "eta", "eta_dot",
                                            "delta_e", "phi")))
    out = {f"in_{k}": v for k, v in pts.items()}
    for k in ("L", "D", "T", "M", "N", "regime"):
        out[f"f_{k}"] = np.asarray(getattr(f, k))
    for k, v in f.breakdown.as_dict().items():
        out[f"x_{k}"] = np.asarray(v)
    print(f"forces at {len(pts['V'])} points; regimes {sorted(set(out['f_regime'].tolist()))} "
          f"({time.perf_counter() - t0:.1f} s)", flush=True)

    out.update(_trim_golden(model, t0))
    design = dsg.table1(method="halton", seed=7, eta="paper")  # as the golden was frozen
    db = generate(model, design, 64, chunk_size=64)
    for k, v in db.arrays.items():
        out[f"db_{k}"] = np.asarray(v)
    print(f"database: {sorted(db.arrays)} ({time.perf_counter() - t0:.1f} s)", flush=True)
    _save(out, args.out, t0)


def _trim_golden(model, t0):
    out = {}
    tr = trim(model, mach=8.0, altitude=85000.0, throw=True)
    out["trim_unknowns"] = np.asarray(tr.unknowns)
    out["trim_x"] = np.asarray(tr.x)
    out["trim_u"] = np.asarray(tr.u)
    out["trim_residual"] = np.asarray(tr.residual)
    print(f"trim: {tr.message()} ({time.perf_counter() - t0:.1f} s)", flush=True)
    ss = linearize(model, tr)
    out["A"] = np.asarray(ss.A)
    out["B"] = np.asarray(ss.B)
    print(f"linearize: fd rel {float(ss.fd_max_rel_diff):.2e} ({time.perf_counter() - t0:.1f} s)",
          flush=True)
    return out


def _save(out, path, t0):
    tmp = path + ".tmp.npz"
    np.savez_compressed(tmp, **out)
    os.replace(tmp, path)
    print(f"wrote {path} ({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
