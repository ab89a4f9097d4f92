"""Tests of the quasi-1-D scramjet (jaxhsv.propulsion, docs/contract.md §7, paper section 2.3).

Independent references: pygasflow (GPLv3; imported here as an oracle only, never copied) for the
oblique-shock, isentropic and Rayleigh tables of the station chain; conservation laws (mass,
momentum, energy) written out by hand; central finite differences for the gradients.
Compilations are kept few: most checks go through one jitted, vmapped function of a (N, 14)
array with N padded to a fixed size.
"""

import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import units
from jaxhsv._contracts.results import Regime
from jaxhsv.propulsion import (
    LITERATURE_ENGINE,
    STATION_NAMES,
    EngineResult,
    max_phi_before_choking,
    scramjet_engine,
)


DEG = math.pi / 180.0
R = units.R_AIR
KEYS = (
    "M_inf",
    "p_inf",
    "T_inf",
    "delta_fb",
    "phi",
    "L_f",
    "tau_1L",
    "h_i",
    "A_d",
    "A_n",
    "eta_c",
    "f_st",
    "H_f",
    "gamma",
)
# Mach 8, 85,000 ft (docs/contract.md §2 check values), delta_fb = tau_1L + alpha with the paper's
# Table 7 trim alpha = 0.5758 deg (rounded to 0.58), phi = 0.5 (Table 7: 0.51914).
NOMINAL = dict(
    M_inf=8.0,
    p_inf=46.35,
    T_inf=400.42,
    delta_fb=(6.2 + 0.58) * DEG,
    phi=0.5,
    **LITERATURE_ENGINE,
    gamma=1.4,
)
PAD = 128


def _vec(**over):
    d = dict(NOMINAL)
    d.update(over)
    return [float(d[k]) for k in KEYS]


def _engine_from_vec(x):
    kw = {k: x[i] for i, k in enumerate(KEYS)}
    return scramjet_engine(
        kw.pop("M_inf"), kw.pop("p_inf"), kw.pop("T_inf"), kw.pop("delta_fb"), kw.pop("phi"), **kw
    )


_batched = jax.jit(jax.vmap(_engine_from_vec))


def run(points, dtype=jnp.float64):
    """Evaluate up to PAD parameter vectors in one call (always padded to PAD rows, so the
    batched function compiles once per dtype)."""
    X = np.asarray(points, dtype=float)
    n = X.shape[0]
    assert n <= PAD
    Xp = np.concatenate([X, np.repeat(np.asarray([_vec()]), PAD - n, axis=0)])
    out = _batched(jnp.asarray(Xp, dtype))
    return jax.tree_util.tree_map(lambda a: np.asarray(a)[:n], out)


JAC_OUTS = ("thrust", "mdot", "capture_height", "p_e", "M_e", "T_e", "T0_ratio_to_choking")
JAC_ROWS = 8


def _outs(x):
    r = _engine_from_vec(x)
    return jnp.stack([getattr(r, k) for k in JAC_OUTS])


_jac_batched = jax.jit(jax.vmap(jax.jacfwd(_outs)))


def jac(points):
    """Forward-mode Jacobians (n_points, n_outs, 14), padded to JAC_ROWS rows (one compile)."""
    X = np.asarray(points, dtype=float)
    n = X.shape[0]
    assert n <= JAC_ROWS
    Xp = np.concatenate([X, np.repeat(np.asarray([_vec()]), JAC_ROWS - n, axis=0)])
    return np.asarray(_jac_batched(jnp.asarray(Xp)))[:n]


def central_differences(points, outs=JAC_OUTS):
    """Central differences of ``outs`` w.r.t. all 14 inputs, (n_points, n_outs, 14)."""
    X = np.asarray(points, dtype=float)
    P, n = X.shape
    steps = 1e-5 * np.maximum(np.abs(X), 1.0)
    steps[:, KEYS.index("delta_fb")] = 1e-6  # absolute: never cross delta_fb = 0
    steps[:, KEYS.index("tau_1L")] = 1e-6
    rows = []
    for p in range(P):
        for i in range(n):
            for s in (+1, -1):
                x = X[p].copy()
                x[i] += s * steps[p, i]
                rows.append(x)
    out = run(rows)
    vals = np.stack([getattr(out, k) for k in outs], axis=-1).reshape(P, n, 2, len(outs))
    fd = (vals[:, :, 0] - vals[:, :, 1]) / (2 * steps[:, :, None])
    return np.transpose(fd, (0, 2, 1))


