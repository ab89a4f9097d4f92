"""`jaxhsv reproduce`: every result of the paper recomputed and set beside the paper's numbers.

Each step below computes one section of the report from the public API and returns a typed
result (`jaxhsv.report._results`: named fields, units in their docs); a render function
(`jaxhsv.report._render`, and the flex and COM-fit modules) turns it into a section of text,
comparison rows of "paper | jaxhsv | difference | note", tables and figures, and the summary
reads the results by attribute. A step that raises is recorded as ``status: "error"`` with the
message -- never silently dropped -- and the command then exits non-zero. Outputs (written
atomically): ``DIR/report.md``, ``DIR/report.html``, ``DIR/figures/*.png``,
``DIR/results.json`` (per section: the rendered title, text, blocks, rows, table and figure
paths, and the result's ``data()``).
"""

import datetime
import itertools
import json
import math
import os
import sys
import time
import traceback

import numpy as np

from .. import paper as _paper
from . import _render
from ._com_fit import (
    ComExtendedResult as ComExtendedResult,  # every step's result type is importable from here
    render_com_extended,
    step_com_extended,
)
from ._flex import (
    DeflectionResult as DeflectionResult,
    Figure6Result as Figure6Result,
    FlexResult,
    LongPeriodResult as LongPeriodResult,
    render_flex,
    step_flex,
)
from ._markdown import AGREES, CALIBRATED, DIFFERS, PAPER_INCONSISTENT, Report, html_problems
from ._results import (
    AeroResult,
    ConsistencyRow,
    EtaConsistency,
    FitResult,
    LinearRecord,
    MisprintsResult,
    ParkerResult,
    StabilityResult,
    StepError,
    StructureResult,
    TrimRecord,
    TrimResult,
    VehicleResult,
)


# Paper values, one copy in jaxhsv.paper: eq. 27, section 3.1, Table 7, section 3.3; and
# Parker et al. (2007) COM check values (docs/contract.md §9).
PAPER_OMEGA = _paper.OMEGA  # rad/s, eq. 27
PAPER_DELTA_TAU_DEG = _paper.DELTA_TAU_DEG  # deg, section 3.1 at the Table 7 eta
TABLE7 = dict(_paper.TABLE7)
PAPER_FIT_ERRORS = dict(_paper.FITTING_ERRORS)  # section 3.3, in the order L, D, T, M, N1..N3
PARKER = dict(_paper.PARKER)
FIT_MACH = _render.FIT_MACH
FIT_ALTITUDE = _render.FIT_ALTITUDE
_CALIBRATED_VEHICLE_FILE = os.path.join(
    os.path.dirname(__file__), "..", "vehicle", "calibrated_vehicle.json"
)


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
# steps: compute only (figures, text and tables are in the render functions)


def step_vehicle(ctx) -> VehicleResult:
    from ..structure import modes
    from ..vehicle import load_vehicle

    veh = ctx.vehicle if ctx.vehicle is not None else load_vehicle(ctx.vehicle_name)
    ctx.cache["vehicle"] = veh
    ctx.cache["modes"] = md = modes(veh.structure)  # the vehicle's modes, for every step
    return VehicleResult(
        name=ctx.vehicle_name,
        vehicle=veh,
        trim_calibration_file=os.path.exists(_CALIBRATED_VEHICLE_FILE),
        omega=np.asarray(md.omega),
    )


