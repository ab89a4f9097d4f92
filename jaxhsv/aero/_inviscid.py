"""Steady inviscid surface pressures: shock/expansion panels and the Chavez-Schmidt aftbody.

Paper section 2.2.1, docs/contract.md §6.1. Every function is elementwise for one point; batch with
``jax.vmap``. Pressures psf, temperatures degR, densities slug/ft^3, speeds ft/s, lengths ft.
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import units
from .._contracts.safe import double_where, pos_pow


class SurfaceState(eqx.Module):
    """Flow state on a surface (inviscid edge state).

    Attributes:
        p: static pressure [psf]; T: temperature [degR]; rho: density [slug/ft^3];
        a: speed of sound [ft/s]; M: Mach number [-]; V: speed [ft/s];
        regime: int32 `jaxhsv.Regime` flags of the turn that produced it.
    """

    p: jax.Array
    T: jax.Array
    rho: jax.Array
    a: jax.Array
    M: jax.Array
    V: jax.Array
    regime: jax.Array


def panel_state(M_inf, p_inf, T_inf, delta, gamma=units.GAMMA) -> SurfaceState:
    """State on a flat surface that turns the freestream by ``delta``.

    Args:
        M_inf: freestream Mach [-] (> 1). p_inf: [psf]. T_inf: [degR].
        delta: turning angle [rad]; > 0 compression (weak oblique shock), < 0 Prandtl-Meyer
            expansion through |delta|, 0 the freestream (docs/contract.md §6.1).
        gamma: ratio of specific heats.

    Returns:
        `SurfaceState` (elementwise in ``delta``). Detached shocks / PM-limit points carry the
        flags of `jaxhsv.gas.turn` (and its NaNs).

    Source: paper section 2.2.1, oblique-shock and Prandtl-Meyer theory via `jaxhsv.gas.turn`.
    """
    from .. import gas

    return state_from_turn(gas.turn(M_inf, delta, gamma=gamma), p_inf, T_inf, gamma)


def state_from_turn(tr, p_inf, T_inf, gamma=units.GAMMA) -> SurfaceState:
    """`SurfaceState` behind a turn already computed (``jaxhsv.gas.TurnResult``) of a freestream
    at p_inf [psf], T_inf [degR]; what `panel_state` returns, for callers that reuse the turn
    (the physics model shares the forebody's turn with the engine's bow shock)."""
    p = p_inf * tr.p_ratio
    T = T_inf * tr.T_ratio
    rho = p / (units.R_AIR * T)
    a = jnp.sqrt(gamma * units.R_AIR * T)
    return SurfaceState(p=p, T=T, rho=rho, a=a, M=tr.M2, V=tr.M2 * a,
                        regime=jnp.asarray(tr.regime, jnp.int32))


def _log_ratio_series(x):
    """g(r) = ln(r)/(r - 1) and h(r) = ((r - 1) - ln r)/(r - 1)^2 as functions of x = r - 1,
    grad-safe through x = 0 (limits 1 and 1/2)."""
    eps = jnp.finfo(jnp.result_type(x)).eps
    small = jnp.abs(x) < eps ** 0.25
    xs = double_where(~small, x, 1.0)
    l1 = jnp.log1p(xs)
    g = l1 / xs
    h = (xs - l1) / (xs * xs)
    g_s = 1.0 - x / 2 + x * x / 3 - x**3 / 4
    h_s = 0.5 - x / 3 + x * x / 4 - x**3 / 5
    return jnp.where(small, g_s, g), jnp.where(small, h_s, h)


def chavez_schmidt_pressure(s, p_e, p_inf, L_a):
    """Aftbody pressure of the exhaust plume, p(s) = p_e / (1 + (s/L_a)(p_e/p_inf - 1)).

    Args:
        s: axial distance aft of the nozzle exit, 0 <= s <= L_a [ft].
        p_e: nozzle exit pressure [psf] (> 0). p_inf: freestream pressure [psf] (> 0).
        L_a: aftbody axial length [ft].

    Returns:
        Pressure [psf]; p(0) = p_e, p(L_a) = p_inf.

    Source: Chavez & Schmidt (1994) distribution as used by Bolender & Doman;
    docs/contract.md §6.1.
    """
    return p_e / (1.0 + (s / L_a) * (p_e / p_inf - 1.0))


def chavez_schmidt_integrals(p_e, p_inf, L_a):
    """Closed-form integrals of the gauge plume pressure over the aftbody.

    I0 = int_0^L_a (p(s) - p_inf) ds = p_e L_a ln(r)/(r - 1) - p_inf L_a,
    I1 = int_0^L_a s (p(s) - p_inf) ds = p_e L_a^2 ((r - 1) - ln r)/(r - 1)^2 - p_inf L_a^2/2,
    with r = p_e/p_inf; smooth and grad-safe through r = 1.

    Args:
        p_e, p_inf: [psf] (> 0). L_a: aftbody axial length [ft].

    Returns:
        (I0 [lbf/ft per ft of span... i.e. psf*ft], I1 [psf*ft^2]).

    Source: ours, exact integration of docs/contract.md §6.1's distribution.
    """
    r = p_e / p_inf
    g, h = _log_ratio_series(r - 1.0)
    I0 = p_e * L_a * g - p_inf * L_a
    I1 = p_e * L_a * L_a * h - 0.5 * p_inf * L_a * L_a
    return I0, I1


def plume_state(p, p_e, T_e, M_e, gamma=units.GAMMA) -> SurfaceState:
    """Isentropic state of the exhaust expanding from the nozzle-exit state to pressure ``p``.

    Args:
        p: local pressure [psf]. p_e, T_e, M_e: exit pressure [psf], temperature [degR], Mach.
        gamma: ratio of specific heats.

    Returns:
        `SurfaceState` (total temperature conserved, regime 0).

    Source: isentropic relations (NACA 1135); ours as the plume edge state for piston and
    friction terms on the aftbody.
    """
    T0 = T_e * (1.0 + 0.5 * (gamma - 1.0) * M_e * M_e)
    T = T_e * pos_pow(p / p_e, (gamma - 1.0) / gamma)
    rho = p / (units.R_AIR * T)
    a = jnp.sqrt(gamma * units.R_AIR * T)
    M2 = jnp.maximum(2.0 / (gamma - 1.0) * (T0 / T - 1.0), 0.0)
    M = jnp.sqrt(double_where(M2 > 0, M2, 1.0)) * (M2 > 0)
    return SurfaceState(p=p, T=T, rho=rho, a=a, M=M, V=M * a,
                        regime=jnp.zeros(jnp.shape(p), jnp.int32))


def rotate(vec, eps):
    """Rotate body-axis vector(s) (..., 2) = (x fwd, z down) nose-up by ``eps`` [rad]."""
    c, s = jnp.cos(eps), jnp.sin(eps)
    x, z = vec[..., 0], vec[..., 1]
    return jnp.stack([x * c + z * s, -x * s + z * c], axis=-1)


def moment(x, z, fx, fz):
    """Pitching moment (nose up +) of body-axis force (fx, fz) applied at (x, z) about the CG:
    M = z F_x - x F_z (paper eq. 8)."""
    return z * fx - x * fz
