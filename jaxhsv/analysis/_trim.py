"""Trim: steady, wings-level, constant-altitude flight (docs/contract.md §10).

Unknowns (alpha, delta_e, phi, eta_1..n) with Q = 0, theta = alpha (gamma = 0), eta_dot = 0.
Residuals, each scaled to a dimensionless number of order one per unit error (ours):

    r_V     = V_dot / g                   (axial acceleration in g)
    r_alpha = alpha_dot V / g             (normal acceleration in g)
    r_Q     = Q_dot l / g,  l = sqrt(I_yy/m)  (pitch acceleration at the radius of gyration, in g)
    r_i     = (N_i - omega_i^2 eta_i) / omega_i^2   (error of eta_i in ft*slug^0.5)

Bounds by a smooth reparameterisation, p = lo + (hi - lo)(1 + tanh z)/2, so every iterate is in
range and an infeasible request drives z to large |z| instead of leaving the valid domain.

The solver (ours) is a Levenberg-Marquardt iteration (damped Newton with Marquardt's
diagonal scaling; a step is kept only if it lowers the sum of squared residuals, otherwise the
damping grows): quadratic near a zero-residual root, and it stays finite where a bound makes the
Jacobian singular, so the diagnostics can say which residual could not be zeroed (plain Newton,
solver='newton', diverges there). Each iteration evaluates the model *once*, value and Jacobian
together (``dynamics.eom_jacobian``), and carries the result in the loop state, so the trim
program holds one copy of the model's graph and the diagnostics at the returned point (residual,
Jacobian condition number, A and B) need no further evaluation. (A general-purpose solver such
as optimistix's inlines the model about five times per iteration.) Convergence is decided
*here*, from the residual at the returned point, never from the iteration's stopping rule
alone. Derivatives of the trim with respect to any model parameter, V or h come from the
implicit function theorem (a ``jax.custom_jvp`` around the loop that reuses the loop's own last
Jacobian, ``_implicit_solve``), i.e. they are exact for the converged trim.
"""

import enum
import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._compile.ad import jacfwd_columns
from .._compile.jit import compiled
from .._contracts.results import (
    INVALID,
    Regime,
    describe as describe_regime,
    explain as explain_regime,
    range_explanations,
)
from .._contracts.validate import check_range, check_shape, is_concrete
from ..dynamics._eom import eom_and_forces, eom_jacobian
from ..models.base import AbstractModel
from ..units import DEG, RAD


class TrimCode(enum.IntEnum):
    """Result codes of ``trim`` (``TrimResult.result``)."""

    SUCCESS = 0
    MAX_STEPS = 1  # the solver ran out of steps and the residual is not small
    SOLVER_FAILED = 2  # non-finite iterate or residual (e.g. the model returned NaN)
    RESIDUAL = 3  # solver stopped, but the residual at the returned point is above tolerance
    AT_BOUND = 4  # residual not small and an unknown is pinned at its bound: infeasible in bounds
    INVALID_REGIME = 5  # residual small but the model flags the trim point invalid


_TRIM_MESSAGES = {
    TrimCode.SUCCESS: "converged",
    TrimCode.MAX_STEPS: "the solver reached max_steps before the residual became small",
    TrimCode.SOLVER_FAILED: "the iteration produced non-finite values",
    TrimCode.RESIDUAL: "the solver stopped at a point whose residual is above tolerance",
    TrimCode.AT_BOUND: "no trim inside the bounds: an unknown is pinned at its bound",
    TrimCode.INVALID_REGIME: "the trim point is outside the model's valid regime",
}


class TrimBounds(eqx.Module):
    """Open bounds on the trim unknowns (ours: |alpha| <= 10 deg and |delta_e| <= 30 deg cover
    every published trim of this vehicle with margin; 0 < phi < 1.5 is the paper's Table 1 top).

    Attributes:
        alpha: (lo, hi) [rad].
        delta_e: (lo, hi) [rad].
        phi: (lo, hi) [-].
    """

    alpha: tuple = (-10.0 * DEG, 10.0 * DEG)
    delta_e: tuple = (-30.0 * DEG, 30.0 * DEG)
    phi: tuple = (0.0, 1.5)

    def __check_init__(self):
        for name in ("alpha", "delta_e", "phi"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"bounds.{name} must be (lo, hi) with lo < hi; got {(lo, hi)}")

    def arrays(self):
        lo = np.array([self.alpha[0], self.delta_e[0], self.phi[0]])
        hi = np.array([self.alpha[1], self.delta_e[1], self.phi[1]])
        return lo, hi


