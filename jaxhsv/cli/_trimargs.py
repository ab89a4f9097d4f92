"""Argument helpers shared by ``jaxhsv trim``, ``linearize`` and ``simulate``."""

from ._common import add_vehicle_arg


MODELS = ("fpm", "paper-com", "parker-com", "fitted-com")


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
    from ..models.registry import get_model

    model = get_model(args.model, vehicle=args.vehicle, coeffs=getattr(args, "coeffs", None))
    if args.velocity_fps is not None:
        r = trim(model, velocity=args.velocity_fps, altitude=args.altitude_ft)
    else:
        r = trim(model, mach=8.0 if args.mach is None else args.mach, altitude=args.altitude_ft)
    return model, r


def trim_dict(r):
    import numpy as np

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
    }
