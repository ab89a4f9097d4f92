"""Report step: the eq. 30 COM fit beside the extended one (docs/data.md §6a).

Both shipped coefficient sets (``jaxhsv/models/data/fitted_coefficients.json``, eq. 30 terms;
``fitted_coefficients_extended.json``, extended terms with the trim-consistency term) are shown
side by side: held-out R² per output, and trim and poles against the physics-based model (FPM)
at Table 7 and at a few points of the fit's envelope. Nothing is refitted here. The COMs are
trimmed and linearised live (cheap); the FPM is trimmed live at Table 7 (``ctx.cache``, from the
trim step) and, in a full run, over the envelope; under ``--quick`` its envelope records come
from the extended file's provenance (written by ``scripts/fit_com.py --terms extended``).
`step_com_extended` returns a `ComExtendedResult`; `render_com_extended` draws the tables and the
figure from it.
"""

import dataclasses
import os

import numpy as np

from ._markdown import fmt_roots
from ._results import Section


_NAMES = (("paper_terms", "fitted COM, eq. 30 terms"), ("extended", "fitted COM, extended"))


@dataclasses.dataclass(frozen=True)
class ComExtendedResult:
    """The shipped eq. 30 and extended COM fits against the FPM at Table 7 and the envelope."""

    points: list  #: (Mach, altitude [ft]) of every compared trim, Table 7's first
    #: model ('fpm', 'paper_terms', 'extended') -> one record per point (`trim_and_poles`:
    #: α, δe [deg], φ, converged, short-period and phugoid eigenvalues [1/s], flexible ω [rad/s])
    records: dict
    fpm_source: str  #: where the FPM records come from (this run, or stored with the fit)
    table7_max_rel_diff_pct: dict  #: fit -> largest |COM − FPM|/|FPM| of α, δe, φ at Table 7 [%]
    envelope_max_rel_diff_pct: dict  #: fit -> the same over every point [%]
    r2: dict  #: fit -> force -> held-out R² (None where not stored)
    r2_train_test: dict  #: fit -> force -> (train R², held-out R²) (NaN where not stored)
    added_terms: dict  #: force -> the extended set's terms beyond eq. 30
    anchor_weight: float | None  #: weight of the trim-consistency term (None: no anchor)
    stale_pct: float | None  #: this run's FPM trim against the fit's anchor trim [%]
    files: dict  #: fit -> shipped coefficient file (relative to the package)

    def data(self):
        return {
            "points": [list(p) for p in self.points],
            "records": self.records,
            "fpm_source": self.fpm_source,
            "table7_max_rel_diff_pct": self.table7_max_rel_diff_pct,
            "envelope_max_rel_diff_pct": self.envelope_max_rel_diff_pct,
            "r2": self.r2,
            "files": self.files,
        }


def _pct(a, b):
    return 100.0 * abs(a - b) / abs(b) if b else float("nan")


def _eig_text(rec, key):
    e = rec.get(key) or []
    return fmt_roots([complex(*z) for z in e]) if e else "—"


def _sp(rec):
    e = rec.get("short_period") or []
    return max(z[0] for z in e) if e else float("nan")


