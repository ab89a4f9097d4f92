"""Force models: the physics-based model and the control-oriented curve fits.

``PhysicsModel`` (the physics-based model of a `jaxhsv.vehicle.Vehicle`), ``CurveFitModel``
with the paper's coefficient tables (``paper_com``) or our fits (``fitted_com``), Parker's rigid
COM (``ParkerCOM``), and ``get_model(name)`` by name (``MODEL_NAMES``). Every model is an
``AbstractModel`` whose ``forces`` return ``Forces``; their ``breakdown`` is a typed `Breakdown`
(``FPMBreakdown`` with ``SurfaceLoads``, ``Freestream`` and the engine's ``EngineResult``, ``COMBreakdown``,
``ParkerBreakdown``).
"""

from ._breakdown import (
    FPMBreakdown as FPMBreakdown,
    Freestream as Freestream,
    SurfaceLoad as SurfaceLoad,
    SurfaceLoads as SurfaceLoads,
)
from .base import AbstractModel as AbstractModel, Breakdown as Breakdown, Forces as Forces
from .com import (
    COMBreakdown as COMBreakdown,
    CurveFitModel as CurveFitModel,
    fitted_com as fitted_com,
    paper_coefficients as paper_coefficients,
    paper_com as paper_com,
)
from .fpm import PhysicsModel as PhysicsModel, physics_forces as physics_forces
from .parker import ParkerBreakdown as ParkerBreakdown, ParkerCOM as ParkerCOM
from .registry import MODEL_NAMES as MODEL_NAMES, get_model as get_model


__all__ = [
    "AbstractModel",
    "Forces",
    "Breakdown",
    "FPMBreakdown",
    "SurfaceLoads",
    "SurfaceLoad",
    "Freestream",
    "COMBreakdown",
    "ParkerBreakdown",
    "CurveFitModel",
    "fitted_com",
    "paper_coefficients",
    "paper_com",
    "PhysicsModel",
    "physics_forces",
    "ParkerCOM",
    "MODEL_NAMES",
    "get_model",
]
