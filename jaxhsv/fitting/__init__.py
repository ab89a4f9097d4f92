"""Least-squares fitting of the control-oriented curve fits (paper eq. 30) and goodness of fit.

See docs/data.md. ``fit`` (optax or exact), ``goodness_of_fit``, the term libraries
(``PAPER_TERMS``, ``EXTENDED_TERMS``, ``term_set``, ``parse_term``, ``design_matrix``),
``compare`` (fitted vs paper) and ``consistency`` (trim anchors for ``fit(anchors=...)``;
trims and poles of several models side by side; docs/data.md §5-§6a).
"""

from ..models.com import CoefficientSet as CoefficientSet
from .compare import compare as compare, table7_check as table7_check
from .lsq import FitError as FitError, fit as fit, goodness_of_fit as goodness_of_fit
from .terms import (
    EXTENDED_TERMS as EXTENDED_TERMS,
    FORCES as FORCES,
    PAPER_TERMS as PAPER_TERMS,
    design_matrix as design_matrix,
    paper_terms as paper_terms,
    parse_term as parse_term,
    term_set as term_set,
)


__all__ = [
    "CoefficientSet",
    "compare",
    "table7_check",
    "FitError",
    "fit",
    "goodness_of_fit",
    "EXTENDED_TERMS",
    "FORCES",
    "PAPER_TERMS",
    "design_matrix",
    "paper_terms",
    "parse_term",
    "term_set",
]
