"""Eigenvalue sensitivities at the Table 7 trim by automatic differentiation .

For every scalar parameter p of the vehicle (and every entry of the beam's arrays), the
first-order change of the short-period and long-period (phugoid) eigenvalues,

    d lambda / d ln p = p * (w^H (dA/dp) v) / (w^H v)      (left/right eigenvectors w, v of A),

where dA/dp is the exact derivative of the linearisation *through the trim* (the trim moves
with p). The implicit function theorem is applied by hand at the converged trim, so the solver
loop is never differentiated: with H(p, x, u) = (xdot, A, B) (``eom_jacobian``, A, B by
``jax.jacfwd``) and the trim residual xdot[rows] = 0 in the unknowns z = (alpha, delta_e, phi,
eta),

    dz = -(A[rows] Px + B[rows] Pu)^-1 (d xdot / dp . t)[rows],
    dA = (dA/dp) t + (dA/dx) Px dz + (dA/du) Pu dz,

both from one compiled program, ``jax.jvp`` of H with respect to (p, x, u), run twice per
parameter (tangents (t, 0, 0) and (0, Px dz, Pu dz)). (The residual's row scaling drops out:
its derivative multiplies xdot[rows] = 0.) Differentiating ``trim`` itself
(``lax.custom_root``) gives the same numbers (every sensitivity within 1.7e-8 relative, the
structurally zero ones within 2e-14 absolute) from a much larger program, so the first call,
which is compile-dominated, takes about twice as long (docs/performance.md, "Notes: report,
figures and scripts").

The last column, -Re(lambda) / (d Re lambda / d ln p), is the first-order relative change of p
that would put the mode on the imaginary axis (only a guide: the sensitivity is linear, the
eigenvalue is not).

Run: ``JAX_ENABLE_X64=1 python scripts/eigen_sensitivity.py [--json OUT] [--top 12]``
Parameters are moved one at a time with the others held (the outline's L = L_f + L_n + L_a
closure is not enforced, so the three lengths and L are reported separately).
"""

import argparse
import json
import os
import time


os.environ.setdefault("JAX_ENABLE_X64", "1")

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

from jaxhsv.analysis import classify_modes, linearize, trim  # noqa: E402
from jaxhsv.analysis._trim import _residual_scale, _unknown_maps  # noqa: E402
from jaxhsv.dynamics._eom import eom_jacobian  # noqa: E402
from jaxhsv.models.fpm import PhysicsModel  # noqa: E402
from jaxhsv.vehicle import DERIVED, calibrated_vehicle  # noqa: E402


