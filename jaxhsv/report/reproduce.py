"""`jaxhsv reproduce`: every result of the paper recomputed and set beside the paper's numbers.

Each step below computes one section of the report from the public API and returns a dict
(``status``, comparison ``rows`` of "paper | jaxhsv | difference | note", figures, data). A step
that raises is recorded as ``status: "error"`` with the message -- never silently dropped -- and
the command then exits non-zero. Outputs (written atomically): ``DIR/report.md``,
``DIR/report.html``, ``DIR/figures/*.png``, ``DIR/results.json``.
"""

import datetime
import json
import math
import os
import sys
import time
import traceback

import numpy as np

from .. import _paper
from ._markdown import Report


# Paper values (the paper in shared/paper/), one copy in jaxhsv._paper: eq. 27, section 3.1,
# Table 7, section 3.3; and Parker et al. (2007) COM check values (issue 5; SPEC 9).
PAPER_OMEGA = _paper.OMEGA  # rad/s, eq. 27
PAPER_DELTA_TAU_DEG = _paper.DELTA_TAU_DEG  # deg, section 3.1 at the Table 7 eta
TABLE7 = dict(_paper.TABLE7)
PAPER_FIT_ERRORS = dict(_paper.FITTING_ERRORS)  # section 3.3, in the order L, D, T, M, N1..N3
PARKER = dict(_paper.PARKER)
FIT_MACH = (7.7, 9.0)  # ours: the database around the Table 7 condition (scripts/fit_com.py)
FIT_ALTITUDE = (80000.0, 90000.0)


def _rad2deg(x):
    return float(np.degrees(np.asarray(x)))


def _c(z):
    z = complex(z)
    return [z.real, z.imag]


def _cfmt(z):
    z = complex(z)
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4g}"
    return f"{z.real:.4g} {'+' if z.imag >= 0 else '-'} {abs(z.imag):.4g}j"


class _Ctx:
    """State shared by the steps (vehicle, models, trims, figures folder)."""

    def __init__(self, out_dir, quick, vehicle_name):
        self.out_dir = out_dir
        self.fig_dir = os.path.join(out_dir, "figures")
        os.makedirs(self.fig_dir, exist_ok=True)
        self.quick = quick
        self.vehicle_name = vehicle_name
        self.cache = {}

    def fig(self, name):
        return os.path.join(self.fig_dir, name)


# --------------------------------------------------------------------------------------------
# steps


def step_vehicle(ctx):
    from ..plotting.vehicle import plot_vehicle
    from ..vehicle import calibrated_vehicle, literature_vehicle

    veh = calibrated_vehicle() if ctx.vehicle_name == "calibrated" else literature_vehicle()
    ctx.cache["vehicle"] = veh
    path = plot_vehicle(veh, ctx.fig("vehicle.png"))
    calibrated = os.path.exists(
        os.path.join(os.path.dirname(__file__), "..", "vehicle", "calibrated_vehicle.json")
    )
    text = (
        f"Vehicle used: **{ctx.vehicle_name}**. "
        + (
            "The paper-calibrated vehicle is the literature vehicle (SPEC 4 geometry) with the "
            "beam calibrated to eq. 27 (scripts/calibrate_beam.py)"
            + (
                " and the unknown mass/CG/elevator/engine/wall parameters calibrated to the "
                "Table 7 trim (scripts/calibrate_trim.py)."
                if calibrated
                else "; no Table 7 trim calibration file was found, so the other parameters "
                "are the literature defaults."
            )
            if ctx.vehicle_name == "calibrated"
            else "The literature vehicle: SPEC 4 defaults and documented choices, uncalibrated."
        )
        + " Numbers marked *calibrated* agree by construction; all others are predictions."
    )
    return {
        "title": "Vehicle",
        "text": text,
        "figures": [(path, "Vehicle outline with panels, CG, engine and elevator.")],
        "data": {"trim_calibration_file": calibrated},
    }


