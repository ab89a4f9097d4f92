"""Figure 6 physically: thrust vs the forebody deflection from the engine chain.

The physics-based model's thrust depends on Delta tau_1 only through the scramjet call
(jaxhsv/models/fpm.py): the bow shock turns the flow by delta_fb = tau_1L + alpha + dtau1, and
the cowl shock turns it back by the ramp angle tau_1L + dtau1 (engine axis fixed to the rigid
body). This script sweeps dtau1 at the Table 7 alpha, phi (Mach 8, 85,000 ft) for the default
(calibrated) vehicle's engine and records, per point, what each stage of the engine does:
capture (shock-on-lip height, mdot), the bow and cowl shocks (M1, M2, total-pressure
recovery), the diffuser/combustor entry (M3, T3) and how close the Rayleigh heat addition is to
thermal choking (T0_4/T0*), the nozzle exit (V_e, p_e, A_e), and the two thrust terms of
eq. 25, mdot (V_e - V_inf) and (p_e - p_inf) A_e. Also the same sweep with the cowl turn held
at the rigid tau_1L (only capture and the bow shock move), which separates the cowl shock's part,
and with the quoted internal nozzle A_n = 6.35 (with the calibrated and the literature eta_c),
which separates the short calibrated nozzle's part.

Run: ``JAX_ENABLE_X64=1 .venv/bin/python scripts/explain_figure6.py`` (a few seconds after a
~10 s compile). Writes ``jaxhsv/report/_flex_data/figure6_physics.json`` (read by the report).
"""

import datetime
import json
import os
import sys


os.environ.setdefault("JAX_ENABLE_X64", "1")

import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)
jax.config.update(
    "jax_compilation_cache_dir", os.environ.get("JAXHSV_PY_CACHE", "/tmp/cache_h11c_py")
)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxhsv  # noqa: E402
from jaxhsv import paper as _paper  # noqa: E402
from jaxhsv.atmosphere import us76  # noqa: E402
from jaxhsv.propulsion import scramjet_engine  # noqa: E402
from jaxhsv.vehicle import A_N_QUOTED, calibrated_vehicle  # noqa: E402


OUT = os.path.join(
    os.path.dirname(__file__), "..", "jaxhsv", "report", "_flex_data", "figure6_physics.json"
)
DTAU1_DEG = np.round(np.arange(-6.0, 6.0001, 0.25), 6)


def sweep(veh, dtau1, cowl_moves=True, A_n=None, eta_c=None):
    atm = us76(85000.0)
    M = 8.0
    alpha = np.radians(_paper.TABLE7["alpha_deg"])
    phi = _paper.TABLE7["phi"]
    V_inf = M * float(atm.a)

    def one(d):
        ramp = veh.tau_1L + d if cowl_moves else veh.tau_1L
        r = scramjet_engine(
            M,
            atm.p,
            atm.T,
            veh.tau_1L + alpha + d,
            phi,
            L_f=veh.L_f,
            tau_1L=ramp,
            h_i=veh.h_i,
            A_d=veh.A_d,
            A_n=veh.A_n if A_n is None else A_n,
            eta_c=veh.eta_c if eta_c is None else eta_c,
            f_st=veh.f_st,
            H_f=veh.H_f,
        )
        st = r.stations  # last axis: inf, 1, 2, 3, 4, e
        return {
            "T": r.thrust,
            "mdot": r.mdot,
            "h_capture": r.capture_height,
            # the engine's own freestream speed (its perfect-gas a differs from US76's in the
            # 5th digit), so the two terms add up to the thrust exactly
            "momentum_term": r.mdot * (r.V_e - st.V[0]),
            "pressure_term": (r.p_e - atm.p) * r.A_e,
            "specific_thrust": r.thrust / r.mdot,
            "beta_bow_deg": jnp.degrees(r.beta_bow),
            "M1": st.M[1],
            "M2": st.M[2],
            "M3": st.M[3],
            "M4": st.M[4],
            "Me": st.M[5],
            "T3": st.T[3],
            "p0_recovery_inlet": st.p0[3] / st.p0[0],
            "p0_recovery_total": st.p0[5] / st.p0[0],
            "T0_ratio_to_choking": r.T0_ratio_to_choking,
            "phi_choke": r.phi_choke,
            "V_e": r.V_e,
            "p_e": r.p_e,
            "A_e": r.A_e,
            "inlet_fill": r.inlet_fill,
            "regime": r.regime,
        }

    out = jax.jit(jax.vmap(one))(jnp.radians(jnp.asarray(dtau1)))
    return {k: np.asarray(v).tolist() for k, v in out.items()}, V_inf


