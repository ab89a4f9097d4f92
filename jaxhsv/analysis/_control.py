"""Linear-quadratic regulator on a linearisation (ours; docs/analysis.md "LQR").

``lqr(ss, Q, R)`` solves the continuous-time algebraic Riccati equation

    A' P + P A - P B R^-1 B' P + Q = 0

for its stabilising solution P (A - B K stable, K = R^-1 B' P), self-contained in NumPy (SciPy
is a test-only dependency, the tests compare with ``scipy.linalg.solve_continuous_are``):

1. the matrix sign function of the Hamiltonian H = [[A, -B R^-1 B'], [-Q, -A']] by the scaled
   Newton iteration Z <- (Z / c + c Z^-1) / 2, c = |det Z|^(1/2n) (Roberts 1980, Byers 1987).
   The stable invariant subspace of H is range [I; P], on which sign(H) = -I, so P is the least
   squares solution of [W12; W22 + I] P = -[W11 + I; W21] (W = sign(H));
2. Newton-Kleinman steps (Kleinman 1968) from that P, to refine it: with K = R^-1 B' P and
   A_K = A - B K, the next P solves the Lyapunov equation A_K' P + P A_K = -(Q + K' R K)
   (a dense n^2 x n^2 solve; n is 5 + 2 n_modes here). Steps stop when the Riccati residual no
   longer falls.

Both steps work on a diagonally rescaled state (``_balance``): the model's states mix units
(ft/s, rad, ft) whose entries of A and of the weights span many orders of magnitude.

``bryson(max_dev_x, max_dev_u)``: Bryson's rule, Q = diag(1 / max_dev_x^2), R = diag(1 /
max_dev_u^2) (Bryson & Ho 1975).
"""

from typing import NamedTuple

import numpy as np


class LQRResult(NamedTuple):
    """Result of ``lqr`` (unpacks as ``K, P, poles = lqr(...)``).

    Attributes:
        K: state-feedback gain, shape (m, n): u - u0 = -K (x - x0) [input units per state unit].
        P: stabilising solution of the Riccati equation, shape (n, n), symmetric.
        poles: closed-loop poles, eigenvalues of A - B K, shape (n,) complex [1/s], sorted by
            decreasing real part (the first is the slowest-decaying).
    """

    K: np.ndarray
    P: np.ndarray
    poles: np.ndarray


def bryson(max_dev_x, max_dev_u):
    """Bryson's-rule weights from the largest acceptable deviation of each state and input.

    Args:
        max_dev_x: largest acceptable |x_i - x0_i| per state, shape (n,), in the state's units
            (> 0; ``inf`` gives the state weight 0).
        max_dev_u: largest acceptable |u_j - u0_j| per input, shape (m,) (> 0, finite).

    Returns:
        (Q, R): diagonal matrices diag(1 / max_dev_x^2), diag(1 / max_dev_u^2).

    Raises:
        ValueError: a deviation that is not positive (or an infinite input deviation).

    References:
        Bryson & Ho, Applied Optimal Control (1975).
    """
    dx = np.atleast_1d(np.asarray(max_dev_x, dtype=float))
    du = np.atleast_1d(np.asarray(max_dev_u, dtype=float))
    if dx.ndim != 1 or du.ndim != 1:
        raise ValueError(f"max_dev_x and max_dev_u must be 1-D; got shapes {dx.shape}, {du.shape}")
    if not np.all(dx > 0):  # NaN fails too
        raise ValueError(f"max_dev_x must be > 0 (inf for an unweighted state); got {dx}")
    if not np.all((du > 0) & np.isfinite(du)):
        raise ValueError(f"max_dev_u must be finite and > 0; got {du}")
    return np.diag(1.0 / dx**2), np.diag(1.0 / du**2)