def _plot(path, points, recs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"M{m:g}\n{h / 1000:g} kft" for m, h in points]
    x = np.arange(len(points))
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
    for ax, (key, title) in zip(
        axes,
        (
            ("alpha_deg", "α"),
            ("delta_e_deg", "δe"),
            ("phi", "φ"),
            ("sp", "unstable short-period pole"),
        ),
    ):
        for k, (name, label) in enumerate(_NAMES):
            vals = []
            for r, ref in zip(recs[name], recs["fpm"]):
                if key == "sp":
                    vals.append(_pct(_sp(r), _sp(ref)))
                else:
                    vals.append(_pct(r[key], ref[key]))
            ax.bar(x + (k - 0.5) * 0.38, vals, 0.38, label=label)
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_title(f"{title}: |COM − FPM| / |FPM|", fontsize=9)
        ax.set_ylabel("%")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def step_com_extended(ctx) -> ComExtendedResult:
    from ..fitting.consistency import ENVELOPE_POINTS, TABLE7_POINT, trim_and_poles
    from ..fitting.terms import EXTENDED_ADDED
    from ..models.com import (
        FITTED_COEFFICIENTS_PATH,
        FITTED_EXTENDED_COEFFICIENTS_PATH,
        CoefficientSet,
        fitted_com,
    )

    sets = {
        "paper_terms": CoefficientSet.load(FITTED_COEFFICIENTS_PATH),
        "extended": CoefficientSet.load(FITTED_EXTENDED_COEFFICIENTS_PATH),
    }
    models = {
        "paper_terms": fitted_com(FITTED_COEFFICIENTS_PATH),
        "extended": fitted_com(FITTED_EXTENDED_COEFFICIENTS_PATH),
    }
    prov = sets["extended"].provenance
    points = [tuple(p) for p in prov.get("validation", {}).get("points", ENVELOPE_POINTS)]
    if TABLE7_POINT not in points:
        points = [TABLE7_POINT, *points]
    recs = trim_and_poles(models, points)

    # FPM: live over the envelope in a full run of the calibrated vehicle (the vehicle the
    # shipped sets were fitted to); otherwise the records stored with the extended set
    live = not ctx.quick and ctx.vehicle_name == "calibrated"
    stored = prov.get("validation", {}).get("records", {}).get("fpm")
    if live:
        fpm = ctx.cache.get("fpm")
        if fpm is None:
            from ..models.fpm import PhysicsModel
            from ..vehicle import calibrated_vehicle

            fpm = PhysicsModel(calibrated_vehicle())
        recs["fpm"] = trim_and_poles({"fpm": fpm}, points)["fpm"]
        fpm_src = "trimmed and linearised in this run"
    elif stored is not None:
        by = {(r["mach"], r["altitude_ft"]): r for r in stored}
        recs["fpm"] = [by[p] for p in points]
        fpm_src = (
            "records stored with the extended set by `scripts/fit_com.py --terms extended` "
            "(quick run" + ("" if ctx.vehicle_name == "calibrated" else ", other vehicle") + ")"
        )
    else:
        raise ValueError(
            "the extended coefficient file has no FPM validation records; rerun "
            "`python scripts/fit_com.py --terms extended`"
        )
    # is the shipped fit still the FPM's? (the FPM trim of this run against the stored one)
    stale_pct = None
    tr_live = ctx.cache.get("trim_fpm")
    anchor = (prov.get("trim_anchor", {}).get("trims") or [None])[0]
    if tr_live is not None and anchor is not None and ctx.vehicle_name == "calibrated":
        stale_pct = max(
            _pct(float(np.degrees(tr_live.alpha)), anchor["alpha_deg"]),
            _pct(float(np.degrees(tr_live.delta_e)), anchor["delta_e_deg"]),
            _pct(float(tr_live.phi), anchor["phi"]),
        )
    i7 = points.index(TABLE7_POINT)
    ref7 = recs["fpm"][i7]
    worst = {
        name: max(
            max(_pct(r[k], q[k]) for k in ("alpha_deg", "delta_e_deg", "phi"))
            for r, q in zip(recs[name], recs["fpm"])
        )
        for name, _ in _NAMES
    }
    t7 = {
        name: max(_pct(recs[name][i7][k], ref7[k]) for k in ("alpha_deg", "delta_e_deg", "phi"))
        for name, _ in _NAMES
    }
    return ComExtendedResult(
        points=points,
        records=recs,
        fpm_source=fpm_src,
        table7_max_rel_diff_pct=t7,
        envelope_max_rel_diff_pct=worst,
        r2={
            name: {f: cs.stats.get(f, {}).get("test", {}).get("r2") for f in cs.forces}
            for name, cs in sets.items()
        },
        r2_train_test={
            name: {
                f: tuple(cs.stats.get(f, {}).get(k, {}).get("r2", float("nan"))
                         for k in ("train", "test"))
                for f in sets["extended"].forces
            }
            for name, cs in sets.items()
        },
        added_terms={f: tuple(EXTENDED_ADDED.get(f, ())) for f in sets["extended"].forces},
        anchor_weight=(prov.get("trim_anchor") or {}).get("weight"),
        stale_pct=stale_pct,
        files={
            name: os.path.relpath(p, os.path.dirname(os.path.dirname(__file__)))
            for name, p in (
                ("paper_terms", FITTED_COEFFICIENTS_PATH),
                ("extended", FITTED_EXTENDED_COEFFICIENTS_PATH),
            )
        },
    )


