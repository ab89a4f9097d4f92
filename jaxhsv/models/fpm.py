"""The physics-based model (first-principles model, FPM): paper section 2.2-2.3, SPEC 6-7.

One pure function of a single flight condition, read as a pipeline:

    atmosphere -> freestream -> flexible rotations (dtau1, dtau2) -> surface states (shock /
    expansion / plume) -> engine (scramjet) -> node loads on every surface (steady gauge
    pressure, linear piston increment, skin friction) -> body forces and moments -> lift/drag
    (eq. 23) -> generalised forces (eq. 24, virtual work) -> regime codes.

Surfaces (docs/model.md): upper, lower forebody, nacelle underside, aftbody (Chavez-Schmidt
plume), elevator (flat plate, both faces). Pressures enter as gauge pressures p - p_inf because
the outline is open at the inlet and nozzle exit and the thrust of eq. 25 is referenced to
p_inf (ours, docs/model.md).
"""

from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import _paper, units
from .._results import INVALID, Regime
from .._safe import double_where
from .._validate import check_finite, check_range, check_shape, is_concrete
from ..aero import (
    chavez_schmidt_integrals,
    chavez_schmidt_pressure,
    panel_state,
    piston_increment,
    plume_map,
    plume_state,
    rotate,
    skin_friction,
    sqrt_map,
    surface_velocity,
)
from ..vehicle import Vehicle, geometry, to_body
from .base import AbstractModel, Forces


#: Surface order of the per-surface breakdown arrays in ``Forces.extras``.
SURFACE_NAMES = ("upper", "forebody", "nacelle", "aftbody", "elevator")

#: Paper Table 1 ranges (the fitted COM's domain): variable -> (lo, hi) in SI-free units
#: (V ft/s, angles rad). Outside them a point gets the warning flag OUT_OF_TABLE1_RANGE.
TABLE1 = {
    **{k: _paper.TABLE1[k] for k in ("V", "alpha", "delta_e", "phi")},
    "eta": tuple(tuple(_paper.TABLE1[f"eta{i}"][j] for i in (1, 2, 3)) for j in (0, 1)),
    "eta_dot": tuple(tuple(_paper.TABLE1[f"eta_dot{i}"][j] for i in (1, 2, 3)) for j in (0, 1)),
}

ENGINE_KEYS = ("mdot", "capture_height", "thrust", "p_e", "T_e", "M_e", "V_e", "rho_e", "A_e",
               "delta_T0", "T0_ratio_to_choking", "phi_choke")


N_CHEB = 48  # Chebyshev terms of the mode-shape tables (ours; max error ~1e-13 of max|phi|)


@functools.cache
def _cheb_fit_matrix(K):
    """Static (K, K) matrix A with c = A @ f(x_j) at the Chebyshev points x_j (NumPy)."""
    j = np.arange(K)
    x = np.cos(np.pi * (j + 0.5) / K)
    T = np.cos(np.outer(np.arange(K), np.arccos(x)))  # T_k(x_j)
    A = (2.0 / K) * T
    A[0] *= 0.5
    return x, A


class ModeTable(eqx.Module):
    """Chebyshev tables of the mode shapes and slopes over 0..L (ours: the beam's analytic
    basis costs ~100 transcendentals per node and dominated the run time; a degree-47
    Chebyshev series evaluated by recurrence is exact to ~1e-13 relative and differentiable in
    the beam parameters through the fit).

    Attributes:
        c_phi, c_dphi: (N_CHEB, 3) coefficients. length: L [ft].
    """

    c_phi: jax.Array
    c_dphi: jax.Array
    length: jax.Array

    @staticmethod
    def from_modes(modes):
        x, A = _cheb_fit_matrix(N_CHEB)
        L = modes.length
        dt = modes.coeffs.dtype
        xi = 0.5 * (jnp.asarray(x, dt) + 1.0) * L
        A = jnp.asarray(A, dt)
        return ModeTable(c_phi=A @ modes.phi(xi), c_dphi=A @ modes.dphi(xi), length=L)

    def _T(self, xi):
        u = 2.0 * xi / self.length - 1.0
        T = [jnp.ones_like(u), u]
        for _ in range(2, N_CHEB):
            T.append(2.0 * u * T[-1] - T[-2])
        return jnp.stack(T, axis=-1)

    def phi_dphi(self, xi):
        """(phi, dphi) at xi (n,) -> two (n, 3) arrays."""
        T = self._T(xi)
        return T @ self.c_phi, T @ self.c_dphi

    def phi(self, xi):
        return self.phi_dphi(jnp.atleast_1d(xi))[0]

    def dphi(self, xi):
        return self.phi_dphi(jnp.atleast_1d(xi))[1]


