"""Mode-shape and beam-distribution figures (the paper's Figure 3 equivalent); matplotlib lazy."""

import numpy as np

from ._save import pyplot as _pyplot, save_atomic as _save_atomic


def plot_mode_shapes(modes, path, *, title=None, n_points=201):
    """Figure 3 equivalent: the elastic mode shapes phi_i(xi) along the body, omega_i in the legend.

    Args:
        modes: a :class:`jaxhsv.structure.Modes` (from ``jaxhsv.structure.modes``).
        path: output image file (extension picks the format; written atomically).
        title: optional title (e.g. which beam: literature or calibrated).
        n_points: samples along the body (>= 2).

    Returns:
        ``pathlib.Path`` of the saved figure.

    Shapes are the mass-normalised phi_i [(slug/ft)^-1/2], positive down (docs/contract.md §1), with
    phi_i(0) > 0; xi is measured from the nose [ft]. The normalisation uses the mass per unit
    length and unit span (slug/ft²), so eta_i is in (slug·ft)^1/2 and phi_i eta_i in ft.
    Source: paper Figure 3, §3.1.
    """
    if int(n_points) < 2:
        raise ValueError(f"n_points={n_points} is outside the valid range [2, inf)")
    plt = _pyplot()
    length = float(modes.length)
    xi = np.linspace(0.0, length, int(n_points))
    phi = np.asarray(modes.phi(xi))
    omega = np.asarray(modes.omega)
    fig, ax = plt.subplots(figsize=(8, 4.8), constrained_layout=True)
    for i in range(phi.shape[-1]):
        ax.plot(
            xi, phi[:, i], lw=2, label=rf"mode {i + 1}: $\omega_{i + 1}$ = {omega[i]:.4f} rad/s"
        )
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlim(0.0, length)
    ax.set_xlabel(r"distance from the nose $\xi$ [ft]")
    ax.set_ylabel(r"$\varphi_i(\xi)$ [(slug/ft)$^{-1/2}$], positive down")
    ax.set_title(
        title or "Elastic mode shapes of the free-free beam (mass-normalised)", fontsize=11
    )
    ax.grid(alpha=0.3)
    # below the axes: inside, the legend would cover modes 2-3 aft of xi = 60 ft
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=9, frameon=False)
    try:
        return _save_atomic(fig, path)
    finally:
        plt.close(fig)


def plot_beam_distributions(beam, path, *, title=None, n_points=201):
    """Mass m(xi) [slug/ft^2] and stiffness EI(xi) [lbf ft^2/ft] of a beam, point masses marked.

    Args:
        beam: a :class:`jaxhsv.structure.Beam`.
        path: output image file (written atomically).
        title: optional title.
        n_points: samples along the body (>= 2).

    Returns:
        ``pathlib.Path`` of the saved figure.
    """
    from ..structure import mass_distribution, stiffness_distribution

    if int(n_points) < 2:
        raise ValueError(f"n_points={n_points} is outside the valid range [2, inf)")
    plt = _pyplot()
    length = float(beam.length)
    xi = np.linspace(0.0, length, int(n_points))
    m = np.asarray(mass_distribution(beam, xi))
    ei = np.asarray(stiffness_distribution(beam, xi))
    fig, ax1 = plt.subplots(figsize=(8, 4.2))
    ax1.plot(xi, m, "C0", lw=2, label="m(ξ) [slug/ft²]")
    ax1.set_xlabel(r"distance from the nose $\xi$ [ft]")
    ax1.set_ylabel("mass per length per span [slug/ft²]", color="C0")
    ax1.set_ylim(bottom=0.0)
    ax2 = ax1.twinx()
    ax2.plot(xi, ei, "C3", lw=2, label="EI(ξ) [lbf·ft²/ft]")
    ax2.set_ylabel("bending stiffness per span [lbf·ft²/ft]", color="C3")
    ax2.set_ylim(bottom=0.0)
    pos, pm = np.asarray(beam.point_positions), np.asarray(beam.point_masses)
    for x, mk in zip(pos, pm):
        ax1.axvline(x, color="k", ls=":", lw=1)
        ax1.annotate(f"{mk:.3g} slug/ft", (x, 0), xytext=(3, 5), textcoords="offset points")
    ax1.set_xlim(0.0, length)
    ax1.grid(alpha=0.3)
    ax1.set_title(title or "Beam mass and stiffness distributions")
    try:
        return _save_atomic(fig, path)
    finally:
        plt.close(fig)
