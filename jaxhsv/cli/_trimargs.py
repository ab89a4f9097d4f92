"""Argument helpers shared by ``jaxhsv trim``, ``linearize`` and ``simulate``."""

from ._common import add_vehicle_arg, model_from_args


MODELS = ("fpm", "paper-com", "parker-com", "fitted-com", "fitted-com-extended")


def add_condition_args(p):
    p.add_argument("--model", choices=MODELS, default="fpm", help="force model (default fpm)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--mach", type=float, help="flight Mach number (> 1)")
    g.add_argument("--velocity-fps", type=float, help="airspeed [ft/s]")
    p.add_argument("--altitude-ft", type=float, default=85000.0,
                   help="geometric altitude [ft] (default 85,000)")
    add_vehicle_arg(p)
    p.add_argument("--coeffs", metavar="FILE",
                   help="with --model fitted-com: a coefficient file from `jaxhsv fit --out`")
    p.add_argument("--guess", metavar="ALPHA_DEG,DELTA_E_DEG,PHI",
                   help="starting point of the trim iteration (default 1.5,5,0.4; eta starts "
                   "at 0), inside |alpha| < 10 deg, |delta_e| < 30 deg, 0 < phi < 1.5")
    p.add_argument("--max-steps", type=int, default=100, metavar="N",
                   help="most model evaluations of the trim iteration (default 100)")
    p.add_argument("--solver", choices=SOLVERS, default="lm",
                   help="trim iteration: lm (default, Levenberg-Marquardt) or newton "
                   "(undamped; fastest from a good guess)")
    p.add_argument("--json", action="store_true", help="print a JSON object")


SOLVERS = ("lm", "newton")


def parse_guess(text):
    """``--guess ALPHA_DEG,DELTA_E_DEG,PHI`` as (alpha [rad], delta_e [rad], phi), or None."""
    import math

    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = [float(v) for v in parts]
    except ValueError:
        vals = []
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"--guess {text!r}: expected three finite numbers "
                         "ALPHA_DEG,DELTA_E_DEG,PHI, e.g. --guess 1.5,5,0.4")
    bad = [f"{nm} = {v:g}{u} (allowed {rng})" for nm, v, u, ok, rng in (
        ("ALPHA_DEG", vals[0], " deg", abs(vals[0]) < 10.0, "-10 < ALPHA_DEG < 10"),
        ("DELTA_E_DEG", vals[1], " deg", abs(vals[1]) < 30.0, "-30 < DELTA_E_DEG < 30"),
        ("PHI", vals[2], "", 0.0 < vals[2] < 1.5, "0 < PHI < 1.5")) if not ok]
    if bad:
        raise ValueError(f"--guess {text!r}: " + "; ".join(bad) + " (the trim's bounds)")
    return (math.radians(vals[0]), math.radians(vals[1]), vals[2])


def check_condition_args(args):
    """ValueError for a bad flight condition or trim option, before any model is built."""
    from .._contracts.validate import check_range
    from ..atmosphere import H_MAX_FT, H_MIN_FT

    if args.mach is not None:
        check_range("--mach", args.mach, 1.0, None, lo_open=True)
    if args.velocity_fps is not None:
        check_range("--velocity-fps", args.velocity_fps, 0.0, None, lo_open=True, unit="ft/s")
    check_range("--altitude-ft", args.altitude_ft, H_MIN_FT, H_MAX_FT, unit="ft")
    if hasattr(args, "max_steps") and args.max_steps < 1:
        raise ValueError(f"--max-steps {args.max_steps}: must be >= 1")
    if getattr(args, "coeffs", None) is not None and args.model != "fitted-com":
        raise ValueError(f"--coeffs applies to --model fitted-com only (got --model "
                         f"{args.model})")
    return parse_guess(getattr(args, "guess", None))


def solve_trim(args, model=None):
    """(model, TrimResult) for the parsed condition (Mach 8 if neither speed is given); the
    model of ``args`` unless ``model`` is given."""
    import numpy as np

    from ..analysis import trim

    g3 = check_condition_args(args)
    if model is None:
        model = model_from_args(args, coeffs=getattr(args, "coeffs", None))
    guess = None if g3 is None else np.concatenate([g3, np.zeros(int(model.n_modes))])
    kw = {"guess": guess, "max_steps": getattr(args, "max_steps", 100),
          "solver": getattr(args, "solver", "lm")}
    if args.velocity_fps is not None:
        r = trim(model, velocity=args.velocity_fps, altitude=args.altitude_ft, **kw)
    else:
        r = trim(model, mach=8.0 if args.mach is None else args.mach, altitude=args.altitude_ft,
                 **kw)
    return model, r


def print_trim(r, model):
    """The trim's message and, for a converged trim, one ``warning:`` line per warning (e.g.
    a variable outside the paper's Table 1 ranges, with its value and the range)."""
    print(r.message(cli=True, model=model))
    for w in r.warnings(model):
        print(f"warning: {w}")


def _flex_keys(model, r):
    """Physical deflections and eta in the paper's normalisation (docs/structure.md).

    ``delta_tau1_deg``, ``delta_tau2_deg``: Phi1 . eta, Phi2 . eta at this trim from the model's
    own modes (physical angles, comparable with the paper's -2.3835, +0.7047 deg); null for a
    model without modes (the COMs, Parker's rigid model). ``eta_paper``: eta converted by
    ``jaxhsv.structure.eta_to_paper`` (a hypothesis, docs/structure.md) for models whose eta is in
    our normalisation (fpm, fitted-com); the paper's COM already works in the paper's eta, so it
    is reported as is; null for a rigid model.
    """
    import numpy as np

    from ..structure import eta_to_paper

    out = {"delta_tau1_deg": None, "delta_tau2_deg": None, "eta_paper": None}
    if int(getattr(model, "n_modes", 0)) == 0 or np.asarray(r.eta).size == 0:
        return out
    modes = getattr(model, "modes", None)
    if modes is not None:
        d1, d2 = modes.delta_tau(r.eta)
        out["delta_tau1_deg"] = float(np.degrees(d1))
        out["delta_tau2_deg"] = float(np.degrees(d2))
    coeffs = getattr(model, "coeffs", None)
    src = coeffs.provenance.get("source", "") if coeffs is not None else ""
    eta_p = r.eta if src.startswith("paper Tables") else eta_to_paper(r.eta)
    out["eta_paper"] = [float(e) for e in np.asarray(eta_p)]
    return out


def trim_dict(r, model=None):
    """JSON-able dict of a trim; with ``model``, also the keys of ``_flex_keys`` (else null)."""
    import numpy as np

    flex = (_flex_keys(model, r) if model is not None
            else {"delta_tau1_deg": None, "delta_tau2_deg": None, "eta_paper": None})
    return {
        "alpha_deg": float(np.degrees(r.alpha)),
        "delta_e_deg": float(np.degrees(r.delta_e)),
        "phi": float(r.phi),
        "eta": [float(e) for e in np.asarray(r.eta)],
        "converged": bool(r.converged),
        "residual_norm": float(r.residual_norm),
        "result": int(r.result),
        "message": r.message(cli=True, model=model),
        "warnings": r.warnings(model),
        "outside_ranges": r.outside_ranges(model),
        "mach": float(r.mach),
        "velocity_fps": float(r.V),
        "altitude_ft": float(r.h),
        "iterations": int(r.iterations),
        "regime": int(r.regime),
        "jacobian_cond": float(r.cond),
        **flex,
    }
