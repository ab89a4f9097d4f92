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
from ._com_fit import step_com_extended
from ._flex import step_flex
from ._markdown import AGREES, CALIBRATED, DIFFERS, Report, fmt_range, fmt_roots, html_problems


# Paper values, one copy in jaxhsv._paper: eq. 27, section 3.1, Table 7, section 3.3; and
# Parker et al. (2007) COM check values (docs/contract.md §9).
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


ETA_UNIT = "(slug·ft)^½"  # mass normalisation per unit span (docs/structure.md)


class _Ctx:
    """State shared by the steps (vehicle, models, trims, figures folder)."""

    def __init__(self, out_dir, quick, vehicle_name, vehicle=None):
        self.vehicle = vehicle  # a prebuilt Vehicle (else built from vehicle_name)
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
    from ..vehicle import load_vehicle

    veh = ctx.vehicle if ctx.vehicle is not None else load_vehicle(ctx.vehicle_name)
    ctx.cache["vehicle"] = veh
    path = plot_vehicle(veh, ctx.fig("vehicle.png"))
    calibrated = os.path.exists(
        os.path.join(os.path.dirname(__file__), "..", "vehicle", "calibrated_vehicle.json")
    )
    text = (
        f"Vehicle used: **{ctx.vehicle_name}**. "
        + (
            "The paper-calibrated vehicle is the literature vehicle (the paper's Figures 1–2 with "
            "the literature-quoted dimensions of docs/contract.md §4) with the "
            "beam calibrated to eq. 27 (scripts/calibrate_beam.py)"
            + (
                " and the unknown mass/CG/elevator/engine/wall parameters calibrated to the "
                "Table 7 trim (scripts/calibrate_trim.py)."
                if calibrated
                else "; no Table 7 trim calibration file was found, so the other parameters "
                "are the literature defaults."
            )
            if ctx.vehicle_name == "calibrated"
            else "The literature vehicle: the literature-quoted dimensions of docs/contract.md §4 "
            "and the documented choices of docs/model.md, uncalibrated."
            if ctx.vehicle_name == "literature"
            else "A user vehicle (a vehicle file and/or --set changes, docs/vehicle.md): no "
            "number of it is marked calibrated."
        )
        + " Numbers marked *calibrated* agree by construction; all others are predictions."
    )
    return {
        "title": "Vehicle",
        "text": text,
        "figures": [
            (
                path,
                "Vehicle outline, drawn to scale (equal axes; ζ positive down): the "
                "four body panels in colour, each with an arrow along its outward normal "
                "(4 ft long; the panel's pressure pushes against it), the engine's inlet "
                "and exit planes (dashed), the thrust line, the elevator (at δe = 0) and "
                "the CG.",
                "Vehicle outline",
            )
        ],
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
            "quantity": f"ω{i + 1} [rad/s] (eq. 27)",
            "paper": PAPER_OMEGA[i],
            "jaxhsv": float(omega[i]),
            "note": "calibrated" if calib else "predicted",
        }
        for i in range(3)
    ]
    rows += [
        {
            "quantity": "mixed, not comparable: the paper's Table 7 η × our mode slopes → Δτ1 [deg]",
            "paper": PAPER_DELTA_TAU_DEG[0],
            "jaxhsv": math.degrees(dt1),
            "note": "the paper's η are in its own normalisation (docs/contract.md §5); the "
            "physical "
            "deflections at our own trim are in the summary and the trim section",
        },
        {
            "quantity": "mixed, not comparable: the paper's Table 7 η × our mode slopes → Δτ2 [deg]",
            "paper": PAPER_DELTA_TAU_DEG[1],
            "jaxhsv": math.degrees(dt2),
            "note": "as above",
        },
    ]
    path = plot_mode_shapes(md, ctx.fig("figure3_modes.png"))
    return {
        "title": "Flexible structure: eq. 27 frequencies, section 3.1 deflections, Figure 3",
        "rows": rows,
        "figures": [
            (
                path,
                "Figure 3 equivalent: the first three elastic mode shapes φi(ξ), "
                "mass-normalised with the mass per unit length and unit span, so φi is in "
                f"(slug/ft)^−½, ηi in {ETA_UNIT} and the deflection w = Σ φi ηi in ft "
                "(positive down).",
                "Figure 3 equivalent: mode shapes",
            )
        ],
        "data": {
            "omega": omega.tolist(),
            "Phi1": np.asarray(md.Phi1).tolist(),
            "Phi2": np.asarray(md.Phi2).tolist(),
            "delta_tau_deg": [math.degrees(dt1), math.degrees(dt2)],
        },
    }