def step_structure(ctx):
    from ..plotting.modes import plot_mode_shapes
    from ..structure import modes

    veh = ctx.cache["vehicle"]
    md = modes(veh.beam)
    omega = np.asarray(md.omega)
    eta = np.asarray(TABLE7["eta"])
    dt1, dt2 = (float(v) for v in md.delta_tau(eta))
    calib = ctx.vehicle_name == "calibrated"
    rows = [
        {
            "quantity": f"omega_{i + 1} [rad/s] (eq. 27)",
            "paper": PAPER_OMEGA[i],
            "jaxhsv": float(omega[i]),
            "note": "calibrated" if calib else "predicted",
        }
        for i in range(3)
    ]
    rows += [
        {
            "quantity": "Delta tau_1 [deg] at Table 7 eta (sec. 3.1)",
            "paper": PAPER_DELTA_TAU_DEG[0],
            "jaxhsv": math.degrees(dt1),
            "note": "predicted from the calibrated modes (see docs/structure.md)",
        },
        {
            "quantity": "Delta tau_2 [deg] at Table 7 eta (sec. 3.1)",
            "paper": PAPER_DELTA_TAU_DEG[1],
            "jaxhsv": math.degrees(dt2),
            "note": "predicted from the calibrated modes",
        },
    ]
    path = plot_mode_shapes(md, ctx.fig("figure3_modes.png"))
    return {
        "title": "Flexible structure: eq. 27 frequencies, section 3.1 deflections, Figure 3",
        "rows": rows,
        "figures": [(path, "Figure 3 equivalent: the first three mode shapes.")],
        "data": {
            "omega": omega.tolist(),
            "Phi1": np.asarray(md.Phi1).tolist(),
            "Phi2": np.asarray(md.Phi2).tolist(),
            "delta_tau_deg": [math.degrees(dt1), math.degrees(dt2)],
        },
    }


def step_aero(ctx):
    from ..plotting import aero

    veh = ctx.cache["vehicle"]
    paths45, d45 = aero.plot_figure4_5(veh, ctx.fig_dir)
    path6, d6 = aero.plot_figure6(veh, ctx.fig_dir)
    a = np.asarray(d45["alpha_deg"])
    i0 = int(np.argmin(np.abs(a - TABLE7["alpha_deg"])))
    D_inv = float(d45["rigid_inviscid"]["D"][i0])
    D_vis = float(d45["rigid_viscous"]["D"][i0])
    L_inv = float(d45["rigid_inviscid"]["L"][i0])
    L_flex = float(d45["flexible_inviscid"]["L"][i0])
    D_flex = float(d45["flexible_inviscid"]["D"][i0])
    visc_share = (D_vis - D_inv) / D_vis if D_vis else float("nan")
    flex_L = abs(L_flex - L_inv) / abs(L_inv) if L_inv else float("nan")
    flex_D = abs(D_flex - D_inv) / abs(D_inv) if D_inv else float("nan")
    T = np.asarray(d6["T"])
    dt = np.asarray(d6["dtau1_deg"])
    ok = np.isfinite(T)
    neg, pos = ok & (dt <= 0), ok & (dt >= 0)
    slope_neg = float(np.polyfit(dt[neg], T[neg], 1)[0]) if neg.sum() > 2 else float("nan")
    slope_pos = float(np.polyfit(dt[pos], T[pos], 1)[0]) if pos.sum() > 2 else float("nan")
    rows = [
        {"quantity": f"viscous share of drag at alpha = {a[i0]:.2f} deg", "paper": "large",
         "jaxhsv": f"{visc_share:.0%}", "note": "Figure 5: 'viscous drag is large'"},
        {"quantity": "flexible effect on lift / drag (Table 7 eta, Table 1 eta_dot maxima)",
         "paper": "small", "jaxhsv": f"{flex_L:.1%} / {flex_D:.1%}",
         "note": "Figures 4-5: 'flexible effects are relatively small'"},
        {"quantity": "dT/d(Delta tau_1) [lbf/ft per deg], Delta tau_1 < 0 / > 0",
         "paper": "< 0 (Figure 6)",
         "jaxhsv": f"{slope_neg:+.4g} / {slope_pos:+.4g}",
         "note": "Only partly reproduced. SPEC 1 sign: Delta tau_1 adds to the forebody "
         "incidence; thrust rises with it up to about +0.4 deg (more capture) and falls beyond. "
         "A nose-up deflection (Delta tau_1 < 0, the paper's trim side) lowers the thrust; see "
         "docs/model.md and docs/propulsion.md on the sign of the paper's Figure 6."},
    ]
    return {
        "title": "Aerodynamics and thrust: Figures 4, 5, 6",
        "rows": rows,
        "figures": [
            (paths45[0], "Figure 4 equivalent: lift vs alpha with/without flexible and viscous "
             "effects."),
            (paths45[1], "Figure 5 equivalent: drag vs alpha with/without flexible and viscous "
             "effects."),
            (path6, "Figure 6 equivalent: thrust vs the forebody deflection Delta tau_1."),
        ],
        "data": {"figure4_5": d45, "figure6": d6, "viscous_drag_share": visc_share,
                 "flexible_lift_change": flex_L, "flexible_drag_change": flex_D,
                 "thrust_slope_per_deg": {"negative_dtau1": slope_neg,
                                          "positive_dtau1": slope_pos}},
    }


