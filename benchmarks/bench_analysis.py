"""Benchmarks of trim, envelope trim, linearisation and batched differentiable rollouts.

Rows (Parker's rigid COM by default; set ``JAXHSV_BENCH_FPM=1`` to add the physics-based model's
single trim, whose compile takes minutes on a small CPU):
- ``trim_single``: one trim after compilation (compile time apart).
- ``trim_envelope_<N>``: N trims over a Mach x altitude grid in one ``trim_envelope`` call
  (Newton on all points in one vmap; the warm-started Dogleg scan only for failed points). Baseline: a Python loop of ``scipy.optimize.fsolve`` over the *same*
  jitted scaled residual (same unknowns, bounds handled by the same reparameterisation), from
  the same default guess. Target ratio >= 100.
- ``linearize_jacfwd`` vs a jitted central-difference Jacobian (vmapped columns):
  time ratio and ``max_rel_diff`` agreement.
- ``rollouts_<N>x20s``: N batched 20-s rollouts (Tsit5, dt = 0.01 s, 2,000 steps) from
  perturbed trims. Baseline: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8) one at a time
  over the jitted EOM, measured on a subset and scaled to N (``baseline_scaled_from``).
- ``rollout_grad``: value-and-gradient of a rollout cost with respect to a feedback gain vector
  relative to the rollout alone (reverse mode, RecursiveCheckpointAdjoint with a checkpoint
  per step). Target <= 5.

``--quick``: 100 trims, 64 rollouts, 4 solve_ivp runs.
"""

import os
import time

import numpy as np

from benchmarks import _harness


V0, H0 = 7702.0808, 85000.0


def _parker():
    from jaxhsv.models.parker import ParkerCOM

    return ParkerCOM()


def _trim_rows(model, quick):
    import jax
    import jax.numpy as jnp
    import scipy.optimize

    from jaxhsv.analysis import TrimBounds, trim, trim_envelope
    from jaxhsv.analysis._trim import _default_guess, _scaled_residual, _to_phys, _to_z

    rows = []
    t0 = time.perf_counter()
    r = trim(model, velocity=V0, altitude=H0)
    _harness.block(r)
    compile_s = time.perf_counter() - t0
    run_s = _harness.time_call(lambda: trim(model, velocity=V0, altitude=H0), repeat=5)
    rows.append(_harness.record("trim_single_parker", n=1, run_s=run_s, compile_s=compile_s,
                                extra={"iterations": int(r.iterations),
                                       "converged": bool(r.converged)}))

    n_m, n_h = (10, 10) if quick else (25, 40)
    machs = np.linspace(7.0, 9.0, n_m)
    alts = np.linspace(75000.0, 95000.0, n_h)
    t0 = time.perf_counter()
    env = trim_envelope(model, machs, alts)
    _harness.block(env)
    compile_s = time.perf_counter() - t0
    run_s = _harness.time_call(lambda: trim_envelope(model, machs, alts), repeat=3)
    n = n_m * n_h
    ok = int(np.sum(np.asarray(env.result) == 0))

    # Baseline: fsolve over the same jitted residual (in z, the bounded reparameterisation).
    lo, hi = TrimBounds().arrays()
    lo_j, hi_j = jnp.asarray(lo), jnp.asarray(hi)
    res_j = jax.jit(lambda z, V, h: _scaled_residual(model, V, h, _to_phys(z, lo_j, hi_j))[0])
    z0 = np.asarray(_to_z(_default_guess(model, V0, H0, lo_j, hi_j, jnp.float64), lo_j, hi_j))
    a = np.asarray(jax.vmap(model.speed_of_sound)(jnp.asarray(alts)))
    V_grid = machs[:, None] * a[None, :]
    res_j(jnp.asarray(z0), V0, H0).block_until_ready()
    pts = [(V_grid[i, j], alts[j]) for i in range(n_m) for j in range(n_h)]
    t0 = time.perf_counter()
    n_ok_fs = 0
    sols = []
    for V, h in pts:
        f = lambda z, V=V, h=h: np.asarray(res_j(jnp.asarray(z), V, h))
        z, info, ier, _ = scipy.optimize.fsolve(f, z0, full_output=True, xtol=1e-12)
        n_ok_fs += int(ier == 1)
        sols.append(np.asarray(_to_phys(jnp.asarray(z), lo_j, hi_j)))
    base_s = time.perf_counter() - t0
    ours = np.asarray(env.unknowns).reshape(-1, 3)
    both = (np.asarray(env.result).reshape(-1) == 0)
    agree = float(np.max(np.abs(ours[both] - np.asarray(sols)[both]))) if both.any() else None
    rows.append(_harness.record(
        f"trim_envelope_{n}", n=n, run_s=run_s, compile_s=compile_s,
        baseline_name="scipy.optimize.fsolve loop (same jitted residual)", baseline_s=base_s,
        target=">= 100x",
        extra={"converged": ok, "fsolve_converged": n_ok_fs, "max_abs_diff_vs_fsolve": agree}))
    return rows, r