def _cast(tree, dtype):
    return jax.tree_util.tree_map(
        lambda x: x.astype(dtype) if eqx.is_inexact_array(x) else x, tree)


def _nodes_on_segment(vehicle, start, tangent_geo, s, W):
    pos = start[None, :] + s[:, None] * tangent_geo[None, :]
    body = to_body(vehicle, pos)
    return dict(xi=pos[:, 0], zeta=pos[:, 1], x=body[:, 0], z=body[:, 1], W=W, s=s)


def _loads(nodes, normal, tangent, p, p_inf, dp, tau):
    """Per-node force vectors (n, 2) [lbf/ft] for steady gauge pressure, piston, friction."""
    W = nodes["W"][:, None]
    f_r = -(p - p_inf)[..., None] * normal * W if p is not None else None
    f_u = -dp[:, None] * normal * W if dp is not None else None
    f_v = tau[:, None] * tangent * W if tau is not None else None
    return f_r, f_u, f_v


def _sum_fm(nodes, f):
    if f is None:
        z = jnp.zeros((), nodes["x"].dtype)
        return z, z, z
    Fx = jnp.sum(f[:, 0])
    Fz = jnp.sum(f[:, 1])
    M = jnp.sum(nodes["z"] * f[:, 0] - nodes["x"] * f[:, 1])
    return Fx, Fz, M


def _table1_flag(V, alpha, delta_e, phi, eta, eta_dot):
    t = TABLE1
    out = (
        (V < t["V"][0]) | (V > t["V"][1])
        | (alpha < t["alpha"][0]) | (alpha > t["alpha"][1])
        | (delta_e < t["delta_e"][0]) | (delta_e > t["delta_e"][1])
        | (phi < t["phi"][0]) | (phi > t["phi"][1])
        | jnp.any(eta < jnp.asarray(t["eta"][0], eta.dtype))
        | jnp.any(eta > jnp.asarray(t["eta"][1], eta.dtype))
        | jnp.any(eta_dot < jnp.asarray(t["eta_dot"][0], eta.dtype))
        | jnp.any(eta_dot > jnp.asarray(t["eta_dot"][1], eta.dtype))
    )
    return jnp.where(out, jnp.int32(Regime.OUT_OF_TABLE1_RANGE), jnp.int32(0))


