"""``jaxhsv simulate``: nonlinear rollout from trim with a step or doublet input."""

import io
import os

import numpy as np

from ._common import atomic_write_text, print_json, vehicle_label
from ._trimargs import add_condition_args, check_condition_args, print_trim, solve_trim, trim_dict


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
    p.add_argument("--dt", type=float, default=None,
                   help="step [s] (default 0.01; with --feedback lqr, 0.01 s divided by the "
                   "smallest integer that makes |lambda| dt <= 1 for the fastest closed-loop "
                   "pole; a given --dt coarser than that is an error)")
    p.add_argument("--input", choices=["step", "doublet", "none"], default="step")
    p.add_argument("--channel", choices=["delta_e", "phi"], default="delta_e")
    p.add_argument("--amplitude", type=float, default=0.5,
                   help="input amplitude: degrees for delta_e, absolute for phi (default 0.5)")
    p.add_argument("--t-on", type=float, default=1.0, help="input start [s]")
    p.add_argument("--width", type=float, default=1.0, help="doublet half-width [s]")
    p.add_argument("--csv", default="simulation.csv", help="CSV output path")
    p.add_argument("--figure", default="simulation.png", help="figure path ('' to skip)")
    p.add_argument("--feedback", choices=["none", "lqr"], default="none",
                   help="none (default): open loop; lqr: u = u_trim + input - K (x - x_trim) "
                   "with the continuous-time LQR gain of the linearisation at the trim "
                   "(jaxhsv.analysis.lqr), weights by Bryson's rule Q = diag(1/max_dev_x^2), "
                   "R = diag(1/max_dev_u^2)")
    p.add_argument("--lqr-max-dev", metavar="NAME=VALUE", action="append", default=[],
                   help="with --feedback lqr: largest acceptable deviation from trim of a state "
                   "or input (repeatable), in the state's units (ft/s, rad, rad/s, ft, "
                   "ft slug^0.5, per s), or in degrees with a 'deg' suffix for alpha, Q "
                   "(deg/s), theta, delta_e; 'inf' leaves a state unweighted; NAME 'eta' / "
                   "'eta_dot' sets every mode. Defaults: " + _DEFAULTS_HELP)
    p.set_defaults(func=run)


# Bryson's-rule default deviations (ours, those of examples/lqr_tuning.py): 10 ft/s and 50 ft
# hold speed and altitude loosely, 0.5 deg of alpha/theta and 1 deg/s of pitch rate keep the
# short period well inside the linear range, 0.05 ft slug^0.5 per mode is small against the
# first mode's trim deflection (its rate 0.5 per s, ten times that); 2 deg of elevator and 0.05
# of phi are small against the inputs' ranges (paper Table 1: delta_e +-10 deg, phi 0.05-1.5).
DEFAULT_MAX_DEV = {"V": 10.0, "alpha": 0.5 * np.pi / 180, "Q": 1.0 * np.pi / 180,
                   "theta": 0.5 * np.pi / 180, "h": 50.0, "eta": 0.05, "eta_dot": 0.5,
                   "delta_e": 2.0 * np.pi / 180, "phi": 0.05}
_DEFAULTS_HELP = ("V=10 (ft/s), alpha=0.5deg, Q=1deg (deg/s), theta=0.5deg, h=50 (ft), eta=0.05 "
                  "(ft slug^0.5), eta_dot=0.5 (ft slug^0.5/s), delta_e=2deg, phi=0.05")
_ANGLES = ("alpha", "Q", "theta", "delta_e")


