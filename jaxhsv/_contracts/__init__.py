"""Numerical contracts shared by every discipline (private; docs/contract.md).

- ``safe``: grad-safe primitives (``double_where``, ``safe_sqrt``, ...), each tested at its
  singular point.
- ``validate``: checks of concrete arguments at the public boundary (``ValueError`` naming the
  argument, its value and the valid range).
- ``results``: the regime bit flags (``jaxhsv.Regime``) and their messages.

Units and constants are public, in ``jaxhsv.units``; the paper's numbers in ``jaxhsv.paper``.
"""
