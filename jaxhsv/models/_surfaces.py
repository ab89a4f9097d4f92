"""Surfaces of the physics-based model, with everything that depends only on the vehicle
precomputed once per model instance (docs/model.md §8), so no flight-condition program repeats
the vehicle-only work.

Every surface load here is a *load density* q_j at quadrature nodes j acting along a fixed
direction d (per unit q): the force at a node is q_j d W_j. For a pressure, q = p - p_inf (or
the piston increment dp) and d = -n (n the outward normal); for skin friction, q = tau_w and
d = t (the aft tangent). All a surface needs to resolve such a load into body forces, the
pitching moment about the CG and the generalised forces (virtual work, eq. 24) are nine weighted
sums of q over the nodes, with the vehicle-only weights

    G_j = W_j * [1, z_j, x_j, phi_1..3(xi_j), d_j phi'_1..3(xi_j)]      (9 columns)

(x_j, z_j body-axis position relative to the CG, d_j = zeta_j - z_cg the offset below the
beam axis): S = sum_j q_j G_j, then (``resolve``)

    F_x = d_x S_0,  F_z = d_z S_0,  M = d_x S_1 - d_z S_2,  N = d_z S_3:6 + d_x S_6:9.

A uniform load (the steady pressure on a flat panel) needs only q times the column sums of G, so
per-node sums of the load collapse to moments computed once. Only the plume-loaded
aftbody, whose quadrature nodes move with the exit-pressure ratio, evaluates mode shapes per
flight condition (a Chebyshev table over the aftbody's stations).
"""

from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._compile.fusion import materialise
from ..aero import sqrt_map
from ..vehicle import geometry, to_body


#: Order of the flat panels in `FlatPanels` arrays.
FLAT_NAMES = ("upper", "forebody", "nacelle")

N_CHEB_AFT = 32  # terms of the aftbody mode table (ours). The calibrated beam needs all of them
# (24 terms: 4e-11 of max|phi'|); tests/models/test_fpm.py checks the table against the beam's own modes
# to 1e-12 of max|phi| and max|phi'| (7e-15 measured) for the literature and calibrated beams and
# the calibrated one with 1.5x mass and EI shapes.


def resolve(S, d):
    """Body forces, moment and generalised forces of a load from its node sums.

    Args:
        S: (..., 9) weighted sums of the load density (module docstring).
        d: (..., 2) direction of the force per unit load density, body axes (x fwd, z down).

    Returns:
        (F_x [lbf/ft], F_z [lbf/ft], M [lbf ft/ft], N (..., 3)).
    """
    dx, dz = d[..., 0], d[..., 1]
    Fx = dx * S[..., 0]
    Fz = dz * S[..., 0]
    M = dx * S[..., 1] - dz * S[..., 2]
    N = dz[..., None] * S[..., 3:6] + dx[..., None] * S[..., 6:9]
    return Fx, Fz, M, N


def _weights(W, x, z, offset, phi, dphi):
    """G (..., n, 9) of the module docstring."""
    cols = jnp.concatenate(
        [jnp.stack([W, W * z, W * x], -1), W[..., None] * phi,
         (W * offset)[..., None] * dphi], axis=-1)
    return cols


@functools.cache
def _cheb_fit_matrix(K):
    """Chebyshev points x_j (K,) and the (K, K) matrix A with c = A @ f(x_j) (NumPy, static)."""
    j = np.arange(K)
    x = np.cos(np.pi * (j + 0.5) / K)
    T = np.cos(np.outer(np.arange(K), np.arccos(x)))
    A = (2.0 / K) * T
    A[0] *= 0.5
    return x, A


@functools.cache
def _cheb_to_power(K):
    """(K, K) integer matrix P with T_m(u) = sum_k P[m, k] u^k (NumPy, static; exact in f64
    for K <= 50, |P| < 2^49)."""
    P = np.zeros((K, K))
    P[0, 0] = 1.0
    if K > 1:
        P[1, 1] = 1.0
    for m in range(2, K):
        P[m, 1:] = 2.0 * P[m - 1, :-1]
        P[m] -= P[m - 2]
    return P


