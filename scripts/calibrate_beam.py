"""Calibrate the free-free beam to the paper's natural frequencies (eq. 27), docs/contract.md
§5 and §11.

Reproducible: ``.venv/bin/python scripts/calibrate_beam.py [--out PATH] [--no-write]``.
Writes ``jaxhsv/structure/calibrated_beam.json`` (atomically, with provenance) that
``jaxhsv.structure.calibrated_beam()`` loads, and prints the achieved errors.

Parameterisation (ours; docs/contract.md §5 leaves it open): L = 100 ft [lit]; total mass fixed at
300 slug/ft [parker] (m0 follows from the shape); log m(xi) and log EI(xi) are Legendre series in
s = 2 xi / L - 1 up to degree 4 (Beam.mass_shape, Beam.ei_shape); no point masses.

Stage 1 (the shipped beam): only the symmetric terms P2, P4 of m and EI plus the EI level, five
unknowns for three frequencies. Adam on sum(log(omega/omega*)^2) + 1e-6 |shape|^2 (the small
ridge picks the solution nearest the uniform beam), then optax L-BFGS on the frequency residual
alone.

Stage 2 (diagnostic, recorded under ``delta_tau_study``; it does not change the shipped beam): all
degrees 1-4 free, the frequencies held by a stiff penalty (then polished by L-BFGS), and the flexible
rotations dtau1, dtau2 at the Table 7 eta pushed towards the paper's values, with the
distributions kept physically plausible (max/min of m and of EI each <= R, R = 4 and 10). With
docs/contract.md §1's sign convention (phi_i(0) > 0) every phi_i'(0) < 0 (oscillation property
of free-free beams), so with the paper's all-negative eta dtau1 > 0 can never take the paper's
sign; stage 2 therefore targets the sign-flipped values (+2.3835, -0.7047) deg, i.e. the
magnitudes, which is what a paper using phi_i(0) < 0 (or w positive up) would print. See
docs/structure.md.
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

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import optax  # noqa: E402

import jaxhsv  # noqa: E402
from jaxhsv.cli._common import atomic_write_text  # noqa: E402
from jaxhsv.structure import (  # noqa: E402
    DELTA_TAU_PAPER_DEG,
    ETA_TABLE7,
    M_TOTAL_PARKER,
    OMEGA_PAPER,
    Beam,
    mass_distribution,
    modes,
    stiffness_distribution,
    total_mass,
)
from jaxhsv.structure._beam import CALIBRATION_FILE  # noqa: E402


L = 100.0  # ft [lit]
DEG = 4  # Legendre degree of log m and log EI (ours)
N_BASIS = 24  # elastic basis functions: omega_1..3 converged to < 1e-8 (vs 40) for this beam;
# with 12 the third frequency is still 3e-5 off its converged value (docs/structure.md)
SYM = np.array([0.0, 1.0, 0.0, 1.0])  # mask: P2 and P4 only (symmetric about mid-length)
ALL = np.ones(DEG)


def beam_of(p, mask_m=SYM, mask_e=SYM):
    """Beam from p = (c1..c4, d1..d4, log EI0); m0 set so the total mass is 300 slug/ft."""
    c = p[:DEG] * mask_m
    d = p[DEG : 2 * DEG] * mask_e
    unit = Beam(L, 1.0, 1.0, mass_shape=c, ei_shape=d, n_basis=N_BASIS)
    m0 = M_TOTAL_PARKER / total_mass(unit)
    return Beam(L, m0, jnp.exp(p[-1]), mass_shape=c, ei_shape=d, n_basis=N_BASIS)


def freq_residual(p, **kw):
    return jnp.log(modes(beam_of(p, **kw)).omega) - jnp.log(jnp.asarray(OMEGA_PAPER))


def run_adam(loss, p, steps, lr):
    opt = optax.adam(lr)
    state = opt.init(p)

    @jax.jit
    def step(p, state):
        val, g = jax.value_and_grad(loss)(p)
        upd, state = opt.update(g, state, p)
        return optax.apply_updates(p, upd), state, val

    for _ in range(steps):
        p, state, val = step(p, state)
    return p, float(val)


def run_lbfgs(loss, p, steps, tol=1e-15):
    opt = optax.lbfgs()
    state = opt.init(p)
    vg = optax.value_and_grad_from_state(loss)

    @jax.jit
    def step(p, state):
        val, g = vg(p, state=state)
        upd, state = opt.update(g, state, p, value=val, grad=g, value_fn=loss)
        return optax.apply_updates(p, upd), state, val, jnp.max(jnp.abs(g))

    n_done = 0
    while n_done < steps:
        p, state, val, _ = step(p, state)
        n_done += 1
        if float(val) < tol:
            break
    return p, float(loss(p)), n_done


def describe(beam):
    m = modes(beam)
    xi = jnp.linspace(0.0, L, 401)
    md = np.asarray(mass_distribution(beam, xi))
    ed = np.asarray(stiffness_distribution(beam, xi))
    dt1, dt2 = m.delta_tau(jnp.asarray(ETA_TABLE7))
    omega = np.asarray(m.omega)
    return {
        "omega": omega.tolist(),
        "omega_rel_err": (omega / np.asarray(OMEGA_PAPER) - 1.0).tolist(),
        "phi_prime_nose": np.asarray(m.Phi1).tolist(),
        "phi_prime_tail": np.asarray(m.Phi2).tolist(),
        "delta_tau1_deg": float(np.degrees(dt1)),
        "delta_tau2_deg": float(np.degrees(dt2)),
        "mass_max_over_min": float(md.max() / md.min()),
        "ei_max_over_min": float(ed.max() / ed.min()),
        "total_mass": float(total_mass(beam)),
    }


def stage1():
    p0 = jnp.zeros(2 * DEG + 1).at[-1].set(np.log(2.0e8))
    ridge = lambda p: (
        jnp.sum(freq_residual(p) ** 2) + 1e-6 * jnp.sum((p[:-1] * np.r_[SYM, SYM]) ** 2)
    )
    p, v_adam = run_adam(ridge, p0, 400, 0.02)
    pure = lambda p: jnp.sum(freq_residual(p) ** 2)
    p, v, n_it = run_lbfgs(pure, p, 200)
    return p, {"adam_loss": v_adam, "lbfgs_loss": v, "lbfgs_iterations": n_it}


def stage2(p_start, ratio_bound, objective):
    """Push dtau towards the sign-flipped paper values under max/min(m), max/min(EI) <= bound."""
    eta = jnp.asarray(ETA_TABLE7)
    tgt = -jnp.deg2rad(jnp.asarray(DELTA_TAU_PAPER_DEG))  # magnitudes, contract's signs
    xi = jnp.linspace(0.0, L, 101)
    log_r = np.log(ratio_bound)

    def parts(p):
        b = beam_of(p, ALL, ALL)
        md = modes(b)
        d = jnp.stack(md.delta_tau(eta))
        rw = jnp.log(md.omega) - jnp.log(jnp.asarray(OMEGA_PAPER))
        lm = jnp.log(mass_distribution(b, xi))
        le = jnp.log(stiffness_distribution(b, xi))
        pen = jax.nn.relu(jnp.ptp(lm) - log_r) ** 2 + jax.nn.relu(jnp.ptp(le) - log_r) ** 2
        return rw, d, pen

    if objective == "dtau1":  # largest dtau1 towards +2.3835 deg
        obj = lambda d: -d[0] / tgt[0]
    else:  # both, least squares relative to |target|
        obj = lambda d: jnp.sum((d - tgt) ** 2) / jnp.sum(tgt**2)

    def loss(p):
        rw, d, pen = parts(p)
        return 1e4 * jnp.sum(rw**2) + obj(d) + 1e3 * pen

    p, _ = run_adam(loss, p_start, 1500, 0.01)

    def polish(p):  # hold the frequencies exactly, stay inside the bound
        rw, _, pen = parts(p)
        return jnp.sum(rw**2) + 1e3 * pen

    p, _, _ = run_lbfgs(polish, p, 100, tol=1e-20)
    return p


def normalisation_table(beam):
    """dtau at Table 7 eta if the same mode shapes were normalised in other common ways."""
    md = modes(beam)
    xi = jnp.linspace(0.0, L, 2001)
    phi = np.asarray(md.phi(xi))
    w = np.full(xi.shape, float(xi[1] - xi[0]))
    w[[0, -1]] *= 0.5
    l2 = np.sqrt((w[:, None] * phi**2).sum(0))
    scales = {
        "mass-normalised (the model's)": np.ones(3),
        "phi_i(0) = 1": 1.0 / phi[0],
        "int phi^2 dxi = 1": 1.0 / l2,
        "int phi^2 dxi = L (classic uniform-beam modes)": np.sqrt(L) / l2,
    }
    eta = np.asarray(ETA_TABLE7)
    out = {}
    for k, sc in scales.items():
        d1 = float(np.degrees(np.dot(np.asarray(md.Phi1) * sc, eta)))
        d2 = float(np.degrees(np.dot(np.asarray(md.Phi2) * sc, eta)))
        out[k] = {"delta_tau1_deg": d1, "delta_tau2_deg": d2}
    return out


def beam_json(beam):
    return {
        "length": float(beam.length),
        "mass_per_length": float(beam.mass_per_length),
        "ei": float(beam.ei),
        "mass_shape": np.asarray(beam.mass_shape).tolist(),
        "ei_shape": np.asarray(beam.ei_shape).tolist(),
        "point_positions": np.asarray(beam.point_positions).tolist(),
        "point_masses": np.asarray(beam.point_masses).tolist(),
        "n_basis": beam.n_basis,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=CALIBRATION_FILE, help="output JSON path")
    ap.add_argument("--no-write", action="store_true", help="only print")
    ap.add_argument("--skip-stage2", action="store_true", help="frequencies only (faster)")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    p1, info1 = stage1()
    b1 = beam_of(p1)
    d1 = describe(b1)
    print("stage 1 (frequencies; symmetric P2, P4 terms of log m and log EI):")
    for i in range(3):
        print(
            f"  omega{i + 1} = {d1['omega'][i]:.6f} rad/s  target {OMEGA_PAPER[i]}  "
            f"rel.err {d1['omega_rel_err'][i]:+.2e}"
        )
    print(f"  mass_shape = {np.asarray(b1.mass_shape)}  ei_shape = {np.asarray(b1.ei_shape)}")
    print(
        f"  m0 = {float(b1.mass_per_length):.6f} slug/ft^2, EI0 = {float(b1.ei):.6e} lbf ft^2/ft,"
        f" total mass {d1['total_mass']:.6f} slug/ft"
    )
    print(f"  m max/min = {d1['mass_max_over_min']:.3f}, EI max/min = {d1['ei_max_over_min']:.3f}")
    print(f"  Phi1 = {d1['phi_prime_nose']}, Phi2 = {d1['phi_prime_tail']}")
    print(
        f"  at Table 7 eta: dtau1 = {d1['delta_tau1_deg']:+.4f} deg (paper "
        f"{DELTA_TAU_PAPER_DEG[0]}), dtau2 = {d1['delta_tau2_deg']:+.4f} deg (paper "
        f"{DELTA_TAU_PAPER_DEG[1]})"
    )
    worst = max(abs(e) for e in d1["omega_rel_err"])
    ok = worst <= 1e-4
    print(f"  worst relative frequency error {worst:.2e} ({'meets' if ok else 'MISSES'} 1e-4)")

    study = {}
    if not args.skip_stage2:
        print("stage 2 (diagnostic): how close can dtau get with plausible distributions?")
        print(
            "  targets in the contract's sign convention: dtau1 = +2.3835, dtau2 = -0.7047 deg"
            " (magnitudes)"
        )
        for bound in (4.0, 10.0):
            for objective in ("dtau1", "both"):
                b2 = beam_of(stage2(p1, bound, objective), ALL, ALL)
                d2 = describe(b2)
                key = f"max/min<={bound:g}, objective={objective}"
                study[key] = {"achieved": d2, "beam": beam_json(b2)}
                print(
                    f"  {key:34s} dtau1 = {d2['delta_tau1_deg']:+.4f} deg, dtau2 = "
                    f"{d2['delta_tau2_deg']:+.4f} deg, worst omega err "
                    f"{max(abs(e) for e in d2['omega_rel_err']):.1e}, m max/min "
                    f"{d2['mass_max_over_min']:.2f}, EI max/min {d2['ei_max_over_min']:.2f}"
                )
        s1 = -DELTA_TAU_PAPER_DEG[0] / d1["delta_tau1_deg"]
        s2 = -DELTA_TAU_PAPER_DEG[1] / d1["delta_tau2_deg"]
        implied = {
            "mode_scale_for_dtau1": s1,
            "mode_scale_for_dtau2": s2,
            "total_mass_for_dtau1_slug_per_ft": M_TOTAL_PARKER / s1**2,
            "total_mass_for_dtau2_slug_per_ft": M_TOTAL_PARKER / s2**2,
        }
        study["implied_by_shipped_beam_shapes"] = implied
        print(
            f"  with the shipped beam's shapes, the paper's |dtau1| needs the modes scaled by "
            f"{s1:.1f} (total mass {implied['total_mass_for_dtau1_slug_per_ft']:.3f} slug/ft "
            f"instead of 300), |dtau2| by {s2:.1f} "
            f"({implied['total_mass_for_dtau2_slug_per_ft']:.3f} slug/ft): no single scale fits both"
        )
        table = normalisation_table(b1)
        study["other_normalisations_shipped_beam"] = table
        print("  shipped beam, other normalisations of the same shapes:")
        for k, v in table.items():
            print(
                f"    {k:48s} dtau1 = {v['delta_tau1_deg']:+.4f} deg, dtau2 = "
                f"{v['delta_tau2_deg']:+.4f} deg"
            )

    out = {
        "description": "Free-free beam calibrated to the paper's eq. 27 frequencies "
        "(scripts/calibrate_beam.py). Calibration, not validation.",
        "beam": beam_json(b1),
        "targets": {
            "omega": list(OMEGA_PAPER),
            "delta_tau_deg": list(DELTA_TAU_PAPER_DEG),
            "eta_table7": list(ETA_TABLE7),
        },
        "achieved": d1,
        "optimiser": info1,
        "delta_tau_study": study,
        "provenance": {
            "script": "scripts/calibrate_beam.py",
            "jaxhsv_version": jaxhsv.__version__,
            "jax_version": jax.__version__,
            "optax_version": optax.__version__,
            "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds"
            ),
            "parameterisation": "log m, log EI Legendre series in s=2xi/L-1, P2 and P4 only; "
            "total mass 300 slug/ft [parker]; L=100 ft [lit]",
        },
    }
    print(f"elapsed {time.perf_counter() - t0:.1f} s")
    if not ok:
        print("calibration did not reach the 1e-4 target; file not written", file=sys.stderr)
        return 1
    if not args.no_write:
        atomic_write_text(args.out, json.dumps(out, indent=2) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