def step_fit(ctx):
    from ..data import generate, table1
    from ..fitting import fit
    from ..fitting.compare import compare
    from ..models.fpm import PhysicsModel
    from ..plotting.fits import plot_fits

    veh = ctx.cache["vehicle"]
    model = PhysicsModel(veh)
    n = 1500 if ctx.quick else 20000
    design = table1(speed="Ma", mach=FIT_MACH, altitude=FIT_ALTITUDE, seed=0)
    db = generate(model, design, n, chunk_size=min(n, 2048), progress=False)
    cs = fit(db, method="optax", holdout=0.2, seed=0, provenance={"source": "jaxhsv reproduce"})
    ctx.cache["fitted_coeffs"] = cs
    cs.save(os.path.join(ctx.out_dir, "fitted_coefficients.json"))
    cmp = compare(cs)
    rows = []
    for force, q in cmp["quality"].items():
        tr = q.get("fitted_train") or {}
        te = q.get("fitted_test") or {}
        rows.append(
            {
                "quantity": f"{force}: fitting error (paper) vs held-out RMSE (jaxhsv)",
                "paper": q.get("paper_fitting_error"),
                "jaxhsv": te.get("rmse"),
                "note": f"R2 train {tr.get('r2', float('nan')):.4f}, test "
                f"{te.get('r2', float('nan')):.4f}; see docs/data.md for the definition",
            }
        )
    paths = plot_fits(model, cs, ctx.fig_dir, prefix="figure")
    return {
        "title": "Control-oriented model: Tables 2-6 refitted from the physics-based model",
        "text": (
            f"Database: {db.n_samples} samples of the physics-based model over the Table 1 ranges "
            f"with Mach {FIT_MACH} and altitude {FIT_ALTITUDE} ft ({int((~db.valid).sum())} invalid "
            "samples excluded). Eq. 30 term sets fitted by optax least squares, cross-checked "
            "against the exact solve; 20 % of the samples held out. Sign agreement with the "
            f"paper's coefficients: {cmp['sign_agreement'].get('overall', float('nan')):.0%}.\n\n"
            + cmp["markdown"]
        ),
        "rows": rows,
        "figures": [(p, c) for p, c in zip(paths, (
            "Figure 7: lift vs alpha and Mach, fit over FPM data.",
            "Figure 8: pitching moment vs alpha and delta_e, fit over FPM data.",
        ))],
        "data": {
            "n_samples": int(db.n_samples),
            "n_invalid": int((~db.valid).sum()),
            "sign_agreement": cmp["sign_agreement"],
            "quality": cmp["quality"],
            "coefficients": cmp["coefficients"],
        },
    }


def _trim_rows(name, tr, note, eta_note=None):
    conv = bool(np.asarray(tr.converged))
    eta_note = note if eta_note is None else eta_note
    rows = [
        {"quantity": f"{name}: alpha [deg]", "paper": TABLE7["alpha_deg"],
         "jaxhsv": _rad2deg(tr.alpha), "note": note},
        {"quantity": f"{name}: delta_e [deg]", "paper": TABLE7["delta_e_deg"],
         "jaxhsv": _rad2deg(tr.delta_e), "note": note},
        {"quantity": f"{name}: phi", "paper": TABLE7["phi"], "jaxhsv": float(tr.phi),
         "note": note},
    ]
    eta = np.asarray(tr.eta)
    for i in range(min(3, eta.shape[-1])):
        rows.append({"quantity": f"{name}: eta_{i + 1} [ft slug^0.5]", "paper": TABLE7["eta"][i],
                     "jaxhsv": float(eta[i]), "note": eta_note})
    if not conv:
        for r in rows:
            r["note"] = "NOT CONVERGED: " + tr.message()
    return rows