class TrimResult(eqx.Module):
    """Trim solution and diagnostics (leading batch axes when vmapped or from ``trim_envelope``).

    Attributes:
        alpha: angle of attack [rad].
        delta_e: elevator [rad].
        phi: equivalence ratio [-].
        eta: elastic coordinates, shape (..., n_modes) [ft*slug^0.5].
        V: airspeed [ft/s]; h: altitude [ft]; mach: V / a(h) [-].
        x: trim state, shape (..., 5 + 2 n_modes); u: trim input (delta_e, phi), shape (..., 2).
        residual: scaled residuals (module docstring), shape (..., 3 + n_modes).
        xdot: the raw state derivative at the trim (docs/contract.md §8 units).
        residual_norm: max |residual| [-].
        iterations: solver steps taken.
        result: ``TrimCode`` (int32).
        regime: the model's regime flags at the trim (int32).
        worst: index of the largest scaled residual (names in ``residual_names``).
        cond: 2-norm condition number of the scaled residual Jacobian with respect to the
            physical unknowns (alpha, delta_e, phi, eta) at the returned point.
        tol: acceptance tolerance on ``residual_norm``.
        A, B: Jacobians d xdot/dx (n_x, n_x) and d xdot/du (n_x, 2) of the equations of motion
            at the returned point, from the solver's last evaluation (free: e.g. a linear model
            at every point of an envelope). Under a transformation (``jax.jacfwd``, ``grad``)
            they carry the derivatives of the linearisation at the moving trim, and
            ``linearize(model, result)`` of the same model returns them.
        n_modes: number of elastic modes (static).
    """

    alpha: jax.Array
    delta_e: jax.Array
    phi: jax.Array
    eta: jax.Array
    V: jax.Array
    h: jax.Array
    mach: jax.Array
    x: jax.Array
    u: jax.Array
    residual: jax.Array
    xdot: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    result: jax.Array
    regime: jax.Array
    worst: jax.Array
    cond: jax.Array
    tol: jax.Array
    A: jax.Array
    B: jax.Array
    n_modes: int = eqx.field(static=True, default=0)

    @property
    def converged(self):
        """True where the trim converged (``result == SUCCESS``)."""
        return self.result == TrimCode.SUCCESS

    @property
    def residual_names(self) -> tuple[str, ...]:
        """Names of the entries of ``residual``."""
        return residual_names(self.n_modes)

    @property
    def unknowns(self):
        """(alpha, delta_e, phi, eta_1..n) stacked, shape (..., 3 + n_modes)."""
        return jnp.concatenate(
            [jnp.stack([self.alpha, self.delta_e, self.phi], -1), self.eta], axis=-1
        )

    def message(self, *, cli=False, model=None) -> str:
        """A user-facing explanation of an unbatched result (concrete values only).

        A failure names its cause: the model's regime where no evaluation was finite (e.g.
        the combustor thermally chokes at the starting point), an unknown pinned at its bound,
        or the regime of the step the solver had to reject (the edge of the valid region it
        stopped at), and says what the largest residual measures. The advice names the
        Python arguments (``guess``, ``max_steps``, ``solver``, ``bounds``), or with
        ``cli=True`` the options of ``jaxhsv trim`` (``--guess``, ``--max-steps``,
        ``--solver``). ``model`` (optional) supplies a curve-fit model's fit ranges for the
        regime's range flag (``jaxhsv.describe`` words; ``warnings`` for a converged trim).
        """
        code = TrimCode(int(self.result))
        where = (f"Mach {float(self.mach):.4g} (V = {float(self.V):.6g} ft/s), "
                 f"h = {float(self.h):.6g} ft")
        if code == TrimCode.SUCCESS:
            return (f"Trim converged at {where} in {int(self.iterations)} steps: "
                    f"alpha = {float(self.alpha) * RAD:.6g} deg, "
                    f"delta_e = {float(self.delta_e) * RAD:.6g} deg, phi = {float(self.phi):.6g}, "
                    f"max scaled residual {float(self.residual_norm):.3g}.")
        at = (f"alpha = {float(self.alpha) * RAD:.5g} deg, "
              f"delta_e = {float(self.delta_e) * RAD:.5g} deg, phi = {float(self.phi):.5g}")
        regime = int(self.regime)
        words = lambda c: "; ".join(explain_regime(c, self._range_values(), _fit_ranges(model)))
        msg = f"Trim did not converge at {where}: {_TRIM_MESSAGES[code]}."
        guess = ("--guess ALPHA_DEG,DELTA_E_DEG,PHI" if cli else "a `guess`")
        if code == TrimCode.SOLVER_FAILED:
            # No evaluation was finite: every trial stayed at the starting point.
            why = words(regime) if regime & int(INVALID) else "the model returned NaN"
            msg += (f" No evaluation of the model was finite in {int(self.iterations)} steps: "
                    f"at the starting point ({at}) {why}.")
            hint = _START_HINTS.get(next((f for f in _START_HINTS if regime & int(f)), None), "")
            return msg + (f" Start where the model is valid: {guess}{hint}"
                          + (" (`jaxhsv forces` shows the regime of a point)." if cli else "."))
        name = self.residual_names[int(self.worst)]
        val = float(np.asarray(self.residual)[int(self.worst)])
        meaning = _RESIDUAL_MEANING.get(name, "the static balance of an elastic mode")
        detail = (f"The residual in {name} ({meaning}) stayed at {val:.3g} (tolerance "
                  f"{float(self.tol):.3g}) after {int(self.iterations)} steps at {at}; "
                  f"Jacobian condition number {float(self.cond):.3g}.")
        if code == TrimCode.INVALID_REGIME:
            return f"{msg} {detail} Model regime at that point: {words(regime)}."
        causes = self._pinned()
        trial = int(getattr(self, "_trial_regime", 0)) & int(INVALID) & ~regime
        if trial:
            causes.append("a step towards a smaller residual leaves the model's valid region: "
                          + "; ".join(describe_regime(trial))
                          + (" (the engine can give no more thrust here)"
                             if trial & int(Regime.THERMAL_CHOKING) else ""))
        if causes:
            other = "another --mach/--altitude-ft" if cli else "another Mach/altitude"
            return (f"{msg} The vehicle cannot trim at this condition: "
                    + "; ".join(causes) + f". {detail} Try {other}"
                    + ("." if cli else " or wider `bounds`."))
        more = (f"a --max-steps above {int(self.iterations)}" if cli else "more `max_steps`")
        other = {"lm": "newton", "newton": "lm"}.get(getattr(self, "_solver", None))
        slv = (f"--solver {other}" if other else "another --solver") if cli else "another `solver`"
        return f"{msg} {detail} Try {guess} closer to the solution, {more}, or {slv}."

    def _range_values(self) -> dict:
        """The trim point as the variables that range flags refer to (internal units)."""
        vals = {"V": float(self.V), "h": float(self.h), "Ma": float(self.mach),
                "alpha": float(self.alpha), "delta_e": float(self.delta_e),
                "phi": float(self.phi), "Q": 0.0}
        for i, e in enumerate(np.asarray(self.eta).ravel(), 1):
            vals[f"eta{i}"] = float(e)
            vals[f"eta_dot{i}"] = 0.0
        return vals

    def _pinned(self) -> list[str]:
        """'phi = 1.4999 is at its upper bound 1.5'-style words for unknowns at a bound."""
        bounds = getattr(self, "_bounds", None)
        lo, hi = bounds if bounds is not None else TrimBounds().arrays()
        out = []
        for i, (nm, k, unit) in enumerate((("alpha", RAD, " deg"), ("delta_e", RAD, " deg"),
                                           ("phi", 1.0, ""))):
            v = float(getattr(self, nm))
            s = _bound_position(v, lo[i], hi[i])
            if abs(s) > _AT_BOUND:
                side, b = ("upper", hi[i]) if s > 0 else ("lower", lo[i])
                out.append(f"{nm} = {v * k:.5g}{unit} is at its {side} bound {b * k:.5g}{unit}")
        return out

    def outside_ranges(self, model=None) -> list[dict]:
        """The variables of an unbatched trim outside the ranges its regime flags name (the
        paper's Table 1; a curve-fit ``model``'s fit ranges): ``[{"variable", "value",
        "range", "unit", "source"}]``, angles in degrees.
        """
        return range_explanations(int(self.regime), self._range_values(), _fit_ranges(model))

    def warnings(self, model=None) -> list[str]:
        """Warnings of a converged, unbatched trim: one line per warning flag of its regime
        (e.g. outside the paper's Table 1 ranges), naming each variable outside, its value and
        the range. Empty for a failed trim (``message`` explains those) or a clean one."""
        if int(self.result) != TrimCode.SUCCESS:
            return []
        code = int(self.regime) & ~int(INVALID)
        if not code:
            return []
        return [f"the trim point: {w}" for w in
                explain_regime(code, self._range_values(), _fit_ranges(model))]


