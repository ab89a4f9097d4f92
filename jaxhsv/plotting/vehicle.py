"""Picture of the vehicle outline with panels, CG, engine and elevator (matplotlib, lazy)."""

import numpy as np

from ._save import save_atomic as _save_atomic


def plot_vehicle(vehicle, path, delta_e=0.0):
    """Draw the outline, the panels, the CG, the engine duct/thrust line and the elevator.

    Args:
        vehicle: `jaxhsv.vehicle.Vehicle`.
        path: output image path (written atomically).
        delta_e: elevator deflection to draw [rad].

    Returns:
        ``pathlib.Path`` of the saved figure.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..vehicle import geometry

    g = geometry(vehicle)
    pts = np.asarray(g.outline_geo)
    fig, ax = plt.subplots(figsize=(10, 3.6))
    colors = {"upper": "C0", "forebody": "C1", "nacelle": "C2", "aftbody": "C3"}
    for name, sf in g.surfaces.items():
        s, e = np.asarray(sf["start"]), np.asarray(sf["end"])
        ax.plot([s[0], e[0]], [s[1], e[1]], color=colors[name], lw=2.5, label=name)
        c = 0.5 * (s + e)
        nb = np.asarray(sf["normal"])
        # the outward unit normal of the panel, drawn 4 ft long: the direction its pressure
        # force acts against
        ax.annotate(
            "",
            xy=(c[0] - 4 * nb[0], c[1] + 4 * nb[1]),
            xytext=(c[0], c[1]),
            arrowprops=dict(arrowstyle="->", color=colors[name]),
        )
    ax.plot(
        [],
        [],
        color="0.3",
        marker=r"$\rightarrow$",
        ls="none",
        ms=12,
        label="outward panel normal (4 ft)",
    )
    # engine duct: inlet, exit plane
    ax.plot([pts[1, 0], pts[2, 0]], [pts[1, 1], pts[2, 1]], "k--", lw=1)
    ax.plot([pts[3, 0], pts[4, 0]], [pts[3, 1], pts[4, 1]], "k--", lw=1, label="inlet / exit")
    zt = float(g.z_thrust + vehicle.z_cg)
    ax.plot(
        [float(vehicle.L_f), float(vehicle.L_f + vehicle.L_n)],
        [zt, zt],
        "m:",
        lw=1.5,
        label="thrust line",
    )
    xh, zh, ce = float(vehicle.x_hinge), float(vehicle.z_hinge), float(vehicle.c_e)
    ax.plot(
        [xh, xh + ce * np.cos(delta_e)],
        [zh, zh + ce * np.sin(delta_e)],
        color="C4",
        lw=3,
        label="elevator",
    )
    ax.plot(float(vehicle.x_cg), float(vehicle.z_cg), "ko", ms=7, label="CG")
    ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\xi$ aft of nose [ft]")
    ax.set_ylabel(r"$\zeta$ down [ft]")
    ax.set_title(
        "vehicle outline, drawn to scale (equal axes), "
        f"τ2 = {float(g.tau_2) * 180 / np.pi:.3f}° by closure",
        fontsize=11,
    )
    ax.margins(y=0.25)
    ax.legend(fontsize=8, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.3))
    try:
        return _save_atomic(fig, path)
    finally:
        plt.close(fig)