def _linear_rows(model, r):
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    from jaxhsv.dynamics import eom

    x0, u0 = r.x, r.u
    z0 = jnp.concatenate([x0, u0])
    n_x = x0.shape[0]
    f = lambda z: eom(model, z[:n_x], z[n_x:])
    jac = eqx.filter_jit(jax.jacfwd(f))
    steps = jnp.asarray(6e-6 * np.maximum(np.abs(np.asarray(z0)), 1e-2))

    @eqx.filter_jit
    def fd(z):
        E = jnp.eye(z.shape[0]) * steps[None, :]
        return jax.vmap(lambda e: (f(z + e) - f(z - e)) / (2 * jnp.linalg.norm(e)))(E).T

    c1, _ = _harness.time_compile(jac, z0)
    c2, _ = _harness.time_compile(fd, z0)
    jac(z0), fd(z0)  # populate the call caches (lower().compile() does not)
    t_ad = _harness.time_call(jac, z0, repeat=5, number=20)
    t_fd = _harness.time_call(fd, z0, repeat=5, number=20)
    J, Jf = np.asarray(jac(z0)), np.asarray(fd(z0))
    scale = np.maximum(np.abs(J), 1e-6 * np.max(np.abs(J), axis=1, keepdims=True))
    return [_harness.record("linearize_jacfwd", n=1, run_s=t_ad, compile_s=c1,
                            baseline_name="central differences (jitted, vmapped)",
                            baseline_s=t_fd,
                            extra={"baseline_compile_s": c2,
                                   "max_rel_diff": float(np.max(np.abs(J - Jf) / scale))})]


def _rollout_rows(model, r, quick):
    import jax
    import jax.numpy as jnp
    import scipy.integrate

    from jaxhsv.dynamics import eom, simulate

    n = 64 if quick else 1024
    n_base = 4 if quick else 16
    rng = np.random.default_rng(0)
    dx = np.zeros((n, 5))
    dx[:, 0] = rng.normal(0, 5.0, n)
    dx[:, 1] = rng.normal(0, 2e-4, n)
    dx[:, 4] = rng.normal(0, 20.0, n)
    x0s = jnp.asarray(r.x) + jnp.asarray(dx)
    # a stabilising pitch feedback keeps every rollout in the envelope for 20 s
    K = jnp.array([[0.0, 8.0, 3.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0]])
    fb = lambda t, x, K=K: K @ (x - r.x)
    run1 = lambda x0: simulate(model, x0, 20.0, inputs=r.u, feedback=fb, dt=0.01, n_save=21)
    batched = jax.jit(jax.vmap(lambda x0: run1(x0).xs))
    c, _ = _harness.time_compile(batched, x0s)
    out = np.asarray(batched(x0s))
    t = _harness.time_call(batched, x0s, repeat=2)

    rhs_j = jax.jit(lambda x: eom(model, x, r.u + K @ (x - r.x)))
    rhs_j(x0s[0]).block_until_ready()
    rhs = lambda t_, x: np.asarray(rhs_j(jnp.asarray(x)))
    t0 = time.perf_counter()
    errs = []
    for k in range(n_base):
        s = scipy.integrate.solve_ivp(rhs, (0.0, 20.0), np.asarray(x0s[k]), method="RK45",
                                      rtol=1e-8, atol=1e-8, t_eval=np.linspace(0, 20, 21))
        errs.append(np.max(np.abs(s.y.T - out[k]) / np.array([1.0, 1e-4, 1e-4, 1e-4, 1.0])))
    base = (time.perf_counter() - t0) / n_base * n
    rows = [_harness.record(f"rollouts_{n}x20s", n=n, run_s=t, compile_s=c,
                            baseline_name="solve_ivp RK45 one at a time", baseline_s=base,
                            extra={"baseline_scaled_from": n_base,
                                   "max_scaled_diff_vs_solve_ivp": float(max(errs))})]

    # gradient of a rollout cost w.r.t. the feedback gains vs the rollout itself
    def cost(Kv, x0):
        fbk = lambda t, x: Kv @ (x - r.x)
        sol = simulate(model, x0, 20.0, inputs=r.u, feedback=fbk, dt=0.01, n_save=21)
        d = (sol.xs - r.x) / jnp.array([10.0, 0.01, 0.01, 0.01, 10.0])
        return jnp.sum(d**2)

    f = jax.jit(cost)
    g = jax.jit(jax.value_and_grad(cost))
    cf, _ = _harness.time_compile(f, K, x0s[1])
    cg, _ = _harness.time_compile(g, K, x0s[1])
    _harness.block((f(K, x0s[1]), g(K, x0s[1])))
    tf = _harness.time_call(f, K, x0s[1], repeat=5)
    tg = _harness.time_call(g, K, x0s[1], repeat=5)
    rows.append(_harness.record("rollout_grad", n=1, run_s=tg, compile_s=cg,
                                baseline_name="rollout alone", baseline_s=tf, target="<= 5x",
                                extra={"grad_over_rollout": tg / tf,
                                       "rollout_compile_s": cf}))
    return rows


def run(quick: bool) -> list[dict]:
    model = _parker()
    rows, r = _trim_rows(model, quick)
    rows += _linear_rows(model, r)
    rows += _rollout_rows(model, r, quick)
    if os.environ.get("JAXHSV_BENCH_FPM") == "1":
        from jaxhsv.analysis import trim
        from jaxhsv.models.registry import get_model

        fpm = get_model("fpm")
        t0 = time.perf_counter()
        rf = trim(fpm, mach=8.0, altitude=H0)
        _harness.block(rf)
        c = time.perf_counter() - t0
        t = _harness.time_call(lambda: trim(fpm, mach=8.0, altitude=H0), repeat=3)
        rows.append(_harness.record("trim_single_fpm", n=1, run_s=t, compile_s=c,
                                    extra={"converged": bool(rf.converged)}))
    return rows