def _fit_ranges(model):
    coeffs = getattr(model, "coeffs", None)
    return getattr(coeffs, "range_dict", None) if coeffs is not None else None


# What each scaled residual measures (module docstring), for the diagnostics.
_RESIDUAL_MEANING = {
    "V_dot": "axial acceleration in g: thrust against drag",
    "alpha_dot": "normal acceleration in g: lift and thrust against weight",
    "Q_dot": "pitch acceleration in g at the radius of gyration: the pitching moment",
}

# What to change in a starting point where the model is invalid.
_START_HINTS = {
    Regime.THERMAL_CHOKING: " with a smaller phi (the combustor chokes at this one)",
    Regime.DETACHED_SHOCK: " with a smaller alpha or delta_e (a shock detaches at this one)",
    Regime.NEGATIVE_FUEL: " with phi > 0",
}


class TrimError(RuntimeError):
    """Raised by ``trim(..., throw=True)`` when the trim does not converge."""


def residual_names(n_modes: int) -> tuple[str, ...]:
    """Names of the scaled trim residuals for a model with ``n_modes`` elastic modes."""
    return ("V_dot", "alpha_dot", "Q_dot") + tuple(
        f"N{i} - omega{i}^2 eta{i}" for i in range(1, n_modes + 1)
    )


#: |position| (``_bound_position``) beyond which an unknown counts as pinned at its bound: the
#: AT_BOUND result code and the message that names the pinned unknown use the same test.
_AT_BOUND = 1.0 - 1e-2


def _bound_position(p, lo, hi):
    """Where the bounded unknowns p (alpha, delta_e, phi) sit in (lo, hi): -1 at lo, +1 at hi."""
    return 2.0 * (p - lo) / (hi - lo) - 1.0


def _to_phys(z, lo, hi):
    """Bounded reparameterisation p = lo + (hi - lo)(1 + tanh z)/2 on the first 3 unknowns."""
    b = lo + (hi - lo) * 0.5 * (1.0 + jnp.tanh(z[:3]))
    return jnp.concatenate([b, z[3:]])


def _to_z(p, lo, hi):
    s = _bound_position(p[:3], lo, hi)
    eps = jnp.finfo(s.dtype).eps
    s = jnp.clip(s, -1.0 + 8 * eps, 1.0 - 8 * eps)
    return jnp.concatenate([jnp.arctanh(s), p[3:]])


def trim_state(n_modes, V, h, p):
    """State and input vectors at trim for unknowns p = (alpha, delta_e, phi, eta...)."""
    dt = p.dtype
    alpha = p[0]
    eta = p[3:]
    zeros = jnp.zeros((n_modes,), dt)
    flex = jnp.stack([eta, zeros], -1).reshape(-1)
    rigid = jnp.stack([jnp.asarray(V, dt), alpha, jnp.zeros((), dt), alpha, jnp.asarray(h, dt)])
    x = jnp.concatenate([rigid, flex])
    u = p[1:3]
    return x, u


def _residual_scale(model, V, dt):
    """Row scaling of the trim residual (module docstring) and the rows of xdot it takes."""
    n = model.n_modes
    g = jnp.asarray(model.g, dt)
    ell = jnp.sqrt(jnp.asarray(model.Iyy, dt) / jnp.asarray(model.mass, dt))
    scale = [1.0 / g, V / g, ell / g]
    if n:
        scale = jnp.concatenate([jnp.stack(scale), 1.0 / jnp.asarray(model.omega, dt) ** 2])
    else:
        scale = jnp.stack(scale)
    rows = np.array([0, 1, 2] + [6 + 2 * i for i in range(n)])
    return scale, rows


def _unknown_maps(n_modes):
    """Static (n_x, 3 + n) and (2, 3 + n) matrices d x / d p and d u / d p of ``trim_state``
    (theta = alpha, so alpha drives states 1 and 3)."""
    n_x, n_p = 5 + 2 * n_modes, 3 + n_modes
    Px = np.zeros((n_x, n_p))
    Px[1, 0] = Px[3, 0] = 1.0
    for i in range(n_modes):
        Px[5 + 2 * i, 3 + i] = 1.0
    Pu = np.zeros((2, n_p))
    Pu[0, 1] = Pu[1, 2] = 1.0
    return Px, Pu


def _scaled_residual(model, V, h, p):
    """Scaled residual vector (module docstring) and (xdot, regime) at unknowns ``p``."""
    dt = p.dtype
    x, u = trim_state(model.n_modes, V, h, p)
    xdot, f = eom_and_forces(model, x, u)
    scale, rows = _residual_scale(model, V, dt)
    return scale * xdot[rows], (xdot, f.regime)


class _Eval(eqx.Module):
    """One kernel evaluation at physical unknowns p: residual, its Jacobian w.r.t. p, and the
    full linear model (A, B) at the trim state."""

    r: jax.Array
    Jp: jax.Array
    xdot: jax.Array
    regime: jax.Array
    A: jax.Array
    B: jax.Array


def _from_kernel(model, V, p, kernel) -> _Eval:
    """Residual and its Jacobian w.r.t. p from the kernel's (xdot, A, B, regime) at p."""
    dt = p.dtype
    xdot, A, B, regime = kernel
    scale, rows = _residual_scale(model, V, dt)
    Px, Pu = (jnp.asarray(m, dt) for m in _unknown_maps(model.n_modes))
    Jp = scale[:, None] * (A[rows] @ Px + B[rows] @ Pu)
    return _Eval(r=scale * xdot[rows], Jp=Jp, xdot=xdot, regime=regime, A=A, B=B)