def _trim_dict(tr):
    return {
        "converged": bool(np.asarray(tr.converged)),
        "result": int(np.asarray(tr.result)),
        "message": tr.message(),
        "alpha_deg": _rad2deg(tr.alpha),
        "delta_e_deg": _rad2deg(tr.delta_e),
        "phi": float(tr.phi),
        "eta": np.asarray(tr.eta).tolist(),
        "residual_norm": float(tr.residual_norm),
    }


def step_trim(ctx):
    from ..analysis import trim
    from ..models.com import paper_com
    from ..models.fpm import PhysicsModel

    veh = ctx.cache["vehicle"]
    fpm = PhysicsModel(veh)
    calib = ctx.cache.get("vehicle_calibrated_file", False) or os.path.exists(
        os.path.join(os.path.dirname(__file__), "..", "vehicle", "calibrated_vehicle.json")
    )
    tr_fpm = trim(fpm, mach=TABLE7["mach"], altitude=TABLE7["h"])
    ctx.cache["fpm"] = fpm
    ctx.cache["trim_fpm"] = tr_fpm
    note_fpm = ("calibrated (scripts/calibrate_trim.py)" if calib and ctx.vehicle_name ==
                "calibrated" else "predicted")
    rows = _trim_rows(
        "FPM", tr_fpm, note_fpm,
        eta_note="predicted (eta is not reached by the calibration; docs/analysis.md)",
    )
    data = {"fpm": _trim_dict(tr_fpm)}
    cs = ctx.cache.get("fitted_coeffs")
    if cs is not None:
        com = _com_from(cs, veh)
        tr_com = trim(com, mach=TABLE7["mach"], altitude=TABLE7["h"])
        ctx.cache["com"] = com
        ctx.cache["trim_com"] = tr_com
        rows += _trim_rows("fitted COM", tr_com, "predicted (fit of the FPM)")
        data["fitted_com"] = _trim_dict(tr_com)
    pc = paper_com()
    tr_pc = trim(pc, mach=TABLE7["mach"], altitude=TABLE7["h"])
    data["paper_com"] = _trim_dict(tr_pc)
    rows += _trim_rows("paper COM (Tables 2-6 as printed)", tr_pc, "paper's own coefficients")
    return {
        "title": "Table 7: trim at Mach 8, 85,000 ft",
        "rows": rows,
        "text": (
            "The paper's printed coefficient set (Tables 2-6) is not self-consistent (SPEC 9); its "
            f"trim attempt: {tr_pc.message()}"
        ),
        "data": data,
    }


def _com_from(cs, veh):
    from ..models.com import CurveFitModel
    from ..structure import modes

    md = modes(veh.beam)
    return CurveFitModel(
        cs,
        S=veh.S_ref,
        c_ref=veh.c_ref,
        z_T=veh.z_T,
        mass=veh.m,
        Iyy=veh.Iyy,
        omega=md.omega,
        zeta=veh.zeta,
    )


def _linear_section(model, tr, label):
    from ..analysis import classify_modes, linearize, poles, transmission_zeros

    ss = linearize(model, tr)
    p = np.asarray(poles(ss))
    z = np.asarray(transmission_zeros(ss, "delta_e", "V"))
    modes_ = classify_modes(ss)
    return ss, {
        "label": label,
        "poles": [_c(v) for v in p],
        "zeros_delta_e_to_V": [_c(v) for v in z],
        "modes": [m.to_dict() for m in modes_],
        "fd_max_rel_diff": float(ss.fd_max_rel_diff),
        "rhp_zero": bool(np.any(z.real > 0)),
    }


