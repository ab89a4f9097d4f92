"""Typed breakdown of the physics-based model's forces (`Forces.breakdown` of `PhysicsModel`).

Shapes below are for one flight condition; under ``jax.vmap`` every array gains the batch axes
in front. Units: US customary per unit span (docs/contract.md §1), body axes x forward, z down,
moments about the CG nose-up positive.

The surface arrays keep the surfaces on their last axis (`SURFACE_NAMES` order) so sums over
the surfaces stay one array operation; each surface is also reachable by name
(``f.breakdown.rigid.forebody.Fx``). ``FPMBreakdown.as_dict`` gives the flat names the golden
files and the CLI's JSON use (``Fx_rigid``, ``engine_mdot``, ``engine_station_p``, ...).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from ..propulsion._scramjet import EngineResult
from .base import Breakdown


#: Surface order of the last axis of the per-surface arrays (`SurfaceLoads`, ``p_surface``).
SURFACE_NAMES = ("upper", "forebody", "nacelle", "aftbody", "elevator")

#: Scalar fields of the engine's `jaxhsv.propulsion.EngineResult` in the flat view, names
#: ``engine_<name>``.
ENGINE_KEYS = ("mdot", "capture_height", "thrust", "p_e", "T_e", "M_e", "V_e", "rho_e", "A_e",
               "delta_T0", "T0_ratio_to_choking", "phi_choke")

#: Station fields of `jaxhsv.propulsion.Stations` in the breakdown, flat names
#: ``engine_station_<name>``.
STATION_KEYS = ("M", "p", "T", "p0", "T0", "rho", "V", "A")

#: Load categories of the breakdown, flat-name suffixes ``Fx_<category>`` etc.
LOAD_CATEGORIES = ("rigid", "unsteady", "viscous")


class SurfaceLoad(eqx.Module):
    """One load category on one surface (scalars for one flight condition).

    Attributes:
        Fx: body-x force [lbf/ft].
        Fz: body-z force (down positive) [lbf/ft].
        M: pitching moment about the CG, nose-up positive [lbf*ft/ft].
    """

    Fx: jax.Array
    Fz: jax.Array
    M: jax.Array


def _surface_property(i, name):
    def get(self) -> SurfaceLoad:
        return self.surface(name)

    get.__doc__ = f"The {name} surface's `SurfaceLoad` (index {i} of the last axis)."
    return property(get)


class SurfaceLoads(eqx.Module):
    """One load category (steady inviscid, piston-theory increment or skin friction) on every
    surface.

    Attributes (each shape ``(5,)``, `SURFACE_NAMES` order: upper, forebody, nacelle underside,
    aftbody, elevator):
        Fx: body-x forces [lbf/ft].
        Fz: body-z forces (down positive) [lbf/ft].
        M: pitching moments about the CG, nose-up positive [lbf*ft/ft].

    Properties ``upper``, ``forebody``, ``nacelle``, ``aftbody``, ``elevator`` give one surface
    as a `SurfaceLoad`; ``total`` the sum over the surfaces. A category the vehicle's options
    switch off (unsteady, viscous) is zeros.
    """

    Fx: jax.Array
    Fz: jax.Array
    M: jax.Array

    def surface(self, name: str) -> SurfaceLoad:
        """The `SurfaceLoad` of surface ``name`` (one of `SURFACE_NAMES`)."""
        if name not in SURFACE_NAMES:
            raise ValueError(f"surface must be one of {SURFACE_NAMES}; got {name!r}")
        i = SURFACE_NAMES.index(name)
        return SurfaceLoad(self.Fx[..., i], self.Fz[..., i], self.M[..., i])

    upper = _surface_property(0, "upper")
    forebody = _surface_property(1, "forebody")
    nacelle = _surface_property(2, "nacelle")
    aftbody = _surface_property(3, "aftbody")
    elevator = _surface_property(4, "elevator")

    @property
    def total(self) -> SurfaceLoad:
        """The category summed over the five surfaces."""
        return SurfaceLoad(*(jnp.sum(a, axis=-1) for a in (self.Fx, self.Fz, self.M)))


class Freestream(eqx.Module):
    """Freestream of the flight condition (US76 at the altitude).

    Attributes (scalars):
        mach: freestream Mach number [-].
        qbar: dynamic pressure [lbf/ft^2].
        p_inf: static pressure [lbf/ft^2].
        T_inf: static temperature [degR].
    """

    mach: jax.Array
    qbar: jax.Array
    p_inf: jax.Array
    T_inf: jax.Array


class FPMBreakdown(Breakdown):
    """Breakdown of the physics-based model's forces at one flight condition.

    Attributes:
        Fx, Fz: total aerodynamic body-axis forces, thrust excluded [lbf/ft] (scalars).
        M_aero: aerodynamic pitching moment about the CG [lbf*ft/ft]; M_thrust: the thrust's
            moment [lbf*ft/ft] (M = M_aero + M_thrust).
        dtau1, dtau2: flexible rotations of the forebody and the aftbody/elevator, paper eqs.
            6-7 [rad].
        p_surface: steady static pressure of each surface, shape ``(5,)`` in `SURFACE_NAMES`
            order (the aftbody entry is the nozzle-exit pressure) [lbf/ft^2].
        p_elevator_upper: static pressure on the elevator's upper face [lbf/ft^2].
        freestream: `Freestream` (mach, qbar, p_inf, T_inf).
        rigid, unsteady, viscous: `SurfaceLoads` of the steady inviscid pressures, the
            piston-theory increment and the skin friction.
        engine: the scramjet's `jaxhsv.propulsion.EngineResult` at the flight condition
            (mass flow, thrust, nozzle exit, combustor, ``stations``: `Stations` of shape
            ``(6,)`` each, its own regime flags).

    Invalid points (``jaxhsv.is_valid(regime)`` False) are NaN in every float field.
    """

    Fx: jax.Array
    Fz: jax.Array
    M_aero: jax.Array
    M_thrust: jax.Array
    dtau1: jax.Array
    dtau2: jax.Array
    p_surface: jax.Array
    p_elevator_upper: jax.Array
    freestream: Freestream
    rigid: SurfaceLoads
    unsteady: SurfaceLoads
    viscous: SurfaceLoads
    engine: EngineResult

    def loads(self, category: str) -> SurfaceLoads:
        """The `SurfaceLoads` of ``category`` (one of `LOAD_CATEGORIES`)."""
        if category not in LOAD_CATEGORIES:
            raise ValueError(f"category must be one of {LOAD_CATEGORIES}; got {category!r}")
        return getattr(self, category)

    def as_dict(self) -> dict:
        """The flat names: Fx, Fz, M_aero, M_thrust, dtau1, dtau2, mach, qbar, p_inf, T_inf,
        p_surface, p_elevator_upper, {Fx,Fz,M}_{rigid,unsteady,viscous}, engine_<ENGINE_KEYS>,
        engine_station_<STATION_KEYS>."""
        fs = self.freestream
        out = {"Fx": self.Fx, "Fz": self.Fz, "M_aero": self.M_aero, "M_thrust": self.M_thrust,
               "dtau1": self.dtau1, "dtau2": self.dtau2, "mach": fs.mach, "qbar": fs.qbar,
               "p_inf": fs.p_inf, "T_inf": fs.T_inf, "p_surface": self.p_surface,
               "p_elevator_upper": self.p_elevator_upper}
        for c in LOAD_CATEGORIES:
            ld = getattr(self, c)
            out[f"Fx_{c}"], out[f"Fz_{c}"], out[f"M_{c}"] = ld.Fx, ld.Fz, ld.M
        for k in ENGINE_KEYS:
            out[f"engine_{k}"] = getattr(self.engine, k)
        for k in STATION_KEYS:
            out[f"engine_station_{k}"] = getattr(self.engine.stations, k)
        return out
