"""The vehicle's parameter table: every parameter by dotted path, with unit, source, description
and the physical range that validation enforces (docs/vehicle.md).

A parameter's name is its dotted path in the `Vehicle` pytree and in a vehicle file
(``"x_cg"``, ``"beam.ei"``, ``"zeta"``). `ALIASES` maps the paper's symbols (and a few spellings
of the docs) onto those names. Values are in the units of the table (the units of the fields);
angles are in rad.

Source tags: [paper] the paper, [lit] literature-quoted value for the Bolender-Doman vehicle,
[parker] Parker et al. 2007, [ours] a choice of this project (docs/model.md), [calibrated] set by
the calibration of the shipped vehicle (scripts/calibrate_beam.py, scripts/calibrate_trim.py).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re

import numpy as np


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One row of the parameter table.

    Attributes:
        name: dotted path (``"x_cg"``, ``"beam.ei"``).
        unit: unit of the value (``"-"`` for dimensionless).
        source: provenance tag of the literature vehicle's value (``"[lit]"``, ...).
        description: one line.
        lo, hi: valid range (None = unbounded).
        lo_open, hi_open: exclude the bound itself.
        kind: ``"scalar"``, ``"vec3"`` (shape (3,)), ``"vector"`` (1-D, any length) or
            ``"int"`` (a static integer of the beam).
    """

    name: str
    unit: str
    source: str
    description: str
    lo: float | None
    hi: float | None
    lo_open: bool = False
    hi_open: bool = False
    kind: str = "scalar"

    def range_text(self) -> str:
        """The valid range as text, e.g. ``(0, 5000] slug/ft``."""
        lb = "(" if (self.lo_open or self.lo is None) else "["
        rb = ")" if (self.hi_open or self.hi is None) else "]"
        lo = "-inf" if self.lo is None else f"{self.lo:.6g}"
        hi = "inf" if self.hi is None else f"{self.hi:.6g}"
        u = "" if self.unit == "-" else f" {self.unit}"
        return f"{lb}{lo}, {hi}{rb}{u}"

    def in_range(self, a) -> np.ndarray:
        """Boolean mask of the entries of ``a`` inside the range."""
        a = np.asarray(a, dtype=float)
        ok = np.isfinite(a)
        if self.lo is not None:
            ok &= (a > self.lo) if self.lo_open else (a >= self.lo)
        if self.hi is not None:
            ok &= (a < self.hi) if self.hi_open else (a <= self.hi)
        return ok


_DEG30 = math.radians(30.0)

