"""Calibrate the free-free beam to the paper's natural frequencies (eq. 27), SPEC §5 and §11.

Reproducible: ``.venv/bin/python scripts/calibrate_beam.py [--out PATH] [--no-write]``.
Writes ``jaxhsv/structure/calibrated_beam.json`` (atomically, with provenance) that
``jaxhsv.structure.calibrated_beam()`` loads, and prints the achieved errors.

Parameterisation (ours; SPEC §5 leaves it open): L = 100 ft [lit]; total mass fixed at
300 slug/ft [parker] (m0 follows from the shape); log m(xi) and log EI(xi) are Legendre series in
s = 2 xi / L - 1 up to degree 4 (Beam.mass_shape, Beam.ei_shape); no point masses.

Stage 1 (the shipped beam): only the symmetric terms P2, P4 of m and EI plus the EI level, five
unknowns for three frequencies. Adam on sum(log(omega/omega*)^2) + 1e-6 |shape|^2 (the small
ridge picks the solution nearest the uniform beam), then optax L-BFGS on the frequency residual
alone. Stage 2 (diagnostic, see docs/structure.md): all degrees 1-4 free, the frequencies held by
a stiff penalty, the flexible rotations at the Table 7 eta pulled towards the paper's values under
physically plausible bounds; reports how far they can go. It does not change the shipped beam
unless ``--ship-stage2`` is given.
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
N_BASIS = 12  # elastic basis functions (converged to < 1e-9 for these smooth beams)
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
