"""Regenerate the shipped fitted control-oriented model (jaxhsv/models/data/fitted_coefficients.json).

The paper's section 3.3 method end to end: a database from the physics-based model of
``jaxhsv.vehicle.calibrated_vehicle()`` over the Table 1 ranges around the paper's trim
condition (Mach 7.7-9.0, 80,000-90,000 ft [ours]; alpha, delta_e, phi, eta, eta_dot as in
Table 1), a fit of the eq. 30 term sets (optax, cross-checked by the exact solve, 20 % held
out), saved with provenance. Runs in a few minutes on 2 CPU cores::

    python scripts/fit_com.py [--samples 20000] [--database out/fpm_table1.npz]

Prints the fit quality and the comparison with the paper's Tables 2-6.

``--terms extended`` fits the extended term set instead, with the
trim-consistency term (the FPM trimmed at Table 7, anchor weight 100), and writes
``jaxhsv/models/data/fitted_coefficients_extended.json``; its provenance also holds the trims and
poles of the FPM, the shipped eq. 30 fit and the new fit at a few points of the envelope
(``jaxhsv.fitting.consistency.ENVELOPE_POINTS``), which the report shows::

    python scripts/fit_com.py --terms extended
"""

import argparse
import os
import subprocess
import sys
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402
import numpy as np  # noqa: E402


jax.config.update("jax_enable_x64", True)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_OUT = os.path.join(ROOT, "jaxhsv", "models", "data", "fitted_coefficients.json")
EXTENDED_OUT = os.path.join(ROOT, "jaxhsv", "models", "data", "fitted_coefficients_extended.json")
ANCHOR_WEIGHT = 100.0  # ours: trim within 0.002 % of the FPM's, optax still agrees with lstsq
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
    p.add_argument("--terms", choices=["paper", "extended"], default="paper")
    p.add_argument(
        "--no-validation",
        action="store_true",
        help="with --terms extended: skip the envelope trims and poles",
    )
    p.add_argument("--out", help="default: the shipped file of --terms")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)

    from jaxhsv.data import generate, generate_to_file, load_database, table1
    from jaxhsv.data.io import describe_model, fingerprint
    from jaxhsv.fitting import fit, term_set
    from jaxhsv.fitting.compare import compare
    from jaxhsv.fitting.consistency import ENVELOPE_POINTS, trim_anchors, trim_and_poles
    from jaxhsv.models.com import CoefficientSet, fitted_com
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
    out = args.out or (EXTENDED_OUT if args.terms == "extended" else DEFAULT_OUT)
    if args.terms == "paper":
        cs = fit(db, method=args.method, holdout=args.holdout, seed=args.seed, provenance=prov)
    else:
        anchors, trims = trim_anchors(model)
        tr = trims[0]
        prov["source"] = (
            "scripts/fit_com.py --terms extended: extended term set with the trim-consistency "
            "term, fitted to the physics-based model"
        )
        prov["terms"] = "extended"
        prov["trim_anchor"] = {
            "model": "fpm (calibrated vehicle)",
            "weight": ANCHOR_WEIGHT,
            "trims": [
                {
                    "mach": 8.0,
                    "altitude_ft": 85000.0,
                    "alpha_deg": float(np.degrees(tr.alpha)),
                    "delta_e_deg": float(np.degrees(tr.delta_e)),
                    "phi": float(tr.phi),
                    "eta": np.asarray(tr.eta).tolist(),
                }
            ],
        }
        cs = fit(
            db,
            term_set("extended"),
            method=args.method,
            holdout=args.holdout,
            seed=args.seed,
            provenance=prov,
            anchors=anchors,
            anchor_weight=ANCHOR_WEIGHT,
        )
    t_fit = time.perf_counter() - t0
    cs.save(out)
    if args.terms == "extended" and not args.no_validation:
        t0 = time.perf_counter()
        models = {"fpm": model, "paper_terms": fitted_com(), "extended": fitted_com(out)}
        val = trim_and_poles(models, ENVELOPE_POINTS)
        prov = dict(cs.provenance)
        prov["validation"] = {
            "points": [list(p) for p in ENVELOPE_POINTS],
            "paper_terms_file": "jaxhsv/models/data/fitted_coefficients.json",
            "records": val,
        }
        cs = CoefficientSet.from_dict(
            cs.as_dict(), ranges=cs.range_dict, stats=cs.stats, provenance=prov
        )
        cs.save(out)
        print(f"validation trims and poles in {time.perf_counter() - t0:.1f} s")
        for name, recs in val.items():
            for r in recs:
                sp = max((e[0] for e in r.get("short_period", [])), default=float("nan"))
                print(
                    f"  {name:12} Ma {r['mach']:4.2f} h {r['altitude_ft']:7.0f}: "
                    f"conv {r['converged']} alpha {r['alpha_deg']:.4f} delta_e "
                    f"{r['delta_e_deg']:.4f} phi {r['phi']:.5f} sp {sp:+.4f}"
                )
    args.out = out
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
