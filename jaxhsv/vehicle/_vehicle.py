"""The vehicle: one immutable, differentiable parameter pytree (docs/contract.md §4, §5, §7, 11).

Frames (docs/contract.md §1): the geometry frame has its origin at the nose tip, xi measured aft along
the body reference line and zeta positive down. Body axes (forces) have x forward, z down, about
the centre of gravity. All lengths are ft, angles rad, per unit span.

Provenance tags: [paper] the paper, [lit] literature-quoted value for the Bolender-Doman
vehicle (not verified against the original table), [parker] Parker et al. 2007, [ours] a choice
of this project (reason in docs/model.md), [calibrated] set by the shipped calibration.

Every parameter (dotted name, unit, source, valid range) is in `jaxhsv.vehicle.PARAMETERS`;
vehicle files and their loader are in ``_files.py`` (docs/vehicle.md).
"""

from __future__ import annotations

import dataclasses
import os

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import units
from .._compile.jit import compiled
from .._contracts.validate import _fmt, is_concrete
from ._params import PARAMETERS, coerce_value, range_error, resolve_name


# Quoted literature values that this model does not use literally (see docs/model.md).
TAU_2_QUOTED_DEG = 14.342  # deg, aftbody angle relative to the upper surface [lit]; the outline
#                            closure of the other [lit] values gives 14.41 deg, which we use.
A_N_QUOTED = 6.35  # internal nozzle exit/inlet area ratio [lit]; A_n*h_i = 22 ft does not fit the
#                    outline (docs/contract.md §7), so the default nozzle is our geometric reading.

_CALIBRATED_JSON = os.path.join(os.path.dirname(__file__), "calibrated_vehicle.json")


@dataclasses.dataclass(frozen=True)
class Options:
    """Static model switches (they change the computation graph).

    Attributes:
        viscous: include Eckert reference-temperature skin friction (paper section 2.2.3).
        unsteady: include linear piston-theory terms from the structural motion (paper 2.2.2).
        friction: ``"turbulent"`` (Schultz-Grunow, default) or ``"laminar"`` (Blasius) local C_f.
        rigid_rate_piston: add the rigid pitch-rate normal velocity Q x r to the piston terms
            (off by default: the paper's model has no such term, docs/contract.md §6.2).
        n_nodes: Gauss-Legendre nodes per surface (static) [ours].
    """

    viscous: bool = True
    unsteady: bool = True
    friction: str = "turbulent"
    rigid_rate_piston: bool = False
    n_nodes: int = 16

    def __post_init__(self):
        if self.friction not in ("turbulent", "laminar"):
            raise ValueError(
                f"options.friction={self.friction!r} is not one of 'turbulent', 'laminar'"
            )
        if int(self.n_nodes) < 2:
            raise ValueError(f"options.n_nodes={self.n_nodes} must be >= 2")


def _f(x):
    return jnp.asarray(x, dtype=float)


