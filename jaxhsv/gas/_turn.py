"""One signed-turning-angle function for the panel aerodynamics (docs/contract.md §3, §6.1)."""

import equinox as eqx
import jax
import jax.numpy as jnp

from .._compile.fusion import materialise
from .._compile.jit import compiled
from .._contracts.results import Regime
from .._contracts.safe import double_where
from ._common import as_float, check_gamma, regime_or
from ._prandtl_meyer import _expansion_unchecked
from ._shocks import _oblique_unchecked


class TurnResult(eqx.Module):
    """State behind a supersonic turn, as ratios to the upstream state.

    Attributes:
        M2: downstream Mach number [-].
        p_ratio: p2/p1 [-].
        T_ratio: T2/T1 [-].
        rho_ratio: rho2/rho1 [-].
        p0_ratio: p02/p01 [-] (1 for an expansion or no turn).
        beta: wave angle [rad] of the shock for delta > 0; for delta <= 0 the Mach angle
            asin(1/M1) (the leading Mach wave of the fan, the continuous limit of the shock).
        regime: int32 ``jaxhsv.Regime`` flags: DETACHED_SHOCK, PRANDTL_MEYER_LIMIT, SUBSONIC,
            NONFINITE_INPUT (any of them makes every other field NaN).
    """

    M2: jax.Array
    p_ratio: jax.Array
    T_ratio: jax.Array
    rho_ratio: jax.Array
    p0_ratio: jax.Array
    beta: jax.Array
    regime: jax.Array


def turn(M1, delta, gamma=1.4):
    """Downstream state of a supersonic stream turned by a signed angle ``delta``.

    delta > 0 (into the flow): weak attached oblique shock with deflection delta
    (:func:`oblique_shock`). delta < 0 (away from the flow): Prandtl-Meyer expansion through
    |delta| (:func:`expansion`). delta = 0: the freestream (unit ratios). Both branches are
    evaluated on safe inputs and selected with a double where, so the result is continuous and
    its gradients are finite everywhere valid; at delta = 0 the two one-sided derivatives of
    p2/p1 are equal (both are the linear-theory slope gamma M1^2/sqrt(M1^2 - 1)), and at
    delta = 0 exactly the derivative returned is that common value. (The wave angle ``beta``
    has a kink at delta = 0: a shock's angle grows with delta, the fan's leading wave does not.)

    Args:
        M1: upstream Mach number [-], > 1. Any shape (broadcast with ``delta``).
        delta: signed turning angle [rad]; valid -(nu_max - nu(M1)) < delta <= theta_max(M1).
        gamma: ratio of specific heats [-], > 1.

    Returns:
        :class:`TurnResult`. Out-of-domain points are NaN with the reason in ``regime``:
        DETACHED_SHOCK (delta > theta_max), PRANDTL_MEYER_LIMIT (expansion to vacuum),
        SUBSONIC (M1 <= 1), NONFINITE_INPUT. Never raises on ``M1``/``delta`` values (it is
        the panel aerodynamics' primitive and runs on traced values); raises only for a
        concrete ``gamma`` <= 1.

    References:
        Oblique shock: NACA Report 1135 eqs. 138-150; Prandtl-Meyer: eq. 171; the panel use:
        paper section 2.2.1 and docs/contract.md §6.1. Linear limit: Ackeret,
        Cp = 2 delta/sqrt(M^2 - 1) (Anderson, *Modern Compressible Flow*, sec. 9.7).
    """
    check_gamma(gamma)
    static = float(gamma) if isinstance(gamma, (int, float)) else None
    return _turn(M1, delta, gamma, static_gamma=static)


@compiled(filter=False, static_argnames=("static_gamma",))
def _turn(M1, delta, gamma, static_gamma=None):
    # static_gamma: gamma as a Python float when the caller gave one (the static-gamma
    # Prandtl-Meyer solver of _prandtl_meyer; one compiled program per value)
    M1, delta, gamma = as_float(M1, delta, gamma)
    M1, delta = jnp.broadcast_arrays(M1, delta)
    return _turn_lanes(M1, delta, None, gamma, static_gamma)


