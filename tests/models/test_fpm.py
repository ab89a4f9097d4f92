"""The physics-based model: reductions, hand checks, virtual work, trends, gradients,
vmap, dtypes and bad inputs. Few compilations: one jitted function per option set, module-scoped.
"""

import math
import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import units
from jaxhsv._compile.ad import jacfwd_columns
from jaxhsv._contracts.results import INVALID, Regime
from jaxhsv.aero import chavez_schmidt_integrals, chavez_schmidt_pressure
from jaxhsv.atmosphere import us76
from jaxhsv.models.fpm import SURFACE_NAMES, PhysicsModel, physics_forces
from jaxhsv.vehicle import geometry, literature_vehicle, with_options


D = units.DEG
H = 85000.0
A85 = 980.95  # ft/s, docs/contract.md §2 check value at 85,000 ft
V8 = 8.0 * 980.9495  # Mach 8 (a from our us76 at 85 kft rounds to 980.95)
TRIM = dict(alpha=0.5758 * D, delta_e=7.9968 * D, phi=0.51914)  # paper Table 7
ETA7 = np.array([-0.15266, -0.013716, -0.0019934])  # paper Table 7


def pack(V=V8, h=H, alpha=TRIM["alpha"], Q=0.0, eta=(0, 0, 0), eta_dot=(0, 0, 0),
         delta_e=TRIM["delta_e"], phi=TRIM["phi"]):
    return np.concatenate([[V, h, alpha, Q], np.asarray(eta, float), np.asarray(eta_dot, float),
                           [delta_e, phi]])


def unpack(x):
    return (x[0], x[1], x[2], x[3], x[4:7], x[7:10], x[10], x[11])


def _outputs(f):
    return jnp.concatenate([jnp.stack([f.L, f.D, f.T, f.M]), f.N])


@pytest.fixture(scope="module")
def veh():
    return literature_vehicle()


@pytest.fixture(scope="module")
def model(veh):
    return PhysicsModel(veh)


@pytest.fixture(scope="module")
def rigid_model(veh):
    return PhysicsModel(with_options(veh, viscous=False, unsteady=False))


@pytest.fixture(scope="module")
def batched():
    """jit(vmap) of the model over points (batch size fixed to 6 to compile once per model)."""
    return jax.jit(jax.vmap(lambda m, x: m.forces(*unpack(x)), in_axes=(None, 0)))


@pytest.fixture(scope="module")
def single():
    return jax.jit(lambda m, x: m.forces(*unpack(x)))


def six(x):
    """Pad one point to the fixed batch of 6 (one compilation of ``batched`` per model)."""
    return jnp.asarray(np.stack([x] * 6))


def first(f):
    return jax.tree_util.tree_map(lambda a: a[0], f)


def test_reduces_to_rigid_steady_inviscid(model, rigid_model, batched):
    """eta = eta_dot = 0 and viscosity off: the full model IS the rigid steady inviscid one.
    The unsteady parts vanish exactly at eta_dot = 0 and the viscous switch removes exactly the
    viscous parts (both models compiled separately, so agreement is to round-off)."""
    xs = jnp.asarray(np.stack([pack(alpha=a, delta_e=d) for a, d in
                               [(0.01, 0.1), (-0.05, 0.0), (0.07, -0.15), (0.0, 0.05),
                                (0.03, 0.12), (-0.02, -0.1)]]))
    fr = batched(rigid_model, xs)
    fa = batched(model, xs)
    assert np.all(np.asarray(fa.breakdown.unsteady.Fx) == 0)
    assert np.all(np.asarray(fa.breakdown.unsteady.M) == 0)
    for c in ("Fx", "Fz", "M"):
        np.testing.assert_allclose(np.asarray(getattr(fa.breakdown.rigid, c)),
                                   np.asarray(getattr(fr.breakdown.rigid, c)), rtol=1e-12,
                                   atol=1e-9)
    Fx = np.asarray(fa.breakdown.Fx) - np.asarray(fa.breakdown.viscous.Fx).sum(-1)
    Fz = np.asarray(fa.breakdown.Fz) - np.asarray(fa.breakdown.viscous.Fz).sum(-1)
    a = np.asarray(xs[:, 2])
    np.testing.assert_allclose(Fx * np.sin(a) - Fz * np.cos(a), np.asarray(fr.L), rtol=1e-12)
    np.testing.assert_allclose(-Fx * np.cos(a) - Fz * np.sin(a), np.asarray(fr.D), rtol=1e-10,
                               atol=1e-8)
    np.testing.assert_allclose(np.asarray(fa.T), np.asarray(fr.T), rtol=1e-13)
    assert np.all(np.asarray(fr.breakdown.viscous.Fx) == 0)
    # the totals are the sum of the per-surface rigid parts
    np.testing.assert_allclose(np.asarray(fr.breakdown.rigid.Fx).sum(-1),
                               np.asarray(fr.breakdown.Fx), rtol=1e-13)


