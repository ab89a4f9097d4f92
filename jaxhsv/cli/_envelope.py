"""``jaxhsv envelope``: trims and linear models over a Mach x altitude grid (docs/analysis.md)."""

import os
import time

from ._common import add_vehicle_arg, check_output_path as _check_out, model_from_args, print_json
from ._trimargs import MODELS


def add_parser(subparsers):
    p = subparsers.add_parser(
        "envelope",
        help="trim and linearise over a Mach x altitude grid; one .npz (+ .mat, maps)",
        description=(
            "Trim the model over an NM x NH grid of Mach (LO..HI) and altitude (LO..HI ft) in "
            "one compiled call, and at every converged point take the linear model (A, B, C, "
            "D), its poles, the modes (short period, phugoid, altitude, flexible pairs) and the "
            "zeros delta_e -> V, gamma, h. Writes one .npz with a JSON header and provenance "
            "(atomically); --mat also writes a MATLAB file, --plot the maps. The grid is "
            "computed in chunks of altitude columns written to OUT.partial/ (--resume "
            "continues), which several processes can share (--local-processes N, or "
            "--coordinator/--num-processes/--process-id). Exit status 0 if at least one point "
            "trimmed, 1 if none did (or a process failed), 2 for bad input."
        ),
    )
    p.add_argument("--model", choices=MODELS, default="fpm", help="force model (default fpm)")
    p.add_argument(
        "--mach",
        type=float,
        nargs=2,
        required=True,
        metavar=("LO", "HI"),
        help="Mach range (each > 1)",
    )
    p.add_argument(
        "--altitude-ft",
        type=float,
        nargs=2,
        required=True,
        metavar=("LO", "HI"),
        help="altitude range [ft] (-16,404 ... 282,152)",
    )
    p.add_argument(
        "--grid",
        type=int,
        nargs=2,
        required=True,
        metavar=("NM", "NH"),
        help="number of Mach and altitude values (each >= 1; 1 takes LO)",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="output .npz file")
    add_vehicle_arg(p)
    p.add_argument(
        "--coeffs",
        metavar="FILE",
        help="with --model fitted-com: a coefficient file from `jaxhsv fit --out`",
    )
    p.add_argument("--mat", metavar="FILE", help="also write a MATLAB .mat file (scipy.io)")
    p.add_argument(
        "--plot",
        metavar="FILE",
        help="also write the maps (alpha, delta_e, phi, short period, phugoid, zeros)",
    )
    p.add_argument(
        "--float32",
        action="store_true",
        help="trim and linearise in float32 (the GPU path; accuracy in docs/data.md)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print a JSON summary (n_points, n_converged, failures, points, file)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the finished chunks in OUT.partial/ of an interrupted run",
    )
    p.add_argument(
        "--chunk-altitudes",
        type=int,
        metavar="K",
        help="altitude columns per chunk (default: about 64 points; a grid that "
        "small is one chunk)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line (--local-processes)")
    from ._distargs import add_arguments

    add_arguments(p)
    p.set_defaults(func=run)


def _axis(flag, lo, hi, n, vmin, vmin_open, vmax, unit=""):
    import numpy as np

    from .._contracts.validate import check_range

    if n < 1:
        raise ValueError(f"--grid: {n} {flag} values requested; give at least 1")
    check_range(flag, np.array([lo, hi]), vmin, vmax, lo_open=vmin_open, unit=unit)
    if lo > hi:
        raise ValueError(f"{flag} LO HI = {lo:g} {hi:g}: LO must not exceed HI")
    if lo == hi and n > 1:
        raise ValueError(
            f"{flag} LO HI = {lo:g} {hi:g} with {n} values: give LO < HI or a grid of 1"
        )
    return np.linspace(lo, hi, n) if n > 1 else np.array([lo])


def run(args):
    from ._distargs import run_reporting_failures

    return run_reporting_failures("envelope", _run, args)


