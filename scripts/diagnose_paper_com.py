"""The paper's printed COM (Tables 2-6) at the Table 7 state: residuals, term sizes, and a search
for small misprint corrections (docs/data.md "The printed COM,
diagnosed").

    JAX_ENABLE_X64=1 .venv/bin/python scripts/diagnose_paper_com.py [--no-trim]

Prints (1) each equation's residual at the Table 7 state with Parker's reference quantities
(S = c = 17 ft, z_T = 8.36 ft, m = 300 slug/ft, I_yy = 5e5 [parker]: the paper gives none),
(2) each force coefficient's terms, (3) the coefficient each balance equation would need,
(4) for every printed coefficient, the single "small" correction (sign flip, decimal shift
x10^k for k = -4..2, or one changed digit) that best zeroes the equation it enters, and
(5) unless --no-trim, the trim of the set with the corrections found.
"""

import argparse
import itertools

import numpy as np

from jaxhsv import paper as _paper, units
from jaxhsv.atmosphere import us76
from jaxhsv.models import _terms
from jaxhsv.models.com import (
    PARKER_C_REF,
    PARKER_MASS,
    PARKER_S,
    PARKER_Z_T,
    CoefficientSet,
    CurveFitModel,
)


T7 = _paper.TABLE7
G = units.G0


def table7_variables():
    st = us76(T7["h"])
    V = T7["mach"] * float(st.a)
    v = {"Ma": T7["mach"], "V": V, "h": T7["h"], "alpha": np.radians(T7["alpha_deg"]), "Q": 0.0,
         "delta_e": np.radians(T7["delta_e_deg"]), "phi": T7["phi"]}
    for i, e in enumerate(T7["eta"]):
        v[f"eta{i + 1}"] = e
        v[f"eta_dot{i + 1}"] = 0.0
    return v, 0.5 * float(st.rho) * V**2


def contributions(tables, v):
    """{force: {term: coefficient * term value}} at the variables ``v``."""
    out = {}
    for f, tv in tables.items():
        X = _terms.evaluate_terms(tuple(tv), v, xp=np)
        out[f] = {t: float(c * x) for (t, c), x in zip(tv.items(), np.asarray(X))}
    return out


def required(C, v, qbar, m=PARKER_MASS):
    """Coefficient values that make V_dot, alpha_dot, Q_dot and the modal equations zero at
    the Table 7 state (level flight, theta = alpha), given the other printed coefficients."""
    a = v["alpha"]
    qS = qbar * PARKER_S
    D = qS * C["C_D"]
    T_req = D / np.cos(a)  # V_dot = 0
    L_req = m * G - T_req * np.sin(a)  # alpha_dot = 0
    CM_req = -PARKER_Z_T * T_req / (qS * PARKER_C_REF)  # Q_dot = 0
    w2 = np.asarray(_paper.OMEGA) ** 2
    CN_req = w2 * np.asarray(T7["eta"]) / qS  # omega^2 eta = N
    return {"C_T": T_req / qS, "C_L": L_req / qS, "C_M": CM_req,
            **{f"C_N{i + 1}": CN_req[i] for i in range(3)}}


def candidates(c):
    """Small corrections of one printed value: sign, decimal shift, one changed digit."""
    out = {"sign": -c}
    for k in (-4, -3, -2, -1, 1, 2):
        out[f"x1e{k}"] = c * 10.0**k
    s = f"{abs(c):.10g}"
    for i, ch in enumerate(s):
        if not ch.isdigit():
            continue
        for d in "0123456789":
            if d != ch:
                t = s[:i] + d + s[i + 1:]
                out[f"digit {s}->{t}"] = np.sign(c) * float(t)
    return out


def search(tables, v, C, req):
    rows = []
    for f, tv in tables.items():
        if f not in req:
            continue
        X = dict(zip(tv, np.asarray(_terms.evaluate_terms(tuple(tv), v, xp=np))))
        gap = req[f] - C[f]
        for t, c in tv.items():
            for name, new in candidates(c).items():
                after = gap - (new - c) * X[t]
                rows.append((abs(after) / max(abs(req[f]), 1e-12), f, t, c, name, new, after))
    rows.sort()
    return rows, {f: req[f] - C[f] for f in req}


