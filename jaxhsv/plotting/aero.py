"""Paper Figures 4-6 from the physics-based model (matplotlib imported lazily).

Figure 4/5: lift and drag vs angle of attack with and without the flexible (unsteady piston +
static deflection) and viscous effects, other variables frozen at the paper's Table 7 trim.
Figure 6: thrust vs the forebody deflection dtau1.
"""

import functools
import pathlib

import numpy as np

from .. import paper as _paper
from ._save import pyplot as _pyplot, save_atomic as _save_atomic


# Frozen condition: paper Table 7 (Mach 8, 85,000 ft) [paper].
MACH, ALT_FT = _paper.TABLE7["mach"], _paper.TABLE7["h"]
DELTA_E_DEG, PHI = _paper.TABLE7["delta_e_deg"], _paper.TABLE7["phi"]
ETA_T7 = _paper.TABLE7["eta"]
# upper ends of Table 1 [paper], to make the unsteady part visible
ETA_DOT_FLEX = tuple(_paper.TABLE1[f"eta_dot{i}"][1] for i in (1, 2, 3))


#: Points per compiled sweep (ours): every sweep of these figures, and the trim point on
#: Figure 6, is padded to a multiple of this, so one compiled program per vehicle-options set
#: serves them all instead of one program per sweep length and one for the single point.
SWEEP_BUCKET = 32


def _forces_batch(model, *args):
    import jax

    return jax.vmap(lambda *a: model.forces(*a))(*args)


@functools.cache
def _batched():
    """The vmapped ``model.forces``, jitted and served from the program store (jaxhsv._compile.aot;
    a warm CLI call loads it instead of tracing the model). Built on first use: importing
    this module stays free of JAX."""
    from .._compile.jit import compiled

    return compiled(_forces_batch, kind="point", store_name="forces_at", inline_under_trace=False)