def _trim_point_on_figure6(ctx):
    """(Δτ1 [deg], T [lbf/ft]) at the physics-based model's own Table 7 trim, or None."""
    tr, fpm = ctx.cache.get("trim_fpm"), ctx.cache.get("fpm")
    if tr is None or fpm is None or not bool(np.asarray(tr.converged)):
        return None
    from ..atmosphere import us76
    from ..structure import modes

    eta = np.asarray(tr.eta)
    dt1 = float(modes(ctx.cache["vehicle"].beam).delta_tau(eta)[0])
    V = TABLE7["mach"] * float(us76(TABLE7["h"]).a)
    from ..plotting.aero import forces_at  # the Figure 6 sweep's compiled program

    f = forces_at(fpm, V, TABLE7["h"], tr.alpha, 0.0, eta, np.zeros_like(eta), tr.delta_e,
                  tr.phi)
    return (math.degrees(dt1), float(f.T[0]))


def step_aero(ctx):
    from ..plotting import aero

    veh = ctx.cache["vehicle"]
    paths45, d45 = aero.plot_figure4_5(veh, ctx.fig_dir)
    trim_pt = _trim_point_on_figure6(ctx)
    path6, d6 = aero.plot_figure6(
        veh, ctx.fig_dir, trim_point=trim_pt, paper_dtau1_deg=PAPER_DELTA_TAU_DEG[0]
    )
    f6 = aero.figure6_summary(d6)  # the one place the Figure 6 claims are computed
    neg_d = aero.negative_drag_note(d45)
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
    trend = (
        f"peak at Δτ1 = {f6['peak_dtau1_deg']:+.2f}°, falls above it"
        if not f6["paper_trend_holds"]
        else "falls as Δτ1 grows"
    )
    rows = [
        {
            "quantity": f"viscous share of drag at α = {a[i0]:.2f}°",
            "paper": "large",
            "jaxhsv": f"{visc_share:.0%}",
            "note": "Figure 5: 'viscous drag is large'",
        },
        {
            "quantity": "flexible effect on lift / drag (Table 7 η, Table 1 η̇ maxima)",
            "paper": "small",
            "jaxhsv": f"{flex_L:.1%} / {flex_D:.1%}",
            "note": "Figures 4-5: 'flexible effects are relatively small'",
        },
        {
            "quantity": "thrust vs Δτ1 (Figure 6)",
            "paper": "falls as Δτ1 grows",
            "jaxhsv": trend,
            "note": ("reproduced" if f6["paper_trend_holds"] else "only partly reproduced")
            + ": "
            + f6["text"]
            + " Sign convention (docs/contract.md §1): Δτ1 = Φ1·η adds to the forebody "
            "incidence τ1L + α; the paper's Δτ1 at its trim is "
            f"{PAPER_DELTA_TAU_DEG[0]:+.5g}° (§3.1). See docs/propulsion.md on the sign of the "
            "paper's Figure 6.",
        },
    ]
    cap6 = (
        "Figure 6 equivalent: thrust vs the forebody deflection Δτ1 at Mach 8, 85,000 ft and "
        "the Table 7 α, δe, φ. Sign convention (docs/contract.md §1): Δτ1 = Φ1·η is the rotation "
        "of the "
        "forebody at the nose and adds to its incidence (Δτ1 > 0 turns the forebody further "
        "into the flow); each Δτ1 is produced by the minimum-norm η, which also moves Δτ2 "
        "(top axis). Filled markers: η inside the paper's Table 1 ranges; hollow: outside "
        "(flag OUT_OF_TABLE1_RANGE). Star: jaxhsv's own trim; dashed line: the paper's Δτ1 "
        "at its trim. " + f6["text"]
    )
    cap5 = (
        "Figure 5 equivalent: drag vs α with and without the flexible and viscous effects "
        "(top), and each case minus the rigid inviscid drag (bottom). " + neg_d["text"]
    )
    return {
        "title": "Aerodynamics and thrust: Figures 4, 5, 6",
        "rows": rows,
        "figures": [
            (
                paths45[0],
                "Figure 4 equivalent: lift vs α with and without the flexible and "
                "viscous effects (top; the four curves nearly coincide) and each case minus the "
                "rigid inviscid lift (bottom), Mach 8, 85,000 ft, Table 7 δe and φ. 'Flexible' = "
                "the Table 7 η with the Table 1 maximum η̇ (unsteady terms on).",
                "Figure 4 equivalent: lift vs alpha",
            ),
            (paths45[1], cap5, "Figure 5 equivalent: drag vs alpha"),
            (path6, cap6, "Figure 6 equivalent: thrust vs forebody deflection"),
        ],
        "data": {
            "figure4_5": d45,
            "figure6": d6,
            "figure6_summary": f6,
            "negative_inviscid_drag": neg_d,
            "viscous_drag_share": visc_share,
            "flexible_lift_change": flex_L,
            "flexible_drag_change": flex_D,
            "figure6_trim_point": trim_pt,
        },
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
                "force": force,
                "paper": q.get("paper_fitting_error"),
                "jaxhsv": te.get("rmse"),
                "note": f"R² train {tr.get('r2', float('nan')):.4f}, test "
                f"{te.get('r2', float('nan')):.4f}; see docs/data.md for the definition",
            }
        )
    paths = plot_fits(model, cs, ctx.fig_dir, prefix="figure", mach=FIT_MACH, database=db)
    return {
        "title": "Control-oriented model: Tables 2-6 refitted from the physics-based model",
        "text": (
            f"Database: {db.n_samples} samples of the physics-based model over the Table 1 ranges "
            f"with Mach {fmt_range(*FIT_MACH)} and altitude {fmt_range(*FIT_ALTITUDE, 'ft')} "
            f"({int((~db.valid).sum())} invalid "
            "samples excluded). Eq. 30 term sets fitted by optax least squares, cross-checked "
            "against the exact solve; 20 % of the samples held out. Sign agreement with the "
            f"paper's coefficients: {cmp['sign_agreement'].get('overall', float('nan')):.0%}."
        ),
        "blocks": _fit_blocks(cmp),
        "rows": rows,
        "figures": [
            (p, c, a)
            for p, (c, a) in zip(
                paths,
                (
                    (
                        f"Figure 7 equivalent: lift vs α and Mach over the fitted range Mach "
                        f"{fmt_range(*FIT_MACH)} (no extrapolation), curve fit (surface) over the "
                        "physics-based model (points), and cuts at three Mach numbers (right); other "
                        "variables at Table 7.",
                        "Figure 7 equivalent: lift fit",
                    ),
                    (
                        "Figure 8 equivalent: pitching moment vs α and δe at Mach 8, curve fit (surface) "
                        "over the physics-based model (points), and cuts at δe = −10°, 0, +10° (right), "
                        "where the misfit of the C_M terms shows; other variables at Table 7.",
                        "Figure 8 equivalent: pitching-moment fit",
                    ),
                    (
                        f"Fit quality of every coefficient: curve fit against the physics-based model at "
                        f"each valid database sample (training and held-out together; y = x is a perfect "
                        f"fit). Worst held-out fit relative to the paper's fitting error: "
                        f"{_worst_fit(cmp['quality'])}.",
                        "Parity plots of the seven fitted coefficients",
                    ),
                ),
            )
        ],
        "data": {
            "n_samples": int(db.n_samples),
            "n_invalid": int((~db.valid).sum()),
            "sign_agreement": cmp["sign_agreement"],
            "quality": cmp["quality"],
            "coefficients": cmp["coefficients"],
        },
    }