def _forces_core(vehicle: Vehicle, modes, table, V, h, alpha, Q, eta, eta_dot, delta_e,
                 phi) -> Forces:
    from ..atmosphere import us76, us76_regime
    from ..propulsion import scramjet_engine

    dtype = jnp.result_type(V, h, alpha, Q, eta, eta_dot, delta_e, phi, jnp.float32)
    V, h, alpha, Q, delta_e, phi = (jnp.asarray(x, dtype) for x in (V, h, alpha, Q, delta_e, phi))
    eta = jnp.asarray(eta, dtype)
    eta_dot = jnp.asarray(eta_dot, dtype)
    veh = _cast(vehicle, dtype)
    modes = _cast(modes, dtype)
    table = _cast(table, dtype)
    opts = veh.options
    gam = units.GAMMA
    n = int(opts.n_nodes)

    # --- regime of the inputs, and safe inputs so the valid-point gradients stay clean --------
    scalars = jnp.stack([V, h, alpha, Q, delta_e, phi])
    finite = jnp.all(jnp.isfinite(scalars)) & jnp.all(jnp.isfinite(eta)) & jnp.all(
        jnp.isfinite(eta_dot))
    regime = jnp.where(finite, 0, int(Regime.NONFINITE_INPUT)).astype(jnp.int32)
    V = double_where(finite, V, 8000.0)
    h = double_where(finite, h, 85000.0)
    alpha = double_where(finite, alpha, 0.0)
    Q = double_where(finite, Q, 0.0)
    delta_e = double_where(finite, delta_e, 0.0)
    phi = double_where(finite, phi, 0.5)
    eta = double_where(finite, eta, 0.0)
    eta_dot = double_where(finite, eta_dot, 0.0)
    regime = regime | jnp.asarray(us76_regime(h), jnp.int32)
    regime = regime | _table1_flag(V, alpha, delta_e, phi, eta, eta_dot)

    # --- freestream ---------------------------------------------------------------------------
    atm = us76(h)
    p_inf, T_inf, rho_inf, a_inf = atm.p, atm.T, atm.rho, atm.a
    M_inf = V / a_inf
    subsonic = M_inf <= 1.0
    regime = regime | jnp.where(subsonic, int(Regime.SUBSONIC), 0).astype(jnp.int32)
    M_inf = double_where(~subsonic, M_inf, 8.0)
    qbar = 0.5 * rho_inf * V * V

    # --- structure: flexible rotations (eqs. 6-7, 28) -----------------------------------------
    dtau1 = jnp.dot(modes.Phi1, eta)
    dtau2 = jnp.dot(modes.Phi2, eta)

    geo = geometry(veh)
    S = geo.surfaces

    # --- steady inviscid states: one vectorised turn for all flat faces -----------------------
    d_up = veh.tau_1U - alpha - dtau1
    d_fb = veh.tau_1L + alpha + dtau1
    d_na = alpha + geo.eps_n
    d_el = alpha + delta_e + dtau2
    deltas = jnp.stack([d_up, d_fb, d_na, d_el, -d_el])
    st = panel_state(M_inf, p_inf, T_inf, deltas, gam)
    regime = regime | jnp.bitwise_or.reduce(st.regime)

    # --- engine (paper section 2.3, SPEC 7) ---------------------------------------------------
    eng = scramjet_engine(M_inf, p_inf, T_inf, d_fb, phi, L_f=veh.L_f,
                          tau_1L=veh.tau_1L + dtau1, h_i=veh.h_i, A_d=veh.A_d, A_n=veh.A_n,
                          eta_c=veh.eta_c, f_st=veh.f_st, H_f=veh.H_f, gamma=gam)
    regime = regime | jnp.asarray(eng.regime, jnp.int32)
    eng_ok = (jnp.asarray(eng.regime, jnp.int32) & int(INVALID)) == 0
    p_e = double_where(eng_ok, eng.p_e, 2.0 * p_inf)
    T_e = double_where(eng_ok, eng.T_e, 2.0 * T_inf)
    M_e = double_where(eng_ok, eng.M_e, 2.0)
    thrust = eng.thrust

    # --- surface node sets -------------------------------------------------------------------
    def panel_nodes(name):
        sf = S[name]
        tg = (sf["end"] - sf["start"]) / sf["length"]
        s, W = sqrt_map(sf["length"], n, dtype)
        return _nodes_on_segment(veh, sf["start"], tg, s, W)

    eps = {"upper": dtau1, "forebody": dtau1, "nacelle": jnp.zeros_like(dtau1),
           "aftbody": dtau2}
    normal = {k: rotate(S[k]["normal"], eps[k]) for k in eps}
    tangent = {k: rotate(S[k]["tangent"], eps[k]) for k in eps}

    nodes = {k: panel_nodes(k) for k in ("upper", "forebody", "nacelle")}
    # aftbody pressure nodes: plume-graded in the axial coordinate s_h
    r = p_e / p_inf
    cos_a = jnp.cos(geo.theta_a)
    tg_a_axial = jnp.stack([jnp.ones_like(cos_a), -jnp.tan(geo.theta_a)])
    s_h, W_h = plume_map(veh.L_a, r, n, dtype)
    nodes["aftbody"] = _nodes_on_segment(veh, geo.exit_top, tg_a_axial, s_h, W_h / cos_a)
    p_aft = chavez_schmidt_pressure(s_h, p_e, p_inf, veh.L_a)
    aft_state = plume_state(p_aft, p_e, T_e, M_e, gam)
    # aftbody friction nodes: s = l u^2 along the surface from the nozzle exit
    tg_a = (S["aftbody"]["end"] - S["aftbody"]["start"]) / S["aftbody"]["length"]
    s_af, W_af = sqrt_map(S["aftbody"]["length"], n, dtype)
    fr_aft = _nodes_on_segment(veh, geo.exit_top, tg_a, s_af, W_af)

    states = {
        "upper": jax.tree_util.tree_map(lambda a: a[0], st),
        "forebody": jax.tree_util.tree_map(lambda a: a[1], st),
        "nacelle": jax.tree_util.tree_map(lambda a: a[2], st),
        "aftbody": aft_state,
    }

    # --- mode shapes at every node (one evaluation) -------------------------------------------
    hinge_geo = jnp.stack([veh.x_hinge, veh.z_hinge])
    order = ("upper", "forebody", "nacelle", "aftbody")
    # Fixed nodes (geometry only) and the plume-graded aftbody nodes (depend on p_e) are
    # evaluated separately: under vmap over flight conditions the fixed-node tables then stay
    # unbatched and are computed once per call, not once per point.
    fixed = ("upper", "forebody", "nacelle")
    xi_fix = jnp.concatenate([nodes[k]["xi"] for k in fixed] + [fr_aft["xi"], hinge_geo[:1]])
    xi_fix = jnp.clip(xi_fix, 0.0, veh.L)
    phi_f, dphi_f = table.phi_dphi(xi_fix)  # (N, 3) each
    phi_p, dphi_p = table.phi_dphi(jnp.clip(nodes["aftbody"]["xi"], 0.0, veh.L))

    def split(a_fix, a_plume):
        out = {k: a_fix[i * n:(i + 1) * n] for i, k in enumerate(fixed)}
        out["aftbody"] = a_plume
        out["aftbody_fr"] = a_fix[3 * n:4 * n]
        out["hinge"] = a_fix[4 * n]
        return out

    PHI, DPHI = split(phi_f, phi_p), split(dphi_f, dphi_p)
    WD = {k: v @ eta_dot for k, v in PHI.items()}
    SR = {k: v @ eta_dot for k, v in DPHI.items()}

    # --- loads per surface --------------------------------------------------------------------
    Fx = {"rigid": [], "unsteady": [], "viscous": []}
    Fz = {"rigid": [], "unsteady": [], "viscous": []}
    Mm = {"rigid": [], "unsteady": [], "viscous": []}
    N_gen = jnp.zeros((3,), dtype)
    neg_p = jnp.zeros((), bool)

    def add(cat, fm):
        Fx[cat].append(fm[0])
        Fz[cat].append(fm[1])
        Mm[cat].append(fm[2])

    def gen(nd, f, phi_n, dphi_n):
        if f is None:
            return jnp.zeros((3,), dtype)
        offset = nd["zeta"] - veh.z_cg
        return f[:, 1] @ phi_n + (f[:, 0] * offset) @ dphi_n

    for k in order:
        nd, stt = nodes[k], states[k]
        p_nodes = jnp.broadcast_to(stt.p, nd["s"].shape)
        # steady gauge pressure
        f_r, _, _ = _loads(nd, normal[k], tangent[k], p_nodes, p_inf, None, None)
        if k == "aftbody":
            I0, I1 = chavez_schmidt_integrals(p_e, p_inf, veh.L_a)
            nrm = normal[k]
            x0 = veh.x_cg - geo.exit_top[0]
            z0 = geo.exit_top[1] - veh.z_cg
            tan_a = jnp.tan(geo.theta_a)
            Fx_r = -nrm[0] * I0 / cos_a
            Fz_r = -nrm[1] * I0 / cos_a
            M_r = -((z0 * nrm[0] - x0 * nrm[1]) * I0 + (-tan_a * nrm[0] + nrm[1]) * I1) / cos_a
            add("rigid", (Fx_r, Fz_r, M_r))
        else:
            add("rigid", _sum_fm(nd, f_r))
        N_gen = N_gen + gen(nd, f_r, PHI[k], DPHI[k])
        # unsteady piston
        if opts.unsteady:
            offset = nd["zeta"] - veh.z_cg
            v = surface_velocity(WD[k], SR[k], offset, nd["x"], nd["z"],
                                 Q if opts.rigid_rate_piston else None)
            rho_i = jnp.broadcast_to(stt.rho, nd["s"].shape)
            a_i = jnp.broadcast_to(stt.a, nd["s"].shape)
            dp = piston_increment(rho_i, a_i, v, normal[k])
            neg_p = neg_p | jnp.any(p_nodes + dp < 0)
            _, f_u, _ = _loads(nd, normal[k], tangent[k], None, p_inf, dp, None)
            add("unsteady", _sum_fm(nd, f_u))
            N_gen = N_gen + gen(nd, f_u, PHI[k], DPHI[k])
        else:
            add("unsteady", _sum_fm(nd, None))
        # viscous friction
        if opts.viscous:
            if k == "aftbody":
                fnd = fr_aft
                pf = chavez_schmidt_pressure(fr_aft["s"] * cos_a, p_e, p_inf, veh.L_a)
                fst = plume_state(pf, p_e, T_e, M_e, gam)
                phf, dphf = PHI["aftbody_fr"], DPHI["aftbody_fr"]
            else:
                fnd, fst, phf, dphf = nd, stt, PHI[k], DPHI[k]
            tau, _, _ = skin_friction(fst.p, fst.T, fst.M, fst.V, fnd["s"], veh.T_wall,
                                      opts.friction)
            _, _, f_v = _loads(fnd, normal[k], tangent[k], None, p_inf, None, tau)
            add("viscous", _sum_fm(fnd, f_v))
            N_gen = N_gen + gen(fnd, f_v, phf, dphf)
        else:
            add("viscous", _sum_fm(nd, None))

    # --- elevator: flat plate, windward shock / leeward expansion (both faces) ----------------
    dp_ang = delta_e + dtau2  # plate angle to the body x axis, trailing edge down
    t_geo = jnp.stack([jnp.cos(dp_ang), jnp.sin(dp_ang)])
    n_low = jnp.stack([jnp.sin(dp_ang), jnp.cos(dp_ang)])  # body axes, lower face outward
    t_body = jnp.stack([-jnp.cos(dp_ang), jnp.sin(dp_ang)])
    s_e, W_e = sqrt_map(veh.c_e, n, dtype)
    e_nodes = _nodes_on_segment(veh, hinge_geo, t_geo, s_e, W_e)
    st_lo = jax.tree_util.tree_map(lambda a: a[3], st)
    st_up = jax.tree_util.tree_map(lambda a: a[4], st)
    pl = jnp.broadcast_to(st_lo.p, s_e.shape)
    pu = jnp.broadcast_to(st_up.p, s_e.shape)
    f_lo, _, _ = _loads(e_nodes, n_low, t_body, pl, p_inf, None, None)
    f_upr, _, _ = _loads(e_nodes, -n_low, t_body, pu, p_inf, None, None)
    fe_r = _sum_fm(e_nodes, f_lo + f_upr)
    add("rigid", fe_r)
    add("unsteady", _sum_fm(e_nodes, None))
    if opts.viscous:
        tau_l, _, _ = skin_friction(st_lo.p, st_lo.T, st_lo.M, st_lo.V, s_e, veh.T_wall,
                                    opts.friction)
        tau_u, _, _ = skin_friction(st_up.p, st_up.T, st_up.M, st_up.V, s_e, veh.T_wall,
                                    opts.friction)
        _, _, fv = _loads(e_nodes, n_low, t_body, None, p_inf, None, tau_l + tau_u)
        fe_v = _sum_fm(e_nodes, fv)
    else:
        fe_v = _sum_fm(e_nodes, None)
    add("viscous", fe_v)
    Fe_x = fe_r[0] + fe_v[0]
    Fe_z = fe_r[1] + fe_v[1]
    d_h = veh.z_hinge - veh.z_cg
    N_gen = N_gen + Fe_z * PHI["hinge"] + Fe_x * d_h * DPHI["hinge"]

    # --- totals (eq. 17, 23; SPEC 6.4) --------------------------------------------------------
    arr = {c: (jnp.stack(Fx[c]), jnp.stack(Fz[c]), jnp.stack(Mm[c])) for c in Fx}
    Fx_t = sum(jnp.sum(arr[c][0]) for c in arr)
    Fz_t = sum(jnp.sum(arr[c][1]) for c in arr)
    M_aero = sum(jnp.sum(arr[c][2]) for c in arr)
    M_thrust = geo.z_thrust * thrust
    L = Fx_t * jnp.sin(alpha) - Fz_t * jnp.cos(alpha)
    D = -Fx_t * jnp.cos(alpha) - Fz_t * jnp.sin(alpha)
    M = M_aero + M_thrust

    regime = regime | jnp.where(neg_p, int(Regime.NEGATIVE_PRESSURE), 0).astype(jnp.int32)
    bad = (regime & int(INVALID)) != 0

    def nanify(x):
        return jnp.where(bad, jnp.nan, x) if eqx.is_inexact_array(x) else x

    extras = {
        "Fx": Fx_t, "Fz": Fz_t, "M_aero": M_aero, "M_thrust": M_thrust,
        "dtau1": dtau1, "dtau2": dtau2, "mach": M_inf, "qbar": qbar,
        "p_inf": p_inf, "T_inf": T_inf,
        "p_surface": jnp.stack([st.p[0], st.p[1], st.p[2], p_e, st.p[3]]),
        "p_elevator_upper": st.p[4],
    }
    for c, (a, b, m_) in arr.items():
        extras[f"Fx_{c}"] = a
        extras[f"Fz_{c}"] = b
        extras[f"M_{c}"] = m_
    for k in ENGINE_KEYS:
        extras[f"engine_{k}"] = getattr(eng, k)
    stn = eng.stations
    for k in ("M", "p", "T", "p0", "T0", "rho", "V", "A"):
        extras[f"engine_station_{k}"] = getattr(stn, k)
    extras = jax.tree_util.tree_map(nanify, extras)
    return Forces(L=nanify(L), D=nanify(D), T=nanify(thrust), M=nanify(M), N=nanify(N_gen),
                  regime=regime, extras=extras)


