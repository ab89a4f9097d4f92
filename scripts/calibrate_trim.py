"""Calibrate the unknown vehicle parameters so the FPM trim reproduces the paper's Table 7.

docs/contract.md §11. Target (Mach 8, 85,000 ft): alpha = 0.5758 deg, delta_e = 7.9968 deg,
phi = 0.51914, eta = (-0.15266, -0.013716, -0.0019934) ft*slug^0.5 (goal: 1 % on alpha, delta_e,
phi and 5 % on eta). The beam keeps the shapes calibrated to eq. 27 (``calibrated_beam()``).

Method (gradient-based, through the differentiable trim, by the implicit function theorem):
- One compiled function F(p, theta) returns the scaled trim residual r (the one
  ``jaxhsv.analysis.trim`` zeroes) and its Jacobians dr/dp, dr/dtheta by ``jax.jacfwd``
  (p = (alpha, delta_e, phi, eta1..3), theta = the calibration parameters). One compilation of
  the physics-based model's Jacobian, instead of the trim solver's larger graph.
- trim(theta): Newton on p with F (host loop) to max|r| < 1e-11.
- Sensitivity d p*/d theta = -(dr/dp)^-1 dr/dtheta at the converged trim (exact, implicit
  differentiation).
- Levenberg-Marquardt on the weighted errors e = W (p*(theta) - p_target)/|p_target|
  (W: 1/0.01 for alpha, delta_e, phi; 1/0.05 for eta), each parameter bounded by a smooth
  reparameterisation theta = lo + (hi - lo)(1 + tanh z)/2 (physically plausible ranges below),
  with a small pull towards the starting vehicle so the problem stays well posed.

Writes ``jaxhsv/vehicle/calibrated_vehicle.json`` (``--write``) in the format that
``jaxhsv.vehicle.calibrated_vehicle()`` applies, with the achieved errors in its provenance.

    python scripts/calibrate_trim.py [--iters 20] [--write]

The vehicle's one mass m is also the structure's total mass, so the beam's stiffness level is
scaled with m during the fit (``ei_per_mass``): the eq. 27 frequencies hold whatever m it picks,
and ``beam.ei`` is written with the other parameters. The fit starts from the literature vehicle
with the eq. 27 beam, not from the committed calibration, so a rerun reproduces it.

Achieved (`--iters 30`, eta weight 0; the provenance of calibrated_vehicle.json holds the
errors): alpha +0.003 %, delta_e +0.003 %, phi -0.0001 %
(m 319.82 slug/ft, x_cg 59.164 ft, z_cg 1.0002 ft, c_e 16.245 ft, x_hinge 84.393 ft,
eta_c 0.6586, T_wall 1742.2 degR, beam.ei 2.0954e8 lbf ft^2/ft); eta = (0.3643, -0.0965,
0.0168) versus Table 7's
(-0.15266, -0.013716, -0.0019934): not reached. With eta weight 1 the fit pinned x_cg, c_e,
x_hinge and T_wall at their bounds and still missed delta_e by 11 % and eta1 by 67 %.
"""

import argparse
import datetime
import json
import os
import sys
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)
_CACHE = os.environ.get("JAXHSV_CACHE_DIR",
                        os.path.join(os.path.expanduser("~"), ".cache", "jaxhsv", "xla"))
