"""Differentiable, batchable rollouts of the nonlinear equations of motion (SPEC section 10).

Built on diffrax. Defaults are chosen so that ``jax.vmap`` and reverse-mode differentiation are
cheap and reproducible: a fixed-step explicit Runge-Kutta method (Tsit5 by default) with a fixed
step count, no adaptive step control (so every member of a vmapped batch takes the same steps).
A fixed-step rollout whose saved points lie on the step grid is a ``lax.scan`` of the diffrax
solver's ``step`` (the steps ``diffeqsolve`` takes; ``jax.grad`` stores each step's residuals and
re-runs nothing); adaptive steps, other saved points or an explicit ``adjoint`` go through
``diffrax.diffeqsolve``. For ``jax.jacfwd`` through a rollout pass
``adjoint=diffrax.ForwardMode()``.

Leaving the valid envelope is reported, never hidden: the result carries the OR of the model's
regime flags over the saved points, a ``result`` bit set (``SimCode``) and the first saved time
at which anything went wrong (``t_exit``; ``inf`` if never).
"""

import enum

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._results import INVALID
from .._validate import check_range, check_shape, is_concrete
from ..models.base import AbstractModel
from ..units import DEG
from ._eom import eom_and_forces, eom_jacobian_jit, state_names


class SimCode(enum.IntFlag):
    """Bit flags of ``SimulationResult.result`` (0 = the whole rollout stayed valid)."""

    OK = 0
    INVALID_REGIME = 1 << 0  # the model flagged a point invalid (Regime INVALID bits)
    NONFINITE_STATE = 1 << 1  # the state became NaN/inf
    ALTITUDE_ENVELOPE = 1 << 2  # h left [h_min, h_max]
    VELOCITY_ENVELOPE = 1 << 3  # V left [V_min, V_max]
    ALPHA_ENVELOPE = 1 << 4  # |alpha| > alpha_max
    SOLVER_FAILED = 1 << 5  # diffrax reported a failure (e.g. max_steps with adaptive steps)


_SIM_MESSAGES = {
    SimCode.INVALID_REGIME: "the force model flagged a point invalid (see `regime`)",
    SimCode.NONFINITE_STATE: "the state became NaN or infinite",
    SimCode.ALTITUDE_ENVELOPE: "altitude left the envelope",
    SimCode.VELOCITY_ENVELOPE: "airspeed left the envelope",
    SimCode.ALPHA_ENVELOPE: "angle of attack left the envelope",
    SimCode.SOLVER_FAILED: "the ODE solver reported a failure",
}


def describe_sim(code) -> list[str]:
    """Human-readable list of the ``SimCode`` bits set in ``code``."""
    code = int(code)
    if code == 0:
        return ["ok"]
    return [m for f, m in _SIM_MESSAGES.items() if code & int(f)]


class Envelope(eqx.Module):
    """Box the rollout must stay in (ours: generous defaults around the paper's Table 1 ranges,
    V 7,500-11,000 ft/s and |alpha| <= 5 deg, widened so that a transient is not flagged).

    Attributes:
        V_min, V_max: airspeed bounds [ft/s] (default 3,000 / 15,000).
        h_min, h_max: altitude bounds [ft] (default 30,000 / 150,000).
        alpha_max: bound on |alpha| [rad] (default 15 deg).
    """

    V_min: float = 3000.0
    V_max: float = 15000.0
    h_min: float = 30000.0
    h_max: float = 150000.0
    alpha_max: float = 15.0 * DEG


class SimulationResult(eqx.Module):
    """A rollout (leading batch axes when vmapped).

    Attributes:
        ts: saved times, shape (n_save,) [s].
        xs: states at ``ts``, shape (n_save, n_x) (SPEC section 1 order and units).
        us: inputs applied at ``ts``, shape (n_save, 2) (delta_e [rad], phi [-]).
        regime: OR of the model's regime flags over the saved points (int32).
        result: ``SimCode`` bits (int32), 0 when the rollout stayed valid throughout.
        t_exit: first saved time at which a ``result`` bit was raised [s]; inf if never.
        solver_result: 0 when diffrax reported success, 1 otherwise (int32).
        state_names: names of the states (static).
    """

    ts: jax.Array
    xs: jax.Array
    us: jax.Array
    regime: jax.Array
    result: jax.Array
    t_exit: jax.Array
    solver_result: jax.Array
    state_names: tuple = eqx.field(static=True, default=())

    @property
    def ok(self):
        """True where the rollout stayed valid throughout."""
        return self.result == 0

    def describe(self) -> list[str]:
        """Messages for an unbatched result (concrete values only)."""
        return describe_sim(self.result)


