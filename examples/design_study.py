"""A design study with exact design sensitivities: the vehicle geometry that trims at Mach 8,
85,000 ft on the least fuel, without making the short period more unstable and within the
elevator's range (docs/design_study.md):

    python examples/design_study.py                  # 4 parameters, SLSQP to convergence
    python examples/design_study.py --quick          # 2 parameters, 2 SLSQP iterations
    python examples/design_study.py --json out.json  # also write the results (atomically)

Problem (the physics-based model, calibrated vehicle):

    minimise    phi(p)                                 trim fuel equivalence ratio [-]
    subject to  short_period_unstable(p) <= sp_max     unstable short-period root [1/s]
                                                       (default ln 2 1/s: time to double
                                                       amplitude >= 1 s; nominal 1.85 1/s)
                |delta_e(p)| <= 10 deg                 trim elevator deflection
                (1 - r_i) p_i,0 <= p_i <= (1 + r_i) p_i,0   per parameter (BOUNDS below)

over p = (x_cg, c_e, x_hinge, tau_1L), in scaled variables z = p / p_0 (p_0 the calibrated
vehicle's values), with scipy's SLSQP. The same optimisation runs twice:

- exact: objective, constraints and their gradients from one ``jaxhsv.analysis.sensitivity``
  call per iterate (implicit trim + one jvp of the model kernel + closed-form eigenvalue
  derivatives; docs/analysis.md, "Design sensitivities"), cached by z;
- fd: the values from ``trim`` + ``linearize`` + ``classify_modes`` (the same quantities
  computed from scratch), the gradients by finite differences of re-solved trims (forward
  differences by default, step --fd-step in z), cached by z.

A vehicle the model cannot trim (or that leaves a parameter's valid range) during the line
search is not an exception: the objective gets a large value (FAIL_OBJECTIVE) and every
constraint a large violation (FAIL_CONSTRAINT), so the line search backs off; such points are
counted and listed in the results.
"""

import argparse
import json
import os
import sys
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import scipy.optimize  # noqa: E402

from jaxhsv.analysis import classify_modes, linearize, sensitivity, trim  # noqa: E402
from jaxhsv.models.fpm import PhysicsModel  # noqa: E402
from jaxhsv.runtime._io import atomic_write_text  # noqa: E402
from jaxhsv.units import RAD  # noqa: E402
from jaxhsv.vehicle import PARAMETERS, apply_overrides, calibrated_vehicle  # noqa: E402


COND = {"mach": 8.0, "altitude": 85000.0}
#: Design parameters and their bounds, as a fraction of the calibrated value (all well inside
#: the parameter table's valid ranges, docs/vehicle.md).
BOUNDS = {"x_cg": 0.20, "c_e": 0.20, "x_hinge": 0.05, "tau_1L": 0.20}
QUICK_PARAMS = ("x_cg", "c_e")
DE_MAX_DEG = 10.0
#: Default bound on the unstable short-period root: time to double amplitude ln 2 / s >= 1 s.
SP_MAX_DEFAULT = float(np.log(2.0))
#: Returned for a vehicle that does not trim: several times any phi the model trims at, and a
#: violation of every constraint by several times its own scale.
FAIL_OBJECTIVE = 10.0
FAIL_CONSTRAINT = -10.0


def _units(name):
    return next(p.unit for p in PARAMETERS if p.name == name)


