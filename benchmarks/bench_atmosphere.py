"""US76 atmosphere benchmark on N altitudes versus ambiance (vectorised NumPy, ICAO 1993).

Same points for both, -4.999 km to 80 km geometric (ambiance's range ends at 81.02 km), float64.
Ours: ``jax.jit(us76)`` returning T, p, rho, a, mu (compile time apart); ambiance: constructing
``Atmosphere(h)`` and reading temperature, pressure, density, speed_of_sound and
dynamic_viscosity (it computes lazily, so the reads are part of the timed work).
"""

import time

import numpy as np

from benchmarks import _harness


def run(quick: bool = False):
    import jax
    import jax.numpy as jnp
    from ambiance import Atmosphere

    from jaxhsv import units
    from jaxhsv.atmosphere import us76

    n = 10_000 if quick else 1_000_000
    rng = np.random.default_rng(0)
    z_m = rng.uniform(-4999.0, 80000.0, n)  # ours starts at -16,404 ft = -4999.9 m
    h = jnp.asarray(z_m * units.M_TO_FT)
    f = jax.jit(lambda hh: us76(hh))
    c_s, comp = _harness.time_compile(f, h)
    run_s = _harness.time_call(comp, h)

    def amb(z):
        a = Atmosphere(z)
        return a.temperature, a.pressure, a.density, a.speed_of_sound, a.dynamic_viscosity

    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        out = amb(z_m)
        best = min(best, time.perf_counter() - t0)
    ours = comp(h)
    err_p = float(np.max(np.abs(np.asarray(ours.p) * units.PSF_TO_PA / out[1] - 1)))
    rows = [
        _harness.record(
            "us76 f64 (T, p, rho, a, mu)",
            n=n,
            run_s=run_s,
            compile_s=c_s,
            baseline_name="ambiance.Atmosphere (5 properties)",
            baseline_s=best,
            target=">= 10x",
            extra={"max_rel_diff_p_vs_baseline": err_p},
        )
    ]
    h32 = h.astype(jnp.float32)
    c32, comp32 = _harness.time_compile(f, h32)
    rows.append(
        _harness.record(
            "us76 f32 (T, p, rho, a, mu)", n=n, run_s=_harness.time_call(comp32, h32), compile_s=c32
        )
    )
    return rows
