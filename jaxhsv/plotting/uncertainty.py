"""Figure of an uncertainty sweep (``jaxhsv uncertainty --plot``; docs/analysis.md).

Panels: the poles of every trimmed sample on the s-plane, coloured by mode, the nominal vehicle's
poles marked (a full view and a zoom on the phugoid and altitude roots near the origin);
histograms of the short-period unstable root, the phugoid's real part, the altitude root, the
first flexible mode's frequency and damping and the second's frequency, the nominal value as a
vertical line.
"""

import numpy as np

from ._save import pyplot, save_atomic


_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown",
            "tab:pink", "tab:olive")


def plot_uncertainty(result, path, *, nominal=None, names=(), title=None):
    """Poles on the s-plane and histograms of the key quantities of a sweep.

    Args:
        result: ``jaxhsv.analysis.SweepResult`` of the samples.
        path: output image path (written atomically).
        nominal: optional one-sample ``SweepResult`` of the nominal vehicle (marked).
        names: the varied parameters (for the title).
        title: optional figure title.

    Returns:
        ``pathlib.Path`` of the figure.
    """
    plt = pyplot()
    ok = np.asarray(result.converged)
    P = np.asarray(result.poles)[ok]
    M = np.asarray(result.pole_mode)[ok]
    fig, axes = plt.subplots(2, 4, figsize=(19, 8.5), constrained_layout=True)
    nom_p = None
    if nominal is not None and bool(np.asarray(nominal.converged)[0]):
        nom_p = np.asarray(nominal.poles)[0]
    slow = [k for k, n in enumerate(result.mode_names) if n in ("phugoid", "altitude")]
    for ax, zoom in ((axes[0, 0], False), (axes[0, 1], True)):
        for k, name in enumerate(result.mode_names):
            sel = M == k
            if zoom and k not in slow:
                continue
            ax.scatter(P[sel].real, P[sel].imag, s=10, alpha=0.5, color=_COLOURS[k % 8],
                       label=name.replace("_", " "), edgecolors="none")
        if nom_p is not None:
            q = nom_p
            if zoom:
                q = q[np.isin(np.asarray(nominal.pole_mode)[0], slow)]
            ax.scatter(q.real, q.imag, marker="x", s=40, linewidths=1.0, color="k",
                       label="nominal", zorder=5)
        ax.axvline(0.0, color="0.5", lw=0.8)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xlabel("Re λ [1/s]")
        ax.set_ylabel("Im λ [rad/s]")
        ax.set_title("phugoid and altitude roots (zoom)" if zoom else
                     f"poles of {int(ok.sum())} trimmed samples", fontsize=10)
        ax.legend(fontsize=7, markerscale=2, loc="best")
    q = result.quantities()
    nq = nominal.quantities() if nominal is not None else {}
    panels = [
        ("short_period_unstable", "short period: max Re λ [1/s]"),
        ("phugoid_real", "phugoid: max Re λ [1/s] (> 0: unstable)"),
        ("altitude_root", "altitude root [1/s]"),
        ("flex1_frequency", "flex 1 frequency [rad/s]"),
        ("flex1_damping", "flex 1 damping [-]"),
        ("flex2_frequency", "flex 2 frequency [rad/s]"),
    ]
    for ax, (key, label) in zip(list(axes[0, 2:]) + list(axes[1]), panels):
        if key not in q:
            ax.set_visible(False)
            continue
        v = np.asarray(q[key], float)[ok]
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=min(40, max(5, v.size // 5)), color="0.6", edgecolor="0.3")
        if key in nq and np.isfinite(nq[key][0]):
            ax.axvline(float(nq[key][0]), color="k", lw=1.5, label="nominal")
            ax.legend(fontsize=7)
        ax.set_title(label, fontsize=10)
        ax.set_ylabel("samples")
        ax.tick_params(axis="x", labelrotation=30)
    head = f"{result.n_converged} of {result.n_samples} samples trimmed"
    if names:
        head += " (varied: " + ", ".join(names) + ")"
    fig.suptitle(f"{title}: {head}" if title else head)
    out = save_atomic(fig, path)
    plt.close(fig)
    return out