class ChebTable(eqx.Module):
    """Polynomial table of the mode shapes and slopes on [a, b] (ours): fitted as a Chebyshev
    series, evaluated as a polynomial in u = 2 (xi - a)/(b - a) - 1 by Horner's rule.

    Horner's rule is a chain in which every intermediate has one user, so XLA fuses it into
    one kernel per consumer. The Chebyshev three-term recurrence (each T_m used three times) was
    split by XLA:CPU into dozens of kernels that each recomputed part of the recurrence, a large
    share of the vmapped model's kernel time. The power
    basis on [-1, 1] costs accuracy only through sum_m |c_m| (1 + sqrt 2)^m: for the literature
    and calibrated beams that is 2-17 times max|c| per column, i.e. ~1e-15 of max|phi|
    (tests/models/test_fpm.py checks the table against the beam's own modes).

    Attributes:
        coeffs: (K, 6) power-basis coefficients in u of (phi_1..3, phi'_1..3).
        cheb: (K, 6) the Chebyshev coefficients they were converted from.
        a, b: interval [ft].
    """

    coeffs: jax.Array
    cheb: jax.Array
    a: jax.Array
    b: jax.Array

    @staticmethod
    def fit(modes, a, b, K):
        x, A = _cheb_fit_matrix(K)
        dt = modes.coeffs.dtype
        xi = a + 0.5 * (jnp.asarray(x, dt) + 1.0) * (b - a)
        f = jnp.concatenate([modes.phi(xi), modes.dphi(xi)], axis=-1)
        cheb = jnp.asarray(A, dt) @ f
        return ChebTable(coeffs=jnp.asarray(_cheb_to_power(K).T, dt) @ cheb, cheb=cheb, a=a, b=b)

    def __call__(self, xi):
        """(phi, phi') at xi (n,) -> two (n, 3) arrays (stored once, before the split, so that
        XLA does not evaluate the chain once per consumer: `materialise`)."""
        v = _stored_poly(self.coeffs, 2.0 * (xi - self.a) / (self.b - self.a) - 1.0)
        return v[..., :3], v[..., 3:]


def horner(u, coeffs):
    """sum_k coeffs[k] u^k at u (n,) -> (n, k), u clipped to [-1, 1] (Horner's rule)."""
    u = jnp.clip(u, -1.0, 1.0)[..., None]
    out = coeffs[-1] * jnp.ones_like(u)
    for k in range(coeffs.shape[0] - 2, -1, -1):
        out = out * u + coeffs[k]
    return out


@jax.custom_jvp
def _stored_poly(coeffs, u):
    """`horner` stored as one kernel (`materialise`), with the derivative in u as a second
    polynomial: the JVP of Horner's chain is a chain of pairs that needs every intermediate of
    the primal one, which XLA would recompute in each consumer (a large share of the fused
    operations of the EOM's JVP). The tangent in u is sum_k k c_k u^(k-1) du (zero where u is
    clipped), also stored once; the tangent in the coefficients (design sensitivities through
    the vehicle's modes) is the same polynomial of the tangent coefficients."""
    return materialise(horner(u, coeffs))


@functools.partial(_stored_poly.defjvp, symbolic_zeros=True)
def _stored_poly_jvp(primals, tangents):
    from jax.custom_derivatives import SymbolicZero

    coeffs, u = primals
    dc, du = tangents
    out = _stored_poly(coeffs, u)
    t = jnp.zeros_like(out)
    if not isinstance(dc, SymbolicZero):
        t = t + horner(u, dc)  # linear in the coefficients
    if not isinstance(du, SymbolicZero):
        k = jnp.arange(1, coeffs.shape[0], dtype=coeffs.dtype)[:, None]
        slope = _stored_poly(coeffs[1:] * k, u)  # d/du, a primal value: stored once
        inside = (jnp.abs(u) <= 1.0)[..., None]
        t = t + jnp.where(inside, slope, 0.0) * du[..., None]
    return out, t


class FlatPanels(eqx.Module):
    """The three flat, uniformly loaded panels (upper, forebody, nacelle), stacked (3, ...).

    Attributes:
        normal, tangent: (3, 2) outward normal and aft tangent of the rigid panel, body axes.
        s: (3, n) running length from the leading edge [ft]; log10_s: its log10 (friction).
        x, z: (3, n) node positions relative to the CG, body axes [ft].
        offset: (3, n) zeta - z_cg [ft].
        phi, dphi: (3, n, 3) mode shapes and slopes at the nodes.
        G: (3, n, 9) load weights; G_sum: (3, 9) their sums (uniform loads).
    """

    normal: jax.Array
    tangent: jax.Array
    s: jax.Array
    log10_s: jax.Array
    x: jax.Array
    z: jax.Array
    offset: jax.Array
    phi: jax.Array
    dphi: jax.Array
    G: jax.Array
    G_sum: jax.Array


class Elevator(eqx.Module):
    """The all-moving elevator: a flat plate hinged at its leading edge, both faces wetted.

    Its nodes rotate with the plate, so positions are formed per point from the hinge and the
    running length: x_j = x_h - s_j cos(a), z_j = z_h + s_j sin(a), a = delta_e + dtau2.

    Attributes:
        s, W: (n,) running length from the hinge [ft] and weights [ft]; log10_s: log10(s).
        W_sum, Ws_sum: sum W, sum W s (exact: c_e, c_e^2/2).
        x_h, z_h: hinge relative to the CG, body axes [ft]. d_h: z_hinge - z_cg [ft].
        phi_h, dphi_h: (3,) mode shape and slope at the hinge station.
    """

    s: jax.Array
    log10_s: jax.Array
    W: jax.Array
    W_sum: jax.Array
    Ws_sum: jax.Array
    x_h: jax.Array
    z_h: jax.Array
    d_h: jax.Array
    phi_h: jax.Array
    dphi_h: jax.Array