def _kernel_at(model, V, h, p, kernel_fn):
    x, u = trim_state(model.n_modes, V, h, p)
    return _from_kernel(model, V, p, kernel_fn(model, x, u))


def _dphys_dz(z, lo, hi):
    """Diagonal of d p / d z of ``_to_phys``."""
    t = jnp.tanh(z[:3])
    return jnp.concatenate([0.5 * (hi - lo) * (1.0 - t * t), jnp.ones_like(z[3:])])


def _default_guess(model, V, h, lo, hi, dt):
    """Default starting point (ours): alpha 1.5 deg, delta_e 5 deg, phi 0.4 (moved inside the
    bounds if needed), eta = 0 (the solver's first Newton step then gives eta the static modal
    balance N_i / omega_i^2 to first order)."""
    del V, h
    p3 = jnp.asarray([1.5 * DEG, 5.0 * DEG, 0.4], dt)
    lo = jnp.asarray(lo, dt)
    hi = jnp.asarray(hi, dt)
    p3 = jnp.clip(p3, lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    return jnp.concatenate([p3, jnp.zeros((model.n_modes,), dt)])


SOLVERS = ("lm", "newton")

_LAM0 = 1e-6  # initial Levenberg-Marquardt damping (ours: nearly a Newton step first)
_LAM_MAX = 1e12  # damping at which the iteration is declared stalled


class _LoopState(eqx.Module):
    z: jax.Array  # accepted iterate (bounded-reparameterised unknowns)
    ev: _Eval  # kernel values at z
    cost: jax.Array  # sum r^2 at z (inf before the first accepted evaluation)
    z_try: jax.Array  # next point to evaluate
    lam: jax.Array
    k: jax.Array  # kernel evaluations so far
    done: jax.Array
    step_hit: jax.Array  # False if it stopped on max_steps
    trial_regime: jax.Array  # regime of the last trial rejected since the last accepted one


def _spd_solve(M, b):
    """Solve M x = b for a small symmetric positive (semi)definite M by an unrolled Cholesky
    factorisation (n <= ~10; plain array ops, so under ``vmap`` it vectorises across the batch
    instead of calling LAPACK once per matrix, which dominated a 1,000-point envelope of
    Parker's model). A non-positive pivot gives NaN (the caller treats it as a failed step)."""
    n = M.shape[-1]
    L = [[None] * n for _ in range(n)]
    for j in range(n):
        s = M[j, j] - sum((L[j][k] * L[j][k] for k in range(j)), jnp.zeros((), M.dtype))
        d = jnp.sqrt(jnp.where(s > 0, s, jnp.nan))
        L[j][j] = d
        for i in range(j + 1, n):
            t = M[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), jnp.zeros((), M.dtype))
            L[i][j] = t / d
    y = []
    for i in range(n):
        y.append((b[i] - sum((L[i][k] * y[k] for k in range(i)), jnp.zeros((), M.dtype)))
                 / L[i][i])
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), jnp.zeros((), M.dtype))
                ) / L[i][i]
    return jnp.stack(x)


def _lm_step(ev, z, lam, lo, hi, newton):
    """Levenberg-Marquardt step with Marquardt's diagonal scaling,
    (J^T J + lam diag(J^T J)) dz = -J^T r: Newton's step as lam -> 0 (J square and regular;
    the trim Jacobians here are well conditioned, cond ~ 60 at Table 7, so the normal equations
    lose nothing that matters), a short gradient step for large lam."""
    J = ev.Jp * _dphys_dz(z, lo, hi)[None, :]
    JtJ = J.T @ J
    d = jnp.diagonal(JtJ)
    eps = jnp.finfo(J.dtype).eps
    lam_eff = jnp.zeros_like(lam) if newton else lam
    M = JtJ + jnp.diag(lam_eff * d + eps * (1.0 + jnp.max(d)))
    dz = _spd_solve(M, -(J.T @ ev.r))
    return jnp.where(jnp.all(jnp.isfinite(dz)), dz, 0.0)


def _loop_init(model, z0):
    dt = z0.dtype
    nx = 5 + 2 * model.n_modes
    n = 3 + model.n_modes
    blank = _Eval(r=jnp.full((n,), jnp.inf, dt), Jp=jnp.zeros((n, n), dt),
                  xdot=jnp.zeros((nx,), dt), regime=jnp.zeros((), jnp.int32),
                  A=jnp.zeros((nx, nx), dt), B=jnp.zeros((nx, 2), dt))
    return _LoopState(z=z0, ev=blank, cost=jnp.asarray(jnp.inf, dt), z_try=z0,
                      lam=jnp.asarray(_LAM0, dt), k=jnp.zeros((), jnp.int32),
                      done=jnp.zeros((), bool), step_hit=jnp.zeros((), bool),
                      trial_regime=jnp.zeros((), jnp.int32))


def _loop_update(s: _LoopState, ev: _Eval, lo, hi, max_steps, newton) -> _LoopState:
    """One Levenberg-Marquardt iteration given the kernel's evaluation ``ev`` at ``s.z_try``:
    accept or reject the trial point, adapt the damping, propose the next point, decide."""
    dt = s.z.dtype
    eps = jnp.finfo(dt).eps
    stol = eps ** 0.75  # step tolerance (relative + absolute) on the reparameterised unknowns
    rtight = 16.0 * eps  # residual at which there is nothing left to gain
    cost_t = jnp.sum(ev.r * ev.r)
    ok = jnp.isfinite(cost_t) & jnp.all(jnp.isfinite(ev.Jp))
    accept = ok & ((cost_t < s.cost) | newton)
    pick = lambda a, b: jax.tree_util.tree_map(lambda u, v: jnp.where(accept, u, v), a, b)
    z = jnp.where(accept, s.z_try, s.z)
    ev_k = pick(ev, s.ev)
    # Until a trial is accepted the returned point is the start (a step from the blank
    # evaluation is zero), and the trial's regime is the regime there: keep it, so that a start
    # where the model is invalid reports why (thermal choking, a detached shock, ...).
    ev_k = eqx.tree_at(lambda e: e.regime, ev_k, jnp.where(
        accept | jnp.isfinite(s.cost), ev_k.regime, ev.regime.astype(ev_k.regime.dtype)))
    cost = jnp.where(accept, cost_t, s.cost)
    moved = jnp.max(jnp.abs(s.z_try - s.z))
    tol_z = stol * (1.0 + jnp.max(jnp.abs(z)))
    lam = jnp.where(accept, jnp.maximum(s.lam * 0.3, eps), s.lam * 10.0)
    dz = _lm_step(ev_k, z, lam, lo, hi, newton)
    k = s.k + 1
    converged = ((jnp.max(jnp.abs(ev_k.r)) <= rtight)
                 | (accept & (moved <= tol_z) & (s.k > 0))
                 | (jnp.isfinite(cost) & (jnp.max(jnp.abs(dz)) <= eps * (1.0 + jnp.max(jnp.abs(z))))))
    stalled = (lam > _LAM_MAX) | (newton & ~ok)
    hit = k >= max_steps
    return _LoopState(z=z, ev=ev_k, cost=cost, z_try=z + dz, lam=lam, k=k,
                      done=converged | stalled | hit, step_hit=hit & ~converged & ~stalled,
                      trial_regime=jnp.where(accept, jnp.int32(0),
                                             ev.regime.astype(jnp.int32)))


