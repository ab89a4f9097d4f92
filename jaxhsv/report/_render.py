"""Rendering of the report's typed step results (`jaxhsv.report._results`) into sections:
text, comparison rows, tables and figures. Nothing here computes a number the summary or
results.json reads; the figures draw data the steps computed (the fit figures evaluate the
fitted and physics-based models on their plotting grids).
"""

from .. import paper as _paper
from ._markdown import fmt_range, fmt_roots
from ._results import Section


PAPER_OMEGA = _paper.OMEGA  # rad/s, eq. 27
PAPER_DELTA_TAU_DEG = _paper.DELTA_TAU_DEG  # deg, section 3.1 at the Table 7 eta
TABLE7 = dict(_paper.TABLE7)
PARKER = dict(_paper.PARKER)
FIT_MACH = (7.7, 9.0)  # ours: the database around the Table 7 condition (scripts/fit_com.py)
FIT_ALTITUDE = (80000.0, 90000.0)
ETA_UNIT = "(slug·ft)^½"  # mass normalisation per unit span (docs/structure.md)

#: Normalisations of the η check, as (key of `generalized_mass`, column label).
CONSISTENCY_NORMS = (
    ("mass", "mass-normalised, μ = 1"),
    ("paper-com", "common μ = 18.62 (shipped reading)"),
    ("nose", "φ(0) = ±1"),
    ("length", "∫φ² dξ = L"),
)


