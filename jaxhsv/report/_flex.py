"""Report step for the flexible coupling: can the beam give the paper's
deflections (the reachable set), is the long-period mode unstable and what moves it, and Figure 6
explained from the engine chain.

The expensive parts are computed by scripts and shipped as small JSON files, which this step only
reads (so ``--quick`` stays fast and the report never recalibrates):

- ``jaxhsv/structure/deflection_study.json`` from ``scripts/calibrate_deflections.py``;
- ``jaxhsv/report/_flex_data/figure6_physics.json`` from ``scripts/explain_figure6.py``;
- ``jaxhsv/report/_flex_data/eigen_sensitivity.json`` from ``scripts/eigen_sensitivity.py``.

The long-period mode's stability is recomputed here from the report's own FPM trim (the stability
step has compiled the linearisation already, so this costs one more call).

`step_flex` returns a `FlexResult` (`DeflectionResult`, `LongPeriodResult`, `Figure6Result`);
`render_flex` and the ``*_blocks`` functions turn those into the section's blocks and rows.
"""

import dataclasses
import json
import math
import os

import numpy as np

from .. import paper as _paper
from ._results import Section


_HERE = os.path.dirname(os.path.abspath(__file__))
DATA_DIR = os.path.join(_HERE, "_flex_data")
DEFLECTION_STUDY = os.path.join(os.path.dirname(_HERE), "structure", "deflection_study.json")
FIGURE6_PHYSICS = os.path.join(DATA_DIR, "figure6_physics.json")
EIGEN_SENSITIVITY = os.path.join(DATA_DIR, "eigen_sensitivity.json")