def step_stability(ctx):
    from ..plotting.linear import plot_pole_zero

    rows, data, figs = [], {}, []
    for key, trkey, label in (("fpm", "trim_fpm", "FPM"), ("com", "trim_com", "fitted COM")):
        model, tr = ctx.cache.get(key), ctx.cache.get(trkey)
        if model is None or tr is None:
            continue
        if not bool(np.asarray(tr.converged)):
            data[key] = {"error": "trim did not converge: " + tr.message()}
            continue
        ss, d = _linear_section(model, tr, label)
        data[key] = d
        path = plot_pole_zero(ss, "delta_e", "V", ctx.fig(f"figure9_pole_zero_{key}.png"),
                              title=f"Figure 9 ({label}): poles and zeros, delta_e -> V")
        figs.append((path, f"Figure 9 equivalent ({label}): pole-zero map from delta_e to V."))
        by = {m["name"]: m for m in d["modes"]}
        sp = by.get("short_period")
        ph = by.get("phugoid")
        flex = [by.get(f"flex{i}") for i in (1, 2, 3)]
        rows += [
            {"quantity": f"{label}: short period unstable", "paper": "yes",
             "jaxhsv": "yes" if sp and not sp["stable"] else "no",
             "note": f"eigenvalues {[_cfmt(complex(*e)) for e in sp['eigenvalues']]}" if sp else ""},
            {"quantity": f"{label}: long-period mode unstable", "paper": "yes",
             "jaxhsv": "yes" if ph and not ph["stable"] else "no",
             "note": f"eigenvalues {[_cfmt(complex(*e)) for e in ph['eigenvalues']]}" if ph else ""},
            {"quantity": f"{label}: three stable lightly damped flexible pairs", "paper": "yes",
             "jaxhsv": "yes" if all(f and f["stable"] for f in flex) else "no",
             "note": ", ".join(
                 f"{f['name']}: {f['frequency_rad_s']:.4g} rad/s, zeta {f['damping']:.3g}"
                 for f in flex if f)},
            {"quantity": f"{label}: right-half-plane zero delta_e -> V", "paper": "yes",
             "jaxhsv": "yes" if d["rhp_zero"] else "no",
             "note": "zeros " + ", ".join(
                 _cfmt(complex(*zz)) for zz in d["zeros_delta_e_to_V"] if abs(zz[0]) < 1e3)},
        ]
    return {
        "title": "Section 4: stability, Figure 9 pole-zero map",
        "rows": rows,
        "figures": figs,
        "data": data,
        "text": "Linearisation by jax.jacfwd at the trim; A and B cross-checked by central "
        "differences (largest relative difference in results.json).",
    }


def step_parker(ctx):
    from ..analysis import classify_modes, linearize, poles, transmission_zeros, trim
    from ..models.parker import ParkerCOM

    m = ParkerCOM()
    tr = trim(m, velocity=PARKER["V"], altitude=PARKER["h"])
    ss = linearize(m, tr)
    p = np.asarray(poles(ss))
    zg = np.asarray(transmission_zeros(ss, "delta_e", "gamma"))
    real_p = sorted(v.real for v in p if abs(v.imag) < 1e-9 and abs(v.real) > 0.5)
    rhp_z = [v.real for v in zg if v.real > 0 and abs(v.imag) < 1e-9]
    rows = [
        {"quantity": "Parker COM trim alpha [deg]", "paper": PARKER["alpha_deg"],
         "jaxhsv": _rad2deg(tr.alpha), "note": "Parker et al. 2007 [parker]"},
        {"quantity": "Parker COM trim delta_e [deg]", "paper": PARKER["delta_e_deg"],
         "jaxhsv": _rad2deg(tr.delta_e), "note": ""},
        {"quantity": "Parker COM trim phi", "paper": PARKER["phi"], "jaxhsv": float(tr.phi),
         "note": ""},
        {"quantity": "short-period pole (unstable) [1/s]", "paper": PARKER["sp_poles"][0],
         "jaxhsv": max(real_p) if real_p else None, "note": "approximate published value"},
        {"quantity": "short-period pole (stable) [1/s]", "paper": PARKER["sp_poles"][1],
         "jaxhsv": min(real_p) if real_p else None, "note": "approximate published value"},
        {"quantity": "RHP zero delta_e -> gamma [1/s]", "paper": PARKER["gamma_zero"],
         "jaxhsv": max(rhp_z) if rhp_z else None, "note": "approximate published value"},
    ]
    return {
        "title": "Independent validation: Parker's rigid COM",
        "rows": rows,
        "text": "Parker's control-oriented model is fully published, so trimming and linearising it "
        "checks the trim and linear-analysis code independently of the physics-based model.",
        "data": {
            "trim": _trim_dict(tr),
            "poles": [_c(v) for v in p],
            "zeros_delta_e_to_gamma": [_c(v) for v in zg],
            "modes": [md.to_dict() for md in classify_modes(ss)],
        },
    }


