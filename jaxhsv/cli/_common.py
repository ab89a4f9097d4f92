"""Helpers shared by the CLI sub-commands."""

import json
import math
import os

import numpy as np

from ..runtime._io import atomic_write_text as atomic_write_text


def to_jsonable(obj):
    """Plain Python for a strict JSON writer, recursively (docs/cli.md, "Conventions").

    Arrays and NumPy scalars become lists and numbers; a complex number (Python or NumPy, also
    inside arrays) becomes the pair ``[re, im]``; every non-finite float (NaN, +-inf), also
    inside nested lists and arrays, becomes ``None`` (JSON ``null``), so that the output parses
    with any strict JSON parser.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, complex):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if hasattr(obj, "shape") or isinstance(obj, (np.generic,)):
        arr = np.asarray(obj)
        if np.iscomplexobj(arr):
            arr = np.stack([arr.real, arr.imag], axis=-1)
        return to_jsonable(arr.tolist())
    return obj


def print_json(obj):
    """Print ``obj`` as strict JSON (``to_jsonable``; ``allow_nan=False`` guards the rule)."""
    print(json.dumps(to_jsonable(obj), indent=2, allow_nan=False))


def check_output_path(flag, path, suffixes=None):
    """ValueError unless ``path`` (the value of option ``flag``) can be written: not a folder,
    its nearest existing parent a writable folder, and (with ``suffixes``) a known file type.
    Run before any work, so that a bad path fails at once."""
    if path is None:
        return
    if os.path.isdir(path):
        raise ValueError(f"{flag} {path}: is a directory; give a file name")
    d = os.path.dirname(os.path.abspath(path))
    parent = d
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK):
        raise ValueError(f"{flag} {path}: cannot write in {parent}")
    if suffixes is not None:
        ext = os.path.splitext(path)[1].lower().lstrip(".")
        if ext not in suffixes:
            raise ValueError(
                f"{flag} {path}: unsupported file type {ext!r}; use one of "
                + ", ".join(sorted(suffixes))
            )


def add_vehicle_arg(parser):
    """Add ``--vehicle SPEC`` (calibrated | literature | PATH of a vehicle file) and repeatable
    ``--set NAME=VALUE`` (docs/vehicle.md) to ``parser``; read them with `vehicle_from_args`."""
    parser.add_argument(
        "--vehicle",
        default="calibrated",
        metavar="SPEC",
        help="the vehicle: 'calibrated' (default, the paper-calibrated one), 'literature', or a "
             "vehicle file (JSON, docs/vehicle.md; `jaxhsv vehicle --write` makes one)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="change one vehicle parameter (repeatable), VALUE in the unit of `jaxhsv vehicle`;"
             " arrays as JSON lists, e.g. --set zeta=[0.02,0.03,0.02]; physics model only",
    )


def vehicle_from_args(args):
    """The `jaxhsv.vehicle.Vehicle` of ``--vehicle`` and ``--set`` (validated; ValueError with a
    one-line message for a bad spec, file or parameter). Built once per ``args``."""
    from ..vehicle import load_vehicle

    key = (args.vehicle, tuple(getattr(args, "set", None) or ()))
    cached = getattr(args, "_vehicle_cache", None)
    if cached is not None and cached[0] == key:
        return cached[1]
    veh = load_vehicle(args.vehicle, sets=list(key[1]))
    args._vehicle_cache = (key, veh)
    return veh


def vehicle_record(args) -> dict:
    """``{"vehicle": SPEC, "vehicle_set": ["NAME=VALUE", ...]}`` for outputs that record the
    vehicle (JSON keys, metadata)."""
    return {"vehicle": args.vehicle, "vehicle_set": list(getattr(args, "set", None) or [])}


def vehicle_label(args) -> str:
    """``SPEC`` or ``SPEC --set NAME=VALUE ...`` for text headers (CSV comments, titles)."""
    sets = list(getattr(args, "set", None) or [])
    return " ".join([str(args.vehicle)] + [f"--set {s}" for s in sets])


def check_vehicle_applies(args, model_name):
    """ValueError when ``--set`` or a vehicle file is given for a model that does not use the
    vehicle (the curve-fit models carry their own constants)."""
    from ..vehicle import BASES

    if model_name == "fpm":
        return
    sets = list(getattr(args, "set", None) or [])
    if sets:
        raise ValueError(f"--set {sets[0]} applies to the physics model (--model fpm) only; "
                         f"model {model_name!r} carries its own constants")
    if args.vehicle not in BASES:
        raise ValueError(f"--vehicle {args.vehicle} applies to the physics model (--model fpm) "
                         f"only; model {model_name!r} carries its own constants")


def model_from_args(args, name=None, coeffs=None):
    """The model ``name`` (default ``args.model``) for a command: the physics model of
    `vehicle_from_args`, or a curve-fit model (``--set`` / a vehicle file refused for it)."""
    from ..models.registry import get_model

    name = args.model if name is None else name
    check_vehicle_applies(args, name)
    vehicle = vehicle_from_args(args) if name == "fpm" else "calibrated"
    return get_model(name, vehicle=vehicle, coeffs=coeffs)
