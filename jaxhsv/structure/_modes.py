"""Natural modes of the free-free beam by the assumed-modes (Rayleigh-Ritz) method.

Paper §2.1 (eqs. 1-3: Lagrange's equations with assumed modes, frequencies from M^-1 K) and
docs/contract.md §5. Method (ours where the paper is silent):

1. Basis: two rigid modes + ``n_basis`` analytic uniform free-free modes (``_basis``).
2. Mass and stiffness matrices by Gauss-Legendre quadrature of m psi_i psi_j and
   EI psi_i'' psi_j'', plus the point masses m_k psi_i(xi_k) psi_j(xi_k).
3. The rigid subspace is removed exactly before the eigen-solve: every elastic mode of a free
   beam is M-orthogonal to the rigid modes (K annihilates them), so the elastic modes are
   x = Q v with Q = [-M_RR^-1 M_RE; I] and (K_EE) v = lambda (M_EE - M_ER M_RR^-1 M_RE) v.
   This drops the two zero eigenvalues *before* ``eigh``, so the degenerate zero pair never
   enters eigh's derivative (whose 1/(lambda_i - lambda_j) terms would be infinite).
4. Cholesky reduction, in flexibility form: K_EE = G G^T, B = G^-1 M~ G^-T, ``jnp.linalg.eigh``
   gives mu = 1/lambda; the largest mu are the lowest modes, which this form resolves to
   relative accuracy ~eps (float32 too). v = G^-T y / sqrt(mu) is mass-normalised. Keep the
   lowest ``n_modes``; sign so phi_i(0) > 0 (docs/contract.md §1).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
import numpy as np

from jaxhsv._compile.jit import compiled
from jaxhsv._contracts import validate as _validate

from ._basis import N_RIGID, basis_jax, quadrature_tables
from ._beam import Beam, mass_distribution, stiffness_distribution


class Modes(eqx.Module):
    """The first ``n_modes`` elastic modes of a :class:`Beam`.

    Mode i is phi_i(xi) = sum_j coeffs[j, i] psi_j(xi / L) with psi the rigid + uniform-beam
    basis; phi_i is mass-normalised (int m phi_i phi_j dxi + sum_k m_k phi_i(xi_k) phi_j(xi_k)
    = delta_ij, so phi has units (slug/ft)^-1/2 and eta ft slug^1/2, docs/contract.md §1), with
    phi_i(0) > 0.

    Attributes:
        omega: (n_modes,) natural frequencies [rad/s], ascending.
        coeffs: (2 + n_basis, n_modes) basis coefficients [(slug/ft)^-1/2].
        length: L [ft].
        n_basis: number of elastic basis functions (static).
    """

    omega: jnp.ndarray
    coeffs: jnp.ndarray
    length: jnp.ndarray
    n_basis: int = eqx.field(static=True)

    @property
    def n_modes(self) -> int:
        return self.coeffs.shape[-1]

    def _eval(self, xi, deriv):
        # cast outside jit: a Python float would otherwise be a static (recompiling) argument
        xi = jnp.asarray(xi, dtype=jnp.result_type(xi, self.coeffs.dtype))
        return _eval_modes(self, xi, deriv)

    def phi(self, xi):
        """Mode shapes phi_i(xi) [(slug/ft)^-1/2] (deflection positive down per unit eta_i).

        Args:
            xi: distance from the nose [ft], any shape; valid 0 <= xi <= L (NaN outside,
                with a 1e-6 L slack for rounding).

        Returns:
            Array of shape ``xi.shape + (n_modes,)``. Source: paper eq. 4, docs/contract.md §5.
        """
        return self._eval(xi, 0)

    def dphi(self, xi):
        """Mode slopes dphi_i/dxi [(slug/ft)^-1/2 / ft] at ``xi`` [ft]; shape ``xi.shape +
        (n_modes,)``; valid 0 <= xi <= L. A positive slope adds to the local incidence
        (docs/contract.md §1)."""
        return self._eval(xi, 1)

    def ddphi(self, xi):
        """Mode curvatures d2phi_i/dxi2 [(slug/ft)^-1/2 / ft^2]; shape ``xi.shape + (n_modes,)``."""
        return self._eval(xi, 2)

    @property
    def Phi1(self):
        """Phi1 = phi'(0), (n_modes,) [(slug/ft)^-1/2 / ft = rad per unit eta] (paper eq. 28)."""
        return self.dphi(jnp.zeros((), self.coeffs.dtype))

    @property
    def Phi2(self):
        """Phi2 = phi'(L), (n_modes,) [rad per unit eta] (paper eq. 28)."""
        return self.dphi(self.length)

    def delta_tau(self, eta):
        """Flexible rotations of the forebody and aftbody (paper eqs. 6-7, 28;
        docs/contract.md §1).

        Args:
            eta: modal coordinates [ft slug^1/2], shape (..., n_modes).

        Returns:
            (dtau1, dtau2) [rad], each of shape ``eta.shape[:-1]``: dtau1 = sum phi_i'(0) eta_i
            adds to alpha on the forebody, dtau2 = sum phi_i'(L) eta_i on the aftbody/elevator.
        """
        eta = jnp.asarray(eta)
        if not _is_floating(eta):
            eta = eta.astype(self.coeffs.dtype)
        if _validate.is_concrete(eta):
            _validate.check_shape("eta", eta, (None,) * (eta.ndim - 1) + (self.n_modes,))
            _validate.check_finite("eta", eta)
        return eta @ self.Phi1.astype(eta.dtype), eta @ self.Phi2.astype(eta.dtype)


