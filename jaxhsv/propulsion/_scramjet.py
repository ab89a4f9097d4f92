"""Quasi-one-dimensional scramjet: mass capture, inlet, diffuser, Rayleigh combustor, nozzle.

docs/contract.md §7 and the paper's section 2.3 (eq. 25). The chain, station by station::

    inf --bow shock (delta_fb)--> 1 --cowl shock (tau_1L)--> 2 --diffuser A_d--> 3
        --Rayleigh heat addition dT0--> 4 --nozzle A_n--> e

Everything is written for one point and is elementwise, so ``jax.vmap`` batches it. The modelling
choices (lip placement, effective internal areas, delta_fb < 0) are explained in
``docs/propulsion.md``.
"""

import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import gas, units
from .._compile.fusion import materialise
from .._compile.jit import compiled
from .._contracts.results import Regime, flag
from .._contracts.safe import double_where
from .._contracts.validate import check_range


#: Station labels, in the order of the last axis of :class:`Stations` arrays.
STATION_NAMES = ("inf", "1", "2", "3", "4", "e")

#: Engine parameters of the Bolender-Doman reference vehicle, as plain Python floats (no JAX array
#: is created at import). Tags as in docs/contract.md: [lit] literature-quoted, not verified;
#: [ours] ours.
LITERATURE_ENGINE = {
    "L_f": 47.0,  # ft, forebody length nose -> inlet (docs/contract.md §4) [lit]
    "tau_1L": 6.2 * units.DEG,  # rad, lower forebody angle (docs/contract.md §4) [lit]
    "h_i": 3.5,  # ft, inlet height (docs/contract.md §4) [lit]
    "A_d": 1.0,  # diffuser exit/inlet area ratio (docs/contract.md §4) [lit]
    "A_n": 6.35,  # internal nozzle exit/inlet area ratio (docs/contract.md §4) [lit]
    "eta_c": 0.9,  # combustion efficiency [ours]: a typical scramjet value, calibrated later
    "f_st": 0.0291,  # stoichiometric fuel/air mass ratio of H2-air (docs/contract.md §7) [lit]
    "H_f": 51500.0,  # BTU/lbm, heating value of H2 (docs/contract.md §7) [lit]
}


class Stations(eqx.Module):
    """Flow state at the engine stations, last axis ordered as :data:`STATION_NAMES`.

    Attributes (each shape ``(..., 6)``):
        M: Mach number [-].
        p: static pressure [psf].
        T: static temperature [degR].
        p0: total pressure [psf].
        T0: total temperature [degR].
        rho: density [slug/ft^3].
        V: speed [ft/s].
        A: stream-tube height per unit span [ft] (station ``inf``: the captured height; station 1:
            the stream tube behind the bow shock, normal to its flow; stations 2..e: the effective
            internal areas, see ``docs/propulsion.md``).
    """

    M: jax.Array
    p: jax.Array
    T: jax.Array
    p0: jax.Array
    T0: jax.Array
    rho: jax.Array
    V: jax.Array
    A: jax.Array


class EngineResult(eqx.Module):
    """Result of :func:`scramjet_engine` for one point (fields gain leading axes under vmap).

    Attributes:
        mdot: captured air mass flow per unit span [slug/(s*ft)].
        capture_height: captured freestream stream-tube height, normal to the freestream [ft].
        thrust: thrust per unit span along the engine axis, paper eq. 25 [lbf/ft].
        p_e, T_e, M_e, V_e, rho_e: nozzle-exit pressure [psf], temperature [degR], Mach [-],
            speed [ft/s], density [slug/ft^3].
        A_e: nozzle-exit height per unit span [ft] (= A_n * A_d * A_2, effective areas).
        A_2: effective diffuser-entry height mdot/(rho_2 V_2) [ft].
        inlet_fill: A_2 / h_i [-]; 1 when the cowl shock lands exactly on the inlet shoulder.
        x_lip: axial position of the cowl lip aft of the nose, along the engine axis [ft].
        beta_bow: bow-shock (or, for delta_fb <= 0, Mach-wave) angle to the freestream [rad].
        stations: :class:`Stations` (inf, 1, 2, 3, 4, e).
        delta_T0: total-temperature rise in the combustor [degR].
        T0_ratio_to_choking: the required T0_4/T0* on the station-3 Rayleigh line [-]; > 1 means
            thermal choking (kept finite as a diagnostic even where the point is invalid).
        phi_choke: equivalence ratio at which the combustor would just choke [-] (inf if never).
        regime: int32 bit-or of :class:`jaxhsv.Regime` flags (0 = ok).
    """

    mdot: jax.Array
    capture_height: jax.Array
    thrust: jax.Array
    p_e: jax.Array
    T_e: jax.Array
    M_e: jax.Array
    V_e: jax.Array
    rho_e: jax.Array
    A_e: jax.Array
    A_2: jax.Array
    inlet_fill: jax.Array
    x_lip: jax.Array
    beta_bow: jax.Array
    stations: Stations
    delta_T0: jax.Array
    T0_ratio_to_choking: jax.Array
    phi_choke: jax.Array
    regime: jax.Array

    @property
    def valid(self):
        """True where no invalidating regime flag is set and the thrust is finite."""
        from .._contracts.results import INVALID

        return ((self.regime & int(INVALID)) == 0) & jnp.isfinite(self.thrust)


