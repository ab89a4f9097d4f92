"""``jaxhsv modes``: natural frequencies, end slopes and the mode-shape figure of a beam."""

import os

import numpy as np

from ._common import add_vehicle_arg, print_json, vehicle_from_args, vehicle_label


def add_parser(subparsers):
    p = subparsers.add_parser(
        "modes",
        help="natural frequencies, Phi1/Phi2 and the mode-shape figure (paper Figure 3)",
        description=(
            "Assumed-modes free-free beam (paper §2.1, §3.1): the first three elastic "
            "frequencies, the mode slopes at the nose (Phi1) and tail (Phi2), and the flexible "
            "rotations dtau1, dtau2 at the paper's Table 7 eta. Writes the mode-shape figure."
        ),
    )
    add_vehicle_arg(p)
    p.add_argument("--json", action="store_true", help="print a JSON object instead of text")
    p.add_argument("--out-dir", default=".", help="folder for the figure (default: current)")
    p.add_argument("--no-figure", action="store_true", help="skip the figure")
    p.set_defaults(func=run)


def _beam(which, sets=None):
    """The structure of the vehicle ``which`` (calibrated | literature | a vehicle file) with
    ``sets`` (``["NAME=VALUE", ...]``) applied: its beam at the vehicle's mass m."""
    from ..vehicle import load_vehicle

    return load_vehicle(which, sets=sets).structure


def compute(which, sets=None):
    """Numbers printed by the command, as plain Python (for the CLI and its tests)."""
    import jax.numpy as jnp

    from ..structure import DELTA_TAU_PAPER_DEG, ETA_TABLE7, OMEGA_PAPER, modes

    md = modes(_beam(which, sets), n_modes=3)
    d1, d2 = md.delta_tau(jnp.asarray(ETA_TABLE7))
    return md, {
        "vehicle": which,
        "vehicle_set": list(sets or []),
        "omega": np.asarray(md.omega).tolist(),
        "omega_paper": list(OMEGA_PAPER),
        "phi_prime_nose": np.asarray(md.Phi1).tolist(),
        "phi_prime_tail": np.asarray(md.Phi2).tolist(),
        "eta": list(ETA_TABLE7),
        "delta_tau1_deg": float(np.degrees(d1)),
        "delta_tau2_deg": float(np.degrees(d2)),
        "delta_tau_paper_deg": list(DELTA_TAU_PAPER_DEG),
    }


def run(args):
    if not args.no_figure:
        from ._common import check_output_path as _check_out

        if os.path.exists(args.out_dir) and not os.path.isdir(args.out_dir):
            raise ValueError(f"--out-dir {args.out_dir}: is a file; give a folder")
        _check_out("--out-dir", os.path.join(args.out_dir, "modes.png"))
    beam = vehicle_from_args(args).structure
    md, out = compute(args.vehicle, args.set)
    label = vehicle_label(args)
    # Figure names: the built-in vehicle's name, else the file's stem (and "_set" with --set).
    tag = os.path.splitext(os.path.basename(args.vehicle))[0] + ("_set" if args.set else "")
    fig = dist = None
    if not args.no_figure:
        from ..plotting.modes import plot_beam_distributions, plot_mode_shapes

        path = os.path.join(args.out_dir, f"modes_{tag}.png")
        fig = os.fspath(plot_mode_shapes(md, path, title=f"Mode shapes, {label} beam"))
        path = os.path.join(args.out_dir, f"beam_{tag}.png")
        dist = os.fspath(plot_beam_distributions(beam, path, title=f"{label} beam"))
    out["figure"] = fig
    out["figure_distributions"] = dist
    if args.json:
        print_json(out)
        return 0
    print(f"Elastic modes of the {label} beam (assumed modes, mass-normalised, phi(0) > 0)")
    print(f"{'mode':>4} {'omega [rad/s]':>14} {'paper':>9} {'Phi1 [1/ft]':>13} {'Phi2 [1/ft]':>13}")
    for i in range(3):
        print(
            f"{i + 1:>4} {out['omega'][i]:14.4f} {out['omega_paper'][i]:9.4f} "
            f"{out['phi_prime_nose'][i]:13.6f} {out['phi_prime_tail'][i]:13.6f}"
        )
    print(
        f"at Table 7 eta {tuple(out['eta'])}: dtau1 = {out['delta_tau1_deg']:+.4f} deg "
        f"(paper {out['delta_tau_paper_deg'][0]:+.4f}), dtau2 = {out['delta_tau2_deg']:+.4f} deg "
        f"(paper {out['delta_tau_paper_deg'][1]:+.4f})"
    )
    print(
        "(Phi in rad per unit eta, i.e. (slug/ft)^-1/2 / ft; see docs/structure.md for why "
        "dtau differs from the paper)"
    )
    if fig:
        print(f"figure: {fig}")
        print(f"mass/stiffness figure: {dist}")
    return 0
