"""Prandtl-Meyer function, its inverse and isentropic expansion by a turning angle.

NACA Report 1135, eq. 171 (nu(M)); the inverse is Halley's method from asymptotic starts, with exact derivatives by the implicit function theorem.
"""

import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp

from .._compile.jit import compiled
from .._contracts.results import Regime
from .._contracts.safe import double_where, pos_pow
from .._contracts.validate import check_range
from ._common import as_float, check_gamma, regime_or


class Expansion(eqx.Module):
    """Isentropic (Prandtl-Meyer) expansion through a turning angle.

    Attributes:
        M2: downstream Mach number [-].
        p_ratio: p2/p1 [-].
        T_ratio: T2/T1 [-].
        rho_ratio: rho2/rho1 [-].
        regime: int32 ``jaxhsv.Regime`` flags (PRANDTL_MEYER_LIMIT, SUBSONIC, NONFINITE_INPUT).
    """

    M2: jax.Array
    p_ratio: jax.Array
    T_ratio: jax.Array
    rho_ratio: jax.Array
    regime: jax.Array


def nu_max(gamma=1.4):
    """Maximum Prandtl-Meyer angle (M -> inf) [rad]: (pi/2)(sqrt((gamma+1)/(gamma-1)) - 1).

    130.454 deg for gamma = 1.4 (NACA Report 1135, eq. 171 in the limit)."""
    if isinstance(gamma, (int, float)):
        return 0.5 * math.pi * (math.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0)
    gamma = jnp.asarray(gamma)
    return 0.5 * jnp.pi * (jnp.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0)


def _nu_of_s(s, gamma):
    """nu as a function of s = sqrt(M^2 - 1) >= 0 (NACA 1135 eq. 171)."""
    rk = jnp.sqrt((gamma + 1.0) / (gamma - 1.0))
    return rk * jnp.arctan(s / rk) - jnp.arctan(s)


@jax.custom_jvp
def _pm(M, gamma):
    # M >= 1 here; the sqrt has an infinite derivative at M = 1 that the rule below avoids.
    s = jnp.sqrt(jnp.maximum(M * M - 1.0, 0.0))
    return _nu_of_s(s, gamma)


@_pm.defjvp
def _pm_jvp(primals, tangents):
    # dnu/dM = sqrt(M^2-1)/(M (1 + (gamma-1)/2 M^2)) (NACA 1135 eq. 171 differentiated): 0 at
    # M = 1, where autodiff of the formula would give 0 * inf.
    # dnu/dgamma with k = (gamma+1)/(gamma-1): dnu/dk = atan(s/sqrt k)/(2 sqrt k) - s/(2(k+s^2)),
    # dk/dgamma = -2/(gamma-1)^2; both finite at s = 0.
    M, gamma = primals
    dM, dg = tangents
    nu = _pm(M, gamma)
    s2 = jnp.maximum(M * M - 1.0, 0.0)
    s = jnp.sqrt(s2)
    dnu_dM = s / (M * (1.0 + 0.5 * (gamma - 1.0) * M * M))
    k = (gamma + 1.0) / (gamma - 1.0)
    rk = jnp.sqrt(k)
    dnu_dk = jnp.arctan(s / rk) / (2.0 * rk) - s / (2.0 * (k + s2))
    dnu_dg = dnu_dk * (-2.0 / (gamma - 1.0) ** 2)
    return nu, dnu_dM * dM + dnu_dg * dg


@compiled(filter=False)
def _pm_checked_free(M, gamma):
    M, gamma = as_float(M, gamma)
    ok = M >= 1
    Ms = double_where(ok, M, 2.0)
    return jnp.where(ok, _pm(Ms, gamma), jnp.nan)


