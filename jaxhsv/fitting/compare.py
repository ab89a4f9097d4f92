"""Fitted versus paper: coefficients side by side, fit quality, and Table 7 trim checks.

``compare(fitted, reference)`` returns a dict and a markdown table: each coefficient of each
force with both values, the sign agreement flag and the ratio; fit quality (R^2, RMSE, fitting
error on training and held-out data) next to the paper's quoted fitting errors (section 3.3).
``table7_check(models)`` trims each model at the paper's Table 7 condition (Mach 8, 85,000 ft)
with ``jaxhsv.analysis.trim`` and reports the trim against Table 7 and, where
``jaxhsv.analysis.linearize`` exists, the poles; it also reports the raw state derivative of
each model *at* the Table 7 trim point (how far a model is from trimming there -- for the
paper's own coefficient set, docs/contract.md §9).
"""

from __future__ import annotations

import math

import numpy as np

from .. import paper as _paper
from ..models.com import PAPER_FITTING_ERRORS, CoefficientSet, paper_coefficients


TABLE7 = dict(_paper.TABLE7)  # paper Table 7 (Mach 8, 85,000 ft; angles in deg)


def compare(fitted: CoefficientSet, reference: CoefficientSet | None = None) -> dict:
    """Coefficient-by-coefficient comparison of two sets (default reference: the paper's).

    Args:
        fitted: e.g. the set fitted to the physics-based model.
        reference: default ``paper_coefficients()``.

    Returns:
        dict with ``"coefficients"``: ``{force: [{"term", "fitted", "paper", "sign_agrees",
        "ratio"}]}`` (terms of either set; a term missing in one set has value None);
        ``"sign_agreement"``: ``{force: fraction of shared terms with the same sign}`` and
        ``"overall"``; ``"quality"``: ``{force: {"fitted_train", "fitted_test",
        "paper_fitting_error"}}``; and ``"markdown"``: the tables as text.
    """
    ref = paper_coefficients() if reference is None else reference
    fd, rd = fitted.as_dict(), ref.as_dict()
    fstats = fitted.stats
    out = {"coefficients": {}, "sign_agreement": {}, "quality": {}}
    n_same = n_shared = 0
    for f in [f for f in ref.forces if f in fd] + [f for f in fitted.forces if f not in rd]:
        a, b = fd.get(f, {}), rd.get(f, {})
        rows = []
        same = shared = 0
        for t in list(b) + [t for t in a if t not in b]:
            x, y = a.get(t), b.get(t)
            row = {"term": t, "fitted": x, "paper": y, "sign_agrees": None, "ratio": None}
            if x is not None and y is not None:
                row["sign_agrees"] = bool(np.sign(x) == np.sign(y))
                row["ratio"] = x / y if y != 0 else None
                shared += 1
                same += row["sign_agrees"]
            rows.append(row)
        out["coefficients"][f] = rows
        out["sign_agreement"][f] = same / shared if shared else None
        n_same += same
        n_shared += shared
        st = fstats.get(f, {})
        out["quality"][f] = {
            "fitted_train": _pick(st.get("train")),
            "fitted_test": _pick(st.get("test")),
            "n_excluded": st.get("n_excluded"),
            "paper_fitting_error": PAPER_FITTING_ERRORS.get(f),
        }
    out["sign_agreement"]["overall"] = n_same / n_shared if n_shared else None
    out["markdown"] = _markdown(out)
    return out


def _pick(st):
    if not st:
        return None
    return {k: st.get(k) for k in ("n", "r2", "rmse", "max_error", "fitting_error", "nrmse")}


def _fmt(x, nd=6):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if not math.isfinite(x):
        return str(x)
    return f"{x:.{nd}g}"


