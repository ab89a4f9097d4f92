"""LQR on the linearisation, then its gains tuned by gradient descent through batched nonlinear
rollouts (optax), on the flexible physics-based model by default:

    python examples/lqr_tuning.py                      # physics-based model (FPM), 11 states
    python examples/lqr_tuning.py --model parker-com   # Parker's rigid COM, 5 states (seconds)

1. Trim at 85,000 ft, 7,702 ft/s; linearise (jax.jacfwd).
2. LQR: solve the continuous algebraic Riccati equation (scipy) for weights Q, R; K = R^-1 B' P.
3. Nonlinear closed loop u = u_trim - K (x - x_trim) from a batch of perturbed initial states;
   cost = batch mean of the finite-horizon quadratic cost int (dx' Q dx + du' R du) dt
   (trapezoid on the saved grid). The fixed step resolves the fastest closed-loop pole
   (|lambda| dt <= 1, at most 0.02 s): on the FPM the LQR loop closes through the elevator and
   the bending modes (|lambda| up to ~89 rad/s), and at dt = 0.02 s the Runge-Kutta stages
   of the first step swing delta_e by tens of degrees and leave the model's valid region.
   A rollout that leaves it anyway (NaN state, invalid regime) is an error, not a number.
4. Tune K by Adam on that cost, K = K_lqr * (1 + theta) elementwise (theta = 0 initially, so
   the step sizes are relative), gradients by reverse mode through the rollouts (a lax.scan over
   diffrax's Tsit5 steps: jaxhsv.dynamics.simulate).
5. Evaluate both gains on a held-out batch of initial states (another seed) that the tuning
   never saw, so the reported improvement is not just the training cost going down.
"""

import argparse
import os
import sys


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import optax  # noqa: E402
import scipy.linalg  # noqa: E402

from jaxhsv.analysis import linearize, trim  # noqa: E402
from jaxhsv.dynamics import describe_sim, simulate  # noqa: E402
from jaxhsv.models.registry import get_model  # noqa: E402


