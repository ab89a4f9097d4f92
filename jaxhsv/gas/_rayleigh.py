"""Rayleigh flow: frictionless constant-area duct flow with heat addition (NACA 1135, eqs. 176-183)."""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp

from .._compile.jit import compiled
from .._contracts.results import Regime
from .._contracts.safe import double_where, safe_sqrt
from .._contracts.validate import check_range
from ._common import as_float, check_gamma, regime_or


class RayleighRatios(eqx.Module):
    """Ratios to the thermally choked (M = 1) reference state of Rayleigh flow.

    Attributes:
        T0_T0star: T0/T0* [-] (<= 1, = 1 at M = 1).
        p_pstar: p/p* [-].
        T_Tstar: T/T* [-].
        p0_p0star: p0/p0* [-].
    """

    T0_T0star: jax.Array
    p_pstar: jax.Array
    T_Tstar: jax.Array
    p0_p0star: jax.Array


def _rayleigh(M, gamma):
    gm1 = gamma - 1.0
    gp1 = gamma + 1.0
    M2 = M * M
    den = 1.0 + gamma * M2
    p = gp1 / den
    T = M2 * p * p
    T0 = 2.0 * gp1 * M2 * (1.0 + 0.5 * gm1 * M2) / (den * den)
    p0 = p * ((2.0 / gp1) * (1.0 + 0.5 * gm1 * M2)) ** (gamma / gm1)
    return T0, p, T, p0


def rayleigh(M, gamma=1.4):
    """Rayleigh-flow ratios at Mach ``M``.

    p/p* = (1+gamma)/(1+gamma M^2); T/T* = M^2 (p/p*)^2;
    T0/T0* = 2(gamma+1) M^2 (1 + (gamma-1)/2 M^2)/(1+gamma M^2)^2;
    p0/p0* = (p/p*) [2/(gamma+1) (1 + (gamma-1)/2 M^2)]^(gamma/(gamma-1)).

    Args:
        M: Mach number [-], M >= 0. Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        :class:`RayleighRatios` (dtype of ``M``); NaN for M < 0 under jit.

    Raises:
        ValueError: concrete ``M`` non-finite or < 0, or ``gamma`` <= 1.

    References:
        NACA Report 1135, eqs. 176-183; Anderson, *Modern Compressible Flow*, eqs. 3.89-3.95.
    """
    check_range("M", M, 0.0, None)
    check_gamma(gamma)
    return _rayleigh_free(M, gamma)


@compiled(filter=False)
def _rayleigh_free(M, gamma):
    M, gamma = as_float(M, gamma)
    ok = M >= 0
    out = _rayleigh(double_where(ok, M, 1.0), gamma)
    T0, p, T, p0 = (jnp.where(ok, v, jnp.nan) for v in out)
    return RayleighRatios(T0_T0star=T0, p_pstar=p, T_Tstar=T, p0_p0star=p0)


def rayleigh_mach_regime(T0_T0star, supersonic=True, gamma=1.4):
    """Regime flags of :func:`rayleigh_mach`: ``THERMAL_CHOKING`` where T0/T0* > 1,
    ``NONFINITE_INPUT`` for NaN/inf, 0 elsewhere (int32). Values below the branch's lower bound
    (see :func:`rayleigh_mach`) carry no flag of their own (NaN only). Never raises on values."""
    check_gamma(gamma)
    y, gamma = as_float(T0_T0star, gamma)
    fin = jnp.isfinite(y)
    return regime_or((~fin, Regime.NONFINITE_INPUT), (fin & (y > 1), Regime.THERMAL_CHOKING))


def rayleigh_mach(T0_T0star, supersonic=True, gamma=1.4):
    """Mach number of Rayleigh flow with a given T0/T0* (inverse of NACA 1135 eq. 183).

    With X = M^2 the relation is a quadratic whose roots are, in the cancellation-free form,
    X = y / [(gamma + 1 - gamma y) -+ (gamma + 1) sqrt(1 - y)], y = T0/T0* (minus: supersonic
    branch, plus: subsonic branch) [ours, algebra from eq. 183].

    Args:
        T0_T0star: y = T0/T0* [-]. Supersonic branch: (gamma^2 - 1)/gamma^2 < y <= 1 (the lower
            end is M -> inf; 0.4898 for gamma = 1.4). Subsonic branch: 0 <= y <= 1.
        supersonic: Python bool (static), which branch.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        M [-] (dtype of ``T0_T0star``). y > 1 is thermal choking (the heat addition exceeds what
        the duct can take): NaN, flagged by :func:`rayleigh_mach_regime` as
        ``Regime.THERMAL_CHOKING``. y below the branch's range: NaN. Never raises on values, so
        it behaves the same inside and outside jit; dM/dy is infinite at y = 1 (M = 1), as it
        is physically.

    Raises:
        ValueError: concrete ``gamma`` <= 1.

    References:
        NACA Report 1135, eq. 183; Anderson, *Modern Compressible Flow*, eq. 3.95.
    """
    check_gamma(gamma)
    return _rayleigh_mach_free(T0_T0star, bool(supersonic), gamma)


@functools.partial(jax.jit, static_argnums=1)
def _rayleigh_mach_free(y, supersonic, gamma):
    y, gamma = as_float(y, gamma)
    gp1 = gamma + 1.0
    root = gp1 * safe_sqrt(1.0 - y)
    base = gp1 - gamma * y
    if supersonic:
        lo = (gamma * gamma - 1.0) / (gamma * gamma)
        ok = (y > lo) & (y <= 1)
        den = base - root
    else:
        ok = (y >= 0) & (y <= 1)
        den = base + root
    ok = ok & jnp.isfinite(y)
    dens = double_where(ok, den, 1.0)
    ys = double_where(ok, y, 1.0)
    X = ys / dens
    return jnp.where(ok, jnp.sqrt(double_where(ok, X, 1.0)), jnp.nan)
