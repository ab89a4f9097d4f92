"""Force models: the physics-based model and the control-oriented curve fits."""

from .base import AbstractModel as AbstractModel, Forces as Forces