class Problem:
    """Objective and constraints of the study in scaled variables z = p / p0, for one method.

    ``method="exact"``: values and gradients from one ``sensitivity`` call per distinct z.
    ``method="fd"``: values from trim + linearize + classify_modes; gradients by finite
    differences of those (forward or central, step ``fd_step`` in z).
    Constraints are written c(z) >= 0 (scipy's "ineq"), each divided by its own scale:
    (sp_max - sp) / |sp_max|, (de_max - de) / de_max, (de + de_max) / de_max.
    """

    def __init__(self, names, method, sp_max, de_max_deg=DE_MAX_DEG, fd_step=1e-6,
                 fd_scheme="forward"):
        self.names = tuple(names)
        self.method = method
        self.vehicle0 = calibrated_vehicle()
        self.p0 = np.array([float(getattr(self.vehicle0, n)) for n in self.names])
        self.sp_max, self.de_max = float(sp_max), float(de_max_deg)
        self.sp_scale = max(abs(self.sp_max), 1e-3)
        self.fd_step, self.fd_scheme = fd_step, fd_scheme
        self.counts = {"trims": 0, "sensitivity_calls": 0, "failed_trims": 0,
                       "objective_calls": 0, "gradient_calls": 0}
        self.failures = []  # (z, message) of the vehicles that did not trim
        self._values = {}  # z -> (f, c) or None (failed)
        self._grads = {}  # z -> (df, dc)
        self.first_gradient = None

    # -- the model ---------------------------------------------------------------------------
    def _vehicle(self, z):
        return apply_overrides(self.vehicle0, {n: float(zi * p0) for n, zi, p0 in
                                               zip(self.names, z, self.p0)})

    def _fc(self, phi, de_deg, sp):
        c = np.array([(self.sp_max - sp) / self.sp_scale, (self.de_max - de_deg) / self.de_max,
                      (de_deg + self.de_max) / self.de_max])
        return float(phi), c

    def _fail(self, z, exc):
        self.counts["failed_trims"] += 1
        self.failures.append({"z": [float(v) for v in z], "message": str(exc)})
        return None

    def _exact(self, z):
        try:
            veh = self._vehicle(z)
            self.counts["trims"] += 1
            self.counts["sensitivity_calls"] += 1
            s = sensitivity(PhysicsModel(veh), self.names, **COND)
        except ValueError as exc:  # out of a parameter's range, or no trim (its message)
            return self._fail(z, exc)
        v, d = s.values, s.derivatives
        f, c = self._fc(v["phi"], v["delta_e_deg"], v["short_period_unstable"])
        df = d["phi"] * self.p0
        dsp, dde = d["short_period_unstable"] * self.p0, d["delta_e_deg"] * self.p0
        dc = np.stack([-dsp / self.sp_scale, -dde / self.de_max, dde / self.de_max])
        self._grads[tuple(z)] = (df, dc)
        return f, c, {"sp": v["short_period_unstable"], "delta_e_deg": v["delta_e_deg"],
                      "alpha_deg": v["alpha_deg"]}

    def _plain(self, z):
        """The same outputs from scratch: trim, linearize, classify_modes."""
        try:
            m = PhysicsModel(self._vehicle(z))
            self.counts["trims"] += 1
            tr = trim(m, **COND)
            if not bool(tr.converged):
                raise ValueError(tr.message())
            modes = {md.name: md for md in classify_modes(linearize(m, tr))}
        except ValueError as exc:
            return self._fail(z, exc)
        sp = max(e.real for e in modes["short_period"].eigenvalues)
        de = float(tr.delta_e) * RAD
        f, c = self._fc(float(tr.phi), de, sp)
        return f, c, {"sp": float(sp), "delta_e_deg": de, "alpha_deg": float(tr.alpha) * RAD}

    def evaluate(self, z):
        """(f, c, extras) at z, or None where the vehicle does not trim (cached)."""
        key = tuple(float(v) for v in z)
        if key not in self._values:
            z = np.asarray(key)
            self._values[key] = self._exact(z) if self.method == "exact" else self._plain(z)
        return self._values[key]

    def _fd_gradient(self, z):
        base = self.evaluate(z)
        k = len(z)
        df, dc = np.zeros(k), np.zeros((3, k))
        for j in range(k):
            e = np.zeros(k)
            e[j] = self.fd_step
            up = self.evaluate(z + e)
            lo = self.evaluate(z - e) if self.fd_scheme == "central" else base
            if up is None or lo is None:
                return np.zeros(k), np.zeros((3, k))  # counted as failed trims already
            h = self.fd_step * (2.0 if self.fd_scheme == "central" else 1.0)
            df[j] = (up[0] - lo[0]) / h
            dc[:, j] = (up[1] - lo[1]) / h
        return df, dc

    def gradient(self, z):
        key = tuple(float(v) for v in z)
        if key not in self._grads:
            if self.method == "exact":
                if self.evaluate(key) is None:
                    self._grads[key] = (np.zeros(len(key)), np.zeros((3, len(key))))
            else:
                self._grads[key] = self._fd_gradient(np.asarray(key))
        g = self._grads[key]
        if self.first_gradient is None:
            self.first_gradient = {"z": list(key), "objective": g[0].tolist(),
                                   "constraints": g[1].tolist()}
        return g

    # -- what scipy calls --------------------------------------------------------------------
    def fun(self, z):
        self.counts["objective_calls"] += 1
        r = self.evaluate(z)
        return FAIL_OBJECTIVE if r is None else r[0]

    def jac(self, z):
        self.counts["gradient_calls"] += 1
        return self.gradient(z)[0]

    def cons(self, z):
        r = self.evaluate(z)
        return np.full(3, FAIL_CONSTRAINT) if r is None else r[1]

    def cons_jac(self, z):
        return self.gradient(z)[1]


