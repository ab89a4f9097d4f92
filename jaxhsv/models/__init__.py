"""Force models: the physics-based model and the control-oriented curve fits.

``PhysicsModel`` (the physics-based model of a `jaxhsv.vehicle.Vehicle`), ``CurveFitModel``
with the paper's coefficient tables (``paper_com``) or our fits (``fitted_com``), Parker's rigid
COM (``ParkerCOM``), and ``get_model(name)`` by name (``MODEL_NAMES``). Every model is an
``AbstractModel`` whose ``forces`` return ``Forces``.
"""

from .base import AbstractModel as AbstractModel, Forces as Forces
from .com import (
    CurveFitModel as CurveFitModel,
    fitted_com as fitted_com,
    paper_coefficients as paper_coefficients,
    paper_com as paper_com,
)
from .fpm import PhysicsModel as PhysicsModel, physics_forces as physics_forces
from .parker import ParkerCOM as ParkerCOM
from .registry import MODEL_NAMES as MODEL_NAMES, get_model as get_model


__all__ = [
    "AbstractModel",
    "Forces",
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
