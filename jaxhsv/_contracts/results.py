"""One table of regime/validity codes, whose descriptions are the user-facing messages.

Codes are bit flags (int32) so that a point can carry several at once: a batched result stores
``regime = flag_a | flag_b | ...`` and ``describe(code)`` turns it back into words. ``OK`` is 0.
The numeric values are part of the file formats (databases store them) and must never change.
"""

import enum
import math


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


# ------------------------------------------------------------------- which variable, which range
# The range flags (OUT_OF_TABLE1_RANGE, OUT_OF_FIT_RANGE) say only that *a* variable is outside;
# these host-side helpers name it, with its value and the range, for messages and JSON.

#: Display unit and factor from internal units (ft/s, ft, rad) of the variables that ranges
#: refer to (the names of ``jaxhsv.paper.TABLE1`` and of a coefficient set's fit ranges).
_DEG = math.degrees(1.0)  # display factor of an angle in rad
_DISPLAY = {
    "V": ("ft/s", 1.0),
    "h": ("ft", 1.0),
    "Ma": ("", 1.0),
    "alpha": ("deg", _DEG),
    "delta_e": ("deg", _DEG),
    "Q": ("deg/s", _DEG),
    "phi": ("", 1.0),
}


def _display(name):
    if name in _DISPLAY:
        return _DISPLAY[name]
    if name.startswith("eta_dot"):
        return "ft*slug^0.5/s", 1.0
    if name.startswith("eta"):
        return "ft*slug^0.5", 1.0
    return "", 1.0


def outside_ranges(values, ranges, *, source="") -> list[dict]:
    """The variables of ``values`` that lie outside ``ranges``, in display units.

    Args:
        values: ``{name: number or array}`` in internal units (V ft/s, h ft, angles rad, eta
            ft*slug^0.5); an array (e.g. a trajectory) is reported by its value furthest
            outside the range.
        ranges: ``{name: (lo, hi)}`` in the same units (names missing from ``values`` are
            skipped).
        source: what the ranges are (e.g. ``"Table 1"``), copied into each entry.

    Returns:
        One dict per variable outside: ``{"variable", "value", "range": [lo, hi], "unit",
        "source"}``, angles in degrees (unit ``"deg"``).
    """
    import numpy as np

    out = []
    for name, (lo, hi) in ranges.items():
        if name not in values:
            continue
        v = np.asarray(values[name], dtype=float).ravel()
        v = v[np.isfinite(v)]
        if v.size == 0:
            continue
        below, above = lo - v.min(), v.max() - hi
        if below <= 0 and above <= 0:
            continue
        worst = float(v.min() if below >= above else v.max())
        unit, k = _display(name)
        out.append({"variable": name, "value": worst * k, "range": [lo * k, hi * k],
                    "unit": unit, "source": source})
    return out


def format_outside(item) -> str:
    """One entry of ``outside_ranges`` in words: ``eta2 = -0.096454 ft*slug^0.5 is outside
    [-0.03, 0.04] (Table 1)``."""
    unit = f" {item['unit']}" if item["unit"] else ""
    lo, hi = item["range"]
    src = f" ({item['source']})" if item.get("source") else ""
    return f"{item['variable']} = {item['value']:.5g}{unit} is outside [{lo:.5g}, {hi:.5g}]{src}"


def range_explanations(code, values, fit_ranges=None) -> list[dict]:
    """``outside_ranges`` for the range flags set in ``code``: the paper's Table 1 ranges for
    ``OUT_OF_TABLE1_RANGE``, ``fit_ranges`` (``{name: (lo, hi)}``, e.g. a coefficient set's
    ``range_dict``) for ``OUT_OF_FIT_RANGE``."""
    from ..paper import TABLE1

    code = int(code)
    out = []
    if code & int(Regime.OUT_OF_TABLE1_RANGE):
        out += outside_ranges(values, TABLE1, source="Table 1")
    if code & int(Regime.OUT_OF_FIT_RANGE) and fit_ranges:
        out += outside_ranges(values, dict(fit_ranges), source="fit range")
    return out


def explain(code, values=None, fit_ranges=None) -> list[str]:
    """``describe(code)``, each range flag's message followed by the variables of ``values``
    outside the range, their values and the range (``range_explanations``)."""
    code = int(code)
    msgs = describe(code)
    if values is None:
        return msgs
    items = range_explanations(code, values, fit_ranges)
    for flag, src in ((Regime.OUT_OF_TABLE1_RANGE, "Table 1"),
                      (Regime.OUT_OF_FIT_RANGE, "fit range")):
        mine = [format_outside({**d, "source": ""}) for d in items if d["source"] == src]
        if code & int(flag) and mine:
            i = msgs.index(_MESSAGES[flag])
            msgs[i] = f"{msgs[i]}: " + "; ".join(mine)
    return msgs
