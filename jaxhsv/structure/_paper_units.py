"""Modal coordinates in the paper's normalisation (docs/contract.md §1, §5; docs/structure.md).

Our modes are mass-normalised with phi_i(0) > 0 (docs/contract.md §1). The paper does not state its
normalisation or sign convention, so its Table 7 eta cannot be compared with ours directly.
A physical deflection w = sum phi_i eta_i is the same in any normalisation: if the paper's mode i
is phi_p,i = s_i c_i phi_i (s_i = +-1, c_i > 0), its generalised mass is
mu_i = int m phi_p,i^2 = c_i^2 and the same deflection has eta_p,i = s_i eta_i / c_i. This module
implements that map, with the paper's (s_i, mu_i) as *named, documented hypotheses*:

- ``PAPER_GENERALIZED_MASS = 18.62`` [ours, derived]: the one common generalised mass that makes
  the paper's printed COM (Tables 2-6 with N_i = qbar S C_Ni, S = 17 ft^2/ft [parker]) satisfy
  its own modal equations mu omega_i^2 eta_i = N_i at the Table 7 state (measured per mode:
  18.675, 18.931, 18.263; mean 18.62). *Verified*: the number, recomputed from the printed tables
  (tests/structure/test_structure_paper_units.py). *Hypothesis*: that the paper's modes are mass-normalised
  up to this common factor. The same evidence fits equally well "unit generalised mass
  (mu = 1) and C_Ni = N_i / qbar with no S" (factor 17.0, 9 % off): the clue fixes S/mu only,
  and the paper gives neither S nor mu.
- ``PAPER_MODE_SIGNS = (-1, -1, -1)`` [ours, hypothesis]: the paper's modes point the other way,
  phi_p,i(0) < 0. Mode 1 is supported by the paper's own numbers (its Delta tau_1 = -2.38 deg
  with eta_1 < 0 needs phi_p,1'(0) > 0, i.e. phi_p,1(0) < 0 by the free-free oscillation
  property, and mode 1 dominates Delta tau_1 for any beam with comparable slopes); modes 2 and 3
  only follow the same convention. Against it: the printed C_N1^{delta_e} < 0 has the sign of
  *our* mode 1 (phi_1(L) > 0), not the flipped one.

Delta tau (eqs. 6-7) does not depend on (s, c), so it gives no evidence on either; see
docs/structure.md "The paper's normalisation of eta" for the derivation and the numbers.
"""

import jax.numpy as jnp

from ._basis import gauss_legendre_01
from ._modes import Modes


#: Common generalised mass of the paper's modes [slug/ft per unit span] under the hypothesis
#: above [ours, derived from the printed Tables 6-7 with S = 17 ft^2/ft [parker]; a hypothesis].
PAPER_GENERALIZED_MASS = 18.62
#: Signs of the paper's modes relative to ours (docs/contract.md §1: phi_i(0) > 0) [ours,
#: hypothesis].
PAPER_MODE_SIGNS = (-1.0, -1.0, -1.0)

NORMALIZATIONS = ("mass", "paper-com", "nose", "length")


def eta_to_paper(eta, *, generalized_mass=PAPER_GENERALIZED_MASS, signs=PAPER_MODE_SIGNS):
    """Our (mass-normalised, phi_i(0) > 0) modal coordinates in another normalisation.

    eta_p,i = s_i eta_i / sqrt(mu_i): the same physical deflection w = sum phi_i eta_i written in
    modes phi_p,i = s_i sqrt(mu_i) phi_i whose generalised masses are mu_i.

    Args:
        eta: modal coordinates [ft slug^1/2, docs/contract.md §1], shape (..., n).
        generalized_mass: mu_i of the target modes [slug/ft], scalar or shape (n,), > 0.
            Default: the paper hypothesis ``PAPER_GENERALIZED_MASS`` (module docstring);
            ``generalized_mass(modes, name)`` gives the other named normalisations.
        signs: s_i = +-1, shape (n,) (or scalar). Default ``PAPER_MODE_SIGNS``.

    Returns:
        eta_p, shape of ``eta`` (units of eta / sqrt(mu)).

    Verified (tests): it preserves w and Delta tau (with the slopes converted the other way),
    inverts with ``eta_from_paper``, is the identity for mu = 1, s = +1. Not verified: that the
    default reproduces the paper's normalisation (a hypothesis, see the module docstring).
    """
    eta = jnp.asarray(eta)
    dt = jnp.result_type(eta, float)
    mu = jnp.asarray(generalized_mass, dt)
    s = jnp.asarray(signs, dt)
    return s * eta.astype(dt) / jnp.sqrt(mu)


def eta_from_paper(eta_paper, *, generalized_mass=PAPER_GENERALIZED_MASS,
                   signs=PAPER_MODE_SIGNS):
    """Inverse of :func:`eta_to_paper`: eta_i = s_i sqrt(mu_i) eta_p,i (same arguments)."""
    eta_paper = jnp.asarray(eta_paper)
    dt = jnp.result_type(eta_paper, float)
    mu = jnp.asarray(generalized_mass, dt)
    s = jnp.asarray(signs, dt)
    return s * jnp.sqrt(mu) * eta_paper.astype(dt)


def generalized_mass(modes: Modes, normalization: str):
    """Generalised masses mu_i [slug/ft] that our mass-normalised modes get when rescaled to a
    named normalisation (pass the result to :func:`eta_to_paper`).

    Args:
        modes: our :class:`Modes` (mass-normalised).
        normalization: ``"mass"`` (mu = 1: ours), ``"paper-com"`` (the hypothesis
            ``PAPER_GENERALIZED_MASS``, common to all modes), ``"nose"`` (|phi_p(0)| = 1:
            mu_i = 1/phi_i(0)^2), ``"length"`` (int_0^L phi_p^2 dxi = L, the classical
            dimensionless uniform-beam modes: mu_i = L / int phi_i^2 dxi).

    Returns:
        (n_modes,) array of mu_i.
    """
    if normalization not in NORMALIZATIONS:
        raise ValueError(f"normalization={normalization!r} is not one of {list(NORMALIZATIONS)}")
    dt = modes.coeffs.dtype
    n = modes.n_modes
    if normalization == "mass":
        return jnp.ones((n,), dt)
    if normalization == "paper-com":
        return jnp.full((n,), PAPER_GENERALIZED_MASS, dt)
    if normalization == "nose":
        return 1.0 / modes.phi(jnp.zeros((), dt)) ** 2
    u, w = gauss_legendre_01(96)  # 96 nodes: phi is smooth (basis up to n_basis 40 resolved)
    phi = modes.phi(jnp.asarray(u, dt) * modes.length)
    l2 = modes.length * jnp.sum(jnp.asarray(w, dt)[:, None] * phi**2, axis=0)
    return modes.length / l2


__all__ = [
    "PAPER_GENERALIZED_MASS",
    "PAPER_MODE_SIGNS",
    "NORMALIZATIONS",
    "eta_to_paper",
    "eta_from_paper",
    "generalized_mass",
]