def assert_derivatives_close(ad, fd, points, outs=JAC_OUTS, rtol=1e-6):
    """|ad - fd| <= rtol max(|ad|, 1e-4 |f|/max(|x|,1)): relative, with a floor for zeros."""
    X = np.asarray(points, dtype=float)
    base = np.stack([getattr(run(points), k) for k in outs], axis=-1)  # (P, n_out)
    assert np.all(np.isfinite(ad))
    scale = np.abs(base)[:, :, None] / np.maximum(np.abs(X), 1.0)[:, None, :]
    ok = np.abs(ad - fd) <= rtol * np.maximum(np.abs(ad), 1e-4 * scale)
    bad = np.argwhere(~ok)
    assert ok.all(), [(int(p), outs[o], KEYS[i], ad[p, o, i], fd[p, o, i]) for p, o, i in bad[:8]]


def _oracle(M, p, T, d, phi, L_f, tau, h_i, A_d, A_n, eta_c, f_st, H_f, g):
    """Station chain by hand with pygasflow's tables (oracle only) and textbook formulas."""
    from pygasflow import isentropic_solver, rayleigh_solver, shockwave_solver

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cp = g * R / (g - 1)
        V = M * math.sqrt(g * R * T)
        rho = p / (R * T)
        s = shockwave_solver("mu", M, "theta", math.degrees(d), gamma=g, to_dict=True)
        M1, p1, T1 = float(s["md"]), p * float(s["pr"]), T * float(s["tr"])
        beta = math.radians(float(s["beta"]))
        hc = (L_f * math.tan(tau) + h_i) * math.sin(beta) / math.sin(beta - d + tau)
        mdot = rho * V * hc
        c = shockwave_solver("mu", M1, "theta", math.degrees(tau), gamma=g, to_dict=True)
        M2, p2, T2 = float(c["md"]), p1 * float(c["pr"]), T1 * float(c["tr"])
        i2 = isentropic_solver("m", M2, gamma=g, to_dict=True)
        p02, T02 = p2 / float(i2["pr"]), T2 / float(i2["tr"])
        i3 = isentropic_solver("crit_area_super", A_d * float(i2["ars"]), gamma=g, to_dict=True)
        M3 = float(i3["m"])
        r3 = rayleigh_solver("m", M3, gamma=g, to_dict=True)
        T0s = T02 / float(r3["ttrs"])
        dT = eta_c * phi * f_st * H_f * 778.169 * 32.174 / (cp * (1 + phi * f_st))
        r4 = rayleigh_solver("total_temperature_super", (T02 + dT) / T0s, gamma=g, to_dict=True)
        M4 = float(r4["m"])
        p04, T04 = p02 * float(r4["tprs"]) / float(r3["tprs"]), T02 + dT
        a4 = float(isentropic_solver("m", M4, gamma=g, to_dict=True)["ars"])
        ie = isentropic_solver("crit_area_super", A_n * a4, gamma=g, to_dict=True)
        Me = float(ie["m"])
        pe, Te = p04 * float(ie["pr"]), T04 * float(ie["tr"])
        Ve = Me * math.sqrt(g * R * Te)
        Ae = mdot / (pe / (R * Te) * Ve)
        thrust = mdot * (Ve - V) + (pe - p) * Ae
    return dict(
        M=[M, M1, M2, M3, M4, Me],
        capture_height=hc,
        mdot=mdot,
        p_e=pe,
        T_e=Te,
        V_e=Ve,
        A_e=Ae,
        thrust=thrust,
        beta=beta,
        dT0=dT,
        ratio=(T02 + dT) / T0s,
    )


# ------------------------------------------------------------------------------- references


