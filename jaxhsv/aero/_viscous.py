"""Viscous skin friction by Eckert's reference-temperature method (paper 2.2.3,
docs/contract.md §6.3).

The paper's eq. 18 prints T* = T[1 + M^2 + 0.58(T_w/T - 1)] (a misprint: the M^2 coefficient is
0.032) and eq. 19 uses the freestream dynamic pressure; we use Eckert's formula with the edge
state and the reference-state dynamic pressure, as docs/contract.md §6.3 prescribes.
"""

import math

import jax.numpy as jnp

from .. import units
from .._contracts.safe import double_where, pos_pow


def eckert_temperature(T_e, M_e, T_w):
    """Eckert's reference temperature T* = T_e [1 + 0.032 M_e^2 + 0.58 (T_w/T_e - 1)] [degR].

    Args:
        T_e: edge temperature [degR] (> 0). M_e: edge Mach [-]. T_w: wall temperature [degR].

    Source: Eckert (1955); docs/contract.md §6.3 (the paper's eq. 18 misprints 0.032 M^2 as M^2).
    """
    return T_e * (1.0 + 0.032 * M_e * M_e + 0.58 * (T_w / T_e - 1.0))


def sutherland_mu(T):
    """Sutherland viscosity [slug/(ft s)] at T [degR] (docs/contract.md §1 constants)."""
    t = T / units.SUTHERLAND_T_REF
    return (units.SUTHERLAND_MU_REF * t * jnp.sqrt(t)  # t^1.5 without a pow
            * (units.SUTHERLAND_T_REF + units.SUTHERLAND_S) / (T + units.SUTHERLAND_S))


RE_MIN = 10.0  # ours: floor on Re*_s so log10(Re) stays positive at the leading edge


def _reference_state(p_e, T_e, M_e, T_w):
    """Eckert's reference state (T* [degR], rho* [slug/ft^3], mu* [slug/(ft s)]) at the edge
    pressure (docs/contract.md §6.3), shared by `skin_friction` and `panel_skin_friction`."""
    T_star = eckert_temperature(T_e, M_e, T_w)
    return T_star, p_e / (units.R_AIR * T_star), sutherland_mu(T_star)


def skin_friction(p_e, T_e, M_e, V_e, s, T_w, friction="turbulent"):
    """Local wall shear stress tau_w = C_f* (1/2) rho* V_e^2 [psf] by Eckert's method.

    Args:
        p_e, T_e, M_e, V_e: edge pressure [psf], temperature [degR], Mach, speed [ft/s].
        s: running length from the surface's leading edge [ft] (> 0).
        T_w: wall temperature [degR].
        friction: ``"turbulent"`` -- Schultz-Grunow local C_f = 0.370 (log10 Re*)^-2.584, or
            ``"laminar"`` -- Blasius local C_f = 0.664 / sqrt(Re*) (static).

    Returns:
        (tau_w [psf], Re*_s [-], C_f* [-]).

    Source: docs/contract.md §6.3; rho* from the perfect-gas law at the edge pressure, mu* from
    Sutherland, Re*_s = rho* V_e s / mu*. Re* is floored at RE_MIN (ours) so C_f stays finite.
    """
    _, rho_star, mu_star = _reference_state(p_e, T_e, M_e, T_w)
    Re = rho_star * V_e * s / mu_star
    Re = jnp.maximum(Re, RE_MIN)
    if friction == "turbulent":
        Cf = 0.370 * pos_pow(jnp.log10(Re), -2.584)
    elif friction == "laminar":
        Cf = 0.664 / jnp.sqrt(double_where(Re > 0, Re, 1.0))
    else:
        raise ValueError(f"friction={friction!r} is not one of 'turbulent', 'laminar'")
    tau = Cf * 0.5 * rho_star * V_e * V_e
    return tau, Re, Cf


def panel_skin_friction(p_e, T_e, M_e, V_e, log10_s, T_w, friction="turbulent"):
    """`skin_friction` at the nodes of a panel whose edge state is uniform, factored per panel.

    With one edge state the reference state T*, rho*, mu* and the reference dynamic pressure
    q* = (1/2) rho* V_e^2 are per panel, and log10 Re*_s = log10(rho* V_e/mu*) + log10(s_j), so
    the nodes need only their precomputed log10(s_j): tau_w = q* C_f (same values as
    `skin_friction` to rounding, with one log10 per panel instead of a pow, a log10 and a pow per
    node).

    Args:
        p_e, T_e, M_e, V_e: edge state per panel (...,) [psf, degR, -, ft/s].
        log10_s: (..., n) log10 of the nodes' running lengths [log10 ft].
        T_w: wall temperature [degR]. friction: as in `skin_friction` (static).

    Returns:
        (q* (...,) [psf], C_f* (..., n) [-]); tau_w = q*[..., None] * C_f*.

    Source: docs/contract.md §6.3, as `skin_friction` (Re* floored at RE_MIN, i.e. log10 Re* >= 1).
    """
    _, rho_star, mu_star = _reference_state(p_e, T_e, M_e, T_w)
    log10_unit_re = jnp.log10(rho_star * V_e / mu_star)  # [log10 (1/ft)]
    log10_re = jnp.maximum(log10_unit_re[..., None] + log10_s, math.log10(RE_MIN))
    if friction == "turbulent":
        Cf = 0.370 * pos_pow(log10_re, -2.584)
    elif friction == "laminar":
        Cf = 0.664 * jnp.exp(-0.5 * math.log(10.0) * log10_re)  # 0.664 / sqrt(Re*)
    else:
        raise ValueError(f"friction={friction!r} is not one of 'turbulent', 'laminar'")
    return 0.5 * rho_star * V_e * V_e, Cf
