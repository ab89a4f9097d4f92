"""jaxhsv: a JAX-differentiable, vectorised model of a flexible air-breathing hypersonic vehicle.

Implements the physics-based model and control-oriented models of "Modeling and Analysis of an
Air-Breathing Flexible Hypersonic Vehicle" (Bolender-Doman model family). US customary units,
radians inside. Enable float64 *before* importing jax if you want it::

    import os; os.environ["JAX_ENABLE_X64"] = "1"

The library never changes that setting itself.
"""

__version__ = "0.1.0"

from . import units as units
from ._results import Regime as Regime, describe as describe
from .models.base import AbstractModel as AbstractModel, Forces as Forces