def _leaf_names(params):
    paths = jax.tree_util.tree_flatten_with_path(params)[0]
    return [jax.tree_util.keystr(p) for p, _ in paths]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the table as JSON")
    ap.add_argument("--top", type=int, default=12, help="rows printed per mode")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    veh0 = calibrated_vehicle()
    params, static = eqx.partition(veh0, eqx.is_inexact_array)

    def H(p, x, u):
        xdot, A_, B_, _ = eom_jacobian(PhysicsModel(eqx.combine(p, static)), x, u)
        return xdot, A_, B_

    model = PhysicsModel(veh0)
    tr0 = trim(model, mach=8.0, altitude=85000.0, throw=True)
    ss = linearize(model, tr0)
    A = np.asarray(ss.A)
    lam, W, V = scipy.linalg.eig(A, left=True, right=True)
    modes = {m.name: m for m in classify_modes(ss)}

    def pick(target):
        i = int(np.argmin(np.abs(lam - target)))
        return i, lam[i]

    sp_i, sp = pick(max(modes["short_period"].eigenvalues, key=lambda e: e.real))
    ph_i, ph = pick(max(modes["phugoid"].eigenvalues, key=lambda e: e.imag))
    dH = jax.jit(lambda p, x, u, tp, tx, tu: jax.jvp(H, (p, x, u), (tp, tx, tu))[1])
    n = model.n_modes
    _, res_rows = _residual_scale(model, tr0.V, jnp.float64)
    Px, Pu = _unknown_maps(n)
    x0, u0 = tr0.x, tr0.u
    Jz = np.asarray(tr0.A)[res_rows] @ Px + np.asarray(tr0.B)[res_rows] @ Pu  # d xdot[rows] / dz
    zx, zu = jnp.zeros_like(x0), jnp.zeros_like(u0)

    def jvp(p, t):
        """dA . t through the moved trim (module docstring)."""
        dxdot, dA_p, _ = dH(p, x0, u0, t, zx, zu)
        dz = -np.linalg.solve(Jz, np.asarray(dxdot)[res_rows])
        _, dA_z, _ = dH(p, x0, u0, jax.tree_util.tree_map(jnp.zeros_like, t),
                        jnp.asarray(Px @ dz), jnp.asarray(Pu @ dz))
        return np.asarray(dA_p) + np.asarray(dA_z)

    leaves, treedef = jax.tree_util.tree_flatten(params)
    names = _leaf_names(params)
    rows = []
    t1 = time.perf_counter()
    for k, (leaf, name) in enumerate(zip(leaves, names)):
        if name.lstrip(".") in DERIVED:
            continue  # stored, but derived from other parameters (the model does not read it)
        flat = np.asarray(leaf).reshape(-1)
        for j in range(flat.size):
            if flat[j] == 0.0:
                continue  # d/d ln p undefined; such entries are offsets (e.g. z_hinge = 0)
            tang = [jnp.zeros_like(x) for x in leaves]
            e = np.zeros(flat.size)
            e[j] = flat[j]  # tangent p * e_j: the derivative w.r.t. ln p
            tang[k] = jnp.asarray(e.reshape(np.shape(leaf)), jnp.result_type(leaf))
            dA = np.asarray(jvp(params, jax.tree_util.tree_unflatten(treedef, tang)))
            out = {"parameter": name + (f"[{j}]" if flat.size > 1 else ""),
                   "value": float(flat[j])}
            for label, i, ev in (("short_period", sp_i, sp), ("phugoid", ph_i, ph)):
                w, v = W[:, i], V[:, i]
                d = (w.conj() @ dA @ v) / (w.conj() @ v)
                out[f"{label}_dRe_dlnp"] = float(d.real)
                out[f"{label}_dIm_dlnp"] = float(d.imag)
                out[f"{label}_rel_change_to_axis"] = (float(-ev.real / d.real) if d.real != 0
                                                      else float("inf"))
            rows.append(out)
    t2 = time.perf_counter()
    print(f"Table 7 trim of the calibrated vehicle: {tr0.message()}")
    print(f"short-period root {sp.real:+.6g}{sp.imag:+.4g}j; phugoid {ph.real:+.4g}"
          f"{ph.imag:+.6g}j ({'unstable' if ph.real > 0 else 'stable'}, "
          f"|Re| / |lambda| = {abs(ph.real) / abs(ph):.2g})")
    print(f"{len(rows)} parameters; compile + first call and {2 * len(rows)} jvp runs "
          f"{t2 - t1:.1f} s (setup {t1 - t0:.1f} s)")
    for label in ("phugoid", "short_period"):
        key = f"{label}_dRe_dlnp"
        print(f"\n{label}: largest |d Re(lambda) / d ln p| [1/s per unit relative change]")
        print(f"  {'parameter':28s} {'value':>12s} {'dRe/dlnp':>12s} {'dIm/dlnp':>12s} "
              f"{'dp/p to axis':>12s}")
        for r in sorted(rows, key=lambda r: -abs(r[key]))[:args.top]:
            print(f"  {r['parameter']:28s} {r['value']:12.5g} {r[key]:12.4g} "
                  f"{r[f'{label}_dIm_dlnp']:12.4g} {r[f'{label}_rel_change_to_axis']:12.3g}")
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump({"short_period": [sp.real, sp.imag], "phugoid": [ph.real, ph.imag],
                       "rows": rows}, f, indent=1)
        os.replace(tmp, args.json)
    return rows, sp, ph


if __name__ == "__main__":
    main()
