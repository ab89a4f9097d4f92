"""Trim map over a Mach x altitude envelope (alpha, delta_e, phi; infeasible points marked)."""

import numpy as np

from ._save import pyplot, save_atomic


def plot_trim_map(envelope, machs, altitudes, path, *, title=None):
    """Three panels of the trim over the envelope; non-converged points hatched and crossed.

    Args:
        envelope: ``TrimResult`` from ``jaxhsv.analysis.trim_envelope`` (fields (n_m, n_h)).
        machs: Mach numbers (n_m,) [-] (or velocities; used as the x axis as given).
        altitudes: altitudes (n_h,) [ft].
        path: output image path (written atomically).
        title: optional figure title.

    Returns:
        ``pathlib.Path`` of the figure.
    """
    plt = pyplot()
    machs = np.asarray(machs, float)
    alts = np.asarray(altitudes, float)
    ok = np.asarray(envelope.result) == 0
    fields = [
        (np.degrees(np.asarray(envelope.alpha)), "alpha [deg]"),
        (np.degrees(np.asarray(envelope.delta_e)), "delta_e [deg]"),
        (np.asarray(envelope.phi), "phi [-]"),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
    M, H = np.meshgrid(machs, alts / 1000.0, indexing="ij")
    for ax, (val, label) in zip(axes, fields):
        v = np.where(ok, val, np.nan)
        if v.shape[0] > 1 and v.shape[1] > 1:
            pc = ax.pcolormesh(M, H, v, shading="nearest")
        else:
            pc = ax.scatter(M.ravel(), H.ravel(), c=v.ravel())
        fig.colorbar(pc, ax=ax, label=label)
        bad = ~ok
        if bad.any():
            ax.scatter(M[bad], H[bad], marker="x", color="k", s=30, label="no trim")
            ax.legend(loc="upper left", fontsize=8)
        ax.set_xlabel("Mach [-]")
        ax.set_ylabel("altitude [kft]")
        ax.set_title(label)
    if title:
        fig.suptitle(title)
    out = save_atomic(fig, path)
    plt.close(fig)
    return out
