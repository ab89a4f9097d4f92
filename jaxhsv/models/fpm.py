"""The physics-based model (first-principles model, FPM): paper section 2.2-2.3,
docs/contract.md §6-§7.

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
import operator

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import paper as _paper, units
from .._compile.fusion import materialise
from .._compile.jit import compiled
from .._contracts.results import INVALID, Regime, flag
from .._contracts.safe import double_where
from .._contracts.validate import check_finite, check_range, check_shape, is_concrete
from ..aero import (
    chavez_schmidt_integrals,
    chavez_schmidt_pressure,
    panel_skin_friction,
    piston_increment,
    plume_map,
    plume_state,
    rotate,
    skin_friction,
    state_from_turn,
    surface_velocity,
)
from ..gas._turn import turn_with_pair
from ..vehicle import Vehicle, canonical, validate
from ._breakdown import (
    ENGINE_KEYS as ENGINE_KEYS,
    SURFACE_NAMES as SURFACE_NAMES,
    FPMBreakdown,
    Freestream,
    SurfaceLoads,
)
from ._surfaces import Aftbody, Elevator, FlatPanels, Surfaces, _weights, build_surfaces, resolve
from .base import AbstractModel, Forces


#: Paper Table 1 ranges (the fitted COM's domain): variable -> (lo, hi) in SI-free units
#: (V ft/s, angles rad). Outside them a point gets the warning flag OUT_OF_TABLE1_RANGE.
TABLE1 = {
    **{k: _paper.TABLE1[k] for k in ("V", "alpha", "delta_e", "phi")},
    "eta": tuple(tuple(_paper.TABLE1[f"eta{i}"][j] for i in (1, 2, 3)) for j in (0, 1)),
    "eta_dot": tuple(tuple(_paper.TABLE1[f"eta_dot{i}"][j] for i in (1, 2, 3)) for j in (0, 1)),
}


def _cast(tree, dtype):
    return jax.tree_util.tree_map(
        lambda x: x.astype(dtype) if eqx.is_inexact_array(x) else x, tree)


def _mode_sum(phi, q):
    """sum_i phi[..., i] q_i over the 3 modes, written out: a contraction this small as a dot is
    a separate (slow) kernel in XLA:CPU, as a sum it fuses with its neighbours."""
    return sum(phi[..., i] * q[i] for i in range(q.shape[-1]))


def _fold0(a, op=operator.add):
    """``op``-reduction over the (short) leading axis, written out: a reduction this small is a
    kernel of its own in XLA:CPU (a YNNPACK reduce), a chain of slices fuses with its neighbours.
    ``op=operator.or_`` / ``operator.and_`` for flags."""
    return functools.reduce(op, [a[i] for i in range(a.shape[0])])


def _table1_flag(V, alpha, delta_e, phi, eta, eta_dot):
    t = TABLE1
    out = (
        (V < t["V"][0]) | (V > t["V"][1])
        | (alpha < t["alpha"][0]) | (alpha > t["alpha"][1])
        | (delta_e < t["delta_e"][0]) | (delta_e > t["delta_e"][1])
        | (phi < t["phi"][0]) | (phi > t["phi"][1])
        | _fold0(eta < jnp.asarray(t["eta"][0], eta.dtype), operator.or_)
        | _fold0(eta > jnp.asarray(t["eta"][1], eta.dtype), operator.or_)
        | _fold0(eta_dot < jnp.asarray(t["eta_dot"][0], eta.dtype), operator.or_)
        | _fold0(eta_dot > jnp.asarray(t["eta_dot"][1], eta.dtype), operator.or_)
    )
    return jnp.where(out, jnp.int32(Regime.OUT_OF_TABLE1_RANGE), jnp.int32(0))


class _Inputs(eqx.Module):
    V: jax.Array
    h: jax.Array
    alpha: jax.Array
    Q: jax.Array
    eta: jax.Array
    eta_dot: jax.Array
    delta_e: jax.Array
    phi: jax.Array


def _sanitise(V, h, alpha, Q, eta, eta_dot, delta_e, phi):
    """Inputs in one float dtype, non-finite points replaced by a nominal point (double where,
    so the valid points' gradients stay clean), and their regime flags."""
    from ..atmosphere import us76_regime

    dtype = jnp.result_type(V, h, alpha, Q, eta, eta_dot, delta_e, phi, jnp.float32)
    V, h, alpha, Q, delta_e, phi = (jnp.asarray(x, dtype) for x in (V, h, alpha, Q, delta_e, phi))
    eta = jnp.asarray(eta, dtype)
    eta_dot = jnp.asarray(eta_dot, dtype)
    finite = (_fold0(jnp.isfinite(jnp.stack([V, h, alpha, Q, delta_e, phi])), operator.and_)
              & _fold0(jnp.isfinite(eta), operator.and_)
              & _fold0(jnp.isfinite(eta_dot), operator.and_))
    regime = flag(~finite, Regime.NONFINITE_INPUT)
    nominal = (8000.0, 85000.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5)
    x = _Inputs(*(double_where(finite, v, s) for v, s in
                  zip((V, h, alpha, Q, eta, eta_dot, delta_e, phi), nominal)))
    regime = regime | jnp.asarray(us76_regime(x.h), jnp.int32)
    regime = regime | _table1_flag(x.V, x.alpha, x.delta_e, x.phi, x.eta, x.eta_dot)
    return x, regime, dtype


def _flat_loads(fp: FlatPanels, st, eps, p_inf, eta_dot, Q, opts, T_wall):
    """Loads of the three flat panels (batched over the leading surface axis).

    Returns dict rigid/unsteady/viscous -> (Fx, Fz, M (3,), N (3, 3)), and the negative-pressure
    flag of the piston increment."""
    normal = rotate(fp.normal, eps)
    tangent = rotate(fp.tangent, eps)
    out = {"rigid": resolve((st.p - p_inf)[:, None] * fp.G_sum, -normal)}
    neg_p = jnp.zeros((), bool)
    if opts.unsteady:
        w_dot = _mode_sum(fp.phi, eta_dot)  # (3, n)
        slope_rate = _mode_sum(fp.dphi, eta_dot)
        v = surface_velocity(w_dot, slope_rate, fp.offset, fp.x, fp.z,
                             Q if opts.rigid_rate_piston else None)
        dp = piston_increment(st.rho[:, None], st.a[:, None], v, normal[:, None, :])
        neg_p = jnp.any(st.p[:, None] + dp < 0)
        out["unsteady"] = resolve(jnp.einsum("kn,knc->kc", dp, fp.G), -normal)
    if opts.viscous:
        q_star, Cf = panel_skin_friction(st.p, st.T, st.M, st.V, fp.log10_s, T_wall, opts.friction)
        out["viscous"] = resolve(q_star[:, None] * jnp.einsum("kn,knc->kc", Cf, fp.G), tangent)
    return out, neg_p


def _aft_loads(af: Aftbody, p_e, T_e, M_e, p_inf, dtau2, eta_dot, Q, x_cg, opts, T_wall, n):
    """Loads of the plume-loaded aftbody (closed-form steady force and moment; plume-graded
    quadrature for N and the piston terms; fixed nodes for friction)."""
    dtype = p_e.dtype
    gam = units.GAMMA
    nrm = rotate(af.normal, dtau2)
    tng = rotate(af.tangent, dtau2)
    I0, I1 = chavez_schmidt_integrals(p_e, p_inf, af.L_a)
    Fx_r = -nrm[0] * I0 / af.cos_a
    Fz_r = -nrm[1] * I0 / af.cos_a
    M_r = -((af.z0 * nrm[0] - af.x0 * nrm[1]) * I0 + (-af.tan_a * nrm[0] + nrm[1]) * I1) / af.cos_a
    # plume-graded nodes in the axial coordinate s_h (their positions move with p_e / p_inf)
    s_h, W_h = plume_map(af.L_a, p_e / p_inf, n, dtype)
    W = W_h / af.cos_a
    xi = af.xi0 + s_h
    offset = af.z0 - s_h * af.tan_a  # zeta - z_cg (= body z) of the nodes
    x = x_cg - xi
    phi, dphi = af.table(xi)  # stored once, shared by G and the piston terms
    G = _weights(W, x, offset, offset, phi, dphi)
    p = chavez_schmidt_pressure(s_h, p_e, p_inf, af.L_a)
    _, _, _, N_r = resolve((p - p_inf) @ G, -nrm)
    out = {"rigid": (Fx_r, Fz_r, M_r, N_r)}
    neg_p = jnp.zeros((), bool)
    if opts.unsteady:
        st = plume_state(p, p_e, T_e, M_e, gam)
        v = surface_velocity(_mode_sum(phi, eta_dot), _mode_sum(dphi, eta_dot), offset, x, offset,
                             Q if opts.rigid_rate_piston else None)
        dp = piston_increment(st.rho, st.a, v, nrm)
        neg_p = jnp.any(p + dp < 0)
        out["unsteady"] = resolve(dp @ G, -nrm)
    if opts.viscous:
        pf = chavez_schmidt_pressure(af.s_f * af.cos_a, p_e, p_inf, af.L_a)
        fst = plume_state(pf, p_e, T_e, M_e, gam)
        tau, _, _ = skin_friction(fst.p, fst.T, fst.M, fst.V, af.s_f, T_wall, opts.friction)
        out["viscous"] = resolve(tau @ af.G_f, tng)
    return out, neg_p


def _elevator_loads(el: Elevator, st_lo, st_up, angle, opts, T_wall):
    """Loads of the elevator plate at ``angle`` = delta_e + dtau2 to the body x axis."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    n_low = jnp.stack([s, c])  # lower face outward normal, body axes
    t_body = jnp.stack([-c, s])

    def res(Q0, Q1, d):
        # node sums Q0 = sum q W, Q1 = sum q W s; x_j = x_h - s_j c, z_j = z_h + s_j s
        Fx, Fz = d[0] * Q0, d[1] * Q0
        M = d[0] * (el.z_h * Q0 + s * Q1) - d[1] * (el.x_h * Q0 - c * Q1)
        return Fx, Fz, M

    dpl = st_lo.p - st_up.p  # both faces: -(p_lo - p_inf) n_low - (p_up - p_inf)(-n_low)
    out = {"rigid": res(dpl * el.W_sum, dpl * el.Ws_sum, -n_low)}
    if opts.viscous:
        q_l, Cf_l = panel_skin_friction(st_lo.p, st_lo.T, st_lo.M, st_lo.V, el.log10_s, T_wall,
                                        opts.friction)
        q_u, Cf_u = panel_skin_friction(st_up.p, st_up.T, st_up.M, st_up.V, el.log10_s, T_wall,
                                        opts.friction)
        Ws = el.W * el.s
        out["viscous"] = res(q_l * (Cf_l @ el.W) + q_u * (Cf_u @ el.W),
                             q_l * (Cf_l @ Ws) + q_u * (Cf_u @ Ws), t_body)
    return out


def _forces_core(model, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
    """The physics-based model at one point, as a pipeline of named stages (module docstring)."""
    from ..atmosphere import us76
    from ..propulsion._scramjet import _core as engine

    x, regime, dtype = _sanitise(V, h, alpha, Q, eta, eta_dot, delta_e, phi)
    veh = _cast(model.vehicle, dtype)
    sf = _cast(model.surfaces, dtype)
    opts = veh.options
    gam = units.GAMMA
    zero = jnp.zeros((), dtype)

    # --- freestream ---------------------------------------------------------------------------
    atm = materialise(us76(x.h))
    p_inf, T_inf = atm.p, atm.T
    M_inf = x.V / atm.a
    subsonic = M_inf <= 1.0
    regime = regime | flag(subsonic, Regime.SUBSONIC)
    M_inf = double_where(~subsonic, M_inf, 8.0)
    qbar = 0.5 * atm.rho * x.V * x.V

    # --- flexible rotations (eqs. 6-7, 28) ----------------------------------------------------
    dtau1 = _mode_sum(sf.Phi1, x.eta)
    dtau2 = _mode_sum(sf.Phi2, x.eta)

    # --- steady inviscid states: one vectorised turn for every flat face ----------------------
    # upper, forebody, nacelle underside, elevator lower (windward) and upper (leeward) face
    d_fb = veh.tau_1L + x.alpha + dtau1
    d_el = x.alpha + x.delta_e + dtau2
    # (the elevator's two faces, +-d_el, share one shock and one expansion: turn_with_pair)
    turns = turn_with_pair(M_inf, jnp.stack([veh.tau_1U - x.alpha - dtau1, d_fb,
                                             x.alpha + sf.eps_n]), d_el[None], gamma=gam)
    st = materialise(state_from_turn(turns, p_inf, T_inf, gam))
    regime = regime | _fold0(st.regime, operator.or_)

    # --- engine (paper section 2.3, docs/contract.md §7); the bow shock is the forebody's turn --
    bow = jax.tree_util.tree_map(lambda a: a[1], turns)
    eng = engine(M_inf, p_inf, T_inf, d_fb, x.phi, veh.L_f, veh.tau_1L + dtau1, veh.h_i, veh.A_d,
                 veh.A_n, veh.eta_c, veh.f_st, veh.H_f, jnp.asarray(gam, dtype), bow=bow)
    eng = materialise(eng)
    eng_regime = jnp.asarray(eng.regime, jnp.int32)
    regime = regime | eng_regime
    eng_ok = (eng_regime & int(INVALID)) == 0
    p_e = double_where(eng_ok, eng.p_e, 2.0 * p_inf)
    T_e = double_where(eng_ok, eng.T_e, 2.0 * T_inf)
    M_e = double_where(eng_ok, eng.M_e, 2.0)

    # --- surface loads (steady gauge pressure, linear piston increment, skin friction) --------
    take = lambda a, i: jax.tree_util.tree_map(lambda v: v[i], a)
    flat, neg_flat = _flat_loads(sf.flat, take(st, slice(0, 3)),
                                 jnp.stack([dtau1, dtau1, zero]), p_inf, x.eta_dot, x.Q, opts,
                                 veh.T_wall)
    aft, neg_aft = _aft_loads(sf.aft, p_e, T_e, M_e, p_inf, dtau2, x.eta_dot, x.Q, veh.x_cg,
                              opts, veh.T_wall, int(opts.n_nodes))
    elev = _elevator_loads(sf.elev, take(st, 3), take(st, 4), x.delta_e + dtau2, opts,
                           veh.T_wall)

    # --- per-surface breakdown (SURFACE_NAMES order) and generalised forces (eq. 24) ----------
    cats = ("rigid", "unsteady", "viscous")
    arr = {}
    N_gen = jnp.zeros((3,), dtype)
    for c in cats:
        if c in flat:
            fx, fz, m, nf = flat[c]
            ax, az, am, na = aft[c]
            N_gen = N_gen + _fold0(nf) + na
        else:
            fx = fz = m = jnp.zeros((3,), dtype)
            ax = az = am = zero
        ex, ez, em = elev.get(c, (zero, zero, zero))
        arr[c] = tuple(jnp.concatenate([a, jnp.stack([b, e])])
                       for a, b, e in ((fx, ax, ex), (fz, az, ez), (m, am, em)))
    el = sf.elev
    Fe_x = sum(arr[c][0][4] for c in cats)
    Fe_z = sum(arr[c][1][4] for c in cats)
    N_gen = N_gen + Fe_z * el.phi_h + Fe_x * el.d_h * el.dphi_h

    # --- totals (eq. 17, 23; docs/contract.md §6.4) ---------------------------------------------
    Fx_t = sum(_fold0(arr[c][0]) for c in cats)
    Fz_t = sum(_fold0(arr[c][1]) for c in cats)
    M_aero = sum(_fold0(arr[c][2]) for c in cats)
    thrust = eng.thrust
    M_thrust = sf.z_thrust * thrust
    ca, sa = jnp.cos(x.alpha), jnp.sin(x.alpha)
    L = Fx_t * sa - Fz_t * ca
    D = -Fx_t * ca - Fz_t * sa
    M = M_aero + M_thrust

    regime = regime | flag(neg_flat | neg_aft, Regime.NEGATIVE_PRESSURE)
    bad = (regime & int(INVALID)) != 0

    def nanify(v):
        return jnp.where(bad, jnp.nan, v) if eqx.is_inexact_array(v) else v

    breakdown = FPMBreakdown(
        Fx=Fx_t, Fz=Fz_t, M_aero=M_aero, M_thrust=M_thrust, dtau1=dtau1, dtau2=dtau2,
        p_surface=jnp.stack([st.p[0], st.p[1], st.p[2], p_e, st.p[3]]),
        p_elevator_upper=st.p[4],
        freestream=Freestream(mach=M_inf, qbar=qbar, p_inf=p_inf, T_inf=T_inf),
        **{c: SurfaceLoads(*arr[c]) for c in cats},
        engine=eng,
    )
    breakdown = jax.tree_util.tree_map(nanify, breakdown)
    return Forces(L=nanify(L), D=nanify(D), T=nanify(thrust), M=nanify(M), N=nanify(N_gen),
                  regime=regime, breakdown=breakdown)


_core_jit = compiled(_forces_core, kind="point")


def _build_impl(vehicle):
    """Modes and precomputed surfaces of a vehicle (one compiled program per vehicle options)."""
    from ..structure import modes

    md = modes(vehicle.structure, 3)
    return md, build_surfaces(vehicle, md)


# Inlined under a trace (gradients w.r.t. the vehicle); with concrete input served from the
# CLI's program store when it is on (jaxhsv._compile.aot), else one compiled program.
_build = compiled(_build_impl, kind="point", store_name="fpm_build")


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


def _canonical_inputs(*args):
    """The flight-condition arguments as arrays with a fixed jit signature.

    ``equinox.filter_jit`` holds a Python float static, so ``forces(..., Q=0.0, ...)`` would
    compile the whole model again for every new value, and a weakly typed array is a signature
    of its own. Python scalars, lists/tuples (``eta=(0, 0, 0)``) and weakly typed arrays become
    strongly typed arrays of the arguments' common float dtype (``jnp.result_type``: the strong
    arrays' dtype, else JAX's default float), which is the dtype they would have been promoted
    to anyway. Strongly typed arrays are passed through untouched; under a trace nothing is done
    (the model is inlined there and has no signature of its own).
    """
    if any(isinstance(a, jax.core.Tracer) for a in args):
        return args
    # lists / tuples count as Python scalars (weak), as they would inside the model
    dtype = jnp.result_type(float, *[a for a in args if not isinstance(a, (list, tuple))])

    def fix(a):
        if isinstance(a, (bool, np.generic, np.ndarray)):
            return a  # NumPy values are dynamic, strongly typed arguments already
        if (isinstance(a, (int, float, list, tuple))
                or (isinstance(a, jax.Array) and a.aval.weak_type)):
            return jnp.asarray(a, dtype)
        return a

    return tuple(fix(a) for a in args)


def physics_forces(vehicle: Vehicle, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
    """Forces, moment and generalised forces of the physics-based model at one point.

    Args:
        vehicle: `jaxhsv.vehicle.Vehicle` (its ``options`` switch the unsteady and viscous
            effects, docs/contract.md §6.4; with eta = eta_dot = 0 and viscous off this is the
            rigid steady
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
        all surface tractions; eta_ddot_i = ... + N_i), regime (int32 flags), breakdown
        (`jaxhsv.models.FPMBreakdown`: rigid / unsteady / viscous `SurfaceLoads` per surface
        in `SURFACE_NAMES` order, the engine and its stations, dtau1, dtau2 [rad], the
        freestream). Invalid points are NaN.

    Raises:
        ValueError: concrete out-of-range / non-finite / wrongly shaped arguments.

    Source: paper sections 2.2-2.3, docs/contract.md §6-§7; derivations in docs/model.md.
    jit-compiled
    (one compilation per vehicle options and dtype); vmap over the flight-condition arguments.
    """
    _check_inputs(V, h, alpha, Q, eta, eta_dot, delta_e, phi)
    if not isinstance(vehicle, Vehicle):
        raise ValueError(f"vehicle must be a jaxhsv.vehicle.Vehicle; got {type(vehicle).__name__}")
    return _physics_jit(canonical(vehicle),
                        *_canonical_inputs(V, h, alpha, Q, eta, eta_dot, delta_e, phi))


@compiled(kind="point")
def _physics_jit(vehicle, V, h, alpha, Q, eta, eta_dot, delta_e, phi):
    md, sf = _build(vehicle)
    return _forces_core(PhysicsModel(vehicle, _parts=(md, sf)), V, h, alpha, Q, eta, eta_dot,
                        delta_e, phi)


class PhysicsModel(AbstractModel):
    """The physics-based model as an `AbstractModel` (n_modes = 3).

    ``__init__`` computes, once, everything that depends only on the vehicle: the beam's modes
    and the `jaxhsv.models._surfaces.Surfaces` (panel normals, quadrature nodes, mode shapes at
    the nodes and the load weights). They are arrays built by JAX operations from the vehicle's
    fields, so building the model inside a traced function keeps gradients w.r.t. every vehicle
    parameter. Change a parameter by building a new model from the changed vehicle (an
    ``eqx.tree_at`` on ``model.vehicle`` would leave the precomputed fields stale).

    Attributes:
        vehicle: the `Vehicle`.
        modes: `jaxhsv.structure.Modes` of its beam.
        surfaces: `jaxhsv.models._surfaces.Surfaces` (vehicle-only precomputation).
    """

    vehicle: Vehicle
    modes: eqx.Module
    surfaces: Surfaces
    n_modes = 3

    def __init__(self, vehicle: Vehicle, _parts=None):
        if not isinstance(vehicle, Vehicle):
            raise ValueError(
                f"vehicle must be a jaxhsv.vehicle.Vehicle; got {type(vehicle).__name__}")
        # Python-float or weakly typed leaves (e.g. from eqx.tree_at) would make every program
        # of the model compile again for this vehicle; canonical() makes them plain arrays.
        vehicle = canonical(vehicle)
        # eqx.tree_at variants skip Vehicle.__check_init__: check a concrete vehicle here, so a
        # bad parameter is a clear error now rather than non-finite forces later (tracers pass).
        validate(vehicle)
        self.vehicle = vehicle
        self.modes, self.surfaces = _build(vehicle) if _parts is None else _parts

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
        return _core_jit(self, *_canonical_inputs(V, h, alpha, Q, eta, eta_dot, delta_e, phi))