def _max_devs(items, states, inputs=("delta_e", "phi")):
    """Per-state and per-input largest deviations: the defaults, then ``NAME=VALUE`` items."""
    dev = {}
    for nm in states:
        group = "eta_dot" if nm.endswith("_dot") else ("eta" if nm.startswith("eta") else nm)
        dev[nm] = DEFAULT_MAX_DEV[group]
    dev.update({nm: DEFAULT_MAX_DEV[nm] for nm in inputs})
    flex = [nm for nm in states if nm.startswith("eta")]
    valid = list(states) + list(inputs) + (["eta", "eta_dot"] if flex else [])
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or name not in valid:
            raise ValueError(f"--lqr-max-dev={item!r}: expected NAME=VALUE with NAME one of "
                             f"{', '.join(valid)}")
        deg = text.lower().endswith("deg")
        if deg and name not in _ANGLES:
            raise ValueError(f"--lqr-max-dev={item!r}: the 'deg' suffix is for "
                             f"{', '.join(_ANGLES)} only")
        try:
            v = float(text[:-3] if deg else text)
        except ValueError:
            raise ValueError(f"--lqr-max-dev={item!r}: VALUE must be a number") from None
        v = v * np.pi / 180 if deg else v
        if not v > 0 or (name in inputs and not np.isfinite(v)):
            raise ValueError(f"--lqr-max-dev={item!r}: VALUE must be > 0 (finite for an input; "
                             "inf leaves a state unweighted)")
        if name == "eta":
            dev.update({nm: v for nm in flex if not nm.endswith("_dot")})
        elif name == "eta_dot":
            dev.update({nm: v for nm in flex if nm.endswith("_dot")})
        else:
            dev[name] = v
    return [dev[nm] for nm in states], [dev[nm] for nm in inputs]


def _finite_or_none(v):
    v = float(v)
    return v if np.isfinite(v) else None


def _lqr_design(args, model, r):
    """LQR gain at the trim and the step it needs: (K, info dict for the output, dt)."""
    from ..analysis import bryson, linearize, lqr

    ss = linearize(model, r)
    dx, du = _max_devs(args.lqr_max_dev, ss.states, ss.inputs)
    Q, R = bryson(dx, du)
    K, _, poles = lqr(ss, Q, R)
    fastest = float(np.max(np.abs(poles)))
    if args.dt is None:  # the Runge-Kutta step must resolve the fastest closed-loop pole
        k = max(1, int(np.ceil(0.01 * fastest)))
        dt, source = 0.01 / k, "default" if k == 1 else "reduced"
    elif fastest * args.dt > 1.0:
        raise ValueError(
            f"--dt={args.dt:g} s is too coarse for the LQR closed loop: its fastest pole is "
            f"{fastest:.4g} rad/s (|lambda| dt = {fastest * args.dt:.3g} > 1; the Runge-Kutta "
            f"stages then overshoot the feedback); use --dt {1.0 / fastest:.3g} or smaller, or "
            "leave --dt out to have it chosen")
    else:
        dt, source = args.dt, "given"
    info = {
        "type": "lqr",
        "weights": "Bryson's rule: Q = diag(1/max_dev_x^2), R = diag(1/max_dev_u^2)",
        "max_dev": {nm: _finite_or_none(v) for nm, v in zip(ss.states + ss.inputs, dx + du)},
        "Q_diag": np.diag(Q).tolist(),
        "R_diag": np.diag(R).tolist(),
        "K": np.asarray(K).tolist(),
        "states": list(ss.states),
        "inputs": list(ss.inputs),
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in poles],
        "max_real_pole": float(np.max(poles.real)),
        "fastest_pole_abs": fastest,
        "dt": dt,
        "dt_source": source,
    }
    return np.asarray(K), info, dt


def _format_poles(poles):
    out, skip = [], False
    for i, (re, im) in enumerate(poles):
        if skip:
            skip = False
            continue
        if im > 0 and i + 1 < len(poles) and poles[i + 1][1] == -im:
            out.append(f"{re:.4g}±{im:.4g}j")
            skip = True
        elif im != 0:
            out.append(f"{re:.4g}{im:+.4g}j")
        else:
            out.append(f"{re:.4g}")
    return ", ".join(out)