_P = Parameter
#: The parameter table, in file order.
PARAMETERS: tuple[Parameter, ...] = (
    _P("L", "ft", "[lit]", "total length, nose to tail, = L_f + L_n + L_a",
       0.0, 500.0, lo_open=True),
    _P("L_f", "ft", "[lit]", "forebody length, nose to inlet", 0.0, 500.0, lo_open=True),
    _P("L_n", "ft", "[lit]", "engine/nacelle length", 0.0, 500.0, lo_open=True),
    _P("L_a", "ft", "[lit]", "aftbody length", 0.0, 500.0, lo_open=True),
    _P("tau_1U", "rad", "[lit]", "upper surface angle to the body reference line, "
       "paper's tau_1", 0.0, _DEG30, lo_open=True, hi_open=True),
    _P("tau_1L", "rad", "[lit]", "lower forebody angle to the body reference line, "
       "paper's tau_2", 0.0, _DEG30, lo_open=True, hi_open=True),
    _P("h_i", "ft", "[lit]", "inlet height, body to cowl lip", 0.0, 50.0, lo_open=True),
    _P("m", "slug/ft", "[parker]", "the vehicle's mass per unit span: the rigid body's and "
       "the structure's total (beam distribution plus point masses), one number",
       0.0, 5000.0, lo_open=True),
    _P("Iyy", "slug ft^2/ft", "[parker]", "pitch inertia per unit span about the CG",
       0.0, 1.0e8, lo_open=True),
    _P("x_cg", "ft", "[ours]", "CG position aft of the nose, inside the outline",
       0.0, 500.0),
    _P("z_cg", "ft", "[ours]", "CG position below the body reference line", -50.0, 50.0),
    _P("x_hinge", "ft", "[ours]", "elevator hinge (leading edge) aft of the nose, > L_f",
       0.0, 500.0),
    _P("z_hinge", "ft", "[ours]", "elevator hinge below the body reference line", -50.0, 50.0),
    _P("c_e", "ft", "[ours]", "elevator chord", 0.0, 100.0, lo_open=True),
    _P("eta_c", "-", "[ours]", "combustion efficiency", 0.0, 1.0, lo_open=True),
    _P("f_st", "-", "[lit]", "stoichiometric fuel/air mass ratio, H2-air", 0.0, 1.0,
       lo_open=True),
    _P("H_f", "BTU/lbm", "[lit]", "fuel heating value", 0.0, 1.0e6, lo_open=True),
    _P("A_d", "-", "[lit]", "diffuser exit/inlet area ratio", 0.0, 10.0, lo_open=True),
    _P("A_n", "-", "[ours]", "internal nozzle exit/inlet area ratio; the quoted 6.35 does "
       "not fit the outline", 0.0, 10.0, lo_open=True),
    _P("h_thrust", "ft", "[ours]", "thrust line below the duct top wall at the engine",
       -50.0, 50.0),
    _P("zeta", "-", "[lit]", "structural damping ratios of the three elastic modes", 0.0, 1.0,
       kind="vec3"),
    _P("S_ref", "ft^2/ft", "[parker]", "reference area per unit span for coefficients",
       0.0, 1.0e4, lo_open=True),
    _P("c_ref", "ft", "[parker]", "reference chord", 0.0, 1.0e3, lo_open=True),
    _P("z_T", "ft", "[parker]", "thrust moment arm of the curve-fit models", -100.0, 100.0),
    _P("T_wall", "degR", "[ours]", "wall temperature for Eckert's reference-temperature method",
       0.0, 6000.0, lo_open=True),
    _P("beam.length", "ft", "[lit]", "beam length, = L", 0.0, 500.0, lo_open=True),
    _P("beam.mass_shape", "-", "[ours]", "log-Legendre coefficients of the beam's mass "
       "distribution m(xi) = m0 exp(sum mass_shape_j P_j+1(s)); m0 follows from m",
       -10.0, 10.0, kind="vector"),
    _P("beam.ei", "lbf ft^2/ft", "[ours]", "level EI0 of the beam's bending stiffness EI(xi)",
       0.0, 1.0e13, lo_open=True),
    _P("beam.ei_shape", "-", "[ours]", "log-Legendre coefficients of the beam's EI(xi)",
       -10.0, 10.0, kind="vector"),
    _P("beam.point_positions", "ft", "[ours]", "positions of the beam's point masses aft of "
       "the nose, each in [0, L]", 0.0, 500.0, kind="vector"),
    _P("beam.point_masses", "slug/ft", "[ours]", "the beam's point masses, as many as "
       "beam.point_positions", 0.0, 5000.0, kind="vector"),
    _P("beam.n_basis", "-", "[ours]", "number of assumed-mode basis functions of the beam",
       3, 40, kind="int"),
    _P("beam.n_quad", "-", "[ours]", "Gauss-Legendre nodes of the beam, >= 2 n_basis + 4; "
       "default max(48, 3 n_basis + 24)", 2, 4096, kind="int"),
)

#: name -> `Parameter`.
TABLE: dict[str, Parameter] = {p.name: p for p in PARAMETERS}

#: Documented aliases (the paper's symbols and the docs' spellings) -> parameter name.
ALIASES: dict[str, str] = {
    "tau_1": "tau_1U",  # paper's tau_1: upper surface angle
    "tau_2": "tau_1L",  # paper's tau_2: lower forebody angle (NOT the derived aftbody angle)
    "I_yy": "Iyy",
    "beam.EI": "beam.ei",
    "beam.m0": "beam.mass_per_length",
    "beam.EI0": "beam.ei",
}