def render_vehicle(res, ctx):
    from ..plotting.vehicle import plot_vehicle

    path = plot_vehicle(res.vehicle, ctx.fig("vehicle.png"))
    text = (
        f"Vehicle used: **{res.name}**. "
        + (
            "The paper-calibrated vehicle is the literature vehicle (the paper's Figures 1–2 with "
            "the literature-quoted dimensions of docs/contract.md §4) with the "
            "beam calibrated to eq. 27 (scripts/calibrate_beam.py)"
            + (
                " and the unknown mass/CG/elevator/engine/wall parameters calibrated to the "
                "Table 7 trim (scripts/calibrate_trim.py)."
                if res.trim_calibration_file
                else "; no Table 7 trim calibration file was found, so the other parameters "
                "are the literature defaults."
            )
            if res.name == "calibrated"
            else "The literature vehicle: the literature-quoted dimensions of docs/contract.md §4 "
            "and the documented choices of docs/model.md, uncalibrated."
            if res.name == "literature"
            else "A user vehicle (a vehicle file and/or --set changes, docs/vehicle.md): no "
            "number of it is marked calibrated."
        )
        + _mass_sentence(res)
        + " Numbers marked *calibrated* agree by construction; all others are predictions."
    )
    return Section(
        title="Vehicle",
        text=text,
        figures=[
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
    )


def _mass_sentence(res) -> str:
    """The vehicle's one mass, in words (docs/vehicle.md "Mass")."""
    om = ", ".join(f"{w:.4f}" for w in res.omega.tolist())
    return (f" Mass m = {float(res.vehicle.m):.2f} slug/ft, the rigid body's and the structure's "
            f"(the beam distributes it; its stiffness level EI0 = "
            f"{float(res.vehicle.beam.ei):.5g} lbf·ft²/ft gives ω = {om} rad/s at that mass).")


def _signs(s):
    return "(" + ", ".join("+" if v > 0 else "−" for v in s) + ")"


def consistency_text(c):
    """The η check in words, every number read from the `EtaConsistency` result."""
    lo, hi = c.ratio_bounds
    t = [abs(v) for v in c.terms]
    return (
        "**Are the paper's Δτ consistent with its own η?** The paper (§2.1) says its modes are "
        "those of a uniform free–free beam. Any mode normalisation common to the three modes "
        "(mass normalisation, a common generalised mass μ, φ(0) = ±1, ∫φ² dξ = L: on the "
        "uniform beam all four are one scale factor) multiplies Δτ1 and Δτ2 alike, and a mode's "
        "sign is a convention, so the uniform beam's slopes (φ′(0) and φ′(L), eq. 28) times "
        "the paper's Table 7 η (−0.15266, −0.013716, −0.0019934) can give only the ratios in "
        "the table below. The beam's end slopes have equal size with alternating signs "
        "(φ′(L) = −φ′(0), +φ′(0), −φ′(0) for modes 1, 2, 3), so Δτ1 ∝ t1 + t2 + t3 and "
        "Δτ2 ∝ −t1 + t2 − t3 with the mode terms t_i = s_i φ_i′(0)η_i (mass-normalised: "
        f"|t_i| = {t[0]:.3g}, {t[1]:.3g}, {t[2]:.3g} rad). Mode 1 dominates, so |Δτ2/Δτ1| lies "
        f"between (|t1| − |t2| − |t3|)/(|t1| + |t2| − |t3|) = {lo:.2f} and its inverse "
        f"{hi:.2f}, whatever the signs and the common scale, against the "
        f"**{c.paper_ratio:.3f}** the paper prints "
        f"({PAPER_DELTA_TAU_DEG[0]:+.4f}°, {PAPER_DELTA_TAU_DEG[1]:+.4f}°). "
        "The calibrated vehicle's eq. 27 beam gives the same range (last column). So the "
        "paper's Δτ are inconsistent with its own η and frequencies: no normalisation of its "
        "beam's modes gives both, and the mismatch is the paper's, not the model's (the "
        "reachable set of a re-fitted beam is in the flexible-coupling section)."
    )


def consistency_table(c):
    header = ["mode signs s (paper's mode i = s_i √μ φ_i)"]
    header += [f"Δτ1, Δτ2 [deg], {label}" for _, label in CONSISTENCY_NORMS]
    header += ["size of Δτ2/Δτ1, uniform beam (every μ)", "size of Δτ2/Δτ1, this vehicle's beam"]
    rows = []
    for r in c.rows:
        ratios = [r.ratio[k] for k, _ in CONSISTENCY_NORMS]
        lo, hi = min(ratios), max(ratios)
        rows.append(
            [f"{_signs(r.signs)} or {_signs([-v for v in r.signs])}"]
            + [
                f"{r.delta_tau_deg[k][0]:+.4f}, {r.delta_tau_deg[k][1]:+.4f}"
                for k, _ in CONSISTENCY_NORMS
            ]
            + [f"{lo:.3f}" if f"{lo:.3f}" == f"{hi:.3f}" else f"{lo:.3f}–{hi:.3f}",
               f"{r.ratio_vehicle_beam:.3f}"]
        )
    rows.append(
        ["the paper (§3.1)"]
        + [f"{PAPER_DELTA_TAU_DEG[0]:+.4f}, {PAPER_DELTA_TAU_DEG[1]:+.4f}"]
        + ["—"] * (len(CONSISTENCY_NORMS) - 1)
        + [f"{c.paper_ratio:.3f}", "—"]
    )
    return header, rows


def render_structure(res, ctx):
    from ..plotting.modes import plot_mode_shapes

    rows = [
        {
            "quantity": f"ω{i + 1} [rad/s] (eq. 27)",
            "paper": PAPER_OMEGA[i],
            "jaxhsv": float(res.omega[i]),
            "note": "calibrated" if res.calibrated else "predicted",
        }
        for i in range(3)
    ]
    path = plot_mode_shapes(res.modes, ctx.fig("figure3_modes.png"))
    return Section(
        title="Flexible structure: eq. 27 frequencies, section 3.1 deflections, Figure 3",
        text=consistency_text(res.consistency),
        rows=rows,
        table=consistency_table(res.consistency),
        figures=[
            (
                path,
                "Figure 3 equivalent: the first three elastic mode shapes φi(ξ), "
                "mass-normalised with the mass per unit length and unit span, so φi is in "
                f"(slug/ft)^−½, ηi in {ETA_UNIT} and the deflection w = Σ φi ηi in ft "
                "(positive down).",
                "Figure 3 equivalent: mode shapes",
            )
        ],
    )


def render_aero(res, ctx):
    from ..plotting import aero

    paths45, _ = aero.plot_figure4_5(res.vehicle, ctx.fig_dir, data=res.figure4_5)
    path6, _ = aero.plot_figure6(
        res.vehicle,
        ctx.fig_dir,
        trim_point=res.figure6_trim_point,
        paper_dtau1_deg=PAPER_DELTA_TAU_DEG[0],
        data=res.figure6,
    )
    f6, neg_d = res.figure6_summary, res.negative_inviscid_drag
    trend = (
        f"peak at Δτ1 = {f6['peak_dtau1_deg']:+.2f}°, falls above it"
        if not f6["paper_trend_holds"]
        else "falls as Δτ1 grows"
    )
    rows = [
        {
            "quantity": f"viscous share of drag at α = {res.alpha_deg:.2f}°",
            "paper": "large",
            "jaxhsv": f"{res.viscous_drag_share:.0%}",
            "note": "Figure 5: 'viscous drag is large'",
        },
        {
            "quantity": "flexible effect on lift / drag (Table 7 η, Table 1 η̇ maxima)",
            "paper": "small",
            "jaxhsv": f"{res.flexible_lift_change:.1%} / {res.flexible_drag_change:.1%}",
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
    return Section(
        title="Aerodynamics and thrust: Figures 4, 5, 6",
        rows=rows,
        figures=[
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
    )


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


def _fit_blocks(res):
    """Fit-quality and coefficient tables (from `jaxhsv.fitting.compare`) as report blocks."""

    def num(x, nd=6):
        return "—" if x is None else f"{x:.{nd}g}"

    blocks = [("h3", "Fit quality (coefficients, dimensionless)")]
    qrows = []
    for f, q in res.quality.items():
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
    for f, crow in res.coefficients.items():
        sa = res.sign_agreement.get(f)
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


def render_fit(res, ctx):
    import os

    from ..plotting.fits import plot_fits

    res.coefficients_set.save(os.path.join(ctx.out_dir, "fitted_coefficients.json"))
    rows = []
    for force, q in res.quality.items():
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
    paths = plot_fits(res.model, res.coefficients_set, ctx.fig_dir, prefix="figure",
                      mach=FIT_MACH, database=res.database)
    captions = (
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
            "Fit quality of every coefficient: curve fit against the physics-based model at "
            "each valid database sample (training and held-out together; y = x is a perfect "
            "fit). Worst held-out fit relative to the paper's fitting error: "
            f"{_worst_fit(res.quality)}.",
            "Parity plots of the seven fitted coefficients",
        ),
    )
    return Section(
        title="Control-oriented model: Tables 2-6 refitted from the physics-based model",
        text=(
            f"Database: {res.n_samples} samples of the physics-based model over the Table 1 "
            f"ranges with Mach {fmt_range(*FIT_MACH)} and altitude "
            f"{fmt_range(*FIT_ALTITUDE, 'ft')} ({res.n_invalid} invalid "
            "samples excluded). Eq. 30 term sets fitted by optax least squares, cross-checked "
            "against the exact solve; 20 % of the samples held out. Sign agreement with the "
            f"paper's coefficients: {res.sign_agreement.get('overall', float('nan')):.0%}."
        ),
        blocks=_fit_blocks(res),
        rows=rows,
        figures=[(p, c, a) for p, (c, a) in zip(paths, captions)],
    )


def _trim_rows(name, tr, note, eta_note=None):
    """Comparison rows of one `TrimRecord`; an unconverged trim says so once per row, the
    message itself goes once into the section text, not into every row."""
    eta_note = note if eta_note is None else eta_note
    rows = [
        {
            "quantity": f"{name}: α [deg]",
            "paper": TABLE7["alpha_deg"],
            "jaxhsv": tr.alpha_deg,
            "note": note,
        },
        {
            "quantity": f"{name}: δe [deg]",
            "paper": TABLE7["delta_e_deg"],
            "jaxhsv": tr.delta_e_deg,
            "note": note,
        },
        {"quantity": f"{name}: φ", "paper": TABLE7["phi"], "jaxhsv": tr.phi, "note": note},
    ]
    for i in range(min(3, tr.eta.shape[-1])):
        rows.append(
            {
                "quantity": f"{name}: η{i + 1} [{ETA_UNIT}]",
                "paper": TABLE7["eta"][i],
                "jaxhsv": float(tr.eta[i]),
                "note": eta_note,
            }
        )
    if not tr.converged:
        for r in rows:
            r["note"] = "not converged (message above)"
    return rows


def render_trim(res, ctx):
    rows = _trim_rows(
        "FPM",
        res.fpm,
        "calibrated (scripts/calibrate_trim.py)" if res.fpm_calibrated else "predicted",
        eta_note="predicted (eta is not reached by the calibration; docs/analysis.md)",
    )
    if res.fitted_com is not None:
        rows += _trim_rows("fitted COM", res.fitted_com, "predicted (fit of the FPM)")
    rows += _trim_rows(
        "paper COM (Tables 2-6 as printed)", res.paper_com, "paper's own coefficients"
    )
    text = (
        "The paper's printed coefficient set (Tables 2-6) is not self-consistent "
        "(docs/contract.md §9). "
    )
    failed = [
        (n, t)
        for n, t in (
            ("physics-based model", res.fpm),
            ("fitted COM", res.fitted_com),
            ("paper COM", res.paper_com),
        )
        if t is not None and not t.converged
    ]
    for n, t in failed:
        text += f"\n\n**{n} trim not converged** (its rows say so): {t.message}"
    if not failed:
        text += "Every trim below converged."
    return Section(title="Table 7: trim at Mach 8, 85,000 ft", text=text, rows=rows)


def _eig(m):
    return f"eigenvalues {fmt_roots(m.eigenvalues)} [1/s]" if m else ""


def render_stability(res, ctx):
    from ..plotting.linear import plot_pole_zero

    rows, figs = [], []
    for key, lin in res.linear.items():
        label = lin.label
        path = plot_pole_zero(
            lin.ss,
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
        sp, ph, flex = lin.mode("short_period"), lin.mode("phugoid"), lin.flex_modes
        zs = [complex(z) for z in lin.zeros_delta_e_to_V if abs(complex(z)) < 1e3]
        rows += [
            {
                "quantity": f"{label}: short period unstable",
                "paper": "yes",
                "jaxhsv": "yes" if sp and not sp.stable else "no",
                "note": _eig(sp),
            },
            {
                "quantity": f"{label}: long-period mode unstable",
                "paper": "yes",
                "jaxhsv": "yes" if ph and not ph.stable else "no",
                "note": _eig(ph),
            },
            {
                "quantity": f"{label}: three stable lightly damped flexible pairs",
                "paper": "yes",
                "jaxhsv": "yes" if all(f and f.stable for f in flex) else "no",
                "note": "; ".join(
                    f"flexible {i}: {f.frequency:.4g} rad/s, ζ = {f.damping:.3g}"
                    for i, f in enumerate(flex, 1)
                    if f
                ),
            },
            {
                "quantity": f"{label}: right-half-plane zero δe → V",
                "paper": "yes",
                "jaxhsv": "yes" if lin.rhp_zero else "no",
                "note": "zeros " + fmt_roots(sorted(zs, key=abs)) + " [1/s]",
            },
        ]
    return Section(
        title="Section 4: stability, Figure 9 pole-zero map",
        text="Linearisation by jax.jacfwd at the trim; A and B cross-checked by central "
        "differences (largest relative difference: "
        + ", ".join(f"{lin.label} {lin.fd_max_rel_diff:.2g}" for lin in res.linear.values())
        + ").",
        rows=rows,
        figures=figs,
    )


def _parker_rows(res):
    """(quantity, Parker's value, ours, note) of every number the Parker check compares."""
    return [
        ("Parker COM trim α [deg]", PARKER["alpha_deg"], res.trim.alpha_deg,
         "Parker et al. 2007 [parker]"),
        ("Parker COM trim δe [deg]", PARKER["delta_e_deg"], res.trim.delta_e_deg, ""),
        ("Parker COM trim φ", PARKER["phi"], res.trim.phi, ""),
        ("short-period pole (unstable) [1/s]", PARKER["sp_poles"][0], res.sp_unstable,
         "approximate published value"),
        ("short-period pole (stable) [1/s]", PARKER["sp_poles"][1], res.sp_stable,
         "approximate published value"),
        ("RHP zero δe → γ [1/s]", PARKER["gamma_zero"], res.rhp_zero_gamma,
         "approximate published value"),
    ]


def render_parker(res, ctx):
    return Section(
        title="Independent validation: Parker's rigid COM",
        text="Parker's control-oriented model is fully published, so trimming and linearising "
        "it checks the trim and linear-analysis code independently of the physics-based model.",
        rows=[
            {"quantity": q, "paper": p, "jaxhsv": o, "note": n}
            for q, p, o, n in _parker_rows(res)
        ],
    )


def render_misprints(res, ctx):
    return Section(
        title="The paper's misprints and what jaxhsv does instead",
        table=(["where", "paper prints", "jaxhsv"], [list(r) for r in res.misprints]),
    )


def deflection_line(structure, flex):
    """The summary's plain statement of the deflection finding (None when neither result is
    available). ``structure``: `StructureResult` or None; ``flex``: `FlexResult` or None."""
    parts = []
    d = getattr(flex, "deflections", None)
    if d is not None and d.best_plausible is not None:
        reach = (
            "No plausible calibrated beam reaches the paper's Δτ1: with eq. 27 held and the "
            f"beam's mass and stiffness within plausible bounds (max/min ≤ {d.plausible_R:g}, at "
            f"most {100 * d.plausible_P:g} % of the mass concentrated) |Δτ1| ≤ "
            f"{abs(d.best_plausible_dtau1_deg):.2f}° at trim"
        )
        if d.ei_scan_peak is not None:
            reach += (
                "; with eq. 27 given up and the loads free to move with the deflection (the "
                "shipped beam softened) at most "
                f"{abs(d.ei_scan_peak['static_dtau_deg'][0]):.2f}°"
            )
        parts.append(reach + " (the reachable set: flexible-coupling section).")
    if structure is not None:
        c = structure.consistency
        lo, hi = c.ratio_range
        parts.append(
            "with the mode slopes of the uniform free–free beam the paper says it uses, the "
            f"paper's own Table 7 η give |Δτ2/Δτ1| between {lo:.2f} and {hi:.2f} for every "
            "choice of mode signs and under any common normalisation, against the "
            f"{c.paper_ratio:.3f} it prints (the computation: structure section)"
        )
    if not parts:
        return None
    return (
        "**The paper's deflections at trim (§3.1: "
        f"Δτ1 = {PAPER_DELTA_TAU_DEG[0]:+.4f}°, Δτ2 = {PAPER_DELTA_TAU_DEG[1]:+.4f}°) are "
        "inconsistent with its own η and frequencies; the mismatch is the paper's, not a model "
        "error.** " + " And ".join(parts) + "."
    )


def parker_line(parker):
    """The summary's line on Parker's COM (``parker``: `ParkerResult` or None)."""
    if parker is None:
        return "Parker's COM (independent check of the trim and linear-analysis code): failed."
    rows = _parker_rows(parker)
    worst = max(rel_diff(ours, paper) for _, paper, ours, _ in rows)
    return (
        f"Independent check of the trim and linear-analysis code: Parker's published rigid "
        f"COM, trimmed and linearised by jaxhsv, matches its published trim, short-period "
        f"poles and δe → γ zero within {100 * worst:.2g} % (largest of {len(rows)} "
        "numbers; section below)."
    )


def rel_diff(a, b):
    """|a − b|/|b| (|a − b| where b = 0); inf when either is not a number."""
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return float("inf")
    return abs(a - b) / abs(b) if b else abs(a - b)

