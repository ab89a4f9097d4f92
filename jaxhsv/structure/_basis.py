"""Assumed-modes basis: the two rigid-body modes and the analytic free-free uniform-beam modes.

Everything here is in the normalised coordinate u = xi / L in [0, 1]. The constants (roots of
cos b cosh b = 1 and the mode coefficients) are NumPy float64 values computed lazily and cached,
so importing this module creates no JAX array.

Uniform free-free beam mode (e.g. Meirovitch, *Fundamentals of Vibrations*, 2001, §8.5;
Blevins, *Formulas for Natural Frequency and Mode Shape*, Table 8-1):

    psi(u) = cosh(b u) + cos(b u) - sigma (sinh(b u) + sin(b u)),
    sigma  = (cosh b - cos b) / (sinh b - sin b),

normalised so that int_0^1 psi^2 du = 1 and psi(0) = 2. For large b the cosh/sinh pair cancels
catastrophically, so it is evaluated in the equivalent stable form (ours, exact algebra)

    psi(u) = cos(b u) - sigma sin(b u) + (1 + sigma)/2 e^{-b u} + A e^{-b (1 - u)},
    A      = (1 - sigma) e^{b} / 2 = (cos b - sin b - e^{-b}) / (1 - e^{-2b} - 2 e^{-b} sin b),

in which every exponential has a non-positive argument on [0, 1].

Rigid modes: r0(u) = 1 (heave) and r1(u) = sqrt(3) (2u - 1) (pitch about mid-length), both with
unit mean square on [0, 1] like the elastic ones.
"""

import functools

import jax.numpy as jnp
import numpy as np


N_RIGID = 2


@functools.cache
def free_free_roots(n: int) -> np.ndarray:
    """First ``n`` positive roots b of cos(b) cosh(b) = 1 (free-free beam, elastic modes).

    Solved by Newton's method on f(b) = cos b - 1/cosh b (same roots, no overflow), from the
    asymptotic start (k + 1/2) pi. Returns a read-only float64 NumPy array.

    Source: the free-free Euler-Bernoulli frequency equation (Meirovitch 2001, eq. 8.99);
    b_1..3 = 4.730041, 7.853205, 10.995608.
    """
    k = np.arange(1, n + 1, dtype=np.float64)
    b = (k + 0.5) * np.pi
    for _ in range(60):
        f = np.cos(b) - 1.0 / np.cosh(b)
        df = -np.sin(b) + np.tanh(b) / np.cosh(b)
        step = f / df
        b = b - step
        if np.all(np.abs(step) <= 1e-15 * b):
            break
    b.setflags(write=False)
    return b


@functools.cache
def _coefficients(n: int):
    """(b, sigma, A, (1 + sigma)/2) for the first ``n`` elastic modes, float64 NumPy."""
    b = free_free_roots(n)
    e1 = np.exp(-b)
    e2 = np.exp(-2.0 * b)
    den = 1.0 - e2 - 2.0 * e1 * np.sin(b)
    sigma = (1.0 + e2 - 2.0 * e1 * np.cos(b)) / den
    a = (np.cos(b) - np.sin(b) - e1) / den
    h = 0.5 * (1.0 + sigma)
    out = tuple(np.asarray(v, dtype=np.float64) for v in (b, sigma, a, h))
    for v in out:
        v.setflags(write=False)
    return out


def basis_numpy(u, n: int, deriv: int = 0) -> np.ndarray:
    """Basis (rigid + ``n`` elastic) or its ``deriv``-th u-derivative at ``u`` (NumPy float64).

    Args:
        u: normalised positions xi/L, any shape, nominally in [0, 1].
        n: number of elastic basis functions.
        deriv: 0, 1 or 2 (derivative with respect to u, not xi).

    Returns:
        Array of shape ``u.shape + (2 + n,)``.
    """
    return _basis(np, np.asarray(u, dtype=np.float64), n, deriv, np.float64)


def basis_jax(u, n: int, deriv: int = 0):
    """JAX version of :func:`basis_numpy`; keeps the dtype of ``u`` (float32 or float64)."""
    u = jnp.asarray(u)
    if not jnp.issubdtype(u.dtype, jnp.floating):
        u = u.astype(jnp.result_type(float))
    return _basis(jnp, u, n, deriv, u.dtype)


def _basis(xp, u, n, deriv, dtype):
    b, sigma, a, h = (xp.asarray(c, dtype=dtype) for c in _coefficients(n))
    uu = u[..., None]
    bu = b * uu
    c, s = xp.cos(bu), xp.sin(bu)
    el = xp.exp(-bu)
    er = xp.exp(-b * (1.0 - uu))
    if deriv == 0:
        elastic = c - sigma * s + h * el + a * er
        r0 = xp.ones_like(u)
        r1 = np.sqrt(3.0) * (2.0 * u - 1.0)
    elif deriv == 1:
        elastic = b * (-s - sigma * c - h * el + a * er)
        r0 = xp.zeros_like(u)
        r1 = xp.full_like(u, 2.0 * np.sqrt(3.0))
    elif deriv == 2:
        elastic = b**2 * (-c + sigma * s + h * el + a * er)
        r0 = xp.zeros_like(u)
        r1 = xp.zeros_like(u)
    else:
        raise ValueError(f"deriv={deriv} is outside the valid set {{0, 1, 2}}")
    rigid = xp.stack([r0, r1], axis=-1).astype(dtype)
    return xp.concatenate([rigid, elastic.astype(dtype)], axis=-1)


@functools.cache
def gauss_legendre_01(n_quad: int):
    """Gauss-Legendre nodes and weights on [0, 1] (NumPy float64, read-only)."""
    x, w = np.polynomial.legendre.leggauss(n_quad)
    u = 0.5 * (x + 1.0)
    w = 0.5 * w
    u.setflags(write=False)
    w.setflags(write=False)
    return u, w


@functools.cache
def quadrature_tables(n: int, n_quad: int):
    """Basis values and second derivatives at the quadrature nodes (NumPy float64, cached).

    Returns:
        (u, w, psi, psi_uu): nodes (n_quad,), weights (n_quad,), basis (n_quad, 2 + n) and its
        second u-derivative (n_quad, 2 + n).
    """
    u, w = gauss_legendre_01(n_quad)
    psi = basis_numpy(u, n, 0)
    psi2 = basis_numpy(u, n, 2)
    for v in (psi, psi2):
        v.setflags(write=False)
    return u, w, psi, psi2


def legendre_numpy(s, k: int) -> np.ndarray:
    """Legendre polynomials P_1..P_k at s in [-1, 1]; shape s.shape + (k,) (NumPy)."""
    return _legendre(np, np.asarray(s, dtype=np.float64), k)


def legendre_jax(s, k: int):
    """Legendre polynomials P_1..P_k at s (JAX, dtype of s); shape s.shape + (k,)."""
    return _legendre(jnp, s, k)


def _legendre(xp, s, k):
    if k == 0:
        return xp.zeros(s.shape + (0,), dtype=s.dtype)
    p_prev, p = xp.ones_like(s), s
    out = [p]
    for j in range(1, k):  # Bonnet recursion, static k (a handful of terms)
        p_prev, p = p, ((2 * j + 1) * s * p - j * p_prev) / (j + 1)
        out.append(p)
    return xp.stack(out, axis=-1)
