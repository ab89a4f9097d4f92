"""Equations of motion (docs/contract.md §8) and differentiable rollouts (docs/contract.md
§10)."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv._contracts.results import Regime
from jaxhsv.analysis import trim
from jaxhsv.dynamics import (
    Envelope,
    SimCode,
    StateIndex,
    eom,
    simulate,
    state_names,
    step_input,
)
from jaxhsv.models.base import AbstractModel, Forces
from jaxhsv.models.parker import ParkerCOM


V0, H0 = 7702.0808, 85000.0


class NullModel(AbstractModel):
    """No aerodynamic/propulsive forces (ballistic flight) and free elastic modes: analytic."""

    n_modes = 3
    om: jax.Array = eqx.field(default_factory=lambda: np.array([20.0, 48.0, 95.0]))
    ze: jax.Array = eqx.field(default_factory=lambda: np.array([0.02, 0.02, 0.02]))
    nan_below: float = -1e30

    mass = property(lambda self: 300.0)
    Iyy = property(lambda self: 5e5)
    g = property(lambda self: 32.174)
    omega = property(lambda self: self.om)
    zeta = property(lambda self: self.ze)

    def speed_of_sound(self, h):
        return 1000.0 + 0 * h

    def forces(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi):
        z = jnp.zeros_like(V)
        bad = ~(h >= self.nan_below)  # NaN altitude is flagged too
        z = jnp.where(bad, jnp.nan, z)
        reg = jnp.where(bad, int(Regime.ATMOSPHERE_RANGE), 0).astype(jnp.int32)
        return Forces(L=z, D=z, T=z, M=z, N=jnp.zeros(3) + z, regime=reg)


def test_state_names_and_index():
    assert state_names(3) == ("V", "alpha", "Q", "theta", "h", "eta1", "eta1_dot", "eta2",
                              "eta2_dot", "eta3", "eta3_dot")
    ix = StateIndex(3)
    assert ix.n == 11 and ix.eta == (5, 7, 9) and ix.eta_dot == (6, 8, 10) and ix["h"] == 4
    assert state_names(0) == ("V", "alpha", "Q", "theta", "h")


def test_eom_analytic_ballistic_and_modal():
    m = NullModel()
    x = jnp.array([8000.0, 0.02, 0.1, 0.05, 85000.0, 0.1, 0.5, -0.01, 0.0, 0.002, 0.01])
    xd = np.asarray(eom(m, x, jnp.array([0.1, 0.3])))
    gam = 0.05 - 0.02
    np.testing.assert_allclose(xd[0], -32.174 * np.sin(gam), rtol=1e-14)
    np.testing.assert_allclose(xd[1], 0.1 + 32.174 / 8000 * np.cos(gam), rtol=1e-14)
    assert xd[2] == 0.0 and xd[3] == 0.1
    np.testing.assert_allclose(xd[4], 8000 * np.sin(gam), rtol=1e-14)
    om, ze = np.array([20.0, 48.0, 95.0]), 0.02
    eta, etad = np.array([0.1, -0.01, 0.002]), np.array([0.5, 0.0, 0.01])
    np.testing.assert_allclose(xd[5::2], etad)
    np.testing.assert_allclose(xd[6::2], -2 * ze * om * etad - om**2 * eta, rtol=1e-14)


def test_ballistic_energy_and_modal_solution():
    # With no forces, V^2/2 + g h is invariant and each eta_i is a free damped oscillator.
    m = NullModel()
    x0 = jnp.array([8000.0, 0.0, 0.0, 0.05, 85000.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    sol = simulate(m, x0, 2.0, dt=0.002, inputs=jnp.zeros(2), n_save=11,
                   envelope=Envelope(h_max=1e6))
    xs = np.asarray(sol.xs)
    E = 0.5 * xs[:, 0] ** 2 + 32.174 * xs[:, 4]
    np.testing.assert_allclose(E, E[0], rtol=1e-12)
    t = np.asarray(sol.ts)
    w, z = 20.0, 0.02
    wd = w * np.sqrt(1 - z**2)
    eta = 0.1 * np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t))
    np.testing.assert_allclose(xs[:, 5], eta, atol=1e-8)
    assert int(sol.result) == 0 and np.isinf(float(sol.t_exit))


@pytest.fixture(scope="module")
def parker_trim():
    m = ParkerCOM()
    return m, trim(m, velocity=V0, altitude=H0)


def test_rollout_from_trim_stays_at_trim_and_vmap_equals_loop(parker_trim):
    m, r = parker_trim
    run = lambda x0: simulate(m, x0, 3.0, inputs=r.u, dt=0.01, n_save=31)
    sol = run(r.x)
    dev = np.abs(np.asarray(sol.xs) - np.asarray(r.x)[None])
    # The short period is unstable (+1.69 rad/s), so round-off grows like exp(1.69 t): ~e^5.
    assert dev[:, 0].max() < 1e-6 and dev[:, 1].max() < 1e-10 and dev[:, 4].max() < 1e-5
    assert int(sol.result) == 0
    # vmap over initial conditions == one at a time
    dx = jnp.array([[0.0] * 5, [1.0, 1e-4, 0.0, 0.0, 10.0]])
    batched = jax.vmap(run)(r.x + dx)
    for k in range(2):
        np.testing.assert_allclose(batched.xs[k], run(r.x + dx[k]).xs, rtol=1e-12, atol=1e-12)
    assert batched.result.shape == (2,)


def test_envelope_exit_is_reported_with_time(parker_trim):
    m, r = parker_trim
    step = lambda t: step_input(t, t_on=0.5, amplitude=0.02, channel=0, base=r.u)
    env = Envelope(alpha_max=0.2)
    sol = simulate(m, r.x, 6.0, inputs=step, dt=0.01, envelope=env)
    assert int(sol.result) & int(SimCode.ALPHA_ENVELOPE)
    t_exit = float(sol.t_exit)
    alpha = np.asarray(sol.xs[:, 1])
    first = np.asarray(sol.ts)[np.argmax(np.abs(alpha) > 0.2)]
    assert 0.5 < t_exit < 6.0 and t_exit == pytest.approx(first)
    assert "angle of attack" in " ".join(sol.describe())


def test_invalid_regime_and_nan_state_reported():
    m = NullModel(nan_below=84990.0)
    x0 = jnp.array([8000.0, 0.0, 0.0, -0.01, 85000.0] + [0.0] * 6)  # descending
    sol = simulate(m, x0, 1.0, dt=0.01, inputs=jnp.zeros(2), n_save=101)
    code = int(sol.result)
    assert code & int(SimCode.INVALID_REGIME) and code & int(SimCode.NONFINITE_STATE)
    # h = 85000 - 80 t: crosses 84990 at t = 0.125 s
    assert float(sol.t_exit) == pytest.approx(0.13, abs=0.011)
    assert int(sol.regime) & int(Regime.ATMOSPHERE_RANGE)


def test_gradients_vs_finite_differences(parker_trim):
    # One reverse-mode compile: d cost / d(feedback gain, input amplitude, model mass).
    m0, r = parker_trim
    x_init = r.x.at[1].add(2e-3)

    def cost(theta):
        k, amp, mass = theta
        mdl = eqx.tree_at(lambda mm: mm.m, m0, mass)
        fb = lambda t, x: jnp.array([k * (x[1] - r.x[1]) + 2.0 * x[2], 0.0])
        op = lambda t: r.u + jnp.array([amp * jnp.sin(2.0 * t), 0.0])
        sol = simulate(mdl, x_init, 2.0, inputs=op, feedback=fb, dt=0.02, n_save=11)
        d = (sol.xs - r.x) / jnp.array([10.0, 0.01, 0.01, 0.01, 10.0])
        return jnp.sum(d**2)

    th = jnp.array([3.0, 0.01, 300.0])
    g = np.asarray(jax.jit(jax.grad(cost))(th))
    c = jax.jit(cost)
    for j, h in enumerate([1e-4, 1e-6, 1e-3]):
        e = jnp.zeros(3).at[j].set(h)
        fd = (float(c(th + e)) - float(c(th - e))) / (2 * h)
        assert g[j] == pytest.approx(fd, rel=1e-5), j


@pytest.mark.slow
def test_forward_mode_adjoint(parker_trim):
    m, r = parker_trim
    f = lambda a: simulate(m, r.x.at[1].add(a), 0.5, inputs=r.u, dt=0.05, n_save=2,
                           adjoint=diffrax.ForwardMode()).xs[-1, 2]
    d = float(jax.jacfwd(f)(0.0))
    fd = (float(f(1e-6)) - float(f(-1e-6))) / 2e-6
    assert d == pytest.approx(fd, rel=1e-5)


@pytest.mark.slow
def test_float32_rollout(parker_trim):
    m, r = parker_trim
    x32 = r.x.astype(jnp.float32)
    sol = simulate(m, x32, 0.5, inputs=r.u.astype(jnp.float32), dt=0.05)
    assert sol.xs.dtype == jnp.float32
    np.testing.assert_allclose(sol.xs[-1], r.x, rtol=1e-5, atol=1e-5)


@pytest.mark.slow
def test_input_on_time_grid(parker_trim):
    m, r = parker_trim
    tg = jnp.linspace(0.0, 1.0, 5)
    ug = jnp.tile(r.u, (5, 1))
    a = simulate(m, r.x, 1.0, inputs=ug, input_times=tg, dt=0.05, n_save=3)
    b = simulate(m, r.x, 1.0, inputs=r.u, dt=0.05, n_save=3)
    np.testing.assert_allclose(a.xs, b.xs, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="input_times"):
        simulate(m, r.x, 1.0, inputs=ug)


def test_bad_inputs(parker_trim):
    m, r = parker_trim
    with pytest.raises(ValueError, match="x0"):
        simulate(m, jnp.zeros(4), 1.0)
    with pytest.raises(ValueError, match="t_final"):
        simulate(m, r.x, -1.0)
    with pytest.raises(ValueError, match="x0"):
        simulate(m, r.x.at[0].set(jnp.nan), 1.0)


def test_rollout_gradient_vs_fd_and_explicit_adjoint(parker_trim):
    # The default rollout (model behind one jitted kernel) against an explicitly passed
    # RecursiveCheckpointAdjoint with another checkpoint count: same states, same gradient; and
    # the gradient w.r.t. an open-loop input and the initial state against central differences.
    m, r = parker_trim
    old = dict(adjoint=diffrax.RecursiveCheckpointAdjoint(checkpoints=100))

    def cost(th, **kw):
        de, da = th
        fb = lambda t, x: jnp.array([3.0 * (x[1] - r.x[1]) + 2.0 * x[2], 0.0])
        sol = simulate(m, r.x.at[1].add(da), 1.0, inputs=r.u + jnp.array([de, 0.0]),
                       feedback=fb, dt=0.01, n_save=11, **kw)
        d = (sol.xs - r.x) / jnp.array([10.0, 0.01, 0.01, 0.01, 10.0])
        return jnp.sum(d**2), sol

    th = jnp.array([1e-3, 2e-3])
    (c_new, s_new), g_new = jax.jit(jax.value_and_grad(cost, has_aux=True))(th)
    (c_old, s_old), g_old = jax.jit(jax.value_and_grad(lambda t: cost(t, **old),
                                                       has_aux=True))(th)
    np.testing.assert_allclose(s_new.xs, s_old.xs, rtol=1e-12, atol=0)
    np.testing.assert_allclose(s_new.us, s_old.us, rtol=1e-12, atol=1e-15)
    assert int(s_new.result) == int(s_old.result) == 0
    np.testing.assert_allclose(g_new, g_old, rtol=1e-10)
    c = jax.jit(lambda t: cost(t)[0])
    for j, h in enumerate([1e-6, 1e-6]):
        e = jnp.zeros(2).at[j].set(h)
        fd = (float(c(th + e)) - float(c(th - e))) / (2 * h)
        assert float(g_new[j]) == pytest.approx(fd, rel=1e-5), j



@pytest.mark.parametrize("solver", [diffrax.Heun(), diffrax.Bosh3()])
def test_scanned_runge_kutta_matches_diffeqsolve_for_other_tableaus(parker_trim, solver):
    """The default path's own Runge-Kutta scan and reverse pass for a tableau without
    first-same-as-last stages (Heun) and another first-same-as-last one (Bosh3): states and the
    gradient w.r.t. an input, the initial state and a closed-over feedback gain equal
    diffeqsolve's (an explicit adjoint) to rounding; vmap of the gradient equals the loop. A
    wrong stage weight, stage time or transposed tableau entry moves them by far more."""
    m, r = parker_trim

    def cost(th, **kw):
        de, da, k = th
        fb = lambda t, x: jnp.stack([k * (x[1] - r.x[1]), 0.0 * k])
        sol = simulate(m, r.x.at[1].add(da), 0.5, inputs=r.u + jnp.stack([de, 0.0]),
                       feedback=fb, dt=0.01, n_save=6, solver=solver, **kw)
        return jnp.sum(((sol.xs - r.x) / jnp.array([10.0, 0.01, 0.01, 0.01, 10.0])) ** 2)

    th = jnp.array([1e-3, 2e-3, 0.5])
    adj = dict(adjoint=diffrax.RecursiveCheckpointAdjoint(checkpoints=50))
    (c, g) = jax.jit(jax.value_and_grad(cost))(th)
    (c_ode, g_ode) = jax.jit(jax.value_and_grad(lambda t: cost(t, **adj)))(th)
    # (diffeqsolve's saved states are its interpolation at the step times: rounding apart; the
    # cost measures small deviations from the trim, which magnifies that rounding)
    assert float(c) == pytest.approx(float(c_ode), rel=1e-9)
    np.testing.assert_allclose(g, g_ode, rtol=1e-8)
    ths = jnp.stack([th, th * 1.5])
    gv = jax.jit(jax.vmap(jax.grad(cost)))(ths)
    np.testing.assert_allclose(gv, np.stack([g, jax.grad(cost)(ths[1])]), rtol=1e-12)


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32])
def test_fixed_step_rollout_takes_diffrax_steps(parker_trim, dtype):
    """The default fixed-step rollout (a lax.scan over the solver's own step) against
    diffrax.diffeqsolve on the same vector field with the states saved at its steps: the same
    step times and states (to rounding; bitwise on the machine it was written on). Saved
    points that do not fall on steps (n_save - 1 not dividing the step count) go through
    diffeqsolve's interpolation instead."""
    from jaxhsv.dynamics import eom

    m, r = parker_trim
    x0 = r.x.at[1].add(1e-3).astype(dtype)
    u = r.u.astype(dtype)
    got = simulate(m, x0, 0.5, inputs=u, dt=0.01)
    t = lambda v: jnp.asarray(v, dtype)  # noqa: E731  (simulate's times are in the state's dtype)
    ref = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, x, a: eom(m, x, u).astype(dtype)), diffrax.Tsit5(), t(0.0),
        t(0.5), t(0.5 / 50), x0, saveat=diffrax.SaveAt(t0=True, steps=True), max_steps=50,
        adjoint=diffrax.RecursiveCheckpointAdjoint(checkpoints=50))
    assert got.xs.dtype == dtype and got.xs.shape == (51, 5)
    tol = 1e-13 if dtype == jnp.float64 else 1e-5
    scale = np.max(np.abs(np.asarray(ref.ys, float)), axis=0)
    assert np.max(np.abs(np.asarray(got.xs, float) - np.asarray(ref.ys, float)) / scale) < tol
    between = simulate(m, x0, 0.5, inputs=u, dt=0.01, n_save=8)  # 50 steps, 7 intervals
    assert between.xs.shape == (8, 5) and int(between.result) == 0
    np.testing.assert_allclose(np.asarray(between.xs[-1], float), np.asarray(got.xs[-1], float),
                               rtol=1e-12 if dtype == jnp.float64 else 1e-5)
    short = simulate(m, x0, 0.5, inputs=u, dt=0.01, max_steps=10)  # a budget below 50 steps
    assert int(short.result) & int(SimCode.SOLVER_FAILED) and int(short.solver_result) == 1

def test_feedback_as_partial_reuses_the_rollout_program_and_lambdas_do_not(count_traces):
    """simulate's docstring: a callable is keyed by identity, so a new lambda per call compiles
    the rollout again; one function with its gains as array arguments (jax.tree_util.Partial)
    is traced once, and gives the lambda's numbers."""
    from jax.tree_util import Partial

    m = ParkerCOM()
    tr = trim(m, mach=8.0, altitude=85000.0)
    def fb(k, t, x):
        return jnp.stack([-k * (x[1] - tr.x[1]), 0.0 * k]) + tr.u

    with count_traces("_simulate_core") as traces:
        lam = [simulate(m, tr.x + 0.001, 0.2, feedback=lambda t, x, k=k: fb(k, t, x)).xs
               for k in (0.1, 0.2)]
        n_lambda = len(traces)
        par = [simulate(m, tr.x + 0.001, 0.2, feedback=Partial(fb, jnp.asarray(k))).xs
               for k in (0.1, 0.2)]
        n_partial = len(traces) - n_lambda
    assert n_lambda == 2 and n_partial == 1
    for a, b in zip(lam, par):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=0)