def simulate(
    model: AbstractModel,
    x0,
    t_final: float,
    *,
    inputs=None,
    feedback=None,
    input_times=None,
    dt: float = 0.01,
    n_save: int | None = None,
    solver=None,
    adjoint=None,
    adaptive: bool = False,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    max_steps: int | None = None,
    envelope: Envelope | None = None,
) -> SimulationResult:
    """Roll the nonlinear model of SPEC section 8 forward in time.

    The applied input is ``u(t, x) = open_loop(t) + feedback(t, x)`` (either part optional).

    Args:
        model: any ``AbstractModel``.
        x0: initial state, shape (5 + 2 n_modes,) (SPEC section 1 order and units).
        t_final: duration [s] (> 0, a Python number: it fixes the step count).
        inputs: open-loop input: a constant (2,) array (delta_e [rad], phi [-]), an array
            (n_t, 2) on ``input_times`` (linearly interpolated), or a callable ``t -> u``.
            Default zero (then ``feedback`` must supply the whole input).
        feedback: optional state feedback ``(t, x) -> u`` added to the open-loop part, e.g.
            ``lambda t, x: -K @ (x - x_trim)``.
        input_times: times [s] of an input array, shape (n_t,).
        dt: step [s] (fixed-step default 0.01 s; with ``adaptive`` the initial step).
        n_save: number of equally spaced saved points including t = 0 and ``t_final``
            (default: every step).
        solver: a diffrax solver (default Tsit5: ``diffrax.Tsit5(scan_kind="bounded")`` in the
            scan, ``diffrax.Tsit5()`` in ``diffeqsolve``, the same arithmetic;
            ``diffrax.Heun()`` or ``diffrax.Euler()`` are cheaper, less accurate).
        adjoint: default ``None``: with fixed steps and ``n_steps`` a multiple of
            ``n_save - 1``, a ``lax.scan`` of the solver's steps whose reverse mode stores each
            step's residuals (the model enters the gradient as its value-and-Jacobian kernel,
            ``eom_jacobian``, unless the model's own arrays are differentiated); otherwise
            ``RecursiveCheckpointAdjoint`` with a checkpoint at every fixed step. Any diffrax
            adjoint given here is used with ``diffeqsolve``; pass ``diffrax.ForwardMode()``
            under ``jax.jacfwd``.
        adaptive: use a PID step-size controller with ``rtol``/``atol`` instead of fixed steps
            (vmapped members then share the step sequence of the worst one).
        rtol, atol: tolerances for ``adaptive``.
        max_steps: step budget (default: exactly the fixed step count; 16 times it when
            adaptive).
        envelope: ``Envelope`` checked at every saved point (default ``Envelope()``).

    Returns:
        ``SimulationResult``. Batched use: ``jax.vmap(lambda x0: simulate(model, x0, T))``.

    Raises:
        ValueError: concrete bad ``x0`` shape or non-finite values, ``t_final`` or ``dt`` <= 0.

    References:
        SPEC sections 8 and 10; diffrax (Kidger 2021) for the integrators and adjoints.
    """
    import diffrax  # lazy: `import jaxhsv` stays short for CLI calls that never simulate

    n_x = 5 + 2 * model.n_modes
    check_shape("x0", x0, (n_x,))
    if is_concrete(x0):
        np_x0 = np.asarray(x0, dtype=float)
        if not np.all(np.isfinite(np_x0)):
            raise ValueError(f"x0 must be finite; got {np_x0}")
    check_range("t_final", t_final, 0.0, None, lo_open=True, unit="s")
    check_range("dt", dt, 0.0, None, lo_open=True, unit="s")
    t_final = float(t_final)
    n_steps = max(1, int(round(t_final / float(dt))))
    if n_save is None:
        n_save = n_steps + 1
    if envelope is None:
        envelope = Envelope()
    # Fixed steps with the saved points on the step grid and the default adjoint: a lax.scan of
    # the solver's steps (`_scan_rollout`); anything else: diffrax.diffeqsolve.
    scan = (adjoint is None and not adaptive and n_save >= 2 and n_steps % (n_save - 1) == 0
            and (max_steps is None or max_steps >= n_steps))
    if solver is None:
        # The stage loop as a lax.scan ("bounded"): reverse mode stores each stage's
        # residuals instead of re-running the stage (diffrax's default "checkpointed" loop).
        solver = diffrax.Tsit5(scan_kind="bounded" if scan else None)
    if max_steps is None:
        max_steps = n_steps if not adaptive else 16 * n_steps
    if not scan and adjoint is None:
        # diffeqsolve: checkpoint every fixed step (memory n_steps x state, tiny here);
        # adaptive: diffrax's default treeverse schedule.
        adjoint = diffrax.RecursiveCheckpointAdjoint(checkpoints=None if adaptive else n_steps)
    x0 = jnp.asarray(x0)
    dtype = jnp.result_type(x0, float)
    x0 = x0.astype(dtype)
    if inputs is None or callable(inputs):
        spec = inputs
    else:
        arr = jnp.asarray(inputs, dtype)
        if arr.ndim == 1:
            check_shape("inputs", arr, (2,))
            spec = arr
        else:
            check_shape("inputs", arr, (None, 2))
            if input_times is None:
                raise ValueError("inputs given on a time grid need input_times (shape (n_t,)) [s]")
            spec = (jnp.asarray(input_times, dtype), arr)
    return _simulate_core(model, x0, spec, feedback, t_final, n_steps, n_save, solver, adjoint,
                          adaptive, rtol, atol, max_steps, envelope)


