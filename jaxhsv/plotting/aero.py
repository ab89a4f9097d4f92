"""Paper Figures 4-6 from the physics-based model (matplotlib imported lazily).

Figure 4/5: lift and drag vs angle of attack with and without the flexible (unsteady piston +
static deflection) and viscous effects, other variables frozen at the paper's Table 7 trim.
Figure 6: thrust vs the forebody deflection dtau1.
"""

import pathlib

import numpy as np

from .. import _paper
from .vehicle import _save_atomic


# Frozen condition: paper Table 7 (Mach 8, 85,000 ft) [paper].
MACH, ALT_FT = _paper.TABLE7["mach"], _paper.TABLE7["h"]
DELTA_E_DEG, PHI = _paper.TABLE7["delta_e_deg"], _paper.TABLE7["phi"]
ETA_T7 = _paper.TABLE7["eta"]
# upper ends of Table 1 [paper], to make the unsteady part visible
ETA_DOT_FLEX = tuple(_paper.TABLE1[f"eta_dot{i}"][1] for i in (1, 2, 3))


def _sweep(vehicle, alphas, eta, eta_dot, **opts):
    import jax
    import jax.numpy as jnp

    from ..atmosphere import us76
    from ..models.fpm import PhysicsModel
    from ..units import DEG
    from ..vehicle import with_options

    model = PhysicsModel(with_options(vehicle, **opts))
    V = MACH * float(us76(ALT_FT).a)

    def one(a):
        f = model.forces(V, ALT_FT, a, 0.0, jnp.asarray(eta), jnp.asarray(eta_dot),
                         DELTA_E_DEG * DEG, PHI)
        return f.L, f.D, f.T, f.regime

    L, D, T, reg = jax.jit(jax.vmap(one))(jnp.asarray(alphas))
    return np.asarray(L), np.asarray(D), np.asarray(T), np.asarray(reg)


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
    out = {"alpha_deg": a, "condition": dict(mach=MACH, altitude_ft=ALT_FT,
                                             delta_e_deg=DELTA_E_DEG, phi=PHI, eta=ETA_T7,
                                             eta_dot=ETA_DOT_FLEX)}
    for visc in (False, True):
        for flex in (False, True):
            eta = ETA_T7 if flex else (0.0, 0.0, 0.0)
            eta_dot = ETA_DOT_FLEX if flex else (0.0, 0.0, 0.0)
            L, D, _, reg = _sweep(vehicle, a * DEG, eta, eta_dot, viscous=visc, unsteady=True)
            key = f"{'flexible' if flex else 'rigid'}_{'viscous' if visc else 'inviscid'}"
            out[key] = {"L": L, "D": D, "regime": reg}
    return out


def plot_figure4_5(vehicle, out_dir, alpha_deg=None):
    """Paper Figures 4 and 5 (lift and drag vs alpha, with/without flexible and viscous).

    Returns:
        (paths: list[pathlib.Path] of the two PNGs, data: dict from `figure4_5_data`).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    data = figure4_5_data(vehicle, alpha_deg)
    out_dir = pathlib.Path(out_dir)
    paths = []
    style = {"rigid_inviscid": "k-", "flexible_inviscid": "C0--", "rigid_viscous": "C3-",
             "flexible_viscous": "C1--"}
    for q, fig_no, label in (("L", 4, "lift L [lbf/ft]"), ("D", 5, "drag D [lbf/ft]")):
        fig, ax = plt.subplots(figsize=(6, 4))
        for k, st in style.items():
            ax.plot(data["alpha_deg"], data[k][q], st, label=k.replace("_", ", "))
        ax.set_xlabel("angle of attack [deg]")
        ax.set_ylabel(label)
        ax.set_title(f"Figure {fig_no} equivalent: Mach 8, 85,000 ft, Table 7 controls")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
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
    import jax
    import jax.numpy as jnp

    from ..atmosphere import us76
    from ..models.fpm import PhysicsModel
    from ..units import DEG

    d = np.linspace(-3, 3, 25) if dtau1_deg is None else np.asarray(dtau1_deg, float)
    model = PhysicsModel(vehicle)
    Phi1 = np.asarray(model.modes.Phi1)
    etas = (d * DEG)[:, None] * Phi1[None, :] / (Phi1 @ Phi1)
    V = MACH * float(us76(ALT_FT).a)

    def one(eta):
        f = model.forces(V, ALT_FT, _paper.TABLE7["alpha_deg"] * DEG, 0.0, eta, jnp.zeros(3), DELTA_E_DEG * DEG, PHI)
        return f.T, f.extras["engine_mdot"], f.extras["dtau2"], f.regime

    T, mdot, dt2, reg = jax.jit(jax.vmap(one))(jnp.asarray(etas))
    return {"dtau1_deg": d, "dtau2_deg": np.asarray(dt2) / DEG, "T": np.asarray(T),
            "mdot": np.asarray(mdot), "regime": np.asarray(reg)}


def plot_figure6(vehicle, out_dir, dtau1_deg=None):
    """Paper Figure 6 (thrust vs dtau1). Returns (path, data from `figure6_data`)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    data = figure6_data(vehicle, dtau1_deg)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(data["dtau1_deg"], data["T"], "C0o-")
    ax.set_xlabel(r"forebody deflection $\Delta\tau_1$ [deg]")
    ax.set_ylabel("thrust T [lbf/ft]")
    ax.set_title("Figure 6 equivalent: Mach 8, 85,000 ft, Table 7 alpha/controls")
    ax.grid(alpha=0.3)
    try:
        path = _save_atomic(fig, pathlib.Path(out_dir) / "figure6_thrust_dtau1.png")
    finally:
        plt.close(fig)
    return path, data
