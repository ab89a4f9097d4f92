"""``jaxhsv forces``: forces, moment and generalised forces of the physics-based model."""

import numpy as np

from ._common import add_vehicle_arg, print_json, vehicle_from_args, vehicle_label, vehicle_record


def add_parser(subparsers):
    p = subparsers.add_parser(
        "forces",
        help="L, D, T, M, N1..3 of the physics-based model at one flight condition",
        description=(
            "Physics-based model (paper section 2.2-2.3): lift, drag, thrust, pitching moment "
            "about the CG and generalised forces, with the rigid / unsteady / viscous breakdown "
            "per surface and the regime code. Units: lbf/ft, lbf*ft/ft (per unit span)."
        ),
    )
    p.add_argument("--mach", type=float, required=True, help="freestream Mach number (> 1)")
    p.add_argument("--altitude-ft", type=float, required=True, help="geometric altitude [ft]")
    p.add_argument("--alpha-deg", type=float, required=True, help="angle of attack [deg]")
    p.add_argument("--delta-e-deg", type=float, required=True,
                   help="elevator deflection, trailing edge down [deg]")
    p.add_argument("--phi", type=float, required=True, help="fuel equivalence ratio (> 0)")
    p.add_argument("--eta", type=float, nargs=3, default=[0.0, 0.0, 0.0],
                   metavar=("ETA1", "ETA2", "ETA3"), help="elastic coordinates [ft slug^0.5]")
    p.add_argument("--eta-dot", type=float, nargs=3, default=[0.0, 0.0, 0.0],
                   metavar=("D1", "D2", "D3"), help="their rates [ft slug^0.5/s]")
    p.add_argument("--q-deg-s", type=float, default=0.0,
                   help="pitch rate [deg/s] (only used by the optional rigid-rate piston term)")
    add_vehicle_arg(p)
    p.add_argument("--json", action="store_true", help="print a JSON object instead of text")
    p.set_defaults(func=run)


def compute(args):
    """The command's numbers as plain Python (for the CLI and its tests)."""
    import jax.numpy as jnp

    from .. import units
    from .._contracts.results import explain, names, range_explanations
    from .._contracts.validate import check_finite, check_range
    from ..atmosphere import H_MAX_FT, H_MIN_FT, us76
    from ..models._breakdown import ENGINE_KEYS, LOAD_CATEGORIES, STATION_KEYS, SURFACE_NAMES
    from ..models.fpm import physics_forces

    check_range("--mach", args.mach, 1.0, None, lo_open=True)
    for flag, v in (("--alpha-deg", args.alpha_deg), ("--delta-e-deg", args.delta_e_deg),
                    ("--phi", args.phi), ("--q-deg-s", args.q_deg_s), ("--eta", args.eta),
                    ("--eta-dot", args.eta_dot)):
        check_finite(flag, np.asarray(v, dtype=float))
    check_range("--altitude-ft", args.altitude_ft, H_MIN_FT, H_MAX_FT, unit="ft")
    veh = vehicle_from_args(args)
    V = args.mach * float(us76(args.altitude_ft).a)
    f = physics_forces(veh, V, args.altitude_ft, args.alpha_deg * units.DEG,
                       args.q_deg_s * units.DEG, jnp.asarray(args.eta), jnp.asarray(args.eta_dot),
                       args.delta_e_deg * units.DEG, args.phi)
    code = int(f.regime)
    point = {"V": V, "h": args.altitude_ft, "alpha": args.alpha_deg * units.DEG,
             "delta_e": args.delta_e_deg * units.DEG, "phi": args.phi,
             **{f"eta{i}": e for i, e in enumerate(args.eta, 1)},
             **{f"eta_dot{i}": e for i, e in enumerate(args.eta_dot, 1)}}
    bd = f.breakdown
    breakdown = {}
    for c in LOAD_CATEGORIES:
        loads = bd.loads(c)
        breakdown[c] = {}
        for s in SURFACE_NAMES:
            one = loads.surface(s)
            breakdown[c][s] = {"Fx": float(one.Fx), "Fz": float(one.Fz), "M": float(one.M)}
    # the JSON's engine keys (docs/cli.md): ENGINE_KEYS and station_<STATION_KEYS>, sorted
    engine = {k: getattr(bd.engine, k) for k in ENGINE_KEYS}
    engine.update({f"station_{k}": getattr(bd.engine.stations, k) for k in STATION_KEYS})
    engine = {k: np.asarray(engine[k]).tolist() for k in sorted(engine)}
    return {
        **vehicle_record(args),
        "mach": args.mach, "altitude_ft": args.altitude_ft, "V_ft_s": V,
        "alpha_deg": args.alpha_deg, "delta_e_deg": args.delta_e_deg, "phi": args.phi,
        "eta": list(args.eta), "eta_dot": list(args.eta_dot),
        "L": float(f.L), "D": float(f.D), "T": float(f.T), "M": float(f.M),
        "N": np.asarray(f.N).tolist(),
        "M_thrust": float(bd.M_thrust),
        "dtau1_deg": float(bd.dtau1) / units.DEG, "dtau2_deg": float(bd.dtau2) / units.DEG,
        "qbar_psf": float(bd.freestream.qbar),
        "regime": code, "regime_names": names(code), "regime_messages": explain(code, point),
        "outside_ranges": range_explanations(code, point),
        "breakdown": breakdown, "engine": engine,
        "units": {"L": "lbf/ft", "D": "lbf/ft", "T": "lbf/ft", "M": "lbf*ft/ft",
                  "N": "lbf*ft/ft per (ft*slug^0.5)"},
    }


def run(args):
    out = compute(args)
    if args.json:
        print_json(out)
        return 0
    print(f"physics-based model, vehicle {vehicle_label(args)}: Mach {out['mach']:g}, "
          f"{out['altitude_ft']:g} ft, alpha {out['alpha_deg']:g} deg, delta_e "
          f"{out['delta_e_deg']:g} deg, phi {out['phi']:g}")
    print(f"  L = {out['L']:.6g} lbf/ft   D = {out['D']:.6g} lbf/ft   T = {out['T']:.6g} lbf/ft")
    print(f"  M = {out['M']:.6g} lbf*ft/ft (thrust moment {out['M_thrust']:.6g})")
    print("  N = " + ", ".join(f"{n:.6g}" for n in out["N"]))
    print(f"  dtau1 = {out['dtau1_deg']:.5g} deg, dtau2 = {out['dtau2_deg']:.5g} deg, "
          f"qbar = {out['qbar_psf']:.5g} psf")
    print("  breakdown (Fx, Fz [lbf/ft], M [lbf*ft/ft]):")
    for c, d in out["breakdown"].items():
        for s, v in d.items():
            print(f"    {c:9s} {s:9s} Fx {v['Fx']:11.4g}  Fz {v['Fz']:11.4g}  M {v['M']:11.4g}")
    e = out["engine"]
    print(f"  engine: mdot {e['mdot']:.5g} slug/(s ft), p_e {e['p_e']:.5g} psf, "
          f"M_e {e['M_e']:.4g}, T_e {e['T_e']:.5g} R")
    print(f"  regime: {out['regime']} ({', '.join(out['regime_messages'])})")
    return 0