def uniform_beam_slopes(beam=None, n_modes=3):
    """φ_i′(0), φ_i′(L) [(slug/ft)^−½/ft] of the uniform free–free beam, mass-normalised
    (∫ m φ² dξ = 1) with φ_i(0) > 0 (docs/contract.md §1), in closed form: φ(u) = cosh bu +
    cos bu − σ(sinh bu + sin bu), u = ξ/L, ∫_0^1 φ² du = 1, so φ′(0) = −2σb/L and
    φ′(L) = b(sinh b − sin b − σ(cosh b + cos b))/L, each over √(mL). ``beam``: a uniform
    `Beam` (default `literature_beam()`: L = 100 ft, m = 3 slug/ft²); equal to
    ``modes(beam).Phi1, .Phi2`` (tested). Returns (Phi1, Phi2, total mass M [slug/ft])."""
    from ..structure import free_free_roots, literature_beam

    beam = literature_beam() if beam is None else beam
    L, m = float(beam.length), float(beam.mass_per_length)
    b = np.asarray(free_free_roots(n_modes), float)
    sigma = (np.cosh(b) - np.cos(b)) / (np.sinh(b) - np.sin(b))
    scale = 1.0 / (L * math.sqrt(m * L))
    d0 = -2.0 * sigma * b * scale
    d1 = b * (np.sinh(b) - np.sin(b) - sigma * (np.cosh(b) + np.cos(b))) * scale
    return d0, d1, m * L


def eta_consistency(vehicle_modes=None) -> EtaConsistency:
    """The paper's Table 7 η times the uniform free–free beam's end slopes (eq. 28), for every
    choice of mode signs and the normalisations of `jaxhsv.structure.generalized_mass` (on
    the uniform beam: μ = 1, 18.62, M/4 for φ(0) = ±1, M for ∫φ² dξ = L).

    ``vehicle_modes``: `Modes` of another beam (the report vehicle's) whose mass-normalised
    |Δτ2/Δτ1| is listed beside the uniform beam's.
    """
    from ..structure._paper_units import PAPER_GENERALIZED_MASS

    eta = np.asarray(TABLE7["eta"], float)
    P1, P2, M = uniform_beam_slopes(n_modes=len(eta))
    n = len(eta)
    mu = {"mass": np.ones(n), "paper-com": np.full(n, PAPER_GENERALIZED_MASS),
          "nose": np.full(n, M / 4.0), "length": np.full(n, M)}
    V1 = P2v = None
    if vehicle_modes is not None:
        V1 = np.asarray(vehicle_modes.Phi1, float)
        P2v = np.asarray(vehicle_modes.Phi2, float)
    rows = []
    for rest in itertools.product((-1.0, 1.0), repeat=len(eta) - 1):
        s = np.asarray((-1.0, *rest))  # s_1 = -1: the paper's sign of Δτ1; +1 flips both
        dt, ratio = {}, {}
        for k, m in mu.items():
            scale = s * np.sqrt(m)
            d1, d2 = math.degrees(np.sum(scale * P1 * eta)), math.degrees(np.sum(scale * P2 * eta))
            dt[k], ratio[k] = (d1, d2), abs(d2 / d1)
        rv = float("nan") if V1 is None else abs(np.sum(s * P2v * eta) / np.sum(s * V1 * eta))
        rows.append(ConsistencyRow(signs=tuple(int(v) for v in s), delta_tau_deg=dt,
                                   ratio=ratio, ratio_vehicle_beam=float(rv)))
    return EtaConsistency(eta=eta, Phi1=P1, Phi2=P2, generalized_mass=mu, rows=rows,
                          paper_delta_tau_deg=tuple(PAPER_DELTA_TAU_DEG))


def step_structure(ctx) -> StructureResult:
    md = ctx.cache["modes"]
    dt1, dt2 = (float(v) for v in md.delta_tau(np.asarray(TABLE7["eta"])))
    return StructureResult(
        modes=md,
        omega=np.asarray(md.omega),
        Phi1=np.asarray(md.Phi1),
        Phi2=np.asarray(md.Phi2),
        delta_tau_table7_eta_deg=(math.degrees(dt1), math.degrees(dt2)),
        calibrated=ctx.vehicle_name == "calibrated",
        consistency=eta_consistency(md),
    )


def _trim_point_on_figure6(ctx):
    """(Δτ1 [deg], T [lbf/ft]) at the physics-based model's own Table 7 trim, or None."""
    tr, fpm = ctx.cache.get("trim_fpm"), ctx.cache.get("fpm")
    if tr is None or fpm is None or not bool(np.asarray(tr.converged)):
        return None
    from ..atmosphere import us76

    eta = np.asarray(tr.eta)
    dt1 = float(fpm.modes.delta_tau(eta)[0])
    V = TABLE7["mach"] * float(us76(TABLE7["h"]).a)
    from ..plotting.aero import forces_at  # the Figure 6 sweep's compiled program

    f = forces_at(fpm, V, TABLE7["h"], tr.alpha, 0.0, eta, np.zeros_like(eta), tr.delta_e,
                  tr.phi)
    return (math.degrees(dt1), float(f.T[0]))


