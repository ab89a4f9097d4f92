"""Longitudinal equations of motion of a flexible air-breathing hypersonic vehicle
(docs/contract.md §8).

The paper's eq. 26 with its misprints corrected (q_dot = M/I_yy, theta_dot = Q), flat Earth,
constant g, written once for any ``AbstractModel`` (the physics-based model or a curve fit).
"""

import jax
import jax.numpy as jnp

from .._compile.ad import jacfwd_columns
from .._compile.jit import compiled
from ..models.base import AbstractModel, Forces


RIGID_STATES = ("V", "alpha", "Q", "theta", "h")
INPUTS = ("delta_e", "phi")
STATE_UNITS = {"V": "ft/s", "alpha": "rad", "Q": "rad/s", "theta": "rad", "h": "ft"}


def state_names(n_modes: int) -> tuple[str, ...]:
    """Names of the 5 + 2 n_modes states in order (V, alpha, Q, theta, h, eta1, eta1_dot, ...).

    Args:
        n_modes: number of elastic modes (0 for a rigid model, 3 for the flexible models).

    Returns:
        Tuple of state names (docs/contract.md §1 order).
    """
    out = list(RIGID_STATES)
    for i in range(1, n_modes + 1):
        out += [f"eta{i}", f"eta{i}_dot"]
    return tuple(out)


def state_units(n_modes: int) -> tuple[str, ...]:
    """Units of the states of ``state_names(n_modes)`` (eta in ft*slug^0.5, docs/contract.md
    §1)."""
    out = [STATE_UNITS[s] for s in RIGID_STATES]
    for _ in range(n_modes):
        out += ["ft*slug^0.5", "ft*slug^0.5/s"]
    return tuple(out)


class StateIndex:
    """Index helper for the state vector of a model with ``n_modes`` elastic modes.

    ``StateIndex(3).eta`` is the index array of (eta1, eta2, eta3), ``.eta_dot`` of their rates;
    ``V, alpha, Q, theta, h`` are the fixed rigid indices 0..4; ``names`` the state names.
    """

    V, alpha, Q, theta, h = 0, 1, 2, 3, 4

    def __init__(self, n_modes: int):
        self.n_modes = int(n_modes)
        self.n = 5 + 2 * self.n_modes
        self.eta = tuple(5 + 2 * i for i in range(self.n_modes))
        self.eta_dot = tuple(6 + 2 * i for i in range(self.n_modes))
        self.names = state_names(self.n_modes)

    def __getitem__(self, name: str) -> int:
        return self.names.index(name)


def split_state(x, n_modes: int):
    """(V, alpha, Q, theta, h, eta (n_modes,), eta_dot (n_modes,)) from a state vector ``x``."""
    eta = x[5::2][:n_modes]
    eta_dot = x[6::2][:n_modes]
    return x[0], x[1], x[2], x[3], x[4], eta, eta_dot


