"""The paper's Figures 7 and 8: curve-fit surfaces over the model's data points.

Figure 7: lift L [lbf/ft] versus alpha and Mach; Figure 8: pitching moment M [lbf*ft/ft] versus
alpha and delta_e. The data points are the model's (e.g. the physics-based model) on a grid;
the surface is the curve-fit model of a ``CoefficientSet`` on a finer grid. Variables not
plotted are held at the paper's Table 7 trim (Mach 8, 85,000 ft, delta_e = 7.9968 deg,
phi = 0.51914, eta from Table 7, eta_dot = 0) unless ``at`` says otherwise. matplotlib is
imported lazily.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from .. import paper as _paper
from ._save import pyplot as _pyplot, save_atomic as _save_atomic


TABLE7_AT = {  # paper Table 7, angles in rad
    "h": _paper.TABLE7["h"],
    "Ma": _paper.TABLE7["mach"],
    "alpha": _paper.TABLE7["alpha_deg"] * math.pi / 180,
    "delta_e": _paper.TABLE7["delta_e_deg"] * math.pi / 180,
    "phi": _paper.TABLE7["phi"],
    **{f"eta{i + 1}": e for i, e in enumerate(_paper.TABLE7["eta"])},
    "eta_dot1": 0.0,
    "eta_dot2": 0.0,
    "eta_dot3": 0.0,
    "Q": 0.0,
}
ALPHA_RANGE = _paper.TABLE1["alpha"]  # paper Table 1
DELTA_E_RANGE = _paper.TABLE1["delta_e"]  # paper Table 1


def _grid(model, xy, levels, at, field):
    from ..data import Design, Variable, generate

    fixed = dict(TABLE7_AT)
    fixed.update(at or {})
    for k in xy:
        fixed.pop(k, None)
    d = Design(
        variables=tuple(Variable(k, *r) for k, r in xy.items()),
        fixed=tuple(fixed.items()),
        method="grid",
        levels=tuple(levels),
    )
    db = generate(model, d, chunk_size=int(np.prod(levels)))
    shape = tuple(levels)
    names = list(xy)
    return (
        db[names[0]].reshape(shape),
        db[names[1]].reshape(shape),
        np.where(db.valid, db[field], np.nan).reshape(shape),
    )


def _com(coeffs, com):
    if com is not None:
        return com
    from ..models.com import CurveFitModel

    consts = dict(coeffs.provenance.get("model_constants", {}))
    allowed = {"S", "c_ref", "z_T", "mass", "Iyy", "omega", "zeta", "g"}
    return CurveFitModel(coeffs, **{k: v for k, v in consts.items() if k in allowed})


def _scale(values):
    """(factor, unit prefix such as '$10^{3}$ ') that brings max |values| below 1000."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if not v.size or np.max(np.abs(v)) == 0:
        return 1.0, ""
    e = int(np.floor(np.log10(np.max(np.abs(v))) / 3)) * 3
    return (10.0**-e, rf"$10^{{{e}}}$ ") if e else (1.0, "")