def test_station_chain_matches_pygasflow_oracle():
    cases = [
        dict(),
        dict(delta_fb=3.0 * DEG, phi=0.3, A_d=1.15, M_inf=6.5, T_inf=390.0),
        dict(delta_fb=10.0 * DEG, phi=0.1, tau_1L=4.0 * DEG, A_n=4.0, gamma=1.35),
    ]
    pts = [_vec(**c) for c in cases]
    out = run(pts)
    for i, x in enumerate(pts):
        ref = _oracle(*x)
        np.testing.assert_allclose(out.stations.M[i], ref["M"], rtol=1e-7)
        for k in ("capture_height", "mdot", "p_e", "T_e", "V_e", "A_e", "thrust"):
            np.testing.assert_allclose(getattr(out, k)[i], ref[k], rtol=1e-7, err_msg=k)
        np.testing.assert_allclose(out.beta_bow[i], ref["beta"], rtol=1e-8)
        np.testing.assert_allclose(out.delta_T0[i], ref["dT0"], rtol=1e-12)
        np.testing.assert_allclose(out.T0_ratio_to_choking[i], ref["ratio"], rtol=1e-8)
        assert out.regime[i] == 0


def test_heat_release_by_hand():
    # dT0 = eta_c phi f_st H_f / (c_p (1 + phi f_st)), H_f [BTU/lbm] -> ft lbf/slug
    # (docs/contract.md §7).
    r = run([_vec()])
    cp = 1.4 * R / 0.4
    q = 51500.0 * 778.169 * 32.174  # ft*lbf/slug
    dT = 0.9 * 0.5 * 0.0291 * q / (cp * (1 + 0.5 * 0.0291))
    np.testing.assert_allclose(r.delta_T0[0], dT, rtol=1e-13)
    T0 = r.stations.T0[0]
    np.testing.assert_allclose(T0[4] - T0[3], dT, rtol=1e-11)


# ------------------------------------------------------------------------------- invariants


@pytest.mark.parametrize("zero", ["phi", "eta_c"])
def test_zero_heat_conserves_T0_and_p0_never_rises(zero):
    pts = [
        _vec(**{zero: 0.0}, delta_fb=d * DEG, A_d=a)
        for d in (-3.0, 0.0, 2.0, 6.78, 12.0)
        for a in (1.0, 1.3)
    ]
    out = run(pts)
    assert np.all(out.regime == 0)
    T0 = out.stations.T0
    np.testing.assert_allclose(T0, T0[:, :1] * np.ones_like(T0), rtol=1e-12)
    p0 = out.stations.p0
    assert np.all(np.diff(p0, axis=1) <= 1e-12 * p0[:, :-1])
    # ... and with heat addition p0 strictly falls across the combustor (Rayleigh loss).
    hot = run([_vec()])
    assert hot.stations.p0[0, 4] < hot.stations.p0[0, 3]


def test_diffuser_and_nozzle_isentropic():
    out = run([_vec(A_d=a, A_n=n) for a in (0.95, 1.0, 1.4) for n in (2.0, 6.35)])
    p0, T0 = out.stations.p0, out.stations.T0
    i2, i3, i4, ie = (STATION_NAMES.index(s) for s in ("2", "3", "4", "e"))
    np.testing.assert_allclose(p0[:, i3], p0[:, i2], rtol=1e-12)
    np.testing.assert_allclose(T0[:, i3], T0[:, i2], rtol=1e-12)
    np.testing.assert_allclose(p0[:, ie], p0[:, i4], rtol=1e-12)
    np.testing.assert_allclose(T0[:, ie], T0[:, i4], rtol=1e-12)


def test_mass_conservation_capture_to_exit():
    out = run([_vec(A_d=a, delta_fb=d * DEG) for a in (0.95, 1.0, 1.4) for d in (-2.0, 6.78)])
    st = out.stations
    flux = st.rho * st.V * st.A  # slug/(s ft) at every station
    np.testing.assert_allclose(flux, out.mdot[:, None] * np.ones_like(flux), rtol=1e-11)
    np.testing.assert_allclose(out.rho_e * out.V_e * out.A_e, out.mdot, rtol=1e-11)
    # Area ratios are the geometric ones: A3/A2 = A_d, Ae/A4 = A_n.
    np.testing.assert_allclose(st.A[:, 3] / st.A[:, 2], [0.95] * 2 + [1.0] * 2 + [1.4] * 2)
    np.testing.assert_allclose(st.A[:, 5] / st.A[:, 4], 6.35)


