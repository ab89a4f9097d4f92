"""Piston theory: surface pressure from the normal velocity of the surface (paper eqs. 11-12)."""

import jax.numpy as jnp

from .._compile.jit import compiled
from .._contracts.safe import double_where
from ._common import as_float, check_gamma


@compiled(filter=False)
def _piston_full(p_i, a_i, w, gamma):
    p_i, a_i, w, gamma = as_float(p_i, a_i, w, gamma)
    base = 1.0 + 0.5 * (gamma - 1.0) * w / a_i
    pos = base > 0
    bs = double_where(pos, base, 1.0)
    return jnp.where(pos, p_i * bs ** (2.0 * gamma / (gamma - 1.0)), jnp.zeros_like(p_i * bs))


def piston_full(p_i, a_i, w, gamma=1.4):
    """Full (simple-wave) piston theory, paper eq. 11.

    p = p_i (1 + (gamma-1)/2 * w/a_i)^(2 gamma/(gamma-1)).

    Args:
        p_i: local static pressure without the motion [any pressure unit, e.g. psf], > 0.
        a_i: local speed of sound [ft/s], > 0.
        w: normal velocity of the surface *into* the flow [ft/s] (positive compresses).
        gamma: ratio of specific heats [-], > 1.

    Returns:
        Surface pressure, unit and dtype of ``p_i``. When the surface recedes at or faster than
        the escape speed (w/a_i <= -2/(gamma-1)) the simple wave expands to vacuum and p = 0
        (with zero gradient) [ours: the physical limit of eq. 11, instead of a complex power].
        Never raises on values (used on traced values).

    Raises:
        ValueError: concrete ``gamma`` <= 1.

    References:
        Paper eq. 11; Lighthill, "Oscillating airfoils at high Mach number", J. Aero. Sci. 20
        (1953); Ashley & Zartarian, J. Aero. Sci. 23 (1956).
    """
    check_gamma(gamma)
    return _piston_full(p_i, a_i, w, gamma)


def piston_linear(p_i, rho_i, a_i, w):
    """First-order (linear) piston theory, paper eq. 12: p = p_i + rho_i a_i w.

    Args:
        p_i: local static pressure [psf].
        rho_i: local density [slug/ft^3].
        a_i: local speed of sound [ft/s].
        w: normal velocity of the surface *into* the flow [ft/s] (positive compresses).

    Returns:
        Surface pressure [psf] (promoted dtype of the inputs). It can become negative for a
        fast-receding surface (w < -p_i/(rho_i a_i) = -a_i/gamma); that is returned as computed
        (callers flag ``Regime.NEGATIVE_PRESSURE``, a warning code). Never raises.

    References:
        Paper eq. 12 (first-order expansion of eq. 11: d p/d w at w = 0 is
        p_i gamma/a_i = rho_i a_i).
    """
    p_i, rho_i, a_i, w = as_float(p_i, rho_i, a_i, w)
    return p_i + rho_i * a_i * w