def thrust_combinations(tables, v, C, req, kmax=3):
    """The best set of k = 1..kmax simultaneous small corrections of the C_T row."""
    tv = tables["C_T"]
    terms = list(tv)
    X = np.asarray(_terms.evaluate_terms(tuple(terms), v, xp=np))
    cands = [list(candidates(c).items()) for c in tv.values()]
    deltas = [np.array([(new - c) * X[i] for _, new in cands[i]])
              for i, c in enumerate(tv.values())]
    gap = req["C_T"] - C["C_T"]
    out = []
    for k in range(1, kmax + 1):
        best = None
        for combo in itertools.combinations(range(len(terms)), k):
            rem = np.abs(gap - sum(np.meshgrid(*[deltas[i] for i in combo], indexing="ij")))
            idx = np.unravel_index(np.argmin(rem), rem.shape)
            if best is None or rem[idx] < best[0]:
                best = (float(rem[idx]), [(terms[i], *cands[i][j]) for i, j in zip(combo, idx)])
        out.append((k, *best))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-trim", action="store_true")
    args = ap.parse_args()
    tables = {f: dict(tv) for f, tv in _paper.TABLES_2_6.items()}
    v, qbar = table7_variables()
    con = contributions(tables, v)
    C = {f: sum(t.values()) for f, t in con.items()}
    req = required(C, v, qbar)
    print(f"Table 7 state: V = {v['V']:.2f} ft/s, qbar = {qbar:.1f} psf, qbar S = "
          f"{qbar * PARKER_S:.0f} lbf/ft [parker S = 17]")
    print("\n(1) printed coefficient at Table 7 vs what the balance needs")
    for f in tables:
        extra = ""
        if f.startswith("C_N"):
            extra = f"  (printed / needed = {C[f] / req[f]:.3f})"
        if f not in req:
            print(f"  {f:5s} printed {C[f]:+.5g}   (taken as given: sets the thrust needed)")
            continue
        print(f"  {f:5s} printed {C[f]:+.5g}   needed {req[f]:+.5g}{extra}")
    print("\n(2) term contributions at Table 7 (coefficient x term)")
    for f, t in con.items():
        big = sorted(t.items(), key=lambda kv: -abs(kv[1]))
        print(f"  {f}: " + ", ".join(f"{k} {x:+.4g}" for k, x in big))
    rows, gaps = search(tables, v, C, req)
    print("\n(3) best single corrections per equation (remaining gap / |needed|)")
    for f in req:
        best = [r for r in rows if r[1] == f][:4]
        print(f"  {f}: gap {gaps[f]:+.4g}")
        for rel, _, t, c, name, new, after in best:
            print(f"      {t:10s} {c:+.6g} -> {new:+.6g} ({name}): remaining {after:+.3g} "
                  f"({rel:.1%})")
    print("\n(3b) C_T: best combinations of 1-3 simultaneous corrections")
    for k, rem, changes in thrust_combinations(tables, v, C, req):
        print(f"  {k}: remaining {rem:.4g} ({rem / req['C_T']:.1%} of the needed C_T): "
              + ", ".join(f"{t} {name} -> {new:+.6g}" for t, name, new in changes))
    if args.no_trim:
        return
    # (4) trim of single corrections of C_M (the one equation a single misprint can close)
    import jax.numpy as jnp

    from jaxhsv.analysis import trim

    print("\n(4) trims (Parker constants) of the printed set and of corrected sets")
    base = dict(tables)
    variants = {"as printed": base}
    cm = dict(base["C_M"])
    cm["alpha"] = 11.7904
    variants["C_M^alpha 31.7904 -> 11.7904"] = {**base, "C_M": cm}
    for name, tb in variants.items():
        for mass in (PARKER_MASS, 206.6):
            model = CurveFitModel(CoefficientSet.from_dict(tb), mass=mass)
            r = trim(model, mach=8.0, altitude=85000.0)
            print(f"  {name:30s} m = {mass:6.1f}: result {int(r.result)}, alpha "
                  f"{np.degrees(float(r.alpha)):+.4f} deg, delta_e "
                  f"{np.degrees(float(r.delta_e)):+.4f} deg, phi {float(r.phi):.5f}, eta "
                  f"{np.round(np.asarray(r.eta), 5)}, worst {r.residual_names[int(r.worst)]} "
                  f"{float(jnp.max(jnp.abs(r.residual))):.3g}")


if __name__ == "__main__":
    main()
