"""Regenerate the shipped fitted control-oriented model (jaxhsv/models/data/fitted_coefficients.json).

The paper's section 3.3 method end to end: a database from the physics-based model of
``jaxhsv.vehicle.calibrated_vehicle()`` over the Table 1 ranges around the paper's trim
condition (Mach 7.7-9.0, 80,000-90,000 ft [ours]; alpha, delta_e, phi, eta, eta_dot as in
Table 1), a fit of the eq. 30 term sets (optax, cross-checked by the exact solve, 20 % held
out), saved with provenance. Runs in a few minutes on 2 CPU cores::

    python scripts/fit_com.py [--samples 20000] [--database out/fpm_table1.npz]

Prints the fit quality and the comparison with the paper's Tables 2-6.
"""

import argparse
import os
import subprocess
import sys
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_OUT = os.path.join(ROOT, "jaxhsv", "models", "data", "fitted_coefficients.json")
MACH = (7.7, 9.0)  # ours: Mach 8 -0.3/+1.0; the lower end keeps V >= 7500 ft/s (Table 1)
ALTITUDE = (80000.0, 90000.0)  # ours: 85,000 ft +- 5,000 ft


def _git_state():
    try:
        head = subprocess.run(
            ["git", "-C", ROOT, "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", ROOT, "status", "--porcelain", "--", "jaxhsv"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return {
            "commit": head,
            "jaxhsv_tree_dirty": bool(dirty),
            "dirty_files": dirty.splitlines()[:40],
        }
    except Exception as exc:  # not a git checkout
        return {"error": str(exc)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--samples", type=int, default=20000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--chunk-size", type=int, default=2048)
    p.add_argument("--holdout", type=float, default=0.2)
    p.add_argument("--method", choices=["optax", "lstsq"], default="optax")
    p.add_argument("--database", help="also keep the database at this .npz path")
    p.add_argument("--out", default=DEFAULT_OUT)
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)

    from jaxhsv.data import generate, generate_to_file, load_database, table1
    from jaxhsv.data.io import describe_model, fingerprint
    from jaxhsv.fitting import fit
    from jaxhsv.fitting.compare import compare
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.vehicle import calibrated_vehicle

    vehicle = calibrated_vehicle()
    model = PhysicsModel(vehicle)
    design = table1(speed="Ma", mach=MACH, altitude=ALTITUDE, seed=args.seed)
    t0 = time.perf_counter()
    if args.database:
        rep = generate_to_file(
            model,
            design,
            args.samples,
            out=args.database,
            resume=True,
            chunk_size=args.chunk_size,
            progress=not args.quiet,
        )
        db = load_database(args.database)
        print(
            f"database: {rep.n_samples} samples, {rep.n_invalid} invalid, "
            f"compile {rep.compile_s:.1f} s, {rep.samples_per_s:.0f} samples/s -> {rep.path}"
        )
    else:
        db = generate(
            model, design, args.samples, chunk_size=args.chunk_size, progress=not args.quiet
        )
    t_gen = time.perf_counter() - t0
    n_bad = int((~db.valid).sum())
    print(f"generated {db.n_samples} samples in {t_gen:.1f} s ({n_bad} invalid, excluded)")

    t0 = time.perf_counter()
    prov = {
        "source": "scripts/fit_com.py: eq. 30 fit to the physics-based model",
        "vehicle": "jaxhsv.vehicle.calibrated_vehicle()",
        "vehicle_fingerprint": fingerprint(describe_model(vehicle)),
        "design_note": f"Table 1 ranges with Mach {MACH} and altitude {ALTITUDE} ft [ours]",
        "git": _git_state(),
    }
    cs = fit(db, method=args.method, holdout=args.holdout, seed=args.seed, provenance=prov)
    t_fit = time.perf_counter() - t0
    cs.save(args.out)
    print(f"fitted in {t_fit:.1f} s -> {args.out}")
    cmp = compare(cs)
    print(cmp["markdown"])
    for f in cs.forces:
        st = cs.stats[f]
        if "optax" in st:
            print(
                f"{f}: optax {st['optax']['iterations']} it, converged={st['optax']['converged']}, "
                f"max rel diff vs lstsq {st['lstsq_rel_diff']:.2e}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