def prandtl_meyer(M, gamma=1.4):
    """Prandtl-Meyer angle nu(M) [rad].

    nu = sqrt((gamma+1)/(gamma-1)) atan(sqrt((gamma-1)/(gamma+1)(M^2-1))) - atan(sqrt(M^2-1)).
    The derivative is the analytic dnu/dM = sqrt(M^2-1)/(M(1+(gamma-1)M^2/2)), finite (zero)
    at M = 1.

    Args:
        M: Mach number [-], M >= 1. Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        nu [rad], 0 at M = 1, -> nu_max(gamma) as M -> inf (dtype of ``M``). Under jit, M < 1
        gives NaN.

    Raises:
        ValueError: concrete ``M`` non-finite or < 1, or ``gamma`` <= 1.

    References:
        NACA Report 1135, eq. 171.
    """
    check_range("M", M, 1.0, None)
    check_gamma(gamma)
    return _pm_checked_free(M, gamma)


_PM_ITERS = 4  # Halley steps of the inverse Prandtl-Meyer function [ours]: measured, 4 steps agree
# with 40 Newton steps to 3e-14 (relative) for nu < 0.99 nu_max and gamma in [1.05, 1.67] (6 Newton
# steps: 2e-15; 4 Newton steps: 3e-8); closer to nu_max (M > ~1e5) the problem itself is
# conditioned as eps nu_max/(nu_max - nu). Each step costs two atan and an exp, so 4 Halley
# steps cost two thirds of 6 Newton steps.


def _inverse_pm_solve(nu, gamma):
    """M with nu(M) = nu, 0 <= nu < nu_max, by Halley's method on x = log s, s = sqrt(M^2 - 1)
    [ours].

    Start from the asymptote that applies: near M = 1, nu ~ (1 - 1/k) s^3/3, so
    s0 = (3 nu k/(k - 1))^(1/3); near nu_max, nu_max - nu ~ (k - 1)/s, so s0 = (k-1)/(nu_max - nu)
    (k = (gamma+1)/(gamma-1)); the switch is at nu = nu_max/2. With f(x) = nu(e^x) - nu,
    f' = s^3 (1 - 1/k)/((1 + s^2/k)(1 + s^2)) and f''/f' = 3 - 2 s^2/(k + s^2) - 2 s^2/(1 + s^2)
    in closed form, so Halley's cubic step x -= r/(1 - r f''/(2 f')), r = f/f', costs no more
    transcendentals than Newton's. The denominator is kept >= 1/2 and steps in log s are clipped
    to +-2 (a factor e^2), so no step can run away. A fixed `_PM_ITERS` iterations, so every point
    costs the same; accuracy is checked by the tests over gamma in [1.05, 1.67] and nu from 0 to
    (1 - 1e-9) nu_max.
    """
    k = (gamma + 1.0) / (gamma - 1.0)
    rk = jnp.sqrt(k)
    numax = 0.5 * jnp.pi * (rk - 1.0)
    tiny = jnp.finfo(nu.dtype).tiny
    nus = jnp.clip(nu, tiny, numax * (1.0 - jnp.finfo(nu.dtype).eps))
    s_small = (3.0 * nus * k / (k - 1.0)) ** (1.0 / 3.0)
    s_big = (k - 1.0) / (numax - nus)
    s0 = jnp.where(nus < 0.5 * numax, s_small, s_big)
    x = jnp.log(jnp.maximum(s0, tiny))

    x = jax.lax.fori_loop(0, _PM_ITERS, lambda _, x: _halley_step(x, nus, gamma, k, tiny), x)
    s = jnp.exp(x)
    return jnp.sqrt(1.0 + s * s)


def _halley_step(x, nus, gamma, k, tiny):
    """One Halley step of `_inverse_pm_solve` on x = log s (see there)."""
    s = jnp.exp(x)
    s2 = s * s
    f = _nu_of_s(s, gamma) - nus
    # dnu/ds = s^2 (1 - 1/k)/((1 + s^2/k)(1 + s^2)); dnu/dx = s dnu/ds
    dfdx = s2 * s * (1.0 - 1.0 / k) / ((1.0 + s2 / k) * (1.0 + s2))
    r = f / jnp.maximum(dfdx, tiny)
    curv = 3.0 - 2.0 * s2 / (k + s2) - 2.0 * s2 / (1.0 + s2)  # f''/f'
    step = r / jnp.maximum(1.0 - 0.5 * r * curv, 0.5)
    return x - jnp.clip(step, -2.0, 2.0)


