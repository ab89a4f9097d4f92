"""Maps over Mach x altitude of an envelope of trims and linear models
(docs/analysis.md).

Panels: alpha, delta_e, phi at trim; the short-period pole (its largest real part: the unstable
pole where > 0); the phugoid's largest real part (where it crosses the axis, a contour at 0);
the real part of the rightmost zero of delta_e -> V, gamma, h (right-half-plane, i.e. non-
minimum phase, where > 0). Unconverged points are crossed out and their reasons listed under
the panels, grouped by reason.
"""

import numpy as np

from ._save import pyplot, save_atomic


def _reason_lines(env, max_points=6):
    from ..analysis._envelope import failure_reason_code

    groups = {}
    for i, j in zip(*np.nonzero(~env.converged)):
        groups.setdefault(failure_reason_code(env, i, j), []).append(
            f"M {env.machs[i]:.3g} / {env.altitudes[j] / 1000.0:.4g} kft")
    lines = []
    for reason, pts in groups.items():
        more = f", ... ({len(pts) - max_points} more)" if len(pts) > max_points else ""
        lines.append(f"{len(pts)} point(s) {reason} -- " + "; ".join(pts[:max_points]) + more)
    return lines


def plot_envelope_maps(env, path, *, title=None):
    """Eight maps of a ``LinearEnvelope`` over Mach x altitude, unconverged points marked.

    Args:
        env: ``jaxhsv.analysis.LinearEnvelope`` (from ``linearize_envelope`` or
            ``load_envelope``).
        path: output image path (written atomically).
        title: optional figure title.

    Returns:
        ``pathlib.Path`` of the figure.
    """
    plt = pyplot()
    ok = env.converged
    t = env.trim
    panels = [
        (np.degrees(np.asarray(t.alpha)), "trim α [deg]", False),
        (np.degrees(np.asarray(t.delta_e)), "trim δe [deg]", False),
        (np.asarray(t.phi), "trim φ [-]", False),
        (env.short_period_pole, "short period: max Re λ [1/s]\n(> 0: unstable)", True),
        (env.phugoid_real, "phugoid: max Re λ [1/s]\n(> 0: unstable)", True),
        (env.rightmost_zero(("delta_e", "V")), "rightmost zero δe→V: Re [1/s]\n(> 0: RHP)", True),
        (env.rightmost_zero(("delta_e", "gamma")), "rightmost zero δe→γ: Re [1/s]", True),
        (env.rightmost_zero(("delta_e", "h")), "rightmost zero δe→h: Re [1/s]", True),
    ]
    reasons = _reason_lines(env)
    fig, axes = plt.subplots(2, 4, figsize=(18, 7.5 + 0.25 * len(reasons)),
                             constrained_layout=True)
    M, H = np.meshgrid(env.machs, env.altitudes / 1000.0, indexing="ij")
    for ax, (val, label, signed) in zip(axes.ravel(), panels):
        v = np.where(ok, np.asarray(val, float), np.nan)
        finite = np.isfinite(v)
        kw = {}
        if signed and finite.any():
            lim = float(np.max(np.abs(v[finite])))
            if np.nanmin(v) < 0 < np.nanmax(v):
                kw = {"cmap": "RdBu_r", "vmin": -lim, "vmax": lim}
        if v.shape[0] > 1 and v.shape[1] > 1:
            pc = ax.pcolormesh(M, H, v, shading="nearest", **kw)
            if signed and finite.sum() > 3 and np.nanmin(v) < 0 < np.nanmax(v):
                ax.contour(M, H, np.where(finite, v, np.nan), levels=[0.0], colors="k",
                           linewidths=1.0)
        else:
            pc = ax.scatter(M.ravel(), H.ravel(), c=v.ravel(), s=80, **kw)
        fig.colorbar(pc, ax=ax)
        if (~ok).any():
            ax.scatter(M[~ok], H[~ok], marker="x", color="k", s=40)
        ax.set_xlabel("Mach [-]")
        ax.set_ylabel("altitude [kft]")
        ax.set_title(label, fontsize=10)
    head = f"{env.n_converged} of {ok.size} points trimmed" + (
        " (x: not trimmed, reasons below)" if (~ok).any() else "")
    fig.suptitle(f"{title}: {head}" if title else head)
    if reasons:
        fig.text(0.01, -0.01, "Not trimmed:\n" + "\n".join(reasons), fontsize=8, va="top",
                 ha="left", family="monospace")
    out = save_atomic(fig, path)
    plt.close(fig)
    return out