class Vehicle(eqx.Module):
    """The flexible hypersonic vehicle as a differentiable pytree.

    Every array field is differentiable (``eqx.filter_grad`` w.r.t. the whole vehicle works);
    ``options`` is static. Build with `literature_vehicle` / `calibrated_vehicle` /
    `load_vehicle` (a vehicle file, docs/vehicle.md) or change a field with ``eqx.tree_at`` /
    `apply_overrides` (which checks the value; ``tree_at`` does not, `PhysicsModel` does).
    Names, units, sources and valid ranges of every field: `jaxhsv.vehicle.PARAMETERS`.

    Attributes:
        L: total length [ft] [lit 100]. Must equal L_f + L_n + L_a (outline closure).
        L_f: forebody length, nose to inlet [ft] [lit 47].
        L_n: engine/nacelle length [ft] [lit 20].
        L_a: aftbody length [ft] [lit 33].
        tau_1U: upper surface angle to the body reference line [rad] [lit 3 deg] (paper's tau_1).
        tau_1L: lower forebody angle [rad] [lit 6.2 deg] (paper's tau_2). The aftbody angle
            tau_2 (paper's tau_3) is *derived* from outline closure (14.41 deg at the defaults;
            the quoted 14.342 deg is `TAU_2_QUOTED_DEG`), see `geometry`.
        h_i: inlet height, body to cowl lip [ft] [lit 3.5].
        m: the vehicle's mass per unit span [slug/ft] [parker 300; calibrated]: the mass of
            the rigid-body equations of motion and the total mass of the structure, one number
            (docs/vehicle.md, "Mass"). The beam's distributed level ``beam.mass_per_length``
            follows from it (`structure`).
        Iyy: pitch inertia per unit span about the CG [slug ft^2/ft] [parker 5.0e5].
        x_cg: CG position, distance aft of the nose [ft] [ours].
        z_cg: CG position below the reference line (zeta) [ft] [ours].
        x_hinge: elevator hinge (leading edge) aft of the nose [ft] [ours].
        z_hinge: elevator hinge below the reference line [ft] [ours].
        c_e: elevator chord [ft] [ours].
        eta_c: combustion efficiency [-] [ours].
        f_st: stoichiometric fuel/air mass ratio, H2-air [-] [lit 0.0291].
        H_f: fuel heating value [BTU/lbm] [lit 51,500].
        A_d: diffuser exit/inlet area ratio [-] [lit 1.0].
        A_n: internal nozzle exit/inlet area ratio [-] [ours 1.5; quoted 6.35 = `A_N_QUOTED`
            cannot fit the outline]. The nozzle exit height is A_d*A_n*h_i and sets the nacelle
            underside slope.
        h_thrust: depth of the thrust line below the body surface at the engine (zeta of the
            inlet top plus this) [ft] [ours: mid-duct, h_i/2].
        beam: the structure (`jaxhsv.structure.Beam`): its stiffness, its mass *shape* and
            point masses; its distributed mass level is derived from ``m`` (`structure`).
        zeta: structural damping ratios of the three elastic modes [-] [lit 0.02].
        S_ref: reference area per unit span for coefficients [ft^2/ft] [parker 17].
        c_ref: reference chord [ft] [parker 17].
        z_T: thrust moment arm used by the curve-fit models [ft] [parker 8.36].
        T_wall: wall temperature for Eckert's method [degR] [ours 2000].
        options: static `Options`.
    """

    L: jax.Array
    L_f: jax.Array
    L_n: jax.Array
    L_a: jax.Array
    tau_1U: jax.Array
    tau_1L: jax.Array
    h_i: jax.Array
    m: jax.Array
    Iyy: jax.Array
    x_cg: jax.Array
    z_cg: jax.Array
    x_hinge: jax.Array
    z_hinge: jax.Array
    c_e: jax.Array
    eta_c: jax.Array
    f_st: jax.Array
    H_f: jax.Array
    A_d: jax.Array
    A_n: jax.Array
    h_thrust: jax.Array
    beam: eqx.Module
    zeta: jax.Array
    S_ref: jax.Array
    c_ref: jax.Array
    z_T: jax.Array
    T_wall: jax.Array
    options: Options = eqx.field(static=True, default=Options())

    def __check_init__(self):
        # Only concrete vehicles are checked: under jit the fields are tracers (and tree_at /
        # unflatten never call this anyway).
        if is_concrete(self):
            validate(self)

    @property
    def structure(self):
        """The beam the flexible modes are computed from: ``beam`` with its distributed mass
        level set so that its total mass (distribution plus point masses) equals ``m``.

        The model always uses this, never ``beam`` directly, so a vehicle changed with
        ``eqx.tree_at(lambda v: v.m, ...)`` (or differentiated with respect to ``m``) has a
        structure of that mass, with the same stiffness: heavier means lower frequencies.
        """
        return _tie_mass(self.beam, self.m)


def _tie_mass(beam, m):
    # A beam type without a mass distribution (duck-typed structures) is used as it is.
    if not all(hasattr(beam, a) for a in ("mass_per_length", "mass_shape", "point_masses")):
        return beam
    from ..structure import with_total_mass

    return with_total_mass(beam, m)