def _weight(name, W, n, *, definite):
    """A weight as a symmetric (n, n) matrix: a 1-D (n,) array is its diagonal."""
    W = np.asarray(W, dtype=float)
    if W.ndim == 1:
        W = np.diag(W)
    if W.shape != (n, n):
        raise ValueError(f"{name} must have shape ({n}, {n}) or ({n},) (its diagonal); "
                         f"got {np.shape(W)}")
    if not np.all(np.isfinite(W)):
        raise ValueError(f"{name} must be finite; got {W}")
    scale = max(float(np.max(np.abs(W))), np.finfo(float).tiny)
    if np.max(np.abs(W - W.T)) > 1e-12 * scale:
        raise ValueError(f"{name} must be symmetric; got {W}")
    W = 0.5 * (W + W.T)
    ev = np.linalg.eigvalsh(W)
    tol = 1e-12 * scale
    if definite and not ev.min() > tol:
        raise ValueError(f"{name} must be positive definite; its smallest eigenvalue is "
                         f"{ev.min():.6g} (every input needs a positive weight)")
    if not definite and ev.min() < -tol:
        raise ValueError(f"{name} must be positive semi-definite; its smallest eigenvalue is "
                         f"{ev.min():.6g}")
    return W


def _check_stabilisable(A, B):
    """PBH test: rank [A - lambda I, B] = n for every eigenvalue with Re lambda >= 0."""
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    size = max(float(np.max(np.abs(lam))), 1.0)
    for lv in lam[lam.real >= -1e-9 * size]:
        M = np.hstack([A - lv * np.eye(n), B])
        s = np.linalg.svd(M, compute_uv=False)
        if s[n - 1] <= 1e-10 * s[0]:
            raise ValueError(
                f"(A, B) is not stabilisable: the open-loop pole {lv:.6g} (Re >= 0) cannot be "
                "moved by the inputs (PBH rank test), so no gain stabilises the loop")


def _balance(A, B, Q):
    """Diagonal state scaling x = T z with T_ii a power of 2 that evens out the row and column
    norms of [[A, B B'], [Q, A']] (the Hamiltonian's blocks; Osborne-style sweeps, as in
    LAPACK's gebal). Returns the scale vector t (T = diag(t))."""
    n = A.shape[0]
    G = B @ B.T
    t = np.ones(n)
    for _ in range(20):
        changed = False
        for i in range(n):
            As = A * (1.0 / t)[:, None] * t[None, :]
            Gs = G * (1.0 / t)[:, None] * (1.0 / t)[None, :]
            Qs = Q * t[:, None] * t[None, :]
            # rows of z-space blocks: A_s[i, :] and G_s[i, :] scale as 1/f, Q_s[i, :] as f
            r = np.abs(As[i]).sum() - abs(As[i, i]) + np.abs(Gs[i]).sum()
            c = np.abs(As[:, i]).sum() - abs(As[i, i]) + np.abs(Qs[i]).sum()
            if r == 0.0 or c == 0.0:
                continue
            f = 2.0 ** np.round(0.5 * np.log2(r / c))
            if f != 1.0:
                t[i] *= f
                changed = True
        if not changed:
            break
    return t


def _sign(H, tol=1e-13, max_iter=100):
    """Matrix sign function by the determinant-scaled Newton iteration (None if no
    convergence, e.g. eigenvalues on the imaginary axis)."""
    Z = H.copy()
    m = H.shape[0]
    for _ in range(max_iter):
        try:
            Zi = np.linalg.inv(Z)
        except np.linalg.LinAlgError:
            return None
        sign_det, logdet = np.linalg.slogdet(Z)
        c = np.exp(logdet / m) if sign_det != 0 and np.isfinite(logdet) else 1.0
        Zn = 0.5 * (Z / c + c * Zi)
        if not np.all(np.isfinite(Zn)):
            return None
        done = np.linalg.norm(Zn - Z, 1) <= tol * np.linalg.norm(Zn, 1)
        Z = Zn
        if done:
            return Z
    return None


def _riccati_residual(A, G, Q, P):
    """Relative residual of A'P + PA - P G P + Q (Frobenius norms)."""
    AP = A.T @ P
    PGP = P @ G @ P
    res = AP + AP.T - PGP + Q
    den = 2 * np.linalg.norm(AP) + np.linalg.norm(PGP) + np.linalg.norm(Q)
    return np.linalg.norm(res) / max(den, np.finfo(float).tiny)


def _lyapunov(F, M):
    """X with F' X + X F = -M (dense Kronecker solve; F stable so it is unique)."""
    n = F.shape[0]
    I = np.eye(n)
    L = np.kron(I, F.T) + np.kron(F.T, I)
    x = np.linalg.solve(L, -M.reshape(-1, order="F"))
    X = x.reshape(n, n, order="F")
    return 0.5 * (X + X.T)


