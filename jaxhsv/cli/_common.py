"""Helpers shared by the CLI sub-commands."""

import json

import numpy as np

from .._io import atomic_write_text as atomic_write_text


def to_jsonable(obj):
    """Convert arrays/NumPy scalars (recursively) to plain Python for json.dumps."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if hasattr(obj, "shape") or isinstance(obj, (np.generic,)):
        arr = np.asarray(obj)
        if np.iscomplexobj(arr):
            arr = np.stack([arr.real, arr.imag], axis=-1)
        return arr.tolist()
    return obj


def print_json(obj):
    print(json.dumps(to_jsonable(obj), indent=2))


def add_vehicle_arg(parser):
    parser.add_argument(
        "--vehicle",
        choices=["calibrated", "literature"],
        default="calibrated",
        help="which built-in vehicle (default: the paper-calibrated one)",
    )