# ----------------------------------------------------------------------------------------------
# helpers


def _heat_per_unit_mass(H_f):
    """Fuel heating value BTU/lbm -> ft*lbf/slug (units.BTU_TO_FT_LBF, units.SLUG_TO_LBM)."""
    return H_f * (units.BTU_TO_FT_LBF * units.SLUG_TO_LBM)


def _delta_T0(phi, eta_c, f_st, H_f, cp):
    """docs/contract.md §7: dT0 = eta_c phi f_st H_f / (c_p (1 + phi f_st)) [degR]."""
    return eta_c * phi * f_st * _heat_per_unit_mass(H_f) / (cp * (1.0 + phi * f_st))


def _phi_for_delta_T0(dT, eta_c, f_st, H_f, cp):
    """Inverse of :func:`_delta_T0` in phi; +inf where dT0 can never be reached."""
    q = eta_c * _heat_per_unit_mass(H_f)
    den = f_st * (q - cp * dT)
    ok = den > 0
    return jnp.where(ok, cp * dT / double_where(ok, den, 1.0), jnp.inf)


def _bow(M_inf, delta_fb, gamma):
    """Station 1 ratios and the wave angle that bounds the captured stream tube.

    delta_fb > 0: weak oblique shock. delta_fb <= 0: Prandtl-Meyer expansion through |delta_fb|;
    the wave on the lip is then the leading Mach wave asin(1/M_inf), which is also the
    delta_fb -> 0+ limit of the weak shock, so the capture height is continuous (``gas.turn``
    returns exactly this wave angle in ``.beta``).
    """
    t = gas.turn(M_inf, delta_fb, gamma=gamma)
    return t, t.beta


