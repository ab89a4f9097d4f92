"""`jaxhsv reproduce`: the paper's results recomputed, in one report."""

import os
import sys

from ._common import add_vehicle_arg


def add_parser(sub):
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's results on the default vehicle and write a report",
        description="Recompute every result of the paper (eq. 27, Figures 3-9, Tables 2-7, the "
        "section 4 stability findings, Parker's COM check) and write DIR/report.md, "
        "DIR/report.html, DIR/figures/*.png and DIR/results.json.",
    )
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.add_argument("--quick", action="store_true", help="small database; under a minute")
    add_vehicle_arg(p)
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.set_defaults(func=run)


def run(args):
    from jaxhsv.report.reproduce import reproduce

    from ._common import check_output_path

    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise ValueError(f"--out {args.out}: is a file; give a folder")
    check_output_path("--out", os.path.join(args.out, "report.md"))

    res = reproduce(args.out, quick=args.quick, vehicle=args.vehicle, progress=not args.quiet,
                    sets=args.set)
    report = os.path.join(os.path.abspath(args.out), "report.md")
    failed = [k for k, v in res["sections"].items() if v["status"] != "ok"]
    for k in failed:
        print(f"section {k} failed: {res['sections'][k]['error']}", file=sys.stderr)
    print(f"report: {report}")
    print(f"        {os.path.join(os.path.abspath(args.out), 'report.html')}")
    return 1 if failed else 0