@eqx.filter_jit
def _simulate_core(model, x0, spec, feedback, t_final, n_steps, n_save, solver, adjoint,
                   adaptive, rtol, atol, max_steps, envelope):
    """Jitted rollout (one compilation per model structure / input kind / settings)."""
    import diffrax  # lazy: `import jaxhsv` stays short for CLI calls that never simulate

    dtype = x0.dtype
    if spec is None:
        open_fn = None
    elif callable(spec):
        open_fn = lambda t: jnp.asarray(spec(t), dtype)
    elif isinstance(spec, tuple):
        open_fn = diffrax.LinearInterpolation(ts=spec[0], ys=spec[1]).evaluate
    else:
        open_fn = lambda t: spec

    def control(t, x):
        u = jnp.zeros((2,), dtype)
        if open_fn is not None:
            u = u + open_fn(t)
        if feedback is not None:
            u = u + jnp.asarray(feedback(t, x), dtype)
        return u

    def vf(t, x, args):
        if adjoint is None:
            return _eom_vjp(args, x, control(t, x))
        return _eom_kernel(args, x, control(t, x))[0]

    ts = jnp.linspace(0.0, t_final, n_save, dtype=dtype)
    if adjoint is None:
        xs, failed = _scan_rollout(diffrax.ODETerm(vf), solver, model, x0, t_final, n_steps,
                                   n_steps // (n_save - 1), ts.dtype)
        return _assess(model, ts, xs, control, envelope, failed)
    if adaptive:
        controller = diffrax.PIDController(rtol=rtol, atol=atol)
    else:
        controller = diffrax.ConstantStepSize()
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(vf),
        solver,
        t0=0.0,
        t1=t_final,
        dt0=t_final / n_steps,
        y0=x0,
        args=model,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=controller,
        adjoint=adjoint,
        max_steps=max_steps,
        throw=False,
    )
    return _assess(model, ts, sol.ys, control, envelope,
                   sol.result != diffrax.RESULTS.successful)


def _step_times(t_final, n_steps, dtype):
    """The step boundaries ``diffrax.ConstantStepSize`` takes from 0 to ``t_final``, computed
    with its arithmetic (first step ``dt0``, then ``t_final * k / n``, the last exactly
    ``t_final``; the ~100-ULP clip to the end of ``diffrax._integrate.loop``), shape
    (n_steps + 1,)."""
    import equinox.internal as eqxi

    T = jnp.asarray(t_final, dtype)
    k = jnp.arange(1, n_steps + 1)
    t = T * (k.astype(dtype) / jnp.asarray(n_steps, dtype))
    t = t.at[0].set(jnp.asarray(0.0, dtype) + jnp.asarray(t_final / n_steps, dtype))
    t = jnp.minimum(t.at[-1].set(T), T)
    floor = T
    for _ in range(100):
        floor = eqxi.prevbefore(floor)
    t = jnp.where(t > floor, T, t)
    return jnp.concatenate([jnp.zeros((1,), dtype), t])