def _print_lqr(info):
    dev = ", ".join(f"{nm}={'inf' if v is None else f'{v:.4g}'}"
                    for nm, v in info["max_dev"].items())
    print(f"feedback: LQR, u = u_trim + input - K (x - x_trim); {info['weights']} with max_dev "
          f"{dev} (ft, s, rad, slug)")
    print("  Q_diag = [" + ", ".join(f"{q:.4g}" for q in info["Q_diag"]) + "]")
    print("  R_diag = [" + ", ".join(f"{q:.4g}" for q in info["R_diag"]) + "]")
    w = max(11, *(len(nm) + 2 for nm in info["states"]))
    print("  K " + " " * 6 + "".join(f"{nm:>{w}}" for nm in info["states"]))
    for nm, row in zip(info["inputs"], info["K"]):
        print(f"  {nm:<8}" + "".join(f"{k:>{w}.4g}" for k in row))
    print(f"  closed-loop poles [1/s]: {_format_poles(info['closed_loop_poles'])}")
    print(f"  max real part {info['max_real_pole']:.4g} 1/s; fastest |lambda| "
          f"{info['fastest_pole_abs']:.4g} rad/s; dt {info['dt']:g} s ("
          + {"default": "the default:", "given": "--dt:",
             "reduced": "the default 0.01 s reduced so that"}[info["dt_source"]]
          + f" |lambda| dt = {info['fastest_pole_abs'] * info['dt']:.3g} <= 1)")


def _csv_feedback(info):
    """The feedback for the CSV's comment line (one line: the gain in full)."""
    if info["type"] == "none":
        return "feedback=none (open loop)"
    rows = "; ".join(f"{nm}: " + " ".join(f"{k:.9g}" for k in row)
                     for nm, row in zip(info["inputs"], info["K"]))
    return (f"feedback=lqr u=u_trim+input-K(x-x_trim), K columns {' '.join(info['states'])}, "
            f"rows {rows}; dt={info['dt']:g}")


def _input_range(sol):
    """[min, max] of the applied delta_e [deg] and phi over the saved points up to the first
    non-finite state or input (``t_until``: the last of those points; null if none)."""
    us, xs, ts = np.asarray(sol.us), np.asarray(sol.xs), np.asarray(sol.ts)
    good = np.all(np.isfinite(us), axis=1) & np.all(np.isfinite(xs), axis=1)
    n = len(ts) if good.all() else int(np.argmin(good))
    out = {"delta_e_deg": [None, None], "phi": [None, None],
           "t_until": float(ts[n - 1]) if n else None}
    if n:
        de, phi = np.degrees(us[:n, 0]), us[:n, 1]
        out["delta_e_deg"] = [float(de.min()), float(de.max())]
        out["phi"] = [float(phi.min()), float(phi.max())]
    return out


