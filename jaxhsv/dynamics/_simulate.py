"""Differentiable, batchable rollouts of the nonlinear equations of motion (docs/contract.md §10).

Built on diffrax. Defaults are chosen so that ``jax.vmap`` and reverse-mode differentiation are
cheap and reproducible: a fixed-step explicit Runge-Kutta method (Tsit5 by default) with a fixed
step count, no adaptive step control (so every member of a vmapped batch takes the same steps).
With fixed steps and the saved points on steps (the default) the rollout is a ``lax.scan`` over
steps -- diffrax's numbers, without its checkpointed loop, so that ``jax.grad`` runs no step
twice: for an explicit Runge-Kutta solver (Tsit5 and the others with a Butcher tableau) the
scheme written out with a reverse pass of its own that linearises the model once per stage at
the stored stage input (`_rk_scan`), for any other solver a scan over the solver's own step
(`_step_scan`); otherwise (adaptive steps, saved points between steps, or an ``adjoint``
passed) ``diffrax.diffeqsolve``. For ``jax.jacfwd`` through a rollout pass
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

from .._contracts.results import INVALID
from .._contracts.validate import check_range, check_shape, is_concrete
from ..models.base import AbstractModel
from ..units import DEG
from ._eom import eom_and_forces, state_names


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
        xs: states at ``ts``, shape (n_save, n_x) (docs/contract.md §1 order and units).
        us: inputs applied at ``ts``, shape (n_save, 2) (delta_e [rad], phi [-]).
        regime: OR of the model's regime flags over the saved points (int32).
        result: ``SimCode`` bits (int32), 0 when the rollout stayed valid throughout.
        t_exit: first saved time at which a ``result`` bit was raised [s]; inf if never.
        solver_result: 0 when the solver reported success at every step, 1 otherwise (int32).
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
    """Roll the nonlinear model of docs/contract.md §8 forward in time.

    The applied input is ``u(t, x) = open_loop(t) + feedback(t, x)`` (either part optional).

    Args:
        model: any ``AbstractModel``.
        x0: initial state, shape (5 + 2 n_modes,) (docs/contract.md §1 order and units).
        t_final: duration [s] (> 0, a Python number: it fixes the step count).
        inputs: open-loop input: a constant (2,) array (delta_e [rad], phi [-]), an array
            (n_t, 2) on ``input_times`` (linearly interpolated), or a callable ``t -> u``.
            Default zero (then ``feedback`` must supply the whole input).
        feedback: optional state feedback ``(t, x) -> u`` added to the open-loop part, e.g.
            ``lambda t, x: -K @ (x - x_trim)``. A callable ``inputs`` or ``feedback`` is part
            of the compiled program's key, by identity: a new ``lambda`` on every call compiles
            the rollout again every call. Keep one function object, with its changing
            numbers (gains, amplitudes) passed as arrays through an ``equinox.Module`` or
            ``jax.tree_util.Partial``, to reuse the program.
        input_times: times [s] of an input array, shape (n_t,).
        dt: step [s] (fixed-step default 0.01 s; with ``adaptive`` the initial step).
        n_save: number of equally spaced saved points including t = 0 and ``t_final``
            (default: every step).
        solver: a diffrax solver (default ``diffrax.Tsit5()``; ``diffrax.Heun()`` or
            ``diffrax.Euler()`` are cheaper, less accurate).
        adjoint: diffrax adjoint. Default: with fixed steps and ``n_save - 1`` dividing the
            step count, no diffeqsolve at all (the scan of the module docstring: reverse mode
            stores each stage's input and recomputes its model evaluation); otherwise
            ``RecursiveCheckpointAdjoint`` with a checkpoint at every fixed step (diffrax's
            treeverse schedule when adaptive). Passing one selects ``diffeqsolve``; use
            ``diffrax.ForwardMode()`` under ``jax.jacfwd``.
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
        docs/contract.md §8, §10; diffrax (Kidger 2021) for the integrators and adjoints.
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
    if solver is None:
        solver = diffrax.Tsit5()
    if adjoint is None and not _on_step_grid(adaptive, n_steps, n_save, max_steps):
        # Fixed steps with saved points between steps: diffrax, checkpointing every step
        # (memory n_steps x state) so reverse mode recomputes one step at a time; adaptive:
        # diffrax's default treeverse schedule. (Otherwise adjoint=None selects the scan.)
        adjoint = diffrax.RecursiveCheckpointAdjoint(checkpoints=None if adaptive else n_steps)
    if max_steps is None:
        max_steps = n_steps if not adaptive else 16 * n_steps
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
        return _eom_xdot(args, x, control(t, x))

    ts = jnp.linspace(0.0, t_final, n_save, dtype=dtype)
    term = diffrax.ODETerm(vf)
    if adjoint is None:  # fixed steps, every saved point on a step (simulate)
        tableau = _explicit_tableau(solver)
        if tableau is not None:  # an explicit Runge-Kutta method: `_rk_scan`
            ys = _rk_scan(lambda t, x: _eom_kernel(model, x, control(t, x))[0], tableau, x0,
                          t_final, n_steps)
            every = n_steps // (n_save - 1)
            xs = jnp.concatenate([x0[None], ys[every - 1::every]])
            return _assess(model, ts, xs, control, envelope, jnp.zeros((), bool))
        xs, failed = _step_scan(term, solver, model, x0, t_final, n_steps, n_save)
        return _assess(model, ts, xs, control, envelope, failed)
    if adaptive:
        controller = diffrax.PIDController(rtol=rtol, atol=atol)
    else:
        controller = diffrax.ConstantStepSize()
    sol = diffrax.diffeqsolve(
        term,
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
    return _assess(model, ts, sol.ys, control, envelope, sol.result != diffrax.RESULTS.successful)


def _on_step_grid(adaptive, n_steps, n_save, max_steps=None):
    """True when a rollout runs as `_step_scan`: fixed steps, every saved time on a step and
    a step budget (if any) that covers them all (a smaller one is diffeqsolve's failure to
    report: ``SimCode.SOLVER_FAILED``)."""
    return ((not adaptive) and n_save >= 2 and n_steps % (n_save - 1) == 0
            and (max_steps is None or max_steps >= n_steps))


def _explicit_tableau(solver):
    """The Butcher tableau of an explicit diffrax Runge-Kutta solver that `_rk_scan` can take
    over (Tsit5, Dopri5, Dopri8, Bosh3, Heun, Midpoint, Ralston, with diffrax's own ``step``),
    else None."""
    import diffrax  # lazy: `import jaxhsv` stays short for CLI calls that never simulate

    tab = getattr(type(solver), "tableau", None)
    if (isinstance(solver, diffrax.AbstractERK) and type(tab) is diffrax.ButcherTableau
            and type(solver).step is diffrax.AbstractRungeKutta.step):
        return tab
    return None


def _closure_convert(fn, *args):
    """``fn`` as a function of ``(*args, *consts)`` and the traced values it closes over
    (``consts``: every tracer among them, of any dtype, so that nothing traced stays closed
    over when a custom derivative rule is traced later), like ``jax.closure_convert``, which
    keeps the integer ones closed over."""
    closed = jax.make_jaxpr(fn)(*args)
    is_tracer = [isinstance(c, jax.core.Tracer) for c in closed.consts]
    consts = [c for c, t in zip(closed.consts, is_tracer) if t]
    fixed = [c for c, t in zip(closed.consts, is_tracer) if not t]
    n_args = len(args)

    def converted(*args_consts):
        it_traced, it_fixed = iter(args_consts[n_args:]), iter(fixed)
        all_consts = [next(it_traced) if t else next(it_fixed) for t in is_tracer]
        return jax.core.eval_jaxpr(closed.jaxpr, all_consts, *args_consts[:n_args])[0]

    return converted, consts


def _rk_scan(field, tab, x0, t_final, n_steps):
    """A fixed-step explicit Runge-Kutta rollout with its own reverse mode.

    The forward pass is diffrax's scheme and arithmetic: a ``lax.scan`` over steps with
    diffrax's ``ConstantStepSize`` times, and in each step a loop over the stages (the stage
    value ``y0 + a_i . k`` as diffrax's ``tensordot`` against the zero-padded stage buffer,
    ``k_i = dt f_i``, the first stage reused from the previous step's last, the solution the
    last stage's value for a first-same-as-last tableau), so the states equal diffeqsolve's
    to rounding. It keeps each stage's input state.

    The reverse pass (`jax.custom_vjp`) runs the steps backwards and in each step the stages
    backwards: one ``jax.vjp`` of the vector field at the stored stage input, then the
    tableau's transpose into the stage and step cotangents. Reverse mode traces, lowers and
    compiles the model's linearisation and transpose once (one stage body), and evaluates the
    model once per stage in the backward pass. diffrax's stage loop, by contrast, is an
    equinox checkpointed loop that re-runs every stage under ``jax.vjp`` in Python and traces
    the model's linearisation anew for each pattern of perturbed stage inputs. Only the
    vector field's closed-over arrays that are perturbed get cotangents (``symbolic_zeros``).

    Args:
        field: the vector field ``(t, y) -> ydot`` (closing over the model and the inputs).
        tab: the ``diffrax.ButcherTableau`` (`_explicit_tableau`).

    Returns:
        the states after every step, shape (n_steps, n_x). (Explicit steps cannot fail.)
    """
    s = tab.num_stages
    dtype = x0.dtype
    a_np = np.zeros((s, s))
    for i, row in enumerate(tab.a_lower):
        a_np[i + 1, : i + 1] = row
    c_np = np.zeros(s)
    c_np[0] = 0.0 if tab.c1 is None else tab.c1
    c_np[1:] = tab.c
    fsal, ssal = bool(tab.fsal), bool(tab.ssal)
    hi = jax.lax.Precision.HIGHEST
    converted, consts = _closure_convert(field, jnp.zeros((), dtype), x0)
    # (arrays are made inside the rules: the bwd rule is traced after this function returns)
    steps = lambda: jnp.arange(1, n_steps + 1, dtype=jnp.int32)  # noqa: E731

    def times(k):
        # diffrax's ConstantStepSize times, as `_step_scan` computes them
        t_end, dt0 = jnp.asarray(t_final, dtype), jnp.asarray(t_final / n_steps, dtype)
        n = jnp.asarray(n_steps, jnp.int32)
        t1 = jnp.where(k == 1, dt0, t_end * (k.astype(dtype) / n.astype(dtype)))
        return jnp.where(k == n, t_end, t1)

    def stage_time(i, t0, t1, dt):
        c_i = jnp.asarray(c_np, dtype)[i]
        return jnp.where(c_i == 1, t1, t0 + c_i * dt)

    def forward(x0, cs, keep):
        def step(carry, k):
            y0, f0, t0 = carry
            t1 = times(k)
            dt = t1 - t0
            first = k == 1
            ks = jnp.zeros((s,) + y0.shape, dtype)
            if fsal:  # stage 0 is the previous step's last, except on the first step
                ks = ks.at[0].set(dt * jnp.where(first, 0, f0))
            lo = jnp.where(first, 0, 1) if fsal else 0

            def stage(i, val):
                ks, _, _, yst = val
                yi = y0 + jnp.tensordot(jnp.asarray(a_np, dtype)[i], ks, axes=1, precision=hi)
                fi = converted(stage_time(i, t0, t1, dt), yi, *cs)
                return ks.at[i].set(dt * fi), yi, fi, (yst.at[i].set(yi) if keep else yst)

            yst = jnp.zeros((s,) + y0.shape, dtype) if keep else None
            ks, yi, fi, yst = jax.lax.fori_loop(lo, s, stage, (ks, y0, f0, yst))
            y1 = yi if ssal else y0 + jnp.tensordot(jnp.asarray(tab.b_sol, dtype), ks, axes=1,
                                                    precision=hi)
            return (y1, fi if fsal else f0, t1), (y1, yst)

        init = (x0, jnp.zeros_like(x0), jnp.zeros((), dtype))
        _, (ys, ysts) = jax.lax.scan(step, init, steps())
        return ys, ysts

    pattern = []

    @jax.custom_vjp
    def rollout(x0, cs):
        return forward(x0, cs, False)[0]

    def rollout_fwd(x0, cs):
        x0 = x0.value
        perturbed = tuple(c.perturbed for c in cs)
        cs = tuple(c.value for c in cs)
        ys, ysts = forward(x0, cs, True)
        pattern.append(perturbed)  # static: the bwd rule is traced after this fwd rule
        return ys, (ysts, cs)

    def rollout_bwd(res, ys_bar):
        ysts, cs = res
        perturbed = pattern[-1]
        if type(ys_bar) is jax.custom_derivatives.SymbolicZero:
            ys_bar = jnp.zeros(ys_bar.shape, ys_bar.dtype)
        idx = [j for j, p in enumerate(perturbed) if p]

        def with_perturbed(pcs):
            full = list(cs)
            for j, v in zip(idx, pcs):
                full[j] = v
            return full

        a = jnp.asarray(a_np, dtype)
        zero_y = jnp.zeros(ysts.shape[2:], dtype)

        def step(carry, xs):
            y_bar, f_bar, c_bar = carry
            k, yst, y1_bar = xs
            t1 = times(k)
            t0 = jnp.where(k == 1, jnp.zeros((), dtype), times(k - 1))
            dt = t1 - t0
            y1_bar = y_bar + y1_bar
            if ssal:
                k_bar, y0_bar = jnp.zeros((s,) + zero_y.shape, dtype), zero_y
            else:
                k_bar = jnp.asarray(tab.b_sol, dtype)[:, None] * y1_bar[None, :]
                y0_bar = y1_bar
            n_loop = jnp.where(k == 1, s, s - 1) if fsal else s

            def stage(j, val):
                k_bar, y0_bar, c_bar = val
                i = s - 1 - j
                fi_bar = dt * k_bar[i]
                if fsal:
                    fi_bar = fi_bar + jnp.where(i == s - 1, f_bar, 0)
                ti = stage_time(i, t0, t1, dt)
                pcs = [cs[j] for j in idx]
                _, vjp = jax.vjp(lambda y, p: converted(ti, y, *with_perturbed(p)), yst[i], pcs)
                yi_bar, p_bar = vjp(fi_bar)
                if ssal:
                    yi_bar = yi_bar + jnp.where(i == s - 1, y1_bar, 0)
                k_bar = k_bar + a[i][:, None] * yi_bar[None, :]
                c_bar = [cb + pb for cb, pb in zip(c_bar, p_bar)]
                return k_bar, y0_bar + yi_bar, c_bar

            k_bar, y0_bar, c_bar = jax.lax.fori_loop(0, n_loop, stage, (k_bar, y0_bar, c_bar))
            f_bar = dt * k_bar[0] if fsal else f_bar
            return (y0_bar, f_bar, c_bar), None

        init = (zero_y, zero_y, [jnp.zeros_like(cs[j]) for j in idx])
        (x0_bar, _, c_bar), _ = jax.lax.scan(step, init, (steps(), ysts, ys_bar), reverse=True)
        cs_bar = [None] * len(cs)
        for j, v in zip(idx, c_bar):
            cs_bar[j] = v
        return x0_bar, tuple(cs_bar)

    rollout.defvjp(rollout_fwd, rollout_bwd, symbolic_zeros=True)
    return rollout(x0, tuple(consts))


def _step_scan(term, solver, model, x0, t_final, n_steps, n_save):
    """A fixed-step rollout as a ``lax.scan`` over the diffrax solver's own step (so the
    numbers are diffrax's, the same tableau and step times), saving the state after every
    ``n_steps / (n_save - 1)``-th step.

    Why not ``diffeqsolve``: its checkpointed loop makes reverse mode run each step forward
    again before differentiating it. Under the scan, reverse mode keeps each step's stage
    carries (diffrax's stage loop stores them) and runs no step twice, so a rollout's gradient
    runs and compiles faster (``benchmarks/bench_compile.py`` times both; docs/performance.md).
    Forward mode
    (``jax.jacfwd``) still needs ``adjoint=diffrax.ForwardMode()``, which selects diffeqsolve:
    the default Tsit5's stage loop is a custom-VJP loop, which JAX cannot differentiate in
    forward mode (``Tsit5(scan_kind="bounded")`` can be, at ~8 % on the gradient).

    Returns:
        (states at the saved times (n_save, n_x), True if any step reported a failure).
    """
    import diffrax  # lazy: `import jaxhsv` stays short for CLI calls that never simulate

    tdt = x0.dtype  # diffeqsolve's time dtype here: that of the saved times (= the state's)
    t_end, dt0 = jnp.asarray(t_final, tdt), jnp.asarray(t_final / n_steps, tdt)
    n = jnp.asarray(n_steps, jnp.int32)

    def step(carry, k):
        # diffrax's ConstantStepSize times, written as it computes them (so that XLA rounds
        # them alike): t_1 = t0 + dt0, t_k = t1 (k / n), the last one exactly t1
        y, st, failed, t0 = carry
        t1 = jnp.where(k == 1, dt0, t_end * (k.astype(tdt) / n.astype(tdt)))
        t1 = jnp.where(k == n, t_end, t1)
        y, _, _, st, res = solver.step(term, t0, t1, y, model, st, False)
        return (y, st, failed | (res != diffrax.RESULTS.successful), t1), y

    state = solver.init(term, jnp.zeros((), tdt), dt0, x0, model)
    init = (x0, state, jnp.zeros((), bool), jnp.zeros((), tdt))
    (_, _, failed, _), ys = jax.lax.scan(step, init, jnp.arange(1, n_steps + 1, dtype=jnp.int32))
    every = n_steps // (n_save - 1)
    return jnp.concatenate([x0[None], ys[every - 1::every]]), failed


@eqx.filter_jit
def _eom_kernel(model, x, u):
    """``eom_and_forces`` as one jitted call, (xdot, regime flags): every vector-field call of a
    rollout (each stage, ``solver.init``, the regime check of ``_assess``, and the forward and
    backward loops of ``jax.grad``) reuses one trace of the model, and JAX caches the
    linearisation of that one jaxpr (so the gradient traces the model fewer times)."""
    xdot, forces = eom_and_forces(model, x, u)
    return xdot, jnp.asarray(forces.regime, jnp.int32)


# The rollout's vector field. Reverse mode recomputes each stage's model evaluation from its
# inputs instead of storing its linearisation (~790 residual arrays a stage), and JAX traces
# the model's linearisation fewer times. `prevent_cse=False`
# (JAX's advice for a checkpoint inside a loop, which this always is: diffrax's stage loop)
# lets XLA merge the recomputation with the forward evaluation in the backward pass: diffrax's
# stage loop is an equinox checkpointed loop that runs each stage again under `jax.vjp` there,
# and with the default `prevent_cse=True` the checkpoint's optimisation barrier made that
# `vjp` evaluate the model twice and kept XLA from fusing the model with the stage arithmetic.
# Both the gradient and the forward rollout run faster for it (benchmarks/bench_compile.py
# programs; docs/performance.md).
_eom_xdot = eqx.filter_checkpoint(lambda model, x, u: _eom_kernel(model, x, u)[0],
                                  prevent_cse=False)


def _assess(model, ts, xs, control, envelope, failed):
    """Regime flags, envelope checks and first-exit time over the saved points (NaN-safe);
    ``failed``: the solver reported a failure."""
    us = jax.vmap(control)(ts, xs)
    # The flags are integers: no derivative flows through them, and stopping the gradient
    # keeps reverse mode from tracing a linearisation of the model for them.
    nograd = lambda v: jax.lax.stop_gradient(v) if eqx.is_inexact_array(v) else v  # noqa: E731
    m_ng = jax.tree_util.tree_map(nograd, model)
    regimes = jax.vmap(lambda x, u: _eom_kernel(m_ng, x, u)[1])(nograd(xs), nograd(us))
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

