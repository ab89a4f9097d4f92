"""Term libraries for the linear-in-coefficients curve fits of the control-oriented models.

A *term* is a product of powers of named variables, written as in the paper's Tables 2-6:
``"Ma"``, ``"alpha"``, ``"delta_e"``, ``"eta1"``, ``"eta_dot2"``, ``"Ma*alpha"``, ``"alpha^2"``,
``"alpha^3*phi"`` and ``"1"`` for the constant. A coefficient ``C = sum_k c_k * term_k``.

This module lives under ``jaxhsv.models`` (not ``jaxhsv.fitting``) because the curve-fit model
evaluates the same terms: dependencies flow models -> fitting, never back. ``jaxhsv.fitting.terms``
re-exports it.

Variables (units, docs/contract.md §1): ``Ma`` [-], ``V`` [ft/s], ``h`` [ft], ``alpha`` [rad],
``Q`` [rad/s], ``delta_e`` [rad], ``phi`` [-], ``eta1..3`` [ft*slug^0.5],
``eta_dot1..3`` [ft*slug^0.5/s].
"""

import re


VARIABLES = (
    "Ma",
    "V",
    "h",
    "alpha",
    "Q",
    "delta_e",
    "phi",
    "eta1",
    "eta2",
    "eta3",
    "eta_dot1",
    "eta_dot2",
    "eta_dot3",
)

# The force-coefficient names, in the order of the paper's "fitting errors" list (section 3.3).
FORCES = ("C_L", "C_D", "C_T", "C_M", "C_N1", "C_N2", "C_N3")

_N_TERMS = ("Ma", "alpha", "delta_e", "eta1", "eta2", "eta3", "1")

# Paper eq. 30, term sets exactly as in Tables 2-6 (C_M's "C_M^{eta1}" read as C_M^{eta1}*eta1,
# docs/contract.md §9 erratum).
PAPER_TERMS = {
    "C_L": ("Ma", "alpha", "delta_e", "eta1", "eta3", "eta_dot2", "1"),
    "C_D": (
        "Ma",
        "alpha",
        "delta_e",
        "eta1",
        "eta3",
        "Ma*alpha",
        "Ma*delta_e",
        "alpha*delta_e",
        "alpha^2",
        "delta_e^2",
        "1",
    ),
    "C_T": (
        "Ma",
        "alpha",
        "phi",
        "alpha^3*phi",
        "alpha^2*phi",
        "alpha*phi",
        "Ma*phi",
        "eta1",
        "eta2",
        "eta3",
        "1",
    ),
    "C_M": ("Ma", "alpha", "delta_e", "eta1", "eta_dot2", "eta_dot3", "1"),
    "C_N1": _N_TERMS,
    "C_N2": _N_TERMS,
    "C_N3": _N_TERMS,
}

_FACTOR = re.compile(r"^([A-Za-z_][A-Za-z_0-9]*)(?:(?:\^|\*\*)([0-9]+))?$")


def parse_term(term: str) -> tuple[tuple[str, int], ...]:
    """Parse a term name into ``((variable, power), ...)``; ``"1"`` gives ``()``.

    Accepted: products with ``*`` of factors ``name`` or ``name^k`` / ``name**k`` (k a positive
    integer); repeated factors are merged (``"alpha*alpha"`` == ``"alpha^2"``). Source: ours (the
    notation of the paper's Tables 2-6 in ASCII).

    Raises:
        ValueError: unknown variable name, bad power, or malformed term.
    """
    if not isinstance(term, str):
        raise ValueError(f"term must be a string; got {term!r}")
    s = term.replace(" ", "")
    if s == "1":
        return ()
    if not s:
        raise ValueError("term must not be empty (use '1' for the constant)")
    powers: dict[str, int] = {}
    # split on single '*' but keep '**' as a power operator
    for factor in re.split(r"(?<!\*)\*(?!\*)", s):
        m = _FACTOR.match(factor)
        if not m:
            raise ValueError(f"term={term!r}: cannot parse factor {factor!r} (use name or name^k)")
        name, k = m.group(1), int(m.group(2) or 1)
        if name not in VARIABLES:
            raise ValueError(
                f"term={term!r}: unknown variable {name!r}; valid: {', '.join(VARIABLES)}"
            )
        if k < 1:
            raise ValueError(f"term={term!r}: power of {name} must be a positive integer; got {k}")
        powers[name] = powers.get(name, 0) + k
    return tuple(powers.items())


def term_variables(terms) -> tuple[str, ...]:
    """The variables used by a sequence of terms, in ``VARIABLES`` order."""
    used = {v for t in terms for v, _ in parse_term(t)}
    return tuple(v for v in VARIABLES if v in used)


def evaluate_terms(terms, variables, xp=None):
    """Evaluate terms on arrays of variables: the design matrix.

    Args:
        terms: sequence of term strings (see ``parse_term``).
        variables: mapping variable name -> array (all the same shape ``batch``), in the units
            of the module docstring.
        xp: array namespace (``numpy`` or ``jax.numpy``); default ``jax.numpy``.

    Returns:
        Array of shape ``batch + (len(terms),)``; the column of ``"1"`` is ones. Powers are
        integer powers (``x**k`` with a Python int), so gradients are finite at x = 0.

    Raises:
        ValueError: a term uses a variable missing from ``variables``.
    """
    if xp is None:
        import jax.numpy as xp
    parsed = [parse_term(t) for t in terms]
    cols = []
    ref = None
    for t, factors in zip(terms, parsed):
        col = None
        for name, k in factors:
            if name not in variables:
                raise ValueError(f"term {t!r} needs variable {name!r}, which is not in the data")
            x = xp.asarray(variables[name])
            f = x if k == 1 else x**k
            col = f if col is None else col * f
        cols.append(col)
        if col is not None and ref is None:
            ref = col
    if ref is None:  # only constants: need a shape and dtype from the inputs
        ref = xp.asarray(next(iter(variables.values())))
    cols = [xp.ones_like(ref) if c is None else c for c in cols]
    return xp.stack(cols, axis=-1)
