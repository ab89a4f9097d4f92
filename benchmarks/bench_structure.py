"""Benchmark: assumed-modes eigen-solution of many beams (jaxhsv.structure.modes).

A batch of random non-uniform beams (log-Legendre m and EI, two point masses; n_basis 16),
vmapped and jitted: frequencies alone, and frequencies with their gradient with respect to every
beam field (``jax.jacrev(..., has_aux=True)``: the frequencies come from the same trace as the
gradient, not a second copy). Compile time apart from run time; our side is the best of 3 after
a warm-up call. Baseline measured in the same run: a NumPy/SciPy loop that assembles the same
mass/stiffness matrices and calls ``scipy.linalg.eigh(K, M)`` per beam (per beam x n), best of 3
passes after a warm-up like our side (``_harness.time_loop``). The baseline computes frequencies
only: the "omega + jacrev" row is labelled ``same_work: false`` (its ratio includes the gradient
we compute and the baseline does not).

Each configuration runs in a fresh subprocess with a fixed XLA:CPU intra-op pool size
(``PJRT_NPROC``, read by jaxlib when the CPU client starts), because jaxlib 0.10.2 can deadlock
otherwise (``scripts/repro_lapack_deadlock.py``): a batched LAPACK custom call whose
work is large enough splits its batch into chunks on the intra-op pool and blocks its own worker
until they finish, so when as many such calls run concurrently as the pool has workers (2 on the
2-core CI machine), nothing is left to run the chunks and ``block_until_ready`` idles forever.
With more workers than LAPACK calls in the program (checked below) some worker is always free,
so the program cannot deadlock; with one worker the kernels run their batch inline. Rows:

- ``POOL`` (32) workers on the machine's cores: the multi-threaded number;
- 1 worker: our side single-threaded, like the single-threaded SciPy loop
  (``OPENBLAS_NUM_THREADS=1``, set here if unset).

Each child also runs under a wall-clock limit (``CHILD_TIMEOUT_S``), so the suite reports an
error row instead of hanging.
"""

import json
import os
import subprocess
import sys

import numpy as np

from benchmarks import _harness


POOL = 32  # intra-op workers, multi-threaded rows: above the 15 LAPACK calls of the grad program
CHILD_TIMEOUT_S = 300


def _params(n, seed=0):
    rng = np.random.default_rng(seed)
    return (
        rng.normal(0.0, 0.3, (n, 3)),
        rng.normal(0.0, 0.3, (n, 2)),
        rng.uniform(10.0, 90.0, (n, 2)),
        rng.uniform(0.0, 30.0, (n, 2)),
    )


def _n_lapack_calls(compiled):
    return compiled.as_text().count('custom_call_target="lapack_')


def child(quick: bool, pool: int):
    """The measurement, in a process whose intra-op pool has ``pool`` workers."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import scipy.linalg

    jax.config.update("jax_enable_x64", True)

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
        def f(t):
            w = modes(t).omega
            return w, w

        jac, w = jax.jacrev(f, has_aux=True)(eqx.tree_at(leaves, base, (ms, es, xk, mk)))
        return w, jac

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

    def checked(compiled):
        k = _n_lapack_calls(compiled)
        if pool > 1 and k >= pool:
            raise RuntimeError(
                f"the program has {k} LAPACK custom calls and the intra-op pool {pool} workers: "
                "jaxlib 0.10.x can deadlock (module docstring); raise POOL above the count"
            )
        return compiled, k

    p = _params(n_loop, seed=1)
    items = [tuple(a[i] for a in p) for i in range(n_loop)]
    loop_per_beam = _harness.time_loop(scipy_one, items, repeat=3)
    ref = np.array([scipy_one(*it) for it in items])
    small, _ = checked(jax.jit(jax.vmap(omega)).lower(*(jnp.asarray(a) for a in p)).compile())
    ours = np.asarray(small(*(jnp.asarray(a) for a in p)))
    max_rel = float(np.max(np.abs(ours / ref - 1.0)))

    threads = f"{pool} intra-op thread" + ("s" if pool > 1 else "")
    rows = []
    for name, fn, same in (
        ("modes omega", omega, True),
        ("modes omega + jacrev", omega_and_grad, False),
    ):
        args = tuple(jnp.asarray(a) for a in _params(n))
        load_before = os.getloadavg()[0]
        compile_s, compiled = _harness.time_compile(jax.jit(jax.vmap(fn)), *args)
        compiled, k = checked(compiled)
        _harness.block(compiled(*args))  # warm-up, as the baseline's
        run_s = _harness.time_call(compiled, *args, repeat=3)
        rows.append(
            _harness.record(
                f"{name} vmap float64 (n_basis {n_basis}), {threads}",
                n=n,
                run_s=run_s,
                compile_s=compile_s,
                baseline_name="numpy assembly + scipy.linalg.eigh loop (same run, best of 3 after "
                "a warm-up, per beam x n; OpenBLAS threads "
                f"{os.environ.get('OPENBLAS_NUM_THREADS', 'default')})"
                + ("" if same else "; frequencies only, no gradient"),
                baseline_s=loop_per_beam * n,
                same_work=same,
                extra={
                    "max_rel_diff_vs_scipy": max_rel,
                    "loop_beams_timed": n_loop,
                    "statistic": "best of 3 after a warm-up, both sides",
                    "intra_op_threads": pool,
                    "pjrt_nproc": os.environ.get("PJRT_NPROC"),
                    "lapack_custom_calls": k,
                    "load_avg_1min_before": load_before,
                    "load_avg_1min": os.getloadavg()[0],
                },
            )
        )
    return rows


def run(quick: bool):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rows = []
    for pool in (POOL, 1):
        env = dict(os.environ, JAX_ENABLE_X64="1", PJRT_NPROC=str(pool))
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        cmd = [sys.executable, "-m", "benchmarks.bench_structure", "--child", str(pool)]
        try:
            p = subprocess.run(
                cmd + (["--quick"] if quick else []),
                capture_output=True,
                text=True,
                env=env,
                cwd=root,
                timeout=CHILD_TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            rows.append(
                {
                    "name": f"structure child, PJRT_NPROC={pool}",
                    "error": f"no result within {CHILD_TIMEOUT_S} s (killed)",
                }
            )
            continue
        if p.returncode != 0:
            rows.append(
                {
                    "name": f"structure child, PJRT_NPROC={pool}",
                    "error": p.stderr.strip().splitlines()[-3:],
                }
            )
            continue
        rows += json.loads(p.stdout.strip().splitlines()[-1])
    return rows


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "--child":
        os.environ.setdefault("JAX_ENABLE_X64", "1")
        print(json.dumps(child(quick="--quick" in sys.argv, pool=int(sys.argv[2]))))
    else:
        print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
