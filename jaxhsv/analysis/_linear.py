"""Linearisation, poles, transmission zeros and mode classification (docs/contract.md §10).

A and B are exact Jacobians of the equations of motion (``jax.jacfwd``), from the compiled
kernel ``dynamics.eom_jacobian_jit`` that the trim's iterations also call, so a trim followed by
a linearisation compiles the model once. A central-difference cross-check is available on request (``check=True``): it
compiles a second program, so it is opt-in. Poles, zeros and modes work on concrete
numbers (NumPy/SciPy), after the linearisation.
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._contracts.validate import is_concrete
from ..dynamics._eom import INPUTS, eom, eom_jacobian_jit, state_names
from ..models.base import AbstractModel
from ._trim import TrimResult, trimmed_with


OUTPUTS = ("V", "h", "gamma", "alpha")


class StateSpace(eqx.Module):
    """Linear model xdot = A dx + B du, y = C dx + D du about (x0, u0).

    Attributes:
        A: (n, n) [docs/contract.md §1 state units per s]; B: (n, 2); C: (4, n); D: (4, 2).
        x0: operating state (n,); u0: operating input (2,).
        fd_max_rel_diff: largest relative difference between the AD and central-difference
            Jacobians [A B] (see ``linearize``); NaN unless ``linearize(..., check=True)``.
        states, inputs, outputs: names (static).
    """

    A: jax.Array
    B: jax.Array
    C: jax.Array
    D: jax.Array
    x0: jax.Array
    u0: jax.Array
    fd_max_rel_diff: jax.Array
    states: tuple = eqx.field(static=True, default=())
    inputs: tuple = eqx.field(static=True, default=INPUTS)
    outputs: tuple = eqx.field(static=True, default=OUTPUTS)


def _output_matrix(n_x):
    C = np.zeros((len(OUTPUTS), n_x))
    C[0, 0] = 1.0  # V
    C[1, 4] = 1.0  # h
    C[2, 3], C[2, 1] = 1.0, -1.0  # gamma = theta - alpha
    C[3, 1] = 1.0  # alpha
    return C


def _fd_steps(x, u, dtype):
    """Central-difference steps: eps^(1/3) * max(|value|, typical scale) per variable (ours)."""
    eps = float(np.finfo(dtype).eps)
    n_x = x.shape[0]
    scale = np.ones(n_x + 2)
    scale[0], scale[4] = 100.0, 100.0  # V [ft/s], h [ft]
    scale[1:4] = 0.01  # alpha, Q, theta
    scale[5:n_x] = 0.01  # eta, eta_dot
    scale[n_x:] = 0.01  # delta_e, phi
    if is_concrete(x) and is_concrete(u):
        z = np.concatenate([np.asarray(x, float), np.asarray(u, float)])
        return eps ** (1.0 / 3.0) * np.maximum(np.abs(z), scale)
    z = jax.lax.stop_gradient(jnp.concatenate([x, u]))  # traced: steps are not differentiated
    return eps ** (1.0 / 3.0) * jnp.maximum(jnp.abs(z), jnp.asarray(scale, z.dtype))


def _fd_rel(J, J_fd, xp=jnp):
    """Largest elementwise relative difference of J_fd from J, with a floor from the row and
    column magnitudes so structurally tiny entries do not dominate (ours)."""
    row = xp.max(xp.abs(J), axis=1, keepdims=True)
    col = xp.max(xp.abs(J), axis=0, keepdims=True)
    floor = 1e-6 * xp.sqrt(row * col) + xp.finfo(J.dtype).tiny
    return xp.max(xp.abs(J - J_fd) / xp.maximum(xp.abs(J), floor))


@eqx.filter_jit
def _fd_check(model, x0, u0, A, B, steps):
    """Traced path (e.g. under a transformation): the central differences in one program."""
    f = lambda x, u: eom(model, x, u)
    n_x = x0.shape[0]
    z0 = jnp.concatenate([x0, u0])
    fz = lambda z: f(z[:n_x], z[n_x:])
    E = jnp.eye(n_x + 2, dtype=x0.dtype) * steps[None, :]
    cols = jax.vmap(lambda e: (fz(z0 + e) - fz(z0 - e)) / (2 * jnp.linalg.norm(e)))(E)
    return _fd_rel(jnp.concatenate([A, B], axis=1), cols.T)


def _fd_check_kernel(model, x0, u0, A, B, steps):
    """Concrete path: the same central differences from 2 (n_x + 2) calls of the shared
    compiled kernel ``eom_jacobian_jit`` (its xdot output), so the check compiles nothing new
    (a separate finite-difference program would be a second copy of the model to compile)."""
    n_x = x0.shape[0]
    z0 = np.concatenate([np.asarray(x0), np.asarray(u0)])
    steps = np.asarray(steps)
    cols = []
    for j in range(n_x + 2):
        e = np.zeros_like(z0)
        e[j] = steps[j]
        fp, fm = (np.asarray(eom_jacobian_jit(model, jnp.asarray(z[:n_x]),
                                              jnp.asarray(z[n_x:]))[0])
                  for z in (z0 + e, z0 - e))
        cols.append((fp - fm) / (2 * np.linalg.norm(e)))
    J = np.concatenate([np.asarray(A), np.asarray(B)], axis=1)
    return jnp.asarray(_fd_rel(J, np.stack(cols, axis=1), xp=np), x0.dtype)


def linearize(model: AbstractModel, operating_point, u=None, *, check: bool = False
              ) -> StateSpace:
    """Linearise the equations of motion of docs/contract.md §8 about an operating point.

    Args:
        model: any ``AbstractModel``.
        operating_point: a ``TrimResult`` (its ``x`` and ``u``), or a state x, shape
            (5 + 2 n_modes,), with ``u`` given.
        u: input (delta_e [rad], phi [-]) when ``operating_point`` is a state.
        check: also compute a central-difference Jacobian and report the largest relative
            difference in ``fd_max_rel_diff`` (default off; with concrete inputs it reuses the
            compiled kernel, 2 (n_x + 2) evaluations; under a transformation it is a second
            program).

    Returns:
        ``StateSpace`` with A = df/dx, B = df/du by ``jax.jacfwd`` (exact), outputs V [ft/s],
        h [ft], gamma = theta - alpha [rad], alpha [rad] (C constant, D = 0), and
        ``fd_max_rel_diff``: with ``check``, the largest elementwise relative difference between
        [A B] and a central-difference Jacobian with steps eps^(1/3) max(|z|, scale) (ours);
        NaN otherwise. For a concrete converged ``TrimResult`` the A and B of the trim's last
        iteration are reused (same kernel, same point: no new compile); under a transformation
        (e.g. ``jax.grad`` of an eigenvalue through the trim) they are recomputed so that
        derivatives flow.

    Raises:
        ValueError: wrong state/input shapes or a non-converged TrimResult.

    References:
        docs/contract.md §10.
    """
    if isinstance(operating_point, TrimResult):
        if (is_concrete(operating_point.result) and operating_point.result.ndim == 0
                and int(operating_point.result) != 0):
            raise ValueError("operating_point is a TrimResult that did not converge "
                             f"(result {int(operating_point.result)}): "
                             + operating_point.message())
        x0, u0 = operating_point.x, operating_point.u
    else:
        if u is None:
            raise ValueError("give u (delta_e [rad], phi) with a state operating point")
        x0, u0 = operating_point, u
    n_x = 5 + 2 * model.n_modes
    x0 = jnp.asarray(x0)
    dt = jnp.result_type(x0, float)
    x0 = x0.astype(dt)
    u0 = jnp.asarray(u0, dt)
    if x0.shape != (n_x,):
        raise ValueError(f"state must have shape ({n_x},); got {x0.shape}")
    if u0.shape != (2,):
        raise ValueError(f"u must have shape (2,); got {u0.shape}")
    if isinstance(operating_point, TrimResult) and trimmed_with(operating_point, model):
        A, B = (jnp.asarray(a, dt) for a in (operating_point.A, operating_point.B))
    else:
        _, A, B, _ = eom_jacobian_jit(model, x0, u0)
    if check:
        steps = jnp.asarray(_fd_steps(x0, u0, dt), dt)
        concrete = is_concrete((x0, u0, eqx.filter(model, eqx.is_array)))
        rel = (_fd_check_kernel if concrete else _fd_check)(model, x0, u0, A, B, steps)
    else:
        rel = jnp.asarray(jnp.nan, dt)
    C = jnp.asarray(_output_matrix(n_x), dt)
    D = jnp.zeros((len(OUTPUTS), 2), dt)
    return StateSpace(A=A, B=B, C=C, D=D, x0=x0, u0=u0, fd_max_rel_diff=rel,
                      states=state_names(model.n_modes))


def sort_roots(z) -> np.ndarray:
    """Roots ordered by real part (descending), then imaginary part (ascending).

    Real parts equal to 1e-9 of the largest magnitude count as equal: the two members of a
    conjugate pair often differ in their last bits (an eigensolver's or alpha/beta division's
    rounding), and an exact sort key then lets a 1-ulp change in A swap the pair's order.
    """
    z = np.asarray(z)
    if z.size == 0:
        return z
    tol = 1e-9 * max(float(np.max(np.abs(z))), 1e-300)
    key = np.round(z.real / tol)
    return z[np.lexsort((z.imag, -key))]


def poles(ss: StateSpace) -> np.ndarray:
    """Eigenvalues of A [1/s], complex, sorted by real part (descending).

    Args:
        ss: a ``StateSpace`` (concrete).

    Returns:
        Complex NumPy array (n,).
    """
    return sort_roots(np.linalg.eigvals(np.asarray(ss.A, dtype=float)))


def _index(names, key, what):
    if isinstance(key, (int, np.integer)):
        return int(key)
    if key not in names:
        raise ValueError(f"{what}={key!r} is not one of {list(names)}")
    return names.index(key)


def transmission_zeros(ss: StateSpace, input="delta_e", output="V") -> np.ndarray:
    """SISO transmission zeros from ``input`` to ``output`` [1/s].

    The finite generalised eigenvalues s of the Rosenbrock system matrix pencil
    ``[[A, b], [c, d]] - s [[I, 0], [0, 0]]`` (scipy.linalg.eig with a B matrix); infinite ones
    (and any with |s| > 1e8, numerically infinite) are dropped.

    Args:
        ss: a ``StateSpace`` (concrete).
        input: input name ('delta_e', 'phi') or index.
        output: output name ('V', 'h', 'gamma', 'alpha') or index.

    Returns:
        Complex NumPy array of zeros, sorted by real part (descending).

    References:
        Emami-Naeini & Van Dooren, Automatica 18(4), 1982 (the pencil formulation).
    """
    j = _index(ss.inputs, input, "input")
    i = _index(ss.outputs, output, "output")
    A = np.asarray(ss.A, float)
    M, E = rosenbrock_pencil(A, ss.B, ss.C, ss.D, j, i)
    # Balance the pencil columns/rows for accuracy (states have very different units).
    s = _balance_scale(A)
    Ts = np.diag(np.concatenate([s, [1.0]]))
    Ti = np.diag(np.concatenate([1.0 / s, [1.0]]))
    import scipy.linalg  # lazy: keeps `import jaxhsv` (and every CLI call) short

    w = scipy.linalg.eig(Ti @ M @ Ts, Ti @ E @ Ts, right=False, homogeneous_eigvals=True)
    alpha, beta = w
    finite = np.abs(beta) > 1e-12 * np.maximum(np.abs(alpha), 1.0)
    z = alpha[finite] / beta[finite]
    z = z[np.abs(z) < 1e8]
    return sort_roots(z)


def rosenbrock_pencil(A, B, C, D, j, i):
    """The SISO Rosenbrock system matrix pencil (M, E) of input ``j`` to output ``i``:
    M = [[A, b_j], [c_i, d_ij]], E = diag(I, 0), whose finite generalised eigenvalues are the
    transmission zeros (``transmission_zeros``; their derivatives in ``sensitivity``)."""
    A = np.asarray(A, float)
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = np.asarray(B, float)[:, j]
    M[n, :n] = np.asarray(C, float)[i]
    M[n, n] = float(np.asarray(D)[i, j])
    E = np.zeros((n + 1, n + 1))
    E[:n, :n] = np.eye(n)
    return M, E


def _balance_scale(A):
    """Diagonal similarity scaling of A (LAPACK gebal, scaling only) as a vector."""
    import scipy.linalg

    _, (sca, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return sca


@dataclasses.dataclass
class Mode:
    """One classified mode.

    Attributes:
        name: 'short_period', 'phugoid', 'altitude', 'flex1', 'flex2', 'flex3'.
        eigenvalues: its eigenvalues [1/s] (a conjugate pair, two reals, or one real).
        frequency: natural frequency |lambda| of a complex pair, or sqrt(|l1 l2|) of two reals,
            or |lambda| of a single real [rad/s].
        damping: -Re(lambda)/|lambda| for a complex pair; for real eigenvalues
            -(l1 + l2)/(2 sqrt(|l1 l2|)) (NaN for a single real or if l1 l2 <= 0).
        stable: all eigenvalues have negative real part.
        dominant_states: (state, participation) of the largest participation factors.
    """

    name: str
    eigenvalues: list
    frequency: float
    damping: float
    stable: bool
    dominant_states: list

    def to_dict(self):
        return {
            "name": self.name,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "frequency_rad_s": self.frequency,
            "damping": self.damping,
            "stable": self.stable,
            "dominant_states": [[s, float(p)] for s, p in self.dominant_states],
        }


def _groups(names):
    g = {"short_period": ["alpha", "Q"], "phugoid": ["V", "theta"], "altitude": ["h"]}
    for k in range(1, (len(names) - 5) // 2 + 1):
        g[f"flex{k}"] = [f"eta{k}", f"eta{k}_dot"]
    size = {"short_period": 2, "phugoid": 2, "altitude": 1}
    size.update({k: 2 for k in g if k.startswith("flex")})
    return g, size


def participation_factors(A) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and participation factors p_kj = |v_kj w_kj| / sum_k |v_kj w_kj| of A.

    Participation factors (right times left eigenvector components) do not depend on the
    units of the states, which is why they are used to name modes (Perez-Arriaga, Verghese &
    Schweppe, IEEE PAS-101, 1982).

    Returns:
        (eigenvalues (n,), P (n_states, n_eigs)) with columns summing to 1.
    """
    A = np.asarray(A, float)
    import scipy.linalg

    lam, W, V = scipy.linalg.eig(A, left=True, right=True)
    P = np.abs(V * W.conj())
    P = P / np.maximum(P.sum(axis=0, keepdims=True), np.finfo(float).tiny)
    return lam, P


