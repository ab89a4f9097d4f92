"""``jaxhsv trim``: steady level-flight trim of a model (docs/contract.md §10)."""

from ._common import print_json
from ._trimargs import add_condition_args, print_trim, solve_trim, trim_dict


def add_parser(subparsers):
    p = subparsers.add_parser(
        "trim",
        help="trim for steady level flight (alpha, delta_e, phi, eta)",
        description="Trim at (Mach or V, altitude): Q = 0, gamma = 0, eta_dot = 0 (docs/contract.md §10).",
    )
    add_condition_args(p)
    p.set_defaults(func=run)


def run(args):
    model, r = solve_trim(args)
    out = trim_dict(r, model)
    if args.json:
        print_json(out)
    else:
        print_trim(r, model)
        if out["eta"]:
            print("eta = " + ", ".join(f"{e:.6g}" for e in out["eta"]) + " ft*slug^0.5")
    return 0 if out["converged"] else 1
