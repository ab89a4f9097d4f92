"""Pole-zero map of a linearised model (the paper's Figure 9: delta_e -> V at Table 7)."""

import numpy as np

from ._save import pyplot, save_atomic


def plot_pole_zero(ss, input="delta_e", output="V", path="pole_zero.png", *, title=None,
                   modes=True):
    """Poles (x) of A and transmission zeros (o) from ``input`` to ``output``.

    Args:
        ss: ``jaxhsv.analysis.StateSpace``.
        input: 'delta_e' or 'phi'.
        output: 'V', 'h', 'gamma' or 'alpha'.
        path: output image path (written atomically).
        title: optional title (default "<input> -> <output>").
        modes: annotate the poles with the names from ``classify_modes``.

    Returns:
        ``pathlib.Path`` of the figure.

    References:
        Paper Figure 9.
    """
    from ..analysis import classify_modes, poles, transmission_zeros

    plt = pyplot()
    p = poles(ss)
    z = transmission_zeros(ss, input, output)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    for ax, zoom in zip(axes, (False, True)):
        ax.axhline(0, color="0.7", lw=0.8)
        ax.axvline(0, color="0.7", lw=0.8)
        ax.plot(p.real, p.imag, "x", color="C3", ms=9, mew=2, label="poles")
        if z.size:
            ax.plot(z.real, z.imag, "o", mfc="none", color="C0", ms=9, mew=1.5, label="zeros")
        ax.set_xlabel("real [1/s]")
        ax.set_ylabel("imaginary [rad/s]")
        ax.grid(True, alpha=0.3)
        if zoom:
            rigid = p[np.abs(p) < 10]
            lim = 1.5 * max(1.0, float(np.max(np.abs(rigid)))) if rigid.size else 5
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_title("rigid-body region")
        else:
            ax.set_title(title or f"{input} -> {output}")
            ax.legend(loc="best")
    if modes:
        for md in classify_modes(ss):
            e = md.eigenvalues[0]
            for ax in axes:
                ax.annotate(md.name, (e.real, abs(e.imag)), fontsize=7, xytext=(4, 4),
                            textcoords="offset points")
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
    panels = [(xs[:, 0], "V [ft/s]"), (np.degrees(xs[:, 1]), "alpha [deg]"),
              (np.degrees(xs[:, 3] - xs[:, 1]), "gamma [deg]"), (xs[:, 4], "h [ft]"),
              (np.degrees(us[:, 0]), "delta_e [deg]"), (us[:, 1], "phi [-]")]
    if n_modes:
        panels.append((xs[:, 5::2], "eta [ft slug^0.5]"))
    n = len(panels)
    fig, axes = plt.subplots((n + 1) // 2, 2, figsize=(11, 2.2 * ((n + 1) // 2)),
                             sharex=True, constrained_layout=True)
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