def tie_structure(vehicle: Vehicle) -> Vehicle:
    """``vehicle`` with ``beam.mass_per_length`` stored as `Vehicle.structure` derives it from
    ``m`` (what the model uses either way; this makes the stored field say the same)."""
    beam = vehicle.structure
    if beam is vehicle.beam:
        return vehicle
    return eqx.tree_at(lambda v: v.beam, vehicle, beam)


def _scalar(v, name):
    a = np.asarray(v, dtype=float)
    if a.shape != ():
        raise ValueError(f"vehicle.{name} must be a scalar; got shape {a.shape}")
    if not np.isfinite(a):
        raise ValueError(f"vehicle.{name}={float(a)} must be finite")
    return float(a)


def _check_table(vehicle):
    """Every parameter of the table (`jaxhsv.vehicle.PARAMETERS`) present on ``vehicle``: type,
    shape, finiteness and physical range, in table order (message: name, value, range, unit)."""
    for p in PARAMETERS:
        try:
            leaf = _get_path(vehicle, p.name)
        except AttributeError:  # e.g. a beam type without point masses
            continue
        if p.kind == "int":
            if isinstance(leaf, bool) or not isinstance(leaf, (int, np.integer)):
                raise ValueError(f"vehicle.{p.name}={leaf!r} must be an integer")
            if not p.in_range(leaf):
                raise ValueError(range_error(p, leaf))
            continue
        if isinstance(leaf, (str, bool)) or leaf is None:
            raise ValueError(f"vehicle.{p.name}={leaf!r} must be a number [{p.unit}]")
        a = np.asarray(leaf)
        if a.dtype == bool or not np.issubdtype(a.dtype, np.number):
            raise ValueError(f"vehicle.{p.name}={leaf!r} must be numeric [{p.unit}]")
        want = {"scalar": (), "vec3": (3,)}.get(p.kind)
        if (want is None and a.ndim != 1) or (want is not None and a.shape != want):
            w = "1-D" if want is None else f"of shape {want}"
            raise ValueError(f"vehicle.{p.name} must be {w}; got shape {a.shape}")
        if not np.all(p.in_range(a)):
            raise ValueError(range_error(p, a))


def _point_in_polygon(px, py, poly):
    """Even-odd rule point-in-polygon test (NumPy, concrete values only)."""
    inside = False
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if (y1 > py) != (y2 > py):
            xc = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
            if px < xc:
                inside = not inside
    return inside


def canonical(vehicle: Vehicle) -> Vehicle:
    """The same vehicle with every floating-point leaf a strongly typed array.

    A leaf set by ``eqx.tree_at(lambda v: v.x_cg, veh, 57.0)`` is a Python float, and one set to
    ``jnp.asarray(57.0)`` is a *weakly typed* array. Both are legal, but a Python float is a
    static value to ``equinox.filter_jit`` and a weak type is a different abstract signature, so
    every program of the model would be compiled again for that vehicle (for a Python float,
    once per value). Here such leaves become arrays of the vehicle's own float dtype (that of
    ``m``, or JAX's default float), which changes no number: a weak or Python scalar takes the
    dtype of the arrays it meets anyway. Tracers, integer and boolean leaves are left alone.
    """
    ref = vehicle.m
    if isinstance(ref, jax.Array) and jnp.issubdtype(ref.dtype, jnp.floating):
        dtype = ref.dtype
    else:
        dtype = jnp.result_type(float)

    def fix(x):
        if isinstance(x, float):
            return jnp.asarray(x, dtype)
        if (isinstance(x, jax.Array) and not isinstance(x, jax.core.Tracer)
                and x.aval.weak_type and jnp.issubdtype(x.dtype, jnp.floating)):
            return jnp.asarray(x, x.dtype)
        return x

    leaves, treedef = jax.tree_util.tree_flatten(vehicle)
    fixed = [fix(x) for x in leaves]
    if all(a is b for a, b in zip(leaves, fixed)):
        return vehicle
    return jax.tree_util.tree_unflatten(treedef, fixed)