def classify_modes(ss: StateSpace) -> list[Mode]:
    """Name the modes of a linearised hypersonic vehicle.

    Rule (ours): participation factors P of A are summed over state groups (short period: alpha,
    Q; phugoid: V, theta; altitude: h; flex i: eta_i, eta_i_dot). Each group takes a fixed number
    of eigenvalues (2, 2, 1, 2 per elastic mode, which adds up to the state count) and the
    assignment that maximises the total grouped participation is solved exactly
    (``scipy.optimize.linear_sum_assignment`` on the capacity-replicated matrix). Conjugate
    pairs are then kept together.

    Args:
        ss: a ``StateSpace`` (concrete).

    Returns:
        List of ``Mode`` in the order short_period, phugoid, altitude, flex1..n.
    """
    names = list(ss.states)
    lam, P = participation_factors(ss.A)
    groups, size = _groups(names)
    order = list(groups)
    G = np.stack([P[[names.index(s) for s in groups[k]]].sum(axis=0) for k in order])
    rows = [k for k in order for _ in range(size[k])]
    R = np.stack([G[order.index(k)] for k in rows])
    # Conjugate pairs must stay together: average each eigenvalue's column with its conjugate.
    import scipy.optimize

    r_idx, c_idx = scipy.optimize.linear_sum_assignment(-R)
    assign = {k: [] for k in order}
    for r, c in zip(r_idx, c_idx):
        assign[rows[r]].append(c)
    assign = _fix_pairs(assign, lam, G, order)
    modes = []
    for k in order:
        ev = sort_roots(lam[assign[k]])
        modes.append(_mode(k, ev, P[:, assign[k]], names))
    return modes


