"""Pole-zero map of a linearised model (the paper's Figure 9: delta_e -> V at Table 7)."""

import numpy as np

from ._save import pyplot, save_atomic


#: Reader-facing names of the modes from ``jaxhsv.analysis.classify_modes``.
MODE_LABELS = {
    "short_period": "short period",
    "phugoid": "phugoid",
    "altitude": "altitude",
    "flex1": "flexible 1",
    "flex2": "flexible 2",
    "flex3": "flexible 3",
}
#: Reader-facing names of inputs and outputs.
SIGNAL_LABELS = {"delta_e": "δe", "phi": "φ", "V": "V", "h": "h", "gamma": "γ", "alpha": "α"}


def _limits(points, pad=0.25, floor=1e-3, square=True):
    """Symmetric limits that contain every point with its marker (a fraction ``pad`` of the
    span added on each side); ``square`` keeps the two half-widths within a factor 2."""
    pts = np.asarray(points)
    if pts.size == 0:
        return (-1, 1), (-1, 1)
    xr = max(float(np.max(np.abs(pts.real))), floor)
    yr = max(float(np.max(np.abs(pts.imag))), floor)
    if square:
        yr = max(yr, 0.5 * xr)
        xr = max(xr, 0.5 * yr)
    return (-(1 + pad) * xr, (1 + pad) * xr), (-(1 + pad) * yr, (1 + pad) * yr)


def plot_pole_zero(
    ss,
    input="delta_e",
    output="V",
    path="pole_zero.png",
    *,
    title=None,
    modes=True,
    zoom_radius=0.5,
):
    """Poles (x) of A and transmission zeros (o) from ``input`` to ``output``, in three panels.

    Panels: the whole map; the rigid-body region (every pole and zero with modulus < 10,
    markers whole); and a close-up of the slow poles and zeros (modulus < ``zoom_radius``:
    phugoid, altitude mode and the nearby zeros), which sit on one spot at the other scales.
    Poles are labelled with their mode names (``classify_modes``); the right-half-plane zeros
    and the close-up's zeros with their values.

    Args:
        ss: ``jaxhsv.analysis.StateSpace``.
        input: 'delta_e' or 'phi'.
        output: 'V', 'h', 'gamma' or 'alpha'.
        path: output image path (written atomically).
        title: optional title (default "<input> → <output>").
        modes: annotate the poles with the names from ``classify_modes``.
        zoom_radius: modulus [1/s] below which poles and zeros go into the close-up.

    Returns:
        ``pathlib.Path`` of the figure.

    References:
        Paper Figure 9.
    """
    from ..analysis import classify_modes, poles, transmission_zeros

    plt = pyplot()
    p = np.asarray(poles(ss))
    z = np.asarray(transmission_zeros(ss, input, output))
    z = z[np.isfinite(z) & (np.abs(z) < 1e6)] if z.size else z
    fig, grid = plt.subplots(2, 2, figsize=(10, 8.6), constrained_layout=True)
    axes, info = [grid[0, 0], grid[0, 1], grid[1, 0]], grid[1, 1]
    near = lambda v, r: v[np.abs(v) < r]  # noqa: E731
    rigid = np.concatenate([near(p, 10.0), near(z, 10.0)])
    slow = np.concatenate([near(p, zoom_radius), near(z, zoom_radius)])
    lims = [
        _limits(np.concatenate([p, z]), pad=0.12, square=False),
        _limits(rigid, pad=0.2),
        _limits(slow, pad=0.35),
    ]
    sig = f"{SIGNAL_LABELS.get(input, input)} → {SIGNAL_LABELS.get(output, output)}"
    titles = [
        title or f"poles and zeros, {sig}",
        "rigid-body region (|s| < 10)",
        f"close-up: slow poles and zeros (|s| < {zoom_radius:g})",
    ]
    named = classify_modes(ss) if modes else []
    for k, (ax, (xl, yl), ttl) in enumerate(zip(axes, lims, titles)):
        ax.axhline(0, color="0.7", lw=0.8)
        ax.axvline(0, color="0.7", lw=0.8)
        ax.plot(p.real, p.imag, "x", color="C3", ms=10, mew=2, label="poles")
        if z.size:
            ax.plot(z.real, z.imag, "o", mfc="none", color="C0", ms=10, mew=1.6, label="zeros")
        ax.set_xlim(*xl)
        ax.set_ylim(*yl)
        ax.set_xlabel("real part [1/s]", fontsize=10)
        ax.set_ylabel("imaginary part [rad/s]", fontsize=10)
        ax.set_title(ttl, fontsize=11)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=9)
        box = (xl[0] < 0 < xl[1]) and max(abs(xl[0]), abs(xl[1]))
        for md in named:
            label = MODE_LABELS.get(md.name, md.name.replace("_", " "))
            eigs = [complex(e) for e in np.asarray(md.eigenvalues)]
            real_pair = all(abs(e.imag) < 1e-12 for e in eigs)
            shown = eigs if real_pair else [e for e in eigs if e.imag > 0][:1]
            for e in shown:
                inside = xl[0] <= e.real <= xl[1] and yl[0] <= e.imag <= yl[1]
                small = abs(e) < 0.05 * box if box else False
                if not inside or (small and k < 2):
                    continue  # off this panel, or a dot on it: labelled in the close-up
                stab = (
                    ""
                    if not (real_pair and len(eigs) > 1)
                    else (" (unstable)" if e.real > 0 else " (stable)")
                )
                ax.annotate(
                    label + stab,
                    (e.real, e.imag),
                    fontsize=9,
                    xytext=(6, 7),
                    textcoords="offset points",
                    color="C3",
                )
        labelled = []
        for zz in z:
            inside = xl[0] <= zz.real <= xl[1] and yl[0] <= zz.imag <= yl[1]
            if not inside or zz.imag < -1e-12:
                continue
            if any(abs(zz - w) < 0.04 * (xl[1] - xl[0]) for w in labelled):
                continue  # a second label on the same spot would print over the first
            if zz.real > 1e-9 * max(1.0, abs(zz)) or (k == 2 and abs(zz) < zoom_radius):
                labelled.append(zz)
                txt = (
                    f"zero {zz.real:+.3g}"
                    if abs(zz.imag) < 1e-12
                    else f"zeros {zz.real:+.3g} ± {abs(zz.imag):.3g}j"
                )
                ax.annotate(
                    txt,
                    (zz.real, zz.imag),
                    fontsize=9,
                    xytext=(6, -14),
                    textcoords="offset points",
                    color="C0",
                )
        if k == 1 and slow.size:
            ax.annotate(
                "slow poles and zeros:\nsee the close-up",
                (0, 0),
                xytext=(-40, -48),
                textcoords="offset points",
                fontsize=9,
                ha="center",
                color="0.3",
                arrowprops=dict(arrowstyle="->", color="0.5"),
            )
        if k == 0:
            ax.legend(loc="upper right", fontsize=9)
    # the numbers themselves, so that nothing needs reading off the axes
    from ..report._markdown import fmt_roots

    lines = ["poles"]
    for md in named:
        lines.append(
            f"  {MODE_LABELS.get(md.name, md.name)}: {fmt_roots(np.asarray(md.eigenvalues), 4)}"
        )
    lines.append(f"zeros {sig} (|s| < 200)")
    zs = sorted((w for w in z if abs(w) < 200), key=abs)
    for a in range(0, len(zs), 2):
        lines.append("  " + fmt_roots(zs[a : a + 2], 4))
    info.axis("off")
    info.text(
        0.0,
        1.0,
        "\n".join(lines),
        va="top",
        ha="left",
        family="monospace",
        fontsize=9,
        transform=info.transAxes,
    )
    out = save_atomic(fig, path)
    plt.close(fig)
    return out


