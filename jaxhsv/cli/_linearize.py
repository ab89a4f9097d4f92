"""``jaxhsv linearize``: A, B at trim, poles, zeros and modes (docs/contract.md §10)."""

import os

import numpy as np

from ..analysis._linear import OUTPUTS
from ..dynamics._eom import INPUTS
from ._common import print_json
from ._trimargs import add_condition_args, print_trim, solve_trim, trim_dict


def add_parser(subparsers):
    p = subparsers.add_parser(
        "linearize",
        help="linearise at trim: A, B, poles, transmission zeros, modes",
        description="Linearise the equations of motion at the trim (jax.jacfwd), with poles, "
        "SISO transmission zeros for inputs delta_e, phi and outputs V, h, gamma, alpha, and "
        "the classified modes (docs/contract.md §10). JSON: every mode has 'stable' and 'max_real_part', and "
        "'stability' maps mode name -> stable.",
    )
    add_condition_args(p)
    p.add_argument("--plot", metavar="PATH", help="write the pole-zero map (paper Figure 9)")
    p.add_argument("--input", default="delta_e", choices=INPUTS,
                   help="input of the printed and plotted zeros (default delta_e)")
    p.add_argument("--output", default="V", choices=OUTPUTS,
                   help="output of the printed and plotted zeros (default V)")
    p.add_argument("--check-fd", action="store_true",
                   help="also compare A, B with a central-difference Jacobian "
                   "(fd_max_rel_diff; 30 more calls of the compiled kernel, no new compile)")
    p.set_defaults(func=run)


def compute(model, r, check_fd=False):
    from ..analysis import classify_modes, linearize, poles, transmission_zeros

    ss = linearize(model, r, check=check_fd)
    zeros = {}
    for i in ss.inputs:
        for o in ss.outputs:
            z = transmission_zeros(ss, i, o)
            zeros[f"{i}->{o}"] = [[float(v.real), float(v.imag)] for v in z]
    p = poles(ss)
    modes = [_mode_dict(m) for m in classify_modes(ss)]
    return ss, {
        "states": list(ss.states),
        "inputs": list(ss.inputs),
        "outputs": list(ss.outputs),
        "A": np.asarray(ss.A).tolist(),
        "B": np.asarray(ss.B).tolist(),
        "C": np.asarray(ss.C).tolist(),
        "poles": [[float(v.real), float(v.imag)] for v in p],
        "zeros": zeros,
        "modes": modes,
        "stability": {m["name"]: m["stable"] for m in modes},
        "fd_max_rel_diff": float(ss.fd_max_rel_diff) if check_fd else None,
        "trim": trim_dict(r, model),
    }


def _figure_types():
    from matplotlib.backend_bases import FigureCanvasBase

    return set(FigureCanvasBase.get_supported_filetypes())


def _mode_dict(mode):
    """A classified mode as JSON, with ``stable`` (every eigenvalue has Re < 0) and
    ``max_real_part`` [1/s]: how far the least stable eigenvalue is from the imaginary axis, so a
    reader can tell a clearly stable mode from one that sits on the axis (the FPM's phugoid at
    Table 7 has Re ~ -2e-5 1/s: stable, but only just; docs/analysis.md)."""
    d = mode.to_dict()
    d["max_real_part"] = max(e[0] for e in d["eigenvalues"])
    return d


def run(args):
    if args.plot:
        from ._common import check_output_path as _check_out

        _check_out("--plot", args.plot, _figure_types())
    model, r = solve_trim(args)
    if not bool(r.converged):
        raise ValueError("cannot linearise: " + r.message(cli=True, model=model))
    ss, out = compute(model, r, check_fd=args.check_fd)
    if args.plot:
        from ..plotting.linear import plot_pole_zero

        out["figure"] = os.fspath(plot_pole_zero(ss, args.input, args.output, args.plot))
    if args.json:
        print_json(out)
        return 0
    print_trim(r, model)
    print("poles [1/s]:")
    for re, im in out["poles"]:
        print(f"  {re:+.6g} {im:+.6g}j")
    for m in out["modes"]:
        ev = ", ".join(f"{a:+.4g}{b:+.4g}j" for a, b in m["eigenvalues"])
        dom = ", ".join(s for s, _ in m["dominant_states"])
        print(f"  {m['name']:>12}: {ev}  (omega {m['frequency_rad_s']:.4g} rad/s, "
              f"zeta {m['damping']:.3g}; {'stable' if m['stable'] else 'UNSTABLE'}; {dom})")
    print(f"zeros {args.input}->{args.output}: "
          + ", ".join(f"{a:+.5g}{b:+.5g}j" for a, b in out["zeros"][f"{args.input}->{args.output}"]))
    if args.check_fd:
        print(f"AD vs central-difference Jacobian: max rel diff {out['fd_max_rel_diff']:.2e}")
    if args.plot:
        print(f"figure: {out['figure']}")
    return 0