def test_bow_shock_streamtube_geometry():
    # Behind the bow shock the stream tube normal to the flow is h_cap sin(beta - d)/sin(beta):
    # the shock-segment geometry; the code gets A_1 from mdot/(rho_1 V_1) instead, so this checks
    # mass conservation across the oblique shock (independent of the capture rule).
    ds = np.array([2.0, 6.78, 12.0]) * DEG
    out = run([_vec(delta_fb=d) for d in ds])
    b = out.beta_bow
    np.testing.assert_allclose(
        out.stations.A[:, 1], out.capture_height * np.sin(b - ds) / np.sin(b), rtol=1e-11
    )


def test_rayleigh_line_station_3_to_4():
    out = run([_vec(phi=f, delta_fb=d * DEG) for f in (0.1, 0.5, 0.8) for d in (3.0, 6.78)])
    st = out.stations
    # Constant-area, frictionless: rho V and p + rho V^2 are the same at 3 and 4.
    np.testing.assert_allclose(st.rho[:, 4] * st.V[:, 4], st.rho[:, 3] * st.V[:, 3], rtol=1e-11)
    imp3 = st.p[:, 3] + st.rho[:, 3] * st.V[:, 3] ** 2
    imp4 = st.p[:, 4] + st.rho[:, 4] * st.V[:, 4] ** 2
    np.testing.assert_allclose(imp4, imp3, rtol=1e-11)
    # Same T0* and p* (textbook Rayleigh relations, NACA 1135 / Anderson ch. 3).
    g = 1.4

    def t0r(M):
        return (g + 1) * M**2 / (1 + g * M**2) ** 2 * (2 + (g - 1) * M**2)

    def pr(M):
        return (1 + g) / (1 + g * M**2)

    np.testing.assert_allclose(
        st.T0[:, 4] / t0r(st.M[:, 4]), st.T0[:, 3] / t0r(st.M[:, 3]), rtol=1e-11
    )
    np.testing.assert_allclose(st.p[:, 4] / pr(st.M[:, 4]), st.p[:, 3] / pr(st.M[:, 3]), rtol=1e-11)
    assert np.all(st.M[:, 4] < st.M[:, 3]) and np.all(st.M[:, 4] > 1)  # supersonic branch


# ------------------------------------------------------------------------------- choking


def test_thermal_choking_flag_exactly_at_phi_max():
    cases = [dict(), dict(delta_fb=2.0 * DEG), dict(delta_fb=11.0 * DEG, A_d=1.2)]
    pm = []
    for c in cases:
        x = dict(zip(KEYS, _vec(**c)))
        pm.append(
            float(
                max_phi_before_choking(
                    x["M_inf"],
                    x["p_inf"],
                    x["T_inf"],
                    x["delta_fb"],
                    tau_1L=x["tau_1L"],
                    A_d=x["A_d"],
                    eta_c=x["eta_c"],
                    f_st=x["f_st"],
                    H_f=x["H_f"],
                    gamma=x["gamma"],
                    L_f=x["L_f"],
                    h_i=x["h_i"],
                    A_n=x["A_n"],
                )
            )
        )
    eps = 1e-7
    pts = [_vec(**c, phi=f * (1 + s)) for c, f in zip(cases, pm) for s in (-eps, 0.0, eps)]
    out = run(pts)
    reg = out.regime.reshape(3, 3)
    ratio = out.T0_ratio_to_choking.reshape(3, 3)
    choke = int(Regime.THERMAL_CHOKING)
    assert np.all(reg[:, 0] == 0) and np.all(reg[:, 2] == choke)
    np.testing.assert_allclose(ratio[:, 1], 1.0, rtol=1e-12)
    assert np.all(ratio[:, 0] < 1) and np.all(ratio[:, 2] > 1)
    # Just below: finite; just above: NaN thrust (never clipped), phi_choke still reported.
    thr = out.thrust.reshape(3, 3)
    assert np.all(np.isfinite(thr[:, 0])) and np.all(np.isnan(thr[:, 2]))
    np.testing.assert_allclose(out.phi_choke.reshape(3, 3)[:, 2], pm, rtol=1e-12)
    # Independent: phi_max from the pygasflow Rayleigh table at M3 and the dT0(phi) inverse of
    # docs/contract.md §7.
    for c, f in zip(cases, pm):
        x = _vec(**c, phi=f * (1 - 1e-9))  # a hair below, so pygasflow's inverse exists
        np.testing.assert_allclose(_oracle(*x)["ratio"], 1.0, rtol=1e-8)