def _markdown(d) -> str:
    lines = [
        "### Fit quality (coefficients, dimensionless)",
        "",
        "| force | R² train | R² test | RMSE train | RMSE test | max err train | fitting error "
        "(ours, √(SSE/(n−p))) | paper's fitting error |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for f, q in d["quality"].items():
        tr, te = q["fitted_train"] or {}, q["fitted_test"] or {}
        lines.append(
            f"| {f} | {_fmt(tr.get('r2'))} | {_fmt(te.get('r2'))} | {_fmt(tr.get('rmse'), 4)} | "
            f"{_fmt(te.get('rmse'), 4)} | {_fmt(tr.get('max_error'), 4)} | "
            f"{_fmt(tr.get('fitting_error'), 4)} | {_fmt(q['paper_fitting_error'], 4)} |"
        )
    lines += ["", "### Coefficients, fitted vs paper (Tables 2-6)", ""]
    for f, rows in d["coefficients"].items():
        sa = d["sign_agreement"][f]
        lines += [
            f"**{f}** (same sign: {_fmt(None if sa is None else 100 * sa, 3)} %)",
            "",
            "| term | fitted | paper | same sign | fitted/paper |",
            "|---|---|---|---|---|",
        ]
        for r in rows:
            lines.append(
                f"| {r['term']} | {_fmt(r['fitted'])} | {_fmt(r['paper'])} | "
                f"{_fmt(r['sign_agrees'])} | {_fmt(r['ratio'], 3)} |"
            )
        lines.append("")
    ov = d["sign_agreement"]["overall"]
    lines.append(
        f"Overall sign agreement: {_fmt(None if ov is None else 100 * ov, 3)} % of shared terms."
    )
    return "\n".join(lines) + "\n"


def table7_state(n_modes: int = 3, speed_of_sound=None):
    """The paper's Table 7 trim as (x, u) arrays (docs/contract.md §1 state order); V from
    ``speed_of_sound(85,000 ft)`` (default US76)."""
    import jax.numpy as jnp

    if speed_of_sound is None:
        from ..atmosphere import us76

        speed_of_sound = lambda h: us76(h).a
    a = float(speed_of_sound(TABLE7["h"]))
    al = math.radians(TABLE7["alpha_deg"])
    x = [8.0 * a, al, 0.0, al, TABLE7["h"]]
    for i in range(n_modes):
        x += [TABLE7["eta"][i] if i < 3 else 0.0, 0.0]
    u = [math.radians(TABLE7["delta_e_deg"]), TABLE7["phi"]]
    return jnp.asarray(x), jnp.asarray(u)


def table7_check(models: dict, *, trim: bool = True, linearize: bool = True) -> dict:
    """Trim every model at the Table 7 condition and compare with Table 7.

    Args:
        models: ``{name: AbstractModel}`` (e.g. fpm, fitted-com, paper-com).
        trim: trim each model (else only the state derivative at the Table 7 point).
        linearize: also compute poles of converged trims (``jaxhsv.analysis.linearize``).

    Returns:
        ``{name: {"xdot_at_table7": [...], "trim": {...} or {"error": str}, "poles": [...]}}``
        and ``"markdown"``. ``xdot_at_table7`` is the state derivative at the paper's trim point
        (zero for a model that reproduces it).
    """
    from ..dynamics import eom

    out = {}
    for name, m in models.items():
        rec = {}
        x, u = table7_state(m.n_modes, m.speed_of_sound)
        rec["xdot_at_table7"] = np.asarray(eom(m, x, u)).tolist()
        if not trim:
            out[name] = rec
            continue
        try:
            from ..analysis import trim as trim_fn

            tr = trim_fn(m, mach=TABLE7["mach"], altitude=TABLE7["h"])
        except Exception as exc:  # trim unavailable or raised: report, never hide
            rec["trim"] = {"error": f"{type(exc).__name__}: {exc}"}
            out[name] = rec
            continue
        code = int(np.asarray(tr.result))
        rec["trim"] = {
            "result": code,
            "message": tr.message() if hasattr(tr, "message") else "",
            "alpha_deg": float(np.degrees(tr.alpha)),
            "delta_e_deg": float(np.degrees(tr.delta_e)),
            "phi": float(tr.phi),
            "eta": np.asarray(tr.eta).tolist(),
            "residual_norm": float(tr.residual_norm),
        }
        rec["poles"] = None
        if linearize and code == 0:
            try:
                from ..analysis import linearize as lin, poles

                p = np.asarray(poles(lin(m, tr)))
                rec["poles"] = [[float(z.real), float(z.imag)] for z in p]
            except Exception as exc:
                rec["poles_error"] = f"{type(exc).__name__}: {exc}"
        out[name] = rec
    out["markdown"] = _trim_markdown(out)
    return out


def _trim_markdown(d) -> str:
    lines = [
        "| model | trim | α [deg] | δe [deg] | φ | η1 | η2 | η3 | ‖scaled residual‖ |",
        "|---|---|---|---|---|---|---|---|---|",
        f"| paper Table 7 | - | {TABLE7['alpha_deg']} | {TABLE7['delta_e_deg']} | "
        f"{TABLE7['phi']} | " + " | ".join(str(e) for e in TABLE7["eta"]) + " | - |",
    ]
    for name, rec in d.items():
        if name == "markdown":
            continue
        t = rec.get("trim")
        if t is None:
            xd = rec["xdot_at_table7"]
            lines.append(
                f"| {name} | not trimmed; xdot at Table 7: Vdot = {_fmt(xd[0], 4)} ft/s², "
                f"alphadot = {_fmt(xd[1], 4)} rad/s, Qdot = {_fmt(xd[2], 4)} rad/s² "
                "| | | | | | | |"
            )
            continue
        if "error" in t:
            lines.append(f"| {name} | error: {t['error'][:80]} | | | | | | | |")
            continue
        if t["result"] != 0:
            t = dict(t, message=t["message"].replace("|", "/"))
        eta = list(t.get("eta", [])) + [None] * 3
        lines.append(
            f"| {name} | {'converged' if t['result'] == 0 else 'NOT converged, code ' + str(t['result'])} | {_fmt(t['alpha_deg'], 5)} | "
            f"{_fmt(t['delta_e_deg'], 5)} | {_fmt(t['phi'], 5)} | {_fmt(eta[0], 4)} | "
            f"{_fmt(eta[1], 4)} | {_fmt(eta[2], 4)} | {_fmt(t['residual_norm'], 3)} |"
        )
    return "\n".join(lines) + "\n"