@compiled(kind="point")
def _eval_modes(md, xi, deriv):
    u = xi / md.length
    tol = 1e-6  # relative slack at the ends for rounding in callers' xi (ours)
    inside = (u >= -tol) & (u <= 1.0 + tol)
    us = jnp.where(inside, u, 0.5)  # double where: no overflow of exp(b (u - 1)) outside
    vals = basis_jax(us, md.n_basis, deriv) @ md.coeffs.astype(us.dtype)
    vals = vals / md.length**deriv
    return jnp.where(inside[..., None], vals, jnp.nan)


def _is_floating(x):
    return jnp.issubdtype(jnp.result_type(x), jnp.floating)


def beam_matrices(beam: Beam):
    """Full assumed-modes mass and stiffness matrices of ``beam`` in the basis (rigid first).

    Returns:
        (M, K), each (2 + n_basis, 2 + n_basis): M [slug/ft], K [lbf/ft per ft of span].
        M_ij = int_0^L m psi_i psi_j dxi + sum_k m_k psi_i(xi_k) psi_j(xi_k),
        K_ij = int_0^L EI psi_i'' psi_j'' dxi (paper eqs. 1-3, Gauss-Legendre quadrature).
    """
    dt = beam.length.dtype
    u, w, psi, psi2 = (jnp.asarray(a, dt) for a in quadrature_tables(beam.n_basis, beam.n_quad))
    length = beam.length
    xi = u * length
    wm = w * mass_distribution(beam, xi)
    we = w * stiffness_distribution(beam, xi)
    mass = length * (psi.T * wm) @ psi
    pk = basis_jax(beam.point_positions / length, beam.n_basis, 0)
    mass = mass + (pk.T * beam.point_masses) @ pk
    stiff = (psi2.T * we) @ psi2 / length**3
    return mass, stiff


@compiled(kind="point")
def _solve(beam: Beam, n_modes: int):
    mass, stiff = beam_matrices(beam)
    r = N_RIGID
    m_rr, m_re, m_ee = mass[:r, :r], mass[:r, r:], mass[r:, r:]
    k_ee = stiff[r:, r:]
    # (2, n): rigid part of the M-orthogonal complement, M_RR^-1 M_RE with the 2 x 2 inverse
    # written out: a LAPACK solve here would be a batched call under vmap independent of the
    # Cholesky below, and two such calls at once can deadlock jaxlib's CPU pool (docstring of
    # `modes`); written out, the program's LAPACK calls form one chain.
    det = m_rr[0, 0] * m_rr[1, 1] - m_rr[0, 1] * m_rr[1, 0]
    x = jnp.stack([m_rr[1, 1] * m_re[0] - m_rr[0, 1] * m_re[1],
                   m_rr[0, 0] * m_re[1] - m_rr[1, 0] * m_re[0]]) / det
    m_t = m_ee - m_re.T @ x
    m_t = 0.5 * (m_t + m_t.T)
    # Flexibility form (ours): Cholesky of the elastic stiffness K_EE = G G^T and eigh of
    # B = G^-1 M~ G^-T, whose eigenvalues are mu = 1/lambda. eigh's absolute error is
    # eps * max|mu| = eps / lambda_1, so the *lowest* modes -- the ones kept -- come out with
    # relative accuracy ~eps, instead of eps * lambda_max / lambda_1 with the mass-Cholesky form
    # (which in float32 cost 1e-3 in Phi at n_basis = 40).
    g = jnp.linalg.cholesky(0.5 * (k_ee + k_ee.T))
    bm = jsl.solve_triangular(g, m_t, lower=True)
    bm = jsl.solve_triangular(g, bm.T, lower=True)  # G^-1 M~ G^-T (M~ symmetric)
    bm = 0.5 * (bm + bm.T)
    mu, y = jnp.linalg.eigh(bm)  # ascending in mu = descending in lambda
    mu = mu[::-1][:n_modes]
    y = y[:, ::-1][:, :n_modes]
    v = jsl.solve_triangular(g.T, y, lower=False) / jnp.sqrt(mu)  # mass-normalised: v^T M~ v = 1
    lam = 1.0 / mu
    coeffs = jnp.concatenate([-x @ v, v], axis=0)
    phi0 = basis_jax(jnp.zeros((), lam.dtype), beam.n_basis, 0) @ coeffs
    coeffs = coeffs * jnp.where(phi0 < 0, -1.0, 1.0).astype(coeffs.dtype)
    omega = jnp.sqrt(lam)
    return Modes(omega, coeffs, beam.length, beam.n_basis)