# ------------------------------------------------------------------------------- trends


def test_thrust_rises_with_phi():
    phis = np.linspace(0.0, 0.95, 12) * 0.8  # 0 .. 0.76, below phi_max (~0.9 at nominal)
    out = run([_vec(phi=f) for f in phis])
    assert np.all(out.regime == 0)
    assert np.all(np.diff(out.thrust) > 0)
    assert np.all(np.diff(out.V_e) > 0)


def test_thrust_versus_forebody_turning():
    # Figure 6 of the paper: "thrust decreases as the fore-body deflection increases". In this
    # model delta_fb = tau_1L + alpha + dtau_1 (docs/contract.md §1): a larger delta_fb swallows a
    # taller freestream stream tube, so mdot and thrust RISE with delta_fb, i.e. with dtau_1 in the
    # sign convention of docs/contract.md §1, and FALL as delta_fb decreases. The paper's trend is
    # reproduced for a decreasing forebody incidence (see docs/propulsion.md, "Figure 6").
    ds = np.linspace(1.0, 12.0, 12) * DEG
    out = run([_vec(delta_fb=d, phi=0.3) for d in ds])
    assert np.all(out.regime == 0)
    assert np.all(np.diff(out.mdot) > 0)
    assert np.all(np.diff(out.capture_height) > 0)
    assert np.all(np.diff(out.thrust) > 0)


def test_capture_height_continuous_through_zero_turning():
    ds = np.array([-1e-7, 0.0, 1e-7, -1e-3, 1e-3])
    out = run([_vec(delta_fb=d) for d in ds])
    assert np.all(out.regime == 0)
    tau = NOMINAL["tau_1L"]
    mu = math.asin(1 / 8.0)
    h0 = (47.0 * math.tan(tau) + 3.5) * math.sin(mu) / math.sin(mu + tau)  # Mach wave on the lip
    np.testing.assert_allclose(out.capture_height[:3], h0, rtol=1e-5)
    np.testing.assert_allclose(out.beta_bow[1], mu, rtol=1e-14)
    # No jump in the thrust either (the gradients there are checked in the autodiff test).
    np.testing.assert_allclose(out.thrust[:3], out.thrust[1], rtol=1e-5)


def test_expansion_side_recompresses_in_inlet():
    # delta_fb < 0: Prandtl-Meyer expansion over the forebody (station 1 faster and colder than
    # the freestream), then the cowl shock compresses by tau_1L.
    out = run([_vec(delta_fb=-3.0 * DEG)])
    M = out.stations.M[0]
    assert M[1] > M[0] and M[2] < M[1]
    assert out.stations.p[0, 1] < 46.35 < out.stations.p[0, 2]
    np.testing.assert_allclose(out.stations.p0[0, 1], out.stations.p0[0, 0], rtol=1e-10)


# ------------------------------------------------------------------------------- autodiff


def test_gradients_match_central_differences_every_input():
    x_nom = dict(zip(KEYS, _vec()))
    pm = float(
        max_phi_before_choking(
            8.0,
            46.35,
            400.42,
            x_nom["delta_fb"],
            tau_1L=x_nom["tau_1L"],
            A_d=1.0,
            eta_c=0.9,
            f_st=0.0291,
            H_f=51500.0,
        )
    )
    points = [
        _vec(),
        _vec(delta_fb=-2.5 * DEG, A_d=1.2, phi=0.2),  # expansion side
        _vec(delta_fb=0.02 * DEG),  # just on the shock side of the switch
        _vec(phi=0.97 * pm),  # close to thermal choking
    ]
    # Also at the switch itself (one-sided derivative there) and on both sides of it: finite.
    extra = [_vec(delta_fb=0.0), _vec(delta_fb=1e-9), _vec(delta_fb=-1e-9)]
    J = jac(points + extra)
    assert np.all(np.isfinite(J))
    assert_derivatives_close(J[: len(points)], central_differences(points), points)


