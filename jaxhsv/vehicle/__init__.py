"""jaxhsv.vehicle: the vehicle parameter pytree, its parameter table, vehicle files and the
derived geometry (docs/contract.md §4, §7; docs/vehicle.md)."""

from ._files import (
    BASES as BASES,
    base_vehicle as base_vehicle,
    describe_vehicle as describe_vehicle,
    load_vehicle as load_vehicle,
    parameter_values as parameter_values,
    read_vehicle_file as read_vehicle_file,
    save_vehicle as save_vehicle,
    vehicle_to_dict as vehicle_to_dict,
)
from ._params import (
    ALIASES as ALIASES,
    DERIVED as DERIVED,
    MASSES_STATEMENT as MASSES_STATEMENT,
    PARAMETERS as PARAMETERS,
    Parameter as Parameter,
    parse_set as parse_set,
    resolve_name as resolve_name,
)
from ._vehicle import (
    A_N_QUOTED as A_N_QUOTED,
    SURFACES as SURFACES,
    TAU_2_QUOTED_DEG as TAU_2_QUOTED_DEG,
    DerivedGeometry as DerivedGeometry,
    Options as Options,
    Vehicle as Vehicle,
    apply_overrides as apply_overrides,
    calibrated_vehicle as calibrated_vehicle,
    canonical as canonical,
    geometry as geometry,
    literature_vehicle as literature_vehicle,
    make_vehicle as make_vehicle,
    to_body as to_body,
    validate as validate,
    with_options as with_options,
)


__all__ = [
    "A_N_QUOTED", "ALIASES", "BASES", "DERIVED", "DerivedGeometry", "MASSES_STATEMENT",
    "Options", "PARAMETERS", "Parameter", "SURFACES", "TAU_2_QUOTED_DEG", "Vehicle",
    "apply_overrides", "base_vehicle", "calibrated_vehicle", "canonical", "describe_vehicle",
    "geometry", "literature_vehicle", "load_vehicle", "make_vehicle", "parameter_values",
    "parse_set", "read_vehicle_file", "resolve_name", "save_vehicle", "to_body", "validate",
    "vehicle_to_dict", "with_options",
]
