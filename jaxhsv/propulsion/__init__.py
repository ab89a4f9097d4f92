"""jaxhsv.propulsion: the quasi-one-dimensional scramjet of docs/contract.md §7 (paper
section 2.3).

See ``docs/propulsion.md`` for the chain, the capture geometry and the regime codes.
"""

from ._scramjet import (
    LITERATURE_ENGINE as LITERATURE_ENGINE,
    STATION_NAMES as STATION_NAMES,
    EngineResult as EngineResult,
    Stations as Stations,
    max_phi_before_choking as max_phi_before_choking,
    scramjet_engine as scramjet_engine,
)


__all__ = [
    "LITERATURE_ENGINE",
    "STATION_NAMES",
    "EngineResult",
    "Stations",
    "max_phi_before_choking",
    "scramjet_engine",
]
