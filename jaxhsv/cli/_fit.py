"""``jaxhsv fit``: fit the eq. 30 curve fits to a database and save the coefficient set."""

import json
import os

from ._common import print_json


def add_parser(subparsers):
    p = subparsers.add_parser(
        "fit",
        help="fit the control-oriented curve fits (paper eq. 30) to a database",
        description=(
            "Least-squares fit of the eq. 30 term sets (or --terms FILE) to the force "
            "coefficients of a database: optax Adam + L-BFGS cross-checked by the exact solve, "
            "or the exact solve alone. Invalid samples are excluded and counted. Writes a "
            "coefficient set (JSON) usable as a control-oriented model."
        ),
    )
    p.add_argument("--database", required=True, help="database .npz (jaxhsv database)")
    p.add_argument("--out", required=True, help="output coefficient set (.json)")
    p.add_argument("--method", choices=["optax", "lstsq"], default="optax")
    p.add_argument("--terms", help='JSON file {"C_L": ["alpha", "1", ...], ...} (default eq. 30)')
    p.add_argument("--holdout", type=float, default=0.2, help="held-out fraction (default 0.2)")
    p.add_argument("--ridge", type=float, default=0.0, help="ridge penalty (default 0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the hold-out split")
    p.add_argument("--json", action="store_true", help="print per-force JSON")
    p.set_defaults(func=run)


def summary(cs) -> dict:
    """Per-force ``r2``, ``rmse``, ``max_error``, ``fitting_error`` (training), held-out stats,
    exclusions and coefficients by term name."""
    out = {}
    for f, coeffs in cs.as_dict().items():
        st = cs.stats.get(f, {})
        tr = st.get("train", {})
        out[f] = {
            "r2": tr.get("r2"),
            "rmse": tr.get("rmse"),
            "max_error": tr.get("max_error"),
            "fitting_error": tr.get("fitting_error"),
            "n": tr.get("n"),
            "n_excluded": st.get("n_excluded"),
            "test": st.get("test"),
            "optax": st.get("optax"),
            "lstsq_rel_diff": st.get("lstsq_rel_diff"),
            "coefficients": coeffs,
        }
    return out


def run(args):
    from ..data import load_database
    from ..fitting import fit

    if not os.path.exists(args.database):
        raise ValueError(f"--database {args.database}: no such file")
    terms = None
    if args.terms:
        with open(args.terms) as f:
            try:
                terms = json.load(f)
            except json.JSONDecodeError as exc:
                raise ValueError(f"--terms {args.terms}: not valid JSON ({exc})") from exc
    db = load_database(args.database)
    cs = fit(
        db,
        terms,
        method=args.method,
        holdout=args.holdout,
        ridge=args.ridge,
        seed=args.seed,
        provenance={"database_path": os.path.abspath(args.database)},
    )
    cs.save(args.out)
    s = summary(cs)
    if args.json:
        print_json({"out": os.fspath(args.out), "forces": s})
        return 0
    print(f"fitted {len(s)} coefficients from {args.database} ({args.method}) -> {args.out}")
    print(
        f"{'force':6} {'R2 train':>9} {'R2 test':>9} {'RMSE':>10} {'max err':>10} "
        f"{'fit err':>10} {'excluded':>8}"
    )
    for f, r in s.items():
        te = r["test"] or {}
        r2t = te.get("r2")
        print(
            f"{f:6} {r['r2']:9.5f} {r2t if r2t is None else format(r2t, '9.5f'):>9} "
            f"{r['rmse']:10.4g} {r['max_error']:10.4g} {r['fitting_error']:10.4g} "
            f"{r['n_excluded']:8d}"
        )
    return 0
