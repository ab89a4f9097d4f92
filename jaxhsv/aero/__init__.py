"""jaxhsv.aero: inviscid panels, unsteady piston terms, viscous friction (docs/contract.md §6)."""

from ._inviscid import (
    SurfaceState as SurfaceState,
    chavez_schmidt_integrals as chavez_schmidt_integrals,
    chavez_schmidt_pressure as chavez_schmidt_pressure,
    moment as moment,
    panel_state as panel_state,
    plume_state as plume_state,
    rotate as rotate,
    state_from_turn as state_from_turn,
)
from ._piston import piston_increment as piston_increment, surface_velocity as surface_velocity
from ._quadrature import (
    gauss_legendre01 as gauss_legendre01,
    plume_map as plume_map,
    sqrt_map as sqrt_map,
)
from ._viscous import (
    eckert_temperature as eckert_temperature,
    panel_skin_friction as panel_skin_friction,
    skin_friction as skin_friction,
    sutherland_mu as sutherland_mu,
)


__all__ = [
    "SurfaceState",
    "chavez_schmidt_integrals",
    "chavez_schmidt_pressure",
    "moment",
    "panel_state",
    "plume_state",
    "rotate",
    "state_from_turn",
    "piston_increment",
    "surface_velocity",
    "gauss_legendre01",
    "plume_map",
    "sqrt_map",
    "eckert_temperature",
    "panel_skin_friction",
    "skin_friction",
    "sutherland_mu",
]
