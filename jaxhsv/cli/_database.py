"""``jaxhsv database``: generate an aerodynamic database (sharded, chunked, resumable)."""

import json
import os
import sys

from ._common import (
    add_vehicle_arg,
    check_output_path,
    check_vehicle_applies,
    print_json,
    vehicle_from_args,
)


MODELS = ("fpm", "paper-com", "parker-com", "fitted-com")


def add_parser(subparsers):
    p = subparsers.add_parser(
        "database",
        help="generate an aerodynamic database over a sampling design (paper Table 1)",
        description=(
            "Evaluate a model over a sampling design in fixed-size chunks (jit + vmap, sharded "
            "over this process's JAX devices), writing each chunk to OUT.partial/ as it "
            "finishes; --resume continues an interrupted run. Several processes or hosts share "
            "the chunks with --local-processes N or --coordinator/--num-processes/--process-id "
            "(jax.distributed). The result is a .npz with a JSON header (docs/data.md)."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--preset",
        choices=["table1"],
        help="the paper's Table 1 ranges, eta and eta_dot in the model's normalisation "
        "(docs/data.md section 1)",
    )
    src.add_argument("--spec", help="JSON design file (docs/data.md)")
    p.add_argument("--samples", type=int, help="number of samples (not needed for grid specs)")
    p.add_argument("--out", required=True, help="output .npz file")
    p.add_argument("--seed", type=int, default=None, help="design seed (default: the spec's / 0)")
    p.add_argument(
        "--method",
        choices=["halton", "lhs", "uniform"],
        default=None,
        help="sampling method for --preset (default halton)",
    )
    p.add_argument(
        "--speed",
        choices=["V", "Ma"],
        default="V",
        help="--preset: sample V over 7500-11000 ft/s (Table 1) or Mach over --mach",
    )
    p.add_argument("--mach", type=float, nargs=2, default=(7.5, 11.0), metavar=("LO", "HI"))
    p.add_argument(
        "--altitude",
        type=float,
        nargs="+",
        default=(70000.0, 100000.0),
        metavar="H",
        help="--preset: altitude range LO HI [ft], or one fixed value",
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted run")
    p.add_argument("--model", choices=MODELS, default="fpm", help="force model (default fpm)")
    add_vehicle_arg(p)
    p.add_argument("--chunk-size", type=int, default=4096, help="samples per compiled call")
    p.add_argument("--float32", action="store_true", help="compute in float32")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    from ._distargs import add_arguments

    add_arguments(p)
    p.set_defaults(func=run)


def make_model(name, vehicle="calibrated"):
    """The named model (``fpm``, ``paper-com``, ``parker-com``, ``fitted-com``); ``vehicle``: a
    `jaxhsv.vehicle.Vehicle`, 'calibrated', 'literature' or a vehicle file (fpm only)."""
    try:
        from ..models.registry import get_model

        return get_model(name, vehicle=vehicle)
    except ImportError:
        pass
    if name == "fpm":
        from ..models.fpm import PhysicsModel
        from ..vehicle import load_vehicle

        return PhysicsModel(load_vehicle(vehicle))
    if name == "paper-com":
        from ..models.com import paper_com

        return paper_com()
    if name == "fitted-com":
        from ..models.com import fitted_com

        return fitted_com()
    if name == "parker-com":
        from ..models.parker import ParkerCOM

        return ParkerCOM()
    raise ValueError(f"--model {name!r} is not one of {MODELS}")


def _model(args):
    check_vehicle_applies(args, args.model)
    return make_model(args.model, vehicle_from_args(args) if args.model == "fpm" else "calibrated")


def run(args):
    from ._distargs import check_arguments, run_reporting_failures

    check_arguments(args)
    return run_reporting_failures("database", _run, args)


def _run(args):
    import numpy as np

    from ..data import Design, generate_to_file, table1
    from ..data.generate import _chunk_bounds, partial_dir
    from ._distargs import group_from_arguments, launch_from_arguments

    if args.samples is not None and args.samples < 1:
        raise ValueError(f"--samples={args.samples} must be >= 1")
    if args.chunk_size < 1:
        raise ValueError(f"--chunk-size={args.chunk_size} must be >= 1")
    _check_out(args.out)
    if args.spec:
        if not os.path.exists(args.spec):
            raise ValueError(f"--spec {args.spec}: no such file")
        design = Design.load(args.spec)
        if args.method:
            design = design.replace(method=args.method)
    else:
        from .._contracts.validate import check_range

        alt = args.altitude[0] if len(args.altitude) == 1 else tuple(args.altitude[:2])
        if len(args.altitude) > 2:
            raise ValueError("--altitude takes one value (fixed) or two (LO HI)")
        check_range("--altitude", args.altitude, -16404.0, 282152.0, unit="ft")
        if args.speed == "Ma":
            check_range("--mach", args.mach, 1.0, None, lo_open=True)
        design = table1(
            speed=args.speed, mach=tuple(args.mach), altitude=alt, method=args.method or "halton"
        )
    if args.seed is not None:
        design = design.replace(seed=args.seed)
    if design.method != "grid" and args.samples is None:
        raise ValueError(f"--samples is required for a {design.method!r} design")
    if args.local_processes is not None:
        model = _model(args)
        del model  # built here only to check the model options before any process starts
        _check_out(args.out)
        n_chunks = len(_chunk_bounds(design.size(args.samples), args.chunk_size))
        return launch_from_arguments("database", args, partial_dir(args.out), n_chunks)
    group = group_from_arguments(args)  # before any JAX computation
    model = _model(args)
    rep = generate_to_file(
        model,
        design,
        args.samples,
        out=args.out,
        resume=args.resume,
        chunk_size=args.chunk_size,
        dtype=np.float32 if args.float32 else None,
        progress=not args.quiet,
        group=group,
    )
    if not group.is_main:  # process 0 reports the run
        print(
            f"process {group.process_id} of {group.num_processes}: {rep.chunks_computed} "
            f"chunks computed, {rep.chunks_skipped} resumed",
            file=sys.stderr,
        )
        return 0
    summary = {
        "out": rep.path,
        "model": args.model,
        "vehicle": args.vehicle if args.model == "fpm" else None,
        "vehicle_set": list(args.set) if args.model == "fpm" else None,
        "n_samples": rep.n_samples,
        "n_invalid": rep.n_invalid,
        "chunks": {
            "total": rep.chunks_total,
            "computed": rep.chunks_computed,
            "resumed": rep.chunks_skipped,
        },
        "compile_s": rep.compile_s,
        "run_s": rep.run_s,
        "samples_per_s": rep.samples_per_s,
        "n_devices": rep.n_devices,
        "n_processes": group.num_processes,
        "design": design.to_dict(),
    }
    if args.json:
        print_json(summary)
    else:
        print(
            f"wrote {rep.path}: {rep.n_samples} samples ({rep.n_invalid} invalid), "
            f"{rep.chunks_computed} chunks computed, {rep.chunks_skipped} resumed, "
            f"{rep.n_devices} device(s), compile {rep.compile_s:.1f} s, "
            f"{rep.samples_per_s:.0f} samples/s"
        )
        print("design:", json.dumps(design.to_dict()))
    return 0


def _check_out(path):
    check_output_path("--out", path)