@pytest.mark.slow
def test_reverse_mode_matches_and_is_finite_at_invalid_points():
    # Reverse mode through a masked batch loss: the cotangent of an invalid point is zero, and the
    # double-where sanitisation keeps 0 * (local derivative) from becoming NaN.
    valid = [_vec(), _vec(delta_fb=-2.0 * DEG, phi=0.3)]
    invalid = [
        _vec(M_inf=0.8),
        _vec(p_inf=float("nan")),
        _vec(delta_fb=45.0 * DEG),
        _vec(A_d=0.02),
        _vec(phi=3.0),
        _vec(M_inf=2.0, tau_1L=20.0 * DEG, delta_fb=20 * DEG),
        _vec(delta_fb=-40.0 * DEG),
        _vec(M_inf=3.0, delta_fb=34.0 * DEG),
    ]
    X = jnp.asarray(valid + invalid)

    def loss(X):
        r = jax.vmap(_engine_from_vec)(X)
        return jnp.sum(jnp.where(r.valid, r.thrust, 0.0))

    g = np.asarray(jax.jit(jax.grad(loss))(X))
    assert np.all(np.isfinite(g))
    assert np.all(g[len(valid) :] == 0)
    fd = central_differences(valid, outs=("thrust",))[:, 0]
    np.testing.assert_allclose(g[: len(valid)], fd, rtol=1e-6, atol=1e-9 * 5000)


# ------------------------------------------------------------------------------- jit / vmap / dtype


def test_vmap_equals_loop_of_single_calls():
    pts = [
        _vec(),
        _vec(delta_fb=-1.0 * DEG, phi=0.2),
        _vec(M_inf=7.0, phi=0.9),
        _vec(delta_fb=50 * DEG),
    ]
    out = run(pts)
    for i, x in enumerate(pts):
        kw = dict(zip(KEYS, x))
        single = scramjet_engine(
            kw.pop("M_inf"),
            kw.pop("p_inf"),
            kw.pop("T_inf"),
            kw.pop("delta_fb"),
            kw.pop("phi"),
            **kw,
        )
        assert isinstance(single, EngineResult)
        for leaf_b, leaf_s in zip(
            jax.tree_util.tree_leaves(out), jax.tree_util.tree_leaves(single)
        ):
            np.testing.assert_allclose(
                np.asarray(leaf_b)[i], np.asarray(leaf_s), rtol=1e-13, equal_nan=True
            )
    assert out.regime[2] & int(Regime.THERMAL_CHOKING)
    assert out.regime[3] & int(Regime.DETACHED_SHOCK)


def test_float32_in_float32_out_and_close_to_float64():
    pts = [_vec(), _vec(delta_fb=-2.0 * DEG, phi=0.2), _vec(A_d=1.2, phi=0.7)]
    o32 = run(pts, jnp.float32)
    o64 = run(pts, jnp.float64)
    for leaf in jax.tree_util.tree_leaves(o32):
        assert leaf.dtype in (np.float32, np.int32), leaf.dtype
    assert o32.regime.dtype == np.int32
    np.testing.assert_array_equal(o32.regime, o64.regime)
    for k in ("thrust", "mdot", "p_e", "M_e", "capture_height"):
        np.testing.assert_allclose(getattr(o32, k), getattr(o64, k), rtol=2e-4, err_msg=k)
    kw = {k: LITERATURE_ENGINE[k] for k in ("tau_1L", "A_d", "eta_c", "f_st", "H_f")}
    f32 = jnp.float32
    pm32 = max_phi_before_choking(f32(8.0), f32(46.35), f32(400.42), f32(6.78 * DEG), **kw)
    pm64 = max_phi_before_choking(8.0, 46.35, 400.42, 6.78 * DEG, **kw)
    assert pm32.dtype == jnp.float32
    np.testing.assert_allclose(pm32, pm64, rtol=2e-4)


# ------------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "name, value",
    [
        ("M_inf", 0.8),
        ("p_inf", -1.0),
        ("T_inf", float("nan")),
        ("phi", -0.1),
        ("eta_c", 1.5),
        ("A_n", 0.0),
        ("gamma", 1.0),
        ("delta_fb", 2.0),
        ("h_i", float("inf")),
    ],
)
def test_concrete_bad_input_raises(name, value):
    kw = dict(NOMINAL)
    kw[name] = value
    with pytest.raises(ValueError, match=name):
        scramjet_engine(
            kw.pop("M_inf"),
            kw.pop("p_inf"),
            kw.pop("T_inf"),
            kw.pop("delta_fb"),
            kw.pop("phi"),
            **kw,
        )