_PM_START_DEG = 8  # degree of the fitted start of the static-gamma inverse [ours]: 2.2e-5 in log s
# at most for gamma in [1.05, 1.67] (measured on 20,001 points, nu/nu_max from 1e-18 to 1 - 1e-9)
_PM_STATIC_ITERS = 1  # Halley steps after it: the error goes ~e^3 a step, 2e-5 -> ~1e-14; measured
# against 40 steps from the asymptotic starts: within 2.7e-14 of M for nu < 0.99 nu_max with 1 or
# 2 steps alike (rounding), gamma 1.05-5/3 (tests/gas/test_gas_expansion.py)


@functools.lru_cache(maxsize=32)
def _pm_start_coeffs(g: float):
    """Power-series coefficients c_j (in t = 2y - 1, y = (nu/nu_max)^(1/3)) of a Chebyshev fit of
    G(y) = log s - log y + log(1 - y^3), s = sqrt(M^2 - 1) at nu(M) = nu_max y^3 [ours].

    G is analytic on [0, 1]: near nu = 0, s = (nu/c)^(1/3) times a series in nu^(2/3) = y^2
    (nu = c s^3 + O(s^5)); near nu_max, 1/s is an odd series in nu_max - nu = nu_max (1 - y^3)
    (nu_max - nu = (k - 1)/s - O(1/s^3)). So a degree-8 polynomial starts Halley's method at
    2.2e-5 of log s everywhere (the two asymptotic starts of `_inverse_pm_solve` are up to ~0.3
    off near nu_max/2). The fit's own data come from 60 safeguarded Newton steps in NumPy.
    """
    import numpy as np

    k = (g + 1.0) / (g - 1.0)
    rk = math.sqrt(k)
    numax = 0.5 * math.pi * (rk - 1.0)
    K = 200
    y = 0.5 * (1.0 + np.cos(np.pi * (np.arange(K) + 0.5) / K))
    nu = numax * y**3
    x = np.where(nu < 0.5 * numax, np.log((3.0 * nu * k / (k - 1.0)) ** (1.0 / 3.0)),
                 np.log((k - 1.0) / (numax - nu)))
    for _ in range(60):
        s = np.exp(x)
        f = rk * np.arctan(s / rk) - np.arctan(s) - nu
        d = s**3 * (1.0 - 1.0 / k) / ((1.0 + s * s / k) * (1.0 + s * s))
        x = x - np.clip(f / d, -2.0, 2.0)
    G = x - np.log(y) + np.log1p(-y**3)
    cheb = np.polynomial.chebyshev.chebfit(2.0 * y - 1.0, G, _PM_START_DEG)
    return tuple(float(c) for c in np.polynomial.chebyshev.cheb2poly(cheb))


def _inverse_pm_solve_static(nu, g: float):
    """`_inverse_pm_solve` for a Python-float gamma: the fitted start of `_pm_start_coeffs`,
    then `_PM_STATIC_ITERS` Halley step(s) instead of `_PM_ITERS` from the asymptotes [ours].
    Agrees with the traced-gamma solver to rounding (tests/gas/test_gas_expansion.py)."""
    k = (g + 1.0) / (g - 1.0)
    numax = 0.5 * math.pi * (math.sqrt(k) - 1.0)
    tiny = jnp.finfo(nu.dtype).tiny
    nus = jnp.clip(nu, tiny, numax * (1.0 - jnp.finfo(nu.dtype).eps))
    w = nus / numax
    lw3 = jnp.log(w) / 3.0  # log y
    t = 2.0 * jnp.exp(lw3) - 1.0
    c = _pm_start_coeffs(g)
    G = jnp.full_like(t, c[-1])
    for cj in c[-2::-1]:
        G = cj + t * G
    x = G + lw3 - jnp.log1p(-w)
    for _ in range(_PM_STATIC_ITERS):
        x = _halley_step(x, nus, g, k, tiny)
    s = jnp.exp(x)
    return jnp.sqrt(1.0 + s * s)


