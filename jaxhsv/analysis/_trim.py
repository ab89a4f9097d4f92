"""Trim: steady, wings-level, constant-altitude flight (SPEC section 10).

Unknowns (alpha, delta_e, phi, eta_1..n) with Q = 0, theta = alpha (gamma = 0), eta_dot = 0.
Residuals, each scaled to a dimensionless number of order one per unit error (ours):

    r_V     = V_dot / g                   (axial acceleration in g)
    r_alpha = alpha_dot V / g             (normal acceleration in g)
    r_Q     = Q_dot l / g,  l = sqrt(I_yy/m)  (pitch acceleration at the radius of gyration, in g)
    r_i     = (N_i - omega_i^2 eta_i) / omega_i^2   (error of eta_i in ft*slug^0.5)

Bounds by a smooth reparameterisation, p = lo + (hi - lo)(1 + tanh z)/2, so every iterate is in
range and an infeasible request drives z to large |z| instead of leaving the valid domain. The
default solver is optimistix's Dogleg (a trust-region Gauss-Newton/steepest-descent blend on the
AD Jacobian): quadratic near a zero-residual root, and it stays finite where a bound makes the
Jacobian singular, so the diagnostics can say which residual could not be zeroed (plain Newton
diverges there; it is available as solver='newton'). Convergence is decided *here*,
from the residual at the returned point, never from the solver's flag alone. Derivatives of the
trim with respect to any model parameter, V or h come from optimistix's ``ImplicitAdjoint``
(implicit function theorem), i.e. they are exact for the converged trim.
"""

import enum

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from .._results import INVALID, describe as describe_regime
from .._validate import check_range, check_shape, is_concrete
from ..dynamics._eom import eom_and_forces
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
        xdot: the raw state derivative at the trim (SPEC section 8 units).
        residual_norm: max |residual| [-].
        iterations: solver steps taken.
        result: ``TrimCode`` (int32).
        regime: the model's regime flags at the trim (int32).
        worst: index of the largest scaled residual (names in ``residual_names``).
        cond: 2-norm condition number of the scaled residual Jacobian with respect to the
            physical unknowns (alpha, delta_e, phi, eta) at the returned point.
        tol: acceptance tolerance on ``residual_norm``.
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

    def message(self) -> str:
        """A user-facing explanation of an unbatched result (concrete values only)."""
        code = TrimCode(int(self.result))
        where = (f"Mach {float(self.mach):.4g} (V = {float(self.V):.6g} ft/s), "
                 f"h = {float(self.h):.6g} ft")
        if code == TrimCode.SUCCESS:
            return (f"Trim converged at {where} in {int(self.iterations)} steps: "
                    f"alpha = {float(self.alpha) * RAD:.6g} deg, "
                    f"delta_e = {float(self.delta_e) * RAD:.6g} deg, phi = {float(self.phi):.6g}, "
                    f"max scaled residual {float(self.residual_norm):.3g}.")
        name = self.residual_names[int(self.worst)]
        val = float(np.asarray(self.residual)[int(self.worst)])
        msg = (f"Trim did not converge at {where}: {_TRIM_MESSAGES[code]}. The residual in "
               f"{name} stayed at {val:.3g} (tolerance {float(self.tol):.3g}) after "
               f"{int(self.iterations)} steps; alpha = {float(self.alpha) * RAD:.5g} deg, "
               f"delta_e = {float(self.delta_e) * RAD:.5g} deg, phi = {float(self.phi):.5g}; "
               f"Jacobian condition number {float(self.cond):.3g}.")
        if code == TrimCode.INVALID_REGIME:
            msg += " Model regime: " + "; ".join(describe_regime(int(self.regime))) + "."
        if code == TrimCode.AT_BOUND:
            msg += (" The flight condition is probably not trimmable within the bounds; try "
                    "another Mach/altitude or widen `bounds`.")
        else:
            msg += " Try a `guess` closer to the solution, more `max_steps`, or another `solver`."
        return msg


class TrimError(RuntimeError):
    """Raised by ``trim(..., throw=True)`` when the trim does not converge."""


def residual_names(n_modes: int) -> tuple[str, ...]:
    """Names of the scaled trim residuals for a model with ``n_modes`` elastic modes."""
    return ("V_dot", "alpha_dot", "Q_dot") + tuple(
        f"N{i} - omega{i}^2 eta{i}" for i in range(1, n_modes + 1)
    )