def test_bad_points_inside_vmap_are_nan_and_flagged():
    cases = [
        (dict(M_inf=0.8), Regime.SUBSONIC),
        (dict(p_inf=float("nan")), Regime.NONFINITE_INPUT),
        (dict(delta_fb=45.0 * DEG), Regime.DETACHED_SHOCK),
        (dict(A_d=0.02), Regime.INLET_UNSTART),  # diffuser throat below A*: unstart
        (dict(phi=3.0), Regime.THERMAL_CHOKING),
        (dict(delta_fb=-40.0 * DEG), Regime.PRANDTL_MEYER_LIMIT),  # nu(8) + 40 deg > nu_max
        (dict(M_inf=3.0, delta_fb=34.0 * DEG), Regime.INLET_UNSTART),  # weak shock, M1 < 1
        (dict(M_inf=2.0, tau_1L=20.0 * DEG, delta_fb=20 * DEG), Regime.INLET_UNSTART),
        (dict(tau_1L=-0.5 * DEG), Regime.INLET_UNSTART),  # tau_1L + dtau_1 < 0 from the FPM
    ]
    out = run([_vec(**c) for c, _ in cases])
    for i, (c, flag) in enumerate(cases):
        assert out.regime[i] & int(flag), (c, out.regime[i])
        for k in ("thrust", "mdot", "p_e", "M_e", "V_e", "A_e", "capture_height"):
            assert np.isnan(getattr(out, k)[i]), (c, k)
        assert np.all(np.isnan(out.stations.M[i]))
    assert not out.regime[5] & int(Regime.DETACHED_SHOCK)  # an expansion limit is not a shock
    assert out.regime[0] == int(Regime.SUBSONIC) and out.regime[4] == int(Regime.THERMAL_CHOKING)


def test_nominal_sanity_mach8_85kft():
    # Paper Table 7 trim region: order of a few thousand lbf/ft for the Bolender-Doman vehicle.
    r = run([_vec()])
    assert r.regime[0] == 0
    assert 2000.0 < r.thrust[0] < 10000.0
    M = r.stations.M[0]
    # A_d = 1: the diffuser leaves M unchanged in exact arithmetic, so allow round-off there
    # (the inverse area-Mach Newton returns M2 to within an ulp or two).
    assert 1.0 < M[4] < M[3] <= M[2] * (1 + 64 * np.finfo(float).eps) and M[2] < M[1]
    assert r.M_e[0] > r.stations.M[0, 4]
    assert r.p_e[0] > NOMINAL["p_inf"]  # under-expanded at the internal nozzle exit


def test_heat_removal_inside_jit_is_nan_with_a_flag():
    # phi < 0 is refused for concrete input; inside jit it is flagged NEGATIVE_FUEL and NaN:
    # a small negative phi would otherwise give a finite, plausible-looking number (heat
    # removal speeds the flow up) and a large one leaves the supersonic Rayleigh branch.
    from jaxhsv._contracts.results import Regime

    out = run([_vec(phi=-0.02), _vec(phi=-1.0), _vec(phi=0.0)])
    assert np.all(np.isnan(out.thrust[:2])) and np.all(np.isnan(out.stations.M[:2]))
    assert np.all((np.asarray(out.regime[:2]) & int(Regime.NEGATIVE_FUEL)) != 0)
    valid = np.asarray(out.valid)  # the property on the (numpy-leaved) result
    assert not valid[0] and not valid[1]
    # phi = 0 (no heat addition) stays a valid point
    assert valid[2] and np.isfinite(out.thrust[2])
    assert (int(out.regime[2]) & int(Regime.NEGATIVE_FUEL)) == 0


