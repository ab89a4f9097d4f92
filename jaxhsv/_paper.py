"""Numbers printed in the paper that several modules use, in internal units (one copy only)."""

from . import units


#: Paper Table 1: the variable ranges of the curve fits (V ft/s, angles rad, eta in
#: ft*slug^0.5, eta_dot per s). Order matters: sampling designs follow it.
TABLE1 = {
    "V": (7500.0, 11000.0),
    "alpha": (-5.0 * units.DEG, 5.0 * units.DEG),
    "delta_e": (-10.0 * units.DEG, 10.0 * units.DEG),
    "phi": (0.05, 1.5),
    "eta1": (-0.3, 0.4),
    "eta2": (-0.03, 0.04),
    "eta3": (-0.003, 0.004),
    "eta_dot1": (-3.0, 4.0),
    "eta_dot2": (-0.3, 0.4),
    "eta_dot3": (-0.03, 0.04),
}