@eqx.filter_jit
def _eom_kernel(model, x, u):
    """``eom_and_forces`` as one jitted call, (xdot, regime flags): every vector-field call of
    a rollout (stages, ``solver.init``, the regime check of ``_assess``) reuses one trace of
    the model, and JAX caches the linearisation of that one jaxpr."""
    xdot, forces = eom_and_forces(model, x, u)
    return xdot, jnp.asarray(forces.regime, jnp.int32)


@eqx.filter_jit
def _eom_vjp_fwd(dyn, static, x, u):
    """xdot and its ``jax.vjp`` w.r.t. (model arrays, x, u)."""
    return jax.vjp(lambda d, x, u: _eom_kernel(eqx.combine(d, static), x, u)[0], dyn, x, u)


@eqx.filter_jit
def _eom_vjp_bwd(vjp, ct):
    return vjp(ct)


def _eom_vjp(model, x, u):
    """xdot of ``eom_and_forces`` behind a ``jax.custom_vjp`` (the same derivative).

    When the model's arrays are not differentiated (the usual case: gradients w.r.t. initial
    states, inputs, feedback gains), the forward rule is the value-and-Jacobian kernel
    ``eom_jacobian`` (one ``jacfwd`` trace of the model; the program trim and linearize use)
    with residuals A = d xdot/dx, B = d xdot/du, and the backward rule is ``ct A, ct B``. A
    rollout's gradient program then holds one copy of the model (its Jacobian) and small
    matrix products, and the loops around the vector field, which linearise their bodies until
    a fixed point, meet one ``custom_vjp`` call instead of the model each time. When the model's
    arrays are differentiated too, the rules are ``jax.vjp`` of the kernel. Forward mode
    (``jax.jvp``) does not apply to a ``custom_vjp``: under ``jax.jacfwd`` pass
    ``adjoint=diffrax.ForwardMode()``, which integrates with ``diffeqsolve``.
    """
    dyn, static = eqx.partition(model, eqx.is_array)

    @jax.custom_vjp
    def f(dyn, x, u):
        return _eom_kernel(eqx.combine(dyn, static), x, u)[0]

    def fwd(dyn, x, u):
        perturbed = any(p.perturbed for p in jax.tree.leaves(dyn))
        d = jax.tree.map(lambda p: p.value, dyn)
        if perturbed:
            y, vjp = _eom_vjp_fwd(d, static, x.value, u.value)
            return y, (vjp,)
        xdot, A, B, _ = eom_jacobian_jit(eqx.combine(d, static), x.value, u.value)
        return xdot, (A, B)

    def bwd(res, ct):
        if isinstance(ct, jax.custom_derivatives.SymbolicZero):
            ct = jnp.zeros(ct.shape, ct.dtype)
        if len(res) == 1:
            return _eom_vjp_bwd(res[0], ct)
        A, B = res
        return None, ct @ A, ct @ B

    f.defvjp(fwd, bwd, symbolic_zeros=True)
    return f(dyn, x, u)


def _scan_rollout(term, solver, model, x0, t_final, n_steps, stride, time_dtype):
    """Fixed-step rollout as ``lax.scan`` over the diffrax solver's ``step``.

    The same steps as ``diffeqsolve`` with ``ConstantStepSize`` (same step times, same solver
    state), saving the state at every ``stride``-th step end instead of interpolating there.
    ``jax.grad`` of a scan stores each step's residuals (with ``_eom_vjp``: the stage states
    and each stage's A, B), so the backward pass re-runs no forward step. (diffrax's
    ``RecursiveCheckpointAdjoint`` re-runs each step in its backward loop, and its checkpointed
    stage loop re-runs each stage once more.)

    Returns:
        (xs (n_steps // stride + 1, n_x), failed: any step reported a solver failure).
    """
    import diffrax  # lazy: `import jaxhsv` stays short for CLI calls that never simulate

    t = _step_times(t_final, n_steps, time_dtype)
    state0 = solver.init(term, t[0], t[1], x0, model)
    n_out = n_steps // stride

    def step(carry, tt):
        y, sstate, failed = carry
        y1, _, _, sstate, res = solver.step(term, tt[0], tt[1], y, model, sstate, False)
        return (y1, sstate, failed | (res != diffrax.RESULTS.successful)), None

    def block(carry, tts):
        if stride == 1:
            carry, _ = step(carry, tts[0])
        else:
            carry, _ = jax.lax.scan(step, carry, tts)
        return carry, carry[0]

    pairs = jnp.stack([t[:-1], t[1:]], axis=-1).reshape(n_out, stride, 2)
    (_, _, failed), ys = jax.lax.scan(block, (x0, state0, jnp.asarray(False)), pairs)
    return jnp.concatenate([x0[None], ys]), failed


