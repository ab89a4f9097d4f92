"""jaxhsv.atmosphere: U.S. Standard Atmosphere 1976 and Parker's exponential density model.

See ``docs/atmosphere.md``. Public API (docs/contract.md §2, docs/architecture.md):

- :func:`us76` -- US76 state (T degR, p psf, rho slug/ft^3, a ft/s, mu slug/(ft*s)) at a
  geometric altitude in ft.
- :func:`us76_regime` -- validity flags for :func:`us76` without evaluating it.
- :func:`exponential` -- Parker et al. (2007) exponential density.
- :func:`sutherland` -- Sutherland viscosity.
"""

from ._us76 import (
    H_MAX_FT as H_MAX_FT,
    H_MIN_FT as H_MIN_FT,
    AtmosphereState as AtmosphereState,
    exponential as exponential,
    geopotential_km as geopotential_km,
    sutherland as sutherland,
    us76 as us76,
    us76_regime as us76_regime,
)


__all__ = [
    "H_MAX_FT",
    "H_MIN_FT",
    "AtmosphereState",
    "exponential",
    "geopotential_km",
    "sutherland",
    "us76",
    "us76_regime",
]