def test_random_points_invariants_and_oracle():
    # Randomised differential test (the jax-f16 pattern, anchors.md section 16 J): 128 random
    # points; every valid one conserves mass, keeps T0 up to the combustor, never gains p0, and
    # a sample of them matches the pygasflow chain.
    rng = np.random.default_rng(20261212)
    n = PAD
    pts = [
        _vec(
            M_inf=rng.uniform(5.0, 11.0),
            T_inf=rng.uniform(380.0, 430.0),
            p_inf=rng.uniform(20.0, 100.0),
            delta_fb=rng.uniform(-4.0, 14.0) * DEG,
            phi=rng.uniform(0.0, 1.2),
            tau_1L=rng.uniform(3.0, 9.0) * DEG,
            A_d=rng.uniform(0.9, 1.5),
            A_n=rng.uniform(2.0, 8.0),
            eta_c=rng.uniform(0.5, 1.0),
            gamma=rng.uniform(1.3, 1.4),
        )
        for _ in range(n)
    ]
    out = run(pts)
    ok = out.regime == 0
    bad = ~ok
    assert ok.sum() > n // 3 and bad.sum() > 0  # both kinds occur (choking at high phi)
    assert np.all(out.regime[bad] & int(Regime.THERMAL_CHOKING))  # the only failure here
    assert np.all(np.isnan(out.thrust[bad])) and np.all(np.isfinite(out.thrust[ok]))
    assert np.all(out.T0_ratio_to_choking[bad] > 1) and np.all(out.T0_ratio_to_choking[ok] <= 1)
    st = jax.tree_util.tree_map(lambda a: a[ok], out.stations)
    flux = st.rho * st.V * st.A
    np.testing.assert_allclose(flux, out.mdot[ok][:, None] * np.ones_like(flux), rtol=1e-10)
    np.testing.assert_allclose(st.T0[:, :4], st.T0[:, :1] * np.ones((1, 4)), rtol=1e-12)
    assert np.all(np.diff(st.p0, axis=1) <= 1e-12 * st.p0[:, :-1])
    for i in np.flatnonzero(ok)[:6]:
        ref = _oracle(*pts[i])
        np.testing.assert_allclose(out.stations.M[i], ref["M"], rtol=1e-7)
        np.testing.assert_allclose(out.thrust[i], ref["thrust"], rtol=1e-7)


@pytest.mark.slow
def test_jacobians_on_random_valid_points_match_central_differences():
    # Forward-mode Jacobians (all 14 inputs) on 256 random points across the ranges of the
    # randomised test, including points within 1e-3 of phi_max and of delta_fb = 0: finite
    # everywhere, and equal to central differences at every valid point off the switch.
    rng = np.random.default_rng(7)
    pts = []
    for k in range(256):
        d = rng.uniform(-4.0, 14.0) * DEG if k % 4 else rng.choice([-1e-4, 0.0, 1e-4]) * DEG
        pts.append(
            _vec(
                M_inf=rng.uniform(5.0, 11.0),
                delta_fb=d,
                phi=rng.uniform(0.0, 1.2),
                tau_1L=rng.uniform(3.0, 9.0) * DEG,
                A_d=rng.uniform(0.9, 1.5),
                gamma=rng.uniform(1.3, 1.4),
            )
        )
    X = jnp.asarray(pts)
    pm = np.asarray(jax.jit(jax.vmap(lambda x: _engine_from_vec(x.at[4].set(0.0)).phi_choke))(X))
    X = X.at[::5, 4].set(jnp.asarray(pm[::5] * (1 - 1e-3)))
    J = np.asarray(_jac_batched(X))  # the same jitted function, compiled for 256 rows
    ok = np.asarray(jax.vmap(lambda x: _engine_from_vec(x).valid)(X))
    assert ok.sum() > 100
    assert np.all(np.isfinite(J[ok]))
    # At delta_fb = 0 exactly the derivative is one-sided (a central difference averages the two
    # sides), so those points are checked for finiteness only. Within 1e-3 of phi_max the
    # derivative grows like (phi_max - phi)^-1/2 and the central difference's truncation error
    # is ~ (step / distance)^2 ~ 1e-4 (measured: worst 2.7e-4); elsewhere worst 3.6e-6.
    Xn = np.asarray(X)
    near_choke = np.zeros(len(Xn), bool)
    near_choke[::5] = True
    off_switch = Xn[:, KEYS.index("delta_fb")] != 0.0
    for sel, rtol in ((ok & off_switch & ~near_choke, 1e-5), (ok & off_switch & near_choke, 1e-3)):
        idx = np.flatnonzero(sel)
        assert len(idx) > 40
        for c in range(0, len(idx), 4):  # 4 points x 14 inputs x 2 fit in one PAD batch
            pts_c = Xn[idx[c : c + 4]]
            assert_derivatives_close(J[idx[c : c + 4]], central_differences(pts_c), pts_c,
                                     rtol=rtol)
