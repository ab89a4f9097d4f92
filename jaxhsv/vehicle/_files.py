"""Vehicle files: load, save and describe a vehicle as data (docs/vehicle.md).

A vehicle file is JSON ``{"base": "calibrated" | "literature", "parameters": {NAME: value}}``:
a *change* to a named base vehicle (``base`` defaults to ``"calibrated"``). NAME is a dotted
parameter path of the table (`jaxhsv.vehicle.PARAMETERS`) or a documented alias; values are in
the table's units, arrays as JSON lists. Optional ``"description"`` (text) and ``"provenance"``
(any JSON) keys are kept for the reader and ignored by the loader.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from ._params import ALIASES, CALIBRATED_BEAM, PARAMETERS, TABLE, parse_set


BASES = ("calibrated", "literature")
_TOP_KEYS = ("base", "parameters", "description", "provenance")


def _no_constant(name):
    return float(name)  # NaN / Infinity: parsed, then refused as non-finite with the name


def read_vehicle_file(path, definition: bool = False):
    """Read and check the structure of a vehicle file.

    Args:
        path: the JSON file.
        definition: True for the committed calibration file, which defines the calibrated base
            (it may not name a ``base``).

    Returns:
        ``(base, parameters)``: the base name and the ``{NAME: value}`` dict (names not yet
        resolved; `jaxhsv.vehicle.apply_overrides` checks them).

    Raises:
        ValueError: one line naming the file: not readable, malformed JSON (with line and
            column), not an object, unknown top-level keys, no ``"parameters"`` object, or a
            ``base`` that is not one of `BASES`.
    """
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"vehicle file {path!r} cannot be read: {exc}") from None
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise ValueError(f"vehicle file {path}:{exc.lineno}:{exc.colno}: malformed JSON: "
                         f"{exc.msg}") from None
    if not isinstance(data, dict):
        raise ValueError(f"vehicle file {path!r} must hold a JSON object "
                         '{"base": ..., "parameters": {...}}; got a ' + type(data).__name__)
    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise ValueError(f"vehicle file {path!r} has unknown top-level key(s) {unknown}; "
                         f"valid keys: {list(_TOP_KEYS)}")
    if "parameters" not in data:
        raise ValueError(f"vehicle file {path!r} has no \"parameters\" object (expected "
                         '{"base": "calibrated", "parameters": {"x_cg": 58.5, ...}})')
    params = data["parameters"]
    if not isinstance(params, dict):
        raise ValueError(f"vehicle file {path!r}: \"parameters\" must be an object NAME -> "
                         f"value; got a {type(params).__name__}")
    if definition:
        if "base" in data:
            raise ValueError(f"vehicle file {path!r} defines the calibrated vehicle and may not "
                             "name a base")
        return None, params
    base = data.get("base", "calibrated")
    if base not in BASES:
        raise ValueError(f"vehicle file {path!r}: base={base!r} is not one of {list(BASES)}")
    return base, params


def base_vehicle(name: str, options=None):
    """The named base vehicle: ``"calibrated"`` or ``"literature"``."""
    from ._vehicle import _calibrated_base, literature_vehicle

    if name == "calibrated":
        return _calibrated_base(options)
    if name == "literature":
        return literature_vehicle(options)
    raise ValueError(f"base={name!r} is not one of {list(BASES)}")


def _sets_dict(sets):
    if sets is None:
        return {}
    if isinstance(sets, dict):
        return dict(sets)
    if isinstance(sets, (list, tuple)):  # ["NAME=VALUE", ...] as the CLI gives them
        return dict(parse_set(s) for s in sets)
    raise ValueError(f"sets={sets!r} must be a dict NAME -> value or a list of 'NAME=VALUE'")


def load_vehicle(spec="calibrated", sets=None, options=None):
    """A vehicle from a name or a file, with optional parameter changes on top.

    Args:
        spec: ``"calibrated"`` (the shipped calibrated vehicle), ``"literature"``, a path to a
            vehicle file (docs/vehicle.md; a change to its ``base``, default calibrated), or a
            `Vehicle` (returned with ``sets`` applied).
        sets: ``{NAME: value}`` (or a list of ``"NAME=VALUE"`` strings) applied after the file,
            in the table's units; names may be aliases.
        options: static `Options` of the vehicle (default `Options()`).

    Returns:
        A validated `Vehicle`.

    Raises:
        ValueError: one line: unknown spec, unreadable or malformed file (file:line:col),
            unknown parameter (with the close names), wrong type or shape, non-finite or out of
            range value, or an invalid resulting vehicle.
    """
    from ._vehicle import Vehicle, apply_overrides

    sets = _sets_dict(sets)
    if isinstance(spec, Vehicle):
        veh = spec
    elif isinstance(spec, (str, os.PathLike)) and os.fspath(spec) in BASES:
        veh = base_vehicle(os.fspath(spec), options)
    elif isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        if not os.path.isfile(path):
            raise ValueError(f"vehicle={path!r} is not one of {list(BASES)} nor an existing "
                             "vehicle file")
        base, params = read_vehicle_file(path)
        try:
            veh = apply_overrides(base_vehicle(base, options), params)
        except ValueError as exc:
            raise ValueError(f"vehicle file {path!r}: {exc}") from None
    else:
        raise ValueError(f"vehicle={spec!r} must be {list(BASES)}, a file path or a Vehicle")
    return apply_overrides(veh, sets) if sets else veh


def _value(vehicle, name):
    from ._vehicle import _get_path

    leaf = _get_path(vehicle, name)
    if TABLE[name].kind == "int":
        return int(leaf)
    a = np.asarray(leaf)
    if a.ndim == 0:
        return float(a)
    return [float(x) for x in a.reshape(-1)]


def _same(a, b) -> bool:
    return (type(a) is type(b)) and (np.asarray(a, dtype=float).tobytes()
                                     == np.asarray(b, dtype=float).tobytes()
                                     and np.shape(a) == np.shape(b))


def parameter_values(vehicle) -> dict:
    """``{NAME: value}`` for every parameter of the table (floats, lists, ints; JSON-able)."""
    from ._vehicle import _get_path

    out = {}
    for p in PARAMETERS:
        try:
            _get_path(vehicle, p.name)
        except AttributeError:
            continue
        out[p.name] = _value(vehicle, p.name)
    return out


def vehicle_to_dict(vehicle, base: str = "calibrated", full: bool = False,
                    description: str | None = None) -> dict:
    """The vehicle file content for ``vehicle`` as a change to ``base``.

    Args:
        vehicle: a concrete `Vehicle`.
        base: ``"calibrated"`` or ``"literature"``.
        full: write every parameter (else only those whose value differs, bit for bit, from the
            base's; either way the file loads back to the same values bit for bit).
        description: optional text stored under ``"description"``.

    Returns:
        ``{"base": base, "parameters": {NAME: value}}`` (floats exact: JSON writes them with
        ``repr``, which round-trips).
    """
    from ._vehicle import validate

    validate(vehicle)
    ref = parameter_values(base_vehicle(base))
    vals = parameter_values(vehicle)
    params = {k: v for k, v in vals.items() if full or k not in ref or not _same(v, ref[k])}
    for k, v in params.items():
        flat = v if isinstance(v, list) else [v]
        if not all(math.isfinite(x) for x in flat):
            raise ValueError(f"vehicle.{k}={v} must be finite to be written")
    out = {"base": base, "parameters": params}
    if description is not None:
        out["description"] = str(description)
    return out


def save_vehicle(vehicle, path, base: str = "calibrated", full: bool = False,
                 description: str | None = None):
    """Write ``vehicle`` as a vehicle file (atomically; nothing is written on error).

    ``load_vehicle(path)`` gives back a vehicle whose parameters equal ``vehicle``'s bit for
    bit (its static `Options` are not part of the file). Arguments as `vehicle_to_dict`.

    Returns:
        The path written.
    """
    from ..runtime._io import atomic_write_text

    data = vehicle_to_dict(vehicle, base=base, full=full, description=description)
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    atomic_write_text(path, text)
    return path


def _calibrated_names() -> set:
    from ._vehicle import _CALIBRATED_JSON

    names = set(CALIBRATED_BEAM)
    if os.path.exists(_CALIBRATED_JSON):
        from ._params import resolve_name

        _, params = read_vehicle_file(_CALIBRATED_JSON, definition=True)
        names |= {resolve_name(k) for k in params}
    return names


def describe_vehicle(vehicle, base: str | None = "calibrated") -> dict:
    """Every parameter of ``vehicle`` with value, unit, source, range and description.

    Args:
        vehicle: a concrete `Vehicle`.
        base: the base it was made from: a parameter that differs from the base (bit for bit)
            gets source ``"[set]"``; with ``base="calibrated"`` the calibrated parameters get
            ``"[calibrated]"``; the others the table's tag. None: the table's tags only.

    Returns:
        ``{"parameters": {NAME: {"value", "unit", "source", "range", "description"}},
        "derived": {NAME: {"value", "unit", "description"}}, "aliases": {ALIAS: NAME}}``
        (strict JSON: every value is finite).
    """
    from ._vehicle import geometry, validate

    validate(vehicle)
    vals = parameter_values(vehicle)
    ref = parameter_values(base_vehicle(base)) if base is not None else {}
    calibrated = _calibrated_names() if base == "calibrated" else set()
    params = {}
    for name, value in vals.items():
        p = TABLE[name]
        if name in ref and not _same(value, ref[name]):
            src = "[set]"
        elif name in calibrated:
            src = "[calibrated]"
        else:
            src = p.source
        params[name] = {"value": value, "unit": p.unit, "source": src,
                        "range": p.range_text(), "description": p.description}
    derived = {"tau_3": {"value": float(geometry(vehicle).tau_2), "unit": "rad",
                         "description": "aftbody angle to the upper surface (paper's tau_3; "
                                        "derived from the outline closure, not settable)"}}
    try:
        from ..structure import total_mass

        beam = vehicle.structure
        derived["beam.mass_per_length"] = {
            "value": float(beam.mass_per_length), "unit": "slug/ft^2",
            "description": "level m0 of the beam's distributed mass, derived from m and the "
                           "mass shape (not settable)"}
        derived["beam.total_mass"] = {"value": float(total_mass(beam)), "unit": "slug/ft",
                                      "description": "the beam's total mass (int m dxi + "
                                                     "point masses), equal to m"}
    except (AttributeError, TypeError):  # a beam type without a mass distribution
        pass
    return {"parameters": params, "derived": derived, "aliases": dict(ALIASES)}
