"""jaxhsv.structure: assumed-modes free-free beam (paper §2.1, §3.1; docs/contract.md §5).

Public API (docs/architecture.md): :class:`Beam`, :func:`modes` -> :class:`Modes`,
:func:`literature_beam`, :func:`calibrated_beam`; :func:`eta_to_paper` (eta in the paper's
normalisation, a documented hypothesis: docs/structure.md).
"""

from ._basis import free_free_roots as free_free_roots
from ._beam import (
    DELTA_TAU_PAPER_DEG as DELTA_TAU_PAPER_DEG,
    ETA_TABLE7 as ETA_TABLE7,
    M_TOTAL_PARKER as M_TOTAL_PARKER,
    OMEGA_PAPER as OMEGA_PAPER,
    Beam as Beam,
    beam_from_record as beam_from_record,
    calibrated_beam as calibrated_beam,
    literature_beam as literature_beam,
    literature_ei as literature_ei,
    load_beam as load_beam,
    mass_distribution as mass_distribution,
    stiffness_distribution as stiffness_distribution,
    total_mass as total_mass,
    with_total_mass as with_total_mass,
)
from ._modes import (
    Modes as Modes,
    beam_matrices as beam_matrices,
    modes as modes,
    modes_batched as modes_batched,
)
from ._paper_units import (
    PAPER_GENERALIZED_MASS as PAPER_GENERALIZED_MASS,
    PAPER_MODE_SIGNS as PAPER_MODE_SIGNS,
    eta_from_paper as eta_from_paper,
    eta_to_paper as eta_to_paper,
    generalized_mass as generalized_mass,
)


__all__ = [
    "free_free_roots",
    "DELTA_TAU_PAPER_DEG",
    "ETA_TABLE7",
    "M_TOTAL_PARKER",
    "OMEGA_PAPER",
    "Beam",
    "beam_from_record",
    "calibrated_beam",
    "literature_beam",
    "literature_ei",
    "load_beam",
    "mass_distribution",
    "stiffness_distribution",
    "total_mass",
    "with_total_mass",
    "Modes",
    "beam_matrices",
    "modes",
    "modes_batched",
    "PAPER_GENERALIZED_MASS",
    "PAPER_MODE_SIGNS",
    "eta_from_paper",
    "eta_to_paper",
    "generalized_mass",
]