def test_single_surface_is_shock_pressure_times_length(rigid_model, batched, veh):
    """Lower forebody at turning tau_1L + alpha: force = (p_2 - p_inf) * length along -n, with
    p_2/p_inf from pygasflow's oblique-shock solver (independent oracle)."""
    from pygasflow.solvers import shockwave_solver

    alpha = TRIM["alpha"]
    f = first(batched(rigid_model, six(pack(alpha=alpha))))
    atm = us76(H)
    M = V8 / float(atm.a)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = shockwave_solver("mu", M, "theta", (6.2 * D + alpha) / D, to_dict=True)
    dp = float(atm.p) * (float(r["pr"]) - 1.0)
    lf = 47.0 / math.cos(6.2 * D)
    n = np.array([math.sin(6.2 * D), math.cos(6.2 * D)])
    fb = f.breakdown.rigid.forebody
    np.testing.assert_allclose(float(fb.Fx), -dp * lf * n[0], rtol=1e-9)
    np.testing.assert_allclose(float(fb.Fz), -dp * lf * n[1], rtol=1e-9)
    # moment about the CG at the panel centroid (23.5 ft aft, L_f tan(tau)/2 down)
    x = float(veh.x_cg) - 23.5
    z = 0.5 * 47 * math.tan(6.2 * D) - float(veh.z_cg)
    np.testing.assert_allclose(float(fb.M),
                               z * (-dp * lf * n[0]) - x * (-dp * lf * n[1]), rtol=1e-9)