def _solve_traced(model, V, h, z0, lo, hi, max_steps, newton):
    """The iteration as one ``lax.while_loop`` (for jit/vmap/grad callers), with derivatives of
    the solution with respect to the model's arrays, V, h and the bounds by the implicit
    function theorem (``_implicit_solve``), never by differentiating through the iterations."""
    arrays, static = eqx.partition(model, eqx.is_array)
    z, ev, k, hit = _implicit_solve(static, max_steps, newton, arrays, V, h, z0, lo, hi)
    ev = eqx.tree_at(lambda e: e.regime, ev, ev.regime.astype(jnp.int32))
    return z, (ev, k.astype(jnp.int32), hit.astype(bool))


def _residual_z(static, arrays, V, h, lo, hi, z):
    """The scaled trim residual F at the reparameterised unknowns z (the F of F(z) = 0)."""
    return _scaled_residual(eqx.combine(arrays, static), V, h, _to_phys(z, lo, hi))[0]


@functools.partial(jax.custom_jvp, nondiff_argnums=(0, 1, 2))
def _implicit_solve(static, max_steps, newton, arrays, V, h, z0, lo, hi):
    """The solver loop; returns (z, the last accepted evaluation, iterations, max-steps hit),
    the integer outputs as floats (their tangents are zeros of the same dtype)."""
    model = eqx.combine(arrays, static)

    def body(s):
        ev = _kernel_at(model, V, h, _to_phys(s.z_try, lo, hi), eom_jacobian)
        return _loop_update(s, ev, lo, hi, max_steps, newton)

    out = jax.lax.while_loop(lambda s: ~s.done, body, _loop_init(model, z0))
    dt = out.z.dtype
    ev = eqx.tree_at(lambda e: e.regime, out.ev, out.ev.regime.astype(dt))
    return out.z, ev, out.k.astype(dt), out.step_hit.astype(dt)


@_implicit_solve.defjvp
def _implicit_solve_jvp(static, max_steps, newton, primals, tangents):
    """dz = -(dF/dz)^-1 (dF/d(model, V, h, lo, hi) . t) at the returned z (implicit function
    theorem for F(z) = 0). dF/dz is the loop's own last evaluation (``ev.Jp`` times the
    diagonal d p / d z, the matrix of every Levenberg-Marquardt step), so the derivative
    program holds the solver loop and one forward-mode evaluation of the residual, and no
    second linearisation of the model in z (``lax.custom_root`` would linearise F in z again and
    build its matrix column by column). The solution does not depend on the guess
    z0; the evaluation, iteration count and flag are not differentiated (zero tangents)."""
    arrays, V, h, z0, lo, hi = primals
    t_arrays, tV, th, _, tlo, thi = tangents
    z, ev, k, hit = _implicit_solve(static, max_steps, newton, arrays, V, h, z0, lo, hi)
    F = lambda arrays, V, h, lo, hi: _residual_z(static, arrays, V, h, lo, hi, z)
    _, dF = jax.jvp(F, (arrays, V, h, lo, hi), (t_arrays, tV, th, tlo, thi))
    Jz = _loop_jacobian(static, ev.Jp * _dphys_dz(z, lo, hi)[None, :], arrays, V, h, lo, hi, z)
    dz = -jnp.linalg.solve(Jz, dF)
    zeros = jax.tree_util.tree_map(jnp.zeros_like, (ev, k, hit))
    return (z, ev, k, hit), (dz, *zeros)


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _loop_jacobian(static, Jz, arrays, V, h, lo, hi, z):
    """The loop's dF/dz at z (its value, ``Jz``, costs nothing), with the derivative of dF/dz
    as a function of (model, V, h, lo, hi, z): the loop's evaluation comes out with a zero
    tangent, so without this the second derivatives of a trim (``jax.hessian``, ``jacfwd`` of
    ``grad``) would miss the change of dF/dz. The JVP linearises the residual in z again, and
    only runs when a derivative of the derivative is asked for (tested against central
    differences of first derivatives)."""
    return Jz


@_loop_jacobian.defjvp
def _loop_jacobian_jvp(static, primals, tangents):
    Jz, arrays, V, h, lo, hi, z = primals

    def exact(arrays, V, h, lo, hi, z):
        return jacfwd_columns(lambda z: _residual_z(static, arrays, V, h, lo, hi, z), z)

    _, tJ = jax.jvp(exact, (arrays, V, h, lo, hi, z), tuple(tangents[1:]))
    return Jz, tJ


def _start(model, V, h, guess, lo, hi):
    dt = jnp.result_type(V, h, float)
    V = jnp.asarray(V, dt)
    h = jnp.asarray(h, dt)
    lo = jnp.asarray(lo, dt)
    hi = jnp.asarray(hi, dt)
    p0 = _default_guess(model, V, h, lo, hi, dt)
    guess = jnp.asarray(guess, dt)
    p0 = jnp.where(jnp.isnan(guess), p0, guess)
    return V, h, lo, hi, _to_z(p0, lo, hi)


