"""Benchmarks of trim, envelope trim, linearisation and batched differentiable rollouts.

Rows on Parker's rigid COM and on the physics-based model (FPM; ``JAXHSV_BENCH_FPM=0`` leaves
the FPM rows out):
- ``trim_single``: one trim after compilation (compile time apart).
- ``trim_envelope_<N>``: N trims over a Mach x altitude grid in one ``trim_envelope`` call
  (Newton on all points in one vmap; the warm-started Dogleg scan only for failed points).
  Baseline: a Python loop of ``scipy.optimize.fsolve`` over the *same* jitted scaled residual
  (same unknowns, bounds handled by the same reparameterisation), from the same default guess,
  with fsolve's own finite-difference Jacobian: most of that ratio is Python -> XLA dispatch
  (one call per residual evaluation). Target ratio >= 100.
- ``trim_envelope_<N>_vs_fsolve_jit_jacobian``: the same trims against the fair baseline, fsolve
  given the jitted residual and a jitted ``jax.jacfwd`` Jacobian as ``fprime`` (one dispatch per
  Jacobian instead of one per column). Same target, reported against both.
- ``linearize_jacfwd`` vs a jitted central-difference Jacobian (vmapped columns):
  time ratio and ``max_rel_diff`` agreement.
- ``rollouts_<N>x20s``: N batched 20-s rollouts (Tsit5, dt = 0.01 s, 2,000 steps) from
  perturbed trims. Baseline: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8) one at a time
  over the jitted EOM, measured on a subset and scaled to N (``baseline_scaled_from``). The two
  are not equally accurate (``same_work: false``), so:
- ``rollouts_<N>x20s_matched_accuracy``: the same rollouts at our largest fixed step (0.5 s
  down to 0.01 s) whose error is no larger than the RK45 baseline's, against the same baseline.
  Both errors (``error_ours``, ``error_baseline``) are measured on the subset against our
  integrator at dt = 0.00125 s, scaled by 1 ft/s, 1e-4 rad, 1e-4 rad/s, 1e-4 rad, 1 ft. (At
  dt = 0.01 s ours is ~1e-9, RK45 at rtol 1e-8 ~3e-4: tightening RK45 to 1e-12 still leaves it
  ~3e-8, so the match is made on our side.)
- ``rollout_grad``: value-and-gradient of a rollout cost with respect to a feedback gain vector
  relative to the rollout alone (reverse mode through the default fixed-step scan, a residual
  per step). Target <= 5 (``meets_target``).
- ``trim_single_fpm``, ``rollout_grad_fpm``: the FPM's single trim (compile apart) and the same
  gradient-over-rollout ratio on the FPM (5-s rollout, 2 s with ``--quick``; feedback gains on
  alpha and Q, 2 x 11).

Both sides of every ratio are best of N after a warm-up (``_harness.time_call`` /
``_harness.time_loop``; the same N on both sides of a row).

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
    res_z = lambda z, V, h: _scaled_residual(model, V, h, _to_phys(z, lo_j, hi_j))[0]
    res_j = jax.jit(res_z)
    jac_j = jax.jit(jax.jacfwd(res_z))
    z0 = np.asarray(_to_z(_default_guess(model, V0, H0, lo_j, hi_j, jnp.float64), lo_j, hi_j))
    a = np.asarray(jax.vmap(model.speed_of_sound)(jnp.asarray(alts)))
    V_grid = machs[:, None] * a[None, :]
    pts = [(V_grid[i, j], alts[j]) for i in range(n_m) for j in range(n_h)]
    ours = np.asarray(env.unknowns).reshape(-1, 3)
    both = (np.asarray(env.result).reshape(-1) == 0)

    def fsolve_one(V, h, with_jac):
        f = lambda z: np.asarray(res_j(jnp.asarray(z), V, h))
        fp = (lambda z: np.asarray(jac_j(jnp.asarray(z), V, h))) if with_jac else None
        z, info, ier, _ = scipy.optimize.fsolve(f, z0, fprime=fp, full_output=True, xtol=1e-12)
        return z, ier

    for with_jac, suffix, label in (
        (False, "", "scipy.optimize.fsolve loop (same jitted residual, fsolve's FD Jacobian: "
         "dispatch-bound)"),
        (True, "_vs_fsolve_jit_jacobian", "scipy.optimize.fsolve loop (same jitted residual, "
         "jitted jax.jacfwd Jacobian as fprime)"),
    ):
        fsolve_one(V0, H0, with_jac)  # warm-up: compiles res_j (and jac_j)
        base_per_pt = _harness.time_loop(lambda V, h, w=with_jac: fsolve_one(V, h, w), pts,
                                         repeat=3)
        out = [fsolve_one(V, h, with_jac) for V, h in pts]
        n_ok_fs = sum(int(ier == 1) for _, ier in out)
        sols = np.asarray([np.asarray(_to_phys(jnp.asarray(z), lo_j, hi_j)) for z, _ in out])
        agree = float(np.max(np.abs(ours[both] - sols[both]))) if both.any() else None
        rows.append(_harness.record(
            f"trim_envelope_{n}{suffix}", n=n, run_s=run_s, compile_s=compile_s,
            baseline_name=label + ", best of 3", baseline_s=base_per_pt * n, target=">= 100x",
            extra={"converged": ok, "fsolve_converged": n_ok_fs,
                   "max_abs_diff_vs_fsolve": agree}))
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
    roll = lambda dt: jax.jit(jax.vmap(lambda x0: simulate(
        model, x0, 20.0, inputs=r.u, feedback=fb, dt=dt, n_save=21).xs))
    batched = roll(0.01)
    c, _ = _harness.time_compile(batched, x0s)
    out = np.asarray(batched(x0s))
    t = _harness.time_call(batched, x0s, repeat=2)

    rhs_j = jax.jit(lambda x: eom(model, x, r.u + K @ (x - r.x)))
    rhs_j(x0s[0]).block_until_ready()
    rhs = lambda t_, x: np.asarray(rhs_j(jnp.asarray(x)))
    t_eval = np.linspace(0, 20, 21)
    scale = np.array([1.0, 1e-4, 1e-4, 1e-4, 1.0])
    ivp = lambda k: scipy.integrate.solve_ivp(rhs, (0.0, 20.0), np.asarray(x0s[k]), method="RK45",
                                              rtol=1e-8, atol=1e-8, t_eval=t_eval).y.T
    sub = list(range(n_base))
    per = _harness.time_loop(ivp, [(k,) for k in sub], repeat=2)
    ys = np.asarray([ivp(k) for k in sub])

    # Accuracy of both sides against one reference: our integrator at an 8x finer step (its own
    # convergence: dt 0.01 and 0.00125 agree to ~1e-9 scaled, the round-off floor).
    ref = np.asarray(roll(0.00125)(x0s[:n_base]))
    err = lambda y: float(np.max(np.abs(y - ref) / scale))
    err_ours, err_base = err(out[:n_base]), err(ys)
    common = {"baseline_scaled_from": n_base, "error_baseline": err_base,
              "error_reference": "Tsit5 dt 0.00125 s; max over states of |x - x_ref| / "
              "(1 ft/s, 1e-4 rad, 1e-4 rad/s, 1e-4 rad, 1 ft) at the 21 saved times",
              "max_scaled_diff_vs_solve_ivp": float(np.max(np.abs(ys - out[:n_base]) / scale))}
    base_name = f"solve_ivp RK45 rtol=atol=1e-8 one at a time (best of 2, scaled from {n_base})"
    rows = [_harness.record(
        f"rollouts_{n}x20s", n=n, run_s=t, compile_s=c, baseline_name=base_name,
        baseline_s=per * n, same_work=False,
        extra={**common, "dt": 0.01, "error_ours": err_ours,
               "note": "not matched: our fixed step is far more accurate than the baseline"})]

    # Matched accuracy: our largest step (dividing the 1-s save interval) whose error is still
    # no larger than the baseline's, timed the same way.
    dt_m = None
    for dt in (0.5, 0.25, 0.2, 0.1, 0.05, 0.02, 0.01):
        e = err(np.asarray(roll(dt)(x0s[:n_base])))
        if e <= err_base:
            dt_m, err_m = dt, e
            break
    if dt_m is not None:
        bm = roll(dt_m)
        cm, _ = _harness.time_compile(bm, x0s)
        bm(x0s)
        rows.append(_harness.record(
            f"rollouts_{n}x20s_matched_accuracy", n=n, run_s=_harness.time_call(bm, x0s, repeat=2),
            compile_s=cm, baseline_name=base_name, baseline_s=per * n,
            extra={**common, "dt": dt_m, "error_ours": err_m,
                   "note": "our largest dt in 0.01..0.5 s with error <= the baseline's"}))

    rows.append(_rollout_grad_row(model, r, K, x0s[1], 20.0, "rollout_grad"))
    return rows


def _rollout_grad_row(model, r, K, x0, t_final, name):
    """Value-and-gradient of a rollout cost w.r.t. the feedback gains vs the rollout alone."""
    import jax
    import jax.numpy as jnp

    from jaxhsv.dynamics import simulate

    n_x = x0.shape[0]
    w = jnp.concatenate([jnp.array([10.0, 0.01, 0.01, 0.01, 10.0]), jnp.ones(n_x - 5)])

    def cost(Kv, x0):
        fbk = lambda t, x: Kv @ (x - r.x)
        sol = simulate(model, x0, t_final, inputs=r.u, feedback=fbk, dt=0.01, n_save=21)
        d = (sol.xs - r.x) / w
        return jnp.sum(d**2)

    f = jax.jit(cost)
    g = jax.jit(jax.value_and_grad(cost))
    cf, _ = _harness.time_compile(f, K, x0)
    cg, _ = _harness.time_compile(g, K, x0)
    _harness.block((f(K, x0), g(K, x0)))
    tf = _harness.time_call(f, K, x0, repeat=5)
    tg = _harness.time_call(g, K, x0, repeat=5)
    return _harness.record(name, n=1, run_s=tg, compile_s=cg, baseline_name="rollout alone",
                           baseline_s=tf, target="<= 5x", meets_target=tg / tf <= 5.0,
                           same_work=False,
                           extra={"grad_over_rollout": tg / tf, "rollout_compile_s": cf,
                                  "t_final": t_final, "n_steps": int(round(t_final / 0.01))})


def run(quick: bool) -> list[dict]:
    model = _parker()
    rows, r = _trim_rows(model, quick)
    rows += _linear_rows(model, r)
    rows += _rollout_rows(model, r, quick)
    if os.environ.get("JAXHSV_BENCH_FPM", "1") != "0":
        import jax.numpy as jnp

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
        n_x = rf.x.shape[0]
        K = jnp.zeros((2, n_x)).at[0, 1].set(8.0).at[0, 2].set(3.0)
        x0 = rf.x.at[0].add(5.0).at[1].add(2e-4)
        rows.append(_rollout_grad_row(fpm, rf, K, x0, 2.0 if quick else 5.0, "rollout_grad_fpm"))
    return rows