def _core(M_inf, p_inf, T_inf, delta_fb, phi, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma,
          bow=None):
    """The engine chain; ``bow`` is an optional `jaxhsv.gas.TurnResult` of the freestream turned
    by ``delta_fb`` that the caller has already computed (the physics-based model's forebody
    panel is exactly that turn), so the model's graph holds one copy of it, not two."""
    args = (M_inf, p_inf, T_inf, delta_fb, phi, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma)
    dtype = jnp.result_type(*args)
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)
    args = jnp.broadcast_arrays(*[jnp.asarray(a, dtype) for a in args])

    finite = functools.reduce(jnp.logical_and, [jnp.isfinite(a) for a in args])
    # Non-finite points are evaluated at a harmless nominal point and masked at the end, so that
    # their gradients stay finite (double where).
    nominal = (
        8.0,
        46.35,
        400.42,
        6.78 * units.DEG,
        0.5,
        47.0,
        6.2 * units.DEG,
        3.5,
        1.0,
        6.35,
        0.9,
        0.0291,
        51500.0,
        1.4,
    )
    # one kernel boundary for the sanitised inputs (jaxhsv._compile.fusion: otherwise the isfinite chain
    # over all 14 arguments is recomputed inside every kernel of the engine)
    (M_inf, p_inf, T_inf, delta_fb, phi, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma,
     finite) = materialise([double_where(finite, a, s) for a, s in zip(args, nominal)] + [finite])

    # Domain guards that are not the gas functions' business (bad values => NaN + flag).
    supersonic_inf = M_inf > 1.0
    M_inf = double_where(supersonic_inf, M_inf, 8.0)
    regime = flag(~finite, Regime.NONFINITE_INPUT) | flag(~supersonic_inf, Regime.SUBSONIC)
    # phi < 0 is heat removal: small negative values would give finite, plausible-looking
    # numbers, large ones fall off the Rayleigh branch; either way the point is outside the model.
    regime = regime | flag(phi < 0.0, Regime.NEGATIVE_FUEL)

    R = units.R_AIR
    cp = gamma * R / (gamma - 1.0)

    def state(M, p, T):
        """(T0, p0, rho, V) from a static state (isentropic stagnation)."""
        isen = gas.isentropic(M, gamma=gamma)
        return T / isen.T_T0, p / isen.p_p0, p / (R * T), M * jnp.sqrt(gamma * R * T)

    # --- freestream ---------------------------------------------------------------------------
    T0_inf, p0_inf, rho_inf, V_inf = state(M_inf, p_inf, T_inf)

    # --- station 1: bow shock / expansion over the forebody -----------------------------------
    if bow is None:
        bow, beta_w = _bow(M_inf, delta_fb, gamma)
    else:
        beta_w = bow.beta
    regime = regime | bow.regime.astype(jnp.int32)
    M1 = bow.M2
    ok1 = jnp.isfinite(M1) & (M1 > 1.0)
    M1 = double_where(ok1, M1, 6.0)
    p1 = p_inf * double_where(ok1, bow.p_ratio, 1.0)
    T1 = T_inf * double_where(ok1, bow.T_ratio, 1.0)
    # turn() flags its own failures (detached, Prandtl-Meyer limit); a weak shock close to
    # detachment can also leave station 1 subsonic, which no supersonic inlet can swallow.
    sub1 = ~ok1 & (bow.regime == 0)
    regime = regime | flag(sub1, Regime.SUBSONIC | Regime.INLET_UNSTART)
    # NaN values of an invalid point must not reach products whose other factor carries the
    # gradient (0 * NaN = NaN in reverse mode): sanitise them too.
    beta_w = double_where(ok1, beta_w, 0.3)
    T0_1, p0_1, rho_1, V_1 = state(M1, p1, T1)

    # --- mass capture (translating cowl, shock on lip) ----------------------------------------
    # Engine frame: x along the engine axis from the nose, z down. The forebody ramp falls at
    # tau_1L to the axis and ends at (L_f, L_f tan tau_1L). The cowl lip sits h_i below the ramp
    # end (the inlet height, normal to the engine axis) and translates axially so that it stays on
    # the bow shock, which lies at psi = beta_w - delta_fb + tau_1L below the engine axis.
    z_lip = L_f * jnp.tan(tau_1L) + h_i
    psi = beta_w - delta_fb + tau_1L
    x_lip = z_lip / jnp.tan(psi)
    capture_height = z_lip * jnp.sin(beta_w) / jnp.sin(psi)
    mdot = rho_inf * V_inf * capture_height

    # --- station 2: cowl (inlet) shock turning the flow back parallel to the engine axis -------
    # tau_1L >= 0 always, so this is an oblique shock (a Mach wave at tau_1L = 0).
    cowl = gas.oblique_shock(M1, tau_1L, gamma=gamma)
    M2 = cowl.M2
    ok2 = cowl.valid & jnp.isfinite(M2) & (M2 > 1.0)
    cowl_regime = cowl.regime.astype(jnp.int32)
    regime = regime | cowl_regime | flag(~ok2, Regime.INLET_UNSTART)
    M2 = double_where(ok2, M2, 5.0)
    p2 = p1 * double_where(ok2, cowl.p_ratio, 1.0)
    T2 = T1 * double_where(ok2, cowl.T_ratio, 1.0)
    T0_2, p0_2, rho_2, V_2 = state(M2, p2, T2)
    A_2 = mdot / (rho_2 * V_2)

    # --- station 3: isentropic diffuser, A3/A2 = A_d, supersonic branch -----------------------
    isen2 = gas.isentropic(M2, gamma=gamma)
    a3 = A_d * isen2.A_Astar
    ok3 = a3 > 1.0
    regime = regime | flag(~ok3, Regime.INLET_UNSTART)
    M3 = gas.mach_from_area_ratio(double_where(ok3, a3, 2.0), gamma=gamma)
    isen3 = gas.isentropic(M3, gamma=gamma)
    T0_3, p0_3 = T0_2, p0_2
    T3 = T0_3 * isen3.T_T0
    p3 = p0_3 * isen3.p_p0
    rho_3 = p3 / (R * T3)
    V_3 = M3 * jnp.sqrt(gamma * R * T3)

    # --- station 4: constant-area frictionless heat addition (Rayleigh line, supersonic) ------
    ray3 = gas.rayleigh(M3, gamma=gamma)
    T0_star = T0_3 / ray3.T0_T0star
    delta_T0 = _delta_T0(phi, eta_c, f_st, H_f, cp)
    T0_4 = T0_3 + delta_T0
    ratio4 = T0_4 / T0_star
    phi_choke = _phi_for_delta_T0(T0_star - T0_3, eta_c, f_st, H_f, cp)
    ok4 = ratio4 <= 1.0
    regime = regime | flag(~ok4, Regime.THERMAL_CHOKING)
    # Below (gamma^2-1)/gamma^2 the supersonic branch has M -> inf; reachable only with heat
    # removal (phi < 0 inside jit), which is flagged NEGATIVE_FUEL above.
    on_branch = ratio4 > (gamma * gamma - 1.0) / (gamma * gamma)
    ok4s = ok4 & on_branch
    r4s = double_where(ok4s, ratio4, 0.5 * (1.0 + (gamma * gamma - 1.0) / (gamma * gamma)))
    M4 = gas.rayleigh_mach(r4s, supersonic=True, gamma=gamma)
    ray4 = gas.rayleigh(M4, gamma=gamma)
    p4 = p3 * ray4.p_pstar / ray3.p_pstar
    T4 = T3 * ray4.T_Tstar / ray3.T_Tstar
    p0_4 = p0_3 * ray4.p0_p0star / ray3.p0_p0star
    rho_4 = p4 / (R * T4)
    V_4 = M4 * jnp.sqrt(gamma * R * T4)

    # --- exit e: isentropic internal nozzle, Ae/A4 = A_n, supersonic branch -------------------
    isen4 = gas.isentropic(M4, gamma=gamma)
    ae = A_n * isen4.A_Astar
    oke = ae >= 1.0
    regime = regime | flag(~oke, Regime.SUBSONIC)
    M_e = gas.mach_from_area_ratio(double_where(oke, ae, 2.0), gamma=gamma)
    isene = gas.isentropic(M_e, gamma=gamma)
    T_e = T0_4 * isene.T_T0
    p_e = p0_4 * isene.p_p0
    T0_e, p0_e, rho_e, V_e = state(M_e, p_e, T_e)

    A_3 = A_d * A_2
    A_e = A_n * A_3
    A_1 = mdot / (rho_1 * V_1)

    # --- thrust, paper eq. 25 ----------------------------------------------------------------
    thrust = mdot * (V_e - V_inf) + (p_e - p_inf) * A_e

    from .._contracts.results import INVALID

    bad = ((regime & int(INVALID)) != 0) | ~on_branch

    def nan(x):
        return jnp.where(bad, jnp.asarray(jnp.nan, dtype), x)

    def stack(*xs):
        return nan(jnp.stack(xs, axis=-1))

    st = Stations(
        M=stack(M_inf, M1, M2, M3, M4, M_e),
        p=stack(p_inf, p1, p2, p3, p4, p_e),
        T=stack(T_inf, T1, T2, T3, T4, T_e),
        p0=stack(p0_inf, p0_1, p0_2, p0_3, p0_4, p0_e),
        T0=stack(T0_inf, T0_1, T0_2, T0_3, T0_4, T0_e),
        rho=stack(rho_inf, rho_1, rho_2, rho_3, rho_4, rho_e),
        V=stack(V_inf, V_1, V_2, V_3, V_4, V_e),
        A=stack(capture_height, A_1, A_2, A_3, A_3, A_e),
    )
    diag_ok = finite & supersonic_inf & ok1 & ok2 & ok3
    return EngineResult(
        mdot=nan(mdot),
        capture_height=nan(capture_height),
        thrust=nan(thrust),
        p_e=nan(p_e),
        T_e=nan(T_e),
        M_e=nan(M_e),
        V_e=nan(V_e),
        rho_e=nan(rho_e),
        A_e=nan(A_e),
        A_2=nan(A_2),
        inlet_fill=nan(A_2 / h_i),
        x_lip=nan(x_lip),
        beta_bow=nan(beta_w),
        stations=st,
        delta_T0=nan(delta_T0),
        T0_ratio_to_choking=jnp.where(diag_ok, ratio4, jnp.asarray(jnp.nan, dtype)),
        phi_choke=jnp.where(diag_ok, phi_choke, jnp.asarray(jnp.nan, dtype)),
        regime=regime,
    )


