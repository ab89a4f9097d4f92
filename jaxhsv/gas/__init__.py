"""jaxhsv.gas: gas-dynamics primitives of a calorically perfect gas (docs/contract.md §3).

All functions are elementwise (any shapes that broadcast), jit/vmap/grad-safe, keep the input
dtype, take ``gamma`` (default 1.4) as a keyword, and use radians. See ``docs/gas.md`` for the
formulas, sources, which entry points raise on concrete bad input and which only flag, and the
regime codes.
"""

from ._isentropic import (
    IsentropicRatios as IsentropicRatios,
    isentropic as isentropic,
    mach_from_area_ratio as mach_from_area_ratio,
)
from ._piston import piston_full as piston_full, piston_linear as piston_linear
from ._prandtl_meyer import (
    Expansion as Expansion,
    expansion as expansion,
    inverse_prandtl_meyer as inverse_prandtl_meyer,
    nu_max as nu_max,
    prandtl_meyer as prandtl_meyer,
)
from ._rayleigh import (
    RayleighRatios as RayleighRatios,
    rayleigh as rayleigh,
    rayleigh_mach as rayleigh_mach,
    rayleigh_mach_regime as rayleigh_mach_regime,
)
from ._shocks import (
    NormalShock as NormalShock,
    ObliqueShock as ObliqueShock,
    deflection_from_wave_angle as deflection_from_wave_angle,
    max_deflection as max_deflection,
    max_deflection_wave_angle as max_deflection_wave_angle,
    normal_shock as normal_shock,
    oblique_shock as oblique_shock,
)
from ._turn import TurnResult as TurnResult, turn as turn


__all__ = [
    "IsentropicRatios",
    "isentropic",
    "mach_from_area_ratio",
    "piston_full",
    "piston_linear",
    "Expansion",
    "expansion",
    "inverse_prandtl_meyer",
    "nu_max",
    "prandtl_meyer",
    "RayleighRatios",
    "rayleigh",
    "rayleigh_mach",
    "rayleigh_mach_regime",
    "NormalShock",
    "ObliqueShock",
    "deflection_from_wave_angle",
    "max_deflection",
    "max_deflection_wave_angle",
    "normal_shock",
    "oblique_shock",
    "TurnResult",
    "turn",
]
