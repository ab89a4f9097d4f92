"""Can the beam give the paper's deflections at trim? Reachable set of Delta tau.

Question (docs/contract.md §5, §11): with the eq. 27 frequencies held, is there a physically
plausible beam (mass and stiffness distributions, point masses at documented stations, the split
between distributed and concentrated mass) for which the physics-based model's own trim at Mach 8,
85,000 ft gives the paper's Delta tau_1 = -2.3835 deg and Delta tau_2 = +0.7047 deg (section 3.1),
with alpha, delta_e, phi kept within 1 % of Table 7?

Method (ours):

1. The calibrated vehicle's trim (alpha*, delta_e*, phi*) is computed once.
2. For a candidate beam, the *static aeroelastic* problem at that rigid state is solved exactly:
   omega_i^2 eta_i = N_i(eta) (two Newton steps with the AD Jacobian dN/deta from the full
   physics-based model: every surface's pressure, the plume, the elevator; the loads move with
   Delta tau). This is the trim's structural equation with alpha, delta_e, phi held, so it gives
   the Delta tau that the trim would give if the rigid unknowns did not move.
3. The beam parameters are optimised by Adam (gradients through ``modes``' eigh and the model):
   maximise -Delta tau_1 (the paper's sign), or least squares on both targets, with
   sum(log omega/omega*)^2 as a stiff penalty, then the frequencies are polished to < 1e-9 by
   Gauss-Newton on (log EI0, EI shape P1, P2) alone.
4. Each optimum is checked by a *full* trim of the vehicle with that beam (all six unknowns), which
   reports how far alpha, delta_e, phi move.

Bounds (the "plausible" family; each named in docs/structure.md, numbers ours):
- total beam mass = the calibrated vehicle's one mass m (319.82 slug/ft): all of the
  vehicle's mass rides on the structure, concentrated or distributed;
- distributed mass m(xi) and stiffness EI(xi): log-Legendre degree 1-4 each, max/min <= R;
- three point masses at stations inside documented bays: forebody payload/avionics bay
  xi in [5, 45] ft, centre fuel tank xi in [30, 70] ft, engine xi in [47, 67] ft (the nacelle,
  L_f .. L_f + L_n); together at most a fraction P of the total mass.
The scan runs R in {2, 4, 10} x P in {0, 0.5, 0.7}, plus one deliberately implausible corner
(R = 30, P = 0.9) to show how the bound limits the answer.

What the paper's numbers would require is computed directly: scaling EI by s at fixed mass leaves
the mode shapes and loads unchanged and divides eta (hence Delta tau) by s, so the paper's
|Delta tau_1| needs s = Delta tau_1 / Delta tau_1,paper, i.e. omega scaled by sqrt(s) (eq. 27
violated), or equivalently the generalised forces N multiplied by 1/s.

5. ``--joint`` ("trim kept"): for a few of the optima, Table 7's alpha, delta_e, phi are held
   exactly and the six trim equations are solved for eta and three trim-calibrated parameters
   (c_e, x_cg, eta_c; bounds of scripts/calibrate_trim.py), so Delta tau is read at Table 7's
   trim; the shipped beam is the check (it must give back the calibrated values).

Run (resumable: finished cases are kept in the checkpoint and skipped):
    JAX_ENABLE_X64=1 .venv/bin/python scripts/calibrate_deflections.py [--quick] [--joint]
Writes ``jaxhsv/structure/deflection_study.json`` (read by the report; small).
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
jax.config.update(
    "jax_compilation_cache_dir", os.environ.get("JAXHSV_PY_CACHE", "/tmp/cache_h11c_py")
)

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import optax  # noqa: E402

import jaxhsv  # noqa: E402
from jaxhsv import paper as _paper  # noqa: E402
from jaxhsv.analysis import trim  # noqa: E402
from jaxhsv.atmosphere import us76  # noqa: E402
from jaxhsv.models.fpm import PhysicsModel  # noqa: E402
from jaxhsv.structure import (  # noqa: E402
    OMEGA_PAPER,
    Beam,
    beam_from_record,
    eta_to_paper,
    mass_distribution,
    modes,
    stiffness_distribution,
    total_mass,
)
from jaxhsv.vehicle import calibrated_vehicle  # noqa: E402


OUT = os.path.join(os.path.dirname(__file__), "..", "jaxhsv", "structure", "deflection_study.json")
L = 100.0  # ft [lit]
DEG = 4  # Legendre degree of log m and log EI (ours, as scripts/calibrate_beam.py)
N_BASIS = 24  # as the shipped beam (omega converged to < 1e-8)
#: Point-mass stations [ft from the nose] (ours; documented bays, docs/structure.md).
STATIONS = {
    "payload/avionics (forebody bay)": (5.0, 45.0),
    "fuel (centre tank)": (30.0, 70.0),
    "engine (nacelle, L_f .. L_f + L_n)": (47.0, 67.0),
}
LO = np.array([v[0] for v in STATIONS.values()])
HI = np.array([v[1] for v in STATIONS.values()])
TARGET = np.radians(np.asarray(_paper.DELTA_TAU_DEG))  # rad, paper section 3.1
CASES = [
    (2.0, 0.0),
    (4.0, 0.0),
    (10.0, 0.0),
    (2.0, 0.5),
    (4.0, 0.5),
    (10.0, 0.5),
    (4.0, 0.7),
    (10.0, 0.7),
    (30.0, 0.9),
]
QUICK_CASES = [(4.0, 0.0), (4.0, 0.5)]
N_P = 2 * DEG + 1 + 2 * len(STATIONS)


def beam_of(p, m_total, pmax):
    """Beam from p = (c1..c4, d1..d4, log EI0, z_pos(3), z_mass(3)).

    Station positions lo + (hi - lo) sigmoid(z_pos); point-mass fractions pmax * softmax(z_mass,
    0)[:3] (sum <= pmax); the distributed mass carries the rest of ``m_total``.
    """
    c, d, lei = p[:DEG], p[DEG : 2 * DEG], p[2 * DEG]
    zp, zm = p[2 * DEG + 1 : 2 * DEG + 4], p[2 * DEG + 4 :]
    pos = LO + (HI - LO) * jax.nn.sigmoid(zp)
    frac = pmax * jax.nn.softmax(jnp.concatenate([zm, jnp.zeros(1)]))[:3]
    pm = m_total * frac
    unit = Beam(L, 1.0, 1.0, mass_shape=c, ei_shape=d, n_basis=N_BASIS)
    m0 = m_total * (1.0 - jnp.sum(frac)) / total_mass(unit)
    return Beam(
        L,
        m0,
        jnp.exp(lei),
        mass_shape=c,
        ei_shape=d,
        point_positions=pos,
        point_masses=pm,
        n_basis=N_BASIS,
    )


def with_beam(veh, beam):
    return eqx.tree_at(lambda v: v.beam, veh, beam)


class Setup:
    """The calibrated vehicle, its trim and the fixed-state static aeroelastic solve."""

    def __init__(self):
        self.veh = calibrated_vehicle()
        self.m_total = float(self.veh.m)
        self.h = 85000.0
        self.V = 8.0 * float(us76(self.h).a)
        t0 = time.perf_counter()
        self.tr = trim(PhysicsModel(self.veh), mach=8.0, altitude=self.h, throw=True)
        self.t_trim = time.perf_counter() - t0
        self.alpha, self.de, self.phi = (
            float(self.tr.alpha),
            float(self.tr.delta_e),
            float(self.tr.phi),
        )
        self.xi = jnp.linspace(0.0, L, 101)
        self.parts_jit = jax.jit(self.parts)

    def static(self, beam):
        """eta, (dtau1, dtau2) [rad] solving omega^2 eta = N(eta) at the fixed rigid trim."""
        model = PhysicsModel(with_beam(self.veh, beam))
        w2 = model.modes.omega**2
        z3 = jnp.zeros(3)

        def N(eta):
            return model.forces(self.V, self.h, self.alpha, 0.0, eta, z3, self.de, self.phi).N

        eta = N(z3) / w2
        for _ in range(2):  # Newton on omega^2 eta - N(eta) with the AD Jacobian
            J = jnp.diag(w2) - jax.jacfwd(N)(eta)
            eta = eta - jnp.linalg.solve(J, w2 * eta - N(eta))
        md = model.modes
        return eta, jnp.stack([md.Phi1 @ eta, md.Phi2 @ eta]), md.omega

    def parts(self, p, pmax, R):
        beam = beam_of(p, self.m_total, pmax)
        eta, dt, om = self.static(beam)
        rw = jnp.log(om) - jnp.log(jnp.asarray(OMEGA_PAPER))
        lm = jnp.log(mass_distribution(beam, self.xi))
        le = jnp.log(stiffness_distribution(beam, self.xi))
        pen = (
            jax.nn.relu(jnp.ptp(lm) - jnp.log(R)) ** 2 + jax.nn.relu(jnp.ptp(le) - jnp.log(R)) ** 2
        )
        return rw, dt, pen, eta


def objective(dt, kind_w):
    """kind_w = 1: maximise -dtau1 (the paper's sign); kind_w = 0: least squares on both."""
    fit = jnp.sum(((dt - TARGET) / jnp.abs(TARGET)) ** 2)
    return kind_w * dt[0] / abs(TARGET[0]) + (1.0 - kind_w) * fit


KINDS = {"max_dtau1": 1.0, "fit_both": 0.0}


def start_point(setup):
    """The shipped beam's shapes (padded) with no point masses, as a p vector."""
    b = setup.veh.beam
    c = np.zeros(DEG)
    d = np.zeros(DEG)
    c[: len(b.mass_shape)] = np.asarray(b.mass_shape)
    d[: len(b.ei_shape)] = np.asarray(b.ei_shape)
    # the shipped beam carries 300 slug/ft; with m_total = 319.6 the EI level scales with it
    lei = np.log(float(b.ei) * setup.m_total / float(total_mass(b)))
    return jnp.asarray(np.concatenate([c, d, [lei], np.zeros(3), np.full(3, -4.0)]))


_OPT = optax.adam(0.03)


def make_step(setup):
    """One compiled Adam step; the bound (P, R) and the objective are inputs (one compile)."""

    def loss(p, pmax, R, kind_w):
        rw, dt, pen, _ = setup.parts(p, pmax, R)
        return 1e4 * jnp.sum(rw**2) + objective(dt, kind_w) + 1e3 * pen

    @jax.jit
    def step(p, state, pmax, R, kind_w):
        val, g = jax.value_and_grad(loss)(p, pmax, R, kind_w)
        upd, state = _OPT.update(g, state, p)
        return optax.apply_updates(p, upd), state, val

    return step


def optimise(setup, step, p0, pmax, R, kind, steps):
    state = _OPT.init(p0)
    p = p0
    args = (jnp.asarray(pmax, float), jnp.asarray(R, float), jnp.asarray(KINDS[kind]))
    for _ in range(steps):
        p, state, _ = step(p, state, *args)
    return polish(setup, p, pmax)


def polish(setup, p, pmax, iters=8):
    """Hold eq. 27 exactly: damped Gauss-Newton on (EI P2, EI P4, log EI0) for the log-frequency
    error (the symmetric terms: an antisymmetric change has no first-order effect on a symmetric
    beam's frequencies, so P1/P3 would give a singular Jacobian there)."""
    idx = jnp.array([DEG + 1, DEG + 3, 2 * DEG])

    @jax.jit
    def resid(q, p):
        pp = p.at[idx].set(q)
        om = modes(beam_of(pp, setup.m_total, pmax)).omega
        return jnp.log(om) - jnp.log(jnp.asarray(OMEGA_PAPER))

    q = p[idx]
    for _ in range(iters):
        r = resid(q, p)
        J = jax.jacfwd(resid)(q, p)
        q = q - jnp.linalg.solve(J.T @ J + 1e-12 * jnp.eye(3), J.T @ r)
    return p.at[idx].set(q)


def describe(setup, p, pmax, R, full_trim=True):
    beam = beam_of(p, setup.m_total, pmax)
    rw, dt, pen, eta = setup.parts_jit(p, jnp.asarray(pmax, float), jnp.asarray(R, float))
    md_ = mass_distribution(beam, setup.xi)
    ed = stiffness_distribution(beam, setup.xi)
    out = {
        "omega": np.asarray(modes(beam).omega).tolist(),
        "omega_rel_err_max": float(np.max(np.abs(np.expm1(np.asarray(rw))))),
        "static_dtau_deg": np.degrees(np.asarray(dt)).tolist(),
        "static_eta": np.asarray(eta).tolist(),
        "mass_max_over_min": float(jnp.max(md_) / jnp.min(md_)),
        "ei_max_over_min": float(jnp.max(ed) / jnp.min(ed)),
        "point_positions_ft": np.asarray(beam.point_positions).tolist(),
        "point_masses_slug_per_ft": np.asarray(beam.point_masses).tolist(),
        "point_mass_fraction": float(jnp.sum(beam.point_masses) / setup.m_total),
        "inside_bounds": bool(float(pen) < 1e-8),
        "beam": {
            "length": L,
            "mass_per_length": float(beam.mass_per_length),
            "ei": float(beam.ei),
            "mass_shape": np.asarray(beam.mass_shape).tolist(),
            "ei_shape": np.asarray(beam.ei_shape).tolist(),
            "point_positions": np.asarray(beam.point_positions).tolist(),
            "point_masses": np.asarray(beam.point_masses).tolist(),
            "n_basis": N_BASIS,
        },
    }
    if full_trim:
        veh = with_beam(setup.veh, beam)
        model = PhysicsModel(veh)
        tr = trim(model, mach=8.0, altitude=setup.h, guess=setup.tr)
        ok = bool(tr.converged)
        out["trim_converged"] = ok
        if ok:
            d1, d2 = model.modes.delta_tau(tr.eta)
            want = (_paper.TABLE7["alpha_deg"], _paper.TABLE7["delta_e_deg"], _paper.TABLE7["phi"])
            got = (float(np.degrees(tr.alpha)), float(np.degrees(tr.delta_e)), float(tr.phi))
            out["trim"] = {
                "alpha_deg": got[0],
                "delta_e_deg": got[1],
                "phi": got[2],
                "rel_err_vs_table7": [g / w - 1.0 for g, w in zip(got, want)],
                "eta": np.asarray(tr.eta).tolist(),
                "eta_paper_B": np.asarray(eta_to_paper(tr.eta)).tolist(),
                "delta_tau_deg": [float(np.degrees(d1)), float(np.degrees(d2))],
            }
    return out


def required(setup):
    """What the paper's Delta tau_1 needs with the shipped beam's shapes: EI and omega scaled."""
    b0 = setup.veh.beam
    _, dt0, om0 = setup.static(b0)
    rows = []
    for s in (1.0, 0.5, 0.2, 0.1, 0.05, 0.035):
        b = eqx.tree_at(lambda b: b.ei, b0, b0.ei * s)
        _, dt, om = setup.static(b)
        rows.append(
            {
                "ei_scale": s,
                "omega1": float(om[0]),
                "static_dtau_deg": np.degrees(np.asarray(dt)).tolist(),
            }
        )
    lin = float(dt0[0]) / TARGET[0]  # first-order (fixed-load) EI scale for the paper's dtau1
    lin2 = float(dt0[1]) / TARGET[1]
    return {
        "shipped_beam_static_dtau_deg": np.degrees(np.asarray(dt0)).tolist(),
        "ei_scale_for_paper_dtau1_fixed_loads": lin,
        "omega_for_paper_dtau1_rad_s": (np.asarray(om0) * np.sqrt(lin)).tolist(),
        "ei_scale_for_paper_dtau2_fixed_loads": lin2,
        "generalised_force_factor_for_paper_dtau1": 1.0 / lin,
        "generalised_force_factor_for_paper_dtau2": 1.0 / lin2,
        "ei_scan": rows,
    }


def _objective_value(dt_deg, kind):
    return float(objective(jnp.radians(jnp.asarray(dt_deg)), KINDS[kind]))


def remap(p_prev, P_prev, P):
    """Re-express a finished case's p under another point-mass bound P (same beam if P >= the
    masses it carries): the softmax logits are recomputed from its point-mass fractions."""
    p_prev = jnp.asarray(p_prev)
    zm = p_prev[2 * DEG + 4 :]
    f = P_prev * jax.nn.softmax(jnp.concatenate([zm, jnp.zeros(1)]))[:3]
    if P <= 0:
        return p_prev.at[2 * DEG + 4 :].set(-6.0)
    q = jnp.clip(f / P, 1e-6, 1.0)
    rest = jnp.clip(1.0 - jnp.sum(f) / P, 1e-6, 1.0)
    return p_prev.at[2 * DEG + 4 :].set(jnp.log(q) - jnp.log(rest))


def run_case(setup, step, data, p0, R, pmax, kind, steps, full_trim, only_warm=False):
    """Optimise one (R, P, objective) case from the default start and from the best finished case
    whose bounds lie inside this one (a continuation in the bound); keep the better."""
    # with point masses, start from a forebody-heavy split (the paper's sign of dtau1 is a
    # drooping nose); without, from the shipped shapes
    starts = []
    if not only_warm:
        starts.append(p0.at[2 * DEG + 4 :].set(jnp.array([1.0, -1.0, -1.0])) if pmax > 0 else p0)
    inner = [c for c in data["cases"].values() if c["R"] <= R and c["P"] <= pmax and "p" in c]
    if inner:
        w = min(inner, key=lambda c: _objective_value(c["static_dtau_deg"], kind))
        starts.append(remap(w["p"], w["P"], pmax))
    best = None
    for s0 in starts:
        p = optimise(setup, step, s0, pmax, R, kind, steps)
        rw, dt, pen, _ = setup.parts_jit(p, jnp.asarray(pmax, float), jnp.asarray(R, float))
        val = _objective_value(np.degrees(np.asarray(dt)), kind) + 1e3 * float(pen)
        if best is None or val < best[0]:
            best = (val, p)
    d = describe(setup, best[1], pmax, R, full_trim=full_trim)
    d.update(
        R=R,
        P=pmax,
        objective=kind,
        steps=steps,
        n_starts=len(starts),
        p=np.asarray(best[1]).tolist(),
    )
    return d


def _print_case(key, d):
    tr = d.get("trim", {})
    print(
        f"{key:28s} static dtau {d['static_dtau_deg'][0]:+.4f} "
        f"{d['static_dtau_deg'][1]:+.4f} deg; omega err {d['omega_rel_err_max']:.1e};"
        f" m max/min {d['mass_max_over_min']:.2f}, EI max/min "
        f"{d['ei_max_over_min']:.2f}, points {d['point_mass_fraction']:.2f}; trim "
        + (
            f"dtau {tr['delta_tau_deg'][0]:+.4f} {tr['delta_tau_deg'][1]:+.4f}, "
            f"alpha/de/phi err " + " ".join(f"{e:+.1%}" for e in tr["rel_err_vs_table7"])
            if tr
            else "n/a"
        )
        + f" ({d.get('seconds', 0)} s, {d['n_starts']} start(s))",
        flush=True,
    )


#: Trim parameters re-fitted in the "trim kept" stage, with the bounds of scripts/calibrate_trim.py.
JOINT = {"c_e": (6.0, 20.0), "x_cg": (45.0, 65.0), "eta_c": (0.5, 1.0)}
JOINT_CASES = (
    "shipped",
    "R=4,P=0.7,max_dtau1",
    "R=10,P=0.5,max_dtau1",
    "R=10,P=0.7,fit_both",
    "R=30,P=0.9,max_dtau1",
)


def joint_trim_kept(setup, beam, iters=12):
    """Keep Table 7's alpha, delta_e, phi *exactly* with this beam: solve the six trim equations
    (V', alpha', Q', and omega^2 eta = N) for (eta, c_e, x_cg, eta_c) by Newton with the AD
    Jacobian (the model is rebuilt from the vehicle inside, so dN/d(c_e, x_cg) is included).

    Returns a dict with the re-fitted parameters, whether they stay in the calibrate_trim bounds,
    the residual, and Delta tau at this kept trim."""
    from jaxhsv.dynamics import eom

    T7 = _paper.TABLE7
    a, de, ph = np.radians(T7["alpha_deg"]), np.radians(T7["delta_e_deg"]), T7["phi"]
    veh0 = with_beam(setup.veh, beam)
    names = list(JOINT)

    def model_of(q):
        veh = veh0
        for k, name in enumerate(names):
            veh = eqx.tree_at(lambda v, n=name: getattr(v, n), veh, q[3 + k])
        return PhysicsModel(veh)

    def resid(q):
        m = model_of(q)
        eta = q[:3]
        x = jnp.concatenate(
            [
                jnp.stack([setup.V, a, 0.0, a, setup.h]),
                jnp.stack([eta, jnp.zeros(3)], -1).reshape(-1),
            ]
        )
        xd = eom(m, x, jnp.stack([de, ph]))
        g = 32.174
        ell = jnp.sqrt(m.Iyy / m.mass)
        rows = jnp.stack([xd[0] / g, xd[1] * setup.V / g, xd[2] * ell / g])
        return jnp.concatenate([rows, xd[6::2][:3] / m.omega**2])

    rj = jax.jit(lambda q: (resid(q), jax.jacfwd(resid)(q)))
    q = jnp.concatenate(
        [jnp.asarray(setup.tr.eta), jnp.asarray([float(getattr(setup.veh, n)) for n in names])]
    )
    for _ in range(iters):
        r, J = rj(q)
        if not np.all(np.isfinite(np.asarray(r))):
            break
        q = q - jnp.linalg.solve(J, r)
    r, _ = rj(q)
    md = modes(beam)
    pars = {n: float(q[3 + k]) for k, n in enumerate(names)}
    return {
        "parameters": pars,
        "start_parameters": {n: float(getattr(setup.veh, n)) for n in names},
        "inside_calibrate_trim_bounds": bool(
            all(lo <= pars[n] <= hi for n, (lo, hi) in JOINT.items())
        ),
        "max_scaled_residual": float(np.max(np.abs(np.asarray(r)))),
        "eta": np.asarray(q[:3]).tolist(),
        "eta_paper_B": np.asarray(eta_to_paper(q[:3])).tolist(),
        "delta_tau_deg": [float(np.degrees(md.Phi1 @ q[:3])), float(np.degrees(md.Phi2 @ q[:3]))],
    }


def _save(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.abspath(OUT))
    ap.add_argument("--quick", action="store_true", help="two cases, 60 steps (a smoke run)")
    ap.add_argument("--steps", type=int, default=2000, help="Adam steps per case")
    ap.add_argument(
        "--max-cases",
        type=int,
        default=99,
        help="stop after this many new cases (checkpointing; rerun to resume)",
    )
    ap.add_argument("--no-trim", action="store_true", help="skip the full-trim check")
    ap.add_argument(
        "--joint",
        action="store_true",
        help="after the scan: keep Table 7's alpha, delta_e, phi exactly for the "
        "JOINT_CASES beams by re-fitting c_e, x_cg, eta_c (trim kept)",
    )
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    setup = Setup()
    data = {}
    if os.path.exists(args.out) and not args.quick:
        with open(args.out) as f:
            data = json.load(f)
    data.setdefault("cases", {})
    p0 = start_point(setup)
    if "required" not in data:
        data["shipped"] = describe(
            setup, polish(setup, p0, 0.0), 0.0, 1e9, full_trim=not args.no_trim
        )
        data["required"] = required(setup)
        _save(args.out, data)
    sh, rq = data["shipped"], data["required"]
    print(
        f"calibrated vehicle trim: alpha {np.degrees(setup.alpha):.5f} deg, delta_e "
        f"{np.degrees(setup.de):.5f} deg, phi {setup.phi:.6f} (trim {setup.t_trim:.1f} s)"
    )
    print(
        f"shipped-shape beam at m = {setup.m_total:.2f} slug/ft: static dtau "
        f"{sh['static_dtau_deg'][0]:+.4f}, {sh['static_dtau_deg'][1]:+.4f} deg"
    )
    print(
        f"paper's dtau1 needs EI x {rq['ei_scale_for_paper_dtau1_fixed_loads']:.4f} "
        f"(omega1 {rq['omega_for_paper_dtau1_rad_s'][0]:.2f} rad/s) or N x "
        f"{rq['generalised_force_factor_for_paper_dtau1']:.1f}; dtau2 needs N x "
        f"{rq['generalised_force_factor_for_paper_dtau2']:.2f}"
    )
    cases = QUICK_CASES if args.quick else CASES
    step = make_step(setup)
    steps = 60 if args.quick else args.steps
    new = 0
    for R, pmax in cases:
        for kind in ("max_dtau1", "fit_both", "max_dtau1_again"):
            key = f"R={R:g},P={pmax:g},{kind.replace('_again', '')}"
            if kind == "max_dtau1_again":
                # a second try at the maximum from the fit's optimum when that went further
                c_max, c_fit = (
                    data["cases"].get(key),
                    data["cases"].get(f"R={R:g},P={pmax:g},fit_both"),
                )
                if (
                    not (c_max and c_fit)
                    or c_fit["static_dtau_deg"][0] >= c_max["static_dtau_deg"][0]
                ):
                    continue
                if c_max.get("restarted"):
                    continue
            elif key in data["cases"]:
                continue
            if new >= args.max_cases:
                print(f"stopping after {new} new cases (rerun to resume)")
                _save(args.out, data)
                return 0
            t1 = time.perf_counter()
            kind0 = kind.replace("_again", "")
            d = run_case(
                setup,
                step,
                data,
                p0,
                R,
                pmax,
                kind0,
                steps,
                not args.no_trim,
                only_warm=kind == "max_dtau1_again",
            )
            if kind == "max_dtau1_again":
                d["restarted"] = True
                if d["static_dtau_deg"][0] >= data["cases"][key]["static_dtau_deg"][0]:
                    data["cases"][key]["restarted"] = True
                    _save(args.out, data)
                    continue
            d.update(seconds=round(time.perf_counter() - t1, 1))
            data["cases"][key] = d
            new += 1
            _print_case(key, d)
            _save(args.out, data)
    if args.joint:
        data.setdefault("trim_kept", {})
        for key in JOINT_CASES:
            if key in data["trim_kept"] or (key != "shipped" and key not in data["cases"]):
                continue
            t1 = time.perf_counter()
            if key == "shipped":  # check: must give back the calibrated parameters
                beam = setup.veh.beam
            else:
                beam = beam_from_record(data["cases"][key]["beam"])
            j = joint_trim_kept(setup, beam)
            j["seconds"] = round(time.perf_counter() - t1, 1)
            data["trim_kept"][key] = j
            print(
                f"trim kept, {key}: dtau {j['delta_tau_deg'][0]:+.4f} "
                f"{j['delta_tau_deg'][1]:+.4f} deg with {j['parameters']} (inside bounds: "
                f"{j['inside_calibrate_trim_bounds']}, residual {j['max_scaled_residual']:.1e},"
                f" {j['seconds']} s)",
                flush=True,
            )
            _save(args.out, data)
    data["provenance"] = {
        "script": "scripts/calibrate_deflections.py",
        "jaxhsv_version": jaxhsv.__version__,
        "jax_version": jax.__version__,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "quick": args.quick,
        "stations_ft": STATIONS,
        "m_total_slug_per_ft": setup.m_total,
        "paper_delta_tau_deg": list(_paper.DELTA_TAU_DEG),
        "elapsed_s": round(time.perf_counter() - t0, 1),
    }
    _save(args.out, data)
    print(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
