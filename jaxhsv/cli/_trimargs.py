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
    p.add_argument("--json", action="store_true", help="print a JSON object")


def solve_trim(args):
    """(model, TrimResult) for the parsed condition (Mach 8 if neither speed is given)."""
    from ..analysis import trim

    model = model_from_args(args, coeffs=getattr(args, "coeffs", None))
    if args.velocity_fps is not None:
        r = trim(model, velocity=args.velocity_fps, altitude=args.altitude_ft)
    else:
        r = trim(model, mach=8.0 if args.mach is None else args.mach, altitude=args.altitude_ft)
    return model, r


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
        "message": r.message(),
        "mach": float(r.mach),
        "velocity_fps": float(r.V),
        "altitude_ft": float(r.h),
        "iterations": int(r.iterations),
        "regime": int(r.regime),
        "jacobian_cond": float(r.cond),
        **flex,
    }