def test_aftbody_closed_form_vs_quadrature():
    from scipy.integrate import quad

    for p_e, p_inf in ((2874.8, 46.35), (46.0, 46.35), (20.0, 46.35), (46.35, 46.35)):
        I0, I1 = chavez_schmidt_integrals(jnp.asarray(p_e), jnp.asarray(p_inf), 33.0)
        q0 = quad(lambda s: float(chavez_schmidt_pressure(s, p_e, p_inf, 33.0)) - p_inf, 0, 33,  # noqa: B023
                  epsabs=1e-12, epsrel=1e-13)[0]
        q1 = quad(lambda s: s * (float(chavez_schmidt_pressure(s, p_e, p_inf, 33.0)) - p_inf),  # noqa: B023
                  0, 33, epsabs=1e-12, epsrel=1e-13)[0]
        np.testing.assert_allclose(float(I0), q0, rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(float(I1), q1, rtol=1e-9, atol=1e-7)
    # grad-safe through r = 1
    g = jax.grad(lambda pe: chavez_schmidt_integrals(pe, 46.35, 33.0)[1])(jnp.asarray(46.35))
    assert np.isfinite(float(g))
    fd = (float(chavez_schmidt_integrals(46.36, 46.35, 33.0)[1])
          - float(chavez_schmidt_integrals(46.34, 46.35, 33.0)[1])) / 0.02
    assert float(g) == pytest.approx(fd, rel=1e-6)


def chebyshev_sum(u, coeffs):
    """sum_m coeffs[m] T_m(u) by the three-term recurrence (the reference for the table's power
    series; u in [-1, 1])."""
    t0, t1 = np.ones_like(u)[..., None], u[..., None]
    out = coeffs[0] + coeffs[1] * t1
    for m in range(2, coeffs.shape[0]):
        t0, t1 = t1, 2.0 * u[..., None] * t1 - t0
        out = out + coeffs[m] * t1
    return out


@pytest.mark.parametrize("beam", ["literature", "calibrated", "calibrated_mass", "calibrated_ei"])
def test_aftbody_mode_table_equals_the_beams_modes(veh, beam):
    """The per-point aftbody mode table (a power series in u evaluated by Horner's rule,
    converted from a Chebyshev fit) against the beam's own modes, for the literature and the
    calibrated beams and the calibrated one with its mass and EI shapes 1.5x (mode shapes that
    need all 32 terms: 24 give 4e-11), and against its own Chebyshev series."""
    from jaxhsv.structure import modes as beam_modes
    from jaxhsv.vehicle import calibrated_vehicle

    cal = calibrated_vehicle()
    v = {"literature": veh, "calibrated": cal,
         "calibrated_mass": eqx.tree_at(lambda m: m.beam.mass_shape, cal,
                                        cal.beam.mass_shape * 1.5),
         "calibrated_ei": eqx.tree_at(lambda m: m.beam.ei_shape, cal,
                                      cal.beam.ei_shape * 1.5)}[beam]
    m = PhysicsModel(v)
    tab = m.surfaces.aft.table
    md = beam_modes(v.structure, 3)
    xi = jnp.linspace(float(tab.a), float(tab.b), 501)
    phi, dphi = tab(xi)
    for got, ref in ((phi, md.phi(xi)), (dphi, md.dphi(xi))):
        ref = np.asarray(ref)
        err = np.max(np.abs(np.asarray(got) - ref), axis=0) / np.max(np.abs(ref), axis=0)
        assert np.all(err < 1e-12), err
    u = 2.0 * (xi - tab.a) / (tab.b - tab.a) - 1.0
    np.testing.assert_allclose(np.asarray(jnp.concatenate([phi, dphi], -1)),
                               chebyshev_sum(np.asarray(u), np.asarray(tab.cheb)), rtol=0,
                               atol=1e-14 * float(jnp.max(jnp.abs(tab.cheb))))



def test_aftbody_mode_table_derivatives_are_the_polynomials():
    """The stored table's custom JVP (the slope polynomial for u, the same polynomial of the
    tangent coefficients for the coefficients) against JAX's own derivatives of Horner's rule:
    gradients and second derivatives in u and in the coefficients, under jit and vmap, with u
    inside and outside [-1, 1] (clipped: zero slope there)."""
    from jaxhsv.models._surfaces import _stored_poly, horner

    rng = np.random.default_rng(3)
    c = jnp.asarray(rng.normal(size=(32, 6)) / (1.0 + np.arange(32))[:, None] ** 2)
    u = jnp.concatenate([jnp.linspace(-0.999, 0.999, 15), jnp.asarray([-1.3, 1.2])])
    w = jnp.asarray(rng.normal(size=(17, 6)))
    ours = lambda c, u: jnp.sum(w * jnp.sin(_stored_poly(c, u)))  # noqa: E731
    ref = lambda c, u: jnp.sum(w * jnp.sin(horner(u, c)))  # noqa: E731
    for arg in (0, 1):
        for d in (jax.grad, lambda f, a: jax.jacfwd(jax.grad(f, a), a)):
            got, want = jax.jit(d(ours, arg))(c, u), d(ref, arg)(c, u)
            np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=0,
                                       atol=1e-13 * float(jnp.max(jnp.abs(want))))
    np.testing.assert_array_equal(np.asarray(jax.vmap(lambda v: _stored_poly(c, v))(u[:, None])),
                                  np.asarray(jax.vmap(lambda v: horner(v, c))(u[:, None])))
    np.testing.assert_array_equal(np.asarray(jax.grad(ours, 1)(c, u))[-2:], 0.0)