def eom_and_forces(model: AbstractModel, x, u) -> tuple[jax.Array, Forces]:
    """State derivative and the forces it came from (docs/contract.md §8).

    Args:
        model: any ``AbstractModel``.
        x: state, shape (5 + 2 n_modes,): V [ft/s], alpha [rad], Q [rad/s], theta [rad],
            h [ft], then (eta_i [ft*slug^0.5], eta_i_dot [ft*slug^0.5/s]) for each mode.
        u: input, shape (2,): delta_e [rad], phi [-].

    Returns:
        (xdot, forces): xdot the same shape and dtype as ``x``; ``forces.regime`` the model's
        validity flags at this point.

    References:
        Paper eq. 26 corrected as in docs/contract.md §8 (q_dot = M/I_yy, theta_dot = Q).
    """
    x = jnp.asarray(x)
    dt = jnp.result_type(x, float)
    x = x.astype(dt)
    u = jnp.asarray(u, dt)
    n = model.n_modes
    V, alpha, Q, theta, h, eta, eta_dot = split_state(x, n)
    de, phi = u[0], u[1]
    f = model.forces(V, h, alpha, Q, eta, eta_dot, de, phi)
    m = jnp.asarray(model.mass, dt)
    Iyy = jnp.asarray(model.Iyy, dt)
    g = jnp.asarray(model.g, dt)
    gamma = theta - alpha
    T, D, L, M = (jnp.asarray(v, dt) for v in (f.T, f.D, f.L, f.M))
    Vdot = (T * jnp.cos(alpha) - D) / m - g * jnp.sin(gamma)
    alphadot = (-T * jnp.sin(alpha) - L) / (m * V) + Q + (g / V) * jnp.cos(gamma)
    Qdot = M / Iyy
    thetadot = Q
    hdot = V * jnp.sin(gamma)
    rigid = jnp.stack([Vdot, alphadot, Qdot, thetadot, hdot])
    if n == 0:
        return rigid, f
    omega = jnp.asarray(model.omega, dt)
    zeta = jnp.asarray(model.zeta, dt)
    N = jnp.asarray(f.N, dt)
    eta_ddot = -2.0 * zeta * omega * eta_dot - omega**2 * eta + N
    flex = jnp.stack([eta_dot, eta_ddot], axis=-1).reshape(-1)
    return jnp.concatenate([rigid, flex]), f


def eom(model: AbstractModel, x, u) -> jax.Array:
    """State derivative xdot = f(x, u) of docs/contract.md §8 for any model.

    Args:
        model: any ``AbstractModel`` (n_modes elastic modes).
        x: state, shape (5 + 2 n_modes,), order (V, alpha, Q, theta, h, eta1, eta1_dot, ...)
            in ft/s, rad, rad/s, rad, ft, ft*slug^0.5, ft*slug^0.5/s.
        u: inputs (delta_e [rad], phi [-]).

    Returns:
        xdot, same shape and dtype as ``x``. Where the model flags the point invalid its forces
        are NaN, so xdot is NaN (the regime is available from ``eom_and_forces``).

    References:
        Paper eq. 26 with the misprints corrected (docs/contract.md §8).
    """
    return eom_and_forces(model, x, u)[0]


eom_jit = compiled(eom, kind="point", inline_under_trace=False)


def eom_jacobian(model: AbstractModel, x, u):
    """State derivative and its Jacobians from one trace of the model (the shared kernel).

    A forward-mode Jacobian, one column per loop iteration (the same numbers as ``jax.jacfwd``
    to rounding, compiled in less than half the time), returns the value as auxiliary output of the same forward pass, so a program that
    needs f, A and B holds one copy of the model's graph (STYLE: value and Jacobian together).
    Trim (every iteration), linearisation and the envelope use it.

    Args:
        model: any ``AbstractModel``.
        x: state (5 + 2 n_modes,) in docs/contract.md §1 units; u: input (delta_e [rad], phi [-]).

    Returns:
        (xdot (n,), A = d xdot/dx (n, n), B = d xdot/du (n, 2), regime int32 flags at (x, u)).
    """
    x = jnp.asarray(x)
    dt = jnp.result_type(x, float)
    x = x.astype(dt)
    u = jnp.asarray(u, dt)
    n_x = x.shape[0]

    def f(z):
        xdot, forces = eom_and_forces(model, z[:n_x], z[n_x:])
        return xdot, (xdot, forces.regime)

    J, (xdot, regime) = jacfwd_columns(f, jnp.concatenate([x, u]), has_aux=True)
    return xdot, J[:, :n_x], J[:, n_x:], jnp.asarray(regime, jnp.int32)


#: ``eom_jacobian`` compiled once per (model structure, dtype) and shared by every caller in the
#: process: the eager trim's iterations and ``linearize``, so a trim then a linearisation compile the
#: model once.
#: With the on-disk program store on (``jaxhsv._compile.aot``; the CLI turns it on) a later process
#: loads the serialised program instead of tracing the model again.
eom_jacobian_jit = compiled(eom_jacobian, kind="point", store_name="eom_jacobian",
                            inline_under_trace=False)
