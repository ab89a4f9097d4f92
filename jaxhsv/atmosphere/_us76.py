"""U.S. Standard Atmosphere 1976 (0-86 km) and Parker's exponential density model.

SPEC section 2. The seven lower layers of the 1976 standard are defined in *geopotential*
altitude H by a base temperature and a constant lapse rate; pressure follows from the
hydrostatic equation integrated exactly in each layer. The base pressures below are computed
once from those definitions (NumPy, at import, so no JAX array is created) and agree with the
published table (U.S. Standard Atmosphere 1976, NOAA-S/T 76-1562, Table 4) to the digits given.

The implementation works in SI internally (the standard's own units and constants) and converts
the results to US customary units with the exact factors of :mod:`jaxhsv.units`.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import units
from .._results import Regime
from .._safe import double_where
from .._validate import check_finite, check_range


# --- US76 constants (NOAA-S/T 76-1562, section 1.2) ---------------------------------------------
G0_SI = 9.80665  # m/s^2, standard gravity (US76 Table 2)
M0 = 28.9644  # kg/kmol, sea-level mean molecular weight (US76 Table 2)
R_STAR = 8.31432e3  # J/(kmol*K), universal gas constant as defined by US76 (Table 2)
R0_KM = 6356.766  # km, effective Earth radius for the geopotential conversion (US76 eq. 18)
GAMMA_AIR = 1.4  # ratio of specific heats used for the speed of sound (US76 eq. 50)
P_SL = 101325.0  # Pa, sea-level pressure (US76 Table 2)
R_SPECIFIC_SI = R_STAR / M0  # J/(kg*K) = 287.0531..., R*/M0 (US76 eq. 42)
# Hydrostatic constant g0*M0/R* in K/km (1/km per K): 34.1632...
_GMR = G0_SI * M0 / R_STAR * 1.0e3

# Layer table (US76 Table 4): base geopotential altitude [km'], base temperature [K], lapse [K/km']
_H_BASE = np.array([0.0, 11.0, 20.0, 32.0, 47.0, 51.0, 71.0])
_T_BASE = np.array([288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65])
_LAPSE = np.array([-6.5, 0.0, 1.0, 2.8, 0.0, -2.8, -2.0])
_H_TOP_KM = 84.8520  # km', geopotential top of the table (86 km geometric, US76 Table 4)

# Molecular-weight ratio M/M0 from 80 to 86 km geometric in 0.5 km steps (US76 Table 8),
# interpolated linearly (US76 section 1.2.5). Below 80 km M = M0. Only the kinetic temperature
# T = T_M (M/M0) (and through it the viscosity) depends on it; p, rho and a are functions of the
# molecular-scale temperature T_M alone (US76 eqs. 23, 42, 50). Values transcribed from US76
# Table 8 as reproduced by independent implementations; the last one agrees with M7/M0 of
# US76 Appendix A (0.99957908).
_MRATIO_Z_KM = np.arange(80.0, 86.01, 0.5)
_MRATIO = np.array(
    [1.0, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
     0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579]
)  # fmt: skip


def _base_pressures():
    """Pressure at the base of each layer [Pa], integrated from sea level in float64 NumPy."""
    p = [P_SL]
    for i in range(len(_H_BASE) - 1):
        dH = _H_BASE[i + 1] - _H_BASE[i]
        Tb, L = _T_BASE[i], _LAPSE[i]
        if L == 0.0:
            p.append(p[-1] * math.exp(-_GMR * dH / Tb))
        else:
            p.append(p[-1] * (Tb / (Tb + L * dH)) ** (_GMR / L))
    return np.array(p)


_P_BASE = _base_pressures()
# Per-layer exponent g0 M0/(R* L); isothermal layers get a harmless placeholder (not used there).
_EXPONENT = np.where(_LAPSE != 0.0, _GMR / np.where(_LAPSE != 0.0, _LAPSE, 1.0), 0.0)
_LAPSE_SAFE = np.where(_LAPSE != 0.0, _LAPSE, 1.0)

# Valid range of the geometric altitude input [ft] (SPEC section 2; -5 km ... 86 km rounded inward).
H_MIN_FT = -16404.0
H_MAX_FT = 282152.0

# Unit conversions (exact, jaxhsv.units / NIST SP 811)
_KM_PER_FT = units.FT_TO_M / 1000.0
_RHO_SI_TO_US = 1.0 / units.SLUG_FT3_TO_KG_M3
_P_SI_TO_US = 1.0 / units.PSF_TO_PA

# Parker et al. (2007) exponential density model [parker], SPEC section 2
PARKER_RHO0 = 6.7429e-5  # slug/ft^3
PARKER_H0 = 85000.0  # ft
PARKER_HS = 21358.8  # ft


class AtmosphereState(eqx.Module):
    """Standard-atmosphere state at one (or a batch of) geometric altitude(s).

    Attributes:
        T: static temperature [degR].
        p: static pressure [lbf/ft^2].
        rho: density [slug/ft^3].
        a: speed of sound [ft/s].
        mu: dynamic viscosity [slug/(ft*s)] (Sutherland's law, SPEC section 1).
        regime: int32 ``jaxhsv.Regime`` flags: ``ATMOSPHERE_RANGE`` outside
            [-16,404 ft, 282,152 ft] (then every field is NaN), ``NONFINITE_INPUT`` for NaN/inf.
    """

    T: jax.Array
    p: jax.Array
    rho: jax.Array
    a: jax.Array
    mu: jax.Array
    regime: jax.Array


def _as_float(x):
    x = jnp.asarray(x)
    if not jnp.issubdtype(x.dtype, jnp.floating):
        x = x.astype(jnp.result_type(float))
    return x


def sutherland(T_R):
    """Dynamic viscosity of air by Sutherland's law.

    mu = mu_ref (T/T_ref)^(3/2) (T_ref + S)/(T + S), with mu_ref = 3.584e-7 slug/(ft*s)
    (1.716e-5 Pa*s), T_ref = 491.67 degR, S = 198.72 degR.

    Args:
        T_R: static temperature [degR], T > 0 (any shape, float32 or float64).

    Returns:
        Dynamic viscosity [slug/(ft*s)], same shape and dtype as ``T_R``; NaN for T <= 0.

    Raises:
        ValueError: concrete ``T_R`` that is non-finite or <= 0.

    References:
        SPEC section 1; Sutherland (1893); White, *Viscous Fluid Flow*, 3rd ed., eq. 1-36 and
        Table 1-2 (the constants for air).
    """
    check_range("T_R", T_R, 0.0, None, lo_open=True, unit="degR")
    return _sutherland(T_R)


def _sutherland(T_R):
    T = _as_float(T_R)
    ok = T > 0
    Ts = double_where(ok, T, units.SUTHERLAND_T_REF)
    mu = (
        units.SUTHERLAND_MU_REF
        * (Ts / units.SUTHERLAND_T_REF) ** 1.5
        * (units.SUTHERLAND_T_REF + units.SUTHERLAND_S)
        / (Ts + units.SUTHERLAND_S)
    )
    return jnp.where(ok, mu, jnp.nan)


def geopotential_km(h_ft):
    """Geopotential altitude H [km'] of a geometric altitude h [ft]: H = r0 h/(r0 + h).

    Args:
        h_ft: geometric altitude [ft].

    Returns:
        Geopotential altitude [km'] (same dtype).

    References:
        US76 eq. 18 with r0 = 6356.766 km (= 20,855,531 ft), SPEC section 2.
    """
    z = _as_float(h_ft) * _KM_PER_FT
    return R0_KM * z / (R0_KM + z)


def us76_regime(h_ft):
    """Validity flags of :func:`us76` at ``h_ft`` [ft]: int32, ``Regime.ATMOSPHERE_RANGE``
    outside [-16,404, 282,152] ft, ``Regime.NONFINITE_INPUT`` for NaN/inf, 0 otherwise.
    Never raises (usable inside jit)."""
    h = _as_float(h_ft)
    finite = jnp.isfinite(h)
    out = finite & ((h < H_MIN_FT) | (h > H_MAX_FT))
    return jnp.where(finite, 0, int(Regime.NONFINITE_INPUT)).astype(jnp.int32) | jnp.where(
        out, int(Regime.ATMOSPHERE_RANGE), 0
    ).astype(jnp.int32)


def _us76_si(H):
    """T [K] and p [Pa] at geopotential altitude H [km'] (any float dtype, no range check)."""
    dt = H.dtype
    hb = jnp.asarray(_H_BASE, dt)
    # Layer index: the last base <= H; below 0 km' the first layer extends down (US76 to -5 km).
    i = jnp.clip(jnp.searchsorted(hb, H, side="right") - 1, 0, len(_H_BASE) - 1)
    Hb = jnp.take(hb, i)
    Tb = jnp.take(jnp.asarray(_T_BASE, dt), i)
    L = jnp.take(jnp.asarray(_LAPSE, dt), i)
    pb = jnp.take(jnp.asarray(_P_BASE, dt), i)
    dH = H - Hb
    T = Tb + L * dH
    gradient_layer = jnp.take(jnp.asarray(_LAPSE != 0.0), i)
    # Both branches evaluated on safe inputs (double where): the power law with a placeholder
    # lapse in isothermal layers keeps its base positive, so neither branch leaks NaN/inf.
    Ls = jnp.take(jnp.asarray(_LAPSE_SAFE, dt), i)
    expo = jnp.take(jnp.asarray(_EXPONENT, dt), i)
    Tg = double_where(gradient_layer, T, Tb + Ls * dH)
    Tg = jnp.where(Tg > 0, Tg, Tb)
    p_grad = pb * (Tb / Tg) ** expo
    p_iso = pb * jnp.exp(-_GMR * dH / Tb)
    p = jnp.where(gradient_layer, p_grad, p_iso)
    return T, p


@jax.jit
def _us76_unchecked(h_ft):
    h = _as_float(h_ft)
    regime = us76_regime(h)
    bad = regime != 0
    hs = double_where(~bad, h, 0.0)  # safe altitude where invalid, so gradients stay finite
    H = geopotential_km(hs)
    T_K, p_Pa = _us76_si(H)  # T_K is the molecular-scale temperature T_M
    rho_SI = p_Pa / (R_SPECIFIC_SI * T_K)
    a_SI = jnp.sqrt(GAMMA_AIR * R_SPECIFIC_SI * T_K)
    # kinetic temperature above 80 km (US76 eq. 22); p, rho, a use T_M (see _MRATIO)
    z_km = hs * _KM_PER_FT
    dt = T_K.dtype
    ratio = jnp.interp(z_km, jnp.asarray(_MRATIO_Z_KM, dt), jnp.asarray(_MRATIO, dt))
    T_R = T_K * ratio * units.KELVIN_TO_RANKINE
    mu = _sutherland(T_R)

    def nan(x):
        return jnp.where(bad, jnp.nan, x)

    return AtmosphereState(
        T=nan(T_R),
        p=nan(p_Pa * _P_SI_TO_US),
        rho=nan(rho_SI * _RHO_SI_TO_US),
        a=nan(a_SI * units.M_TO_FT),
        mu=nan(mu),
        regime=regime,
    )


def us76(h_ft):
    """U.S. Standard Atmosphere 1976 at geometric altitude ``h_ft``.

    Geometric altitude is converted to geopotential altitude with r0 = 6356.766 km, the layer is
    found in the seven-layer 0-84.852 km' table (base temperatures and lapse rates of US76
    Table 4) and the hydrostatic equation is integrated exactly in that layer with
    g0 = 9.80665 m/s^2, M0 = 28.9644 kg/kmol, R* = 8.31432 J/(mol*K). Density is p M0/(R* T),
    the speed of sound sqrt(1.4 R* T/M0), viscosity Sutherland's law (:func:`sutherland`).
    Above 80 km the kinetic temperature is T_M M/M0 with the molecular-weight ratio of US76
    Table 8 (at most 4.2e-4 below T_M, at 86 km); p, rho and a depend on T_M only.
    The result is continuous across the layer boundaries and differentiable (one-sided
    derivatives of T jump where the lapse rate does, as in the standard itself).

    Args:
        h_ft: geometric altitude [ft], valid -16,404 ft (-5 km) to 282,152 ft (86 km). Any
            shape; float32 in gives float32 out, float64 gives float64.

    Returns:
        :class:`AtmosphereState` with ``T`` (kinetic temperature) [degR], ``p`` [psf], ``rho`` [slug/ft^3],
        ``a`` [ft/s], ``mu`` [slug/(ft*s)] and ``regime`` (int32 flags). Under jit, points
        outside the valid range are NaN with ``Regime.ATMOSPHERE_RANGE`` set.

    Raises:
        ValueError: ``h_ft`` is concrete and non-finite or outside the valid range.

    References:
        U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), sections 1.2-1.3, Table 4;
        SPEC section 2. Check value (SPEC): 85,000 ft gives rho = 6.7434e-5 slug/ft^3,
        a = 980.95 ft/s, T = 400.42 degR, p = 46.350 psf.
    """
    check_range("h_ft", h_ft, H_MIN_FT, H_MAX_FT, unit="ft")
    return _us76_unchecked(h_ft)


def exponential(h_ft):
    """Exponential density model of Parker et al.'s control-oriented model.

    rho(h) = rho0 exp(-(h - h0)/hs) with rho0 = 6.7429e-5 slug/ft^3, h0 = 85,000 ft,
    hs = 21,358.8 ft.

    Args:
        h_ft: geometric altitude [ft]. The fit is meant for roughly 70,000-135,000 ft (the
            Parker model's flight envelope) but the formula is evaluated for any finite h.

    Returns:
        Density [slug/ft^3], same shape and dtype as ``h_ft``.

    Raises:
        ValueError: ``h_ft`` is concrete and non-finite.

    References:
        Parker, Serrani, Yurkovich, Bolender, Doman, "Control-oriented modeling of an
        air-breathing hypersonic vehicle", JGCD 30(3), 2007 [parker]; SPEC section 2.
    """
    check_finite("h_ft", h_ft)
    h = _as_float(h_ft)
    return PARKER_RHO0 * jnp.exp(-(h - PARKER_H0) / PARKER_HS)
