"""Trim, linearisation, poles/zeros, modal analysis and LQR (docs/contract.md §10)."""

from ._control import LQRResult as LQRResult, bryson as bryson, lqr as lqr
from ._envelope import (
    LinearEnvelope as LinearEnvelope,
    linearize_envelope as linearize_envelope,
    linearize_envelope_chunked as linearize_envelope_chunked,
    load_envelope as load_envelope,
    save_envelope as save_envelope,
    save_envelope_mat as save_envelope_mat,
)
from ._linear import (
    OUTPUTS as OUTPUTS,
    Mode as Mode,
    StateSpace as StateSpace,
    classify_modes as classify_modes,
    linearize as linearize,
    participation_factors as participation_factors,
    poles as poles,
    to_python_control as to_python_control,
    transmission_zeros as transmission_zeros,
)
from ._sensitivity import (
    OUTPUT_UNITS as SENSITIVITY_OUTPUT_UNITS,  # noqa: F401  (units of the outputs)
    Sensitivity as Sensitivity,
    sensitivity as sensitivity,
)
from ._sweep import (
    ModalSummary as ModalSummary,
    SweepResult as SweepResult,
    VehicleSamples as VehicleSamples,
    classify_modes_jax as classify_modes_jax,
    sample_vehicles as sample_vehicles,
    stack_vehicles as stack_vehicles,
    vehicle_sweep as vehicle_sweep,
)
from ._trim import (
    TrimBounds as TrimBounds,
    TrimCode as TrimCode,
    TrimError as TrimError,
    TrimResult as TrimResult,
    residual_names as residual_names,
    trim as trim,
    trim_envelope as trim_envelope,
)


__all__ = [
    "LQRResult",
    "bryson",
    "lqr",
    "LinearEnvelope",
    "linearize_envelope",
    "linearize_envelope_chunked",
    "load_envelope",
    "save_envelope",
    "save_envelope_mat",
    "OUTPUTS",
    "Mode",
    "StateSpace",
    "classify_modes",
    "linearize",
    "participation_factors",
    "poles",
    "to_python_control",
    "transmission_zeros",
    "SENSITIVITY_OUTPUT_UNITS",
    "Sensitivity",
    "sensitivity",
    "ModalSummary",
    "SweepResult",
    "VehicleSamples",
    "classify_modes_jax",
    "sample_vehicles",
    "stack_vehicles",
    "vehicle_sweep",
    "TrimBounds",
    "TrimCode",
    "TrimError",
    "TrimResult",
    "residual_names",
    "trim",
    "trim_envelope",
]