def step_aero(ctx) -> AeroResult:
    from ..plotting import aero

    veh = ctx.cache["vehicle"]
    d45 = aero.figure4_5_data(veh)
    trim_pt = _trim_point_on_figure6(ctx)
    d6 = aero.figure6_data(veh)
    f6 = aero.figure6_summary(d6)  # the one place the Figure 6 claims are computed
    a = np.asarray(d45["alpha_deg"])
    i0 = int(np.argmin(np.abs(a - TABLE7["alpha_deg"])))
    D_inv = float(d45["rigid_inviscid"]["D"][i0])
    D_vis = float(d45["rigid_viscous"]["D"][i0])
    L_inv = float(d45["rigid_inviscid"]["L"][i0])
    L_flex = float(d45["flexible_inviscid"]["L"][i0])
    D_flex = float(d45["flexible_inviscid"]["D"][i0])
    return AeroResult(
        vehicle=veh,
        figure4_5=d45,
        figure6=d6,
        figure6_summary=f6,
        negative_inviscid_drag=aero.negative_drag_note(d45),
        alpha_deg=float(a[i0]),
        viscous_drag_share=(D_vis - D_inv) / D_vis if D_vis else float("nan"),
        flexible_lift_change=abs(L_flex - L_inv) / abs(L_inv) if L_inv else float("nan"),
        flexible_drag_change=abs(D_flex - D_inv) / abs(D_inv) if D_inv else float("nan"),
        figure6_trim_point=trim_pt,
    )


def step_fit(ctx) -> FitResult:
    from ..data import generate, table1
    from ..fitting import fit
    from ..fitting.compare import compare
    from ..models.fpm import PhysicsModel

    model = PhysicsModel(ctx.cache["vehicle"])
    n = 1500 if ctx.quick else 20000
    design = table1(speed="Ma", mach=FIT_MACH, altitude=FIT_ALTITUDE, seed=0)
    db = generate(model, design, n, chunk_size=min(n, 2048), progress=False)
    cs = fit(db, method="optax", holdout=0.2, seed=0, provenance={"source": "jaxhsv reproduce"})
    ctx.cache["fitted_coeffs"] = cs
    cmp = compare(cs)
    return FitResult(
        model=model,
        coefficients_set=cs,
        database=db,
        n_samples=int(db.n_samples),
        n_invalid=int((~db.valid).sum()),
        sign_agreement=cmp["sign_agreement"],
        quality=cmp["quality"],
        coefficients=cmp["coefficients"],
    )


def step_trim(ctx) -> TrimResult:
    from ..analysis import trim
    from ..models.com import paper_com
    from ..models.fpm import PhysicsModel

    veh = ctx.cache["vehicle"]
    fpm = PhysicsModel(veh)
    calib = ctx.cache.get("vehicle_calibrated_file", False) or os.path.exists(
        _CALIBRATED_VEHICLE_FILE
    )
    tr_fpm = trim(fpm, mach=TABLE7["mach"], altitude=TABLE7["h"])
    ctx.cache["fpm"] = fpm
    ctx.cache["trim_fpm"] = tr_fpm
    fitted = None
    cs = ctx.cache.get("fitted_coeffs")
    if cs is not None:
        com = _com_from(cs, fpm)
        tr_com = trim(com, mach=TABLE7["mach"], altitude=TABLE7["h"])
        ctx.cache["com"] = com
        ctx.cache["trim_com"] = tr_com
        fitted = TrimRecord.of(tr_com)
    tr_pc = trim(paper_com(), mach=TABLE7["mach"], altitude=TABLE7["h"])
    return TrimResult(
        fpm=TrimRecord.of(tr_fpm),
        fitted_com=fitted,
        paper_com=TrimRecord.of(tr_pc),
        fpm_calibrated=bool(calib and ctx.vehicle_name == "calibrated"),
    )