class Aftbody(eqx.Module):
    """The plume-loaded aftbody (Chavez-Schmidt pressure, docs/contract.md §6.1).

    Pressure nodes are plume-graded per flight condition (``aero.plume_map``); friction nodes
    are fixed (``aero.sqrt_map`` along the surface).

    Attributes:
        normal, tangent: (2,) rigid outward normal and aft tangent, body axes.
        L_a: axial length [ft]. cos_a, tan_a: of the surface angle theta_a to the body axis.
        xi0, zeta0: nozzle-exit top (the surface's leading edge), geometry frame [ft].
        x0, z0: x_cg - xi0 and zeta0 - z_cg [ft] (the closed-form moment's arms).
        table: `ChebTable` of the modes on [xi0, L].
        s_f: (n,) friction running lengths [ft]; G_f: (n, 9) friction load weights.
    """

    normal: jax.Array
    tangent: jax.Array
    L_a: jax.Array
    cos_a: jax.Array
    tan_a: jax.Array
    xi0: jax.Array
    zeta0: jax.Array
    x0: jax.Array
    z0: jax.Array
    table: ChebTable
    s_f: jax.Array
    G_f: jax.Array


class Surfaces(eqx.Module):
    """Everything the per-point model needs that depends only on the vehicle.

    Attributes:
        flat: `FlatPanels`. aft: `Aftbody`. elev: `Elevator`.
        Phi1, Phi2: (3,) mode slopes at the nose and tail (eq. 28).
        eps_n: nacelle underside slope [rad]. z_thrust: thrust line below the CG [ft].
    """

    flat: FlatPanels
    aft: Aftbody
    elev: Elevator
    Phi1: jax.Array
    Phi2: jax.Array
    eps_n: jax.Array
    z_thrust: jax.Array


def _segment(vehicle, start, tangent_geo, s):
    pos = start[None, :] + s[:, None] * tangent_geo[None, :]
    body = to_body(vehicle, pos)
    return pos[:, 0], pos[:, 1], body[:, 0], body[:, 1]


def build_surfaces(vehicle, modes) -> Surfaces:
    """Precompute `Surfaces` for ``vehicle`` with its ``modes`` (pure, differentiable)."""
    dt = modes.coeffs.dtype
    n = int(vehicle.options.n_nodes)
    geo = geometry(vehicle)
    S = geo.surfaces
    L = vehicle.L

    def modes_at(xi):
        xi = jnp.clip(xi, 0.0, L)
        return modes.phi(xi), modes.dphi(xi)

    def panel(name):
        sf = S[name]
        tg = (sf["end"] - sf["start"]) / sf["length"]
        s, W = sqrt_map(sf["length"], n, dt)
        xi, zeta, x, z = _segment(vehicle, sf["start"], tg, s)
        phi, dphi = modes_at(xi)
        off = zeta - vehicle.z_cg
        return dict(normal=sf["normal"], tangent=sf["tangent"], s=s, log10_s=jnp.log10(s), x=x,
                    z=z, offset=off,
                    phi=phi, dphi=dphi, G=_weights(W, x, z, off, phi, dphi))

    parts = [panel(k) for k in FLAT_NAMES]
    flat = {k: jnp.stack([p[k] for p in parts]) for k in parts[0]}
    flat = FlatPanels(G_sum=jnp.sum(flat["G"], axis=1), **flat)

    # aftbody
    sa = S["aftbody"]
    tg_a = (sa["end"] - sa["start"]) / sa["length"]
    s_f, W_f = sqrt_map(sa["length"], n, dt)
    xi_f, zeta_f, x_f, z_f = _segment(vehicle, geo.exit_top, tg_a, s_f)
    phi_f, dphi_f = modes_at(xi_f)
    off_f = zeta_f - vehicle.z_cg
    table = ChebTable.fit(modes, geo.exit_top[0], L, N_CHEB_AFT)
    aft = Aftbody(
        normal=sa["normal"], tangent=sa["tangent"], L_a=vehicle.L_a,
        cos_a=jnp.cos(geo.theta_a), tan_a=jnp.tan(geo.theta_a),
        xi0=geo.exit_top[0], zeta0=geo.exit_top[1],
        x0=vehicle.x_cg - geo.exit_top[0], z0=geo.exit_top[1] - vehicle.z_cg,
        table=table, s_f=s_f, G_f=_weights(W_f, x_f, z_f, off_f, phi_f, dphi_f))

    # elevator
    s_e, W_e = sqrt_map(vehicle.c_e, n, dt)
    phi_h, dphi_h = modes_at(jnp.atleast_1d(vehicle.x_hinge))
    elev = Elevator(
        s=s_e, log10_s=jnp.log10(s_e), W=W_e, W_sum=jnp.sum(W_e), Ws_sum=jnp.sum(W_e * s_e),
        x_h=vehicle.x_cg - vehicle.x_hinge, z_h=vehicle.z_hinge - vehicle.z_cg,
        d_h=vehicle.z_hinge - vehicle.z_cg, phi_h=phi_h[0], dphi_h=dphi_h[0])

    return Surfaces(flat=flat, aft=aft, elev=elev, Phi1=modes.Phi1, Phi2=modes.Phi2,
                    eps_n=geo.eps_n, z_thrust=geo.z_thrust)