def forces_at(model, V, h, alpha, Q, eta, eta_dot, delta_e, phi):
    """``model.forces`` at n points in one compiled call shared by every sweep.

    Scalars and (3,) vectors broadcast against the others to n points; the batch is padded
    (repeating the last point) to a multiple of `SWEEP_BUCKET`, so sweeps of different lengths
    reuse one program per model structure. Returns `jaxhsv.models.base.Forces` whose arrays
    have the leading axis n (NumPy).
    """
    import jax
    import jax.numpy as jnp

    scal = [np.asarray(v, float) for v in (V, h, alpha, Q, delta_e, phi)]
    vec = [np.asarray(v, float) for v in (eta, eta_dot)]
    n = max([a.size for a in scal] + [a.size // 3 for a in vec] + [1])
    scal = [np.broadcast_to(a.reshape(-1), (n,)) for a in scal]
    vec = [np.broadcast_to(a.reshape(-1, 3), (n, 3)) for a in vec]
    m = SWEEP_BUCKET * -(-n // SWEEP_BUCKET)
    pad = lambda a: jnp.asarray(np.concatenate([a, np.repeat(a[-1:], m - n, axis=0)]))
    V, h, alpha, Q, delta_e, phi = (pad(a) for a in scal)
    eta, eta_dot = (pad(a) for a in vec)
    f = _batched()(model, V, h, alpha, Q, eta, eta_dot, delta_e, phi)
    return jax.tree_util.tree_map(lambda a: np.asarray(a)[:n], f)


def _sweep(vehicle, alphas, eta, eta_dot):
    """One sweep in alpha of the viscous, unsteady model, and the same forces without skin
    friction from its own breakdown.

    The viscous option only adds a "viscous" category of surface loads (`jaxhsv.models.fpm`:
    no state, regime flag or other force depends on it), so the inviscid model's totals are
    the rigid and unsteady categories of the same evaluation: one compiled program serves the
    four curves of Figures 4-5 and Figure 6 (a second options set would be a second compiled
    program). Tested against the inviscid model itself
    (tests/plotting/test_fpm_figures.py)."""
    from ..atmosphere import us76
    from ..models.fpm import PhysicsModel
    from ..units import DEG
    from ..vehicle import with_options

    model = PhysicsModel(with_options(vehicle, viscous=True, unsteady=True))
    V = MACH * float(us76(ALT_FT).a)
    a = np.asarray(alphas, float)
    f = forces_at(model, V, ALT_FT, a, 0.0, eta, eta_dot, DELTA_E_DEG * DEG, PHI)
    rigid, unsteady = f.breakdown.rigid, f.breakdown.unsteady
    ca, sa = np.cos(a), np.sin(a)
    fx = np.sum(rigid.Fx, axis=-1) + np.sum(unsteady.Fx, axis=-1)
    fz = np.sum(rigid.Fz, axis=-1) + np.sum(unsteady.Fz, axis=-1)
    # steady-inviscid ("rigid") drag of each surface (SURFACE_NAMES), to explain the drag
    Ds = -rigid.Fx * ca[:, None] - rigid.Fz * sa[:, None]
    return {
        "viscous": {"L": f.L, "D": f.D, "regime": f.regime},
        "inviscid": {"L": fx * sa - fz * ca, "D": -fx * ca - fz * sa, "regime": f.regime},
        "D_by_surface": Ds,
    }


def figure4_5_data(vehicle, alpha_deg=None):
    """Lift and drag vs alpha for the four combinations of flexible and viscous effects.

    Args:
        vehicle: `jaxhsv.vehicle.Vehicle`.
        alpha_deg: grid [deg] (default -5..5, Table 1).

    Returns:
        dict with ``alpha_deg`` and, per case (``rigid_inviscid``, ``flexible_inviscid``,
        ``rigid_viscous``, ``flexible_viscous``), ``L`` and ``D`` [lbf/ft] and ``regime``.
        "flexible" = Table 7 eta plus eta_dot at the Table 1 upper ends, unsteady terms on.
    """
    from ..units import DEG

    a = np.linspace(-5, 5, 21) if alpha_deg is None else np.asarray(alpha_deg, float)
    out = {
        "alpha_deg": a,
        "condition": dict(
            mach=MACH,
            altitude_ft=ALT_FT,
            delta_e_deg=DELTA_E_DEG,
            phi=PHI,
            eta=ETA_T7,
            eta_dot=ETA_DOT_FLEX,
        ),
    }
    for flex in (False, True):
        eta = ETA_T7 if flex else (0.0, 0.0, 0.0)
        eta_dot = ETA_DOT_FLEX if flex else (0.0, 0.0, 0.0)
        sw = _sweep(vehicle, a * DEG, eta, eta_dot)
        for visc in ("inviscid", "viscous"):
            out[f"{'flexible' if flex else 'rigid'}_{visc}"] = sw[visc]
        if not flex:
            out["rigid_inviscid"]["D_by_surface"] = sw["D_by_surface"]
    return out


SURFACES = ("upper", "forebody", "nacelle", "aftbody", "elevator")  # jaxhsv.models.fpm order
CASE_LABELS = {
    "rigid_inviscid": "rigid, inviscid",
    "flexible_inviscid": "flexible, inviscid",
    "rigid_viscous": "rigid, viscous",
    "flexible_viscous": "flexible, viscous",
}


def negative_drag_note(data):
    """Why the inviscid drag of Figure 5 goes negative, from the same data the figure plots.

    Returns:
        dict with ``alpha_deg`` of the most negative inviscid drag (or None if it never is),
        ``D`` there [lbf/ft], the per-surface contributions ``by_surface`` [lbf/ft] and
        ``text``: one sentence for the caption.
    """
    a = np.asarray(data["alpha_deg"])
    D = np.asarray(data["rigid_inviscid"]["D"])
    ok = np.isfinite(D)
    if not ok.any() or np.nanmin(D) >= 0:
        return {"alpha_deg": None, "D": None, "by_surface": {}, "push": None, "text": ""}
    i = int(np.nanargmin(np.where(ok, D, np.inf)))
    neg = a[ok & (D < 0)]
    Ds = np.asarray(data["rigid_inviscid"].get("D_by_surface", np.full((len(a), 5), np.nan)))[i]
    by = {n: float(v) for n, v in zip(SURFACES, Ds)}
    text = (
        f"The inviscid drag is negative for α from {neg.min():+.1f}° to {neg.max():+.1f}° "
        f"(least {D[i]:.0f} lbf/ft at α = {a[i]:+.1f}°)"
    )
    push = None
    if np.all(np.isfinite(Ds)):
        push = min(by, key=by.get)
        text += (
            f": there the {push} pressure pushes the vehicle forward by {-by[push]:.0f} "
            "lbf/ft (drag by surface: "
            + ", ".join(f"{n} {v:+.0f}" for n, v in by.items())
            + " lbf/ft)"
        )
        if push == "aftbody":
            text += (
                ". The aftbody is the external nozzle: the exhaust plume's pressure on it "
                "is counted as aerodynamic force, while T (eq. 25) is the internal engine's "
                "momentum and pressure balance"
            )
    return {
        "alpha_deg": float(a[i]),
        "D": float(D[i]),
        "by_surface": by,
        "push": push,
        "text": text + ".",
    }


def plot_figure4_5(vehicle, out_dir, alpha_deg=None, *, data=None):
    """Paper Figures 4 and 5 (lift and drag vs alpha, with/without flexible and viscous).

    Each figure has two panels: the four curves, and below them their differences from the
    rigid inviscid curve (the curves nearly coincide, so the effects are only visible there).
    ``data``: precomputed `figure4_5_data` (skips the sweep).

    Returns:
        (paths: list[pathlib.Path] of the two PNGs, data: dict from `figure4_5_data`).
    """
    plt = _pyplot()
    data = figure4_5_data(vehicle, alpha_deg) if data is None else data
    out_dir = pathlib.Path(out_dir)
    paths = []
    style = {
        "rigid_inviscid": "k-",
        "flexible_inviscid": "C0--",
        "rigid_viscous": "C3-",
        "flexible_viscous": "C1--",
    }
    a = data["alpha_deg"]
    for q, fig_no, label in (("L", 4, "lift L [lbf/ft]"), ("D", 5, "drag D [lbf/ft]")):
        fig, (ax, axd) = plt.subplots(
            2,
            1,
            figsize=(8, 6.4),
            sharex=True,
            gridspec_kw={"height_ratios": (3, 2)},
            constrained_layout=True,
        )
        ref = np.asarray(data["rigid_inviscid"][q])
        for k, st in style.items():
            y = np.asarray(data[k][q])
            ax.plot(a, y, st, lw=1.8, label=CASE_LABELS[k])
            if k != "rigid_inviscid":
                axd.plot(a, y - ref, st, lw=1.8, label=CASE_LABELS[k] + " − rigid, inviscid")
        ax.axhline(0, color="0.6", lw=0.8)
        axd.axhline(0, color="0.6", lw=0.8)
        ax.set_ylabel(label)
        axd.set_ylabel(f"Δ{q} from rigid inviscid [lbf/ft]")
        axd.set_xlabel("angle of attack α [deg]")
        ax.set_title(f"Figure {fig_no} equivalent: Mach 8, 85,000 ft, Table 7 δe and φ")
        for x in (ax, axd):
            x.grid(alpha=0.3)
        ax.legend(fontsize=9, loc="upper left" if q == "L" else "upper center")
        axd.legend(fontsize=8, loc="best")
        if q == "D":
            note = negative_drag_note(data)
            if note["alpha_deg"] is not None:
                ax.annotate(
                    f"inviscid D < 0:\n{note['push'] or 'see caption'} pressure",
                    (note["alpha_deg"], note["D"]),
                    xytext=(0.62, 0.12),
                    textcoords="axes fraction",
                    fontsize=9,
                    arrowprops=dict(arrowstyle="->", color="0.3"),
                )
        try:
            name = f"figure{fig_no}_{'lift' if q == 'L' else 'drag'}.png"
            paths.append(_save_atomic(fig, out_dir / name))
        finally:
            plt.close(fig)
    return paths, data


def figure6_data(vehicle, dtau1_deg=None):
    """Thrust vs the forebody deflection dtau1 at the Table 7 condition.

    dtau1 is produced by the minimum-norm eta = dtau1 Phi1/|Phi1|^2 (which also changes dtau2
    by Phi2 . eta; reported). Returns dict with ``dtau1_deg``, ``dtau2_deg``, ``T`` [lbf/ft],
    ``mdot`` [slug/(s ft)], ``regime``.
    """
    from ..atmosphere import us76
    from ..models.fpm import PhysicsModel
    from ..units import DEG

    d = np.linspace(-3, 3, 25) if dtau1_deg is None else np.asarray(dtau1_deg, float)
    model = PhysicsModel(vehicle)
    Phi1 = np.asarray(model.modes.Phi1)
    etas = (d * DEG)[:, None] * Phi1[None, :] / (Phi1 @ Phi1)
    V = MACH * float(us76(ALT_FT).a)
    f = forces_at(model, V, ALT_FT, _paper.TABLE7["alpha_deg"] * DEG, 0.0, etas, np.zeros(3),
                  DELTA_E_DEG * DEG, PHI)
    T, mdot, dt2, reg = f.T, f.breakdown.engine.mdot, f.breakdown.dtau2, f.regime
    return {
        "dtau1_deg": d,
        "dtau2_deg": np.asarray(dt2) / DEG,
        "T": np.asarray(T),
        "mdot": np.asarray(mdot),
        "regime": np.asarray(reg),
    }


def figure6_summary(data):
    """The Figure 6 claims (peak, trend on each side, Δτ2 coupling) from the plotted data.

    The report text, the README row and the figure's annotation all quote these numbers, so
    text and curve cannot disagree.

    Args:
        data: dict from `figure6_data`.

    Returns:
        dict: ``peak_dtau1_deg``, ``peak_T`` [lbf/ft]; ``T_at_zero``; ``slope_at_zero``
        [lbf/ft per deg] (central difference at Δτ1 = 0, or None); ``ends`` ((Δτ1, T) at
        both ends); ``rises_below_peak`` / ``falls_above_peak`` (strictly monotone on each
        side); ``dtau2_per_dtau1`` (the coupling of the minimum-norm η); ``n_out_of_table1``
        (points carrying OUT_OF_TABLE1_RANGE); ``paper_trend_holds`` (the paper: T falls as
        Δτ1 grows, everywhere on the sweep); ``text`` (one paragraph).
    """
    from .._contracts.results import Regime

    d = np.asarray(data["dtau1_deg"], float)
    T = np.asarray(data["T"], float)
    reg = np.asarray(data["regime"]).astype(np.int64)
    ok = np.isfinite(T)
    if not ok.any():
        return {"text": "No finite thrust on the sweep.", "paper_trend_holds": False}
    dd, TT = d[ok], T[ok]
    k = int(np.argmax(TT))
    rises = bool(np.all(np.diff(TT[: k + 1]) > 0))
    falls = bool(np.all(np.diff(TT[k:]) < 0))
    i0 = int(np.argmin(np.abs(dd)))
    slope0 = None
    if 0 < i0 < len(dd) - 1 and abs(dd[i0]) < 1e-12:
        slope0 = float((TT[i0 + 1] - TT[i0 - 1]) / (dd[i0 + 1] - dd[i0 - 1]))
    d2 = np.asarray(data.get("dtau2_deg", np.full_like(d, np.nan)), float)[ok]
    coupling = float(np.polyfit(dd, d2, 1)[0]) if np.all(np.isfinite(d2)) else float("nan")
    n_out = int(np.sum(ok & ((reg & int(Regime.OUT_OF_TABLE1_RANGE)) != 0)))
    holds = k == 0 and falls
    out = {
        "peak_dtau1_deg": float(dd[k]),
        "peak_T": float(TT[k]),
        "T_at_zero": float(TT[i0]) if abs(dd[i0]) < 1e-12 else None,
        "slope_at_zero": slope0,
        "ends": [[float(dd[0]), float(TT[0])], [float(dd[-1]), float(TT[-1])]],
        "rises_below_peak": rises,
        "falls_above_peak": falls,
        "dtau2_per_dtau1": coupling,
        "n_out_of_table1": n_out,
        "n_points": int(ok.sum()),
        "paper_trend_holds": bool(holds),
    }
    if holds:
        trend = (
            f"T falls monotonically as Δτ1 grows, from {TT[0]:.1f} lbf/ft at "
            f"Δτ1 = {dd[0]:+.2f}° to {TT[-1]:.1f} at {dd[-1]:+.2f}°, as the paper's "
            "Figure 6 shows."
        )
    elif k == len(dd) - 1:
        trend = (
            f"T rises over the whole sweep, from {TT[0]:.1f} lbf/ft at Δτ1 = {dd[0]:+.2f}° "
            f"to {TT[-1]:.1f} at {dd[-1]:+.2f}°: the opposite of the paper's Figure 6."
        )
    else:
        trend = (
            f"T peaks at Δτ1 = {dd[k]:+.2f}° ({TT[k]:.1f} lbf/ft); it "
            f"{'rises' if rises else 'changes'} with Δτ1 below the peak (from {TT[0]:.1f} "
            f"lbf/ft at {dd[0]:+.2f}°) and {'falls' if falls else 'changes'} above it (to "
            f"{TT[-1]:.1f} at {dd[-1]:+.2f}°). The paper's 'thrust falls as Δτ1 grows' "
            f"holds here only for Δτ1 > {dd[k]:+.2f}°."
        )
    if out["T_at_zero"] is not None:
        trend += f" At Δτ1 = 0 (rigid), T = {out['T_at_zero']:.1f} lbf/ft"
        trend += f", slope {slope0:+.1f} lbf/ft per degree." if slope0 is not None else "."
    trend += (
        f" Δτ2 moves with Δτ1 ({coupling:+.3f}° per degree, from the minimum-norm η that "
        f"produces each Δτ1). {n_out} of {int(ok.sum())} points have η outside the paper's "
        "Table 1 ranges (hollow markers)."
    )
    out["text"] = trend
    return out


def plot_figure6(
    vehicle, out_dir, dtau1_deg=None, *, trim_point=None, paper_dtau1_deg=None, data=None
):
    """Paper Figure 6 (thrust vs Δτ1) with its claims marked.

    Filled markers: η inside the paper's Table 1 ranges; hollow: outside (regime
    OUT_OF_TABLE1_RANGE). The peak from `figure6_summary` is annotated; the top axis gives the
    Δτ2 that comes with each Δτ1.

    Args:
        vehicle: `jaxhsv.vehicle.Vehicle`.
        out_dir: output folder.
        dtau1_deg: sweep [deg] (default -3..3).
        trim_point: optional (Δτ1 [deg], T [lbf/ft]) of the model's own trim, drawn as a star.
        paper_dtau1_deg: optional Δτ1 the paper quotes at its trim (§3.1), drawn as a line.
        data: precomputed `figure6_data` (skips the sweep).

    Returns:
        (path, data from `figure6_data`).
    """
    from .._contracts.results import Regime

    plt = _pyplot()
    data = figure6_data(vehicle, dtau1_deg) if data is None else data
    summ = figure6_summary(data)
    d, T = np.asarray(data["dtau1_deg"]), np.asarray(data["T"])
    out_of = (np.asarray(data["regime"]).astype(np.int64) & int(Regime.OUT_OF_TABLE1_RANGE)) != 0
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    ax.plot(d, T, "-", color="C0", lw=1.2)
    ax.plot(d[~out_of], T[~out_of], "o", color="C0", ms=6, label="η inside Table 1 ranges")
    ax.plot(
        d[out_of], T[out_of], "o", mfc="white", color="C0", ms=6, label="η outside Table 1 ranges"
    )
    if summ.get("peak_dtau1_deg") is not None:
        ax.annotate(
            f"peak: Δτ1 = {summ['peak_dtau1_deg']:+.2f}°, T = {summ['peak_T']:.1f}",
            (summ["peak_dtau1_deg"], summ["peak_T"]),
            xytext=(0, -40),
            textcoords="offset points",
            ha="center",
            fontsize=9,
            arrowprops=dict(arrowstyle="->", color="0.3"),
        )
    if trim_point is not None and all(np.isfinite(trim_point)):
        ax.plot(
            *trim_point,
            "*",
            color="C3",
            ms=14,
            zorder=5,
            label=f"jaxhsv trim (Δτ1 = {trim_point[0]:+.3f}°)",
        )
    if paper_dtau1_deg is not None:
        ax.axvline(
            paper_dtau1_deg,
            color="0.4",
            ls="--",
            lw=1,
            label=f"paper's Δτ1 at its trim ({paper_dtau1_deg:+.5g}°)",
        )
    k = summ.get("dtau2_per_dtau1")
    if k is not None and np.isfinite(k) and abs(k) > 1e-9:
        sec = ax.secondary_xaxis("top", functions=(lambda x: k * x, lambda y: y / k))
        sec.set_xlabel(r"$\Delta\tau_2$ that comes with it [deg]")
    ax.set_xlabel(r"forebody deflection $\Delta\tau_1$ [deg] (> 0 adds to the forebody incidence)")
    ax.set_ylabel("thrust T [lbf/ft]")
    ax.set_title("Figure 6 equivalent: Mach 8, 85,000 ft, Table 7 α, δe, φ", fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9, loc="lower center")
    try:
        path = _save_atomic(fig, pathlib.Path(out_dir) / "figure6_thrust_dtau1.png")
    finally:
        plt.close(fig)
    return path, data