@functools.partial(jax.custom_jvp, nondiff_argnums=(1,))
def _inverse_pm_static(nu, g):
    return _inverse_pm_solve_static(jax.lax.stop_gradient(nu), g)


@_inverse_pm_static.defjvp
def _inverse_pm_static_jvp(g, primals, tangents):
    (nu,), (dnu,) = primals, tangents
    M = _inverse_pm_static(nu, g)
    _, nu_M = jax.jvp(lambda m: _pm(m, g), (M,), (jnp.ones_like(M),))  # as _inverse_pm_jvp
    return M, dnu / nu_M


def _static_pow(x, c: float):
    """x**c for x > 0 and a Python-float exponent: x^(n/2) by squarings and one sqrt when 2c is a
    small integer n (T^3.5 and T^2.5 for gamma = 1.4), else exp(c log x), both cheaper than
    XLA:CPU's float64 ``power``."""
    n = round(2.0 * c)
    if abs(2.0 * c - n) >= 1e-12 or not 0 < n <= 16:
        return pos_pow(x, c)
    out = jnp.sqrt(x) if n % 2 else None
    m, base = n // 2, x
    while m:  # x^(n // 2) by binary powering
        if m & 1:
            out = base if out is None else out * base
        m >>= 1
        if m:
            base = base * base
    return out


@jax.custom_jvp
def _inverse_pm(nu, gamma):
    return _inverse_pm_solve(jax.lax.stop_gradient(nu), jax.lax.stop_gradient(gamma))


@_inverse_pm.defjvp
def _inverse_pm_jvp(primals, tangents):
    nu, gamma = primals
    dnu, dg = tangents
    M = _inverse_pm(nu, gamma)
    _, nu_M = jax.jvp(lambda m: _pm(m, gamma), (M,), (jnp.ones_like(M),))
    _, nu_g = jax.jvp(lambda g: _pm(M, g), (gamma,), (jnp.ones_like(gamma),))
    # nu_M = 0 at M = 1 (nu = 0): dM/dnu is infinite there, as it is physically.
    return M, (dnu - nu_g * dg) / nu_M


@compiled(filter=False)
def _inverse_pm_free(nu, gamma):
    nu, gamma = as_float(nu, gamma)
    numax = 0.5 * jnp.pi * (jnp.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0)
    ok = (nu >= 0) & (nu < numax)
    nus = double_where(ok, nu, 0.5)
    return jnp.where(ok, _inverse_pm(nus, gamma), jnp.nan)


def inverse_prandtl_meyer(nu, gamma=1.4):
    """Mach number with Prandtl-Meyer angle ``nu`` (inverse of NACA 1135 eq. 171).

    Halley's method on log sqrt(M^2 - 1) from an asymptotic start, a fixed 4 steps inside
    ``lax.fori_loop``; derivatives are exact, dM/dnu = 1/(dnu/dM) (``jax.custom_jvp``).

    Args:
        nu: Prandtl-Meyer angle [rad], 0 <= nu < nu_max(gamma) (130.454 deg at gamma = 1.4).
            Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        M >= 1 [-] (dtype of ``nu``). Under jit, nu outside [0, nu_max) gives NaN. dM/dnu is
        infinite at nu = 0 (M = 1), as it is physically.

    Raises:
        ValueError: concrete ``nu`` non-finite or outside [0, nu_max), or ``gamma`` <= 1.

    References:
        NACA Report 1135, eq. 171 (inverted numerically; method [ours]).
    """
    check_gamma(gamma)
    if isinstance(gamma, (int, float)):
        check_range("nu", nu, 0.0, nu_max(float(gamma)), hi_open=True, unit="rad")
    else:
        check_range("nu", nu, 0.0, None, unit="rad")
    return _inverse_pm_free(nu, gamma)