def summarise(d, dtau1):
    T = np.asarray(d["T"], float)
    ok = np.isfinite(T)
    k = int(np.nanargmax(np.where(ok, T, -np.inf)))
    i_paper = int(np.argmin(np.abs(dtau1 - _paper.DELTA_TAU_DEG[0])))
    r4 = np.asarray(d["T0_ratio_to_choking"], float)
    choke = [float(x) for x, r in zip(dtau1, r4) if r > 1.0]
    return {
        "peak_dtau1_deg": float(dtau1[k]),
        "peak_T": float(T[k]),
        "paper_dtau1_deg": _paper.DELTA_TAU_DEG[0],
        "T_at_paper_dtau1": float(T[i_paper]),
        "paper_dtau1_side": "below the peak (T rises with dtau1 there)"
        if _paper.DELTA_TAU_DEG[0] < dtau1[k]
        else "above the peak (T falls with dtau1 there)",
        "falls_on_deg": [float(dtau1[k]), float(dtau1[ok][-1])],
        "rises_on_deg": [float(dtau1[ok][0]), float(dtau1[k])],
        "first_choked_dtau1_deg": min(choke) if choke else None,
        "n_invalid": int((~ok).sum()),
    }


def main():
    veh = calibrated_vehicle()
    moving, V_inf = sweep(veh, DTAU1_DEG, True)
    fixed, _ = sweep(veh, DTAU1_DEG, False)
    # the quoted internal nozzle (A_n = 6.35 [lit], docs/contract.md §4) and the literature engine
    # (also eta_c = 0.9): how much of the peak is the short calibrated nozzle's doing
    an_lit, _ = sweep(veh, DTAU1_DEG, True, A_n=A_N_QUOTED)
    eng_lit, _ = sweep(veh, DTAU1_DEG, True, A_n=A_N_QUOTED, eta_c=0.9)
    out = {
        "description": "Engine chain along the Figure 6 sweep (scripts/explain_figure6.py)",
        "condition": {
            "mach": 8.0,
            "altitude_ft": 85000.0,
            "alpha_deg": _paper.TABLE7["alpha_deg"],
            "phi": _paper.TABLE7["phi"],
            "V_inf": V_inf,
            "vehicle": "calibrated (default)",
            "eta_c": float(veh.eta_c),
            "A_n": float(veh.A_n),
            "tau_1L_deg": float(np.degrees(veh.tau_1L)),
        },
        "dtau1_deg": DTAU1_DEG.tolist(),
        "fpm_call": moving,
        "fpm_call_summary": summarise(moving, DTAU1_DEG),
        "cowl_fixed": fixed,
        "cowl_fixed_summary": summarise(fixed, DTAU1_DEG),
        "nozzle_quoted": an_lit,
        "nozzle_quoted_summary": summarise(an_lit, DTAU1_DEG),
        "engine_literature": eng_lit,
        "engine_literature_summary": summarise(eng_lit, DTAU1_DEG),
        "provenance": {
            "script": "scripts/explain_figure6.py",
            "jaxhsv_version": jaxhsv.__version__,
            "jax_version": jax.__version__,
            "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds"
            ),
        },
    }
    for name in ("fpm_call", "cowl_fixed", "nozzle_quoted", "engine_literature"):
        s = out[f"{name}_summary"]
        print(
            f"{name}: peak T {s['peak_T']:.1f} lbf/ft at dtau1 = {s['peak_dtau1_deg']:+.2f} deg;"
            f" paper's dtau1 {s['paper_dtau1_deg']:+.4g} is {s['paper_dtau1_side']}; first "
            f"choked {s['first_choked_dtau1_deg']}; invalid {s['n_invalid']}"
        )
    d = out["fpm_call"]
    print(" dtau1    T      mdot  mom.term press.term  T/mdot   M2    M3   T0_4/T0*  p0rec  Ve")
    for i, x in enumerate(DTAU1_DEG):
        if abs(x * 2 - round(x * 2)) < 1e-9:
            print(
                f"{x:+5.2f} {d['T'][i]:7.1f} {d['mdot'][i]:6.3f} {d['momentum_term'][i]:8.1f}"
                f" {d['pressure_term'][i]:8.1f} {d['specific_thrust'][i]:7.1f} "
                f"{d['M2'][i]:5.2f} {d['M3'][i]:5.2f} {d['T0_ratio_to_choking'][i]:7.4f} "
                f"{d['p0_recovery_total'][i]:.4f} {d['V_e'][i]:7.1f}"
            )
    path = os.path.abspath(OUT)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(out, f, indent=1)
    os.replace(tmp, path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