def _to_phys(z, lo, hi):
    """Bounded reparameterisation p = lo + (hi - lo)(1 + tanh z)/2 on the first 3 unknowns."""
    b = lo + (hi - lo) * 0.5 * (1.0 + jnp.tanh(z[:3]))
    return jnp.concatenate([b, z[3:]])


def _to_z(p, lo, hi):
    s = 2.0 * (p[:3] - lo) / (hi - lo) - 1.0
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


def _scaled_residual(model, V, h, p):
    """Scaled residual vector (module docstring) and (xdot, regime) at unknowns ``p``."""
    n = model.n_modes
    dt = p.dtype
    x, u = trim_state(n, V, h, p)
    xdot, f = eom_and_forces(model, x, u)
    g = jnp.asarray(model.g, dt)
    ell = jnp.sqrt(jnp.asarray(model.Iyy, dt) / jnp.asarray(model.mass, dt))
    r = [xdot[0] / g, xdot[1] * x[0] / g, xdot[2] * ell / g]
    r = jnp.stack(r)
    if n:
        omega = jnp.asarray(model.omega, dt)
        r = jnp.concatenate([r, xdot[6::2][:n] / omega**2])
    return r, (xdot, f.regime)


def _default_guess(model, V, h, lo, hi, dt):
    """Default starting point (ours): alpha 1.5 deg, delta_e 5 deg, phi 0.4 (moved inside the
    bounds if needed), eta = 0. (No model evaluation: for the physics-based model every
    evaluation in the trim graph is a large inlined copy.)"""
    del V, h
    p3 = jnp.asarray([1.5 * DEG, 5.0 * DEG, 0.4], dt)
    lo = jnp.asarray(lo, dt)
    hi = jnp.asarray(hi, dt)
    p3 = jnp.clip(p3, lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    return jnp.concatenate([p3, jnp.zeros((model.n_modes,), dt)])


def _make_solver(solver, rtol, atol):
    if solver is None or solver == "dogleg":
        return optx.Dogleg(rtol=rtol, atol=atol)
    if solver == "lm":
        return optx.LevenbergMarquardt(rtol=rtol, atol=atol)
    if solver == "newton":
        return optx.Newton(rtol=rtol, atol=atol)
    if isinstance(solver, str):
        raise ValueError(f"solver={solver!r} is not one of 'dogleg', 'lm', 'newton' "
                         "(or pass an optimistix solver)")
    return solver


def _solve(fn, solver, z0, args, max_steps):
    """One optimistix root solve (implicit adjoint). Least-squares solvers run in the default
    float dtype: optimistix keeps their trust-region radius in that dtype, which breaks float32
    problems when x64 is on (the float32 result is cast back)."""
    dt = z0.dtype
    if isinstance(solver, optx.AbstractLeastSquaresSolver):
        wide = jnp.result_type(float)
        args = jax.tree_util.tree_map(
            lambda a: a.astype(wide) if eqx.is_inexact_array(a) else a, args)
        fn_w = lambda z, a: fn(z, a).astype(wide)
        sol = optx.root_find(fn_w, solver, z0.astype(wide), args=args, max_steps=max_steps,
                             throw=False)
    else:
        sol = optx.root_find(fn, solver, z0, args=args, max_steps=max_steps, throw=False)
    return (sol.value.astype(dt), jnp.asarray(sol.stats["num_steps"], jnp.int32),
            sol.result == optx.RESULTS.max_steps_reached)


@eqx.filter_jit
def _trim_core(model, V, h, guess, lo, hi, solver, max_steps, tol):
    """Jitted trim for one point; ``guess`` (physical unknowns) may be None."""
    dt = jnp.result_type(V, h, float)
    V = jnp.asarray(V, dt)
    h = jnp.asarray(h, dt)
    lo = jnp.asarray(lo, dt)
    hi = jnp.asarray(hi, dt)
    p0 = _default_guess(model, V, h, lo, hi, dt)
    if guess is not None:
        # NaN entries of the guess mean "use the default" (one compiled path for both cases).
        guess = jnp.asarray(guess, dt)
        p0 = jnp.where(jnp.isnan(guess), p0, guess)
    z0 = _to_z(p0, lo, hi)

    def fn(z, args):
        mdl, V_, h_ = args
        lo_, hi_ = jnp.asarray(lo, z.dtype), jnp.asarray(hi, z.dtype)
        return _scaled_residual(mdl, V_, h_, _to_phys(z, lo_, hi_))[0]

    z, iters, max_steps_hit = _solve(fn, solver, z0, (model, V, h), max_steps)
    p = _to_phys(z, lo, hi)
    r, (xdot, regime) = _scaled_residual(model, V, h, p)
    # Diagnostics do not need derivatives (and cond's SVD would give NaN ones at degeneracy).
    # (For a big model every extra evaluation is another inlined copy of its graph, so the
    # Jacobian is taken with the residual as aux instead of evaluating separately.)
    p_sg = jax.lax.stop_gradient(p)
    J = jax.jacfwd(lambda q: _scaled_residual(jax.lax.stop_gradient(model), V, h, q)[0])(p_sg)
    J = jax.lax.stop_gradient(J)
    cond = jnp.where(jnp.all(jnp.isfinite(J)), jnp.linalg.cond(jnp.nan_to_num(J)), jnp.inf)
    r_sg = jax.lax.stop_gradient(r)
    absr = jnp.abs(r_sg)
    norm = jnp.max(jnp.where(jnp.isfinite(absr), absr, jnp.inf))
    worst = jnp.argmax(jnp.where(jnp.isfinite(absr), absr, jnp.inf)).astype(jnp.int32)
    s = 2.0 * (p_sg[:3] - lo) / (hi - lo) - 1.0
    at_bound = jnp.any(jnp.abs(s) > 1.0 - 1e-2)
    finite = jnp.all(jnp.isfinite(p_sg)) & jnp.isfinite(norm)
    small = norm <= tol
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
        residual=r, xdot=xdot, residual_norm=norm, iterations=iters,
        result=code, regime=jnp.asarray(regime, jnp.int32), worst=worst, cond=cond,
        tol=jnp.asarray(tol, dt), n_modes=model.n_modes,
    )


