"""``jaxhsv vehicle``: show, change and save the vehicle's parameters (docs/vehicle.md)."""

import os

from ._common import (
    add_vehicle_arg,
    check_output_path,
    print_json,
    vehicle_from_args,
    vehicle_label,
)


def add_parser(subparsers):
    p = subparsers.add_parser(
        "vehicle",
        help="every vehicle parameter with value, unit and source; write a vehicle file",
        description=(
            "Print every parameter of the vehicle (--vehicle, changed by --set) with its "
            "value, unit, source tag and valid range, the derived quantities and the aliases. "
            "--write PATH saves a vehicle file that --vehicle PATH loads back bit for bit "
            "(docs/vehicle.md)."
        ),
    )
    add_vehicle_arg(p)
    p.add_argument("--write", metavar="PATH",
                   help="write the vehicle as a vehicle file (a change to --base)")
    p.add_argument("--base", choices=("calibrated", "literature"), default=None,
                   help="base of the written file (default: the base of --vehicle)")
    p.add_argument("--full", action="store_true",
                   help="with --write: write every parameter, not only those that differ from "
                        "the base")
    p.add_argument("--json", action="store_true",
                   help='print {"parameters": {NAME: {"value", "unit", "source", ...}}, ...}')
    p.set_defaults(func=run)


def _base_of(spec) -> str:
    from ..vehicle import BASES, read_vehicle_file

    if spec in BASES:
        return spec
    base, _ = read_vehicle_file(spec)
    return base


def _fmt(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.10g}" for x in v) + "]"
    if isinstance(v, int):
        return str(v)
    return f"{v:.10g}"


def run(args):
    from ..vehicle import MASSES_STATEMENT, describe_vehicle, save_vehicle

    veh = vehicle_from_args(args)  # every check runs before anything is written
    base = _base_of(args.vehicle)
    info = describe_vehicle(veh, base=base)
    written = None
    if args.write:
        if os.path.isdir(args.write):
            raise ValueError(f"--write {args.write!r} is a folder; give a file path")
        check_output_path("--write", args.write)
        written = os.path.abspath(os.fspath(
            save_vehicle(veh, args.write, base=args.base or base, full=args.full)))
    if args.json:
        out = {"vehicle": args.vehicle, "vehicle_set": list(args.set), "base": base, **info,
               "masses": MASSES_STATEMENT, "written": written}
        print_json(out)
        return 0
    print(f"vehicle {vehicle_label(args)} (base {base}); values in the units shown, angles rad")
    rows = [(k, _fmt(d["value"]), d["unit"], d["source"], d["range"])
            for k, d in info["parameters"].items()]
    head = ("parameter", "value", "unit", "source", "valid range")
    w = [max(len(r[i]) for r in [head, *rows]) for i in range(4)]
    for r in [head, *rows]:
        print(f"{r[0]:<{w[0]}}  {r[1]:>{w[1]}}  {r[2]:<{w[2]}}  {r[3]:<{w[3]}}  {r[4]}")
    print("derived (not settable):")
    for k, d in info["derived"].items():
        print(f"  {k} = {_fmt(d['value'])} {d['unit']}: {d['description']}")
    print("aliases: " + ", ".join(f"{a} = {n}" for a, n in info["aliases"].items()))
    print("source: [set] changed from the base; [calibrated] from the calibration; [lit] "
          "literature; [parker] Parker et al. 2007; [ours] this project's choice")
    print(MASSES_STATEMENT)
    if written:
        print(f"wrote {written}")
    return 0