def lqr_weights(n_x):
    """Bryson-style weights: 1/(max acceptable deviation)^2 (ours)."""
    dev = [10.0, 0.5 * np.pi / 180, 1.0 * np.pi / 180, 0.5 * np.pi / 180, 50.0]
    dev += [0.05, 0.5] * ((n_x - 5) // 2)
    Q = np.diag(1.0 / np.square(dev[:n_x]))
    R = np.diag(1.0 / np.square([2.0 * np.pi / 180, 0.05]))
    return Q, R


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--model", default="fpm", choices=["fpm", "parker-com", "fitted-com"])
    p.add_argument("--batch", type=int, default=None,
                   help="initial conditions per step (default 32; 8 on the FPM)")
    p.add_argument("--duration", type=float, default=None,
                   help="rollout length [s] (default 10; 5 on the FPM)")
    p.add_argument("--dt", type=float, default=None,
                   help="fixed step [s] (default: 0.02 s, halved until |lambda_cl| dt <= 1)")
    p.add_argument("--steps", type=int, default=None, help="Adam steps (default 30; 15 on the FPM)")
    p.add_argument("--lr", type=float, default=0.05, help="Adam learning rate")
    p.add_argument("--holdout", type=int, default=None,
                   help="held-out initial conditions for the final evaluation (default 32; 8 on "
                   "the FPM; the training batch size reuses the gradient program)")
    args = p.parse_args(argv)
    small = args.model == "fpm"  # each rollout costs ~15x the COM's: a smaller default run
    for name, big, fpm in (("batch", 32, 8), ("duration", 10.0, 5.0), ("steps", 30, 15),
                           ("holdout", 32, 8)):
        if getattr(args, name) is None:
            setattr(args, name, fpm if small else big)
    for name in ("batch", "holdout", "steps"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    if not args.duration > 0 or (args.dt is not None and not 0 < args.dt <= args.duration):
        p.error(f"need duration > 0 and 0 < dt <= duration, got duration={args.duration}, "
                f"dt={args.dt}")

    model = get_model(args.model)
    tr = trim(model, velocity=7702.0808, altitude=85000.0, throw=True)
    ss = linearize(model, tr)
    A, B = np.asarray(ss.A), np.asarray(ss.B)
    Q, R = lqr_weights(A.shape[0])
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_lqr = np.linalg.solve(R, B.T @ P)
    cl = np.linalg.eigvals(A - B @ K_lqr)
    print(f"trim: {tr.message()}")
    print("open-loop poles:", np.round(np.linalg.eigvals(A), 4))
    print("LQR closed-loop poles:", np.round(cl, 4))
    if args.dt is None:  # resolve the fastest closed-loop pole: |lambda| dt <= 1
        args.dt = 0.02 / max(1, int(np.ceil(0.02 * np.max(np.abs(cl)))))
        print(f"fixed step dt = {args.dt:g} s (fastest closed-loop pole "
              f"{np.max(np.abs(cl)):.1f} rad/s)")

    n_x = A.shape[0]
    scale = np.zeros(n_x)
    scale[:5] = [10.0, 0.3 * np.pi / 180, 0.0, 0.0, 50.0]
    dx0 = jnp.asarray(np.random.default_rng(0).normal(size=(args.batch, n_x)) * scale)
    dx_held = jnp.asarray(np.random.default_rng(1).normal(size=(args.holdout, n_x)) * scale)
    Qj, Rj, Kj = jnp.asarray(Q), jnp.asarray(R), jnp.asarray(K_lqr)
    n_save = int(round(args.duration / args.dt)) + 1

    def rollout_cost(theta, dx):
        K = Kj * (1.0 + theta)
        fb = lambda t, x: -K @ (x - tr.x)
        sol = simulate(model, tr.x + dx, args.duration, inputs=tr.u, feedback=fb, dt=args.dt,
                       n_save=n_save)
        e = sol.xs - tr.x
        du = sol.us - tr.u
        run = jnp.einsum("ti,ij,tj->t", e, Qj, e) + jnp.einsum("ti,ij,tj->t", du, Rj, du)
        c = jnp.trapezoid(run, sol.ts)
        return jnp.where(sol.result == 0, c, jnp.inf), sol.result

    def batch_cost(theta, dxs):
        c, codes = jax.vmap(lambda d: rollout_cost(theta, d))(dxs)
        return jnp.mean(c), codes

    vg = jax.jit(jax.value_and_grad(batch_cost, has_aux=True))
    held = jax.jit(lambda theta, dxs: batch_cost(theta, dxs)[0])

    def heldout_cost(theta):  # a held-out batch of the training size reuses vg's program
        if dx_held.shape == dx0.shape:
            return float(vg(theta, dx_held)[0][0])
        return float(held(theta, dx_held))

    theta = jnp.zeros_like(Kj)
    opt = optax.adam(args.lr)
    state = opt.init(theta)
    best = (np.inf, theta)
    for k in range(args.steps + 1):  # the last evaluation scores the final gains
        (c, codes), g = vg(theta, dx0)
        if k == 0:
            c0, n_ok = float(c), int(np.sum(np.asarray(codes) == 0))
            print(f"cost with the LQR gains:   {c0:.6g}  (rollouts valid: {n_ok}/{args.batch})")
            if n_ok < args.batch:
                bad = sorted({m for code in np.asarray(codes) if code
                              for m in describe_sim(int(code))})
                raise SystemExit(
                    f"{args.batch - n_ok} of {args.batch} LQR rollouts left the model's valid "
                    f"region ({'; '.join(bad)}) at dt = {args.dt:g} s: use a smaller --dt")
        if not (np.isfinite(float(c)) and bool(jnp.all(jnp.isfinite(g)))):
            print(f"  step {k:3d}: a rollout left the valid region with these gains; keeping "
                  "the best gains so far")
            break
        if float(c) < best[0]:
            best = (float(c), theta)
        if k == args.steps:
            break
        upd, state = opt.update(g, state)
        theta = optax.apply_updates(theta, upd)
        if k % max(1, args.steps // 5) == 0:
            print(f"  step {k:3d}: cost {float(c):.6g}")
    K_tuned = np.asarray(Kj * (1.0 + best[1]))
    print(f"cost with the tuned gains: {best[0]:.6g}  ({100 * (1 - best[0] / c0):.2f} % "
          "lower)")
    print("relative gain changes (K_tuned/K_lqr - 1), largest:",
          f"{float(np.max(np.abs(np.asarray(best[1])))):.3g}")
    h0, h1 = heldout_cost(jnp.zeros_like(Kj)), heldout_cost(best[1])
    print(f"held-out ({args.holdout} other initial states): LQR {h0:.6g}, tuned {h1:.6g}  "
          f"({100 * (1 - h1 / h0):.2f} % lower)")
    return {"cost_lqr": c0, "dt": args.dt, "cost_tuned": best[0], "K_lqr": K_lqr,
            "K_tuned": K_tuned, "A": A, "B": B, "heldout_cost_lqr": h0, "heldout_cost_tuned": h1}


if __name__ == "__main__":
    main()
    sys.exit(0)
