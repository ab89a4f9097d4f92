"""Minimal reproducer: jaxlib 0.10.x CPU deadlock of concurrent batched LAPACK calls.

No jaxhsv code involved. The program is a few *independent* batched Cholesky factorisations
(``lapack_dpotrf_ffi``), each followed by a little elementwise work. In jaxlib 0.10.2 a batched LAPACK kernel whose work is large enough
splits its batch into chunks (``jax::ParallelBatchMap``), schedules them on the XLA:CPU
intra-op thread pool -- the pool the kernel itself is running on -- and blocks that worker on a
counter until the chunks are done. XLA's thunk executor runs independent custom calls
concurrently, so when every worker of the pool (2 on a 2-core machine) is inside such a kernel,
nobody is left to run the chunks: the process idles at 0 % CPU inside ``block_until_ready``
forever (gdb: every ``tf_XLAEigen`` thread in ``absl::BlockingCounter::Wait`` <-
``jax::ParallelBatchMap`` <- ``lapack_*_ffi`` <- ``xla::cpu::CustomCallThunk::Execute``).

Usage (always under a timeout)::

    timeout 300 python scripts/repro_lapack_deadlock.py            # pool = cores: hangs on 2 cores
    PJRT_NPROC=1  timeout 300 python scripts/repro_lapack_deadlock.py   # pool of 1: runs inline, OK
    PJRT_NPROC=16 timeout 300 python scripts/repro_lapack_deadlock.py   # pool > LAPACK calls: OK

``PJRT_NPROC`` (read by jaxlib when the CPU client starts) sets the intra-op pool size. Exit
status 0: all calls finished; 1: one call had not returned after ``--watch`` seconds
(faulthandler prints the Python traceback -- inside ``block_until_ready`` -- and exits). ``XLA_FLAGS=--xla_cpu_multi_thread_eigen=false``
does not help (measured), nor does jaxhsv's fusion-emitter flag (JAXHSV_XLA_FLAGS=0).
"""

import argparse
import faulthandler
import os
import sys
import time


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, default=4096)
    p.add_argument("--size", type=int, default=16)
    p.add_argument("--chains", type=int, default=4)
    p.add_argument("--calls", type=int, default=200)
    p.add_argument("--watch", type=float, default=20.0, help="seconds without progress = hang")
    a = p.parse_args(argv)

    os.environ.setdefault("JAX_ENABLE_X64", "1")
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(a.chains, a.batch, a.size, a.size))
    spd = jnp.asarray(x @ np.swapaxes(x, -1, -2) + a.size * np.eye(a.size))

    def chains(s):
        # ``chains`` independent batched LAPACK calls (a Cholesky each, then elementwise work)
        return [jnp.sin(jnp.linalg.cholesky(s[k]) * (k + 1.0)).sum() for k in range(a.chains)]

    prog = jax.jit(chains)
    compiled = prog.lower(spd).compile()
    n_lapack = compiled.as_text().count('custom_call_target="lapack_')
    import jaxlib

    print(
        f"jax {jax.__version__}, jaxlib {jaxlib.__version__}, cpu_count {os.cpu_count()}, "
        f"PJRT_NPROC={os.environ.get('PJRT_NPROC', '(unset: pool = cores)')}, "
        f"{n_lapack} LAPACK custom calls, batch {a.batch} x {a.size}x{a.size}",
        flush=True,
    )
    t0 = time.perf_counter()
    for _ in range(a.calls):
        faulthandler.dump_traceback_later(a.watch, exit=True)  # a deadlocked call never returns
        jax.block_until_ready(compiled(spd))
        faulthandler.cancel_dump_traceback_later()
    print(f"OK: {a.calls} calls, {(time.perf_counter() - t0) / a.calls * 1e3:.2f} ms per call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