def _surface_plot(X, Y, Z, Xd, Yd, Zd, labels, title, path, zunit="", view=None):
    """Left: the fit surface over the data points (3-D). Right: cuts at three values of the
    second variable (data points, fit lines), where the fit's quality can actually be read."""
    plt = _pyplot()
    f, suffix = _scale(Zd)
    Z, Zd = np.asarray(Z) * f, np.asarray(Zd) * f
    zlabel = labels[2] + (f" [{suffix}{zunit}]" if zunit or suffix else "")
    fig = plt.figure(figsize=(12.0, 5.0), constrained_layout=True)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    vals = np.ravel(Zd)[np.isfinite(np.ravel(Zd))]
    if vals.size:
        # z-range from the data points (the fit is judged against them); surface parts beyond
        # it are not drawn
        lo, hi = float(vals.min()), float(vals.max())
        pad = 0.08 * (hi - lo) if hi > lo else 1.0
        lo, hi = lo - pad, hi + pad
        Z = np.where((Z >= lo) & (Z <= hi), Z, np.nan)
    ax.plot_surface(X, Y, Z, cmap="viridis", alpha=0.6, linewidth=0, antialiased=True)
    ax.scatter(
        Xd.ravel(),
        Yd.ravel(),
        Zd.ravel(),
        color="k",
        s=10,
        depthshade=False,
        label="physics-based model (data)",
    )
    if vals.size:
        ax.set_zlim(lo, hi)  # after plotting: plot_surface would autoscale it again
    if view is not None:
        ax.view_init(*view)
    ax.set_xlabel(labels[0], labelpad=8)
    ax.set_ylabel(labels[1], labelpad=8)
    ax.set_zlabel(zlabel, labelpad=10)
    ax.tick_params(labelsize=8)
    ax.set_box_aspect(None, zoom=0.85)
    ax.legend(loc="upper left", fontsize=9)
    ax2 = fig.add_subplot(1, 2, 2)
    Yd0 = np.asarray(Yd)
    cols = sorted({0, Yd0.shape[1] // 2, Yd0.shape[1] - 1})
    for c, jd in zip(("C0", "C2", "C3"), cols):
        yv = float(Yd0[0, jd])
        if not np.allclose(Yd0[:, jd], yv):
            continue
        jf = int(np.argmin(np.abs(np.asarray(Y)[0, :] - yv)))
        ax2.plot(
            np.asarray(Xd)[:, jd],
            Zd[:, jd],
            "o",
            color=c,
            ms=5,
            label=f"{labels[1].split(' [')[0]} = {yv:.3g}: model",
        )
        ax2.plot(
            np.asarray(X)[:, jf], np.asarray(Z)[:, jf], "-", color=c, lw=1.5, label="curve fit"
        )
    ax2.set_xlabel(labels[0])
    ax2.set_ylabel(zlabel)
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, ncol=3, loc="upper left")
    ax2.set_title("cuts through the surface", fontsize=10)
    fig.suptitle(title, fontsize=11)
    try:
        _save_atomic(fig, path)
    finally:
        plt.close(fig)
    return pathlib.Path(path)


def _fit_range(coeffs, name, default):
    for k, lo, hi in getattr(coeffs, "ranges", ()) or ():
        if k == name:
            return (float(lo), float(hi))
    return tuple(default)


def plot_lift_fit(
    model, coeffs, path, *, mach=None, at=None, n_data=(9, 7), n_fit=(31, 21), com=None
):
    """Figure 7: lift versus alpha [deg] and Mach, fit surface over the model's points.

    Args:
        model: the data model (``AbstractModel``, e.g. the physics-based model).
        coeffs: the ``CoefficientSet`` whose surface is drawn.
        path: output image (written atomically).
        mach: Mach range [-]; default the Mach range the set was fitted over
            (``coeffs.ranges``), else 7.7-9.0, so the surface is not drawn where it is an
            extrapolation. alpha spans Table 1 (+-5 deg).
        at: overrides of the held variables (``TABLE7_AT``).
        n_data, n_fit: (alpha, Mach) grid sizes of the data points and of the surface.
        com: curve-fit model to draw (default: ``CurveFitModel(coeffs)`` with the constants
            stored in the set's provenance).

    Returns:
        ``pathlib.Path`` of the figure. Source: paper Figure 7.
    """
    mach = _fit_range(coeffs, "Ma", (7.7, 9.0)) if mach is None else tuple(mach)
    xy = {"alpha": ALPHA_RANGE, "Ma": mach}
    Ad, Md, Ld = _grid(model, xy, n_data, at, "L")
    A, Mg, L = _grid(_com(coeffs, com), xy, n_fit, at, "L")
    return _surface_plot(
        np.degrees(A),
        Mg,
        L,
        np.degrees(Ad),
        Md,
        Ld,
        ("α [deg]", "Mach", "lift L"),
        f"Figure 7: lift vs α and Mach {mach[0]:g}–{mach[1]:g}: fit (surface), model (points)",
        path,
        zunit="lbf/ft",
    )


def plot_moment_fit(model, coeffs, path, *, at=None, n_data=(9, 9), n_fit=(31, 31), com=None):
    """Figure 8: pitching moment versus alpha and delta_e [deg] at Mach 8 (``at`` overrides).

    Args and returns as ``plot_lift_fit`` (grids over (alpha, delta_e), Table 1 ranges).
    Source: paper Figure 8.
    """
    xy = {"alpha": ALPHA_RANGE, "delta_e": DELTA_E_RANGE}
    Ad, Ed, Md = _grid(model, xy, n_data, at, "M")
    A, E, M = _grid(_com(coeffs, com), xy, n_fit, at, "M")
    return _surface_plot(
        np.degrees(A),
        np.degrees(E),
        M,
        np.degrees(Ad),
        np.degrees(Ed),
        Md,
        ("α [deg]", "δe [deg]", "pitching moment M"),
        "Figure 8: pitching moment vs α and δe, Mach 8: fit (surface), model (points)",
        path,
        zunit="lbf·ft/ft",
        view=(22, -130),  # from this side the tilted plane is seen face-on, not edge-on
    )


def parity_data(database, coeffs, forces=None):
    """Data and fitted value of every fitted coefficient at the database's valid samples.

    Args:
        database: ``jaxhsv.data.Database`` (or mapping) the set was fitted to.
        coeffs: ``CoefficientSet``.
        forces: subset (default: every force of the set present in the data).

    Returns:
        ``{force: {"data": y, "fit": yhat, "r2": R², "rmse": RMSE}}`` over the valid samples.
    """
    from ..fitting.lsq import valid_mask

    arrays = database.arrays if hasattr(database, "arrays") else dict(database)
    ok = valid_mask(arrays)
    out = {}
    for f in forces or [f for f in coeffs.forces if f in arrays]:
        y = np.asarray(arrays[f], float)
        yhat = np.asarray(coeffs.evaluate(f, arrays, xp=np), float)
        m = ok & np.isfinite(y) & np.isfinite(yhat)
        y, yhat = y[m], yhat[m]
        res = yhat - y
        ss = float(np.sum((y - y.mean()) ** 2)) if y.size else float("nan")
        out[f] = {
            "data": y,
            "fit": yhat,
            "rmse": float(np.sqrt(np.mean(res**2))),
            "r2": 1.0 - float(np.sum(res**2)) / ss if ss else float("nan"),
        }
    return out


def plot_parity(database, coeffs, path, *, forces=None):
    """Parity plots (fitted vs data) of every fitted coefficient, one panel each.

    A 3-D surface hides how well a fit does; these panels show every valid sample with the
    y = x line, R² and RMSE, so the worst fit is visible at a glance.

    Returns:
        ``pathlib.Path`` of the figure.
    """
    plt = _pyplot()
    pdata = parity_data(database, coeffs, forces)
    n = len(pdata)
    ncol = 4
    nrow = max(1, -(-n // ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(11, 2.9 * nrow), constrained_layout=True)
    axes = np.atleast_1d(axes).ravel()
    for ax, (f, d) in zip(axes, pdata.items()):
        y, yh = d["data"], d["fit"]
        if y.size:
            lo, hi = float(min(y.min(), yh.min())), float(max(y.max(), yh.max()))
            ax.plot([lo, hi], [lo, hi], "-", color="0.5", lw=1)
            ax.plot(y, yh, ".", ms=2.5, alpha=0.5, color="C0")
        ax.set_title(f"{f}: R² = {d['r2']:.3f}, RMSE = {d['rmse']:.2g}", fontsize=10)
        ax.set_xlabel("model (data)", fontsize=9)
        ax.set_ylabel("curve fit", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.axis("off")
    fig.suptitle(
        "Curve fit vs physics-based model at every valid database sample (y = x: perfect fit)",
        fontsize=11,
    )
    try:
        _save_atomic(fig, path)
    finally:
        plt.close(fig)
    return pathlib.Path(path)


def plot_fits(model, coeffs, out_dir, *, prefix="fig", mach=None, database=None, **kwargs) -> list:
    """Both figures into ``out_dir``: ``{prefix}7_lift_fit.png`` and ``{prefix}8_moment_fit.png``;
    with ``database`` also ``{prefix}_fit_parity.png`` (`plot_parity`).

    ``mach`` goes to `plot_lift_fit`; ``kwargs`` (``at``, ``com``) to both figure functions.

    Returns:
        list of ``pathlib.Path``.
    """
    out = pathlib.Path(out_dir)
    paths = [
        plot_lift_fit(model, coeffs, out / f"{prefix}7_lift_fit.png", mach=mach, **kwargs),
        plot_moment_fit(model, coeffs, out / f"{prefix}8_moment_fit.png", **kwargs),
    ]
    if database is not None:
        paths.append(plot_parity(database, coeffs, out / f"{prefix}_fit_parity.png"))
    return paths