def modes(beam: Beam, n_modes: int = 3) -> Modes:
    """Natural frequencies and mass-normalised mode shapes of a free-free beam.

    Args:
        beam: the :class:`Beam` (lengths ft, masses slug/ft per unit span, EI lbf ft^2/ft).
        n_modes: number of elastic modes kept, 1 <= n_modes <= beam.n_basis (default 3, as the
            paper). Accuracy needs n_basis well above n_modes: exact (to quadrature) for a
            uniform beam at any n_basis; for the calibrated beam omega_3 is converged to 3e-5 with
            12, 6e-7 with 16, 7e-9 with 24 (Rayleigh-Ritz upper bounds, see docs/structure.md).

    Returns:
        :class:`Modes` with ``omega`` [rad/s] and callable ``phi``, ``dphi``; Phi1, Phi2,
        ``delta_tau``. The two rigid-body (zero-frequency) modes are excluded.

    Raises:
        ValueError: n_modes not an int in [1, n_basis], or ``beam`` not a Beam.

    Source: paper §2.1 eqs. 1-3 and §3.1 eqs. 27-28; docs/contract.md §5 and §1 (normalisation,
    sign).
    jit-compiled; differentiable with respect to every array field of the beam (the elastic
    eigenvalues must be distinct, which they are for a 1-D beam).

    Batches (jaxlib 0.10.x, CPU): independent batched LAPACK calls in one program can deadlock
    the intra-op pool (``scripts/repro_lapack_deadlock.py``; docs/structure.md "Many beams").
    ``jax.vmap(modes)`` is safe: its LAPACK calls (Cholesky, triangular solves, eigh) form one
    chain. Its gradient under vmap is not (the backward pass has independent triangular
    solves): for gradients of many beams use `modes_batched` (one beam at a time).
    """
    if not isinstance(beam, Beam):
        raise ValueError(f"beam must be a jaxhsv.structure.Beam; got {type(beam).__name__}")
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise ValueError(f"n_modes={n_modes!r} must be an int in [1, {beam.n_basis}]")
    _validate.check_range("n_modes", n_modes, 1, beam.n_basis)
    return _solve(beam, int(n_modes))


def modes_batched(beams: Beam, n_modes: int = 3) -> Modes:
    """`modes` of a batch of beams (every array field with a leading batch axis), one beam at
    a time (``jax.lax.map``), so that every LAPACK call is unbatched.

    Use it instead of ``jax.vmap(modes)`` inside a program that also differentiates the modes
    or makes other batched LAPACK calls (``jnp.linalg.eig``/``eigh``/``solve``/``cholesky``
    under vmap): such calls can deadlock jaxlib 0.10's CPU thread pool when they run at the same
    time (docs/structure.md "Many beams"). Differentiable like `modes`; returns `Modes` whose
    arrays have the leading batch axis.
    """
    if not isinstance(beams, Beam):
        raise ValueError(f"beams must be a jaxhsv.structure.Beam; got {type(beams).__name__}")
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise ValueError(f"n_modes={n_modes!r} must be an int in [1, {beams.n_basis}]")
    _validate.check_range("n_modes", n_modes, 1, beams.n_basis)
    arrays, static = eqx.partition(beams, eqx.is_array)
    one = lambda a: _solve(eqx.combine(a, static), int(n_modes))
    return jax.lax.map(one, arrays)


__all__ = ["Modes", "modes", "modes_batched", "beam_matrices"]
