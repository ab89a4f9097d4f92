"""Gas-dynamics benchmarks: weak oblique shock on N points versus pygasflow (vectorised NumPy).

Both sides compute the same weak-branch solution on the same (M1, theta) points in float64:
ours is ``jax.jit(gas.oblique_shock)`` after compilation (compile time reported apart);
pygasflow 1.4.1 is timed with ``oblique_shockwave_solver`` (beta and all ratios, the like-for-like
comparison) and ``beta_from_mach_theta`` (beta only). pygasflow is GPLv3: imported here as an
independent baseline, never copied. Where pygasflow would take too long on the full N it is timed
on a subset and scaled linearly (its cost is linear in N); the row says so.
"""

import time

import numpy as np

from benchmarks import _harness


D = np.pi / 180


def _points(n, seed=0):
    from jaxhsv import gas

    rng = np.random.default_rng(seed)
    M = rng.uniform(1.5, 10.0, n)
    th = rng.uniform(0.0, 0.95, n) * np.asarray(gas.max_deflection(M))
    return M, th


def _time_numpy(fn, *args, repeat=3):
    """Best of ``repeat`` after one warm-up call: the statistic ``_harness.time_call`` uses."""
    fn(*(a[:100] for a in args))
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def run(quick: bool = False):
    import jax
    import jax.numpy as jnp
    from pygasflow.shockwave import beta_from_mach_theta
    from pygasflow.solvers import oblique_shockwave_solver

    from jaxhsv import gas

    n = 10_000 if quick else 1_000_000
    n_base = min(n, 100_000)  # pygasflow subset for beta_from_mach_theta (linear scaling to n)
    n_solver = min(n, 20_000)  # subset for the full solver (slow per point; scaled to n)
    M, th = _points(n)
    Mj, thj = jnp.asarray(M), jnp.asarray(th)
    rows = []

    # --- full oblique-shock state (beta, M2, all ratios, validity) ---------------------------
    f = jax.jit(lambda m, t: gas.oblique_shock(m, t))
    c_s, comp = _harness.time_compile(f, Mj, thj)
    run_s = _harness.time_call(comp, Mj, thj)
    base = _time_numpy(
        lambda m, t: oblique_shockwave_solver("mu", m, "theta", t / D, flag="weak", to_dict=True),
        M[:n_solver],
        th[:n_solver],
        repeat=3,
    ) * (n / n_solver)
    # agreement on the baseline subset (reported, not asserted)
    ref = oblique_shockwave_solver(
        "mu", M[:n_solver], "theta", th[:n_solver] / D, flag="weak", to_dict=True
    )
    ours = comp(Mj, thj)
    err = float(np.max(np.abs(np.asarray(ours.beta[:n_solver]) / D - ref["beta"]) / ref["beta"]))
    rows.append(
        _harness.record(
            "oblique_shock f64 (beta, M2, 4 ratios)",
            n=n,
            run_s=run_s,
            compile_s=c_s,
            baseline_name="pygasflow.oblique_shockwave_solver"
            + (f" (timed on {n_solver}, x{n // n_solver} scaled)" if n_solver < n else ""),
            baseline_s=base,
            target=">= 50x",
            extra={"max_rel_diff_beta_vs_baseline": err},
        )
    )

    # --- beta only ----------------------------------------------------------------------------
    fb = jax.jit(lambda m, t: gas.oblique_shock(m, t).beta)
    c_b, compb = _harness.time_compile(fb, Mj, thj)
    run_b = _harness.time_call(compb, Mj, thj)
    base_b = _time_numpy(lambda m, t: beta_from_mach_theta(m, t / D), M[:n_base], th[:n_base]) * (
        n / n_base
    )
    rows.append(
        _harness.record(
            "oblique_shock beta only f64",
            n=n,
            run_s=run_b,
            compile_s=c_b,
            baseline_name="pygasflow.beta_from_mach_theta"
            + (f" (timed on {n_base}, x{n // n_base} scaled)" if n_base < n else ""),
            baseline_s=base_b,
            target=">= 50x",
        )
    )

    # --- the panel primitive and its gradient (no independent baseline exists) ---------------
    rng = np.random.default_rng(1)
    dj = jnp.asarray(np.where(rng.uniform(size=n) < 0.5, th, -th))
    ft = jax.jit(lambda m, d: gas.turn(m, d))
    c_t, compt = _harness.time_compile(ft, Mj, dj)
    rows.append(
        _harness.record(
            "turn f64 (signed, shock/expansion)",
            n=n,
            run_s=_harness.time_call(compt, Mj, dj),
            compile_s=c_t,
        )
    )
    fg = jax.jit(jax.vmap(jax.grad(lambda m, d: gas.turn(m, d).p_ratio, argnums=(0, 1))))
    c_g, compg = _harness.time_compile(fg, Mj, dj)
    rows.append(
        _harness.record(
            "grad turn p_ratio wrt (M1, delta) f64",
            n=n,
            run_s=_harness.time_call(compg, Mj, dj),
            compile_s=c_g,
        )
    )
    return rows
