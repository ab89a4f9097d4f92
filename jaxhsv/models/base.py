"""The model interface shared by the physics-based model and every control-oriented model.

Anything that supplies lift, drag, thrust, pitching moment and generalised forces for a flight
condition is a model: the equations of motion (`jaxhsv.dynamics`), trim, linearisation and
simulation (`jaxhsv.analysis`) and the database generator (`jaxhsv.data`) take any
``AbstractModel``. Conventions: docs/contract.md §1 (US customary per unit span, radians, body axes
x forward / z down, M nose-up positive, eta mass-normalised).
"""

import abc
import dataclasses
import types
from collections.abc import Mapping

import equinox as eqx
import jax
import jax.numpy as jnp


class Breakdown(eqx.Module):
    """Base of a model's typed breakdown of its forces (`Forces.breakdown`).

    Subclasses are small modules of named arrays (or of further such modules). ``as_dict`` is
    the flat, string-keyed view of the same arrays: the names the database files, the golden
    files and the CLI's JSON use. The default names each array field by its own name; models
    whose flat names differ override it.
    """

    def as_dict(self) -> dict:
        """The breakdown's arrays keyed by their flat names (a new dict of the same arrays)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


class Forces(eqx.Module):
    """Forces and moments per unit span at one flight condition.

    Attributes:
        L: lift [lbf/ft].
        D: drag [lbf/ft].
        T: thrust along body x [lbf/ft].
        M: pitching moment about the CG, nose-up positive [lbf*ft/ft] (includes the thrust moment).
        N: generalised forces of the elastic modes, shape (n_modes,) [lbf*ft/ft per (ft*slug^0.5)
           -- i.e. such that eta_ddot_i = ... + N_i].
        regime: int32 bit flags of `jaxhsv.Regime` (0 = ok).
        breakdown: the model's typed breakdown, a `Breakdown` (`jaxhsv.models.FPMBreakdown`,
            `jaxhsv.models.COMBreakdown`, `jaxhsv.models.ParkerBreakdown`), or None. Its arrays
            have the batch shape of L in front of the shapes its docstring gives.
    """

    L: jax.Array
    D: jax.Array
    T: jax.Array
    M: jax.Array
    N: jax.Array
    regime: jax.Array
    breakdown: Breakdown | None = None

    @property
    def extras(self) -> Mapping:
        """Read-only string-keyed view of `breakdown` (``Breakdown.as_dict``; empty without
        one): the flat names of the golden files and the CLI's JSON. New code reads the
        breakdown's attributes."""
        return types.MappingProxyType({} if self.breakdown is None else self.breakdown.as_dict())


class AbstractModel(eqx.Module):
    """A longitudinal force model usable with the equations of motion of docs/contract.md §8.

    Subclasses provide the fields/properties below and ``forces``. ``n_modes`` is static: 3 for
    the flexible models (11 states), 0 for rigid models such as Parker's COM (5 states).
    """

    n_modes: eqx.AbstractClassVar[int]

    @property
    @abc.abstractmethod
    def mass(self) -> jax.Array:
        """Vehicle mass per unit span [slug/ft]."""

    @property
    @abc.abstractmethod
    def Iyy(self) -> jax.Array:
        """Pitch inertia per unit span about the CG [slug*ft^2/ft]."""

    @property
    @abc.abstractmethod
    def g(self) -> jax.Array:
        """Gravitational acceleration [ft/s^2] (flat Earth, constant)."""

    @property
    @abc.abstractmethod
    def omega(self) -> jax.Array:
        """Natural frequencies of the elastic modes, shape (n_modes,) [rad/s]."""

    @property
    @abc.abstractmethod
    def zeta(self) -> jax.Array:
        """Structural damping ratios of the elastic modes, shape (n_modes,) [-]."""

    @abc.abstractmethod
    def speed_of_sound(self, h: jax.Array) -> jax.Array:
        """Speed of sound [ft/s] at geometric altitude ``h`` [ft] in this model's atmosphere."""

    @abc.abstractmethod
    def forces(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
        """Forces at one point.

        Args:
            V: airspeed [ft/s].
            h: geometric altitude [ft].
            alpha: angle of attack [rad].
            Q: pitch rate [rad/s].
            eta: elastic coordinates, shape (n_modes,) [ft*slug^0.5].
            eta_dot: their rates, shape (n_modes,) [ft*slug^0.5/s].
            delta_e: elevator deflection, trailing edge down positive [rad].
            phi: fuel equivalence ratio [-].
        """


def zeros_modes(model: AbstractModel, dtype=None):
    """A zero elastic-coordinate vector of the right length for ``model``."""
    return jnp.zeros((model.n_modes,), dtype=dtype)
