"""jaxhsv.vehicle: the vehicle parameter pytree and its derived geometry (SPEC sections 4, 7)."""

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