def validate(vehicle: Vehicle) -> Vehicle:
    """Check a concrete vehicle and raise ``ValueError`` naming the first bad parameter.

    Checks: every parameter of the table (`jaxhsv.vehicle.PARAMETERS`, docs/vehicle.md) has its
    type and shape and is finite and inside its physical range (lengths, mass, inertia, areas
    and temperatures positive; angles in (0, 30) deg; 0 < eta_c <= 1; zeta in [0, 1]); the
    outline closes (L_f + L_n + L_a = L to
    1e-9 relative); the aftbody rises aft (closure angle in (0, 60) deg); the CG lies inside the
    outline; the elevator hinge lies aft of the inlet; the beam length (if it has one) equals L,
    its mass/stiffness leaves are positive and its point masses lie on it (as many positions as
    masses, each in [0, L]) and sum to less than m. Tracer-valued vehicles are returned unchecked.

    Args:
        vehicle: the `Vehicle`.

    Returns:
        The same vehicle (for chaining).

    Raises:
        ValueError: naming the parameter, its value and the valid range.
    """
    if not is_concrete(vehicle):
        return vehicle
    _check_table(vehicle)
    v = {name: _scalar(getattr(vehicle, name), name) for name in ("L", "L_f", "L_n", "L_a", "m")}
    tot = v["L_f"] + v["L_n"] + v["L_a"]
    if abs(tot - v["L"]) > 1e-9 * v["L"]:
        raise ValueError(
            f"vehicle outline does not close: L_f + L_n + L_a = {tot:.6g} ft but L = {v['L']:.6g}"
            " ft (they must be equal)"
        )
    g = _geometry_jit(vehicle)  # one compiled program, not ~17 eager ones
    t2 = float(g.tau_2)
    if not 0 < t2 < 60 * units.DEG:
        raise ValueError(
            f"vehicle geometry gives an aftbody closure angle tau_2={t2 / units.DEG:.6g} deg "
            "outside (0, 60) deg; check tau_1U, tau_1L, L_a, h_i, A_n"
        )
    h_e = float(g.h_exit)
    poly = np.asarray(g.outline_geo)
    xc, zc = float(vehicle.x_cg), float(vehicle.z_cg)
    if not _point_in_polygon(xc, zc, [tuple(p) for p in poly]):
        raise ValueError(
            f"vehicle CG (x_cg={xc:.6g} ft, z_cg={zc:.6g} ft) lies outside the body outline"
        )
    if not float(vehicle.x_hinge) > v["L_f"]:
        raise ValueError(
            f"vehicle.x_hinge={float(vehicle.x_hinge):.6g} ft must be aft of the inlet "
            f"(> L_f = {v['L_f']:.6g} ft)"
        )
    if not h_e > 0:
        raise ValueError(f"vehicle nozzle exit height A_d*A_n*h_i={h_e:.6g} ft must be > 0")
    beam = vehicle.beam
    bl = getattr(beam, "length", getattr(beam, "L", None))
    if bl is not None and is_concrete(bl) and np.ndim(bl) == 0:
        if abs(float(bl) - v["L"]) > 1e-9 * v["L"]:
            raise ValueError(
                f"vehicle.beam length {float(bl):.6g} ft must equal vehicle.L = {v['L']:.6g} ft"
            )
    pp, pm = getattr(beam, "point_positions", None), getattr(beam, "point_masses", None)
    if pp is not None and pm is not None and np.shape(pp) != np.shape(pm):
        raise ValueError(
            f"vehicle.beam.point_positions (shape {np.shape(pp)}) and vehicle.beam.point_masses "
            f"(shape {np.shape(pm)}) must have the same length"
        )
    if pp is not None and bl is not None and np.size(pp):
        a = np.asarray(pp, dtype=float)
        if np.any((a < 0) | (a > float(bl))):
            raise ValueError(
                f"vehicle.beam.point_positions={_fmt(a)} ft must each lie in [0, L] = "
                f"[0, {float(bl):.6g}] ft"
            )
    if pm is not None and np.size(pm) and is_concrete(pm):
        carried = float(np.sum(np.asarray(pm, dtype=float)))
        if not carried < v["m"]:
            raise ValueError(
                f"vehicle.beam.point_masses sum to {carried:.6g} slug/ft, which must be less "
                f"than the vehicle's mass m = {v['m']:.6g} slug/ft (the beam's distributed mass "
                "is m minus the point masses, docs/vehicle.md \"Mass\")"
            )
    for name, strict in (("mass_per_length", True), ("ei", True), ("point_masses", False)):
        leaf = getattr(beam, name, None)
        if leaf is None or not eqx.is_array(leaf):
            continue
        a = np.asarray(leaf, dtype=float)
        if np.any(~np.isfinite(a)) or np.any(a <= 0 if strict else a < 0):
            rel = ">" if strict else ">="
            raise ValueError(f"vehicle.beam.{name}={_fmt(a)} must be finite and {rel} 0")
    return vehicle