def turn_with_pair(M1, delta, delta_pair, gamma=1.4):
    """`turn` of the faces ``delta`` (..., S) and of the pairs +-``delta_pair`` (..., P), with one
    shock and one expansion per pair [ours].

    Of two faces turned by +d and -d (the elevator plate's two faces) one is a compression
    through |d| and the other an expansion through |d|, so a pair needs one oblique shock and
    one Prandtl-Meyer expansion, not two of each (under ``vmap`` both branches of `turn` are
    evaluated for every face). Returns a `TurnResult` over (..., S + 2P) faces: ``delta``'s,
    then (+d_0, -d_0, +d_1, -d_1, ...); values as `turn` of the same angles, and derivatives
    too (at d = 0 the -d face takes the shock branch at zero deflection, whose derivatives are
    the expansion's there; only ``beta``'s one-sided derivatives differ, as in `turn`).
    ``M1`` (...,) is shared by all faces. A Python-float ``gamma`` lets the expansions use the
    static-gamma inverse Prandtl-Meyer solver (`_prandtl_meyer._inverse_pm_static`). Inside the
    library only: no argument checks.
    """
    static = float(gamma) if isinstance(gamma, (int, float)) else None
    M1, delta, delta_pair, gamma = as_float(M1, delta, delta_pair, gamma)
    return _turn_lanes(M1[..., None], delta, delta_pair, gamma, static)


def _turn_lanes(M1, delta, delta_pair, gamma, static_gamma=None):
    S = delta.shape[-1] if delta_pair is not None else None
    if delta_pair is not None:
        P = delta_pair.shape[-1]
        M1 = jnp.broadcast_to(M1, delta.shape[:-1] + (S + P,))
        d_all = jnp.concatenate([delta, delta_pair], axis=-1)
    else:
        d_all = delta
    finite = jnp.isfinite(M1) & jnp.isfinite(d_all) & jnp.isfinite(gamma)
    supersonic = M1 > 1
    Ms = double_where(finite & supersonic, M1, 2.0)
    comp = d_all > 0
    # each branch sees a safe, in-domain angle where it is not selected (double where); a pair
    # lane's two branches both see |d|, written so that its derivative is +1 for d > 0, -1 else
    th_shock = double_where(finite & comp, d_all, 0.0)
    th_exp = double_where(finite & ~comp, -d_all, 0.0)
    if delta_pair is not None:
        mag = jnp.where(comp[..., S:], d_all[..., S:], -d_all[..., S:])
        mag = double_where(finite[..., S:], mag, 0.0)
        th_shock = jnp.concatenate([th_shock[..., :S], mag], axis=-1)
        th_exp = jnp.concatenate([th_exp[..., :S], mag], axis=-1)
    sh = _oblique_unchecked(Ms, th_shock, gamma)
    ex = _expansion_unchecked(Ms, th_exp, gamma, static_gamma=static_gamma)
    mu = jnp.arcsin(1.0 / Ms)
    if delta_pair is not None:
        # faces: singles, then per pair (+d: shock where d > 0; -d: shock where d <= 0)
        def faces(a):
            a_s, a_p = a[..., :S], a[..., S:]
            pair = jnp.stack([a_p, a_p], axis=-1).reshape(a_p.shape[:-1] + (2 * P,))
            return jnp.concatenate([a_s, pair], axis=-1)

        sh, ex = jax.tree_util.tree_map(faces, sh), jax.tree_util.tree_map(faces, ex)
        Ms, mu, finite, supersonic = faces(Ms), faces(mu), faces(finite), faces(supersonic)
        cp = comp[..., S:]
        comp = jnp.concatenate(
            [comp[..., :S], jnp.stack([cp, ~cp], axis=-1).reshape(cp.shape[:-1] + (2 * P,))],
            axis=-1)

    def pick(a, b):
        return jnp.where(comp, a, b)

    M2 = pick(sh.M2, ex.M2)
    p = pick(sh.p_ratio, ex.p_ratio)
    T = pick(sh.T_ratio, ex.T_ratio)
    rho = pick(sh.rho_ratio, ex.rho_ratio)
    p0 = pick(sh.p0_ratio, jnp.ones_like(M2))
    beta = pick(sh.beta, mu)
    branch_regime = pick(sh.regime, ex.regime)
    regime = regime_or(
        (~finite, Regime.NONFINITE_INPUT),
        (finite & ~supersonic, Regime.SUBSONIC),
    ) | jnp.where(finite & supersonic, branch_regime, jnp.int32(0))
    regime, valid = materialise((regime, regime == 0))  # jaxhsv._compile.fusion
    nan = lambda v: jnp.where(valid, v, jnp.nan)
    return TurnResult(
        M2=nan(M2),
        p_ratio=nan(p),
        T_ratio=nan(T),
        rho_ratio=nan(rho),
        p0_ratio=nan(p0),
        beta=nan(beta),
        regime=regime,
    )
