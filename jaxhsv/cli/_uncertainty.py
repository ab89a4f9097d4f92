"""``jaxhsv uncertainty``: trim, poles and modes over sampled vehicles (docs/analysis.md,
"Uncertainty sweeps")."""

import json
import math
import os
import time

from ._common import add_vehicle_arg, print_json, to_jsonable, vehicle_from_args


def add_parser(subparsers):
    p = subparsers.add_parser(
        "uncertainty",
        help="trim, poles and modes over N vehicles sampled within +-PCT %% of parameters",
        description=(
            "Sample N vehicles, each --vary NAME=PCT parameter uniform within +-PCT % of the "
            "base vehicle's value (--vehicle, --set), and trim, linearise and classify the modes "
            "of every one at one flight condition in compiled chunks (jaxhsv.analysis."
            "vehicle_sweep). Reports the short-period unstable root, the phugoid's real part, "
            "the altitude root and every flexible mode's frequency and damping; --out writes "
            "every sample (.npz, atomically), --plot the poles and histograms. Re-run sample i "
            "alone with --set NAME=VALUE from the file's names/samples. Exit status 0 if at "
            "least one sample trimmed, 1 if none did, 2 for bad input."
        ),
    )
    p.add_argument("--model", choices=("fpm",), default="fpm",
                   help="the physics model (the only one built from the vehicle's parameters)")
    p.add_argument("--mach", type=float, required=True, help="flight Mach number (> 1)")
    p.add_argument("--altitude-ft", type=float, default=85000.0,
                   help="geometric altitude [ft] (default 85,000)")
    p.add_argument("--samples", type=int, required=True, metavar="N",
                   help="number of sampled vehicles (>= 1)")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=PCT",
                   help="vary a scalar vehicle parameter uniformly within +-PCT %% of its value "
                        "(repeatable; names of `jaxhsv vehicle`, e.g. x_cg=1 m=5 beam.ei=10)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_vehicle_arg(p)
    p.add_argument("--out", metavar="FILE.npz", help="write every sample to this .npz")
    p.add_argument("--plot", metavar="FILE.png", help="write the s-plane and the histograms")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary (strict JSON: null for missing numbers)")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished chunks of an interrupted run (in FILE.npz.partial/)")
    p.add_argument("--chunk-size", type=int, default=None, metavar="K",
                   help="vehicles per compiled call (default 64; every chunk runs one program)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def parse_vary(items) -> dict:
    """``["x_cg=2", "m=5"]`` -> ``{"x_cg": 2.0, "m": 5.0}`` (names resolved); ValueError with
    one line for a malformed item, an unknown or non-scalar name, a non-numeric or non-positive
    percentage, or a name given twice."""
    from ..analysis._sweep import resolve_vary
    from ..vehicle._params import resolve_name

    out, given = {}, {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--vary {item!r} must be NAME=PCT (e.g. x_cg=2 for +-2 %)")
        name, text = (s.strip() for s in item.split("=", 1))
        if not name:
            raise ValueError(f"--vary {item!r} has no NAME (expected NAME=PCT, e.g. x_cg=2)")
        try:
            resolved = resolve_name(name)
            resolve_vary({resolved: 1.0})  # a scalar parameter
        except ValueError as exc:
            raise ValueError(f"--vary {item}: {str(exc).removeprefix('vary: ')}") from None
        try:
            pct = float(text)
        except ValueError:
            raise ValueError(f"--vary {item}: PCT {text!r} is not a number (a half-width in "
                             "percent, > 0)") from None
        if not math.isfinite(pct) or pct <= 0:
            raise ValueError(f"--vary {item}: PCT must be finite and > 0 (a half-width in "
                             "percent)")
        if resolved in out:
            raise ValueError(f"--vary {item}: {resolved} is already varied (--vary "
                             f"{given[resolved]}); give each parameter once")
        out[resolved] = pct
        given[resolved] = item
    return out


def _check_out(flag, path, suffixes):
    from ._envelope import _check_out as check

    check(flag, path, suffixes)


def plan(args):
    """Check the arguments and sample the vehicles: (samples, batch, record), where ``batch``
    holds the nominal vehicle in row 0 and the samples after it, and ``record`` the arguments
    a resumed run must repeat."""
    from ..analysis._sweep import CHUNK_SIZE, sample_vehicles, stack_vehicles

    vary = parse_vary(args.vary)
    if args.samples < 1:
        raise ValueError(f"--samples {args.samples} must be >= 1")
    if args.chunk_size is None:
        args.chunk_size = CHUNK_SIZE
    if args.chunk_size < 1:
        raise ValueError(f"--chunk-size {args.chunk_size} must be >= 1")
    _check_out("--out", args.out, {"npz"})
    if args.plot:
        from matplotlib.backend_bases import FigureCanvasBase

        _check_out("--plot", args.plot, set(FigureCanvasBase.get_supported_filetypes()))
        if args.out and os.path.abspath(args.out) == os.path.abspath(args.plot):
            raise ValueError("--out and --plot must be different files")
    if args.resume and not args.out:
        raise ValueError("--resume needs --out FILE.npz (the finished chunks are kept in "
                         "FILE.npz.partial/)")
    base = vehicle_from_args(args)
    smp = sample_vehicles(base, vary, args.samples, args.seed)
    # Row 0 is the nominal vehicle: same program, same chunks (the figure marks it).
    batch = _concat(stack_vehicles([base]), smp.vehicles)
    record = {
        "model": args.model,
        "mach": args.mach,
        "altitude_ft": args.altitude_ft,
        "samples": args.samples,
        "vary": [[k, v] for k, v in vary.items()],
        "seed": args.seed,
        "vehicle": os.path.abspath(args.vehicle) if os.path.exists(args.vehicle)
        else args.vehicle,
        "set": list(args.set or []),
        "chunk_size": args.chunk_size,
    }
    return smp, batch, record


def run(args):
    from ..analysis._sweep import vehicle_sweep

    smp, batch, record = plan(args)
    pdir = os.fspath(args.out) + ".partial" if args.out else None
    t0 = time.perf_counter()
    res = vehicle_sweep(batch, mach=args.mach, altitude=args.altitude_ft,
                        chunk_size=args.chunk_size,
                        progress=False if args.quiet else None, partial_dir=pdir,
                        resume=args.resume, arguments=record)
    wall = time.perf_counter() - t0
    nominal, samples = res.take(slice(0, 1)), res.take(slice(1, None))
    summary = samples.summary()
    failures = []
    for f in samples.failures():
        i = f["index"]
        failures.append({**f, "set": [f"{k}={float(smp.values[i, j])!r}"
                                      for j, k in enumerate(smp.names)]})
    written = []
    try:
        if args.out:
            written.append(_write_npz(args.out, samples, nominal, smp, record, failures))
        if args.plot:
            from ..plotting.uncertainty import plot_uncertainty

            title = (f"jaxhsv uncertainty: Mach {args.mach:g}, {args.altitude_ft:,.0f} ft, "
                     f"{args.samples} samples")
            written.append(os.fspath(plot_uncertainty(samples, args.plot, nominal=nominal,
                                                      names=smp.names, title=title)))
    except OSError as exc:
        for p in written:  # all or nothing
            if os.path.exists(p):
                os.unlink(p)
        raise ValueError(f"cannot write {exc.filename or args.out}: {exc.strerror or exc}") from exc
    if pdir is not None:
        import shutil

        shutil.rmtree(pdir, ignore_errors=True)
    out = {
        "n_samples": samples.n_samples,
        "n_converged": samples.n_converged,
        "failures": failures,
        "summary": summary["quantities"],
        "fraction_phugoid_unstable": summary["fraction_phugoid_unstable"],
        "nominal": {k: float(v[0]) for k, v in nominal.quantities().items()},
        "nominal_converged": bool(nominal.converged[0]),
        "names": list(smp.names),
        "percent": [float(x) for x in smp.percent],
        "chunks": {"computed": res.chunks_computed, "skipped": res.chunks_skipped},
        "wall_s": wall,
        "file": os.fspath(args.out) if args.out else None,
    }
    if args.json:
        print_json(out)
    else:
        _print_text(out, args, written)
    return 0 if samples.n_converged else 1


def _concat(a, b):
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    return jax.tree_util.tree_map(
        lambda x, y: jnp.concatenate([x, y]) if eqx.is_array(x) else x, a, b)


def _write_npz(path, samples, nominal, smp, record, failures):
    """Every sample's arrays, the sampled values and the nominal's results (``nominal_*``), in
    one .npz written atomically (docs/analysis.md, "Uncertainty sweeps")."""
    import jax
    import numpy as np

    import jaxhsv

    from ..runtime._io import atomic_path

    arrays = samples.arrays()
    data = {
        "names": np.array(smp.names, dtype=str),
        "samples": np.asarray(smp.values, float),
        "nominal_values": np.asarray(smp.nominal, float),
        "percent": np.asarray(smp.percent, float),
        **arrays,
        **{f"nominal_{k}": v[0] for k, v in nominal.arrays().items() if k != "mode_names"},
        "header": np.array(json.dumps(to_jsonable({
            "format": "jaxhsv-uncertainty", "format_version": 1,
            "arguments": record, "failures": failures,
            "velocity_fps": samples.V, "altitude_ft": samples.h,
            "package_version": jaxhsv.__version__, "jax_version": jax.__version__,
        }), sort_keys=True)),
    }
    with atomic_path(path, ".npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, **data)
    return os.fspath(path)


def _print_text(out, args, written):
    print(f"uncertainty: {out['n_converged']} of {out['n_samples']} samples trimmed at Mach "
          f"{args.mach:g}, {args.altitude_ft:,.0f} ft (varied: "
          + ", ".join(f"{n} +-{p:g}%" for n, p in zip(out["names"], out["percent"]))
          + f") in {out['wall_s']:.1f} s")
    print(f"  {'quantity':24s} {'nominal':>12s} {'mean':>12s} {'std':>11s} {'min':>12s} "
          f"{'max':>12s}")

    def fmt(x, w=12):
        return f"{x:{w}.5g}" if x is not None and math.isfinite(x) else f"{'-':>{w}s}"

    for k, s in out["summary"].items():
        print(f"  {k:24s} {fmt(out['nominal'].get(k))} {fmt(s['mean'])} {fmt(s['std'], 11)} "
              f"{fmt(s['min'])} {fmt(s['max'])}")
    frac = out["fraction_phugoid_unstable"]
    if frac is not None:
        print(f"  phugoid unstable in {100 * frac:.1f} % of the trimmed samples")
    for f in out["failures"]:
        print(f"  sample {f['index']} not trimmed ({f['code']}): re-run with "
              + " ".join(f"--set {s}" for s in f["set"]))
    for p in written:
        print(f"wrote {p}")
