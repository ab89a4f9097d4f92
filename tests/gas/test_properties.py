"""Property-based tests (hypothesis) of the gas-dynamics primitives and the atmosphere:
invariants that must hold at every admissible point, not only at the tabulated ones.

Each property is a physical law or an exact identity of the relations (NACA Report 1135; US76),
so the expected values come from the physics, not from the code under test.
"""

import math

import numpy as np
import pytest


hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings, strategies as st  # noqa: E402

from jaxhsv import Regime  # noqa: E402
from jaxhsv.atmosphere import H_MAX_FT, H_MIN_FT, sutherland, us76  # noqa: E402
from jaxhsv.gas import (  # noqa: E402
    inverse_prandtl_meyer,
    isentropic,
    mach_from_area_ratio,
    max_deflection,
    normal_shock,
    nu_max,
    oblique_shock,
    prandtl_meyer,
    rayleigh,
    rayleigh_mach,
)
from jaxhsv.units import R_AIR  # noqa: E402


# Jitted primitives on scalars: ~1 ms an example; no deadline (the first call compiles).
PROPS = settings(max_examples=150, deadline=None, derandomize=True)

gammas = st.floats(1.1, 1.67)
supersonic = st.floats(1.0, 30.0)


def f(x):
    return float(np.asarray(x))


def entropy_rise(p_ratio, T_ratio, gamma):
    """(s2 - s1)/R of a calorically perfect gas."""
    return gamma / (gamma - 1.0) * math.log(T_ratio) - math.log(p_ratio)


@PROPS
@given(M1=supersonic, gamma=gammas)
def test_normal_shock_second_law(M1, gamma):
    s = normal_shock(M1, gamma=gamma)
    ds = entropy_rise(f(s.p_ratio), f(s.T_ratio), gamma)
    # Entropy never falls, total pressure never rises, and the two say the same thing:
    # ds/R = -ln(p02/p01) (adiabatic, so T0 is constant).
    assert ds >= -1e-12
    assert f(s.p0_ratio) <= 1.0 + 1e-14
    assert ds == pytest.approx(-math.log(f(s.p0_ratio)), abs=1e-11, rel=1e-9)
    # Subsonic behind the shock (sonic only for the Mach wave M1 = 1), compression.
    assert f(s.M2) <= 1.0 + 1e-14
    if M1 > 1.0 + 1e-6:
        assert f(s.M2) < 1.0
    assert f(s.p_ratio) >= 1.0 - 1e-14 and f(s.rho_ratio) >= 1.0 - 1e-14
    assert f(s.rho_ratio) < (gamma + 1.0) / (gamma - 1.0)  # strong-shock density limit
    # Ideal gas: p2/p1 = (rho2/rho1)(T2/T1).
    assert f(s.p_ratio) == pytest.approx(f(s.rho_ratio) * f(s.T_ratio), rel=1e-12)


@PROPS
@given(M1=st.floats(1.05, 25.0), frac=st.floats(0.0, 0.999), gamma=gammas)
def test_oblique_shock_wave_angle_and_second_law(M1, frac, gamma):
    theta = frac * f(max_deflection(M1, gamma=gamma))
    s = oblique_shock(M1, theta, gamma=gamma)
    assert bool(s.valid) and int(s.regime) == 0
    beta = f(s.beta)
    # Between the Mach angle (theta = 0) and 90 deg (the normal shock), and above theta.
    assert math.asin(1.0 / M1) - 1e-12 <= beta <= math.pi / 2 + 1e-12
    assert beta >= theta - 1e-12
    ds = entropy_rise(f(s.p_ratio), f(s.T_ratio), gamma)
    assert ds >= -1e-12 and f(s.p0_ratio) <= 1.0 + 1e-14
    # Normal component subsonic behind the shock; the oblique shock is the normal shock of
    # Mn1 = M1 sin(beta).
    assert f(s.M2) * math.sin(beta - theta) <= 1.0 + 1e-12
    n = normal_shock(max(M1 * math.sin(beta), 1.0), gamma=gamma)
    assert f(s.p_ratio) == pytest.approx(f(n.p_ratio), rel=1e-9)
    assert f(s.M2) <= M1 * (1 + 1e-12) and (theta < 1e-6 or f(s.M2) < M1)  # theta -> 0: Mach wave


@PROPS
@given(M1=st.floats(1.05, 25.0), excess=st.floats(1e-6, 0.5), gamma=gammas)
def test_oblique_shock_beyond_max_deflection_is_flagged_nan(M1, excess, gamma):
    theta = f(max_deflection(M1, gamma=gamma)) * (1.0 + excess)
    s = oblique_shock(M1, theta, gamma=gamma)
    assert not bool(s.valid)
    assert int(s.regime) & int(Regime.DETACHED_SHOCK)
    assert math.isnan(f(s.beta)) and math.isnan(f(s.p_ratio))


