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

from .. import _paper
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


def _surface_plot(X, Y, Z, Xd, Yd, Zd, labels, title, path):
    plt = _pyplot()
    fig = plt.figure(figsize=(7.0, 5.2))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot_surface(X, Y, Z, cmap="viridis", alpha=0.65, linewidth=0, antialiased=True)
    ax.scatter(Xd.ravel(), Yd.ravel(), Zd.ravel(), color="k", s=8, label="model data")
    vals = np.concatenate([np.ravel(Z), np.ravel(Zd)])
    vals = vals[np.isfinite(vals)]
    if vals.size:
        lo, hi = float(vals.min()), float(vals.max())
        pad = 0.05 * (hi - lo) if hi > lo else 1.0
        ax.set_zlim(lo - pad, hi + pad)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_zlabel(labels[2])
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    try:
        _save_atomic(fig, path)
    finally:
        plt.close(fig)
    return pathlib.Path(path)


def plot_lift_fit(
    model, coeffs, path, *, mach=(7.0, 9.0), at=None, n_data=(9, 7), n_fit=(31, 21), com=None
):
    """Figure 7: lift versus alpha [deg] and Mach, fit surface over the model's points.

    Args:
        model: the data model (``AbstractModel``, e.g. the physics-based model).
        coeffs: the ``CoefficientSet`` whose surface is drawn.
        path: output image (written atomically).
        mach: Mach range [-]; alpha spans Table 1 (+-5 deg).
        at: overrides of the held variables (``TABLE7_AT``).
        n_data, n_fit: (alpha, Mach) grid sizes of the data points and of the surface.
        com: curve-fit model to draw (default: ``CurveFitModel(coeffs)`` with the constants
            stored in the set's provenance).

    Returns:
        ``pathlib.Path`` of the figure. Source: paper Figure 7.
    """
    xy = {"alpha": ALPHA_RANGE, "Ma": tuple(mach)}
    Ad, Md, Ld = _grid(model, xy, n_data, at, "L")
    A, Mg, L = _grid(_com(coeffs, com), xy, n_fit, at, "L")
    return _surface_plot(
        np.degrees(A),
        Mg,
        L,
        np.degrees(Ad),
        Md,
        Ld,
        ("alpha [deg]", "Mach", "L [lbf/ft]"),
        "Lift vs alpha and Mach: curve fit (surface) and model (points)",
        path,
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
        ("alpha [deg]", "delta_e [deg]", "M [lbf ft/ft]"),
        "Pitching moment vs alpha and delta_e: curve fit and model",
        path,
    )


def plot_fits(model, coeffs, out_dir, *, prefix="fig", **kwargs) -> list:
    """Both figures into ``out_dir``: ``{prefix}7_lift_fit.png`` and ``{prefix}8_moment_fit.png``.

    ``kwargs`` (``at``, ``com``) are passed to both figure functions.

    Returns:
        list of ``pathlib.Path``.
    """
    out = pathlib.Path(out_dir)
    return [
        plot_lift_fit(model, coeffs, out / f"{prefix}7_lift_fit.png", **kwargs),
        plot_moment_fit(model, coeffs, out / f"{prefix}8_moment_fit.png", **kwargs),
    ]
