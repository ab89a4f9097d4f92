"""Static quadrature rules for the surface integrals (ours).

Nodes are NumPy (computed once, outside the traced path); the mapped positions are built from
them inside the traced function. Two mappings of Gauss-Legendre nodes u in (0, 1):

- ``sqrt_map``: s = l u^2 (clusters nodes at the leading edge). Makes the laminar skin-friction
  integrand tau ~ s^(-1/2) smooth (tau ds ~ du) and keeps uniform-pressure integrals exact
  (sum of weights = l, first moment = l^2/2 exactly).
- ``plume_map``: s = L_a expm1(u ln r)/expm1(ln r) for the Chavez-Schmidt pressure
  p = p_e/(1 + (r - 1) s/L_a), r = p_e/p_inf: then p ds = p_e L_a ln(r)/(r - 1) du exactly, so
  pressure-weighted integrals of smooth functions converge spectrally however large r is.
"""

import functools

import jax.numpy as jnp
import numpy as np

from .._contracts.safe import double_where


@functools.cache
def gauss_legendre01(n: int):
    """Gauss-Legendre nodes and weights on (0, 1) as NumPy float64 arrays (static)."""
    x, w = np.polynomial.legendre.leggauss(int(n))
    return 0.5 * (x + 1.0), 0.5 * w


def sqrt_map(length, n: int, dtype):
    """Running lengths s_j [ft] and weights W_j [ft] of the s = l u^2 rule on (0, length)."""
    u, w = gauss_legendre01(n)
    u = jnp.asarray(u, dtype)
    w = jnp.asarray(w, dtype)
    return length * u * u, 2.0 * u * w * length


def _expm1_ratio(u, lr):
    """expm1(u lr)/expm1(lr) and its u-derivative/lr-free Jacobian factor lr e^(u lr)/expm1(lr).

    Grad-safe through lr = 0, where the limits are u and 1 (first-order series used for
    |lr| < sqrt(eps) so the derivative in lr stays correct to first order).
    """
    eps = jnp.finfo(jnp.result_type(lr)).eps
    small = jnp.abs(lr) < jnp.sqrt(eps)
    ls = double_where(~small, lr, 1.0)
    frac = jnp.expm1(u * ls) / jnp.expm1(ls)
    jac = ls * jnp.exp(u * ls) / jnp.expm1(ls)
    frac_s = u + 0.5 * u * (u - 1.0) * lr
    jac_s = 1.0 + (u - 0.5) * lr
    return jnp.where(small, frac_s, frac), jnp.where(small, jac_s, jac)


def plume_map(L_a, r, n: int, dtype):
    """Positions s_j [ft] (0..L_a, along the aftbody's axial extent) and weights W_j [ft] of the
    plume-graded rule for the Chavez-Schmidt distribution with pressure ratio ``r`` = p_e/p_inf
    (> 0). sum_j W_j f(s_j) approximates the integral of f over (0, L_a)."""
    u, w = gauss_legendre01(n)
    u = jnp.asarray(u, dtype)
    w = jnp.asarray(w, dtype)
    lr = jnp.log(r)
    frac, jac = _expm1_ratio(u, lr)
    return L_a * frac, L_a * jac * w
