"""``jaxhsv sensitivity``: exact derivatives of the trim and the stability quantities with
respect to vehicle parameters (docs/analysis.md, "Design sensitivities")."""

from ._common import print_json
from ._trimargs import add_condition_args, check_condition_args, print_trim, trim_dict


def add_parser(subparsers):
    p = subparsers.add_parser(
        "sensitivity",
        help="derivatives of trim and stability with respect to vehicle parameters",
        description="Trim the physics-based model, then differentiate the trim (alpha, "
        "delta_e, phi, eta), the unstable short-period root, the phugoid's real part, each "
        "flexible mode's frequency and damping and the delta_e -> V right-half-plane zero with "
        "respect to the named vehicle parameters: exact derivatives through the implicit trim, "
        "the linearisation and the eigenproblem, per unit of each parameter as in the vehicle "
        "file (`jaxhsv vehicle`); poles and zeros in 1/s.",
    )
    add_condition_args(p)
    p.add_argument("--wrt", action="append", required=True, metavar="NAME",
                   help="a vehicle parameter (repeatable): a dotted name as in `jaxhsv vehicle`"
                   ", e.g. x_cg, m, beam.ei[3]")
    p.set_defaults(func=run)


def run(args):
    from ..analysis import sensitivity
    from ._common import model_from_args

    if args.model != "fpm":
        raise ValueError(f"--model {args.model}: sensitivities are of the physics-based model's "
                         "vehicle parameters; use --model fpm")
    if len(set(args.wrt)) != len(args.wrt):
        dup = sorted({w for w in args.wrt if args.wrt.count(w) > 1})
        raise ValueError(f"--wrt names a parameter twice: {', '.join(dup)}")
    g3 = check_condition_args(args)
    if args.solver != "lm":
        raise ValueError(f"--solver {args.solver}: the sensitivity's trim uses lm only")
    model = model_from_args(args)
    kw = ({"velocity": args.velocity_fps} if args.velocity_fps is not None
          else {"mach": 8.0 if args.mach is None else args.mach})
    if g3 is not None:
        kw["guess"] = [*g3, *([0.0] * int(model.n_modes))]
    s = sensitivity(model, args.wrt, altitude=args.altitude_ft, max_steps=args.max_steps, **kw)
    from ..analysis._sensitivity import OUTPUT_UNITS

    out = {
        "trim": trim_dict(s.trim, model),
        "wrt": list(s.wrt),
        "values": s.values,
        "units": {k: OUTPUT_UNITS.get(k, "") for k in s.values},
        "outputs": {k: dict(zip(s.wrt, s.derivatives[k])) for k in s.values},
        "poles": s.poles,  # print_json: complex as [re, im], non-finite as null
        "dpoles": {n: s.dpoles[:, j] for j, n in enumerate(s.wrt)},
    }
    if args.json:
        print_json(out)
        return 0
    print_trim(s.trim, model)
    print("derivatives per unit of each parameter (units: `jaxhsv vehicle`); poles, zeros 1/s")
    print(s.table())
    return 0