def _dense_virtual_work(veh, modes, f, n=20001):
    """Independent N_i: composite trapezoid on a dense uniform grid of every surface's load."""
    g = geometry(veh)
    p_inf = float(f.breakdown.freestream.p_inf)
    p_s = np.asarray(f.breakdown.p_surface)
    zcg = float(veh.z_cg)
    N = np.zeros(3)
    for k in ("upper", "forebody", "nacelle", "aftbody"):
        sf = g.surfaces[k]
        a, b = np.asarray(sf["start"]), np.asarray(sf["end"])
        t = np.linspace(0, 1, n)
        pts = a[None] + t[:, None] * (b - a)[None]
        ell = float(sf["length"])
        eps = float(f.breakdown.dtau2 if k == "aftbody" else
                    (0.0 if k == "nacelle" else f.breakdown.dtau1))
        n0 = np.asarray(sf["normal"])
        nrm = np.array([n0[0] * np.cos(eps) + n0[1] * np.sin(eps),
                        -n0[0] * np.sin(eps) + n0[1] * np.cos(eps)])
        if k == "aftbody":
            s = pts[:, 0] - a[0]
            p = np.asarray(chavez_schmidt_pressure(s, p_s[3], p_inf, float(veh.L_a)))
        else:
            p = np.full(n, p_s[SURFACE_NAMES.index(k)])
        fx = -(p - p_inf) * nrm[0]
        fz = -(p - p_inf) * nrm[1]
        phi = np.asarray(modes.phi(jnp.asarray(pts[:, 0])))
        dphi = np.asarray(modes.dphi(jnp.asarray(pts[:, 0])))
        d = pts[:, 1] - zcg
        integrand = fz[:, None] * phi + (fx * d)[:, None] * dphi
        N += np.trapezoid(integrand, dx=ell / (n - 1), axis=0)
    # elevator: resultant at the hinge
    el = f.breakdown.rigid.elevator
    Fe = np.array([float(el.Fx), float(el.Fz)])
    xh = jnp.asarray([float(veh.x_hinge)])
    N += Fe[1] * np.asarray(modes.phi(xh))[0] + Fe[0] * (float(veh.z_hinge) - zcg) * np.asarray(
        modes.dphi(xh))[0]
    return N


def test_generalised_forces_are_virtual_work(rigid_model, batched, veh):
    f = first(batched(rigid_model, six(pack(eta=ETA7))))
    N_ref = _dense_virtual_work(veh, rigid_model.modes, f)
    np.testing.assert_allclose(np.asarray(f.N), N_ref, rtol=2e-6,
                               atol=2e-6 * np.max(np.abs(N_ref)))


def test_thrust_is_the_engine_at_the_deflected_ramp(model, batched):
    """Paper Figure 6 is thrust vs dtau1. Test the composition, not a chosen window of the
    trend: the model's thrust equals the scramjet evaluated on its own at the deflected forebody
    (turning tau_1L + alpha + dtau1, ramp tau_1L + dtau1) for dtau1 over -3..3 deg. The trend
    itself is reported by the report's Figure 6 (figure6_summary), not asserted here."""
    from jaxhsv.atmosphere import us76
    from jaxhsv.propulsion import scramjet_engine

    veh = model.vehicle
    Phi1 = np.asarray(model.modes.Phi1)
    dts = np.linspace(-3.0, 3.0, 7) * D
    xs = np.stack([pack(eta=dt * Phi1 / (Phi1 @ Phi1)) for dt in dts])
    f = batched(model, jnp.asarray(xs))
    np.testing.assert_allclose(np.asarray(f.breakdown.dtau1), dts, rtol=1e-10, atol=1e-15)
    for x, dt, T in zip(xs, dts, np.asarray(f.T)):
        atm = us76(float(x[1]))
        M = float(x[0]) / float(atm.a)
        e = scramjet_engine(M, atm.p, atm.T, veh.tau_1L + x[2] + dt, x[11], L_f=veh.L_f,
                            tau_1L=veh.tau_1L + dt, h_i=veh.h_i, A_d=veh.A_d, A_n=veh.A_n,
                            eta_c=veh.eta_c, f_st=veh.f_st, H_f=veh.H_f)
        np.testing.assert_allclose(T, float(e.thrust), rtol=1e-12)
    assert np.ptp(np.asarray(f.T)) > 1.0  # the deflection really changes the thrust


def test_viscous_large_flexible_small(model, rigid_model, batched, veh):
    """Paper Figures 4-5 trends: viscous drag is a large part of the drag; the unsteady flexible
    contribution to lift is small."""
    xs = np.stack([pack(alpha=a, eta_dot=(4.0, 0.4, 0.04)) for a in
                   np.linspace(-2, 4, 6) * D])
    f_all = batched(model, jnp.asarray(xs))
    f_inv = batched(rigid_model, jnp.asarray(xs))
    D_all, D_inv = np.asarray(f_all.D), np.asarray(f_inv.D)
    D_vis = -np.asarray(f_all.breakdown.viscous.Fx).sum(-1) * np.cos(xs[:, 2])
    assert np.all(D_vis > 0.2 * D_all)
    assert np.all(D_all > D_inv)
    L_uns = np.asarray(f_all.breakdown.unsteady.Fz).sum(-1)
    assert np.all(np.abs(L_uns) < 0.05 * np.abs(np.asarray(f_all.L)))
    assert np.all(np.abs(L_uns) > 0)


