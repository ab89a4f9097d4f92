"""jaxhsv: a JAX-differentiable, vectorised model of a flexible air-breathing hypersonic vehicle.

Implements the physics-based model and control-oriented models of "Modeling and Analysis of an
Air-Breathing Flexible Hypersonic Vehicle" (Bolender-Doman model family). US customary units,
radians inside (docs/contract.md §1). Enable float64 *before* importing jax if you want it::

    import os; os.environ["JAX_ENABLE_X64"] = "1"

The library never changes that setting itself.

Sub-packages: ``atmosphere``, ``gas``, ``structure``, ``vehicle``, ``aero``, ``propulsion``,
``models``, ``dynamics``, ``analysis``, ``data``, ``fitting``, ``plotting`` (lazy matplotlib),
``report``, ``cli``, ``runtime``; reference numbers in ``units`` and ``paper`` (the paper's printed
values). The names below are the curated public API.
"""

__version__ = "0.1.0"

from ._compile import xla as _xla


_xla.apply()  # before anything can start a JAX backend; see jaxhsv/_compile/xla.py (opt out: JAXHSV_XLA_FLAGS=0)

from . import (
    analysis as analysis,
    atmosphere as atmosphere,
    data as data,
    dynamics as dynamics,
    fitting as fitting,
    gas as gas,
    models as models,
    paper as paper,
    propulsion as propulsion,
    structure as structure,
    units as units,
    vehicle as vehicle,
)
from ._compile.batch import chunked_vmap as chunked_vmap
from ._compile.cache import enable_compilation_cache as enable_compilation_cache
from ._compile.xla import (  # noqa: E402
    bulk_compile_options as bulk_compile_options,
    compile_flags_applied as compile_flags_applied,
    fast_compile_options as fast_compile_options,
)
from ._contracts.results import Regime as Regime, describe as describe, is_valid as is_valid
from .analysis import (
    StateSpace as StateSpace,
    SweepResult as SweepResult,
    TrimBounds as TrimBounds,
    TrimCode as TrimCode,
    TrimError as TrimError,
    TrimResult as TrimResult,
    classify_modes as classify_modes,
    linearize as linearize,
    lqr as lqr,
    poles as poles,
    sample_vehicles as sample_vehicles,
    sensitivity as sensitivity,
    stack_vehicles as stack_vehicles,
    to_python_control as to_python_control,
    transmission_zeros as transmission_zeros,
    trim as trim,
    trim_envelope as trim_envelope,
    vehicle_sweep as vehicle_sweep,
)
from .atmosphere import exponential as exponential, us76 as us76
from .data import (
    Design as Design,
    generate as generate,
    generate_to_file as generate_to_file,
    load_database as load_database,
    table1 as table1,
)
from .dynamics import eom as eom, simulate as simulate
from .fitting import CoefficientSet as CoefficientSet, fit as fit
from .models.base import AbstractModel as AbstractModel, Forces as Forces
from .models.com import (
    CurveFitModel as CurveFitModel,
    fitted_com as fitted_com,
    paper_coefficients as paper_coefficients,
    paper_com as paper_com,
)
from .models.fpm import PhysicsModel as PhysicsModel, physics_forces as physics_forces
from .models.parker import ParkerCOM as ParkerCOM
from .models.registry import get_model as get_model
from .propulsion import scramjet_engine as scramjet_engine
from .structure import (
    Beam as Beam,
    Modes as Modes,
    calibrated_beam as calibrated_beam,
    literature_beam as literature_beam,
    modes as modes,
)
from .vehicle import (
    Vehicle as Vehicle,
    calibrated_vehicle as calibrated_vehicle,
    literature_vehicle as literature_vehicle,
)
