"""Models by name, for the CLI and scripts (lazy imports, so a missing model is a clear error).

Names: ``fpm`` (physics-based model of a vehicle), ``paper-com`` (the paper's Tables 2-6 as
printed), ``parker-com`` (Parker et al. 2007 rigid COM), ``fitted-com`` (eq. 30 fitted to our
physics-based model), ``fitted-com-extended`` (the extended term set, trim-anchored;
docs/data.md §6a).
"""

import importlib
import os

from ..runtime._deps import dependency_error
from .base import AbstractModel


MODEL_NAMES = ("fpm", "paper-com", "parker-com", "fitted-com", "fitted-com-extended")
VEHICLE_NAMES = ("calibrated", "literature")


def _vehicle(spec):
    vmod = importlib.import_module("jaxhsv.vehicle")
    if isinstance(spec, vmod.Vehicle):
        return spec
    if isinstance(spec, (str, os.PathLike)):
        return vmod.load_vehicle(spec)
    raise ValueError(f"vehicle={spec!r} is not one of {list(VEHICLE_NAMES)}, a vehicle file "
                     "or a Vehicle")


def get_model(name: str, vehicle="calibrated", coeffs=None) -> AbstractModel:
    """Build a model by name.

    Args:
        name: one of 'fpm', 'paper-com', 'parker-com', 'fitted-com', 'fitted-com-extended'.
        vehicle: 'calibrated' (default, the paper-calibrated vehicle), 'literature', the path
            of a vehicle file (``jaxhsv.vehicle.load_vehicle``, docs/vehicle.md) or a
            ``jaxhsv.vehicle.Vehicle``; used by 'fpm' only (the COMs carry their own constants:
            'fitted-com' those of the vehicle it was fitted to, 'paper-com' and 'parker-com'
            Parker's [parker]).
        coeffs: for 'fitted-com' only, a coefficient file (``jaxhsv fit --out``) to use instead
            of the shipped fit.

    Returns:
        An ``AbstractModel``.

    Raises:
        ValueError: unknown name or vehicle, or the model's module/data is not available (the
            message says which and why).
        ImportError: a third-party package the model needs is missing (the message names it
            and the ``pip install`` line).
    """
    if name not in MODEL_NAMES:
        raise ValueError(f"model={name!r} is not one of {list(MODEL_NAMES)}")
    if coeffs is not None and name != "fitted-com":
        raise ValueError(f"coeffs={coeffs!r} applies to model 'fitted-com' only, not {name!r}")
    if coeffs is not None and not os.path.exists(coeffs):
        raise ValueError(f"coeffs={coeffs!r}: no such file (write one with `jaxhsv fit --out`)")
    try:
        if name == "parker-com":
            from .parker import ParkerCOM

            return ParkerCOM()
        if name == "fpm":
            mod = importlib.import_module("jaxhsv.models.fpm")
            return mod.PhysicsModel(_vehicle(vehicle))
        com = importlib.import_module("jaxhsv.models.com")
        if name == "paper-com":
            return com.paper_com()
        if name == "fitted-com-extended":
            return com.fitted_com(com.FITTED_EXTENDED_COEFFICIENTS_PATH)
        return com.fitted_com(coeffs)
    except ImportError as exc:
        # a third-party package behind the model is missing: say which, and how to install it
        err = dependency_error(exc, f"model {name!r}")
        if err is not None:
            raise err from exc
        raise ValueError(f"model {name!r} is not available in this installation: {exc}") from exc
    except (AttributeError, FileNotFoundError) as exc:
        raise ValueError(f"model {name!r} is not available in this installation: {exc}") from exc