class DerivedGeometry(eqx.Module):
    """Geometry derived from a `Vehicle` by `geometry` (all differentiable).

    Points are (xi, zeta) in the geometry frame [ft]. Surfaces are straight panels; for each,
    ``start``/``end`` (leading/trailing edge), ``length`` [ft], outward normal ``normal`` and aft
    tangent ``tangent`` in body axes (x forward, z down), ``centroid`` relative to the CG in body
    axes [ft].

    Attributes:
        nose, inlet, cowl, exit_low, exit_top, tail: outline points (geometry frame) [ft].
        outline_geo: (6, 2) closed polygon nose -> inlet -> cowl -> exit_low -> exit_top -> tail.
        tau_2: derived aftbody lower-surface angle relative to the upper surface [rad].
        theta_a: aftbody surface angle to the body reference line (= tau_1U + tau_2) [rad].
        eps_n: nacelle underside slope, positive when the floor descends aft [rad].
        h_exit: internal nozzle exit height A_d*A_n*h_i [ft].
        z_thrust: thrust line below the CG (body z) [ft].
        surfaces: dict name -> dict(start, end, length, normal, tangent, centroid).
    """

    nose: jax.Array
    inlet: jax.Array
    cowl: jax.Array
    exit_low: jax.Array
    exit_top: jax.Array
    tail: jax.Array
    outline_geo: jax.Array
    tau_2: jax.Array
    theta_a: jax.Array
    eps_n: jax.Array
    h_exit: jax.Array
    z_thrust: jax.Array
    surfaces: dict

    @property
    def outline(self):
        return self.outline_geo


SURFACES = ("upper", "forebody", "nacelle", "aftbody")


def to_body(vehicle, pts):
    """Geometry-frame points (..., 2) [ft] -> body axes relative to the CG (x fwd, z down)."""
    pts = jnp.asarray(pts)
    return jnp.stack([vehicle.x_cg - pts[..., 0], pts[..., 1] - vehicle.z_cg], axis=-1)


def _panel(vehicle, start, end, outward_sign):
    d = end - start
    length = jnp.sqrt(jnp.sum(d * d))
    tg = d / length  # geometry-frame aft tangent
    tangent = jnp.stack([-tg[0], tg[1]])  # body axes
    # Outward normal: rotate the body tangent by +-90 deg; sign chosen per surface.
    normal = outward_sign * jnp.stack([tangent[1], -tangent[0]])
    centroid = to_body(vehicle, 0.5 * (start + end))
    return dict(start=start, end=end, length=length, normal=normal, tangent=tangent,
                centroid=centroid)