def _assess(model, ts, xs, control, envelope, failed):
    """Regime flags, envelope checks and first-exit time over the saved points (NaN-safe)."""
    us = jax.vmap(control)(ts, xs)
    regimes = jax.vmap(lambda x, u: _eom_kernel(model, x, u)[1])(xs, us)
    finite = jnp.all(jnp.isfinite(xs), axis=-1)
    V, alpha, h = xs[:, 0], xs[:, 1], xs[:, 4]
    # NaN compares False, so a NaN state fails each "inside" test and is caught below as well.
    in_h = (h >= envelope.h_min) & (h <= envelope.h_max)
    in_V = (V >= envelope.V_min) & (V <= envelope.V_max)
    in_a = jnp.abs(alpha) <= envelope.alpha_max
    codes = (
        jnp.where((regimes & int(INVALID)) != 0, int(SimCode.INVALID_REGIME), 0)
        | jnp.where(finite, 0, int(SimCode.NONFINITE_STATE))
        | jnp.where(in_h | ~finite, 0, int(SimCode.ALTITUDE_ENVELOPE))
        | jnp.where(in_V | ~finite, 0, int(SimCode.VELOCITY_ENVELOPE))
        | jnp.where(in_a | ~finite, 0, int(SimCode.ALPHA_ENVELOPE))
    ).astype(jnp.int32)
    result = jnp.bitwise_or.reduce(codes) | jnp.where(failed, int(SimCode.SOLVER_FAILED), 0)
    result = result.astype(jnp.int32)
    bad = codes != 0
    t_exit = jnp.min(jnp.where(bad, ts, jnp.inf))
    return SimulationResult(
        ts=ts,
        xs=xs,
        us=us,
        regime=jnp.bitwise_or.reduce(regimes).astype(jnp.int32),
        result=result,
        t_exit=t_exit,
        solver_result=jnp.where(failed, 1, 0).astype(jnp.int32),
        state_names=state_names(model.n_modes),
    )


def step_input(t, *, t_on=1.0, amplitude=1.0 * DEG, channel=0, base=None):
    """Step on one input channel: base + amplitude * [t >= t_on] (channel 0 delta_e, 1 phi).

    Args:
        t: time [s].
        t_on: step time [s].
        amplitude: step size [rad for delta_e, - for phi].
        channel: 0 (delta_e) or 1 (phi).
        base: the input before the step, shape (2,) (default zeros).

    Returns:
        u(t), shape (2,). (ours: a convenience for the CLI and examples.)
    """
    base = jnp.zeros((2,)) if base is None else jnp.asarray(base)
    e = jnp.zeros_like(base).at[channel].set(1.0)
    return base + amplitude * e * (t >= t_on)


def doublet_input(t, *, t_on=1.0, width=1.0, amplitude=1.0 * DEG, channel=0, base=None):
    """Doublet on one input channel: +amplitude for ``width`` s from ``t_on``, then -amplitude
    for ``width`` s, then back to ``base`` (ours, units as ``step_input``)."""
    base = jnp.zeros((2,)) if base is None else jnp.asarray(base)
    e = jnp.zeros_like(base).at[channel].set(1.0)
    s = jnp.where((t >= t_on) & (t < t_on + width), 1.0, 0.0)
    s = s - jnp.where((t >= t_on + width) & (t < t_on + 2 * width), 1.0, 0.0)
    return base + amplitude * e * s

