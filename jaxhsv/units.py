"""Physical constants and unit conversions, each with its source on the same line.

US customary units throughout (ft, slug, s, lbf, degR), as in the Bolender-Doman literature
(docs/contract.md §1). Everything here is a plain Python float so that importing the package never
creates a JAX array (which would fix its dtype before the user enables x64).
"""

import math


# --- base physical constants (docs/contract.md §1, [ours, standard]) ----------------------------
G0 = 32.174  # ft/s^2, standard gravity 9.80665 m/s^2 / 0.3048
G_PARKER = 32.17  # ft/s^2, gravity used by Parker et al. (2007) COM [parker]
R_AIR = 1716.49  # ft*lbf/(slug*degR), specific gas constant of air
GAMMA = 1.4  # ratio of specific heats, calorically perfect air
CP_AIR = GAMMA * R_AIR / (GAMMA - 1.0)  # ft*lbf/(slug*degR), c_p = gamma R/(gamma-1)
BTU_TO_FT_LBF = 778.169  # ft*lbf per BTU (International Table BTU)
SLUG_TO_LBM = 32.174  # lbm per slug (g0 in ft/s^2)

# Sutherland's law mu = MU_REF (T/T_REF)^1.5 (T_REF + S)/(T + S) (docs/contract.md §1)
SUTHERLAND_MU_REF = 3.584e-7  # slug/(ft*s)  (= 1.716e-5 Pa*s)
SUTHERLAND_T_REF = 491.67  # degR (273.15 K)
SUTHERLAND_S = 198.72  # degR (110.4 K)

# --- exact conversions (NIST SP 811) -----------------------------------------------------------
FT_TO_M = 0.3048  # m per ft, exact by definition (NIST SP 811)
M_TO_FT = 1.0 / FT_TO_M
RANKINE_TO_KELVIN = 5.0 / 9.0  # K per degR, exact
KELVIN_TO_RANKINE = 9.0 / 5.0
LBF_TO_N = 4.4482216152605  # N per lbf, exact (NIST SP 811)
SLUG_TO_KG = LBF_TO_N / FT_TO_M  # kg per slug = lbf*s^2/ft = 14.593902937...
PSF_TO_PA = LBF_TO_N / FT_TO_M**2  # Pa per lbf/ft^2 = 47.880258980...
SLUG_FT3_TO_KG_M3 = SLUG_TO_KG / FT_TO_M**3  # kg/m^3 per slug/ft^3 = 515.3788184...
SLUG_FT_S_TO_PA_S = SLUG_TO_KG / FT_TO_M  # Pa*s per slug/(ft*s) = 47.880258980...

DEG = math.pi / 180.0  # rad per degree
RAD = 180.0 / math.pi  # degrees per radian


def deg2rad(x):
    """Degrees to radians (works on floats, NumPy and JAX arrays)."""
    return x * DEG


def rad2deg(x):
    """Radians to degrees (works on floats, NumPy and JAX arrays)."""
    return x * RAD


def ft_to_m(x):
    """Feet to metres."""
    return x * FT_TO_M


def m_to_ft(x):
    """Metres to feet."""
    return x * M_TO_FT