def geometry(vehicle: Vehicle) -> DerivedGeometry:
    """Derived outline and panels of a vehicle (pure, differentiable in every parameter).

    Outline reading [ours, docs/model.md]: nose (0, 0); upper surface straight to the tail at
    (L, -L tan tau_1U); lower forebody to the inlet top (L_f, L_f tan tau_1L); the duct top wall
    continues level to the nozzle exit top (L_f + L_n, same zeta); the cowl lip is h_i below the
    inlet top; the nacelle underside runs straight from the cowl lip to the nozzle exit bottom,
    A_d*A_n*h_i below the duct top (level at the defaults); the aftbody runs from the nozzle exit
    top to the tail, its angle tau_2 to the upper surface follows from closure (14.41 deg at the
    docs/contract.md §4 defaults; the quoted 14.342 deg is kept as TAU_2_QUOTED_DEG).

    Args:
        vehicle: the `Vehicle`.

    Returns:
        `DerivedGeometry`.
    """
    L, L_f, L_n = vehicle.L, vehicle.L_f, vehicle.L_n
    x_e = L_f + L_n
    tail_x = x_e + vehicle.L_a
    z_f = L_f * jnp.tan(vehicle.tau_1L)
    zero = jnp.zeros_like(z_f)
    nose = jnp.stack([zero, zero])
    inlet = jnp.stack([L_f, z_f])
    cowl = jnp.stack([L_f, z_f + vehicle.h_i])
    h_exit = vehicle.A_d * vehicle.A_n * vehicle.h_i
    exit_low = jnp.stack([x_e, z_f + h_exit])
    exit_top = jnp.stack([x_e, z_f])
    tail = jnp.stack([tail_x, -tail_x * jnp.tan(vehicle.tau_1U)])
    del L
    theta_a = jnp.arctan2(exit_top[1] - tail[1], tail[0] - exit_top[0])
    tau_2 = theta_a - vehicle.tau_1U
    eps_n = jnp.arctan2(exit_low[1] - cowl[1], exit_low[0] - cowl[0])
    surfaces = {
        "upper": _panel(vehicle, nose, tail, -1.0),
        "forebody": _panel(vehicle, nose, inlet, 1.0),
        "nacelle": _panel(vehicle, cowl, exit_low, 1.0),
        "aftbody": _panel(vehicle, exit_top, tail, 1.0),
    }
    z_thrust = z_f + vehicle.h_thrust - vehicle.z_cg
    outline = jnp.stack([nose, inlet, cowl, exit_low, exit_top, tail])
    return DerivedGeometry(nose=nose, inlet=inlet, cowl=cowl, exit_low=exit_low,
                           exit_top=exit_top, tail=tail, outline_geo=outline, tau_2=tau_2,
                           theta_a=theta_a, eps_n=eps_n, h_exit=h_exit, z_thrust=z_thrust,
                           surfaces=surfaces)


def _defaults():
    D = units.DEG
    return dict(
        L=100.0, L_f=47.0, L_n=20.0, L_a=33.0,  # [lit]
        tau_1U=3.0 * D, tau_1L=6.2 * D, h_i=3.5,  # [lit]
        m=300.0, Iyy=5.0e5,  # [parker]
        x_cg=57.7, z_cg=1.0,  # [ours]: x_cg balances M near the Table 7 trim (docs)
        x_hinge=85.0, z_hinge=9.0, c_e=15.0,  # [ours]
        eta_c=0.9, f_st=0.0291, H_f=51500.0,  # eta_c [ours]; f_st, H_f [lit]
        A_d=1.0, A_n=1.5, h_thrust=1.75,  # A_d [lit]; A_n, h_thrust [ours]
        zeta=(0.02, 0.02, 0.02),  # [lit]
        S_ref=17.0, c_ref=17.0, z_T=8.36,  # [parker]
        T_wall=2000.0,  # [ours]
    )


def make_vehicle(beam, options: Options | None = None, **overrides) -> Vehicle:
    """Build a `Vehicle` from the defaults of `literature_vehicle` with keyword overrides.

    Args:
        beam: a `jaxhsv.structure.Beam`: its stiffness, mass shape and point masses are used;
            its distributed mass level is replaced by the one that makes its total mass equal
            the vehicle's ``m`` (docs/vehicle.md, "Mass").
        options: static `Options` (default `Options()`).
        **overrides: any scalar field of `Vehicle` (units as in its docstring).

    Returns:
        A validated `Vehicle` (ValueError naming the parameter if invalid).
    """
    kw = _defaults()
    unknown = set(overrides) - set(kw)
    if unknown:
        raise ValueError(f"unknown vehicle parameter(s): {sorted(unknown)}")
    kw.update(overrides)
    kw = {k: _f(val) for k, val in kw.items()}
    return Vehicle(beam=_tie_mass(beam, kw["m"]), options=options or Options(), **kw)