def run(args):

    import jax.numpy as jnp

    from .._contracts.results import explain, range_explanations
    from .._contracts.validate import check_finite, check_range
    from ..dynamics import SimCode, describe_sim, doublet_input, simulate, step_input

    check_range("--duration", args.duration, 0.0, None, lo_open=True, unit="s")
    check_range("--dt", args.dt, 0.0, args.duration, lo_open=True, unit="s")
    for flag, v in (("--amplitude", args.amplitude), ("--t-on", args.t_on),
                    ("--width", args.width)):
        check_finite(flag, v)
    if args.input == "doublet":
        check_range("--width", args.width, 0.0, None, lo_open=True, unit="s")
    from ..dynamics import state_names
    from ._common import check_output_path as _check_out, model_from_args
    from ._linearize import _figure_types

    _check_out("--csv", args.csv)
    if args.figure:
        _check_out("--figure", args.figure, _figure_types())
    if args.lqr_max_dev and args.feedback != "lqr":
        raise ValueError("--lqr-max-dev needs --feedback lqr")
    check_condition_args(args)
    model = model_from_args(args, coeffs=args.coeffs)
    _max_devs(args.lqr_max_dev, state_names(model.n_modes))  # its errors before the trim
    model, r = solve_trim(args, model)
    if not bool(r.converged):
        raise ValueError("cannot simulate from trim: " + r.message(cli=True, model=model))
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
    feedback, fb_info, dt = None, {"type": "none"}, 0.01 if args.dt is None else args.dt
    if args.feedback == "lqr":
        K, fb_info, dt = _lqr_design(args, model, r)
        Kj, x_trim = jnp.asarray(K), jnp.asarray(r.x)
        feedback = lambda t, x: -Kj @ (x - x_trim)
    n_steps = max(1, int(round(args.duration / dt)))
    n_save = min(n_steps, 2000) + 1
    sol = simulate(model, r.x, args.duration, inputs=base if fn is None else fn,
                   feedback=feedback, dt=dt, n_save=n_save)
    names = list(sol.state_names) + ["delta_e", "phi"]
    data = np.column_stack([np.asarray(sol.ts), np.asarray(sol.xs), np.asarray(sol.us)])
    buf = io.StringIO()
    msgs = "; ".join(describe_sim(sol.result))
    buf.write(f"# jaxhsv simulate: model={args.model} vehicle={vehicle_label(args)}; "
              f"units ft, s, rad; {_csv_feedback(fb_info)}; result={int(sol.result)} ({msgs})\n")
    np.savetxt(buf, data, delimiter=",", header=",".join(["t"] + names), comments="",
               fmt="%.12g")
    atomic_write_text(args.csv, buf.getvalue())
    fig = None
    if args.figure:
        from ..plotting.linear import plot_response

        fig = os.fspath(plot_response(sol, args.figure,
                                      title=f"{args.model}: {args.input} on {args.channel}"))
    # The rollout's variables for the range flags' explanations (the extremes are reported).
    traj = {(f"eta_dot{nm[3:-4]}" if nm.endswith("_dot") else nm): np.asarray(sol.xs)[:, i]
            for i, nm in enumerate(sol.state_names)}
    traj.update(delta_e=np.asarray(sol.us)[:, 0], phi=np.asarray(sol.us)[:, 1])
    out = {
        "trim": trim_dict(r, model),
        "result": int(sol.result),
        "messages": describe_sim(sol.result),
        "t_exit": None if not np.isfinite(float(sol.t_exit)) else float(sol.t_exit),
        "regime": int(sol.regime),
        "final_state": dict(zip(sol.state_names, np.asarray(sol.xs[-1]).tolist())),
        "csv": os.fspath(args.csv),
        "figure": fig,
        "dt": dt,
        "regime_messages": explain(sol.regime, traj),
        "outside_ranges": range_explanations(sol.regime, traj),
        "input_range": _input_range(sol),
        "feedback": fb_info,
    }
    if args.json:
        print_json(out)  # non-finite numbers (a rollout that went NaN) as null
    else:
        print_trim(r, model)
        if fb_info["type"] == "lqr":
            _print_lqr(fb_info)
        print(f"rollout {args.duration:g} s: " + "; ".join(out["messages"])
              + ("" if out["t_exit"] is None else f" (first at t = {out['t_exit']:.3g} s)"))
        if int(sol.result) & int(SimCode.INVALID_REGIME):
            print("model regime flags: " + "; ".join(out["regime_messages"]))
        if int(sol.result) & int(SimCode.NONFINITE_STATE):
            print("  (a step whose Runge-Kutta stages reach an invalid point, e.g. phi < 0 or a "
                  "detached shock, is NaN throughout: see the CSV rows before the exit)")
        rng = out["input_range"]
        if rng["t_until"] is not None:
            print(f"applied inputs, t = 0 to {rng['t_until']:.4g} s: delta_e "
                  f"[{rng['delta_e_deg'][0]:.4g}, {rng['delta_e_deg'][1]:.4g}] deg, phi "
                  f"[{rng['phi'][0]:.4g}, {rng['phi'][1]:.4g}]")
        print(f"CSV: {out['csv']}" + (f"; figure: {fig}" if fig else ""))
    return 0 if int(sol.result) == 0 else 1