def _finish(model, V, h, z, ev, iters, max_steps_hit, lo, hi, tol) -> TrimResult:
    """Result code and diagnostics from the solver's own last evaluation at the returned point
    (no re-evaluation of the model)."""
    dt = z.dtype
    p = _to_phys(z, lo, hi)
    ev = jax.lax.stop_gradient(ev)
    p_sg = jax.lax.stop_gradient(p)
    J = ev.Jp
    cond = jnp.where(jnp.all(jnp.isfinite(J)), jnp.linalg.cond(jnp.nan_to_num(J)), jnp.inf)
    absr = jnp.abs(ev.r)
    norm = jnp.max(jnp.where(jnp.isfinite(absr), absr, jnp.inf))
    worst = jnp.argmax(jnp.where(jnp.isfinite(absr), absr, jnp.inf)).astype(jnp.int32)
    s = _bound_position(p_sg[:3], lo, hi)
    at_bound = jnp.any(jnp.abs(s) > _AT_BOUND)
    finite = jnp.all(jnp.isfinite(p_sg)) & jnp.isfinite(norm)
    small = norm <= tol
    regime = ev.regime
    code = jnp.where(
        ~finite,
        TrimCode.SOLVER_FAILED,
        jnp.where(
            small,
            jnp.where((regime & int(INVALID)) != 0, TrimCode.INVALID_REGIME, TrimCode.SUCCESS),
            jnp.where(at_bound, TrimCode.AT_BOUND,
                      jnp.where(max_steps_hit, TrimCode.MAX_STEPS, TrimCode.RESIDUAL)),
        ),
    ).astype(jnp.int32)
    a = jnp.asarray(model.speed_of_sound(h), dt)
    x, u = trim_state(model.n_modes, V, h, p)
    return TrimResult(
        alpha=p[0], delta_e=p[1], phi=p[2], eta=p[3:], V=V, h=h, mach=V / a, x=x, u=u,
        residual=ev.r, xdot=ev.xdot, residual_norm=norm, iterations=iters,
        result=code, regime=jnp.asarray(regime, jnp.int32), worst=worst, cond=cond,
        tol=jnp.asarray(tol, dt), A=ev.A, B=ev.B, n_modes=model.n_modes,
    )


@compiled(kind="point")
def _trim_core(model, V, h, guess, lo, hi, solver, max_steps, tol):
    """Jitted trim for one point; NaN entries of ``guess`` (physical unknowns) mean default.
    Used under transformations (jit, vmap, grad) and by the envelope."""
    V, h, lo, hi, z0 = _start(model, V, h, guess, lo, hi)
    z, (ev, iters, hit) = _solve_traced(model, V, h, z0, lo, hi, max_steps, solver == "newton")
    res = _finish(model, V, h, z, ev, iters, hit, lo, hi, tol)
    arrays, static = eqx.partition(model, eqx.is_array)
    A, B = _linearisation_at(static, res.A, res.B, arrays, res.x, res.u)
    return eqx.tree_at(lambda r: (r.A, r.B), res, (A, B))


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _linearisation_at(static, A, B, arrays, x, u):
    """The solver's own last (A, B) at the returned trim state, as a differentiable function of
    the model and the trim state: its value costs nothing, and its derivative is the forward
    derivative of the value-and-Jacobian kernel along the tangents of the model and of the trim
    (x, u), which the implicit solve gives. So ``linearize(model, trim(model, ...))`` under a
    transformation needs no second linearisation of the model (``linearize`` reuses these)."""
    return A, B


@_linearisation_at.defjvp
def _linearisation_at_jvp(static, primals, tangents):
    A, B, arrays, x, u = primals
    _, _, t_arrays, t_x, t_u = tangents
    f = lambda arrays, x, u: eom_jacobian(eqx.combine(arrays, static), x, u)[1:3]
    _, (dA, dB) = jax.jvp(f, (arrays, x, u), (t_arrays, t_x, t_u))
    return (A, B), (dA, dB)


def trimmed_with(result, model) -> bool:
    """True when ``result`` was returned by ``trim`` of this very ``model`` in the current trace
    (the same array objects), so its ``A`` and ``B`` are the model's linearisation at the trim
    with derivatives attached (``_linearisation_at``)."""
    mine = getattr(result, "_trimmed_model_leaves", None)
    if mine is None:
        return False
    leaves = jax.tree_util.tree_leaves(eqx.filter(model, eqx.is_array))
    return len(leaves) == len(mine) and all(a is b for a, b in zip(leaves, mine))


# The eager trim's small programs are point programs (jaxhsv._compile.xla.point_options),
# nested jits under a trace.
_point = functools.partial(compiled, kind="point", inline_under_trace=False)
_start_jit = _point(_start)
_update_jit = _point(
    lambda model, V, s, kernel, p, lo, hi, max_steps, newton: _loop_update(
        s, _from_kernel(model, V, p, kernel), lo, hi, max_steps, newton))
_finish_jit = _point(_finish)
_init_jit = _point(_loop_init)
_to_phys_jit = _point(_to_phys, filter=False)
_trim_state_jit = _point(trim_state)


def _trim_eager(model, V, h, guess, lo, hi, solver, max_steps, tol):
    """The same iteration driven from Python for concrete inputs: each step calls the compiled
    kernel ``eom_jacobian`` -- the very program ``linearize`` calls, so a trim followed by a
    linearisation compiles the model once per process (and the persistent cache serves both)
    -- plus a small compiled update. Numbers equal those of ``_trim_core``'s loop."""
    from ..dynamics._eom import eom_jacobian_jit

    newton = solver == "newton"
    V, h, lo, hi, z0 = _start_jit(model, V, h, guess, lo, hi)
    s = _init_jit(model, z0)
    while not bool(s.done):
        p = _to_phys_jit(s.z_try, lo, hi)
        x, u = _trim_state_jit(model.n_modes, V, h, p)
        kernel = eom_jacobian_jit(model, x, u)
        s = _update_jit(model, V, s, kernel, p, lo, hi, max_steps, newton)
    res = _finish_jit(model, V, h, s.z, s.ev, s.k, s.step_hit, lo, hi, tol)
    # For the diagnostics of an unbatched result (TrimResult.message): the flags of the last
    # rejected trial, e.g. the thermal choking one step beyond where a failed trim stopped.
    object.__setattr__(res, "_trial_regime", int(s.trial_regime))
    return res