_core_jit = compiled(_core, filter=False)


def _validate(
    M_inf, p_inf, T_inf, delta_fb, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma, phi=None
):
    check_range("M_inf", M_inf, 1.0, None, lo_open=True)
    check_range("p_inf", p_inf, 0.0, None, lo_open=True, unit="psf")
    check_range("T_inf", T_inf, 0.0, None, lo_open=True, unit="degR")
    check_range(
        "delta_fb", delta_fb, -0.5 * math.pi, 0.5 * math.pi, lo_open=True, hi_open=True, unit="rad"
    )
    if phi is not None:
        check_range("phi", phi, 0.0, None)
    check_range("L_f", L_f, 0.0, None, lo_open=True, unit="ft")
    check_range("tau_1L", tau_1L, 0.0, 0.5 * math.pi, hi_open=True, unit="rad")
    check_range("h_i", h_i, 0.0, None, lo_open=True, unit="ft")
    check_range("A_d", A_d, 0.0, None, lo_open=True)
    check_range("A_n", A_n, 0.0, None, lo_open=True)
    check_range("eta_c", eta_c, 0.0, 1.0)
    check_range("f_st", f_st, 0.0, None, lo_open=True)
    check_range("H_f", H_f, 0.0, None, lo_open=True, unit="BTU/lbm")
    check_range("gamma", gamma, 1.0, None, lo_open=True)


