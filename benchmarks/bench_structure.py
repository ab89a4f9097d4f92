"""Benchmark: assumed-modes eigen-solution of many beams (jaxhsv.structure.modes).

A batch of random non-uniform beams (log-Legendre m and EI, two point masses; n_basis 16),
vmapped and jitted: frequencies alone, and frequencies with their gradient with respect to every
beam field (jacrev). Compile time apart from run time. Baseline measured in the same run: a
NumPy/SciPy loop that assembles the same mass/stiffness matrices and calls
``scipy.linalg.eigh(K, M)`` per beam (per beam x n), best of 3 passes after a warm-up like our
side. The baseline computes frequencies only: the "omega + jacrev" row is labelled
``same_work: false`` (its ratio includes the gradient we compute and the baseline does not).
"""

import numpy as np

from benchmarks import _harness


def _params(n, seed=0):
    rng = np.random.default_rng(seed)
    return (
        rng.normal(0.0, 0.3, (n, 3)),
        rng.normal(0.0, 0.3, (n, 2)),
        rng.uniform(10.0, 90.0, (n, 2)),
        rng.uniform(0.0, 30.0, (n, 2)),
    )


def run(quick: bool):
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import scipy.linalg

    from jaxhsv.structure import Beam, modes
    from jaxhsv.structure._basis import basis_numpy, quadrature_tables

    n_basis = 16
    base = Beam(
        100.0,
        3.0,
        2.0e8,
        mass_shape=np.zeros(3),
        ei_shape=np.zeros(2),
        point_positions=(30.0, 60.0),
        point_masses=(1.0, 1.0),
        n_basis=n_basis,
    )
    leaves = lambda t: (t.mass_shape, t.ei_shape, t.point_positions, t.point_masses)

    def omega(ms, es, xk, mk):
        return modes(eqx.tree_at(leaves, base, (ms, es, xk, mk))).omega

    def omega_and_grad(ms, es, xk, mk):
        b = eqx.tree_at(leaves, base, (ms, es, xk, mk))
        return modes(b).omega, jax.jacrev(lambda t: modes(t).omega)(b)

    n = 256 if quick else 8192
    n_loop = 20 if quick else 200

    # baseline: NumPy assembly + scipy generalized eigh, one beam at a time
    u, w, psi, psi2 = quadrature_tables(n_basis, base.n_quad)
    s = 2.0 * u - 1.0

    def scipy_one(ms, es, xk, mk):
        m = 3.0 * np.exp(np.polynomial.legendre.legval(s, np.r_[0.0, ms]))
        ei = 2.0e8 * np.exp(np.polynomial.legendre.legval(s, np.r_[0.0, es]))
        mass = 100.0 * (psi.T * (w * m)) @ psi
        pk = basis_numpy(xk / 100.0, n_basis)
        mass += (pk.T * mk) @ pk
        stiff = (psi2.T * (w * ei)) @ psi2 / 100.0**3
        lam = scipy.linalg.eigh(stiff, mass, eigvals_only=True)
        return np.sqrt(np.abs(lam[2:5]))

    p = _params(n_loop, seed=1)
    items = [tuple(a[i] for a in p) for i in range(n_loop)]
    loop_per_beam = _harness.time_loop(scipy_one, items, repeat=3)
    ref = np.array([scipy_one(*it) for it in items])
    ours = np.asarray(jax.jit(jax.vmap(omega))(*(jnp.asarray(a) for a in p)))
    max_rel = float(np.max(np.abs(ours / ref - 1.0)))

    rows = []
    for name, fn, same in (("modes omega", omega, True),
                           ("modes omega + jacrev", omega_and_grad, False)):
        batched = jax.jit(jax.vmap(fn))
        args = tuple(jnp.asarray(a) for a in _params(n))
        compile_s, compiled = _harness.time_compile(batched, *args)
        run_s = _harness.time_call(compiled, *args, repeat=3)
        rows.append(
            _harness.record(
                f"{name} vmap float64 (n_basis {n_basis})",
                n=n,
                run_s=run_s,
                compile_s=compile_s,
                baseline_name="numpy assembly + scipy.linalg.eigh loop (same run, best of 3, "
                "per beam x n)" + ("" if same else "; frequencies only, no gradient"),
                baseline_s=loop_per_beam * n,
                same_work=same,
                extra={"max_rel_diff_vs_scipy": max_rel, "loop_beams_timed": n_loop},
            )
        )
    return rows