def test_vmap_equals_loop(model, batched, single):
    rng = np.random.default_rng(1)
    xs = np.stack([pack(V=rng.uniform(7500, 11000), h=rng.uniform(80e3, 95e3),
                        alpha=rng.uniform(-5, 5) * D, eta=rng.uniform(-1, 1, 3) * [0.3, .03, .003],
                        eta_dot=rng.uniform(-1, 1, 3) * [3, .3, .03],
                        delta_e=rng.uniform(-10, 10) * D, phi=rng.uniform(0.05, 0.6))
                   for _ in range(6)])
    fb = batched(model, jnp.asarray(xs))
    for i in range(6):
        fi = single(model, jnp.asarray(xs[i]))
        np.testing.assert_allclose(np.asarray(_outputs(fi)),
                                   np.asarray(_outputs(jax.tree_util.tree_map(lambda a: a[i],  # noqa: B023
                                                                             fb))),
                                   rtol=1e-12, atol=1e-9)
        assert int(fi.regime) == int(fb.regime[i])


def test_nan_and_regime_inside_vmap(model, batched):
    xs = np.stack([
        pack(),                                   # ok
        pack(V=np.nan),                           # non-finite input
        pack(phi=3.0),                            # thermal choking
        pack(alpha=0.5, delta_e=0.5),             # elevator turning 57 deg: detached shock
        pack(V=12000.0),                          # valid but outside Table 1 (warning only)
        pack(eta_dot=(1e5, 0, 0)),                # linear piston gives negative pressure
    ])
    f = batched(model, jnp.asarray(xs))
    reg = np.asarray(f.regime)
    L = np.asarray(f.L)
    assert reg[0] == 0 and np.isfinite(L[0])
    assert reg[1] & Regime.NONFINITE_INPUT and np.isnan(L[1])
    assert reg[2] & Regime.THERMAL_CHOKING and np.isnan(L[2]) and np.isnan(f.T[2])
    assert reg[3] & Regime.DETACHED_SHOCK and np.all(np.isnan(np.asarray(f.N[3])))
    assert reg[4] == Regime.OUT_OF_TABLE1_RANGE and np.isfinite(L[4])
    assert reg[5] & Regime.NEGATIVE_PRESSURE and np.isfinite(L[5])
    assert not reg[5] & int(INVALID)


@pytest.mark.parametrize("kw,match", [
    (dict(V=float("nan")), "V"),
    (dict(V=500.0), "Mach"),
    (dict(h=300000.0), "h="),
    (dict(phi=0.0), "phi"),
    (dict(eta=np.zeros(2)), "eta"),
    (dict(alpha=1.0), "alpha"),
])
def test_bad_concrete_inputs_raise(veh, kw, match):
    args = dict(V=V8, h=H, alpha=0.01, Q=0.0, eta=np.zeros(3), eta_dot=np.zeros(3),
                delta_e=0.1, phi=0.5)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        physics_forces(veh, **args)


@pytest.fixture(scope="module")
def jac_fun(model):
    # forward mode one column per loop iteration, as the trim and linearize kernel does it
    # (jaxhsv._compile.ad; the same derivative rules as jax.jacfwd, less than half its compile time)
    return jax.jit(lambda m, x: jacfwd_columns(lambda x: _outputs(m.forces(*unpack(x))), x))


# Finite-difference steps: 1e-5 of the Table 1 range width for V, alpha, delta_e, phi; 1 ft;
# 1e-5 for eta and 1e-4 for eta_dot (smaller steps drown in the engine solvers' round-off)
FD_STEPS = np.array([3.5e-2, 1.0, 1.75e-6, 1e-5, 1e-5, 1e-5, 1e-5, 1e-4, 1e-4, 1e-4, 3.5e-6,
                     1.45e-5])


S_OUT = np.array([1e5, 1e5, 1e5, 1e6, 1e4, 1e4, 1e4])


