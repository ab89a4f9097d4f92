"""Trim, linearisation, poles/zeros and modal analysis (SPEC section 10)."""

from ._trim import (
    TrimBounds as TrimBounds,
    TrimCode as TrimCode,
    TrimError as TrimError,
    TrimResult as TrimResult,
    residual_names as residual_names,
    trim as trim,
)
