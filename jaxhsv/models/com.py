"""Control-oriented curve-fit models (paper section 3.3, eqs. 29-30; docs/contract.md §9).

A control-oriented model (COM) replaces the physics-based forces by linear-in-coefficients curve
fits of the force coefficients (eq. 29)::

    L = qbar S C_L,  D = qbar S C_D,  T = qbar S C_T,  M = z_T T + qbar c S C_M,
    N_i = qbar S C_Ni  (i = 1, 2, 3),

each ``C = sum_k c_k term_k(Ma, alpha, delta_e, phi, eta, eta_dot)`` with the term sets of
eq. 30 (``jaxhsv.models._terms.PAPER_TERMS``). ``CoefficientSet`` holds the terms and values (an
immutable pytree: the values are leaves, so ``jax.grad`` with respect to coefficients works),
the ranges the fit was made over, its goodness-of-fit statistics and its provenance.
``CurveFitModel`` turns a set into an ``AbstractModel`` usable by the equations of motion, trim,
linearisation, simulation and the database generator.

Built-in sets: ``paper_coefficients()`` (Tables 2-6 as printed), ``fitted_coefficients()``
(fitted by ``scripts/fit_com.py`` to the physics-based model of the paper-calibrated vehicle,
shipped as ``jaxhsv/models/data/fitted_coefficients.json``) and
``fitted_extended_coefficients()`` (the extended term set with the trim-consistency term,
``fitted_coefficients_extended.json``; docs/data.md §6a). Parker's rigid COM is
``jaxhsv.models.parker``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import paper as _paper, units
from .._contracts.results import Regime
from ..runtime._io import atomic_write_text as _atomic_write_text
from . import _terms
from .base import AbstractModel, Breakdown, Forces


class COMBreakdown(Breakdown):
    """Breakdown of a curve-fit model's forces (`CurveFitModel.forces`, paper eq. 29).

    Attributes (scalars for one flight condition; NaN where the point is invalid):
        Ma: freestream Mach number [-].
        qbar: dynamic pressure [lbf/ft^2].
        C_L, C_D, C_T, C_M: lift, drag, thrust and pitching-moment coefficients [-] (a force
            the set does not fit is 0).
        C_N1, C_N2, C_N3: generalised-force coefficients [-].
    """

    Ma: jax.Array
    qbar: jax.Array
    C_L: jax.Array
    C_D: jax.Array
    C_T: jax.Array
    C_M: jax.Array
    C_N1: jax.Array
    C_N2: jax.Array
    C_N3: jax.Array


# Parker et al. (2007) reference quantities [parker], docs/contract.md §9. The paper gives none.
PARKER_S = 17.0  # ft^2 per ft of span, reference area [parker]
PARKER_C_REF = 17.0  # ft, mean aerodynamic chord [parker]
PARKER_Z_T = 8.36  # ft, thrust moment arm [parker]
PARKER_MASS = 300.0  # slug/ft [parker]
PARKER_IYY = 5.0e5  # slug*ft^2/ft [parker]
PAPER_OMEGA = _paper.OMEGA  # rad/s, paper eq. 27
LIT_ZETA = (0.02, 0.02, 0.02)  # structural damping ratio [lit], docs/contract.md §5

# Table 1 of the paper: the ranges the curve fits were made over (internal units: rad).
TABLE1_RANGES = dict(_paper.TABLE1)

US76_H_MIN = -16404.0  # ft, lower end of the US76 table (docs/contract.md §2)
US76_H_MAX = 282152.0  # ft, upper end of the US76 table (docs/contract.md §2)


def _canonical_json(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default)


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if hasattr(o, "shape"):
        return np.asarray(o).tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


class CoefficientSet(eqx.Module):
    """An immutable set of curve-fit coefficients for some or all of the seven force coefficients.

    Attributes:
        forces: names of the fitted coefficients, a subset of
            ``("C_L", "C_D", "C_T", "C_M", "C_N1", "C_N2", "C_N3")`` (static).
        terms: for each force, its term names (static), e.g. ``("Ma", "alpha", ..., "1")``.
        values: for each force, a float64 NumPy array of coefficient values (pytree leaves), in
            the units that make ``C`` dimensionless with the variables in Mach, rad, ft*slug^0.5.
        ranges: ``((variable, lo, hi), ...)`` the fit was made over (static); the curve-fit model
            flags ``Regime.OUT_OF_FIT_RANGE`` outside them.
        stats_json: goodness-of-fit statistics as canonical JSON (static; see ``stats``).
        provenance_json: where the set came from, as canonical JSON (static; see ``provenance``).

    Build with ``CoefficientSet.from_dict``; save/load with ``save``/``load`` (atomic JSON).
    """

    forces: tuple = eqx.field(static=True)
    terms: tuple = eqx.field(static=True)
    values: tuple
    ranges: tuple = eqx.field(static=True, default=())
    stats_json: str = eqx.field(static=True, default="{}")
    provenance_json: str = eqx.field(static=True, default="{}")

    def __check_init__(self):
        if len(self.forces) != len(self.terms) or len(self.forces) != len(self.values):
            raise ValueError("CoefficientSet: forces, terms and values must have the same length")
        for f, t, v in zip(self.forces, self.terms, self.values):
            if f not in _terms.FORCES:
                raise ValueError(f"CoefficientSet: force={f!r} is not one of {_terms.FORCES}")
            for term in t:
                _terms.parse_term(term)
            if np.shape(v) != (len(t),):
                raise ValueError(
                    f"CoefficientSet: {f} has {len(t)} terms but values of shape {np.shape(v)}"
                )

    # -- construction / conversion --------------------------------------------------------------
    @classmethod
    def from_dict(cls, coefficients: Mapping, *, ranges=None, stats=None, provenance=None):
        """Build from ``{force: {term: value}}`` (insertion order of terms is kept).

        Args:
            coefficients: mapping force name -> mapping term name -> float.
            ranges: mapping variable -> (lo, hi) in internal units, or None.
            stats: JSON-able dict of fit statistics, or None.
            provenance: JSON-able dict, or None.
        """
        forces, terms, values = [], [], []
        for f, tv in coefficients.items():
            forces.append(str(f))
            terms.append(tuple(str(t) for t in tv))
            values.append(np.asarray([float(v) for v in tv.values()], dtype=np.float64))
        rng = tuple((str(k), float(lo), float(hi)) for k, (lo, hi) in (ranges or {}).items())
        return cls(
            forces=tuple(forces),
            terms=tuple(terms),
            values=tuple(values),
            ranges=rng,
            stats_json=_canonical_json(stats or {}),
            provenance_json=_canonical_json(provenance or {}),
        )

    def as_dict(self) -> dict:
        """``{force: {term: value}}`` with plain floats."""
        return {
            f: {t: float(x) for t, x in zip(ts, np.asarray(v))}
            for f, ts, v in zip(self.forces, self.terms, self.values)
        }

    @property
    def stats(self) -> dict:
        """Goodness of fit per force (see ``jaxhsv.fitting.goodness_of_fit``); {} if none."""
        return json.loads(self.stats_json)

    @property
    def provenance(self) -> dict:
        """Provenance dict (source, package version, vehicle, database header, ...)."""
        return json.loads(self.provenance_json)

    @property
    def range_dict(self) -> dict:
        """``{variable: (lo, hi)}`` of the fit ranges."""
        return {k: (lo, hi) for k, lo, hi in self.ranges}

    def terms_of(self, force: str) -> tuple:
        """Term names of ``force``."""
        return self.terms[self._index(force)]

    def values_of(self, force: str):
        """Coefficient values of ``force`` (array, same order as ``terms_of``)."""
        return self.values[self._index(force)]

    def coefficient(self, force: str, term: str) -> float:
        """One coefficient value, e.g. ``coefficient("C_L", "alpha")``."""
        ts = self.terms_of(force)
        if term not in ts:
            raise ValueError(f"term={term!r} is not in {force}'s terms {ts}")
        return float(np.asarray(self.values_of(force))[ts.index(term)])

    def _index(self, force):
        if force not in self.forces:
            raise ValueError(f"force={force!r} is not in this set; it has {self.forces}")
        return self.forces.index(force)

    def evaluate(self, force: str, variables: Mapping, xp=None):
        """The coefficient ``force`` at ``variables`` (mapping name -> array), any batch shape."""
        if xp is None:
            xp = jnp
        X = _terms.evaluate_terms(self.terms_of(force), variables, xp=xp)
        v = xp.asarray(self.values_of(force)).astype(X.dtype)
        return X @ v

    # -- JSON I/O -------------------------------------------------------------------------------
    def to_json(self) -> str:
        """JSON text (format ``jaxhsv-coefficients`` version 1; documented in docs/data.md)."""
        payload = {
            "format": "jaxhsv-coefficients",
            "format_version": 1,
            "coefficients": self.as_dict(),
            "ranges": {k: [lo, hi] for k, lo, hi in self.ranges},
            "stats": self.stats,
            "provenance": self.provenance,
        }
        return json.dumps(payload, indent=2, default=_json_default) + "\n"

    @classmethod
    def from_json(cls, text: str) -> CoefficientSet:
        """Inverse of ``to_json``. Raises ValueError on a malformed document."""
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"coefficient file is not valid JSON: {exc}") from exc
        if not isinstance(d, dict) or d.get("format") != "jaxhsv-coefficients":
            raise ValueError("not a jaxhsv coefficient file (missing format='jaxhsv-coefficients')")
        if int(d.get("format_version", 0)) != 1:
            raise ValueError(f"unsupported coefficient format_version={d.get('format_version')}")
        return cls.from_dict(
            d["coefficients"],
            ranges={k: tuple(v) for k, v in d.get("ranges", {}).items()},
            stats=d.get("stats"),
            provenance=d.get("provenance"),
        )

    def save(self, path) -> str:
        """Write atomically to ``path`` (temp file + rename); returns the path."""
        _atomic_write_text(path, self.to_json())
        return os.fspath(path)

    @classmethod
    def load(cls, path) -> CoefficientSet:
        """Read a set written by ``save``."""
        with open(path) as f:
            return cls.from_json(f.read())


def _us76(h):
    from ..atmosphere import us76

    st = us76(h)
    return st.rho, st.a


def _atmosphere_fn(atmosphere):
    if callable(atmosphere):
        return atmosphere
    if atmosphere == "us76":
        return _us76
    raise ValueError(f"atmosphere={atmosphere!r} must be 'us76' or a callable h -> (rho, a)")


class CurveFitModel(AbstractModel):
    """A control-oriented model from a ``CoefficientSet`` (paper eq. 29).

    Forces per unit span: ``L = qbar S C_L``, ``D = qbar S C_D``, ``T = qbar S C_T``,
    ``M = z_T T + qbar c_ref S C_M``, ``N_i = qbar S C_Ni`` with ``qbar = rho V^2 / 2`` and
    ``Ma = V / a`` from the atmosphere (US76 by default). Coefficients missing from the set are
    zero. Inputs outside the set's fit ranges set ``Regime.OUT_OF_FIT_RANGE`` (a warning: the
    numbers are still returned); non-finite inputs and altitudes outside US76 give NaN and
    ``NONFINITE_INPUT`` / ``ATMOSPHERE_RANGE``. n_modes = 3.

    Args:
        coeffs: the coefficient set.
        S: reference area per unit span [ft^2/ft], > 0.
        c_ref: reference chord [ft], > 0.
        z_T: thrust moment arm [ft] (M includes z_T T).
        mass: mass per unit span [slug/ft], > 0.
        Iyy: pitch inertia per unit span [slug*ft^2/ft], > 0.
        omega: elastic natural frequencies, 3 values [rad/s], > 0.
        zeta: damping ratios, 3 values [-], >= 0.
        g: gravity [ft/s^2], > 0.
        atmosphere: ``"us76"`` or a callable ``h -> (rho [slug/ft^3], a [ft/s])``.

    References:
        Paper eq. 29; docs/contract.md §9.
    """

    n_modes = 3

    coeffs: CoefficientSet
    S: float
    c_ref: float
    z_T: float
    _mass: float
    _Iyy: float
    _omega: np.ndarray
    _zeta: np.ndarray
    _g: float
    atmosphere: str | Callable = eqx.field(static=True)

    def __init__(
        self,
        coeffs: CoefficientSet,
        *,
        S: float = PARKER_S,
        c_ref: float = PARKER_C_REF,
        z_T: float = PARKER_Z_T,
        mass: float = PARKER_MASS,
        Iyy: float = PARKER_IYY,
        omega=PAPER_OMEGA,
        zeta=LIT_ZETA,
        g: float = units.G0,
        atmosphere="us76",
    ):
        from .._contracts import validate as _validate

        if not isinstance(coeffs, CoefficientSet):
            raise ValueError(f"coeffs must be a CoefficientSet; got {type(coeffs).__name__}")
        for name, val in (("S", S), ("c_ref", c_ref), ("mass", mass), ("Iyy", Iyy), ("g", g)):
            _validate.check_range(name, val, 0.0, None, lo_open=True)
        _validate.check_finite("z_T", z_T)
        _validate.check_shape("omega", omega, (3,))
        _validate.check_shape("zeta", zeta, (3,))
        _validate.check_range("omega", omega, 0.0, None, lo_open=True, unit="rad/s")
        _validate.check_range("zeta", zeta, 0.0, None)
        _atmosphere_fn(atmosphere)
        self.coeffs = coeffs
        self.S = S
        self.c_ref = c_ref
        self.z_T = z_T
        self._mass = mass
        self._Iyy = Iyy
        self._omega = np.asarray(omega, dtype=np.float64)
        self._zeta = np.asarray(zeta, dtype=np.float64)
        self._g = g
        self.atmosphere = atmosphere

    @property
    def mass(self):
        return jnp.asarray(self._mass)

    @property
    def Iyy(self):
        return jnp.asarray(self._Iyy)

    @property
    def g(self):
        return jnp.asarray(self._g)

    @property
    def omega(self):
        return jnp.asarray(self._omega)

    @property
    def zeta(self):
        return jnp.asarray(self._zeta)

    def speed_of_sound(self, h):
        """Speed of sound [ft/s] at altitude ``h`` [ft] in this model's atmosphere."""
        return _atmosphere_fn(self.atmosphere)(h)[1]

    def density(self, h):
        """Air density [slug/ft^3] at altitude ``h`` [ft] in this model's atmosphere."""
        return _atmosphere_fn(self.atmosphere)(h)[0]

    def coefficients(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi):
        """The seven force coefficients at one point (dict ``C_L`` ... ``C_N3``) plus ``Ma``,
        ``qbar`` [psf] and the variables dict; arguments as in ``forces``."""
        dtype = jnp.result_type(V, h, alpha, Q, eta, eta_dot, delta_e, phi, 1.0)
        cast = lambda x: jnp.asarray(x, dtype=dtype)
        V, h, alpha, Q, delta_e, phi = map(cast, (V, h, alpha, Q, delta_e, phi))
        eta, eta_dot = cast(eta), cast(eta_dot)
        rho, a = _atmosphere_fn(self.atmosphere)(h)
        rho, a = cast(rho), cast(a)
        Ma = V / a
        qbar = 0.5 * rho * V**2
        variables = {
            "Ma": Ma,
            "V": V,
            "h": h,
            "alpha": alpha,
            "Q": Q,
            "delta_e": delta_e,
            "phi": phi,
            "eta1": eta[0],
            "eta2": eta[1],
            "eta3": eta[2],
            "eta_dot1": eta_dot[0],
            "eta_dot2": eta_dot[1],
            "eta_dot3": eta_dot[2],
        }
        C = {}
        for f in _terms.FORCES:
            if f in self.coeffs.forces:
                C[f] = self.coeffs.evaluate(f, variables)
            else:
                C[f] = jnp.zeros((), dtype)
        return C, Ma, qbar, variables

    def forces(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
        """Forces per unit span at one point (paper eq. 29).

        Args:
            V: airspeed [ft/s]. h: altitude [ft]. alpha: angle of attack [rad].
            Q: pitch rate [rad/s] (unused by the eq. 30 terms unless a set uses ``Q``).
            eta, eta_dot: elastic coordinates and rates, shape (3,) [ft*slug^0.5(/s)].
            delta_e: elevator [rad]. phi: equivalence ratio [-].

        Returns:
            ``Forces`` with L, D, T [lbf/ft], M [lbf*ft/ft], N (3,), regime, and ``breakdown``
            (`COMBreakdown`: ``Ma``, ``qbar`` and the seven coefficients).
        """
        C, Ma, qbar, variables = self.coefficients(V, h, alpha, Q, eta, eta_dot, delta_e, phi)
        dtype = Ma.dtype
        S, c, zT = (jnp.asarray(x, dtype) for x in (self.S, self.c_ref, self.z_T))
        qS = qbar * S
        L = qS * C["C_L"]
        D = qS * C["C_D"]
        T = qS * C["C_T"]
        M = zT * T + qS * c * C["C_M"]
        N = jnp.stack([qS * C["C_N1"], qS * C["C_N2"], qS * C["C_N3"]])

        inputs = jnp.stack(
            [variables[k] for k in ("V", "h", "alpha", "Q", "delta_e", "phi")]
            + [variables[f"eta{i}"] for i in (1, 2, 3)]
            + [variables[f"eta_dot{i}"] for i in (1, 2, 3)]
        )
        nonfinite = ~jnp.all(jnp.isfinite(inputs))
        h = variables["h"]
        atm_bad = (h < US76_H_MIN) | (h > US76_H_MAX)
        out = jnp.zeros((), bool)
        for name, lo, hi in self.coeffs.ranges:
            x = variables[name]
            slack = 1e-9 * max(abs(hi - lo), 1.0)  # ours: boundary points count as inside
            out = out | (x < lo - slack) | (x > hi + slack)
        regime = (
            jnp.where(nonfinite, int(Regime.NONFINITE_INPUT), 0)
            | jnp.where(atm_bad, int(Regime.ATMOSPHERE_RANGE), 0)
            | jnp.where(out & ~nonfinite, int(Regime.OUT_OF_FIT_RANGE), 0)
        ).astype(jnp.int32)
        bad = nonfinite | atm_bad
        nan = lambda x: jnp.where(bad, jnp.nan, x)
        breakdown = COMBreakdown(Ma=nan(Ma), qbar=nan(qbar), **{k: nan(C[k]) for k in _terms.FORCES})
        return Forces(
            L=nan(L), D=nan(D), T=nan(T), M=nan(M), N=nan(N), regime=regime, breakdown=breakdown
        )


# ---------------------------------------------------------------------------------------------
# Built-in coefficient sets
# ---------------------------------------------------------------------------------------------

# Tables 2-6 as printed (jaxhsv.paper); the errata are in paper_coefficients' docstring.
_PAPER_TABLES = {f: dict(tv) for f, tv in _paper.TABLES_2_6.items()}

# The fitting errors the paper quotes (section 3.3), in the order L, D, T, M, N1, N2, N3.
PAPER_FITTING_ERRORS = {f: _paper.FITTING_ERRORS[f] for f in _terms.FORCES}


def paper_coefficients() -> CoefficientSet:
    """The paper's Tables 2-6, exactly as printed (variables in Mach, rad, ft*slug^0.5).

    Errata and inconsistencies (docs/contract.md §9), kept visible rather than "fixed":

    1. Eq. 30's C_M line prints ``C_M^{eta1}`` without its variable; it is read as
       ``C_M^{eta1} * eta1`` (Table 5 lists it among the linear terms).
    2. Table 6 has a stray ``C_N2^{delta_c}`` row (-0.0926) and a second ``C_N2^{delta_e}``
       (-0.0864). There is no ``delta_c`` variable in eq. 30, so the stray row is dropped; of the
       two ``delta_e`` rows the first (-0.0869, printed in the position the C_N1/C_N3 blocks have
       it) is used. The other two values are kept in ``provenance["dropped_rows"]``.
    3. The thrust table (Table 4) is not consistent with the rest: at the Table 7 trim
       (Mach 8, 85,000 ft, alpha = 0.5758 deg, phi = 0.51914, eta1 = -0.15266) the C_T terms sum
       to about -547 (dominated by C_T^{Ma phi} Ma phi ~ -527 and C_T^{eta1} eta1 ~ -20), i.e.
       a huge *negative* thrust, so the set as printed cannot trim at Table 7.
    4. S, c_ref, z_T, m and I_yy are not given; ``paper_com`` takes Parker et al.'s values
       (S = c_ref = 17 ft, z_T = 8.36 ft, m = 300 slug/ft, I_yy = 5e5 slug ft^2/ft) [parker],
       omega from eq. 27 and zeta = 0.02 [lit].

    Fit ranges: Table 1 (V 7500-11000 ft/s, alpha +-5 deg, delta_e +-10 deg, phi 0.05-1.5, eta
    and eta_dot as printed). Altitude is not part of Table 1 and is not range-checked.

    Returns:
        A ``CoefficientSet`` with the seven forces; ``stats`` holds the paper's quoted fitting
        errors and ``R^2 > 0.9``.
    """
    stats = {
        f: {"paper_fitting_error": e, "paper_r2": "> 0.9"} for f, e in PAPER_FITTING_ERRORS.items()
    }
    prov = {
        "source": "paper Tables 2-6 (as printed)",
        "errata": [
            "eq. 30 C_M^{eta1} read as C_M^{eta1}*eta1",
            "Table 6 stray C_N2^{delta_c} = -0.0926 dropped",
            "Table 6 duplicated C_N2^{delta_e}: -0.0869 used, -0.0864 dropped",
            "Table 4 (thrust) not self-consistent: C_T ~ -547 at the Table 7 trim",
            "S, c_ref, z_T, m, I_yy not given by the paper ([parker] values used by paper_com)",
        ],
        "dropped_rows": dict(_paper.TABLE6_DROPPED),
        "fit_ranges": "paper Table 1",
    }
    return CoefficientSet.from_dict(
        _PAPER_TABLES, ranges=TABLE1_RANGES, stats=stats, provenance=prov
    )


def paper_com(**kwargs) -> CurveFitModel:
    """``CurveFitModel`` of the paper's Tables 2-6 with Parker's reference quantities.

    Keyword arguments override the defaults of ``CurveFitModel`` (S = c_ref = 17 ft,
    z_T = 8.36 ft, m = 300 slug/ft, I_yy = 5e5 slug ft^2/ft [parker]; omega eq. 27; zeta = 0.02
    [lit]; g = 32.174 ft/s^2; US76). Not self-consistent (see ``paper_coefficients``).
    """
    return CurveFitModel(paper_coefficients(), **kwargs)


FITTED_COEFFICIENTS_PATH = os.path.join(
    os.path.dirname(__file__), "data", "fitted_coefficients.json"
)


# The extended term set (jaxhsv.fitting.terms.EXTENDED_TERMS) with the trim-consistency term,
# fitted by `python scripts/fit_com.py --terms extended` (docs/data.md §6a).
FITTED_EXTENDED_COEFFICIENTS_PATH = os.path.join(
    os.path.dirname(__file__), "data", "fitted_coefficients_extended.json"
)


def fitted_extended_coefficients() -> CoefficientSet:
    """The extended, trim-anchored set shipped as ``fitted_coefficients_extended.json``
    (``fitted_com(FITTED_EXTENDED_COEFFICIENTS_PATH)`` is its model; registry name
    ``fitted-com-extended``)."""
    return fitted_coefficients(FITTED_EXTENDED_COEFFICIENTS_PATH)


def fitted_coefficients(path=None) -> CoefficientSet:
    """The set fitted by ``scripts/fit_com.py`` to the physics-based model of
    ``jaxhsv.vehicle.calibrated_vehicle()`` (shipped data; provenance inside).

    Args:
        path: a coefficient file (``jaxhsv fit --out``) to use instead of the shipped one; if
            None, the environment variable ``JAXHSV_FITTED_COEFFS`` if set (so that e.g.
            ``JAXHSV_FITTED_COEFFS=mine.json jaxhsv trim --model fitted-com`` uses your own
            fit), else the shipped file.

    Raises:
        FileNotFoundError: the data file is missing (run ``python scripts/fit_com.py``).
    """
    p = path or os.environ.get("JAXHSV_FITTED_COEFFS") or FITTED_COEFFICIENTS_PATH
    if not os.path.exists(p):
        raise FileNotFoundError(f"{p} not found; regenerate it with `python scripts/fit_com.py`")
    return CoefficientSet.load(p)


def fitted_com(path=None, **kwargs) -> CurveFitModel:
    """``CurveFitModel`` of the fitted set, with the reference quantities, mass properties and
    modal frequencies/damping of the vehicle it was fitted to (stored in its provenance under
    ``"model_constants"``). Keyword arguments override them."""
    cs = fitted_coefficients(path)
    consts = dict(cs.provenance.get("model_constants", {}))
    consts.update(kwargs)
    allowed = {"S", "c_ref", "z_T", "mass", "Iyy", "omega", "zeta", "g", "atmosphere"}
    consts = {k: v for k, v in consts.items() if k in allowed}
    return CurveFitModel(cs, **consts)