def literature_vehicle(options: Options | None = None) -> Vehicle:
    """The literature vehicle: docs/contract.md §4 defaults, `literature_beam()`, our documented
    choices for what the literature does not give (CG, elevator, eta_c, T_wall, A_n, thrust line).

    Args:
        options: static `Options` (default: all effects on, turbulent friction).

    Returns:
        `Vehicle` (float arrays in JAX's default float dtype at call time).
    """
    from ..structure import literature_beam

    return make_vehicle(literature_beam(), options)


def _get_path(obj, path):
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def apply_overrides(vehicle: Vehicle, params: dict) -> Vehicle:
    """Return a new vehicle with the parameters named by dotted paths replaced.

    Names are those of the parameter table (`jaxhsv.vehicle.PARAMETERS`, docs/vehicle.md) or
    their documented aliases (`jaxhsv.vehicle.ALIASES`, e.g. the paper's ``tau_1``, ``tau_2``).
    Each value is checked before it is used: a number for a scalar, a list of numbers for an
    array (``zeta`` of length 3; the beam's shape coefficients and point masses of any length,
    point positions and masses of the same length), finite and inside the parameter's physical
    range. ``beam.n_basis`` / ``beam.n_quad`` rebuild the beam (a changed ``n_basis`` without
    ``n_quad`` takes the default ``n_quad``).

    Args:
        vehicle: the `Vehicle`.
        params: ``{"x_cg": 54.0, "beam.ei": 2.0e8, "zeta": [0.02, 0.03, 0.02], ...}`` in the
            units of the table.

    Returns:
        A new, validated `Vehicle` (``eqx.tree_at``; an array keeps the field's dtype).

    Raises:
        ValueError: one line naming the parameter: unknown name (with the close valid names),
            wrong type or shape, non-finite, out of range, or an invalid resulting vehicle.
    """
    if not isinstance(params, dict):
        raise ValueError(f"vehicle parameters must be a dict NAME -> value; got "
                         f"{type(params).__name__}")
    resolved = {}
    for path, value in params.items():
        name = resolve_name(path)
        if name in resolved:
            raise ValueError(f"vehicle parameter {name!r} is given twice (as {path!r} and an "
                             "alias or name of it)")
        resolved[name] = value
    static = {}
    for name, value in resolved.items():
        if name in ("beam.n_basis", "beam.n_quad"):
            static[name] = coerce_value(name, value)
            continue
        try:
            old = _get_path(vehicle, name)
        except AttributeError as exc:
            raise ValueError(f"vehicle parameter {name!r} does not exist on this vehicle's "
                             f"{type(vehicle.beam).__name__}") from exc
        if not eqx.is_array(old):
            raise ValueError(f"vehicle parameter {name!r} is not an array field")
        shape = None if name.startswith("beam.") and np.ndim(old) == 1 else np.shape(old)
        checked = coerce_value(name, value, shape)
        new = jnp.asarray(checked, dtype=old.dtype)
        vehicle = eqx.tree_at(lambda v, p=name: _get_path(v, p), vehicle, new)
    if static:
        vehicle = _rebuild_beam(vehicle, static)
    return validate(tie_structure(vehicle))


def _rebuild_beam(vehicle, static):
    from ..structure import Beam

    b = vehicle.beam
    if not isinstance(b, Beam):
        raise ValueError(f"beam.n_basis / beam.n_quad can only be set on a jaxhsv.structure.Beam,"
                         f" not {type(b).__name__}")
    n_basis = static.get("beam.n_basis", b.n_basis)
    n_quad = static.get("beam.n_quad", b.n_quad if n_basis == b.n_basis else None)
    beam = Beam(b.length, b.mass_per_length, b.ei, mass_shape=b.mass_shape,
                ei_shape=b.ei_shape, point_positions=b.point_positions,
                point_masses=b.point_masses, n_basis=n_basis, n_quad=n_quad)
    return dataclasses.replace(vehicle, beam=beam)