@compiled(filter=False, static_argnames=("static_gamma",))
def _expansion_unchecked(M1, dtheta, gamma, static_gamma=None):
    # static_gamma: the same gamma as a Python float, when the caller has it (the FPM's turns):
    # then the inverse starts from a fitted guess and the powers are products
    M1, dtheta, gamma = as_float(M1, dtheta, gamma)
    M1, dtheta = jnp.broadcast_arrays(M1, dtheta)
    finite = jnp.isfinite(M1) & jnp.isfinite(dtheta) & jnp.isfinite(gamma)
    supersonic = M1 >= 1
    Ms = double_where(finite & supersonic, M1, 2.0)
    numax = 0.5 * jnp.pi * (jnp.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0)
    nu2 = _pm(Ms, gamma) + dtheta
    in_range = (dtheta >= 0) & (nu2 < numax)
    valid = finite & supersonic & in_range
    nu2s = double_where(valid, nu2, _pm(Ms, gamma))
    if static_gamma is None:
        M2 = _inverse_pm(nu2s, gamma)
    else:
        M2 = _inverse_pm_static(nu2s, float(static_gamma))
    gm1 = gamma - 1.0
    # T2/T1 = (1 + (gamma-1)/2 M1^2)/(1 + (gamma-1)/2 M2^2); p and rho by isentropic powers
    T = (1.0 + 0.5 * gm1 * Ms * Ms) / (1.0 + 0.5 * gm1 * M2 * M2)
    if static_gamma is None:
        p = T ** (gamma / gm1)
        rho = T ** (1.0 / gm1)
    else:
        g = float(static_gamma)
        p = _static_pow(T, g / (g - 1.0))
        rho = _static_pow(T, 1.0 / (g - 1.0))
    regime = regime_or(
        (~finite, Regime.NONFINITE_INPUT),
        (finite & ~supersonic, Regime.SUBSONIC),
        (finite & supersonic & ~in_range, Regime.PRANDTL_MEYER_LIMIT),
    )
    nan = lambda v: jnp.where(valid, v, jnp.nan)
    return Expansion(M2=nan(M2), p_ratio=nan(p), T_ratio=nan(T), rho_ratio=nan(rho), regime=regime)


def expansion(M1, dtheta, gamma=1.4):
    """Isentropic Prandtl-Meyer expansion of a supersonic stream turned away by ``dtheta``.

    nu(M2) = nu(M1) + dtheta; the static ratios follow from the isentropic relations at constant
    stagnation state.

    Args:
        M1: upstream Mach number [-], >= 1. Any shape (broadcast with ``dtheta``).
        dtheta: expansion (turning) angle [rad], 0 <= dtheta < nu_max - nu(M1).
        gamma: ratio of specific heats [-], > 1.

    Returns:
        :class:`Expansion` (M2, p_ratio = p2/p1, T_ratio, rho_ratio, regime). Beyond the
        Prandtl-Meyer limit (nu(M1) + dtheta >= nu_max: expansion to vacuum), dtheta < 0,
        M1 < 1 or non-finite input: NaN values and the reason in ``regime``. Never raises on
        ``M1``/``dtheta`` values (used on traced values); raises for a concrete ``gamma`` <= 1.

    References:
        NACA Report 1135, eqs. 43-45 and 171; Anderson, *Modern Compressible Flow*, sec. 4.14.
    """
    check_gamma(gamma)
    static = float(gamma) if isinstance(gamma, (int, float)) else None
    return _expansion_unchecked(M1, dtheta, gamma, static_gamma=static)