def _com_from(cs, fpm):
    """The curve-fit model of coefficients ``cs`` with the reference quantities, mass and
    frequencies of the physics-based model ``fpm``'s vehicle."""
    from ..models.com import CurveFitModel

    veh = fpm.vehicle
    return CurveFitModel(
        cs,
        S=veh.S_ref,
        c_ref=veh.c_ref,
        z_T=veh.z_T,
        mass=veh.m,
        Iyy=veh.Iyy,
        omega=fpm.modes.omega,
        zeta=veh.zeta,
    )


def _linear_record(model, tr, label) -> LinearRecord:
    from ..analysis import classify_modes, linearize, poles, transmission_zeros

    ss = linearize(model, tr, check=True)  # the report quotes the AD-vs-FD cross-check
    return LinearRecord(
        label=label,
        ss=ss,
        poles=np.asarray(poles(ss)),
        zeros_delta_e_to_V=np.asarray(transmission_zeros(ss, "delta_e", "V")),
        modes=classify_modes(ss),
        fd_max_rel_diff=float(ss.fd_max_rel_diff),
    )


def step_stability(ctx) -> StabilityResult:
    linear, failed = {}, {}
    for key, trkey, label in (("fpm", "trim_fpm", "FPM"), ("com", "trim_com", "fitted COM")):
        model, tr = ctx.cache.get(key), ctx.cache.get(trkey)
        if model is None or tr is None:
            continue
        if not bool(np.asarray(tr.converged)):
            failed[key] = tr.message()
            continue
        linear[key] = _linear_record(model, tr, label)
    return StabilityResult(linear=linear, failed=failed)


def step_parker(ctx) -> ParkerResult:
    from ..analysis import classify_modes, linearize, poles, transmission_zeros, trim
    from ..models.parker import ParkerCOM

    m = ParkerCOM()
    tr = trim(m, velocity=PARKER["V"], altitude=PARKER["h"])
    ss = linearize(m, tr)
    p = np.asarray(poles(ss))
    zg = np.asarray(transmission_zeros(ss, "delta_e", "gamma"))
    real_p = sorted(v.real for v in p if abs(v.imag) < 1e-9 and abs(v.real) > 0.5)
    rhp_z = [v.real for v in zg if v.real > 0 and abs(v.imag) < 1e-9]
    return ParkerResult(
        trim=TrimRecord.of(tr),
        poles=p,
        zeros_delta_e_to_gamma=zg,
        modes=classify_modes(ss),
        sp_unstable=max(real_p) if real_p else None,
        sp_stable=min(real_p) if real_p else None,
        rhp_zero_gamma=max(rhp_z) if rhp_z else None,
    )


def step_misprints(ctx) -> MisprintsResult:
    from .misprints import MISPRINTS

    return MisprintsResult(misprints=[list(r) for r in MISPRINTS])


#: Report order: (name, step, render). The steps run in dependency order instead
#: (`RUN_ORDER`): Figure 6 marks the trim point, so the aero step runs after the trim.
STEPS = [
    ("vehicle", step_vehicle, _render.render_vehicle),
    ("structure", step_structure, _render.render_structure),
    ("aero", step_aero, _render.render_aero),
    ("fit", step_fit, _render.render_fit),
    ("trim", step_trim, _render.render_trim),
    ("stability", step_stability, _render.render_stability),
    ("com_extended", step_com_extended, render_com_extended),
    ("flex", step_flex, render_flex),
    ("parker", step_parker, _render.render_parker),
    ("misprints", step_misprints, _render.render_misprints),
]
RUN_ORDER = ("vehicle", "structure", "fit", "trim", "aero", "stability", "flex", "parker",
             "misprints")
RUN_ORDER += ("com_extended",)  # after trim: it reads the FPM trim


# --------------------------------------------------------------------------------------------
# the summary


