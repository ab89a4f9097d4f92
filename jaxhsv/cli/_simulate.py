"""``jaxhsv simulate``: nonlinear rollout from trim with a step or doublet input."""

import io
import os

import numpy as np

from ._common import atomic_write_text, print_json
from ._trimargs import add_condition_args, solve_trim, trim_dict


def add_parser(subparsers):
    p = subparsers.add_parser(
        "simulate",
        help="nonlinear rollout from trim with a step or doublet on delta_e or phi",
        description="Trim, then integrate the nonlinear equations of motion (diffrax, fixed "
        "step) with a step or doublet on one input; writes a CSV and a figure. Leaving the "
        "valid envelope is reported.",
    )
    add_condition_args(p)
    p.add_argument("--duration", type=float, default=10.0, help="seconds (default 10)")
    p.add_argument("--dt", type=float, default=0.01, help="step [s] (default 0.01)")
    p.add_argument("--input", choices=["step", "doublet", "none"], default="step")
    p.add_argument("--channel", choices=["delta_e", "phi"], default="delta_e")
    p.add_argument("--amplitude", type=float, default=0.5,
                   help="input amplitude: degrees for delta_e, absolute for phi (default 0.5)")
    p.add_argument("--t-on", type=float, default=1.0, help="input start [s]")
    p.add_argument("--width", type=float, default=1.0, help="doublet half-width [s]")
    p.add_argument("--csv", default="simulation.csv", help="CSV output path")
    p.add_argument("--figure", default="simulation.png", help="figure path ('' to skip)")
    p.set_defaults(func=run)


def run(args):

    from .._validate import check_finite, check_range
    from ..dynamics import describe_sim, doublet_input, simulate, step_input

    check_range("--duration", args.duration, 0.0, None, lo_open=True, unit="s")
    check_range("--dt", args.dt, 0.0, args.duration, lo_open=True, unit="s")
    for flag, v in (("--amplitude", args.amplitude), ("--t-on", args.t_on),
                    ("--width", args.width)):
        check_finite(flag, v)
    model, r = solve_trim(args)
    if not bool(r.converged):
        raise ValueError("cannot simulate from trim: " + r.message())
    ch = 0 if args.channel == "delta_e" else 1
    amp = float(np.radians(args.amplitude)) if ch == 0 else float(args.amplitude)
    base = r.u
    if args.input == "step":
        fn = lambda t: step_input(t, t_on=args.t_on, amplitude=amp, channel=ch, base=base)
    elif args.input == "doublet":
        fn = lambda t: doublet_input(t, t_on=args.t_on, width=args.width, amplitude=amp,
                                     channel=ch, base=base)
    else:
        fn = None
    n_steps = max(1, int(round(args.duration / args.dt)))
    n_save = min(n_steps, 2000) + 1
    sol = simulate(model, r.x, args.duration, inputs=base if fn is None else fn,
                   dt=args.dt, n_save=n_save)
    names = list(sol.state_names) + ["delta_e", "phi"]
    data = np.column_stack([np.asarray(sol.ts), np.asarray(sol.xs), np.asarray(sol.us)])
    buf = io.StringIO()
    msgs = "; ".join(describe_sim(sol.result))
    buf.write(f"# jaxhsv simulate: model={args.model} vehicle={args.vehicle}; units ft, s, rad; "
              f"result={int(sol.result)} ({msgs})\n")
    np.savetxt(buf, data, delimiter=",", header=",".join(["t"] + names), comments="",
               fmt="%.12g")
    atomic_write_text(args.csv, buf.getvalue())
    fig = None
    if args.figure:
        from ..plotting.linear import plot_response

        fig = os.fspath(plot_response(sol, args.figure,
                                      title=f"{args.model}: {args.input} on {args.channel}"))
    out = {
        "trim": trim_dict(r, model),
        "result": int(sol.result),
        "messages": describe_sim(sol.result),
        "t_exit": None if not np.isfinite(float(sol.t_exit)) else float(sol.t_exit),
        "regime": int(sol.regime),
        "final_state": dict(zip(sol.state_names, np.asarray(sol.xs[-1]).tolist())),
        "csv": os.fspath(args.csv),
        "figure": fig,
    }
    if args.json:
        print_json(out)
    else:
        print(r.message())
        print(f"rollout {args.duration:g} s: " + "; ".join(out["messages"])
              + ("" if out["t_exit"] is None else f" (first at t = {out['t_exit']:.3g} s)"))
        print(f"CSV: {out['csv']}" + (f"; figure: {fig}" if fig else ""))
    return 0 if int(sol.result) == 0 else 1