def render_com_extended(res, ctx):
    from ..fitting.consistency import TABLE7_POINT

    points, recs = res.points, res.records
    t7, worst, fpm_src, weight = (res.table7_max_rel_diff_pct, res.envelope_max_rel_diff_pct,
                                  res.fpm_source, res.anchor_weight)
    stale_note = ""
    if res.stale_pct is not None:
        stale_note = (
            f" The FPM trim of this run differs from the one the extended set was anchored to by "
            f"{res.stale_pct:.2g} % at most"
            + (
                " (**stale: rerun `python scripts/fit_com.py --terms extended`**)."
                if res.stale_pct > 0.1
                else " (the shipped fit is current)."
            )
        )
    r2_rows = [
        [
            f,
            *(f"{v:.4f}" for v in res.r2_train_test["paper_terms"][f]),
            *(f"{v:.4f}" for v in res.r2_train_test["extended"][f]),
            ", ".join(res.added_terms[f]),
        ]
        for f in res.added_terms
    ]

    def trim_row(label, r, ref):
        diffs = (
            "—"
            if r is ref
            else ", ".join(
                f"{_pct(r[k], ref[k]):.2g} %" for k in ("alpha_deg", "delta_e_deg", "phi")
            )
        )
        return [
            label,
            "yes" if r["converged"] else "no",
            f"{r['alpha_deg']:.4f}",
            f"{r['delta_e_deg']:.4f}",
            f"{r['phi']:.5f}",
            diffs,
            _eig_text(r, "short_period"),
            _eig_text(r, "phugoid"),
            ", ".join(f"{w:.4g}" for w in r.get("flex_frequencies", [])) or "—",
        ]

    i7 = points.index(TABLE7_POINT)
    ref7 = recs["fpm"][i7]
    t7_rows = [trim_row("FPM", ref7, ref7)] + [
        trim_row(label, recs[name][i7], ref7) for name, label in _NAMES
    ]
    env_rows = []
    for i, (m, h) in enumerate(points):
        ref = recs["fpm"][i]
        for name, label in (("fpm", "FPM"), *_NAMES):
            r = recs[name][i]
            env_rows.append(
                [
                    f"{m:g}, {h:,.0f}",
                    label,
                    f"{r['alpha_deg']:.4f}",
                    f"{r['delta_e_deg']:.4f}",
                    f"{r['phi']:.5f}",
                    "—"
                    if name == "fpm"
                    else ", ".join(
                        f"{_pct(r[k], ref[k]):.2g}" for k in ("alpha_deg", "delta_e_deg", "phi")
                    ),
                    f"{_sp(r):+.4f}",
                    "—" if name == "fpm" else f"{_pct(_sp(r), _sp(ref)):.2g} %",
                ]
            )
    fig = _plot(ctx.fig("com_extended_trim_errors.png"), points, recs)
    text = (
        "The eq. 30 term set misses a dependence that our physics-based model has: the fuel "
        "equivalence ratio φ acts in eq. 30 on thrust only, but the nozzle plume's pressure on the "
        "aftbody also loads drag, lift, moment and the modal forces (φ alone lifts the held-out "
        "R² of C_N2 from 0.57 to 0.92 and of C_D from 0.92 to 0.99); the elevator and panel "
        "pressures are also not linear in the turn angles (δe², α·δe, α²). The extended set adds "
        "these (table below; docs/data.md section 6a). Its fit also carries a **trim-consistency "
        f"term** (weight {weight:g}): the FPM's own coefficients at its Table 7 trim enter the "
        "least squares as an anchor, so the fitted model's trim equations hold at the FPM's trim. "
        f"Largest relative trim difference (α, δe, φ) from the FPM at Table 7: eq. 30 terms "
        f"{t7['paper_terms']:.2g} %, extended {t7['extended']:.2g} %; over the {len(points)} "
        f"envelope points: {worst['paper_terms']:.2g} % and {worst['extended']:.2g} %. The "
        "anchor is one point: away from it the extended fit is better than the eq. 30 fit in "
        "most entries but not within 1 %. FPM numbers: " + fpm_src + "." + stale_note
        if weight is not None
        else "The extended coefficient file has no trim anchor."
    )
    return Section(
        title="Control-oriented model: the eq. 30 fit beside the extended fit",
        text=text,
        blocks=[
            ("h3", "Held-out R² per output (shipped fits, 20 % of 20,000 FPM samples held out)"),
            (
                "table",
                [
                    "output",
                    "eq. 30 R² train",
                    "eq. 30 R² held-out",
                    "extended R² train",
                    "extended R² held-out",
                    "terms added to eq. 30",
                ],
                r2_rows,
            ),
            ("h3", "Trim and poles at Table 7 (Mach 8, 85,000 ft)"),
            (
                "table",
                [
                    "model",
                    "converged",
                    "α [deg]",
                    "δe [deg]",
                    "φ",
                    "rel. difference vs FPM (α, δe, φ)",
                    "short period [1/s]",
                    "phugoid [1/s]",
                    "flexible ω [rad/s]",
                ],
                t7_rows,
            ),
            ("h3", "Trim over the fit's envelope (Mach 7.7–9, 80,000–90,000 ft)"),
            (
                "table",
                [
                    "Mach, h [ft]",
                    "model",
                    "α [deg]",
                    "δe [deg]",
                    "φ",
                    "rel. difference vs FPM [%] (α, δe, φ)",
                    "unstable short-period pole [1/s]",
                    "its rel. difference vs FPM",
                ],
                env_rows,
            ),
        ],
        figures=[
            (
                fig,
                "Relative difference of each fitted COM from the FPM at the envelope points: trim "
                "α, δe, φ and the unstable short-period pole (dashed: 1 %). The extended fit is "
                "anchored at Mach 8, 85,000 ft only.",
                "COM trim and short-period errors over the envelope",
            )
        ],
    )