_rel = _render.rel_diff


def _ok(results, name, cls):
    """The step's result when it ran and is of type ``cls``, else None."""
    r = results.get(name)
    return r if isinstance(r, cls) else None


def _summary_rows(results, vehicle_name="calibrated", tol=0.05):
    """The headline rows: one per claim of the paper, each flagged.

    ``results``: step name -> typed result (or `StepError`). Rule: one row per paper result
    that the report checks (eq. 27, §3.1, Table 7, Figures 4-6, the four §4 findings), computed
    from the physics-based model; the flag is 'calibrated' when the number was fitted to the
    paper, 'agrees' when a predicted number is within ``tol`` (relative) or a qualitative claim
    holds, 'paper inconsistent' when the paper's own numbers contradict each other (its §3.1
    Δτ against its Table 7 η: `EtaConsistency`), 'differs' otherwise. Parker's COM checks the
    code, not the paper, and the fitted COM repeats the physics-based model's findings, so both
    are in their sections (and one line below the table), not in these rows.
    """
    rows = []
    calib_vehicle = vehicle_name == "calibrated"

    def add(claim, paper, ours, flag, where):
        rows.append({"claim": claim, "paper": paper, "jaxhsv": ours, "flag": flag, "where": where})

    st = _ok(results, "structure", StructureResult)
    tr = _ok(results, "trim", TrimResult)
    if st is not None:
        om = st.omega.tolist()
        ok = max(_rel(o, p) for o, p in zip(om, PAPER_OMEGA)) < 1e-3
        add(
            "ω1, ω2, ω3 [rad/s] (eq. 27)",
            ", ".join(f"{v:.6g}" for v in PAPER_OMEGA),
            ", ".join(f"{v:.6g}" for v in om),
            CALIBRATED if calib_vehicle and ok else (AGREES if ok else DIFFERS),
            "structure",
        )
    if st is not None and tr is not None and tr.fpm.converged:
        # physical deflections Phi . eta at our own trim: independent of each mode's sign and
        # scale, so they compare directly with the paper's (docs/contract.md §5)
        eta_own = tr.fpm.eta
        dt = [math.degrees(float(np.dot(P, eta_own))) for P in (st.Phi1, st.Phi2)]
        ok = all(_rel(o, p) < tol for o, p in zip(dt, PAPER_DELTA_TAU_DEG))
        lo, hi = st.consistency.ratio_range
        # the paper's Δτ contradict its own η when no sign choice or normalisation of the
        # uniform beam's modes gives its ratio
        inconsistent = not ok and not lo * (1 - tol) <= st.consistency.paper_ratio <= hi * (1 + tol)
        ours = ", ".join(f"{v:+.3g}" for v in dt) + " (" + ", ".join(
            ("same sign, " if np.sign(o) == np.sign(p) else "opposite sign, ")
            + f"|paper/ours| = {abs(p / o):.3g}" for o, p in zip(dt, PAPER_DELTA_TAU_DEG)
        ) + ")"
        fl = _ok(results, "flex", FlexResult)
        reach = None if fl is None else fl.deflections
        if reach is not None and reach.best_plausible is not None:
            ours += (f"; reachable with a plausible beam: |Δτ1| ≤ "
                     f"{abs(reach.best_plausible_dtau1_deg):.2f}°")
        if inconsistent:
            ours += f"; the paper's own η give |Δτ2/Δτ1| = {lo:.2f}–{hi:.2f}"
        add(
            "Δτ1, Δτ2 [deg] at each model's own trim (§3.1)",
            ", ".join(f"{v:+.5g}" for v in PAPER_DELTA_TAU_DEG)
            + (f" (|Δτ2/Δτ1| = {st.consistency.paper_ratio:.3f})" if inconsistent else ""),
            ours,
            AGREES if ok else (PAPER_INCONSISTENT if inconsistent else DIFFERS),
            "structure",
        )
    if tr is not None:
        fpm = tr.fpm
        vals = (fpm.alpha_deg, fpm.delta_e_deg, fpm.phi)
        want = (TABLE7["alpha_deg"], TABLE7["delta_e_deg"], TABLE7["phi"])
        ok = fpm.converged and all(_rel(o, p) < tol for o, p in zip(vals, want))
        add(
            "Table 7 trim α [deg], δe [deg], φ",
            f"{want[0]}, {want[1]}, {want[2]}",
            (
                f"{vals[0]:.4f}, {vals[1]:.4f}, {vals[2]:.5f}"
                if fpm.converged
                else "not converged"
            ),
            CALIBRATED if ok and tr.fpm_calibrated else (AGREES if ok else DIFFERS),
            "trim",
        )
        from ..structure import eta_to_paper

        eta = np.asarray(eta_to_paper(fpm.eta)).tolist()
        ok = fpm.converged and all(_rel(o, p) < tol for o, p in zip(eta, TABLE7["eta"]))
        add(
            "Table 7 trim η1, η2, η3 in the paper's normalisation (converted: hypothesis, "
            "docs/structure.md)",
            ", ".join(f"{v:+.5g}" for v in TABLE7["eta"]),
            ", ".join(f"{v:+.3g}" for v in eta),
            AGREES if ok else DIFFERS,
            "trim",
        )
    ae = _ok(results, "aero", AeroResult)
    if ae is not None:
        ok = (
            ae.viscous_drag_share > 0.3
            and max(ae.flexible_lift_change, ae.flexible_drag_change) < 0.05
        )
        add(
            "Figures 4-5: viscous drag large, flexible effects small (ours: > 30 %, < 5 %)",
            "large / small",
            f"{ae.viscous_drag_share:.0%} of drag / lift {ae.flexible_lift_change:.1%}, "
            f"drag {ae.flexible_drag_change:.1%}",
            AGREES if ok else DIFFERS,
            "aero",
        )
        f6 = ae.figure6_summary
        add(
            "Figure 6: thrust falls as Δτ1 grows",
            "falls",
            "falls"
            if f6["paper_trend_holds"]
            else f"peaks at Δτ1 = {f6['peak_dtau1_deg']:+.2f}°, falls only above it",
            AGREES if f6["paper_trend_holds"] else DIFFERS,
            "aero",
        )
    sb = _ok(results, "stability", StabilityResult)
    lin = None if sb is None else sb.linear.get("fpm")
    if lin is not None:
        from ._markdown import fmt_roots

        sp, ph, flex = lin.mode("short_period"), lin.mode("phugoid"), lin.flex_modes
        zs = [z for z in lin.zeros_delta_e_to_V if z.real > 0]
        for claim, yes, note in (
            ("§4: short period unstable", bool(sp and not sp.stable),
             fmt_roots(sp.eigenvalues) if sp else ""),
            ("§4: long-period mode unstable", bool(ph and not ph.stable),
             fmt_roots(ph.eigenvalues) if ph else ""),
            (
                "§4: three stable, lightly damped flexible pairs",
                all(f and f.stable for f in flex),
                "ζ = " + ", ".join(f"{m.damping:.3g}" for m in lin.modes
                                   if m.name.startswith("flex")),
            ),
            (
                "§4, Figure 9: right-half-plane zero δe → V",
                lin.rhp_zero,
                ", ".join(f"{complex(z).real:+.3g}" for z in zs) or "none",
            ),
        ):
            add(claim, "yes", f"{'yes' if yes else 'no'} ({note})", AGREES if yes else DIFFERS,
                "stability")
    return rows