def lqr(ss, Q, R, *, newton_steps: int = 4) -> LQRResult:
    """Continuous-time LQR gain for xdot = A x + B u, minimising int (x'Q x + u'R u) dt.

    Args:
        ss: a ``StateSpace`` (its ``A``, ``B``; from ``linearize``) or a pair ``(A, B)`` of
            shapes (n, n), (n, m).
        Q: state weight, (n, n) symmetric positive semi-definite, or its diagonal (n,)
            [1 / state unit^2]; e.g. from ``bryson``.
        R: input weight, (m, m) symmetric positive definite, or its diagonal (m,)
            [1 / input unit^2].
        newton_steps: at most this many Newton-Kleinman refinement steps (>= 0).

    Returns:
        ``LQRResult(K, P, poles)`` as NumPy arrays (module docstring for the method). The
        feedback u = u0 - K (x - x0) makes A - B K stable.

    Raises:
        ValueError: wrong shapes, non-finite entries, Q not symmetric positive semi-definite,
            R not symmetric positive definite; (A, B) not stabilisable (an unstable or marginal
            open-loop pole the inputs cannot move); no stabilising solution (a mode on the
            imaginary axis that Q does not weight).

    References:
        Kleinman, IEEE TAC 13(1), 1968; Roberts, Int. J. Control 32(4), 1980 (sign function);
        Byers, Linear Algebra Appl. 85, 1987 (its determinant scaling).
    """
    if isinstance(ss, (tuple, list)):
        if len(ss) != 2:
            raise ValueError(f"ss must be a StateSpace or a pair (A, B); got {len(ss)} items")
        A, B = ss
    else:
        A, B = ss.A, ss.B
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"A must be square (n, n) with n >= 1; got shape {A.shape}")
    n = A.shape[0]
    if B.ndim != 2 or B.shape[0] != n or B.shape[1] == 0:
        raise ValueError(f"B must have shape ({n}, m) with m >= 1; got {B.shape}")
    m = B.shape[1]
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ValueError("A and B must be finite (a linearisation at an invalid point?)")
    if int(newton_steps) != newton_steps or newton_steps < 0:
        raise ValueError(f"newton_steps must be an integer >= 0; got {newton_steps}")
    Q = _weight("Q", Q, n, definite=False)
    R = _weight("R", R, m, definite=True)
    _check_stabilisable(A, B)

    # Work in z = x / t: A_s = T^-1 A T, B_s = T^-1 B, Q_s = T Q T, P_s = T P T.
    t = _balance(A, B, Q)
    As = A / t[:, None] * t[None, :]
    Bs = B / t[:, None]
    Qs = Q * t[:, None] * t[None, :]
    Gs = Bs @ np.linalg.solve(R, Bs.T)
    Gs = 0.5 * (Gs + Gs.T)
    H = np.block([[As, -Gs], [-Qs, -As.T]])
    W = _sign(H)
    no_solution = ValueError(
        "the Riccati equation has no stabilising solution: the Hamiltonian has eigenvalues on "
        "(or numerically at) the imaginary axis; a marginal mode that Q does not weight (an "
        "undetectable pair (Q, A)) is the usual cause: give it a positive weight")
    if W is None:
        raise no_solution
    I = np.eye(n)
    lhs = np.vstack([W[:n, n:], W[n:, n:] + I])
    rhs = -np.vstack([W[:n, :n] + I, W[n:, :n]])
    Ps = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    Ps = 0.5 * (Ps + Ps.T)
    res = _riccati_residual(As, Gs, Qs, Ps)
    for _ in range(int(newton_steps)):
        Ks = np.linalg.solve(R, Bs.T @ Ps)
        F = As - Bs @ Ks
        if np.max(np.linalg.eigvals(F).real) >= 0:
            break
        try:
            Pn = _lyapunov(F, Qs + Ks.T @ R @ Ks)
        except np.linalg.LinAlgError:
            break
        rn = _riccati_residual(As, Gs, Qs, Pn)
        if not rn < res:
            break
        Ps, res = Pn, rn
    P = Ps * (1.0 / t)[:, None] * (1.0 / t)[None, :]
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R, B.T @ P)
    poles = np.linalg.eigvals(A - B @ K)
    poles = poles[np.argsort(-poles.real, kind="stable")]
    if not (np.all(np.isfinite(K)) and np.max(poles.real) < 0 and res < 1e-6):
        raise no_solution
    return LQRResult(K=K, P=P, poles=poles)
