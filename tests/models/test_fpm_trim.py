"""The physics-based model's trim at Table 7, in the fast suite.

Independent checks: the equations of motion evaluated at the returned point are in equilibrium
(a residual the solver did not report), the linearisation's A and B equal a central-difference
Jacobian, and d(trim)/d(parameter) by the implicit function theorem equals central
differences of re-solved trims.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import units
from jaxhsv.analysis import linearize, trim
from jaxhsv.dynamics import eom
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.vehicle import calibrated_vehicle


pytestmark = pytest.mark.xdist_group("fpm_trim")  # module fixtures built once (--dist loadgroup)


@pytest.fixture(scope="module")
def vehicle():
    return calibrated_vehicle()


@pytest.fixture(scope="module")
def model(fpm_model):
    return fpm_model  # the calibrated vehicle's model, shared (tests/conftest.py)


@pytest.fixture(scope="module")
def tr(table7_trim):
    return table7_trim  # its trim at Mach 8, 85,000 ft, shared (tests/conftest.py)


def test_trim_is_an_equilibrium(model, tr):
    xdot = np.asarray(eom(model, tr.x, tr.u))
    g = units.G0
    assert abs(xdot[0]) / g < 1e-12  # V_dot in g
    assert abs(xdot[1]) * float(tr.V) / g < 1e-12  # normal acceleration in g
    assert abs(xdot[2]) < 1e-12  # Q_dot [rad/s^2]
    np.testing.assert_array_equal(xdot[3:5], 0.0)  # theta_dot = Q = 0, h_dot at gamma = 0
    np.testing.assert_allclose(xdot[6::2], 0.0, atol=1e-10)  # eta_ddot
    assert int(tr.iterations) <= 20


def test_linearisation_matches_central_differences(model, tr):
    ss = linearize(model, tr, check=True)
    assert float(ss.fd_max_rel_diff) < 1e-4  # truncation-limited FD steps (eps^(1/3))
    np.testing.assert_allclose(np.asarray(tr.A), np.asarray(ss.A), rtol=1e-12, atol=0)


def test_trim_derivative_vs_resolved_trims(vehicle, model, tr):
    """d(alpha, delta_e, phi)/d(x_cg) through the implicit function theorem (jax.jacfwd through
    the traced solver) against central differences of two re-solved trims."""

    def unknowns(x_cg):
        veh = eqx.tree_at(lambda v: v.x_cg, vehicle, x_cg)
        r = trim(PhysicsModel(veh), mach=8.0, altitude=85000.0)
        return jnp.stack([r.alpha, r.delta_e, r.phi])

    x0 = vehicle.x_cg
    J = np.asarray(jax.jit(jax.jacfwd(unknowns))(x0))  # jitted, as README example 3 advises
    h = 1e-3  # ft
    fd = (np.asarray(unknowns(x0 + h)) - np.asarray(unknowns(x0 - h))) / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=1e-5)
    assert np.all(np.abs(J) > 0)  # the CG really moves the trim (a zero would pass trivially)


def test_force_balance_at_trim(model, tr):
    """Level flight from the forces themselves (not the solver's residual): thrust along the
    flight path equals the drag, lift plus the thrust's normal part carries the weight, and the
    moment about the CG vanishes (docs/contract.md §8 at gamma = Q = 0)."""
    f = model.forces(tr.V, tr.h, tr.alpha, 0.0, tr.eta, jnp.zeros(3), tr.delta_e, tr.phi)
    a = float(tr.alpha)
    W = float(model.mass) * units.G0
    T, D, L, M = (float(v) for v in (f.T, f.D, f.L, f.M))
    assert T * np.cos(a) - D == pytest.approx(0.0, abs=1e-9 * W)
    assert L + T * np.sin(a) == pytest.approx(W, rel=1e-12)
    assert M == pytest.approx(0.0, abs=1e-9 * W * 17.0)
    np.testing.assert_allclose(np.asarray(f.N), np.asarray(model.omega) ** 2 * np.asarray(tr.eta),
                               rtol=1e-9)


def test_readme_table_values(model, tr):
    """The numbers the README and the report quote for the default vehicle at Table 7, to
    tolerances that catch a sign flip or a 5 % change (they are this code's own results, pinned
    as a regression check; the physics is checked elsewhere)."""
    from jaxhsv.analysis import classify_modes, poles, transmission_zeros

    assert np.degrees(float(tr.alpha)) == pytest.approx(0.5758, rel=1e-3)  # calibrated to Table 7
    assert np.degrees(float(tr.delta_e)) == pytest.approx(7.9971, rel=1e-3)
    assert float(tr.phi) == pytest.approx(0.51914, rel=1e-3)
    ss = linearize(model, tr)
    modes = {m.name: m for m in classify_modes(ss)}
    sp = np.sort(np.real(np.asarray(modes["short_period"].eigenvalues)))
    np.testing.assert_allclose(sp, [-1.925, 1.848], rtol=1e-2)  # unstable short period
    z = transmission_zeros(ss, "delta_e", "V")
    rhp = z[np.real(z) > 0.5]
    assert len(rhp) == 1 and float(np.real(rhp[0])) == pytest.approx(2.84, rel=1e-2)
    for i, w in zip((1, 2, 3), (20.15, 47.79, 94.64)):
        m = modes[f"flex{i}"]
        assert m.frequency == pytest.approx(w, rel=1e-2)
        assert 0.015 < m.damping < 0.03
    assert np.all(np.real(poles(ss))[np.abs(np.imag(poles(ss))) > 10] < 0)  # flex pairs stable



def _rollout_cost(vehicle, tr, **kw):
    """A 30-step flexible-vehicle rollout cost of (elevator offset, initial alpha offset, initial
    first-mode rate offset, x_cg), the last through the model's precompute."""
    from jaxhsv.dynamics import simulate

    n_x = tr.x.shape[0]
    w = jnp.concatenate([jnp.array([10.0, 0.01, 0.01, 0.01, 10.0]), jnp.ones(n_x - 5)])

    def cost(th):
        de, da, deta, xcg = th
        v = eqx.tree_at(lambda t: t.x_cg, vehicle, xcg)
        x0 = tr.x.at[1].add(da).at[6].add(deta)  # alpha, eta_1 rate
        sol = simulate(PhysicsModel(v), x0, 0.3, inputs=tr.u + jnp.stack([de, 0.0 * de]),
                       dt=0.01, n_save=4, **kw)
        return jnp.sum(((sol.xs - tr.x) / w) ** 2)

    return cost, jnp.array([1e-3, 2e-4, 0.05, float(vehicle.x_cg)])


def test_rollout_gradient_vs_central_differences(vehicle, tr):
    """Reverse mode through a flexible-vehicle rollout (the default, scanned fixed-step path)
    against central differences of the same rollout (one program for both: value_and_grad)."""
    cost, th = _rollout_cost(vehicle, tr)
    vg = jax.jit(jax.value_and_grad(cost))
    g = vg(th)[1]
    for j, h in enumerate([1e-6, 1e-6, 1e-4, 1e-3]):
        e = jnp.zeros(4).at[j].set(h)
        fd = (float(vg(th + e)[0]) - float(vg(th - e)[0])) / (2 * h)
        assert float(g[j]) == pytest.approx(fd, rel=1e-5), (j, float(g[j]), fd)


@pytest.mark.slow
def test_rollout_gradient_through_diffeqsolve_equals_the_scan(vehicle, tr):
    """The same gradient through ``diffrax.diffeqsolve`` (an explicit adjoint selects it)."""
    import diffrax

    cost, th = _rollout_cost(vehicle, tr)
    g = jax.jit(jax.grad(cost))(th)
    adj = diffrax.RecursiveCheckpointAdjoint(checkpoints=30)
    cost_ode, _ = _rollout_cost(vehicle, tr, adjoint=adj)
    np.testing.assert_allclose(jax.jit(jax.grad(cost_ode))(th), g, rtol=1e-9)


def test_table1_eta_box_holds_the_envelope_trims(model, tr):
    # the table1() preset's eta box (docs/data.md section 1) holds the physics model's trim eta
    # at Table 7 and at the corners of the fit envelope (Mach 7.7-9, 80,000-90,000 ft; over a
    # 14 x 11 grid of it the extremes of every eta_i are at corners), with at least 3/4 of the
    # half-width to spare (79 % for eta3 with the calibrated vehicle); the
    # Table 1 numbers as printed (eta="paper") hold none of them
    from jaxhsv.data import table1

    box, printed = table1().ranges, table1(eta="paper").ranges
    trims = [tr] + [trim(model, mach=ma, altitude=h) for ma in (7.7, 9.0)
                    for h in (80000.0, 90000.0)]
    for r in trims:
        assert bool(r.converged)
        eta = np.asarray(r.eta)
        for i, e in enumerate(eta, 1):
            lo, hi = box[f"eta{i}"]
            assert lo + 0.5 * 0.75 * (hi - lo) <= e <= hi - 0.5 * 0.75 * (hi - lo), (i, e)
        assert any(not printed[f"eta{i}"][0] <= e <= printed[f"eta{i}"][1]
                   for i, e in enumerate(eta, 1))