def scramjet_engine(
    M_inf, p_inf, T_inf, delta_fb, phi, *, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma=1.4
) -> EngineResult:
    """Quasi-one-dimensional scramjet of docs/contract.md §7: capture, inlet, combustor, nozzle,
    thrust.

    Chain: bow shock by ``delta_fb`` (station 1) -> cowl shock turning the flow by ``tau_1L`` back
    parallel to the engine axis (2) -> isentropic diffuser A3/A2 = A_d (3) -> constant-area
    frictionless heat addition on the supersonic Rayleigh branch (4) -> isentropic internal nozzle
    Ae/A4 = A_n (e). Thrust per unit span (paper eq. 25)::

        T = mdot (V_e - V_inf) + (p_e - p_inf) A_e,   mdot = rho_inf V_inf h_capture

    with the captured height from the shock-on-lip translating cowl (``docs/propulsion.md``):
    the lip lies ``h_i`` below the forebody end, normal to the engine axis, on the bow shock, so
    ``h_capture = (L_f tan tau_1L + h_i) sin(beta) / sin(beta - delta_fb + tau_1L)`` [ours, from
    the geometry of the paper's section 2 / docs/contract.md §7]. Internal areas are the effective
    ones that conserve mass exactly: A_2 = mdot/(rho_2 V_2), A_3 = A_d A_2, A_e = A_n A_3 [ours].

    Args:
        M_inf: freestream Mach number [-], > 1.
        p_inf: freestream static pressure [psf], > 0.
        T_inf: freestream static temperature [degR], > 0.
        delta_fb: forebody turning angle tau_1L + alpha + dtau_1 [rad]
            (docs/contract.md §1, §6.1);
            > 0 a bow shock, <= 0 a Prandtl-Meyer expansion bounded by the Mach wave; must stay
            below the detachment angle.
        phi: fuel equivalence ratio [-], >= 0 (0 = no heat addition).
        L_f: forebody length nose -> inlet along the engine axis [ft], > 0 (docs/contract.md §4).
        tau_1L: angle of the forebody ramp to the engine axis [rad], in [0, pi/2); the cowl
            shock turns the flow by this angle (paper section 2.3: inflow parallel to the body
            axis). Pass the rigid tau_1L for an engine frame that rotates with the bent forebody,
            or tau_1L + dtau_1 for an engine axis fixed to the rigid body (docs/propulsion.md).
        h_i: inlet height, cowl lip below the forebody end normal to the engine axis [ft], > 0.
        A_d: diffuser exit/inlet area ratio [-], > 0.
        A_n: internal nozzle exit/inlet area ratio [-], > 0.
        eta_c: combustion efficiency [-], in [0, 1].
        f_st: stoichiometric fuel/air mass ratio [-], > 0 (0.0291 for H2-air, docs/contract.md §7).
        H_f: fuel heating value [BTU/lbm], > 0 (51,500 for H2, docs/contract.md §7).
        gamma: ratio of specific heats [-], > 1 (calorically perfect gas, docs/contract.md §1).

    Returns:
        :class:`EngineResult`. Invalid points (``jaxhsv.is_valid(regime)`` False: thermal
        choking, inlet unstart, detached shock, Prandtl-Meyer limit, subsonic freestream,
        non-finite input) carry NaN in every physical output and their flags in ``regime``.

    Raises:
        ValueError: for concrete out-of-range or non-finite arguments (names the argument, its
            value and the valid range). Traced arguments are not checked; they get flags instead.

    References:
        Paper section 2.3 and eq. 25; docs/contract.md §7; Rayleigh and isentropic relations
        (NACA Report 1135); Bolender & Doman (2007) for the shock-on-lip translating cowl.
    """
    _validate(
        M_inf, p_inf, T_inf, delta_fb, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma, phi=phi
    )
    return _core_jit(
        M_inf, p_inf, T_inf, delta_fb, phi, L_f, tau_1L, h_i, A_d, A_n, eta_c, f_st, H_f, gamma
    )


