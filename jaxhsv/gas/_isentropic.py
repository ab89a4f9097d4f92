"""Isentropic flow of a calorically perfect gas (NACA Report 1135, eqs. 43-45 and 80)."""

import equinox as eqx
import jax
import jax.numpy as jnp

from .._compile.jit import compiled
from .._contracts.safe import double_where
from .._contracts.validate import check_range
from ._common import as_float, check_gamma, implicit_inverse


class IsentropicRatios(eqx.Module):
    """Static-to-stagnation ratios and the area ratio at Mach ``M``.

    Attributes:
        T_T0: T/T0 [-].
        p_p0: p/p0 [-].
        rho_rho0: rho/rho0 [-].
        A_Astar: A/A* [-] (inf at M = 0).
    """

    T_T0: jax.Array
    p_p0: jax.Array
    rho_rho0: jax.Array
    A_Astar: jax.Array


def _area_ratio(M, gamma):
    """A/A* (NACA 1135 eq. 80), no checks; M > 0."""
    gm1 = gamma - 1.0
    gp1 = gamma + 1.0
    return (2.0 / gp1 * (1.0 + 0.5 * gm1 * M * M)) ** (0.5 * gp1 / gm1) / M


@compiled(filter=False)
def _isentropic(M, gamma):
    M, gamma = as_float(M, gamma)
    ok = M >= 0
    gm1 = gamma - 1.0
    T_T0 = 1.0 / (1.0 + 0.5 * gm1 * M * M)
    p_p0 = T_T0 ** (gamma / gm1)
    rho_rho0 = T_T0 ** (1.0 / gm1)
    pos = M > 0
    Ms = double_where(pos, M, 1.0)
    A = jnp.where(pos, _area_ratio(Ms, gamma), jnp.inf)
    nan = lambda x: jnp.where(ok, x, jnp.nan)
    return IsentropicRatios(T_T0=nan(T_T0), p_p0=nan(p_p0), rho_rho0=nan(rho_rho0), A_Astar=nan(A))


def isentropic(M, gamma=1.4):
    """Isentropic ratios T/T0, p/p0, rho/rho0 and A/A* of a calorically perfect gas.

    T/T0 = (1 + (gamma-1)/2 M^2)^-1, p/p0 = (T/T0)^(gamma/(gamma-1)),
    rho/rho0 = (T/T0)^(1/(gamma-1)),
    A/A* = (1/M) [2/(gamma+1) (1 + (gamma-1)/2 M^2)]^((gamma+1)/(2(gamma-1))).

    Args:
        M: Mach number [-], M >= 0 (subsonic and supersonic). Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        :class:`IsentropicRatios` (dtype of ``M``). Under jit, M < 0 gives NaN.

    Raises:
        ValueError: concrete ``M`` non-finite or < 0, or ``gamma`` <= 1.

    References:
        NACA Report 1135 (Ames Research Staff, 1953), eqs. 43, 44, 45, 80.
    """
    check_range("M", M, 0.0, None)
    check_gamma(gamma)
    return _isentropic(M, gamma)


_N_AREA = 4  # Halley steps of the area-ratio inverse [ours]: from the start below, 4 steps agree
# with 40 Newton steps to 2.7e-15 (relative) for A/A* in [1.01, 1e8] and gamma in [1.05, 1.67]
# (Newton needs 6 for the same); nearer A/A* = 1 the problem
# itself is conditioned as eps/(M - 1) (checked by tests/gas/test_gas_api.py).


def _solve_area_ratio(A, gamma):
    """Supersonic root of A/A*(M) = A by Halley's method on g(x) = log(A/A*), x = log M [ours].

    g is convex and increasing for x > 0 (its second derivative is (gamma+1) M^2/(1+b M^2)^2,
    b = (gamma-1)/2), so every Newton step lands at or above the root and the iterates then
    decrease monotonically to it. The start is x0 = min(x_quad, x_big): x_quad =
    sqrt((gamma+1) log A/2) from the curvature 4/(gamma+1) at M = 1 (a lower bound, because the
    curvature decreases) and x_big from the large-M asymptote A ~ ((gamma-1)/(gamma+1))^k M^(2k-1),
    k = (gamma+1)/(2(gamma-1)) (an upper bound). In closed form, with e = expm1(2x) = M^2 - 1,
    g = k log1p(b e/(1 + b)) - x and g' = e/(1 + b + b e) (both free of cancellation at M = 1,
    where g = g' = 0): one expm1 and one log1p per step. Halley's step (x -= r/(1 - r g''/(2 g')),
    r = (g - log A)/g', denominator kept >= 1/2) uses g'' in closed form, so it costs no more
    transcendentals than Newton's and converges cubically: 4 steps where Newton needed 6.
    """
    gm1 = gamma - 1.0
    gp1 = gamma + 1.0
    k = 0.5 * gp1 / gm1
    b = 0.5 * gm1
    target = jnp.log(jnp.maximum(A, 1.0))
    x_quad = jnp.sqrt(0.5 * gp1 * target)
    x_big = (target - k * jnp.log(gm1 / gp1)) / (2.0 * k - 1.0)
    x0 = jnp.minimum(x_quad, x_big)
    tiny = jnp.finfo(A.dtype).tiny

    def body(_, x):
        e = jnp.expm1(2.0 * x)
        g = k * jnp.log1p(b * e / (1.0 + b)) - x
        den = 1.0 + b + b * e
        dg = e / den
        # Halley: g'' = 2 (e + 1)(1 + b)/den^2 in closed form, so g''/g' = 2 (e + 1)(1 + b)/(e den)
        r = (g - target) / jnp.maximum(dg, tiny)
        curv = 2.0 * (e + 1.0) * (1.0 + b) / jnp.maximum(e * den, tiny)
        step = r / jnp.maximum(1.0 - 0.5 * r * curv, 0.5)
        return jnp.maximum(x - step, 0.0)

    return jnp.exp(jax.lax.fori_loop(0, _N_AREA, body, x0))


_mach_from_area_ratio = implicit_inverse(_area_ratio, _solve_area_ratio)


def mach_from_area_ratio(A_Astar, gamma=1.4):
    """Supersonic Mach number with a given area ratio A/A* (inverse of NACA 1135 eq. 80).

    Solved by a fixed number of Halley steps on log(A/A*) versus log M inside ``lax``; the
    derivative is exact (implicit function theorem, ``jax.custom_jvp``).

    Args:
        A_Astar: area ratio [-], >= 1. Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        M >= 1 [-] (dtype of ``A_Astar``). Under jit, A/A* < 1 gives NaN. At A/A* = 1 the
        derivative is infinite (the sonic throat), as it is physically.

    Raises:
        ValueError: concrete ``A_Astar`` non-finite or < 1, or ``gamma`` <= 1.

    References:
        NACA Report 1135, eq. 80 (inverted numerically) [ours for the method].
    """
    check_range("A_Astar", A_Astar, 1.0, None)
    check_gamma(gamma)
    return _mach_from_area_ratio_free(A_Astar, gamma)


@compiled(filter=False)
def _mach_from_area_ratio_free(A, gamma):
    A, gamma = as_float(A, gamma)
    ok = A >= 1
    As = double_where(ok, A, 2.0)
    return jnp.where(ok, _mach_from_area_ratio(As, gamma), jnp.nan)