def _run(args):
    import shutil

    from ..analysis import linearize_envelope_chunked, save_envelope, save_envelope_mat
    from ..analysis._envelope import default_chunk_altitudes, envelope_chunks, envelope_provenance
    from ._distargs import check_arguments, group_from_arguments, launch_from_arguments

    machs = _axis("--mach", *args.mach, args.grid[0], 1.0, True, None)
    alts = _axis(
        "--altitude-ft", *args.altitude_ft, args.grid[1], -16404.0, False, 282152.0, unit="ft"
    )
    _check_out("--out", args.out)
    _check_out("--mat", args.mat, {"mat"})
    if args.plot:
        from matplotlib.backend_bases import FigureCanvasBase

        _check_out("--plot", args.plot, set(FigureCanvasBase.get_supported_filetypes()))
    paths = [p for p in (args.out, args.mat, args.plot) if p]
    if len(set(map(os.path.abspath, paths))) != len(paths):
        raise ValueError("--out, --mat and --plot must be different files")
    check_arguments(args)
    if args.chunk_altitudes is not None and args.chunk_altitudes < 1:
        raise ValueError(f"--chunk-altitudes={args.chunk_altitudes} must be >= 1")
    k = (
        default_chunk_altitudes(machs.size, alts.size)
        if args.chunk_altitudes is None
        else min(args.chunk_altitudes, alts.size)
    )
    pdir = os.fspath(args.out) + ".partial"
    if args.local_processes is not None:
        model = model_from_args(args, coeffs=args.coeffs)
        del model  # built here only to check the model options before any process starts
        return launch_from_arguments("envelope", args, pdir, len(envelope_chunks(alts.size, k)))
    group = group_from_arguments(args)  # before any JAX computation
    model = model_from_args(args, coeffs=args.coeffs)

    options = {
        "model": args.model,
        "vehicle": args.vehicle if args.model == "fpm" else None,
        "vehicle_set": list(args.set) if args.model == "fpm" else None,
        "coeffs": os.path.abspath(args.coeffs) if args.coeffs else None,
        "mach_range": list(args.mach),
        "altitude_ft_range": list(args.altitude_ft),
        "grid": list(args.grid),
        "dtype": "float32" if args.float32 else "float64",
    }
    t0 = time.perf_counter()
    env = linearize_envelope_chunked(
        model,
        machs,
        alts,
        partial_dir=pdir,
        resume=args.resume,
        chunk_altitudes=k,
        group=group,
        fingerprint_extra=options,
        dtype="float32" if args.float32 else None,
    )
    wall = time.perf_counter() - t0
    if env is None:  # not process 0: it writes the files and reports
        import sys

        print(f"process {group.process_id} of {group.num_processes}: done", file=sys.stderr)
        return 0
    prov = envelope_provenance(
        model,
        machs,
        alts,
        options={**options, "chunk_altitudes": k},
        extra={"wall_s": wall, "n_processes": group.num_processes},
    )
    written = []
    try:
        written.append(save_envelope(args.out, env, prov))
        if args.mat:
            written.append(save_envelope_mat(args.mat, env, prov))
        if args.plot:
            from ..plotting.envelope import plot_envelope_maps

            written.append(
                os.fspath(
                    plot_envelope_maps(env, args.plot, title=f"jaxhsv envelope, model {args.model}")
                )
            )
    except OSError as exc:
        for p in written:  # all or nothing: no partial set of outputs
            if os.path.exists(p):
                os.unlink(p)
        raise ValueError(f"cannot write {exc.filename or args.out}: {exc.strerror or exc}") from exc
    shutil.rmtree(pdir, ignore_errors=True)
    if args.json:
        out = env.summary()
        out["file"] = os.fspath(args.out)
        print_json(out)
    else:
        _print_text(env, args, wall, written)
    return 0 if env.n_converged else 1


def _print_text(env, args, wall, written):
    import numpy as np

    ok = env.converged
    print(
        f"envelope: {env.n_converged} of {ok.size} points trimmed (Mach {args.mach[0]:g}-"
        f"{args.mach[1]:g}, {args.altitude_ft[0]:,.0f}-{args.altitude_ft[1]:,.0f} ft, grid "
        f"{args.grid[0]} x {args.grid[1]}) in {wall:.1f} s"
    )
    if env.n_converged:

        def rng(a, what):
            a = a[ok & np.isfinite(a)]
            pos = a[a > 0]
            s = f"{what}: > 0 at {pos.size} of {a.size} trimmed points"
            return s + (f" ({pos.min():+.4g} ... {pos.max():+.4g} 1/s)" if pos.size else "")

        print("  " + rng(env.short_period_pole, "short-period pole"))
        print("  " + rng(env.phugoid_real, "phugoid real part"))
        for pair in (("delta_e", "V"), ("delta_e", "gamma"), ("delta_e", "h")):
            print("  " + rng(env.rightmost_zero(pair), f"zero {pair[0]}->{pair[1]}"))
    for f in env.failures():
        print(f"  not trimmed at Mach {f['mach']:.4g}, {f['altitude_ft']:,.0f} ft: {f['reason']}")
    for p in written:
        print(f"wrote {p}")
