"""U.S. Standard Atmosphere 1976 (0-86 km) and Parker's exponential density model.

docs/contract.md §2. The seven lower layers of the 1976 standard are defined in *geopotential*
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
from .._compile.jit import compiled
from .._contracts.results import Regime
from .._contracts.safe import double_where
from .._contracts.validate import check_finite, check_range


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
# Python floats (not NumPy scalars), so jnp.where keeps the input dtype (float32 stays float32)
_H_BASE, _T_BASE, _LAPSE, _P_BASE = (
    tuple(float(v) for v in a) for a in (_H_BASE, _T_BASE, _LAPSE, _P_BASE)
)

# Valid range of the geometric altitude input [ft] (docs/contract.md §2; -5 km ... 86 km rounded
# inward).
H_MIN_FT = -16404.0
H_MAX_FT = 282152.0

# Unit conversions (exact, jaxhsv.units / NIST SP 811)
_KM_PER_FT = units.FT_TO_M / 1000.0
_RHO_SI_TO_US = 1.0 / units.SLUG_FT3_TO_KG_M3
_P_SI_TO_US = 1.0 / units.PSF_TO_PA

# Parker et al. (2007) exponential density model [parker], docs/contract.md §2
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
        mu: dynamic viscosity [slug/(ft*s)] (Sutherland's law, docs/contract.md §1).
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
        docs/contract.md §1; Sutherland (1893); White, *Viscous Fluid Flow*, 3rd ed., eq. 1-36 and
        Table 1-2 (the constants for air).
    """
    check_range("T_R", T_R, 0.0, None, lo_open=True, unit="degR")
    return _sutherland(T_R)


def _sutherland(T_R):
    T = _as_float(T_R)
    ok = T > 0
    Ts = double_where(ok, T, units.SUTHERLAND_T_REF)
    tr = Ts / units.SUTHERLAND_T_REF
    mu = (
        units.SUTHERLAND_MU_REF
        * tr
        * jnp.sqrt(tr)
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
        US76 eq. 18 with r0 = 6356.766 km (= 20,855,531 ft), docs/contract.md §2.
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


def _select_layer(H, dt):
    """Base altitude, temperature, lapse and pressure of the layer holding H [km'].

    A chain of six selects over the constant table (the layer is the last base <= H; below
    0 km' the first layer extends down to -5 km, US76). For a 7-entry table this is cheaper than
    a binary search plus gathers and fuses into one elementwise kernel.
    """
    Hb = jnp.full_like(H, _H_BASE[0])
    Tb = jnp.full_like(H, _T_BASE[0])
    L = jnp.full_like(H, _LAPSE[0])
    pb = jnp.full_like(H, _P_BASE[0])
    for k in range(1, len(_H_BASE)):  # static, 6 steps
        above = H >= _H_BASE[k]
        Hb = jnp.where(above, _H_BASE[k], Hb)
        Tb = jnp.where(above, _T_BASE[k], Tb)
        L = jnp.where(above, _LAPSE[k], L)
        pb = jnp.where(above, _P_BASE[k], pb)
    return Hb, Tb, L, pb


def _us76_si(H):
    """Molecular-scale T_M [K] and p [Pa] at geopotential altitude H [km'] (no range check).

    Hydrostatic equation integrated exactly in the layer (US76 eqs. 33a/33b):
    p = p_b exp(-(g0 M0/R*) q), q = ln(T_M/T_b)/L for L != 0 and (H - H_b)/T_b for L = 0.
    """
    Hb, Tb, L, pb = _select_layer(H, H.dtype)
    dH = H - Hb
    T = Tb + L * dH
    x = dH / Tb
    iso = L == 0
    # log1p(L x)/L -> x as L -> 0; the isothermal branch is selected exactly where L == 0 and
    # the other branch sees a safe L there (double where), so no NaN/inf reaches gradients.
    Ls = double_where(~iso, L, 1.0)
    q = jnp.where(iso, x, jnp.log1p(Ls * x) / Ls)
    p = pb * jnp.exp(-_GMR * q)
    return T, p


def _mass_ratio(z_km):
    """M/M0 by linear interpolation in US76 Table 8 (1 below 80 km, 0.5 km steps to 86 km)."""
    t = jnp.clip((z_km - float(_MRATIO_Z_KM[0])) / 0.5, 0.0, len(_MRATIO) - 1.0)
    k = jnp.clip(jnp.floor(t), 0, len(_MRATIO) - 2).astype(jnp.int32)
    tab = jnp.asarray(_MRATIO, z_km.dtype)
    r0 = jnp.take(tab, k)
    r1 = jnp.take(tab, k + 1)
    return r0 + (r1 - r0) * (t - k.astype(z_km.dtype))


@compiled(filter=False)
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
    ratio = _mass_ratio(z_km)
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
        docs/contract.md §2, whose check value is: 85,000 ft gives rho = 6.7434e-5 slug/ft^3,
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
        air-breathing hypersonic vehicle", JGCD 30(3), 2007 [parker]; docs/contract.md §2.
    """
    check_finite("h_ft", h_ft)
    h = _as_float(h_ft)
    return PARKER_RHO0 * jnp.exp(-(h - PARKER_H0) / PARKER_HS)