#: Quantities derived from the parameters (shown by ``jaxhsv vehicle``, never set).
DERIVED: dict[str, str] = {
    "tau_3": "aftbody angle to the upper surface (paper's tau_3; geometry(vehicle).tau_2 in "
             "code), derived from the outline closure: change L_a, L, tau_1U, tau_1L, h_i, A_d "
             "or A_n instead",
    "beam.mass_per_length": "the level m0 of the beam's distributed mass, derived from the "
                            "vehicle's one mass: m0 = (m - sum of beam.point_masses) / "
                            "int exp(sum mass_shape_j P_j+1) dxi; set m (and beam.mass_shape, "
                            "beam.point_masses for the distribution) instead",
    "beam.total_mass": "the beam's total mass (int m dxi + point masses), always equal to m: "
                       "set m instead",
}

#: Parameters whose calibrated-vehicle value comes from the calibration (besides those of
#: jaxhsv/vehicle/calibrated_vehicle.json, which are added at run time).
CALIBRATED_BEAM = ("beam.mass_shape", "beam.ei", "beam.ei_shape", "beam.n_basis", "beam.n_quad")

MASSES_STATEMENT = (
    "The vehicle has one mass, m (slug/ft; 300 [parker] in the literature vehicle, the trim "
    "calibration's value in the calibrated one): the rigid body's mass in the equations of "
    "motion and the total mass of the structure. The beam gives the distribution (beam."
    "mass_shape, beam.point_masses); its level beam.mass_per_length follows from m. Changing m "
    "changes the flexible modes too (same stiffness, frequencies ~ 1/sqrt(m))."
)


def resolve_name(name) -> str:
    """The parameter name for ``name`` (an alias is mapped); ValueError for anything else,
    listing the close valid names."""
    if not isinstance(name, str):
        raise ValueError(f"vehicle parameter name {name!r} must be a string")
    if name in TABLE:
        return name
    if name in ALIASES and ALIASES[name] in TABLE:
        return ALIASES[name]
    if name in ALIASES:  # an alias of a derived quantity
        raise ValueError(f"vehicle parameter {name!r} ({ALIASES[name]}) cannot be set: "
                         f"{DERIVED[ALIASES[name]]}")
    if name in DERIVED:
        raise ValueError(f"vehicle parameter {name!r} cannot be set: {DERIVED[name]}")
    close = difflib.get_close_matches(name, list(TABLE) + list(ALIASES), n=4, cutoff=0.6)
    if not close:  # e.g. the field without its "beam." prefix
        close = [n for n in TABLE if n.endswith("." + name)]
    hint = (f"did you mean {', '.join(repr(c) for c in close)}?" if close
            else f"valid names: {', '.join(TABLE)}")
    raise ValueError(f"unknown vehicle parameter {name!r}; {hint} (`jaxhsv vehicle` lists them)")


def _short(value) -> str:
    s = repr(value)
    return s if len(s) <= 60 else s[:57] + "..."


def _is_number(x) -> bool:
    return (isinstance(x, (int, float, np.integer, np.floating))
            and not isinstance(x, (bool, np.bool_)))


def range_error(p: Parameter, a, where="vehicle.") -> str:
    """The one-line message for values ``a`` of ``p`` outside its range (or non-finite)."""
    a = np.asarray(a, dtype=float)
    label = f"{where}{p.name}"
    if a.ndim:
        idx = int(np.flatnonzero(~p.in_range(a.reshape(-1)))[0]) if a.size else 0
        bad = a.reshape(-1)[idx:idx + 1]
        label += f"[{idx}]"
    else:
        bad = a
    shown = f"{float(bad.reshape(-1)[0]):.10g}" if bad.size else "?"
    u = "" if p.unit == "-" else f" {p.unit}"
    if not np.all(np.isfinite(bad)):
        return f"{label}={shown}{u} must be finite ({p.description})"
    rng = p.range_text()
    if p.unit == "rad":
        shown += f" rad ({float(bad.reshape(-1)[0]) * 180 / math.pi:.6g} deg)"
        u = ""
        lo, hi = (0.0 if p.lo is None else p.lo), (0.0 if p.hi is None else p.hi)
        rng += f" = ({math.degrees(lo):.6g}, {math.degrees(hi):.6g}) deg"
    return f"{label}={shown}{u} is outside the valid range {rng} ({p.description})"