def step_misprints(ctx):
    from .misprints import MISPRINTS

    return {
        "title": "The paper's misprints and what jaxhsv does instead",
        "table": (["where", "paper prints", "jaxhsv"], [list(r) for r in MISPRINTS]),
        "data": {"misprints": [list(r) for r in MISPRINTS]},
    }


STEPS = [
    ("vehicle", step_vehicle),
    ("structure", step_structure),
    ("aero", step_aero),
    ("fit", step_fit),
    ("trim", step_trim),
    ("stability", step_stability),
    ("parker", step_parker),
    ("misprints", step_misprints),
]


# --------------------------------------------------------------------------------------------


def _summary_rows(sections):
    """The headline comparison: a few rows from each section."""
    keep = []
    for key in ("structure", "aero", "trim", "stability", "parker"):
        sec = sections.get(key, {})
        for r in sec.get("rows", [])[: (5 if key != "stability" else 8)]:
            keep.append(r)
    return keep


def reproduce(out_dir="out", *, quick=False, vehicle="calibrated", progress=True):
    """Run every step and write the report. Returns the results dict (also in results.json)."""
    from .. import __version__
    from ..cli._common import atomic_write_text

    out_dir = os.path.abspath(out_dir)
    ctx = _Ctx(out_dir, quick, vehicle)
    sections = {}
    t_all = time.perf_counter()
    for i, (name, fn) in enumerate(STEPS, 1):
        t0 = time.perf_counter()
        if progress:
            print(f"[{i}/{len(STEPS)}] {name} ...", end="", flush=True, file=sys.stderr)
        try:
            sec = fn(ctx)
            sec["status"] = "ok"
        except Exception as exc:  # recorded, reported, and the command fails
            sec = {
                "title": name,
                "status": "error",
                "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(),
            }
        sec["seconds"] = round(time.perf_counter() - t0, 2)
        sections[name] = sec
        if progress:
            print(f" {sec['status']} ({sec['seconds']:.1f} s)", file=sys.stderr, flush=True)

    rep = Report("jaxhsv: the paper reproduced")
    rep.text(
        f"jaxhsv {__version__}, generated {datetime.datetime.now().isoformat(timespec='seconds')}"
        f" ({'quick' if quick else 'full'} run, {time.perf_counter() - t_all:.0f} s). Paper: "
        "'Modeling and Analysis of an Air-Breathing Flexible Hypersonic Vehicle'. Each table "
        "reads paper | jaxhsv | difference | note; 'calibrated' means the number was fitted to "
        "the paper (agrees by construction), 'predicted' means it was not."
    )
    rep.heading("Summary")
    rep.compare(_summary_rows(sections))
    for name, sec in sections.items():
        rep.heading(sec.get("title", name))
        if sec["status"] != "ok":
            rep.text(f"**This section failed**: {sec['error']}")
            continue
        if sec.get("text"):
            rep.text(sec["text"])
        if sec.get("rows"):
            rep.compare(sec["rows"])
        if sec.get("table"):
            rep.table(*sec["table"])
        for path, cap in sec.get("figures", []):
            rep.figure(path, cap, out_dir)

    results = {
        "version": __version__,
        "quick": quick,
        "vehicle": vehicle,
        "created": datetime.datetime.now().isoformat(timespec="seconds"),
        "summary": _summary_rows(sections),
        "sections": {
            k: {kk: vv for kk, vv in v.items() if kk not in ("traceback",)}
            | ({"figures": [os.path.relpath(p, out_dir) for p, _ in v.get("figures", [])]})
            for k, v in sections.items()
        },
        "ok": all(s["status"] == "ok" for s in sections.values()),
    }
    atomic_write_text(os.path.join(out_dir, "report.md"), rep.to_markdown())
    atomic_write_text(os.path.join(out_dir, "report.html"), rep.to_html())
    atomic_write_text(
        os.path.join(out_dir, "results.json"), json.dumps(_jsonable(results), indent=2)
    )
    return results


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.generic,)):
        return o.item()
    if hasattr(o, "shape"):
        return np.asarray(o).tolist()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o