_core_jit = eqx.filter_jit(_forces_core)


def _vehicle_modes(vehicle):
    from ..structure import modes

    return modes(vehicle.beam, 3)


def _check_inputs(V, h, alpha, Q, eta, eta_dot, delta_e, phi):
    from ..atmosphere import H_MAX_FT, H_MIN_FT, us76

    check_range("V", V, 0.0, None, lo_open=True, unit="ft/s")
    check_range("h", h, H_MIN_FT, H_MAX_FT, unit="ft")
    check_range("alpha", alpha, -30 * units.DEG, 30 * units.DEG, unit="rad")
    check_range("delta_e", delta_e, -30 * units.DEG, 30 * units.DEG, unit="rad")
    check_finite("Q", Q)
    check_range("phi", phi, 0.0, None, lo_open=True)
    for name, x in (("eta", eta), ("eta_dot", eta_dot)):
        if is_concrete(x):
            check_shape(name, x, (3,))
            check_finite(name, x)
    if is_concrete(V) and is_concrete(h):
        with jax.ensure_compile_time_eval():
            a = float(np.asarray(us76(float(np.asarray(h))).a))
        check_range("V/a (Mach)", float(np.asarray(V)) / a, 1.0, None, lo_open=True)


def physics_forces(vehicle: Vehicle, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
    """Forces, moment and generalised forces of the physics-based model at one point.

    Args:
        vehicle: `jaxhsv.vehicle.Vehicle` (its ``options`` switch the unsteady and viscous
            effects, SPEC 6.4; with eta = eta_dot = 0 and viscous off this is the rigid steady
            inviscid model).
        V: airspeed [ft/s], Mach > 1 (Table 1: 7500-11000).
        h: geometric altitude [ft], US76 range -16,404 ... 282,152.
        alpha: angle of attack [rad] (|alpha| < 30 deg; Table 1: +-5 deg).
        Q: pitch rate [rad/s] (used only by the optional rigid-rate piston term).
        eta: (3,) elastic coordinates [ft slug^0.5]; eta_dot: (3,) rates [ft slug^0.5/s].
        delta_e: elevator deflection, trailing edge down [rad] (|delta_e| < 30 deg).
        phi: fuel equivalence ratio [-], > 0 (Table 1: 0.05-1.5).

    Returns:
        `jaxhsv.models.base.Forces`: L, D [lbf/ft] (eq. 23), T [lbf/ft] (eq. 25), M about the CG
        incl. the thrust moment [lbf ft/ft], N (3,) generalised forces (eq. 24, virtual work of
        all surface tractions; eta_ddot_i = ... + N_i), regime (int32 flags), extras (breakdown
        per surface in `SURFACE_NAMES` order: Fx/Fz/M_{rigid,unsteady,viscous}; engine
        stations; dtau1, dtau2 [rad]; mach, qbar). Invalid points are NaN.

    Raises:
        ValueError: concrete out-of-range / non-finite / wrongly shaped arguments.

    Source: paper sections 2.2-2.3, SPEC sections 6-7; derivations in docs/model.md. jit-compiled
    (one compilation per vehicle options and dtype); vmap over the flight-condition arguments.
    """
    _check_inputs(V, h, alpha, Q, eta, eta_dot, delta_e, phi)
    if not isinstance(vehicle, Vehicle):
        raise ValueError(f"vehicle must be a jaxhsv.vehicle.Vehicle; got {type(vehicle).__name__}")
    return _physics_jit(vehicle, V, h, alpha, Q, eta, eta_dot, delta_e, phi)


@eqx.filter_jit
def _physics_jit(vehicle, V, h, alpha, Q, eta, eta_dot, delta_e, phi):
    md = _vehicle_modes(vehicle)
    return _forces_core(vehicle, md, ModeTable.from_modes(md), V, h, alpha, Q, eta, eta_dot,
                        delta_e, phi)


class PhysicsModel(AbstractModel):
    """The physics-based model as an `AbstractModel` (n_modes = 3).

    The modes are computed once in ``__init__`` from ``vehicle.beam`` (cheap), so building the
    model inside a traced function keeps gradients w.r.t. the beam parameters.

    Attributes:
        vehicle: the `Vehicle`.
        modes: `jaxhsv.structure.Modes` of its beam.
        table: `ModeTable` (Chebyshev tables of phi, phi' built from ``modes``).
    """

    vehicle: Vehicle
    modes: eqx.Module
    table: ModeTable
    n_modes = 3

    def __init__(self, vehicle: Vehicle):
        if not isinstance(vehicle, Vehicle):
            raise ValueError(
                f"vehicle must be a jaxhsv.vehicle.Vehicle; got {type(vehicle).__name__}")
        self.vehicle = vehicle
        self.modes = _vehicle_modes(vehicle)
        self.table = ModeTable.from_modes(self.modes)

    @property
    def mass(self):
        return self.vehicle.m

    @property
    def Iyy(self):
        return self.vehicle.Iyy

    @property
    def g(self):
        return jnp.asarray(units.G0, jnp.result_type(self.vehicle.m))

    @property
    def omega(self):
        return self.modes.omega

    @property
    def zeta(self):
        return self.vehicle.zeta

    def speed_of_sound(self, h):
        from ..atmosphere import us76

        return us76(h).a

    def forces(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
        """Forces at one point; see `physics_forces` for units, ranges and outputs."""
        _check_inputs(V, h, alpha, Q, eta, eta_dot, delta_e, phi)
        return _core_jit(self.vehicle, self.modes, self.table, V, h, alpha, Q, eta, eta_dot,
                         delta_e, phi)
