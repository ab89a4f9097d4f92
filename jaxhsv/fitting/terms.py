"""Term libraries for linear-in-coefficients fits (paper eq. 30): re-exported from
``jaxhsv.models._terms`` (which the curve-fit model also uses, so imports flow one way).

``PAPER_TERMS`` maps each force coefficient to its eq. 30 / Tables 2-6 term names;
``EXTENDED_TERMS`` adds the terms eq. 30 misses for our physics-based model (docs/data.md
§6a); ``term_set(name)`` picks one by name (``"paper"``, ``"extended"``);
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


def _extend(base, added):
    """``base`` with ``added`` inserted before its constant (so "1" stays last, as in eq. 30)."""
    body = [t for t in base if t != "1"]
    return tuple(body + [t for t in added if t not in body] + ["1"])


# Terms added to eq. 30 (ours; selected by forward stepwise regression on a
# 20,000-sample FPM database over the fit envelope, then made uniform per group; docs/data.md
# section 6a). Why, by group:
# - phi, phi^2 (and Ma*phi, alpha*phi): the nozzle plume's pressure on the aftbody grows with the
#   fuel equivalence ratio. Eq. 30 lets phi act on thrust only, but the aftbody pressure also
#   loads drag (its axial component; C_D R^2 0.92 -> 0.99 with phi alone), lift, moment and the
#   modal forces (the aftbody is the beam's aft cantilever: C_N2 R^2 0.57 -> 0.92 with phi alone).
# - delta_e^2, alpha*delta_e, alpha^2, alpha*delta_e^2: the elevator and the panels are
#   oblique-shock / expansion surfaces, whose pressure is not linear in the turn angle; eq. 30
#   keeps only linear alpha, delta_e in C_L, C_M and C_Ni.
# - Ma*alpha (C_L), Ma*alpha*phi, Ma*alpha^2 (C_T): the Mach dependence of the lift slope and
#   of the inlet capture (the paper has Ma*phi in C_T only).
_N_ADDED = ("phi", "phi^2", "Ma*phi", "alpha^2", "alpha*delta_e", "delta_e^2")
EXTENDED_ADDED = {
    "C_L": ("phi", "phi^2", "alpha^2", "Ma*alpha"),
    "C_D": ("phi", "phi^2", "Ma*phi", "alpha*phi"),
    "C_T": ("phi^2", "Ma*alpha*phi", "Ma*alpha^2"),
    "C_M": ("phi", "phi^2", "alpha^2", "delta_e^2", "alpha*delta_e^2"),
    "C_N1": _N_ADDED,
    "C_N2": _N_ADDED,
    "C_N3": _N_ADDED,
}
EXTENDED_TERMS = {f: _extend(PAPER_TERMS[f], EXTENDED_ADDED[f]) for f in FORCES}

#: Named term sets for ``jaxhsv fit --terms NAME``.
TERM_SETS = {"paper": PAPER_TERMS, "extended": EXTENDED_TERMS}


def paper_terms() -> dict:
    """A fresh copy of the eq. 30 term sets ``{force: [term, ...]}``."""
    return {k: list(v) for k, v in PAPER_TERMS.items()}


def term_set(name: str) -> dict:
    """A fresh copy of a named term set: ``"paper"`` (eq. 30) or ``"extended"``.

    Raises:
        ValueError: unknown name.
    """
    if name not in TERM_SETS:
        raise ValueError(f"term set {name!r} is not one of {sorted(TERM_SETS)}")
    return {k: list(v) for k, v in TERM_SETS[name].items()}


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