def _fix_pairs(assign, lam, G, order):
    """Swap eigenvalues so that complex-conjugate partners land in the same group."""
    where = {c: k for k, cs in assign.items() for c in cs}
    tol = 1e-8 * max(1.0, float(np.max(np.abs(lam))))
    for c in range(len(lam)):
        if abs(lam[c].imag) <= tol:
            continue
        partner = int(np.argmin(np.abs(lam - np.conj(lam[c])) + (np.arange(len(lam)) == c)))
        kc, kp = where[c], where[partner]
        if kc == kp:
            continue
        # Move the partner into kc, and kc's other (non-pair) member into kp.
        others = [o for o in assign[kc] if o != c]
        if not others:
            continue
        o = others[0]
        assign[kc].remove(o)
        assign[kp].remove(partner)
        assign[kc].append(partner)
        assign[kp].append(o)
        where[partner], where[o] = kc, kp
    return assign


def _mode(name, ev, P, names):
    cplx = [e for e in ev if abs(e.imag) > 1e-9 * max(1.0, abs(e))]
    if cplx:
        e = cplx[0]
        freq = float(abs(e))
        damp = float(-e.real / abs(e))
    elif len(ev) == 2:
        prod = float(ev[0].real * ev[1].real)
        freq = float(np.sqrt(abs(prod)))
        damp = float(-(ev[0].real + ev[1].real) / (2 * freq)) if prod > 0 else float("nan")
    else:
        freq = float(abs(ev[0]))
        damp = float("nan")
    part = P.sum(axis=1)
    part = part / max(part.sum(), np.finfo(float).tiny)
    top = np.argsort(-part)[:3]
    dom = [(names[t], float(part[t])) for t in top if part[t] > 0.05]
    return Mode(name=name, eigenvalues=list(ev), frequency=freq, damping=damp,
                stable=bool(np.all(ev.real < 0)), dominant_states=dom)


def to_python_control(ss: StateSpace):
    """The linear model as a ``control.StateSpace`` (python-control, optional dependency).

    Raises:
        ImportError: if python-control is not installed; the message names the package and
            the install line (``pip install 'jaxhsv[control]'``).
    """
    from ..runtime._deps import require

    control = require("control", "to_python_control (python-control)")
    return control.ss(np.asarray(ss.A, float), np.asarray(ss.B, float),
                      np.asarray(ss.C, float), np.asarray(ss.D, float),
                      states=list(ss.states), inputs=list(ss.inputs), outputs=list(ss.outputs))