def _make_solver(solver):
    if solver is None:
        return "lm"
    if solver not in SOLVERS:
        raise ValueError(f"solver={solver!r} is not one of {list(SOLVERS)}")
    return solver


def _resolve_V(model, mach, velocity, altitude):
    if (mach is None) == (velocity is None):
        raise ValueError("give exactly one of mach= or velocity= (ft/s)")
    check_range("altitude", altitude, -16404.0, 282152.0, unit="ft")
    if mach is not None:
        check_range("mach", mach, 1.0, None, lo_open=True)
        return mach * jnp.asarray(model.speed_of_sound(altitude))
    check_range("velocity", velocity, 0.0, None, lo_open=True, unit="ft/s")
    if is_concrete(velocity) and is_concrete(altitude):
        with jax.ensure_compile_time_eval():  # concrete even when called inside a jit trace
            a = np.asarray(model.speed_of_sound(jnp.asarray(altitude, float)))
        check_range("mach (velocity / speed of sound)", np.asarray(velocity) / a, 1.0, None,
                    lo_open=True)
    return velocity


def _guess_array(guess, n_modes):
    if guess is None:
        return None
    if isinstance(guess, TrimResult):
        check_shape("guess.eta", guess.eta, (n_modes,))
        return guess.unknowns
    g = jnp.asarray(guess)
    check_shape("guess", g, (3 + n_modes,))
    return g


def default_tol(dtype) -> float:
    """Acceptance tolerance on the max scaled residual: sqrt(eps) of the dtype (ours)."""
    return float(np.sqrt(np.finfo(dtype).eps))


def trim(
    model: AbstractModel,
    *,
    mach=None,
    velocity=None,
    altitude,
    guess=None,
    bounds: TrimBounds | None = None,
    throw: bool = False,
    max_steps: int = 100,
    solver=None,
    tol: float | None = None,
) -> TrimResult:
    """Trim ``model`` for steady level flight at (Mach or V, altitude) (docs/contract.md §10).

    Args:
        model: any ``AbstractModel`` (n_modes = 0 solves for alpha, delta_e, phi only).
        mach: flight Mach number (> 1), converted with the model's ``speed_of_sound``.
        velocity: airspeed [ft/s] (give exactly one of ``mach`` and ``velocity``).
        altitude: geometric altitude [ft], -16,404 ... 282,152 ft.
        guess: starting point, shape (3 + n_modes,): (alpha [rad], delta_e [rad], phi, eta...),
            or a previous ``TrimResult``. Default: see ``_default_guess`` (alpha 1.5 deg,
            delta_e 5 deg, phi 0.4, eta = 0).
        bounds: ``TrimBounds`` (default |alpha| < 10 deg, |delta_e| < 30 deg, 0 < phi < 1.5).
        throw: raise ``TrimError`` (with an explanation) if the trim does not converge.
        max_steps: limit on model evaluations (each one value + Jacobian).
        solver: 'lm' (default: Levenberg-Marquardt, module docstring) or 'newton' (undamped,
            every step taken; fastest from a good guess, diverges from a poor one).
        tol: acceptance tolerance on the max scaled residual (default sqrt(eps) of the dtype).

    Returns:
        ``TrimResult``. Differentiable: ``jax.grad`` of e.g. ``trim(m, ...).phi`` with respect
        to model parameters (``eqx.filter_grad``), ``velocity`` or ``altitude`` is exact by the
        implicit function theorem.

    Raises:
        ValueError: concrete mach <= 1, altitude outside the atmosphere, non-positive velocity,
            a guess of the wrong shape or outside ``bounds``.
        TrimError: with ``throw=True`` when the result is not ``SUCCESS``.

    References:
        docs/contract.md §10; Levenberg (1944), Marquardt (1963); the implicit function theorem
        for the derivatives (``_implicit_solve``).
    """
    bounds = TrimBounds() if bounds is None else bounds
    lo, hi = bounds.arrays()
    V = _resolve_V(model, mach, velocity, altitude)
    g = _guess_array(guess, model.n_modes)
    if g is None:
        g = jnp.full((3 + model.n_modes,), jnp.nan)
    if guess is not None and is_concrete(g):
        check_range("guess[0] (alpha)", g[0], lo[0], hi[0], lo_open=True, hi_open=True, unit="rad")
        check_range("guess[1] (delta_e)", g[1], lo[1], hi[1], lo_open=True, hi_open=True,
                    unit="rad")
        check_range("guess[2] (phi)", g[2], lo[2], hi[2], lo_open=True, hi_open=True)
    dt = jnp.result_type(V, altitude, float)
    tol = default_tol(dt) if tol is None else tol
    # Arrays, not Python floats: filter_jit would treat floats as static and recompile per value.
    V = jnp.asarray(V, dt)
    h = jnp.asarray(altitude, dt)
    concrete = all(is_concrete(leaf) for leaf in jax.tree_util.tree_leaves(
        (eqx.filter(model, eqx.is_array), V, h, g)))
    core = _trim_eager if concrete else _trim_core
    res = core(model, V, h, g, lo, hi, _make_solver(solver), int(max_steps), float(tol))
    if core is _trim_core:  # traced: let `linearize` of the same model reuse (A, B)
        object.__setattr__(res, "_trimmed_model_leaves", tuple(
            jax.tree_util.tree_leaves(eqx.filter(model, eqx.is_array))))
    else:  # for the diagnostics (TrimResult.message names an unknown pinned at its bound)
        object.__setattr__(res, "_bounds", (lo, hi))
        object.__setattr__(res, "_solver", _make_solver(solver))
    if throw and is_concrete(res.result) and np.any(np.asarray(res.result) != 0):
        raise TrimError(res.message())
    return res


def _envelope_core_impl(model, V_grid, h_grid, warm, lo, hi, solver, max_steps, tol):
    """lax.scan over Mach rows, vmap over the altitudes of a row; where ``warm`` each point
    starts from the converged trim of the same altitude in the previous row (else from the
    default guess)."""
    dt = V_grid.dtype
    default = jax.vmap(jax.vmap(lambda V, h: _default_guess(model, V, h, lo, hi, dt)))(
        V_grid, h_grid)

    def body(carry, row):
        V_row, h_row, d_row = row
        res = jax.vmap(
            lambda V, h, g: _trim_core.__wrapped__(model, V, h, g, lo, hi, solver, max_steps,
                                                   tol)
        )(V_row, h_row, carry)
        ok = (res.result == TrimCode.SUCCESS)[:, None]
        return jnp.where(ok & warm, res.unknowns, d_row), res

    _, res = jax.lax.scan(body, default[0], (V_grid, h_grid, jnp.roll(default, -1, axis=0)))
    return res


