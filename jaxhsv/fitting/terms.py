"""Term libraries for linear-in-coefficients fits (paper eq. 30): re-exported from
``jaxhsv.models._terms`` (which the curve-fit model also uses, so imports flow one way).

``PAPER_TERMS`` maps each force coefficient to its eq. 30 / Tables 2-6 term names;
``parse_term`` / ``evaluate_terms`` handle user-defined terms (products and integer powers of
the variables in ``VARIABLES``); ``design_matrix`` builds the matrix from a database.
"""

import numpy as np

from ..models._terms import (
    FORCES as FORCES,
    PAPER_TERMS as PAPER_TERMS,
    VARIABLES as VARIABLES,
    evaluate_terms as evaluate_terms,
    parse_term as parse_term,
    term_variables as term_variables,
)


def paper_terms() -> dict:
    """A fresh copy of the eq. 30 term sets ``{force: [term, ...]}``."""
    return {k: list(v) for k, v in PAPER_TERMS.items()}


def design_matrix(data, terms, xp=np):
    """Design matrix of ``terms`` on a database (or mapping of variable arrays).

    Args:
        data: ``jaxhsv.data.Database`` or mapping variable name -> 1-D array.
        terms: sequence of term names.
        xp: ``numpy`` (default) or ``jax.numpy``.

    Returns:
        Array (n_samples, n_terms), vectorised (one product per column).
    """
    arrays = data.arrays if hasattr(data, "arrays") else data
    needed = term_variables(terms)
    return (
        evaluate_terms(terms, {k: arrays[k] for k in needed if k in arrays}, xp=xp)
        if needed
        else (xp.ones((len(next(iter(arrays.values()))), len(terms))))
    )
