"""A surrogate judged by use: trim anchors for the fit, and trims/poles of several models side
by side (docs/data.md §6a).

``trim_anchors(model, points)`` trims the physics-based model at each (Mach, altitude) and
returns its force coefficients at those trim states, in the field layout of a database, for the
``anchors`` argument of ``jaxhsv.fitting.fit`` (the trim-consistency term; docs/data.md section
6a). ``trim_and_poles(models, points)`` trims and linearises every model at every point and
tabulates alpha, delta_e, phi, the short-period and phugoid eigenvalues and the flexible
frequencies, with relative differences against a reference model. Source of the method: ours.
"""

from __future__ import annotations

import numpy as np


#: Table 7 condition (paper Table 7): Mach 8, 85,000 ft.
TABLE7_POINT = (8.0, 85000.0)
#: A few points of the fit's envelope (Mach 7.7-9, 80,000-90,000 ft; scripts/fit_com.py) [ours].
ENVELOPE_POINTS = (
    (7.7, 80000.0),
    (7.7, 90000.0),
    (8.0, 85000.0),
    (8.5, 85000.0),
    (9.0, 80000.0),
    (9.0, 90000.0),
)


def _density(model, h):
    if hasattr(model, "density"):
        return model.density(h)
    from ..atmosphere import us76

    return us76(h).rho


def point_coefficients(model, V, h, alpha, delta_e, phi, eta, eta_dot=None, Q=0.0) -> dict:
    """The seven force coefficients of ``model`` at one state, as a database row would hold them.

    ``C_L = L/(qbar S)``, ..., ``C_M = (M - z_T T)/(qbar S c_ref)``, ``C_Ni = N_i/(qbar S)``
    with the model's reference quantities (``jaxhsv.data.reference_quantities``), exactly the
    definitions of ``jaxhsv.data.generate``.

    Args:
        model: an ``AbstractModel`` with 3 elastic modes. V [ft/s], h [ft], alpha [rad],
            delta_e [rad], phi [-], eta (3,) and eta_dot (3,) [ft*slug^0.5(/s)], Q [rad/s].

    Returns:
        dict of floats: the variables (``Ma``, ``V``, ``h``, ``alpha``, ``Q``, ``delta_e``,
        ``phi``, ``eta1..3``, ``eta_dot1..3``) and ``C_L`` ... ``C_N3``, plus ``regime``.
    """
    import jax.numpy as jnp

    from ..data import reference_quantities

    S, c, zT = reference_quantities(model)
    eta = jnp.asarray(eta, dtype=float)
    eta_dot = jnp.zeros_like(eta) if eta_dot is None else jnp.asarray(eta_dot, dtype=float)
    F = model.forces(V, h, alpha, Q, eta, eta_dot, delta_e, phi)
    qS = 0.5 * float(_density(model, h)) * float(V) ** 2 * S
    N = np.asarray(F.N, dtype=float).reshape(-1)
    out = {
        "Ma": float(V) / float(model.speed_of_sound(h)),
        "V": float(V),
        "h": float(h),
        "alpha": float(alpha),
        "Q": float(Q),
        "delta_e": float(delta_e),
        "phi": float(phi),
        "regime": int(np.asarray(F.regime)),
        "C_L": float(F.L) / qS,
        "C_D": float(F.D) / qS,
        "C_T": float(F.T) / qS,
        "C_M": (float(F.M) - zT * float(F.T)) / (qS * c),
    }
    for i in range(3):
        out[f"eta{i + 1}"] = float(eta[i])
        out[f"eta_dot{i + 1}"] = float(eta_dot[i])
        out[f"C_N{i + 1}"] = float(N[i]) / qS
    return out


def trim_anchors(model, points=(TABLE7_POINT,)) -> tuple[dict, list]:
    """The physics-based model's coefficients at its own trims, for ``fit(anchors=...)``.

    Args:
        model: the model to be fitted (normally ``PhysicsModel(calibrated_vehicle())``).
        points: sequence of (Mach, altitude [ft]); default the Table 7 condition only.

    Returns:
        (anchors, trims): ``anchors`` maps each field of ``point_coefficients`` to an array of
        ``len(points)`` values; ``trims`` the ``TrimResult`` of each point.

    Raises:
        ValueError: a trim did not converge (the message is the trim's).
    """
    from ..analysis import trim

    rows, trims = [], []
    for mach, h in points:
        tr = trim(model, mach=mach, altitude=h)
        if not bool(np.asarray(tr.converged)):
            raise ValueError(f"trim_anchors: no trim at Mach {mach}, {h} ft: {tr.message()}")
        rows.append(
            point_coefficients(model, tr.V, tr.h, tr.alpha, tr.delta_e, tr.phi, np.asarray(tr.eta))
        )
        trims.append(tr)
    anchors = {k: np.asarray([r[k] for r in rows]) for k in rows[0] if k != "regime"}
    return anchors, trims


def _modes_summary(model, tr) -> dict:
    from ..analysis import classify_modes, linearize, poles

    ss = linearize(model, tr)
    by = {m.name: m for m in classify_modes(ss)}

    def eig(name):
        m = by.get(name)
        return [] if m is None else [[float(e.real), float(e.imag)] for e in m.eigenvalues]

    return {
        "poles": [[float(z.real), float(z.imag)] for z in np.asarray(poles(ss))],
        "short_period": eig("short_period"),
        "phugoid": eig("phugoid"),
        "flex_frequencies": [
            float(by[f"flex{i}"].frequency) for i in (1, 2, 3) if f"flex{i}" in by
        ],
    }


def trim_and_poles(models: dict, points=ENVELOPE_POINTS, *, linearize: bool = True) -> dict:
    """Trim (and linearise) every model at every point.

    Args:
        models: ``{name: AbstractModel}``.
        points: sequence of (Mach, altitude [ft]).
        linearize: also the poles, short-period and phugoid eigenvalues, flexible frequencies.

    Returns:
        ``{name: [record per point]}``; a record has ``mach``, ``altitude_ft``, ``converged``,
        ``message``, ``alpha_deg``, ``delta_e_deg``, ``phi``, ``eta`` and (converged and
        ``linearize``) ``poles``, ``short_period``, ``phugoid`` ([re, im] lists) and
        ``flex_frequencies`` [rad/s].
    """
    from ..analysis import trim

    out = {}
    for name, m in models.items():
        recs = []
        for mach, h in points:
            tr = trim(m, mach=mach, altitude=h)
            conv = bool(np.asarray(tr.converged))
            rec = {
                "mach": float(mach),
                "altitude_ft": float(h),
                "converged": conv,
                "message": tr.message(),
                "alpha_deg": float(np.degrees(tr.alpha)),
                "delta_e_deg": float(np.degrees(tr.delta_e)),
                "phi": float(tr.phi),
                "eta": np.asarray(tr.eta).tolist(),
            }
            if conv and linearize:
                rec.update(_modes_summary(m, tr))
            recs.append(rec)
        out[name] = recs
    return out


def relative_differences(rec, ref) -> dict:
    """Relative differences |x - x_ref| / |x_ref| of alpha, delta_e, phi and the unstable
    short-period eigenvalue (the largest real part) between two ``trim_and_poles`` records."""

    def rel(a, b):
        return abs(a - b) / abs(b) if b else abs(a - b)

    out = {k: rel(rec[k], ref[k]) for k in ("alpha_deg", "delta_e_deg", "phi")}
    if rec.get("short_period") and ref.get("short_period"):
        sp = max(e[0] for e in rec["short_period"])
        sp_ref = max(e[0] for e in ref["short_period"])
        out["short_period_unstable"] = rel(sp, sp_ref)
    return out