def _calibrated_base(options: Options | None = None) -> Vehicle:
    """The calibrated vehicle: `calibrated_beam()` and the committed trim calibration."""
    from ..structure import calibrated_beam
    from ._files import read_vehicle_file

    veh = make_vehicle(calibrated_beam(), options)
    if os.path.exists(_CALIBRATED_JSON):
        _, params = read_vehicle_file(_CALIBRATED_JSON, definition=True)
        veh = apply_overrides(veh, params)
    return veh


def calibrated_vehicle(options: Options | None = None, path: str | None = None) -> Vehicle:
    """The paper-calibrated vehicle: the literature vehicle with `calibrated_beam()` and then the
    overrides of ``jaxhsv/vehicle/calibrated_vehicle.json`` if that file exists (written by the
    trim calibration, format ``{"parameters": {"<dotted.path>": value}, "provenance": {...}}``).

    Args:
        options: static `Options`.
        path: a vehicle file (docs/vehicle.md) to load instead: it is a change to its ``base``
            (default ``"calibrated"``, i.e. applied on top of this calibrated vehicle), exactly
            as `load_vehicle` reads it. An explicit path must exist.

    Returns:
        `Vehicle`. Calibration is not validation: see docs/contract.md §11.

    Raises:
        FileNotFoundError: ``path`` is given and no such file exists (without ``path``, a missing
            committed file means no trim overrides: the beam-calibrated literature vehicle).
        ValueError: the file is malformed or names a bad parameter (one line, see
            `load_vehicle`).

    Achieved (shipped files; scripts/calibrate_beam.py and scripts/calibrate_trim.py):
        - beam: omega = 19.743700, 47.785100, 94.820300 rad/s against eq. 27, relative errors
          -3.6e-11, +1.5e-11, +3.0e-11 (log-Legendre P2/P4 mass and EI shapes, n_basis 24;
          calibrated at 300 slug/ft, its stiffness scaled with the calibrated m, so the
          structure of total mass m keeps these frequencies);
        - trim at Mach 8, 85,000 ft: alpha 0.57582 deg, delta_e 7.99705 deg, phi 0.519139
          against Table 7's 0.5758, 7.9968, 0.51914 (errors +0.003 %, +0.003 %, -0.0001 %),
          with m 319.82 slug/ft, x_cg 59.164 ft, z_cg 1.0002 ft, c_e 16.245 ft, x_hinge
          84.393 ft, eta_c 0.6586, T_wall 1742.2 degR (beam.ei 2.0954e8 lbf ft^2/ft);
        - NOT reached: eta = (0.3643, -0.0965, 0.0168), i.e. (-0.0844, +0.0224, -0.0039) in the
          paper's normalisation (hypothesis B, `jaxhsv.structure.eta_to_paper`), against Table
          7's (-0.15266, -0.013716, -0.0019934); the physical deflections at this trim are
          Delta tau_1 = -0.081, Delta tau_2 = +0.186 deg against the paper's -2.3835, +0.7047 deg.
          No plausible beam with eq. 27 held reaches them (best |Delta tau_1| 0.46 deg, with the
          trim moved): scripts/calibrate_deflections.py, docs/structure.md "reachable set".
    """
    if path is None:
        return _calibrated_base(options)
    if not os.path.isfile(path):
        raise FileNotFoundError(
            f"calibrated_vehicle: path={path!r} is not a file (expected a vehicle file, "
            "docs/vehicle.md; leave path=None for the committed calibration)"
        )
    from ._files import load_vehicle

    return load_vehicle(path, options=options)


def with_options(vehicle: Vehicle, **changes) -> Vehicle:
    """A copy of ``vehicle`` with some static `Options` changed (e.g. ``viscous=False``).

    Args:
        vehicle: the `Vehicle`.
        **changes: fields of `Options`.

    Returns:
        New `Vehicle` (static options are not pytree leaves, so ``eqx.tree_at`` cannot do this).
    """
    opts = dataclasses.replace(vehicle.options, **changes)
    return dataclasses.replace(vehicle, options=opts)


# `geometry` as one compiled point program for `validate` (concrete vehicles): evaluated op by
# op it dispatched about 17 small programs, each a persistent-cache read in a warm CLI call.
_geometry_jit = compiled(geometry, kind="point", inline_under_trace=False)