def optimise(names, method, sp_max, maxiter, ftol, fd_step, fd_scheme):
    """One SLSQP run from the calibrated vehicle; a dict of what it did and where it ended."""
    prob = Problem(names, method, sp_max, fd_step=fd_step, fd_scheme=fd_scheme)
    z0 = np.ones(len(names))
    bounds = [(1.0 - BOUNDS[n], 1.0 + BOUNDS[n]) for n in names]
    history = []

    def callback(zk, *_):
        r = prob.evaluate(zk)
        history.append(None if r is None else r[0])

    t0 = time.perf_counter()
    res = scipy.optimize.minimize(
        prob.fun, z0, jac=prob.jac, method="SLSQP", bounds=bounds,
        constraints=[{"type": "ineq", "fun": prob.cons, "jac": prob.cons_jac}],
        options={"maxiter": maxiter, "ftol": ftol}, callback=callback)
    wall = time.perf_counter() - t0
    start, end = prob.evaluate(z0), prob.evaluate(res.x)
    out = {
        "method": method,
        "success": bool(res.success),
        "message": str(res.message),
        "iterations": int(res.nit),
        "wall_s": wall,
        **prob.counts,
        "failures": prob.failures,
        "objective_start": None if start is None else start[0],
        "objective_final": None if end is None else end[0],
        "objective_history": history,
        "z_final": [float(v) for v in res.x],
        "parameters_final": {n: float(v * p) for n, v, p in zip(names, res.x, prob.p0)},
        "first_gradient": prob.first_gradient,
    }
    if end is not None:
        out["constraints_final"] = {"short_period_unstable": end[2]["sp"],
                                    "delta_e_deg": end[2]["delta_e_deg"],
                                    "alpha_deg": end[2]["alpha_deg"],
                                    "scaled_c": [float(v) for v in end[1]]}
    return out


def _warm_up(names):
    """Compile the programs both runs use (sensitivity's derivative program; trim and
    linearize), so that the runs' wall times measure the optimisation, not compilation."""
    m = PhysicsModel(calibrated_vehicle())
    t0 = time.perf_counter()
    s = sensitivity(m, names, **COND)
    t1 = time.perf_counter()
    classify_modes(linearize(m, trim(m, **COND)))
    t2 = time.perf_counter()
    return s, {"sensitivity_first_call_s": t1 - t0, "trim_linearize_first_call_s": t2 - t1}


def _table(problem, runs):
    names = problem["parameters"]
    rows = [("iterations", "iterations", "d"), ("model evaluations (trims)", "trims", "d"),
            ("sensitivity calls", "sensitivity_calls", "d"),
            ("failed trims", "failed_trims", "d"), ("wall time [s]", "wall_s", ".3f"),
            ("phi start", "objective_start", ".6f"), ("phi final", "objective_final", ".6f")]
    w = 30
    lines = [f"{'':{w}s}" + "".join(f"{r['method']:>16s}" for r in runs)]
    for label, key, fmt in rows:
        lines.append(f"{label:{w}s}" + "".join(f"{format(r[key], fmt):>16s}" for r in runs))
    for label, key in (("short_period_unstable [1/s]", "short_period_unstable"),
                       ("delta_e [deg]", "delta_e_deg"), ("alpha [deg]", "alpha_deg")):
        lines.append(f"{label:{w}s}" + "".join(
            f"{r['constraints_final'][key]:>16.6f}" if "constraints_final" in r else
            f"{'(no trim)':>16s}" for r in runs))
    for n in names:
        label = f"{n} [{_units(n)}] (nominal {problem['nominal'][n]:.6g})"
        lines.append(f"{label:{w}s}" + "".join(f"{r['parameters_final'][n]:>16.6g}"
                                               for r in runs))
    lines.append(f"{'SLSQP status':{w}s}" + "".join(
        f"{('converged' if r['success'] else 'stopped'):>16s}" for r in runs))
    return "\n".join(lines)