_VAR_LABELS = {
    "alpha": "α",
    "delta_e": "δe",
    "phi": "φ",
    "Ma": "Ma",
    "h": "h",
    "Q": "Q",
    **{f"eta{i}": f"η{i}" for i in (1, 2, 3)},
    **{f"eta_dot{i}": f"η̇{i}" for i in (1, 2, 3)},
}
_POWERS = {"2": "²", "3": "³", "4": "⁴"}


def _term_label(term):
    """'alpha^2*phi' -> 'α²·φ', '1' -> '1 (constant)': eq. 30 terms as the paper writes them."""
    if term == "1":
        return "1 (constant)"
    out = []
    for part in term.split("*"):
        name, _, power = part.partition("^")
        out.append(_VAR_LABELS.get(name, name) + "".join(_POWERS.get(c, c) for c in power))
    return "·".join(out)


def _fit_blocks(cmp):
    """Fit-quality and coefficient tables (from `jaxhsv.fitting.compare`) as report blocks."""

    def num(x, nd=6):
        return "—" if x is None else f"{x:.{nd}g}"

    blocks = [("h3", "Fit quality (coefficients, dimensionless)")]
    qrows = []
    for f, q in cmp["quality"].items():
        tr, te = q.get("fitted_train") or {}, q.get("fitted_test") or {}
        qrows.append(
            [
                f,
                num(tr.get("r2")),
                num(te.get("r2")),
                num(tr.get("rmse"), 4),
                num(te.get("rmse"), 4),
                num(tr.get("max_error"), 4),
                num(tr.get("fitting_error"), 4),
                num(q.get("paper_fitting_error"), 4),
            ]
        )
    blocks.append(
        (
            "table",
            [
                "force",
                "R² train",
                "R² test",
                "RMSE train",
                "RMSE test",
                "max error train",
                "fitting error (ours, √(SSE/(n−p)))",
                "paper's fitting error",
            ],
            qrows,
        )
    )
    blocks.append(("h3", "Coefficients, fitted vs paper (Tables 2-6)"))
    for f, crow in cmp["coefficients"].items():
        sa = cmp["sign_agreement"].get(f)
        blocks.append(
            (
                "text",
                f"**{f}** (same sign as the paper: {'—' if sa is None else f'{100 * sa:.3g} %'})",
            )
        )
        blocks.append(
            (
                "table",
                ["term", "fitted", "paper", "same sign", "fitted/paper"],
                [
                    [
                        _term_label(r["term"]),
                        num(r["fitted"]),
                        num(r["paper"]),
                        {True: "yes", False: "no", None: "—"}[r["sign_agrees"]],
                        num(r["ratio"], 3),
                    ]
                    for r in crow
                ],
            )
        )
    return blocks