# --------------------------------------------------------------------------------------------


def _run_steps(ctx, progress):
    """Every step in `RUN_ORDER`, each rendered right after it ran; returns
    ({name: result or StepError}, {name: Section or None}, {name: seconds})."""
    results, sections, seconds = {}, {}, {}
    by_name = {name: (step, render) for name, step, render in STEPS}
    for i, name in enumerate(RUN_ORDER, 1):
        step, render = by_name[name]
        t0 = time.perf_counter()
        if progress:
            print(f"[{i}/{len(STEPS)}] {name} ...", end="", flush=True, file=sys.stderr)
        try:
            res = step(ctx)
            sec = render(res, ctx)
        except Exception as exc:  # recorded, reported, and the command fails
            res = StepError(name, f"{type(exc).__name__}: {exc}", traceback.format_exc())
            sec = None
        results[name], sections[name] = res, sec
        seconds[name] = round(time.perf_counter() - t0, 2)
        if progress:
            status = "error" if sec is None else "ok"
            print(f" {status} ({seconds[name]:.1f} s)", file=sys.stderr, flush=True)
    return results, sections, seconds


def _section_json(name, res, sec, seconds, out_dir):
    """One section of results.json: the rendered parts, the result's data(), status."""
    if sec is None:
        return {"title": name, "status": "error", "error": res.error, "seconds": seconds,
                "figures": []}
    out = {"title": sec.title}
    for key in ("text", "blocks", "rows", "table"):
        if getattr(sec, key) is not None:
            out[key] = getattr(sec, key)
    out["figures"] = [os.path.relpath(f[0], out_dir) for f in sec.figures]
    out["data"] = res.data()
    out["status"] = "ok"
    out["seconds"] = seconds
    return out