if _CACHE.lower() != "off":
    os.makedirs(_CACHE, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", _CACHE)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from jaxhsv import paper as _paper  # noqa: E402


DEG = np.pi / 180
T7 = _paper.TABLE7  # paper Table 7
MACH, ALT = T7["mach"], T7["h"]
TARGET = np.array([T7["alpha_deg"] * DEG, T7["delta_e_deg"] * DEG, T7["phi"], *T7["eta"]])
TOL = np.array([0.01, 0.01, 0.01, 0.05, 0.05, 0.05])
NAMES = ["alpha", "delta_e", "phi", "eta1", "eta2", "eta3"]

# calibration parameters: (dotted path, lower, upper) -- physically plausible bounds (ours):
PARAMS = [
    ("m", 150.0, 600.0),  # slug/ft: the literature quotes ~ 300 slug/ft [parker]
    ("x_cg", 45.0, 65.0),  # ft aft of the nose (50-60 % of L = 100 ft)
    ("z_cg", -1.0, 3.0),  # ft below the reference line, inside the outline near x_cg
    ("c_e", 6.0, 20.0),  # ft elevator chord
    ("x_hinge", 75.0, 90.0),  # ft: elevator hinge on the aftbody
    ("eta_c", 0.5, 1.0),  # combustion efficiency
    ("T_wall", 1000.0, 3500.0),  # degR wall temperature
]


def _get(obj, path):
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def start_vehicle():
    """The starting point: the literature vehicle with the eq. 27 beam (``calibrated_beam()``),
    without any earlier trim calibration, so a rerun does not depend on the committed file."""
    from jaxhsv.structure import calibrated_beam
    from jaxhsv.vehicle import make_vehicle

    return make_vehicle(calibrated_beam())


def ei_per_mass(vehicle):
    """EI0 / m of the starting vehicle [lbf ft^2/ft per slug/ft].

    The vehicle's one mass m is also the structure's total mass, so a change of m alone would
    move the frequencies (omega ~ 1/sqrt(m)). The calibration holds eq. 27 by scaling the beam's
    stiffness level with m (same shapes, EI/m fixed): the frequencies stay those of the beam
    calibration exactly whatever m the fit picks."""
    return float(vehicle.beam.ei) / float(vehicle.m)


def build():
    from jaxhsv.analysis._trim import _scaled_residual
    from jaxhsv.models.fpm import PhysicsModel

    model = PhysicsModel(start_vehicle())
    V = float(MACH * np.asarray(model.speed_of_sound(jnp.asarray(ALT))))
    paths = [p for p, _, _ in PARAMS]
    theta0 = np.array([float(_get(model.vehicle, p)) for p in paths])
    k_ei = ei_per_mass(model.vehicle)
    i_m = paths.index("m")

    def with_theta(theta):
        # A new PhysicsModel of the changed vehicle: the model's modes and surfaces are built
        # from the vehicle when it is made, so changing model.vehicle in place would leave them
        # those of the start.
        vals = tuple(theta[i] for i in range(len(paths))) + (k_ei * theta[i_m],)
        veh = eqx.tree_at(lambda v: tuple(_get(v, p) for p in paths) + (v.beam.ei,),
                          model.vehicle, vals)
        return PhysicsModel(veh)

    def res(p, theta):
        return _scaled_residual(with_theta(theta), V, ALT, p)[0]

    def F(p, theta):
        (Jp, Jt), r = jax.jacfwd(lambda a, b: (res(a, b), res(a, b)), argnums=(0, 1),
                                 has_aux=True)(p, theta)
        return r, Jp, Jt

    return model, V, theta0, jax.jit(F), with_theta, k_ei


def trim_newton(F, theta, p0, tol=1e-11, max_iter=30):
    p = np.array(p0, float)
    for k in range(max_iter):
        r, Jp, Jt = (np.asarray(a) for a in F(jnp.asarray(p), jnp.asarray(theta)))
        if not np.all(np.isfinite(r)):
            return p, r, Jp, Jt, False, k
        if np.max(np.abs(r)) < tol:
            return p, r, Jp, Jt, True, k
        step = np.linalg.solve(Jp, -r)
        # keep Newton steps modest in the bounded variables (alpha/delta_e in rad, phi)
        lim = np.array([2 * DEG, 4 * DEG, 0.2, 0.3, 0.05, 0.01])
        s = np.max(np.abs(step) / lim)
        p = p + (step / s if s > 1 else step)
    return p, r, Jp, Jt, bool(np.max(np.abs(r)) < tol), max_iter


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=20, help="LM iterations")
    ap.add_argument("--reg", type=float, default=1e-2, help="pull towards the start (z units)")
    ap.add_argument("--eta-weight", type=float, default=0.0,
                    help="weight of the eta errors relative to the rigid ones (default 0: the "
                         "first run with weight 1 pinned four parameters at their bounds and "
                         "still missed delta_e by 11 %%, so eta is reported, not fitted)")
    ap.add_argument("--write", action="store_true",
                    help="write jaxhsv/vehicle/calibrated_vehicle.json")
    ap.add_argument("--out", default=None, help="alternative output path")
    args = ap.parse_args(argv)

    t0 = time.time()
    model, V, theta0, F, _, k_ei = build()
    lo = np.array([b for _, b, _ in PARAMS])
    hi = np.array([b for _, _, b in PARAMS])
    theta0 = np.clip(theta0, lo + 1e-6 * (hi - lo), hi - 1e-6 * (hi - lo))
    z0 = np.arctanh(2 * (theta0 - lo) / (hi - lo) - 1)
    to_theta = lambda z: lo + (hi - lo) * 0.5 * (1 + np.tanh(z))
    dtheta_dz = lambda z: (hi - lo) * 0.5 / np.cosh(z) ** 2
    W = 1.0 / (TOL * np.abs(TARGET))
    W[3:] *= np.sqrt(args.eta_weight)

    p_start = TARGET.copy()
    print("compiling the FPM residual Jacobian (one compile; minutes on a small CPU) ...",
          flush=True)
    p, r, Jp, Jt, ok, k = trim_newton(F, theta0, p_start)
    print(f"  compiled + first trim in {time.time() - t0:.0f} s; converged={ok} ({k} Newton)",
          flush=True)
    if not ok:
        print("the starting vehicle does not trim near Table 7; residual", r)
        return 1

    def errors(p):
        return W * (p - TARGET)

    def report(p, theta, label):
        rel = (p - TARGET) / np.abs(TARGET)
        print(f"{label}: " + ", ".join(f"{n} {v:+.2%}" for n, v in zip(NAMES, rel)))
        print("   params: " + ", ".join(f"{n}={t:.6g}" for (n, _, _), t in zip(PARAMS, theta)))
        return rel

    rel0 = report(p, theta0, "start")
    z = z0.copy()
    lam = 1e-2
    e = errors(p)
    cost = float(e @ e + args.reg * np.sum((z - z0) ** 2))
    history = [cost]
    for it in range(args.iters):
        S = -np.linalg.solve(Jp, Jt)  # d p / d theta (implicit function theorem)
        Je = (W[:, None] * S) * dtheta_dz(z)[None, :]
        g = Je.T @ e + args.reg * (z - z0)
        H = Je.T @ Je + args.reg * np.eye(len(z))
        improved = False
        for _ in range(8):
            dz = np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-12), -g)
            z_new = z + np.clip(dz, -1.0, 1.0)
            pn, rn, Jpn, Jtn, okn, _ = trim_newton(F, to_theta(z_new), p)
            if okn:
                en = errors(pn)
                cn = float(en @ en + args.reg * np.sum((z_new - z0) ** 2))
                if cn < cost:
                    z, p, Jp, Jt, e, cost = z_new, pn, Jpn, Jtn, en, cn
                    lam = max(lam / 3, 1e-6)
                    improved = True
                    break
            lam *= 4
        history.append(cost)
        rel = (p - TARGET) / np.abs(TARGET)
        print(f"iter {it:2d}: cost {cost:.5g}, lambda {lam:.2g}, max rel err rigid "
              f"{np.max(np.abs(rel[:3])):.3%}, eta {np.max(np.abs(rel[3:])):.3%}", flush=True)
        if not improved or cost < 1e-8:
            break
    theta = to_theta(z)
    rel = report(p, theta, "final")
    met = bool(np.all(np.abs(rel) <= TOL))
    print(f"targets met (1 % rigid, 5 % eta): {met}; elapsed {time.time() - t0:.0f} s")

    params = {n: float(t) for (n, _, _), t in zip(PARAMS, theta)}
    params["beam.ei"] = k_ei * params["m"]
    out = {
        "parameters": params,
        "provenance": {
            "script": "scripts/calibrate_trim.py",
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "target": "paper Table 7 (Mach 8, 85,000 ft)",
            "target_values": dict(zip(NAMES, TARGET.tolist())),
            "achieved": dict(zip(NAMES, p.tolist())),
            "relative_errors": dict(zip(NAMES, rel.tolist())),
            "start_relative_errors": dict(zip(NAMES, rel0.tolist())),
            "start_parameters": {n: float(t) for (n, _, _), t in zip(PARAMS, theta0)},
            "bounds": {n: [a, b] for n, a, b in PARAMS},
            "targets_met": met,
            "eta_weight": args.eta_weight,
            "cost_history": history,
            "note": "calibration is not validation (docs/contract.md §11); the beam is the eq. 27 "
                    "calibrated beam (its shapes unchanged); its stiffness level beam.ei is "
                    "scaled with m (EI/m fixed) so that the structure, whose total mass is m, "
                    "keeps the eq. 27 frequencies",
            "ei_per_mass": k_ei,
        },
    }
    if args.write or args.out:
        path = args.out or os.path.join(os.path.dirname(__file__), "..", "jaxhsv", "vehicle",
                                        "calibrated_vehicle.json")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(out, f, indent=2)
        os.replace(tmp, path)
        print(f"wrote {os.path.abspath(path)}")
    else:
        print(json.dumps(out["parameters"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