def _rel_diff(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help=f"{len(QUICK_PARAMS)} parameters ({', '.join(QUICK_PARAMS)}), "
                   "2 SLSQP iterations (for the test)")
    p.add_argument("--maxiter", type=int, default=None,
                   help="SLSQP iterations at most (default 50; 2 with --quick)")
    p.add_argument("--ftol", type=float, default=1e-9, help="SLSQP ftol (default 1e-9)")
    p.add_argument("--sp-max", default=None, metavar="VALUE|nominal",
                   help="bound on the unstable short-period root [1/s] (default ln 2 = "
                   f"{SP_MAX_DEFAULT:.4f}, time to double >= 1 s; 'nominal': the calibrated "
                   "vehicle's value)")
    p.add_argument("--fd-step", type=float, default=1e-6,
                   help="finite-difference step in the scaled variables z = p/p0 (default 1e-6)")
    p.add_argument("--fd-scheme", choices=["forward", "central"], default="forward",
                   help="finite-difference scheme of the fd run (default forward)")
    p.add_argument("--json", metavar="OUT", help="write the results as JSON (atomically)")
    args = p.parse_args(argv)
    maxiter = args.maxiter if args.maxiter is not None else (2 if args.quick else 50)
    if maxiter < 1:
        p.error(f"--maxiter must be >= 1, got {maxiter}")
    if not 0 < args.fd_step < 0.01:
        p.error(f"--fd-step must be in (0, 0.01), got {args.fd_step}")
    if not 0 < args.ftol < 1:
        p.error(f"--ftol must be in (0, 1), got {args.ftol}")
    sp_arg = args.sp_max
    if sp_arg is not None and sp_arg != "nominal":
        try:
            sp_arg = float(sp_arg)
        except ValueError:
            p.error(f"--sp-max must be a number [1/s] or 'nominal', got {args.sp_max!r}")
        if not np.isfinite(sp_arg):
            p.error(f"--sp-max must be finite, got {args.sp_max!r}")
    names = QUICK_PARAMS if args.quick else tuple(BOUNDS)

    s0, warm = _warm_up(names)
    sp_max = {None: SP_MAX_DEFAULT, "nominal": s0.values["short_period_unstable"]}.get(
        sp_arg, sp_arg)
    problem = {
        "condition": {"mach": COND["mach"], "altitude_ft": COND["altitude"]},
        "objective": "minimise trim fuel equivalence ratio phi [-]",
        "constraints": {"short_period_unstable_max_per_s": sp_max,
                        "abs_delta_e_max_deg": DE_MAX_DEG},
        "parameters": list(names),
        "units": {n: _units(n) for n in names},
        "nominal": {n: float(getattr(calibrated_vehicle(), n)) for n in names},
        "bounds_relative": {n: BOUNDS[n] for n in names},
        "nominal_outputs": {k: s0.values[k] for k in ("phi", "short_period_unstable",
                                                      "delta_e_deg", "alpha_deg")},
    }
    settings = {"maxiter": maxiter, "ftol": args.ftol, "fd_step": args.fd_step,
                "fd_scheme": args.fd_scheme, "quick": args.quick}
    print(f"Design study at Mach {COND['mach']:g}, {COND['altitude']:,.0f} ft: minimise phi "
          f"subject to short_period_unstable <= {sp_max:.6g} 1/s, |delta_e| <= "
          f"{DE_MAX_DEG:g} deg")
    print(f"parameters: {', '.join(f'{n} +-{100 * BOUNDS[n]:g}%' for n in names)}")
    print(f"warm-up (compilation): sensitivity {warm['sensitivity_first_call_s']:.1f} s, "
          f"trim+linearize {warm['trim_linearize_first_call_s']:.1f} s")
    runs = [optimise(names, m, sp_max, maxiter, args.ftol, args.fd_step, args.fd_scheme)
            for m in ("exact", "fd")]
    ge, gf = runs[0]["first_gradient"], runs[1]["first_gradient"]
    agreement = None
    if ge is not None and gf is not None and ge["z"] == gf["z"]:
        agreement = {"objective_rel": _rel_diff(ge["objective"], gf["objective"]),
                     "constraints_rel": [_rel_diff(a, b) for a, b in
                                         zip(ge["constraints"], gf["constraints"])]}
    print()
    print(_table(problem, runs))
    if agreement is not None:
        print(f"first gradient, exact vs fd: objective {agreement['objective_rel']:.2e} "
              f"relative; constraints "
              + ", ".join(f"{v:.2e}" for v in agreement["constraints_rel"]))
    for r in runs:
        for f in r["failures"]:
            print(f"{r['method']}: no trim at z={np.round(f['z'], 6).tolist()}: {f['message']}")
    result = {"problem": problem, "settings": settings, "warm_up": warm, "runs": runs,
              "first_gradient_agreement": agreement, "load_average": list(os.getloadavg())}
    if args.json:
        atomic_write_text(args.json, json.dumps(result, indent=2, allow_nan=False) + "\n")
        print(f"wrote {args.json}")
    return result


if __name__ == "__main__":
    main()
    sys.exit(0)