def _write_report(rep, summary, results, sections, out_dir):
    n_diff = sum(r["flag"] == DIFFERS for r in summary)
    rep.text(
        f"One row per result of the paper that this report checks, for the physics-based "
        f"model ({n_diff} of {len(summary)} differ). Flags: {AGREES} (predicted, within 5 % "
        f"or the claim holds), {DIFFERS} (predicted, does not), {CALIBRATED} (fitted to the "
        f"paper), {PAPER_INCONSISTENT} (the paper's own numbers contradict each other). The "
        "sections below give every number."
    )
    rep.table(
        ["result (paper)", "paper", "jaxhsv", "flag", "section"],
        [[r["claim"], r["paper"], r["jaxhsv"], r["flag"], r["where"]] for r in summary],
    )
    line = _render.deflection_line(
        _ok(results, "structure", StructureResult), _ok(results, "flex", FlexResult)
    )
    if line:
        rep.text(line)
    rep.text(_render.parker_line(_ok(results, "parker", ParkerResult)))
    for name, _, _ in STEPS:
        sec, res = sections[name], results[name]
        if sec is None:
            rep.heading(name)
            rep.text(f"**This section failed**: {res.error}")
            continue
        rep.heading(sec.title)
        if sec.text:
            rep.text(sec.text)
        for blk in sec.blocks or []:
            if blk[0] == "h3":
                rep.heading(blk[1], level=3)
            elif blk[0] == "text":
                rep.text(blk[1])
            else:
                rep.table(blk[1], blk[2])
        if sec.rows:
            rep.compare(sec.rows)
        if sec.table:
            rep.table(*sec.table)
        for fig in sec.figures:
            rep.figure(fig[0], fig[1], out_dir, alt=fig[2] if len(fig) > 2 else None)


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
    t_all = time.perf_counter()
    results, sections, seconds = _run_steps(ctx, progress)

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
    summary = _summary_rows(results, vehicle)
    _write_report(rep, summary, results, sections, out_dir)

    out = {
        "version": __version__,
        "quick": quick,
        "vehicle": vehicle,
        "created": datetime.datetime.now().isoformat(timespec="seconds"),
        "summary": summary,
        "sections": {
            name: _section_json(name, results[name], sections[name], seconds[name], out_dir)
            for name, _, _ in STEPS
        },
        "ok": all(sections[name] is not None for name, _, _ in STEPS),
    }
    atomic_write_text(os.path.join(out_dir, "report.md"), rep.to_markdown())
    page = rep.to_html()
    atomic_write_text(os.path.join(out_dir, "report.html"), page)
    problems = html_problems(page, out_dir)
    out["html_problems"] = problems
    if problems and progress:
        print("report.html problems:\n  " + "\n  ".join(problems), file=sys.stderr)
    atomic_write_text(
        os.path.join(out_dir, "results.json"),
        json.dumps(_jsonable(out), indent=2, allow_nan=False),
    )
    return out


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