def coerce_value(name: str, value, old_shape=None):
    """Check one user value for parameter ``name`` (already resolved) and return it as a
    NumPy float array (or a Python int for ``kind="int"``).

    Checks the type (a number, or a list of numbers for array parameters; never a string or a
    bool), the shape (``old_shape`` for scalars and ``zeta``; 1-D for the beam's vectors),
    finiteness and the physical range. Tracers (``jax.core.Tracer``) are returned unchecked.
    """
    import jax

    p = TABLE[name]
    if isinstance(value, jax.core.Tracer):
        return value
    if p.kind == "int":
        ok = _is_number(value) or (hasattr(value, "shape") and np.shape(value) == ())
        if not ok:
            raise ValueError(f"vehicle parameter {name}={_short(value)} must be an integer")
        f = float(np.asarray(value))
        if not (math.isfinite(f) and f == int(f)):
            raise ValueError(f"vehicle parameter {name}={_short(value)} must be an integer")
        if not p.in_range(f):
            raise ValueError(range_error(p, f))
        return int(f)
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None or isinstance(
            value, dict):
        want = "a number" if p.kind == "scalar" else "a list of numbers"
        raise ValueError(
            f"vehicle parameter {name}={_short(value)} must be {want} [{p.unit}], not "
            f"{type(value).__name__}")
    if isinstance(value, (list, tuple)):
        if p.kind == "scalar":
            raise ValueError(f"vehicle parameter {name}={_short(value)} must be a number "
                             f"[{p.unit}], not a list")
        if not all(_is_number(e) for e in value):
            raise ValueError(f"vehicle parameter {name}={_short(value)} must be a flat list of "
                             f"numbers [{p.unit}]")
    a = np.asarray(value)
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.floating)
                               or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"vehicle parameter {name}={_short(value)} must be numeric [{p.unit}]")
    if p.kind == "scalar":
        want = ()
    elif p.kind == "vec3":
        want = (3,)
    else:
        want = None
    if want is not None and old_shape is not None:
        want = tuple(old_shape)
    if (want is None and a.ndim != 1) or (want is not None and a.shape != want):
        w = "a 1-D list" if want is None else f"shape {want}"
        raise ValueError(f"vehicle parameter {name} must have {w}; got shape {a.shape} "
                         f"({_short(value)})")
    if not np.all(p.in_range(a)):
        raise ValueError(range_error(p, a))
    return a


def parse_set(item: str):
    """``"NAME=VALUE"`` (the CLI's ``--set``) -> ``(NAME, value)``; VALUE is a number (``nan``
    and ``inf`` are parsed, then refused as non-finite by the checks) or a JSON list."""
    import json

    if not isinstance(item, str) or "=" not in item:
        raise ValueError(f"--set {item!r} must be NAME=VALUE (e.g. x_cg=58.5)")
    name, text = (s.strip() for s in item.split("=", 1))
    if not name:
        raise ValueError(f"--set {item!r} has no NAME (expected NAME=VALUE, e.g. x_cg=58.5)")
    resolve_name(name)
    try:
        return name, float(text)
    except ValueError:
        pass
    # bare nan / inf inside a list are read as JSON's NaN / Infinity (refused later, by name)
    text_json = re.sub(r"(?i)\b(nan)\b", "NaN", text)
    text_json = re.sub(r"(?i)\b(inf|infinity)\b", "Infinity", text_json)
    try:
        value = json.loads(text_json, parse_constant=float)
    except json.JSONDecodeError:
        raise ValueError(f"--set {name}={text!r}: VALUE must be a number or a JSON list of "
                         "numbers (e.g. zeta=[0.02,0.03,0.02])") from None
    return name, value