def _load(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def _missing(path, script):
    return (
        f"`{os.path.relpath(path, os.path.dirname(os.path.dirname(_HERE)))}` is missing: "
        f"run `{script}` to produce it."
    )


# --------------------------------------------------------------------------------------------
# the reachable set of the deflections (docs/structure.md)


#: The plausible corner of the study's bounds (docs/structure.md): max/min of m and EI <= R,
#: at most P of the mass concentrated.
PLAUSIBLE_R, PLAUSIBLE_P = 10, 0.7


@dataclasses.dataclass(frozen=True)
class DeflectionResult:
    """The reachable set of Δτ at trim (`scripts/calibrate_deflections.py`, docs/structure.md).

    The case records are the study file's own (Δτ in deg, bounds, beam ratios, trims).
    """

    study: dict | None  #: the shipped study file (None: missing)
    best_plausible: dict | None  #: most negative static Δτ1 with R <= 10, P <= 0.7
    best_any: dict | None  #: most negative static Δτ1 of every case
    ei_scan_peak: dict | None  #: eq. 27 dropped, EI scaled: the scan's most negative Δτ1
    best_trim_kept: dict | None  #: most negative Δτ1 with Table 7's trim kept, inside bounds
    plausible_R: float = PLAUSIBLE_R
    plausible_P: float = PLAUSIBLE_P

    @property
    def best_plausible_dtau1_deg(self):
        """Most negative Δτ1 a plausible beam gives at trim [deg] (None: no study)."""
        return None if self.best_plausible is None else self.best_plausible["static_dtau_deg"][0]

    def data(self):
        if self.study is None:
            return {}
        return {
            "best_plausible": self.best_plausible,
            "best_any": self.best_any,
            "required": self.study["required"],
            "shipped": self.study["shipped"],
            "trim_kept": self.study.get("trim_kept") or None,
        }


def deflection_study(study) -> DeflectionResult:
    """The study file's findings (``study``: the loaded file, or None when missing)."""
    if study is None:
        return DeflectionResult(None, None, None, None, None)
    cases = list(study["cases"].values())
    best = min(cases, key=lambda c: c["static_dtau_deg"][0]) if cases else None
    plaus = [c for c in cases if c["R"] <= PLAUSIBLE_R and c["P"] <= PLAUSIBLE_P]
    best_pl = min(plaus, key=lambda c: c["static_dtau_deg"][0]) if plaus else None
    scan = study["required"].get("ei_scan", [])
    peak = min(scan, key=lambda r: r["static_dtau_deg"][0]) if scan else None
    kept = study.get("trim_kept") or {}
    ok = [j for k, j in kept.items() if k != "shipped" and j["inside_calibrate_trim_bounds"]]
    bk = min(ok, key=lambda j: j["delta_tau_deg"][0]) if ok else None
    return DeflectionResult(study, best_pl, best, peak, bk)


def deflection_blocks(res):
    """Blocks (h3/text/table) and comparison rows of a `DeflectionResult`."""
    study = res.study
    if study is None:
        return [("text", _missing(DEFLECTION_STUDY, "scripts/calibrate_deflections.py"))], []
    p1, p2 = _paper.DELTA_TAU_DEG
    rq = study["required"]
    cases = list(study["cases"].values())
    best, best_pl = res.best_any, res.best_plausible
    rows = []
    header = [
        "bound R (max/min m, EI)",
        "point-mass share ≤ P",
        "objective",
        "Δτ1 [deg]",
        "Δτ2 [deg]",
        "m max/min",
        "EI max/min",
        "point masses [slug/ft] at [ft]",
        "full trim: Δτ1, Δτ2 [deg]; α, δe, φ vs Table 7",
    ]
    table = []
    for c in sorted(cases, key=lambda c: (c["R"], c["P"], c["objective"])):
        tr = c.get("trim")
        pm = ", ".join(
            f"{m:.0f}@{x:.0f}"
            for m, x in zip(c["point_masses_slug_per_ft"], c["point_positions_ft"])
            if m > 0.5
        )
        table.append(
            [
                f"{c['R']:g}",
                f"{c['P']:g}",
                {"max_dtau1": "most negative Δτ1", "fit_both": "fit both"}.get(
                    c["objective"], c["objective"]
                ),
                f"{c['static_dtau_deg'][0]:+.4f}",
                f"{c['static_dtau_deg'][1]:+.4f}",
                f"{c['mass_max_over_min']:.2f}",
                f"{c['ei_max_over_min']:.2f}",
                pm or "none",
                (
                    f"{tr['delta_tau_deg'][0]:+.4f}, {tr['delta_tau_deg'][1]:+.4f}; "
                    + ", ".join(f"{e:+.1%}" for e in tr["rel_err_vs_table7"])
                )
                if tr
                else ("did not converge" if c.get("trim_converged") is False else "—"),
            ]
        )
    if best_pl is not None:
        rows.append(
            {
                "quantity": "largest |Δτ1| at the calibrated trim's α, δe, φ, ω of eq. 27 held, "
                "plausible beams (R ≤ 10, "
                "P ≤ 0.7) [deg]",
                "paper": p1,
                "jaxhsv": best_pl["static_dtau_deg"][0],
                "note": f"reachable set: {abs(p1 / best_pl['static_dtau_deg'][0]):.0f}× short "
                f"(R = {best_pl['R']:g}, P = {best_pl['P']:g}); the target is out of reach",
            }
        )
    if best is not None and best is not best_pl:
        rows.append(
            {
                "quantity": "largest |Δτ1| with the implausible corner included (R = 30, P = 0.9) "
                "[deg]",
                "paper": p1,
                "jaxhsv": best["static_dtau_deg"][0],
                "note": f"still {abs(p1 / best['static_dtau_deg'][0]):.0f}× short",
            }
        )
    rows.append(
        {
            "quantity": "EI scale that would give the paper's Δτ1 (shipped shapes, fixed loads)",
            "paper": None,
            "jaxhsv": rq["ei_scale_for_paper_dtau1_fixed_loads"],
            "note": f"ω1 would be {rq['omega_for_paper_dtau1_rad_s'][0]:.2f} rad/s instead of "
            f"{_paper.OMEGA[0]} (eq. 27 violated); equivalently generalised forces "
            f"{rq['generalised_force_factor_for_paper_dtau1']:.0f}× larger. Δτ2 alone needs "
            f"{rq['generalised_force_factor_for_paper_dtau2']:.1f}×, so one factor cannot "
            "give both",
        }
    )
    m_tot = study.get("provenance", {}).get("m_total_slug_per_ft", float("nan"))
    text = (
        "**Can the beam give the paper's deflections at trim?** "
        "(`scripts/calibrate_deflections.py`; docs/structure.md.) With the eq. 27 frequencies "
        "held to < 1e-9, the beam (log-Legendre degree 1–4 mass and stiffness, three point masses "
        "in documented bays: forebody payload 5–45 ft, fuel 30–70 ft, engine 47–67 ft; total "
        f"mass {m_tot:.2f} slug/ft = the vehicle's) was optimised for the most negative Δτ1 and "
        "for a least-squares fit of both targets, under bounds R on max/min of m(ξ) and EI(ξ) and "
        "P on the concentrated share of the mass. Δτ is the static aeroelastic solution "
        "ω²η = N(η) at the calibrated trim's α, δe, φ (the full model's loads, which move with "
        "Δτ); each optimum was then re-trimmed with all six unknowns. "
        f"The shipped beam gives Δτ1 = {rq['shipped_beam_static_dtau_deg'][0]:+.4f}°, Δτ2 = "
        f"{rq['shipped_beam_static_dtau_deg'][1]:+.4f}° (paper {p1:+.4f}°, {p2:+.4f}°)."
    )
    blocks = [
        ("h3", "The deflections at trim (paper §3.1): the reachable set"),
        ("text", text),
        ("table", header, table),
    ]
    peak = res.ei_scan_peak
    why = (
        "Why it cannot reach: in mean axes the elastic deflection is the flexibility of the modes "
        "times the part of the load that the mass distribution does not balance "
        "(η_i = N_i/ω_i²). At a 1 g trim the net load is the weight, so deflections are of order "
        f"g/ω1² = {32.174 / _paper.OMEGA[0] ** 2:.3f} ft, whatever the distributions; the paper's "
        f"Δτ1 = {p1}° over a 47 ft forebody is a ~1 ft nose deflection, more than ten times that. "
        "|Δτ1| grows with the bound R roughly in proportion (the optimiser puts mass at both ends "
        "and softens the forebody); the concentrated mass does not help beyond R (with P > 0 the "
        "best beams carry a nose 'payload' of ~30 % of the vehicle at ξ ≈ 9 ft, where the body "
        "is under 2 ft deep, already implausible). A Δτ1 of −2.4° would also move the trim: the "
        "forebody's lift depends on α + Δτ1, so Δτ1 can change by only ~0.006° before α moves by "
        "1 % unless the other calibrated parameters are refitted (the last columns)."
    )
    if peak is not None:
        why += (
            f" Even with eq. 27 dropped (EI scaled down at fixed mass, the shipped shapes, the "
            f"same nonlinear static solve) |Δτ1| peaks at {peak['static_dtau_deg'][0]:+.2f}° "
            f"(EI × {peak['ei_scale']:g}, ω1 = {peak['omega1']:.1f} rad/s) while Δτ2 grows to "
            f"{peak['static_dtau_deg'][1]:+.1f}°: the loads move with the deflection and the "
            f"paper's pair (ratio Δτ1/Δτ2 = {p1 / p2:.2f}) is not on that path. No calibrated "
            "beam is shipped: the default vehicle keeps the frequency-only beam."
        )
    blocks.append(("text", why))
    kept = study.get("trim_kept") or {}
    if kept:
        kh = [
            "beam",
            "Δτ1, Δτ2 [deg] with Table 7's α, δe, φ kept exactly",
            "c_e [ft]",
            "x_cg [ft]",
            "η_c",
            "inside calibrate_trim bounds",
            "η_paper (B)",
        ]
        kt = []
        for key, j in kept.items():
            p_ = j["parameters"]
            kt.append(
                [
                    key.replace("max_dtau1", "most negative Δτ1").replace("_", " "),
                    f"{j['delta_tau_deg'][0]:+.4f}, {j['delta_tau_deg'][1]:+.4f}",
                    f"{p_['c_e']:.3f}",
                    f"{p_['x_cg']:.3f}",
                    f"{p_['eta_c']:.4f}",
                    "yes" if j["inside_calibrate_trim_bounds"] else "no",
                    ", ".join(f"{e:+.4f}" for e in j["eta_paper_B"]),
                ]
            )
        blocks += [
            (
                "text",
                "**With the trim kept.** For the beams below, Table 7's α, δe, φ are held "
                "exactly and the trim equations are solved instead for η and three of the "
                "trim-calibrated parameters (elevator chord c_e, CG x_cg, combustion "
                "efficiency η_c; Newton with the AD Jacobian). 'shipped' is the check: it "
                "returns the calibrated vehicle's own values.",
            ),
            ("table", kh, kt),
        ]
        bk = res.best_trim_kept
        if bk is not None:
            rows.append(
                {
                    "quantity": "largest |Δτ1| with Table 7's α, δe, φ kept (c_e, x_cg, η_c re-fitted "
                    "inside their bounds) [deg]",
                    "paper": p1,
                    "jaxhsv": bk["delta_tau_deg"][0],
                    "note": f"{abs(p1 / bk['delta_tau_deg'][0]):.0f}× short; Δτ2 there "
                    f"{bk['delta_tau_deg'][1]:+.4f}° (paper {p2:+.4f}°)",
                }
            )
    return blocks, rows


# --------------------------------------------------------------------------------------------
# the long-period mode


@dataclasses.dataclass(frozen=True)
class LongPeriodResult:
    """The FPM's long-period (phugoid) mode at its trim and what moves it."""

    vehicle_name: str
    eigenvalue: complex | None  #: λ with Im λ >= 0 [1/s] (None: no FPM trim, no study)
    where: str  #: where λ comes from (this run's trim, or the shipped sensitivity study)
    sensitivity: dict | None  #: `eigen_sensitivity.json` (None: missing)
    top: list  #: the ten parameters with the largest |d Re λ / d ln p|, largest first
    nearest: list  #: every parameter, by the relative change that puts λ on the axis

    @property
    def unstable(self):
        return None if self.eigenvalue is None else self.eigenvalue.real >= 0

    def n_within(self, x):
        """How many parameters put λ on the axis with a relative change of at most x."""
        return sum(abs(r["phugoid_rel_change_to_axis"]) <= x for r in self.nearest)

    def data(self):
        data = {}
        if self.eigenvalue is not None:
            data["phugoid"] = [self.eigenvalue.real, self.eigenvalue.imag]
        if self.sensitivity is not None:
            data.update(
                sensitivity_phugoid=complex(*self.sensitivity["phugoid"]).real,
                n_within_5pct=self.n_within(0.05),
                n_within_10pct=self.n_within(0.10),
                n_within_25pct=self.n_within(0.25),
                top=[r["parameter"] for r in self.top],
                nearest=self.nearest[0]["parameter"],
            )
        return data


def long_period_result(ctx, sens) -> LongPeriodResult:
    """The FPM's long-period mode at its own trim (``ctx.cache``), and the shipped
    sensitivities ``sens`` (the loaded `eigen_sensitivity.json`, or None)."""
    model, tr = ctx.cache.get("fpm"), ctx.cache.get("trim_fpm")
    ph = None
    if model is not None and tr is not None and bool(np.asarray(tr.converged)):
        from ..analysis import classify_modes, linearize

        modes = {m.name: m for m in classify_modes(linearize(model, tr))}
        ph = modes.get("phugoid")
    lam, where = None, ""
    if ph is not None:
        lam = max(ph.eigenvalues, key=lambda e: e.imag)
        where = "this report's FPM trim"
    elif sens is not None and ctx.vehicle_name == "calibrated":
        lam = complex(*sens["phugoid"])
        where = "the shipped sensitivity study (the FPM trim is not in this run)"
    rows = [] if sens is None else sens["rows"]
    return LongPeriodResult(
        vehicle_name=ctx.vehicle_name,
        eigenvalue=None if lam is None else complex(lam),
        where=where,
        sensitivity=sens,
        top=sorted(rows, key=lambda r: -abs(r["phugoid_dRe_dlnp"]))[:10],
        nearest=sorted(rows, key=lambda r: abs(r["phugoid_rel_change_to_axis"])),
    )


def long_period_blocks(res):
    """Blocks and comparison rows of a `LongPeriodResult`."""
    blocks, rows = [("h3", "The long-period (phugoid) mode and what moves it")], []
    vname, lam, where, sens = res.vehicle_name, res.eigenvalue, res.where, res.sensitivity
    if lam is not None:
        verdict = "unstable" if lam.real >= 0 else "stable"
        rows.append(
            {
                "quantity": f"long-period mode of the {vname} vehicle's FPM at its trim",
                "paper": "unstable",
                "jaxhsv": verdict,
                "note": f"λ = {lam.real:+.3g} ± {abs(lam.imag):.4g}j 1/s ({where}): "
                f"|Re λ|/|λ| = {abs(lam.real) / abs(lam):.1g}, marginal",
            }
        )
        if lam.real < 0:
            text = (
                f"**The {vname} model's long-period mode is STABLE**, but only just: "
                f"λ = {lam.real:+.3g} ± {abs(lam.imag):.4g}j 1/s (period "
                f"{2 * math.pi / abs(lam.imag):.0f} s, time to halve "
                f"{math.log(2) / -lam.real:.3g} s; from {where})"
            )
        else:
            text = (
                f"**The {vname} model's long-period mode is UNSTABLE**: λ = "
                f"{lam.real:+.3g} ± {abs(lam.imag):.4g}j 1/s (period "
                f"{2 * math.pi / abs(lam.imag):.0f} s; from {where})"
            )
        text += ". The paper finds it unstable."
    else:
        text = "The FPM trim is not available in this run, so the long-period mode is not shown."
    if sens is None:
        blocks.append(
            (
                "text",
                text + " " + _missing(EIGEN_SENSITIVITY, "scripts/eigen_sensitivity.py --json ..."),
            )
        )
        return blocks, rows
    ph_s = complex(*sens["phugoid"])
    top = res.top
    text += (
        " Eigenvalue sensitivities by AD through the implicit trim "
        "(`scripts/eigen_sensitivity.py`, d Re λ / d ln p, one parameter at a time; the last "
        "column is the first-order relative change of p that puts the mode on the axis, "
        "−Re λ / (d Re λ/d ln p): negative means decrease p; a linear guide only)."
    )
    header = [
        "parameter",
        "value",
        "d Re λ / d ln p [1/s]",
        "d Im λ / d ln p [1/s]",
        "Δp/p to the axis",
    ]
    table = [
        [
            r["parameter"].lstrip("."),
            f"{r['value']:.5g}",
            f"{r['phugoid_dRe_dlnp']:+.3g}",
            f"{r['phugoid_dIm_dlnp']:+.3g}",
            f"{r['phugoid_rel_change_to_axis']:+.2g}",
        ]
        for r in top
    ]
    near = res.nearest
    n5, n10, n25 = (res.n_within(x) for x in (0.05, 0.10, 0.25))
    crossers = "; ".join(
        f"{r['parameter'].lstrip('.')} {r['phugoid_rel_change_to_axis']:+.1%}"
        for r in near
        if abs(r["phugoid_rel_change_to_axis"]) <= 0.25
    )
    blocks += [
        ("text", text),
        ("table", header, table),
        (
            "text",
            f"Which parameters move it across the axis, and how far: of {len(near)} parameters, "
            f"{n5} would do it with a change of at most 5 %, {n10} with at most 10 % and {n25} with "
            f"at most 25 % (first order): {crossers or 'none'}. The mode is close to the axis "
            f"(|Re λ|/|λ| = {abs(ph_s.real) / abs(ph_s):.1g}) but its real part is also insensitive"
            f" (|d Re λ/d ln p| ≤ {abs(top[0]['phugoid_dRe_dlnp']):.1g} 1/s): no single "
            "calibrated parameter within a few per cent makes it unstable, and the largest lever, "
            "the beam length, is fixed by the outline (L = 100 ft [lit]). Sensitivities at "
            f"λ = {ph_s.real:+.3g} ± {abs(ph_s.imag):.4g}j (shipped calibrated vehicle; "
            "`jaxhsv/report/_flex_data/eigen_sensitivity.json`). The paper's finding (unstable) "
            "is therefore not reproduced, and not within reach of a small recalibration.",
        ),
    ]
    return blocks, rows


# --------------------------------------------------------------------------------------------
# Figure 6 from the engine chain (docs/propulsion.md)


def _f6_index(f6, x):
    return int(np.argmin(np.abs(np.asarray(f6["dtau1_deg"]) - x)))


@dataclasses.dataclass(frozen=True)
class Figure6Result:
    """Figure 6 from the engine chain (`figure6_physics.json`, docs/propulsion.md)."""

    physics: dict | None  #: the shipped sweep (None: missing): T [lbf/ft] etc. vs Δτ1 [deg]
    own_dtau1_deg: float | None  #: Δτ1 at this report's FPM trim [deg] (None: not trimmed)

    def data(self):
        f6 = self.physics
        if f6 is None:
            return {}
        return {"summary": f6["fpm_call_summary"], "cowl_fixed_summary": f6["cowl_fixed_summary"],
                "nozzle_quoted_summary": f6.get("nozzle_quoted_summary")}


def figure6_blocks(res):
    """Blocks and rows of a `Figure6Result`."""
    f6, own_dtau1_deg = res.physics, res.own_dtau1_deg
    if f6 is None:
        return [("text", _missing(FIGURE6_PHYSICS, "scripts/explain_figure6.py"))], []
    s, sc = f6["fpm_call_summary"], f6["cowl_fixed_summary"]
    sn = f6.get("nozzle_quoted_summary")
    d = np.asarray(f6["dtau1_deg"])
    g = f6["fpm_call"]
    pick = [x for x in (-6, -4, -2.5, -1, 0, 1, 2, 4, 6) if np.any(np.isclose(d, x))]
    header = [
        "Δτ1 [deg]",
        "T [lbf/ft]",
        "ṁ [slug/(s ft)]",
        "ṁ(Ve − V∞)",
        "(pe − p∞)Ae",
        "T/ṁ [ft/s]",
        "M3",
        "Ve [ft/s]",
        "T0,4/T0⋆",
        "p0,e/p0,∞",
    ]
    if "nozzle_quoted" in f6:
        header.append("T with A_n = 6.35")
    table = []
    for x in pick:
        i = _f6_index(f6, x)
        row = [
            f"{x:+g}",
            f"{g['T'][i]:.0f}",
            f"{g['mdot'][i]:.3f}",
            f"{g['momentum_term'][i]:.0f}",
            f"{g['pressure_term'][i]:.0f}",
            f"{g['specific_thrust'][i]:.0f}",
            f"{g['M3'][i]:.2f}",
            f"{g['V_e'][i]:.0f}",
            f"{g['T0_ratio_to_choking'][i]:.3f}",
            f"{g['p0_recovery_total'][i]:.4f}",
        ]
        if "nozzle_quoted" in f6:
            row.append(f"{f6['nozzle_quoted']['T'][i]:.0f}")
        table.append(row)
    rows = [
        {
            "quantity": "Figure 6: Δτ1 range on which thrust falls as Δτ1 grows [deg]",
            "paper": "everywhere",
            "jaxhsv": f"{s['falls_on_deg'][0]:+.2f} … {s['falls_on_deg'][1]:+.2f} (swept "
            f"{d[0]:+.0f} … {d[-1]:+.0f})",
            "note": f"peak T = {s['peak_T']:.0f} lbf/ft at Δτ1 = {s['peak_dtau1_deg']:+.2f}°; the "
            f"paper's trim Δτ1 ({s['paper_dtau1_deg']:+.4g}°) lies "
            + (
                "below the peak, on the rising side; "
                if s["paper_dtau1_deg"] < s["peak_dtau1_deg"]
                else "above the peak, on the falling side; "
            )
            + f"with the cowl turn held rigid the peak is at {sc['peak_dtau1_deg']:+.2f}°"
            + (
                ", with the quoted nozzle A_n = 6.35 there is none on the sweep (T rises "
                "throughout)"
                if sn and sn["peak_dtau1_deg"] >= d[-1]
                else ""
            ),
        }
    ]
    blocks = [
        ("h3", "Figure 6 from the engine chain: thrust versus Δτ1"),
        ("text", figure6_text(f6, own_dtau1_deg)),
        ("table", header, table),
    ]
    return blocks, rows


def figure6_text(f6, own_dtau1_deg=None):
    """The Figure 6 explanation, every number read from ``figure6_physics.json``.

    docs/propulsion.md quotes the same numbers (scripts/explain_figure6.py prints them).
    ``own_dtau1_deg``: jaxhsv's own trim deflection [deg], placed on the curve when given.
    """
    s, sc = f6["fpm_call_summary"], f6["cowl_fixed_summary"]
    sn = f6.get("nozzle_quoted_summary")
    g = f6["fpm_call"]
    cond = f6["condition"]
    ip, i0, k = (_f6_index(f6, x) for x in (s["paper_dtau1_deg"], 0.0, s["peak_dtau1_deg"]))
    i2 = _f6_index(f6, 2.0)
    pk = s["peak_dtau1_deg"]
    T_paper = float(np.interp(s["paper_dtau1_deg"], f6["dtau1_deg"], g["T"]))
    V_inf = cond["V_inf"]

    def at(key, fmt):
        return ", ".join(format(g[key][i], fmt) for i in (ip, i0, i2))

    pts = f"Δτ1 = {f6['dtau1_deg'][ip]:+.2f}°, 0, +2°"
    own = ""
    if own_dtau1_deg is not None:
        slope = np.gradient(np.asarray(g["T"], float), np.asarray(f6["dtau1_deg"], float))
        sl = float(np.interp(own_dtau1_deg, f6["dtau1_deg"], slope))
        own = (
            f" — which includes jaxhsv's own trim (Δτ1 = {own_dtau1_deg:+.3f}°, local slope "
            f"{sl:+.0f} lbf/ft per degree)"
        )
    txt = (
        f"At Mach 8, 85,000 ft, α = {cond['alpha_deg']}°, φ = {cond['phi']} (Table 7; default "
        f"vehicle, η_c = {cond['eta_c']:.3f}, internal nozzle A_n = {cond['A_n']:g}) the FPM's "
        "thrust depends on Δτ1 only through the scramjet: the bow shock turns the flow by "
        "τ1L + α + Δτ1 and the cowl shock turns it back by τ1L + Δτ1. "
        f"**Capture** (shock-on-lip cowl): a stronger, steeper bow shock puts the lip on a taller "
        f"freestream tube, so ṁ grows steadily with Δτ1 ({at('mdot', '.3f')} slug/(s ft) at "
        f"{pts}). **Cowl shock and diffuser**: the two shocks turn the flow by 2(τ1L + Δτ1) + α "
        f"in all, so the combustor is entered more slowly (M3 = {at('M3', '.2f')}); the overall "
        f"total-pressure recovery still rises (p0,e/p0,∞ = {at('p0_recovery_total', '.4f')}: "
        "heat added at lower Mach loses less than the stronger shocks cost),"
        f" and thermal choking is never near (T0,4/T0⋆ ≤ "
        f"{max(g['T0_ratio_to_choking']):.2f} on the sweep). **Nozzle**: but the short internal "
        f"nozzle (A_n = {cond['A_n']:g}) turns little of that pressure into velocity: the exit "
        f"velocity falls (Ve = {at('V_e', '.0f')} ft/s, all below V∞ = {V_inf:.0f} ft/s), so "
        f"each extra slug of air costs more ram drag (ṁ(Ve − V∞) = {at('momentum_term', '.0f')} "
        f"lbf/ft) than the exit overpressure returns ((pe − p∞)Ae = "
        f"{at('pressure_term', '.0f')}). The specific thrust T/ṁ falls "
        f"({at('specific_thrust', '.0f')} ft/s), and T = ṁ·(T/ṁ) **peaks at Δτ1 = {pk:+.2f}° "
        f"(T = {s['peak_T']:.0f} lbf/ft)**: below the peak the capture gain wins, above it the "
        f"specific-thrust loss does. "
        f"So the paper's 'thrust decreases as the deflection increases' holds here for Δτ1 > "
        f"{pk:+.2f}° (Δτ1 counted with the sign of docs/contract.md §1){own}; and, reading "
        f"'deflection' as the size of a nose-down Δτ1, for Δτ1 < {pk:+.2f}°. The paper's own trim "
        f"Δτ1 = {s['paper_dtau1_deg']:+.4g}° lies below the peak, where T rises with Δτ1 "
        f"(T = {T_paper:.0f} lbf/ft there), on the capture side: there the paper's "
        "explanation, 'not enough airflow into the engine', is the mechanism, with less nose-down "
        f"bending giving more air. The cowl shock moves the peak: with the cowl turn held at the "
        f"rigid τ1L the peak is at Δτ1 = {sc['peak_dtau1_deg']:+.2f}°."
    )
    if sn is not None:
        txt += (
            f" The peak belongs to the short nozzle: with the quoted A_n = 6.35 "
            f"(docs/contract.md §4) the "
            f"flow leaves faster than it came and T rises over the whole sweep "
            f"({f6['nozzle_quoted']['T'][0]:.0f} → {f6['nozzle_quoted']['T'][-1]:.0f} lbf/ft), "
            "as docs/propulsion.md found for the literature engine."
            if sn["peak_dtau1_deg"] >= f6["dtau1_deg"][-1]
            else f" With the quoted A_n = 6.35 the peak is at {sn['peak_dtau1_deg']:+.2f}°."
        )
    return txt


# --------------------------------------------------------------------------------------------


def _own_dtau1_deg(ctx):
    model, tr = ctx.cache.get("fpm"), ctx.cache.get("trim_fpm")
    if model is None or tr is None or not bool(np.asarray(tr.converged)):
        return None
    return math.degrees(float(model.modes.Phi1 @ np.asarray(tr.eta)))


@dataclasses.dataclass(frozen=True)
class FlexResult:
    """The flexible-coupling section: deflections at trim, the long-period mode, Figure 6."""

    deflections: DeflectionResult
    long_period: LongPeriodResult
    figure6: Figure6Result

    def data(self):
        return {"deflections": self.deflections.data(), "long_period": self.long_period.data(),
                "figure6": self.figure6.data()}


def step_flex(ctx) -> FlexResult:
    """The flexible-coupling results from the shipped study files."""
    return FlexResult(
        deflections=deflection_study(_load(DEFLECTION_STUDY)),
        long_period=long_period_result(ctx, _load(EIGEN_SENSITIVITY)),
        figure6=Figure6Result(_load(FIGURE6_PHYSICS), _own_dtau1_deg(ctx)),
    )


def render_flex(res, ctx):
    b1, r1 = deflection_blocks(res.deflections)
    b2, r2 = long_period_blocks(res.long_period)
    b3, r3 = figure6_blocks(res.figure6)
    return Section(
        title="The flexible coupling: deflections at trim, the long-period mode, Figure 6",
        text="Read from the shipped study files (scripts/calibrate_deflections.py, "
        "scripts/eigen_sensitivity.py, scripts/explain_figure6.py); nothing is "
        "recalibrated here. Physical angles Δτ compare directly with the paper's "
        "(docs/contract.md §5).",
        blocks=b1 + b2 + b3,
        rows=r1 + r2 + r3,
    )