def _phi_max_core(M_inf, T_inf, delta_fb, tau_1L, A_d, eta_c, f_st, H_f, gamma):
    args = (M_inf, T_inf, delta_fb, tau_1L, A_d, eta_c, f_st, H_f, gamma)
    dtype = jnp.result_type(*args)
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)
    one = jnp.ones((), dtype)
    # Reuse the engine chain: phi only enters downstream of station 3, so phi = 0 gives T0_3 and
    # the Rayleigh line of station 3. p_inf, L_f, h_i, A_n do not affect the choking limit.
    r = _core(
        M_inf,
        1000.0 * one,
        T_inf,
        delta_fb,
        0.0 * one,
        47.0 * one,
        tau_1L,
        3.5 * one,
        A_d,
        6.35 * one,
        eta_c,
        f_st,
        H_f,
        gamma,
    )
    return r.phi_choke


_phi_max_jit = compiled(_phi_max_core, filter=False)


def max_phi_before_choking(
    M_inf,
    p_inf,
    T_inf,
    delta_fb,
    *,
    tau_1L,
    A_d,
    eta_c,
    f_st,
    H_f,
    gamma=1.4,
    L_f=None,
    h_i=None,
    A_n=None,
):
    """Largest equivalence ratio before the combustor thermally chokes (closed form).

    With station-3 Mach M3 (after bow shock, cowl shock and diffuser), the Rayleigh line has
    T0* = T0_3 / (T0/T0*)(M3); choking starts when T0_3 + dT0(phi) = T0*, and dT0(phi) of
    docs/contract.md §7 inverts in closed form::

        phi_max = c_p dT / (f_st (eta_c H_f - c_p dT)),   dT = T0* - T0_3

    (``+inf`` when eta_c H_f <= c_p dT: no phi chokes). ``scramjet_engine`` flags
    THERMAL_CHOKING exactly for phi > phi_max.

    Args:
        M_inf: freestream Mach number [-], > 1.
        p_inf: freestream static pressure [psf], > 0; does not affect the result (accepted so the
            call mirrors :func:`scramjet_engine`).
        T_inf: freestream static temperature [degR], > 0.
        delta_fb: forebody turning angle [rad] (as in :func:`scramjet_engine`).
        tau_1L: lower forebody angle [rad], cowl-shock turning angle.
        A_d: diffuser area ratio [-].
        eta_c: combustion efficiency [-], in [0, 1].
        f_st: stoichiometric fuel/air ratio [-].
        H_f: fuel heating value [BTU/lbm].
        gamma: ratio of specific heats [-].
        L_f, h_i, A_n: ignored (the limit does not depend on them); accepted so that the same
            keyword set as :func:`scramjet_engine` can be passed.

    Returns:
        phi_max [-], same dtype as the inputs; NaN (inside jit) where the inlet is invalid.

    References:
        Rayleigh-line relations (NACA Report 1135; Anderson, Modern Compressible Flow, ch. 3);
        docs/contract.md §7 for dT0(phi).
    """
    del L_f, h_i, A_n
    _validate(M_inf, p_inf, T_inf, delta_fb, 1.0, tau_1L, 1.0, A_d, 1.0, eta_c, f_st, H_f, gamma)
    return _phi_max_jit(M_inf, T_inf, delta_fb, tau_1L, A_d, eta_c, f_st, H_f, gamma)