def plot_response(sim, path, *, title=None):
    """Time histories of a rollout: V, alpha, theta, h, the inputs and (if any) eta_i.

    Args:
        sim: ``jaxhsv.dynamics.SimulationResult`` (unbatched).
        path: output image path (written atomically).
        title: optional title.

    Returns:
        ``pathlib.Path`` of the figure.
    """
    plt = pyplot()
    t = np.asarray(sim.ts)
    xs = np.asarray(sim.xs)
    us = np.asarray(sim.us)
    n_modes = (xs.shape[1] - 5) // 2
    panels = [
        (xs[:, 0], "V [ft/s]"),
        (np.degrees(xs[:, 1]), "alpha [deg]"),
        (np.degrees(xs[:, 3] - xs[:, 1]), "gamma [deg]"),
        (xs[:, 4], "h [ft]"),
        (np.degrees(us[:, 0]), "delta_e [deg]"),
        (us[:, 1], "phi [-]"),
    ]
    if n_modes:
        panels.append((xs[:, 5::2], "eta [ft slug^0.5]"))
    n = len(panels)
    fig, axes = plt.subplots(
        (n + 1) // 2, 2, figsize=(11, 2.2 * ((n + 1) // 2)), sharex=True, constrained_layout=True
    )
    axes = np.asarray(axes).ravel()
    for ax, (y, lab) in zip(axes, panels):
        ax.plot(t, y)
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    for ax in axes[n:]:
        ax.axis("off")
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    if np.isfinite(float(sim.t_exit)):
        for ax in axes[:n]:
            ax.axvline(float(sim.t_exit), color="C3", ls="--", lw=1)
    if title:
        fig.suptitle(title)
    out = save_atomic(fig, path)
    plt.close(fig)
    return out