# One worker for the five points: the module's Jacobian program (about 20 s of compile) is then
# compiled once, not once on each xdist worker (tests/compile_profile.py).
@pytest.mark.xdist_group("fpm_forces_jacobian")
@pytest.mark.parametrize("point", [
    "random1", "random2", "upper_switch", "elevator_switch", "near_choking"])
def test_gradients_match_central_differences(model, single, jac_fun, point):
    """AD Jacobian of (L, D, T, M, N1..3) w.r.t. all 12 inputs vs central differences (f64),
    at random Table 1 points and next to the regime switches (upper-surface shock/expansion,
    elevator shock/expansion, 98 % of the thermal-choking phi)."""
    seed = {"random1": 1, "random2": 2, "upper_switch": 3, "elevator_switch": 4,
            "near_choking": 5}[point]
    rng = np.random.default_rng(seed)
    base = dict(V=rng.uniform(7500, 11000), h=rng.uniform(80e3, 95e3),
                alpha=rng.uniform(-4, 4) * D, eta=rng.uniform(-1, 1, 3) * [0.3, .03, .003],
                eta_dot=rng.uniform(-1, 1, 3) * [3, .3, .03], delta_e=rng.uniform(-9, 9) * D,
                phi=rng.uniform(0.1, 0.5))
    if point == "upper_switch":  # upper-surface turning tau_1U - alpha - dtau1 = 1e-4 rad
        dt1 = float(np.asarray(model.modes.Phi1) @ base["eta"])
        base["alpha"] = 3 * D - dt1 - 1e-4
    if point == "elevator_switch":  # alpha + delta_e + dtau2 = -1e-4 rad
        dt2 = float(np.asarray(model.modes.Phi2) @ base["eta"])
        base["delta_e"] = -base["alpha"] - dt2 - 1e-4
    x = jnp.asarray(pack(**base))
    if point == "near_choking":  # phi at 98 % of the thermal-choking equivalence ratio
        phic = float(single(model, x).breakdown.engine.phi_choke)
        assert np.isfinite(phic)
        x = x.at[11].set(0.98 * phic)
    f0 = single(model, x)
    assert int(f0.regime) & int(INVALID) == 0
    J = np.asarray(jac_fun(model, x))
    assert np.all(np.isfinite(J))
    for j, hj in enumerate(FD_STEPS):
        e = np.zeros(12)
        e[j] = hj
        fd = (np.asarray(_outputs(single(model, x + e)))
              - np.asarray(_outputs(single(model, x - e)))) / (2 * hj)
        # |AD - FD| <= 1e-6 |AD| + the central difference's own round-off, 10 eps S_i / h_j,
        # S_i the magnitude of the cancelling terms of output i (1e5 lbf/ft for forces, 1e6
        # lbf ft/ft for M, 1e4 for N): e.g. dM/d eta_dot_3 ~ 0.06 is below FD resolution at 1e-6
        tol = 1e-6 * np.abs(J[:, j]) + 10 * np.finfo(float).eps * S_OUT / hj
        assert np.all(np.abs(J[:, j] - fd) <= tol), (point, j, J[:, j], fd)


def test_float32_in_float32_out(model, single):
    x64 = jnp.asarray(pack(eta=ETA7, eta_dot=(1.0, 0.1, 0.01)))
    f64 = single(model, x64)
    f32 = single(model, x64.astype(jnp.float32))
    for a in (f32.L, f32.D, f32.T, f32.M, f32.N):
        assert a.dtype == jnp.float32
    assert int(f32.regime) == int(f64.regime) == 0
    np.testing.assert_allclose(np.asarray(f32.L), np.asarray(f64.L), rtol=2e-4)
    np.testing.assert_allclose(np.asarray(f32.T), np.asarray(f64.T), rtol=2e-4)
    np.testing.assert_allclose(np.asarray(f32.D), np.asarray(f64.D), rtol=5e-3)
    # M and N are differences of large terms: compare against their term scale
    assert abs(float(f32.M) - float(f64.M)) < 1e-5 * 2e5
    np.testing.assert_allclose(np.asarray(f32.N), np.asarray(f64.N), atol=1e-5 * 1e4)


