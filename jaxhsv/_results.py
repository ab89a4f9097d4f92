"""One table of regime/validity codes, whose descriptions are the user-facing messages.

Codes are bit flags (int32) so that a point can carry several at once: a batched result stores
``regime = flag_a | flag_b | ...`` and ``describe(code)`` turns it back into words. ``OK`` is 0.
The numeric values are part of the file formats (databases store them) and must never change.
"""

import enum


class Regime(enum.IntFlag):
    """Per-point validity/regime flags carried through jit/vmap (docs/contract.md §12)."""

    OK = 0
    NONFINITE_INPUT = 1 << 0
    DETACHED_SHOCK = 1 << 1
    PRANDTL_MEYER_LIMIT = 1 << 2
    THERMAL_CHOKING = 1 << 3
    INLET_UNSTART = 1 << 4
    SUBSONIC = 1 << 5
    ATMOSPHERE_RANGE = 1 << 6
    OUT_OF_FIT_RANGE = 1 << 7
    OUT_OF_TABLE1_RANGE = 1 << 8
    NEGATIVE_PRESSURE = 1 << 9
    STRUCTURAL_ENVELOPE = 1 << 10
    NEGATIVE_FUEL = 1 << 11


_MESSAGES = {
    Regime.NONFINITE_INPUT: "an input was NaN or infinite",
    Regime.DETACHED_SHOCK: "turning angle exceeds the maximum deflection: the shock is detached",
    Regime.PRANDTL_MEYER_LIMIT: "expansion exceeds the Prandtl-Meyer limit (nu >= nu_max)",
    Regime.THERMAL_CHOKING: "heat addition exceeds the Rayleigh limit: the combustor thermally chokes",
    Regime.INLET_UNSTART: "inlet flow is not supersonic after the inlet shock (unstart)",
    Regime.SUBSONIC: "a Mach number that must be supersonic is <= 1",
    Regime.ATMOSPHERE_RANGE: "altitude is outside the US76 table (-16,404 ft to 282,152 ft)",
    Regime.OUT_OF_FIT_RANGE: "a variable is outside the range its curve fit was made over",
    Regime.OUT_OF_TABLE1_RANGE: "a variable is outside the paper's Table 1 ranges",
    Regime.NEGATIVE_PRESSURE: "linear piston theory gave a negative surface pressure",
    Regime.STRUCTURAL_ENVELOPE: "a flexible coordinate is outside the modelled range",
    Regime.NEGATIVE_FUEL: "fuel equivalence ratio phi < 0 (heat removal): outside the model",
}

# Codes that make a point invalid (its numbers are NaN); the others are warnings only.
INVALID = (
    Regime.NONFINITE_INPUT
    | Regime.DETACHED_SHOCK
    | Regime.PRANDTL_MEYER_LIMIT
    | Regime.THERMAL_CHOKING
    | Regime.INLET_UNSTART
    | Regime.SUBSONIC
    | Regime.ATMOSPHERE_RANGE
    | Regime.NEGATIVE_FUEL
)


def describe(code) -> list[str]:
    """Human-readable list of the flags set in ``code`` (an int or 0-d array)."""
    code = int(code)
    if code == 0:
        return ["ok"]
    out = [msg for flag, msg in _MESSAGES.items() if code & int(flag)]
    unknown = code & ~sum(int(f) for f in _MESSAGES)
    if unknown:
        out.append(f"unknown flag bits {unknown:#x}")
    return out


def names(code) -> list[str]:
    """Flag names set in ``code`` (``['OK']`` for 0)."""
    code = int(code)
    if code == 0:
        return ["OK"]
    return [f.name for f in Regime if f and code & int(f)]


def is_valid(code):
    """True where no invalidating flag is set (works on ints and integer arrays)."""
    return (code & int(INVALID)) == 0


def flag(cond, code):
    """int32 ``code`` where ``cond`` else 0, elementwise (inside jit: how every stage ORs its
    regime bits into a point's code)."""
    import jax.numpy as jnp

    return jnp.where(cond, jnp.int32(int(code)), jnp.int32(0))