# The envelope's programs go through the on-disk program store (jaxhsv._compile.aot) like the trim's
# kernel: a warm process (a later CLI call, or every process of a multi-process run, whose
# non-zero ranks never read JAX's persistent cache on CPU) loads the exported program instead
# of tracing the vmapped trim again (most of a warm `jaxhsv envelope --model fpm` otherwise).
_envelope_core = compiled(_envelope_core_impl, kind="bulk", store_name="trim_envelope_core",
                          inline_under_trace=False)


def trim_envelope(
    model: AbstractModel,
    mach=None,
    altitude=None,
    *,
    velocity=None,
    bounds: TrimBounds | None = None,
    max_steps: int = 100,
    solver=None,
    tol: float | None = None,
    retry: bool = True,
    dtype=None,
) -> TrimResult:
    """Trim over a Mach (or velocity) x altitude grid in one compiled call.

    Design (ours): (1) every point at once from the default guess, one flat ``vmap`` -- the
    cheapest pass where the points trim; (2) only if some failed: a ``lax.scan`` over the Mach
    rows, each row a ``vmap`` over the altitudes, each point warm-started from the converged
    trim of the same altitude in the previous row (continuation in Mach), the first row from the
    default guess, replacing pass 1 where it converges; (3) with ``retry``, points still failing
    are re-solved from the default guess (pass 2's compiled program with warm starts off) and
    the better outcome kept.

    Args:
        model: any ``AbstractModel``.
        mach: Mach numbers, shape (n_m,) (each > 1); or give ``velocity`` [ft/s] instead.
        altitude: geometric altitudes [ft], shape (n_h,), within -16,404 ... 282,152 ft.
        velocity: airspeeds [ft/s], shape (n_m,), instead of ``mach``.
        bounds, max_steps, solver, tol: as for ``trim``.
        retry: re-solve failed points from the default guess.
        dtype: float dtype of the solve (default: float64 if x64 is enabled, else float32);
            ``jnp.float32`` under x64 runs the model and the solver in float32 (the path a
            GPU user takes; the default tolerance is then sqrt(eps) of float32, 3.5e-4).

    Returns:
        ``TrimResult`` whose fields have leading shape (n_m, n_h); ``result`` per point.

    Raises:
        ValueError: bad Mach/altitude/velocity values or shapes.

    References:
        docs/contract.md §10 ("vmappable over an envelope").
    """
    if (mach is None) == (velocity is None):
        raise ValueError("give exactly one of mach= or velocity= (ft/s)")
    if altitude is None:
        raise ValueError("altitude= (ft) is required")
    alts = np.atleast_1d(np.asarray(altitude, dtype=float))
    check_range("altitude", alts, -16404.0, 282152.0, unit="ft")
    if mach is not None:
        ms = np.atleast_1d(np.asarray(mach, dtype=float))
        check_range("mach", ms, 1.0, None, lo_open=True)
        a = np.asarray(_speed_of_sound_grid(model, jnp.asarray(alts)))
        V_grid = ms[:, None] * a[None, :]
    else:
        vs = np.atleast_1d(np.asarray(velocity, dtype=float))
        check_range("velocity", vs, 0.0, None, lo_open=True, unit="ft/s")
        V_grid = np.broadcast_to(vs[:, None], (vs.size, alts.size))
    h_grid = np.broadcast_to(alts[None, :], V_grid.shape)
    bounds = TrimBounds() if bounds is None else bounds
    lo, hi = bounds.arrays()
    dt = jnp.result_type(float) if dtype is None else jnp.dtype(dtype)
    if not jnp.issubdtype(dt, jnp.floating):
        raise ValueError(f"dtype={dtype!r} must be a floating dtype (float32 or float64)")
    tol = default_tol(dt) if tol is None else float(tol)
    slv = _make_solver(solver)
    V_j, h_j = jnp.asarray(V_grid, dt), jnp.asarray(h_grid, dt)
    merge = lambda res, new, take: jax.tree_util.tree_map(
        lambda a, b: jnp.where(take.reshape(take.shape + (1,) * (a.ndim - 2)), b, a), res, new)
    # Pass 1: every point at once from the default guess (one flat vmap; a vmapped while loop
    # runs as long as its slowest member, so this is the cheapest pass where points trim).
    res = _flat_core(model, V_j, h_j, lo, hi, slv, int(max_steps), tol)
    failed = np.asarray(res.result) != 0
    if failed.any():
        # Pass 2, only if needed: continuation in Mach (warm starts from the previous row).
        again = _envelope_core(model, V_j, h_j, jnp.asarray(True), lo, hi, slv,
                               int(max_steps), tol)
        res = merge(res, again, failed & (np.asarray(again.result) == 0))
        if retry and bool(np.any(np.asarray(res.result) != 0)):
            # Pass 3: the same compiled program, every point from the default guess.
            again = _envelope_core(model, V_j, h_j, jnp.asarray(False), lo, hi, slv,
                                   int(max_steps), tol)
            res = merge(res, again, (np.asarray(res.result) != 0)
                        & (np.asarray(again.result) == 0))
    return res


def _flat_core_impl(model, V_grid, h_grid, lo, hi, solver, max_steps, tol):
    """Every grid point at once (one flat vmap), results in the grid's shape (reshaped inside
    the program: an eager reshape of every field costs more than the solve for cheap models)."""
    nan = jnp.full((3 + model.n_modes,), jnp.nan, V_grid.dtype)
    res = jax.vmap(lambda V_, h_: _trim_core(model, V_, h_, nan, lo, hi, solver, max_steps,
                                             tol))(V_grid.reshape(-1), h_grid.reshape(-1))
    return jax.tree_util.tree_map(lambda a: a.reshape(V_grid.shape + a.shape[1:]), res)


_flat_core = compiled(_flat_core_impl, kind="bulk", store_name="trim_flat_core",
                      inline_under_trace=False)


@eqx.filter_jit
def _speed_of_sound_grid(model, h):
    return jax.vmap(model.speed_of_sound)(h)