@PROPS
@given(M=st.floats(1.0, 200.0), gamma=gammas)
def test_prandtl_meyer_round_trip_and_bounds(M, gamma):
    nu = f(prandtl_meyer(M, gamma=gamma))
    assert 0.0 <= nu < f(nu_max(gamma))
    M_back = f(inverse_prandtl_meyer(nu, gamma=gamma))
    # Compare in nu (dM/dnu is infinite at M = 1), and in M away from the sonic point.
    assert f(prandtl_meyer(M_back, gamma=gamma)) == pytest.approx(nu, rel=1e-11, abs=1e-14)
    if M > 1.01:
        assert M_back == pytest.approx(M, rel=1e-9)


@PROPS
@given(M1=st.floats(1.0, 50.0), dM=st.floats(1e-3, 10.0), gamma=gammas)
def test_prandtl_meyer_increasing(M1, dM, gamma):
    assert f(prandtl_meyer(M1 + dM, gamma=gamma)) > f(prandtl_meyer(M1, gamma=gamma))


@PROPS
@given(M=st.floats(1.0, 30.0), gamma=gammas)
def test_area_ratio_round_trip(M, gamma):
    A = f(isentropic(M, gamma=gamma).A_Astar)
    assert A >= 1.0 - 1e-14
    M_back = f(mach_from_area_ratio(max(A, 1.0), gamma=gamma))
    assert M_back >= 1.0
    assert f(isentropic(M_back, gamma=gamma).A_Astar) == pytest.approx(A, rel=1e-11)
    if M > 1.01:
        assert M_back == pytest.approx(M, rel=1e-9)


@PROPS
@given(M=st.floats(0.01, 20.0), gamma=gammas)
def test_rayleigh_invariants(M, gamma):
    r = rayleigh(M, gamma=gamma)
    p, T, T0, p0 = f(r.p_pstar), f(r.T_Tstar), f(r.T0_T0star), f(r.p0_p0star)
    # Conservation across heat addition in a constant-area duct, written with the returned
    # ratios to the sonic state (u/u* = M sqrt(T/T*), rho/rho* = (p/p*)/(T/T*)):
    assert (p / T) * M * math.sqrt(T) == pytest.approx(1.0, rel=1e-12)  # mass: rho u
    assert p * (1.0 + gamma * M * M) == pytest.approx(1.0 + gamma, rel=1e-12)  # momentum
    stag = (1.0 + 0.5 * (gamma - 1.0) * M * M) / (0.5 * (gamma + 1.0))
    assert T0 == pytest.approx(T * stag, rel=1e-12)  # energy: T0 = T (1 + (g-1)/2 M^2)
    assert p0 == pytest.approx(p * stag ** (gamma / (gamma - 1.0)), rel=1e-12)
    assert T0 <= 1.0 + 1e-14  # the sonic state has the largest T0 (thermal choking)
    M_back = f(rayleigh_mach(T0, supersonic=M > 1.0, gamma=gamma))
    if abs(M - 1.0) > 0.01:  # dM/dT0 is infinite at M = 1
        assert M_back == pytest.approx(M, rel=1e-8)


altitudes = st.floats(H_MIN_FT, H_MAX_FT)


@PROPS
@given(h1=altitudes, dh=st.floats(1.0, H_MAX_FT - H_MIN_FT))
def test_atmosphere_pressure_and_density_fall_with_altitude(h1, dh):
    h2 = min(h1 + dh, H_MAX_FT)
    if h2 - h1 < 1.0:
        return
    lo, hi = us76(h1), us76(h2)
    assert f(lo.p) > f(hi.p) > 0.0
    assert f(lo.rho) > f(hi.rho) > 0.0


# US76's gas constant R*/M0 (8314.32 J/(kmol K) / 28.9644 kg/kmol) in ft^2/(s^2 degR); the
# rounded R_air of docs/contract.md §2 = 1716.49 differs from it by 4e-5.
R_US76 = 8314.32 / 28.9644 / 0.3048**2 / 1.8


@PROPS
@given(h=st.floats(H_MIN_FT, 80000.0 / 0.3048))  # below 80 km T is the molecular temperature
def test_atmosphere_state_is_an_ideal_gas(h):
    s = us76(h)
    T = f(s.T)
    assert 300.0 < T < 600.0  # degR: US76 stays between 336 and 490 degR here
    # p = rho R T and a = sqrt(gamma R T) (US76 eqs. 42 and 50).
    assert f(s.p) == pytest.approx(f(s.rho) * R_US76 * T, rel=1e-9)
    assert f(s.a) == pytest.approx(math.sqrt(1.4 * R_US76 * T), rel=1e-9)
    assert R_US76 == pytest.approx(R_AIR, rel=5e-5)
    assert int(s.regime) == 0


@PROPS
@given(T1=st.floats(100.0, 3000.0), dT=st.floats(1e-3, 1000.0))
def test_sutherland_viscosity_rises_with_temperature(T1, dT):
    assert f(sutherland(T1 + dT)) > f(sutherland(T1)) > 0.0