def test_python_scalars_and_tuples_do_not_recompile_the_forces(model, count_traces):
    """equinox.filter_jit holds a Python float static, so without the conversion every new value
    of a float argument (Q=0.0, alpha=0.02, ...) would trace and compile the whole model again. The
    public forces() makes them strongly typed arrays, so they share one program with array
    inputs, and the numbers are those of the array call, bit for bit."""
    with count_traces("_forces_core") as traces:
        pts = [(V8, H, 0.01, 0.0, (0.0, 0.0, 0.0), (0, 0, 0), 0.1, 0.5),
               (V8 + 10.0, H - 100.0, 0.02, 0.001, (0.01, 0.0, 0.0), (0.0, 0.1, 0.0), 0.12, 0.4)]
        out = [model.forces(*p) for p in pts]
        arrays = [tuple(jnp.asarray(a, jnp.float64) for a in p) for p in pts]
        ref = [model.forces(*a) for a in arrays]
    assert len(traces) <= 1  # at most the first call's (none if this worker compiled it already)
    for f, r in zip(out, ref):
        np.testing.assert_array_equal(np.asarray(_outputs(f)), np.asarray(_outputs(r)))
        assert int(f.regime) == int(r.regime)


def test_a_vehicle_changed_by_tree_at_reuses_the_compiled_programs(veh):
    """A parameter set with eqx.tree_at to a Python float or a weakly typed array gives a model
    with the same jit signature as the original (PhysicsModel applies vehicle.canonical), so
    jitted functions of the model are traced once, not once per vehicle (or per value)."""
    traces = []

    @eqx.filter_jit
    def f(m):
        traces.append(1)
        return m.vehicle.x_cg * m.mass + jnp.sum(m.omega)

    base = PhysicsModel(veh)
    ref = float(f(base))
    for x_cg in (57.5, jnp.asarray(57.5), 57.6):
        m = PhysicsModel(eqx.tree_at(lambda v: v.x_cg, veh, x_cg))
        assert float(f(m)) == pytest.approx(ref + (float(x_cg) - float(veh.x_cg)) * float(m.mass),
                                            rel=1e-12)
    assert len(traces) == 1


@pytest.mark.slow
def test_gradients_wrt_vehicle_parameters(veh):
    """d(weighted L, D, T, M, N)/d(vehicle) by AD (through the beam eigenproblem, geometry,
    engine) vs central differences, and finite for every leaf."""
    x = pack(eta=ETA7, eta_dot=(1.0, 0.1, 0.01))
    w = jnp.asarray([1e-4, 1e-3, 1e-3, 1e-5, 1e-2, 1e-2, 1e-2])

    def scalar(v):
        return jnp.dot(w, _outputs(PhysicsModel(v).forces(*unpack(jnp.asarray(x)))))

    # One program for the gradient and the finite differences' values (value_and_grad): a
    # separate forward program would be a second compile of the model and its precompute.
    vg = eqx.filter_jit(eqx.filter_value_and_grad(scalar))
    g = vg(veh)[1]
    leaves = jax.tree_util.tree_leaves(eqx.filter(g, eqx.is_inexact_array))
    assert all(np.all(np.isfinite(np.asarray(a))) for a in leaves)
    sj = lambda v: vg(v)[0]
    for name, h in (("x_cg", 1e-3), ("z_cg", 1e-3), ("c_e", 1e-3), ("x_hinge", 1e-3),
                    ("eta_c", 1e-5), ("T_wall", 1e-1), ("tau_1L", 1e-6), ("h_i", 1e-4),
                    ("A_n", 1e-5), ("h_thrust", 1e-3), ("L_f", 1e-4)):
        def at(val, name=name):
            # the leaf's own dtype: a weakly typed jnp.asarray(float) is a new jit signature,
            # one more compile of the whole model per parameter
            v = eqx.tree_at(lambda t: getattr(t, name), veh,
                            jnp.asarray(val, getattr(veh, name).dtype))
            if name == "L_f":  # keep the outline closed: move L_a with it
                v = eqx.tree_at(lambda t: t.L_a, v, veh.L_a + veh.L_f - val)
            return v
        v0 = float(getattr(veh, name))
        fd = (float(sj(at(v0 + h))) - float(sj(at(v0 - h)))) / (2 * h)
        ad = float(getattr(g, name)) - (float(g.L_a) if name == "L_f" else 0.0)
        assert ad == pytest.approx(fd, rel=1e-5, abs=1e-9), (name, ad, fd)