def _resolve_V(model, mach, velocity, altitude):
    if (mach is None) == (velocity is None):
        raise ValueError("give exactly one of mach= or velocity= (ft/s)")
    check_range("altitude", altitude, -16404.0, 282152.0, unit="ft")
    if mach is not None:
        check_range("mach", mach, 1.0, None, lo_open=True)
        return mach * jnp.asarray(model.speed_of_sound(altitude))
    check_range("velocity", velocity, 0.0, None, lo_open=True, unit="ft/s")
    if is_concrete(velocity) and is_concrete(altitude):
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
    """Trim ``model`` for steady level flight at (Mach or V, altitude) (SPEC section 10).

    Args:
        model: any ``AbstractModel`` (n_modes = 0 solves for alpha, delta_e, phi only).
        mach: flight Mach number (> 1), converted with the model's ``speed_of_sound``.
        velocity: airspeed [ft/s] (give exactly one of ``mach`` and ``velocity``).
        altitude: geometric altitude [ft], -16,404 ... 282,152 ft.
        guess: starting point, shape (3 + n_modes,): (alpha [rad], delta_e [rad], phi, eta...),
            or a previous ``TrimResult``. Default: see ``_default_guess`` (alpha 1.5 deg,
            delta_e 5 deg, phi 0.4, eta from the static modal balance).
        bounds: ``TrimBounds`` (default |alpha| < 10 deg, |delta_e| < 30 deg, 0 < phi < 1.5).
        throw: raise ``TrimError`` (with an explanation) if the trim does not converge.
        max_steps: solver step limit.
        solver: 'dogleg' (default, optimistix's trust-region Dogleg on the AD Jacobian),
            'newton', 'lm' (Levenberg-Marquardt), or any optimistix root-finder /
            least-squares solver instance.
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
        SPEC section 10; optimistix (Rader, Lyons & Kidger 2024) for the solvers and the
        implicit adjoint.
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
    stol = float(np.finfo(dt).eps ** 0.75)
    # Arrays, not Python floats: filter_jit would treat floats as static and recompile per value.
    V = jnp.asarray(V, dt)
    h = jnp.asarray(altitude, dt)
    res = _trim_core(model, V, h, g, lo, hi, _make_solver(solver, stol, stol),
                     int(max_steps), float(tol))
    if throw and is_concrete(res.result) and np.any(np.asarray(res.result) != 0):
        raise TrimError(res.message())
    return res


@eqx.filter_jit
def _envelope_core(model, V_grid, h_grid, warm, lo, hi, solver, max_steps, tol):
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


def trim_envelope(
    model: AbstractModel,
    machs=None,
    altitudes=None,
    *,
    velocities=None,
    bounds: TrimBounds | None = None,
    max_steps: int = 100,
    solver=None,
    tol: float | None = None,
    retry: bool = True,
) -> TrimResult:
    """Trim over a Mach (or velocity) x altitude grid in one compiled call.

    Design (ours), with the default ``solver=None``: (1) Newton on all points at once (one flat
    ``vmap``) from the default guess -- the fastest where the point is trimmable; (2) only if
    some failed: Dogleg over the grid as a ``lax.scan`` over the Mach rows, each row a ``vmap``
    over the altitudes, each point warm-started from the converged trim of the same altitude in
    the previous row (continuation in Mach), the first row from the default guess; its result
    replaces pass 1 where pass 1 failed (so infeasible points carry Dogleg's finite
    diagnostics); (3) with ``retry``, points still failing are re-solved from the default guess
    (same compiled function as (2)) and the better outcome kept. With an explicit ``solver``
    only (2) and (3) run, with that solver.

    Args:
        model: any ``AbstractModel``.
        machs: Mach numbers, shape (n_m,) (each > 1); or give ``velocities`` [ft/s] instead.
        altitudes: geometric altitudes [ft], shape (n_h,), within -16,404 ... 282,152 ft.
        velocities: airspeeds [ft/s], shape (n_m,), instead of ``machs``.
        bounds, max_steps, solver, tol: as for ``trim``.
        retry: re-solve failed points from the default guess.

    Returns:
        ``TrimResult`` whose fields have leading shape (n_m, n_h); ``result`` per point.

    Raises:
        ValueError: bad Mach/altitude/velocity values or shapes.

    References:
        SPEC section 10 ("vmappable over an envelope").
    """
    if (machs is None) == (velocities is None):
        raise ValueError("give exactly one of machs= or velocities= (ft/s)")
    alts = np.atleast_1d(np.asarray(altitudes, dtype=float))
    check_range("altitudes", alts, -16404.0, 282152.0, unit="ft")
    if machs is not None:
        ms = np.atleast_1d(np.asarray(machs, dtype=float))
        check_range("machs", ms, 1.0, None, lo_open=True)
        a = np.asarray(jax.vmap(model.speed_of_sound)(jnp.asarray(alts)))
        V_grid = ms[:, None] * a[None, :]
    else:
        vs = np.atleast_1d(np.asarray(velocities, dtype=float))
        check_range("velocities", vs, 0.0, None, lo_open=True, unit="ft/s")
        V_grid = np.broadcast_to(vs[:, None], (vs.size, alts.size))
    h_grid = np.broadcast_to(alts[None, :], V_grid.shape)
    bounds = TrimBounds() if bounds is None else bounds
    lo, hi = bounds.arrays()
    dt = jnp.result_type(float)
    tol = default_tol(dt) if tol is None else float(tol)
    stol = float(np.finfo(dt).eps ** 0.75)
    slv = _make_solver(solver, stol, stol)
    V_j, h_j = jnp.asarray(V_grid, dt), jnp.asarray(h_grid, dt)
    merge = lambda res, new, take: jax.tree_util.tree_map(
        lambda a, b: jnp.where(take.reshape(take.shape + (1,) * (a.ndim - 2)), b, a), res, new)
    if solver is None:
        # Pass 1: Newton on every point at once from the default guess (one flat vmap: the
        # cheapest when the point is feasible). Points where it fails go to the robust passes.
        newton = _make_solver("newton", stol, stol)
        res = _flat_core(model, V_j.reshape(-1), h_j.reshape(-1), lo, hi, newton,
                         int(max_steps), tol)
        res = jax.tree_util.tree_map(lambda a: a.reshape(V_grid.shape + a.shape[1:]), res)
        failed = np.asarray(res.result) != 0
        if failed.any():
            again = _envelope_core(model, V_j, h_j, jnp.asarray(True), lo, hi, slv,
                                   int(max_steps), tol)
            res = merge(res, again, failed)
    else:
        res = _envelope_core(model, V_j, h_j, jnp.asarray(True), lo, hi, slv, int(max_steps),
                             tol)
    if retry and bool(np.any(np.asarray(res.result) != 0)):
        # Same compiled function, every point from the default guess.
        again = _envelope_core(model, V_j, h_j, jnp.asarray(False), lo, hi, slv,
                               int(max_steps), tol)
        take = (np.asarray(res.result) != 0) & (np.asarray(again.result) == 0)
        res = merge(res, again, take)
    return res


@eqx.filter_jit
def _flat_core(model, V, h, lo, hi, solver, max_steps, tol):
    nan = jnp.full((3 + model.n_modes,), jnp.nan, V.dtype)
    return jax.vmap(
        lambda V_, h_: _trim_core.__wrapped__(model, V_, h_, nan, lo, hi, solver, max_steps, tol)
    )(V, h)
