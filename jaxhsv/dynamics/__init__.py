"""Equations of motion (docs/contract.md §8) and differentiable rollouts (§10)."""

from ._eom import (
    INPUTS as INPUTS,
    StateIndex as StateIndex,
    eom as eom,
    eom_and_forces as eom_and_forces,
    eom_jacobian as eom_jacobian,
    split_state as split_state,
    state_names as state_names,
    state_units as state_units,
)
from ._simulate import (
    Envelope as Envelope,
    SimCode as SimCode,
    SimulationResult as SimulationResult,
    describe_sim as describe_sim,
    doublet_input as doublet_input,
    simulate as simulate,
    step_input as step_input,
)


__all__ = [
    "INPUTS",
    "StateIndex",
    "eom",
    "eom_and_forces",
    "eom_jacobian",
    "split_state",
    "state_names",
    "state_units",
    "Envelope",
    "SimCode",
    "SimulationResult",
    "describe_sim",
    "doublet_input",
    "simulate",
    "step_input",
]