def _trim_rows(name, tr, note, eta_note=None):
    """Comparison rows of one trim; an unconverged trim says so once per row, the message itself
    goes once into the section text, not into every row."""
    conv = bool(np.asarray(tr.converged))
    eta_note = note if eta_note is None else eta_note
    rows = [
        {
            "quantity": f"{name}: α [deg]",
            "paper": TABLE7["alpha_deg"],
            "jaxhsv": _rad2deg(tr.alpha),
            "note": note,
        },
        {
            "quantity": f"{name}: δe [deg]",
            "paper": TABLE7["delta_e_deg"],
            "jaxhsv": _rad2deg(tr.delta_e),
            "note": note,
        },
        {"quantity": f"{name}: φ", "paper": TABLE7["phi"], "jaxhsv": float(tr.phi), "note": note},
    ]
    eta = np.asarray(tr.eta)
    for i in range(min(3, eta.shape[-1])):
        rows.append(
            {
                "quantity": f"{name}: η{i + 1} [{ETA_UNIT}]",
                "paper": TABLE7["eta"][i],
                "jaxhsv": float(eta[i]),
                "note": eta_note,
            }
        )
    if not conv:
        for r in rows:
            r["note"] = "not converged (message above)"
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
    note_fpm = (
        "calibrated (scripts/calibrate_trim.py)"
        if calib and ctx.vehicle_name == "calibrated"
        else "predicted"
    )
    rows = _trim_rows(
        "FPM",
        tr_fpm,
        note_fpm,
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
    text = (
        "The paper's printed coefficient set (Tables 2-6) is not self-consistent "
        "(docs/contract.md §9). "
    )
    failed = [
        (n, t)
        for n, t in (
            ("physics-based model", tr_fpm),
            ("fitted COM", ctx.cache.get("trim_com")),
            ("paper COM", tr_pc),
        )
        if t is not None and not bool(np.asarray(t.converged))
    ]
    for n, t in failed:
        text += f"\n\n**{n} trim not converged** (its rows say so): {t.message()}"
    if not failed:
        text += "Every trim below converged."
    return {
        "title": "Table 7: trim at Mach 8, 85,000 ft",
        "rows": rows,
        "text": text,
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

    ss = linearize(model, tr, check=True)  # the report quotes the AD-vs-FD cross-check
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
        path = plot_pole_zero(
            ss,
            "delta_e",
            "V",
            ctx.fig(f"figure9_pole_zero_{key}.png"),
            title=f"Figure 9 ({label}): poles and zeros, δe → V",
        )
        figs.append(
            (
                path,
                f"Figure 9 equivalent ({label}): poles (×) and transmission zeros "
                "(○) from δe to V at the Table 7 trim: the whole map, the rigid-body "
                "region, and a close-up of the slow poles and zeros (phugoid, altitude "
                "mode and the zeros beside them), which coincide at the other scales; the "
                "values are listed in the fourth panel.",
                f"Figure 9 equivalent ({label}): pole-zero map",
            )
        )
        by = {m["name"]: m for m in d["modes"]}
        sp = by.get("short_period")
        ph = by.get("phugoid")
        flex = [by.get(f"flex{i}") for i in (1, 2, 3)]

        def eig(m):
            return (
                ("eigenvalues " + fmt_roots([complex(*e) for e in m["eigenvalues"]]) + " [1/s]")
                if m
                else ""
            )

        zs = [complex(*zz) for zz in d["zeros_delta_e_to_V"] if abs(complex(*zz)) < 1e3]
        rows += [
            {
                "quantity": f"{label}: short period unstable",
                "paper": "yes",
                "jaxhsv": "yes" if sp and not sp["stable"] else "no",
                "note": eig(sp),
            },
            {
                "quantity": f"{label}: long-period mode unstable",
                "paper": "yes",
                "jaxhsv": "yes" if ph and not ph["stable"] else "no",
                "note": eig(ph),
            },
            {
                "quantity": f"{label}: three stable lightly damped flexible pairs",
                "paper": "yes",
                "jaxhsv": "yes" if all(f and f["stable"] for f in flex) else "no",
                "note": "; ".join(
                    f"flexible {i}: {f['frequency_rad_s']:.4g} rad/s, ζ = {f['damping']:.3g}"
                    for i, f in enumerate(flex, 1)
                    if f
                ),
            },
            {
                "quantity": f"{label}: right-half-plane zero δe → V",
                "paper": "yes",
                "jaxhsv": "yes" if d["rhp_zero"] else "no",
                "note": "zeros " + fmt_roots(sorted(zs, key=abs)) + " [1/s]",
            },
        ]
    return {
        "title": "Section 4: stability, Figure 9 pole-zero map",
        "rows": rows,
        "figures": figs,
        "data": data,
        "text": "Linearisation by jax.jacfwd at the trim; A and B cross-checked by central "
        "differences (largest relative difference: "
        + ", ".join(
            f"{v['label']} {v['fd_max_rel_diff']:.2g}"
            for v in data.values()
            if isinstance(v, dict) and "fd_max_rel_diff" in v
        )
        + ").",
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
        {
            "quantity": "Parker COM trim α [deg]",
            "paper": PARKER["alpha_deg"],
            "jaxhsv": _rad2deg(tr.alpha),
            "note": "Parker et al. 2007 [parker]",
        },
        {
            "quantity": "Parker COM trim δe [deg]",
            "paper": PARKER["delta_e_deg"],
            "jaxhsv": _rad2deg(tr.delta_e),
            "note": "",
        },
        {
            "quantity": "Parker COM trim φ",
            "paper": PARKER["phi"],
            "jaxhsv": float(tr.phi),
            "note": "",
        },
        {
            "quantity": "short-period pole (unstable) [1/s]",
            "paper": PARKER["sp_poles"][0],
            "jaxhsv": max(real_p) if real_p else None,
            "note": "approximate published value",
        },
        {
            "quantity": "short-period pole (stable) [1/s]",
            "paper": PARKER["sp_poles"][1],
            "jaxhsv": min(real_p) if real_p else None,
            "note": "approximate published value",
        },
        {
            "quantity": "RHP zero δe → γ [1/s]",
            "paper": PARKER["gamma_zero"],
            "jaxhsv": max(rhp_z) if rhp_z else None,
            "note": "approximate published value",
        },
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


#: Report order. The steps run in dependency order instead (`RUN_ORDER`): Figure 6 marks the
#: trim point, so the aero step runs after the trim.
STEPS = [
    ("vehicle", step_vehicle),
    ("structure", step_structure),
    ("aero", step_aero),
    ("fit", step_fit),
    ("trim", step_trim),
    ("stability", step_stability),
    ("com_extended", step_com_extended),
    ("flex", step_flex),
    ("parker", step_parker),
    ("misprints", step_misprints),
]
RUN_ORDER = ("vehicle", "structure", "fit", "trim", "aero", "stability", "flex", "parker",
             "misprints")
RUN_ORDER += ("com_extended",)  # after trim: it reads the FPM trim


# --------------------------------------------------------------------------------------------


def _worst_fit(quality):
    """'C_M: held-out RMSE 0.0254 vs the paper's fitting error 0.0057 (4.4×)' (largest ratio)."""
    best = None
    for f, q in quality.items():
        te = (q.get("fitted_test") or {}).get("rmse")
        pe = q.get("paper_fitting_error")
        if te is None or not pe:
            continue
        r = te / pe
        if best is None or r > best[0]:
            best = (r, f, te, pe)
    if best is None:
        return "—"
    r, f, te, pe = best
    return f"{f}, held-out RMSE {te:.3g} against the paper's {pe:.3g} ({r:.1f}×)"


def _rel(a, b):
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return float("inf")
    return abs(a - b) / abs(b) if b else abs(a - b)


def _summary_rows(sections, vehicle_name="calibrated", tol=0.05):
    """The headline rows: one per claim of the paper, each flagged.

    Rule: one row per paper result that the report checks (eq. 27, §3.1, Table 7, Figures 4-6,
    the four §4 findings), computed from the physics-based model; the flag is 'calibrated'
    when the number was fitted to the paper, 'agrees' when a predicted number is within
    ``tol`` (relative) or a qualitative claim holds, 'differs' otherwise. Parker's COM checks
    the code, not the paper, and the fitted COM repeats the physics-based model's findings, so
    both are in their sections (and one line below the table), not in these rows.
    """
    rows = []
    calib_vehicle = vehicle_name == "calibrated"

    def add(claim, paper, ours, flag, where):
        rows.append({"claim": claim, "paper": paper, "jaxhsv": ours, "flag": flag, "where": where})

    st = sections.get("structure", {})
    if st.get("status") == "ok":
        om = st["data"]["omega"]
        ok = max(_rel(o, p) for o, p in zip(om, PAPER_OMEGA)) < 1e-3
        add(
            "ω1, ω2, ω3 [rad/s] (eq. 27)",
            ", ".join(f"{v:.6g}" for v in PAPER_OMEGA),
            ", ".join(f"{v:.6g}" for v in om),
            CALIBRATED if calib_vehicle and ok else (AGREES if ok else DIFFERS),
            "structure",
        )
    tr = sections.get("trim", {})
    if st.get("status") == "ok" and tr.get("status") == "ok" and tr["data"]["fpm"]["converged"]:
        # physical deflections Phi . eta at our own trim: independent of each mode's sign and
        # scale, so they compare directly with the paper's (docs/contract.md §5)
        eta_own = np.asarray(tr["data"]["fpm"]["eta"])
        dt = [math.degrees(float(np.dot(st["data"][k], eta_own))) for k in ("Phi1", "Phi2")]
        ok = all(_rel(o, p) < tol for o, p in zip(dt, PAPER_DELTA_TAU_DEG))
        add(
            "Δτ1, Δτ2 [deg] at each model's own trim (§3.1)",
            ", ".join(f"{v:+.5g}" for v in PAPER_DELTA_TAU_DEG),
            ", ".join(f"{v:+.3g}" for v in dt)
            + " (" + ", ".join(
                ("same sign, " if np.sign(o) == np.sign(p) else "opposite sign, ")
                + f"|paper/ours| = {abs(p / o):.3g}" for o, p in zip(dt, PAPER_DELTA_TAU_DEG))
            + ")",
            AGREES if ok else DIFFERS,
            "structure",
        )
    if tr.get("status") == "ok":
        fpm = tr["data"]["fpm"]
        vals = (fpm["alpha_deg"], fpm["delta_e_deg"], fpm["phi"])
        want = (TABLE7["alpha_deg"], TABLE7["delta_e_deg"], TABLE7["phi"])
        ok = fpm["converged"] and all(_rel(o, p) < tol for o, p in zip(vals, want))
        calib = any(r["note"].startswith("calibrated") for r in tr["rows"][:3])
        add(
            "Table 7 trim α [deg], δe [deg], φ",
            f"{want[0]}, {want[1]}, {want[2]}",
            (
                f"{vals[0]:.4f}, {vals[1]:.4f}, {vals[2]:.5f}"
                if fpm["converged"]
                else "not converged"
            ),
            CALIBRATED if ok and calib else (AGREES if ok else DIFFERS),
            "trim",
        )
        from ..structure import eta_to_paper

        eta = np.asarray(eta_to_paper(np.asarray(fpm["eta"]))).tolist()
        ok = fpm["converged"] and all(_rel(o, p) < tol for o, p in zip(eta, TABLE7["eta"]))
        add(
            "Table 7 trim η1, η2, η3 in the paper's normalisation (converted: hypothesis, "
            "docs/structure.md)",
            ", ".join(f"{v:+.5g}" for v in TABLE7["eta"]),
            ", ".join(f"{v:+.3g}" for v in eta),
            AGREES if ok else DIFFERS,
            "trim",
        )
    ae = sections.get("aero", {})
    if ae.get("status") == "ok":
        d = ae["data"]
        ok = (
            d["viscous_drag_share"] > 0.3
            and max(d["flexible_lift_change"], d["flexible_drag_change"]) < 0.05
        )
        add(
            "Figures 4-5: viscous drag large, flexible effects small (ours: > 30 %, < 5 %)",
            "large / small",
            f"{d['viscous_drag_share']:.0%} of drag / lift {d['flexible_lift_change']:.1%}, "
            f"drag {d['flexible_drag_change']:.1%}",
            AGREES if ok else DIFFERS,
            "aero",
        )
        f6 = d["figure6_summary"]
        add(
            "Figure 6: thrust falls as Δτ1 grows",
            "falls",
            "falls"
            if f6["paper_trend_holds"]
            else f"peaks at Δτ1 = {f6['peak_dtau1_deg']:+.2f}°, falls only above it",
            AGREES if f6["paper_trend_holds"] else DIFFERS,
            "aero",
        )
    sb = sections.get("stability", {})
    if sb.get("status") == "ok":
        by = {
            r["quantity"].split(": ", 1)[1]: r
            for r in sb.get("rows", [])
            if r["quantity"].startswith("FPM: ")
        }
        for key, claim in (
            ("short period unstable", "§4: short period unstable"),
            ("long-period mode unstable", "§4: long-period mode unstable"),
            (
                "three stable lightly damped flexible pairs",
                "§4: three stable, lightly damped flexible pairs",
            ),
            ("right-half-plane zero δe → V", "§4, Figure 9: right-half-plane zero δe → V"),
        ):
            r = by.get(key)
            if r is None:
                continue
            note = r["note"]
            if key.startswith("right"):
                zs = [z for z in sb["data"]["fpm"]["zeros_delta_e_to_V"] if z[0] > 0]
                note = ", ".join(f"{complex(*z).real:+.3g}" for z in zs) or "none"
            elif key.startswith("three"):
                note = "ζ = " + ", ".join(
                    f"{m['damping']:.3g}"
                    for m in sb["data"]["fpm"]["modes"]
                    if m["name"].startswith("flex")
                )
            else:
                note = note.replace("eigenvalues ", "").replace(" [1/s]", "")
            add(
                claim,
                r["paper"],
                f"{r['jaxhsv']} ({note})",
                AGREES if r["jaxhsv"] == r["paper"] else DIFFERS,
                "stability",
            )
    return rows


def _parker_line(sections):
    pk = sections.get("parker", {})
    if pk.get("status") != "ok":
        return "Parker's COM (independent check of the trim and linear-analysis code): failed."
    worst = max(_rel(r["jaxhsv"], r["paper"]) for r in pk["rows"])
    return (
        f"Independent check of the trim and linear-analysis code: Parker's published rigid "
        f"COM, trimmed and linearised by jaxhsv, matches its published trim, short-period "
        f"poles and δe → γ zero within {100 * worst:.2g} % (largest of {len(pk['rows'])} "
        "numbers; section below)."
    )


def reproduce(out_dir="out", *, quick=False, vehicle="calibrated", progress=True, sets=None):
    """Run every step and write the report. Returns the results dict (also in results.json).

    ``vehicle``: 'calibrated', 'literature' or a vehicle file; ``sets``: parameter changes on
    top (``["NAME=VALUE", ...]`` or a dict, docs/vehicle.md). Only the unchanged calibrated
    vehicle marks numbers as calibrated.
    """
    from .. import __version__
    from ..cli._common import atomic_write_text
    from ..vehicle import load_vehicle

    veh = load_vehicle(vehicle, sets=sets)  # a bad spec or parameter fails before any step
    if sets:
        items = sets.items() if isinstance(sets, dict) else [s.split("=", 1) for s in sets]
        vehicle = " ".join([str(vehicle)] + [f"--set {k}={v}" for k, v in items])
    out_dir = os.path.abspath(out_dir)
    ctx = _Ctx(out_dir, quick, vehicle, veh)
    sections = {}
    t_all = time.perf_counter()
    fns = dict(STEPS)
    for i, name in enumerate(RUN_ORDER, 1):
        fn = fns[name]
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

    sections = {name: sections[name] for name, _ in STEPS}  # report order
    rep = Report("jaxhsv: the paper reproduced")
    rep.text(
        f"jaxhsv {__version__}, generated {datetime.datetime.now().isoformat(timespec='seconds')}"
        f" ({'quick' if quick else 'full'} run, {time.perf_counter() - t_all:.0f} s). Paper: "
        "*Modeling and Analysis of an Air-Breathing Flexible Hypersonic Vehicle*. Each section "
        "table reads paper | jaxhsv | difference | note; *calibrated* means the number was "
        "fitted to the paper (it agrees by construction), *predicted* means it was not."
    )
    rep.contents()
    rep.heading("Summary")
    summary = _summary_rows(sections, vehicle)
    n_diff = sum(r["flag"] == DIFFERS for r in summary)
    rep.text(
        f"One row per result of the paper that this report checks, for the physics-based "
        f"model ({n_diff} of {len(summary)} differ). Flags: {AGREES} (predicted, within 5 % "
        f"or the claim holds), {DIFFERS} (predicted, does not), {CALIBRATED} (fitted to the "
        "paper). The sections below give every number."
    )
    rep.table(
        ["result (paper)", "paper", "jaxhsv", "flag", "section"],
        [[r["claim"], r["paper"], r["jaxhsv"], r["flag"], r["where"]] for r in summary],
    )
    rep.text(_parker_line(sections))
    for name, sec in sections.items():
        rep.heading(sec.get("title", name))
        if sec["status"] != "ok":
            rep.text(f"**This section failed**: {sec['error']}")
            continue
        if sec.get("text"):
            rep.text(sec["text"])
        for blk in sec.get("blocks", []):
            if blk[0] == "h3":
                rep.heading(blk[1], level=3)
            elif blk[0] == "text":
                rep.text(blk[1])
            else:
                rep.table(blk[1], blk[2])
        if sec.get("rows"):
            rep.compare(sec["rows"])
        if sec.get("table"):
            rep.table(*sec["table"])
        for fig in sec.get("figures", []):
            rep.figure(fig[0], fig[1], out_dir, alt=fig[2] if len(fig) > 2 else None)

    results = {
        "version": __version__,
        "quick": quick,
        "vehicle": vehicle,
        "created": datetime.datetime.now().isoformat(timespec="seconds"),
        "summary": summary,
        "sections": {
            k: {kk: vv for kk, vv in v.items() if kk not in ("traceback",)}
            | ({"figures": [os.path.relpath(f[0], out_dir) for f in v.get("figures", [])]})
            for k, v in sections.items()
        },
        "ok": all(s["status"] == "ok" for s in sections.values()),
    }
    atomic_write_text(os.path.join(out_dir, "report.md"), rep.to_markdown())
    page = rep.to_html()
    atomic_write_text(os.path.join(out_dir, "report.html"), page)
    problems = html_problems(page, out_dir)
    results["html_problems"] = problems
    if problems and progress:
        print("report.html problems:\n  " + "\n  ".join(problems), file=sys.stderr)
    atomic_write_text(
        os.path.join(out_dir, "results.json"),
        json.dumps(_jsonable(results), indent=2, allow_nan=False),
    )
    return results


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.generic,)):
        return _jsonable(o.item())
    if hasattr(o, "shape"):
        return _jsonable(np.asarray(o).tolist())
    if isinstance(o, complex):  # the CLI's one form of a complex number (docs/cli.md)
        return [_jsonable(o.real), _jsonable(o.imag)]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o
