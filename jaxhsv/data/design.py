"""Sampling designs for aerodynamic databases (paper Table 1; docs/contract.md §9, §12).

A ``Design`` names the sampled variables with their ranges, the values of the variables held
fixed, and how points are drawn: ``"halton"`` (scrambled Halton, the default), ``"lhs"`` (Latin
hypercube), ``"uniform"`` (i.i.d. uniform), ``"grid"`` (full factorial with ``levels``).
Everything is NumPy and reproducible from ``seed``. For ``halton``, ``uniform`` and ``grid`` any
index range ``[start, stop)`` is computed on its own, so chunked and resumed generation gives
bit-identical points with memory flat in the number of samples; ``lhs`` needs the whole design
(O(n * d) memory).

Variables (internal units, docs/contract.md §1): ``V`` [ft/s] *or* ``Ma`` [-] (speed; if ``Ma`` the
generator converts with the model's speed of sound), ``h`` [ft], ``alpha`` [rad], ``Q`` [rad/s],
``delta_e`` [rad], ``phi`` [-], ``eta1..3`` [ft*slug^0.5], ``eta_dot1..3`` [ft*slug^0.5/s].
Unsampled variables take ``fixed`` values (defaults: ``DEFAULT_FIXED``).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from .. import paper as _paper, units
from ..models._terms import VARIABLES
from ..structure._paper_units import PAPER_GENERALIZED_MASS


METHODS = ("halton", "lhs", "uniform", "grid")

# Values of unsampled variables [ours]: the paper's trim condition (Table 7: Mach 8 at
# 85,000 ft; V = 8 * 980.95 ft/s with the US76 speed of sound, docs/contract.md §2), rigid, no
# rates.
DEFAULT_FIXED = {
    "V": 7847.6,
    "h": 85000.0,
    "alpha": 0.0,
    "Q": 0.0,
    "delta_e": 0.0,
    "phi": 0.5,
    "eta1": 0.0,
    "eta2": 0.0,
    "eta3": 0.0,
    "eta_dot1": 0.0,
    "eta_dot2": 0.0,
    "eta_dot3": 0.0,
}

# Paper Table 1 as printed (alpha, delta_e converted to rad; eta, eta_dot in the *paper's*
# normalisation); altitude range is ours (Table 1 has none). ``table1(eta="paper")``.
PAPER_TABLE1 = {
    "V": _paper.TABLE1["V"],
    "h": (70000.0, 100000.0),  # ours: brackets the paper's 85,000 ft trim
    **{k: v for k, v in _paper.TABLE1.items() if k != "V"},
}

# The elastic coordinates in the model's normalisation (docs/data.md section 1, "eta in the
# model's normalisation") [ours]. Table 1's eta, eta_dot are the paper's; ours are
# mass-normalised (docs/contract.md section 5). Converted with ``jaxhsv.structure.eta_from_paper``
# (reading B: eta = s sqrt(mu) eta_p, mu = PAPER_GENERALIZED_MASS = 18.62, s = -1) Table 1
# becomes eta1 -1.726...1.295, eta2 -0.1726...0.1295, eta3 -0.01726...0.01295, which misses
# every physics-model trim's eta3 over the fit envelope (Mach 7.7-9, 80,000-90,000 ft,
# scripts/fit_com.py; calibrated vehicle: eta3 = 0.0146...0.0205). So each box keeps the
# converted Table 1 *width* (sqrt(mu) times the printed width; the sign s does not change a
# width) and is centred on the middle of those trims: eta ``TRIM_ETA_CENTRE``, eta_dot 0 (a trim
# has no rates). The margin beyond the envelope's trims is then at least 1.44, 0.130, 0.0121 in
# eta1..3 (95 %, 86 %, 80 % of the box's half-width). Tested: tests/database/test_data_design.py
# (the widths are eta_from_paper's), tests/models/test_fpm_trim.py (the trims lie inside).
_PAPER_TO_MODEL = math.sqrt(PAPER_GENERALIZED_MASS)  # |d eta / d eta_p| of eta_from_paper
#: Middle of the physics model's trim eta over Mach 7.7-9, 80,000-90,000 ft (calibrated vehicle,
#: a 14 x 11 trim_envelope: eta1 0.3168...0.4612, eta2 -0.1235...-0.0828, eta3 0.0146...0.0205;
#: the extremes are at the corners (7.7, 90,000 ft) and (9, 80,000 ft)) [ours, rounded].
TRIM_ETA_CENTRE = (0.389, -0.103, 0.0176)


def _model_box(name, centre):
    lo, hi = _paper.TABLE1[name]
    half = 0.5 * (hi - lo) * _PAPER_TO_MODEL
    return (centre - half, centre + half)


#: The ``table1()`` preset: Table 1's V, alpha, delta_e, phi; eta and eta_dot in the model's
#: normalisation (above); altitude [ours].
TABLE1 = {
    **PAPER_TABLE1,
    **{f"eta{i}": _model_box(f"eta{i}", c) for i, c in enumerate(TRIM_ETA_CENTRE, 1)},
    **{f"eta_dot{i}": _model_box(f"eta_dot{i}", 0.0) for i in (1, 2, 3)},
}
ETA_RANGES = ("model", "paper")

_PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53)


@dataclasses.dataclass(frozen=True)
class Variable:
    """One sampled variable: ``name`` (see module docstring) and its range ``[lo, hi]``."""

    name: str
    lo: float
    hi: float

    def __post_init__(self):
        if self.name not in VARIABLES:
            raise ValueError(f"variable name={self.name!r} is not one of {VARIABLES}")
        if not (math.isfinite(self.lo) and math.isfinite(self.hi)) or not self.lo <= self.hi:
            raise ValueError(
                f"variable {self.name}: range [lo, hi] = [{self.lo}, {self.hi}] must be finite "
                "with lo <= hi"
            )


@dataclasses.dataclass(frozen=True)
class Design:
    """A sampling design: variables with ranges, fixed values, method and seed.

    Attributes:
        variables: tuple of ``Variable`` (sampled, in this column order).
        fixed: tuple of ``(name, value)`` for unsampled variables (merged over
            ``DEFAULT_FIXED``).
        method: ``"halton"`` | ``"lhs"`` | ``"uniform"`` | ``"grid"``.
        seed: integer seed of the scrambling / permutations / random stream.
        levels: for ``grid``, number of levels per sampled variable (tuple, same order).

    Source: ours (the paper samples Table 1 without saying how).
    """

    variables: tuple
    fixed: tuple = ()
    method: str = "halton"
    seed: int = 0
    levels: tuple = ()

    def __post_init__(self):
        vs = tuple(v if isinstance(v, Variable) else Variable(*v) for v in self.variables)
        object.__setattr__(self, "variables", vs)
        object.__setattr__(self, "fixed", tuple(sorted((str(k), float(x)) for k, x in self.fixed)))
        object.__setattr__(self, "levels", tuple(int(n) for n in self.levels))
        names = [v.name for v in vs]
        if len(set(names)) != len(names):
            raise ValueError(f"design variables must be unique; got {names}")
        if "V" in names and "Ma" in names:
            raise ValueError("a design samples either V or Ma, not both")
        for k, _ in self.fixed:
            if k not in VARIABLES:
                raise ValueError(f"fixed variable {k!r} is not one of {VARIABLES}")
        if self.method not in METHODS:
            raise ValueError(f"method={self.method!r} is not one of {METHODS}")
        if self.method == "grid":
            if len(self.levels) != len(vs) or any(n < 1 for n in self.levels):
                raise ValueError(
                    f"grid design needs one level count >= 1 per variable ({len(vs)}); "
                    f"got levels={self.levels}"
                )
        if len(vs) > len(_PRIMES) and self.method == "halton":
            raise ValueError(f"halton designs support at most {len(_PRIMES)} variables")
        if int(self.seed) < 0:
            raise ValueError(f"seed={self.seed} must be >= 0")

    # -- basic properties -----------------------------------------------------------------------
    @property
    def names(self) -> tuple:
        """Names of the sampled variables (column order)."""
        return tuple(v.name for v in self.variables)

    @property
    def fixed_values(self) -> dict:
        """All unsampled variables with their values (defaults merged with ``fixed``)."""
        d = dict(DEFAULT_FIXED)
        d.update(dict(self.fixed))
        if "Ma" in self.names or "Ma" in d:
            d.pop("V", None)
        for n in self.names:
            d.pop(n, None)
        return d

    @property
    def speed_variable(self) -> str:
        """``"Ma"`` if the speed is given as Mach (sampled or fixed), else ``"V"``."""
        return "Ma" if ("Ma" in self.names or "Ma" in dict(self.fixed)) else "V"

    @property
    def ranges(self) -> dict:
        """``{name: (lo, hi)}`` of the sampled variables."""
        return {v.name: (v.lo, v.hi) for v in self.variables}

    def size(self, n=None) -> int:
        """Number of points: ``prod(levels)`` for a grid, else ``n`` (required)."""
        if self.method == "grid":
            return int(np.prod(self.levels, dtype=np.int64)) if self.levels else 1
        if n is None or int(n) < 1:
            raise ValueError(f"samples={n} must be a positive integer for method={self.method!r}")
        return int(n)

    def replace(self, **kw) -> Design:
        """A copy with fields replaced (``dataclasses.replace``)."""
        return dataclasses.replace(self, **kw)

    # -- derived designs ------------------------------------------------------------------------
    def slice(self, names, levels, at=None) -> Design:
        """A full-factorial design over ``names`` only, the other variables held fixed.

        For one-variable-at-a-time plots (``names=("alpha",)``) or the paper's Figure 7/8
        surfaces (``("alpha", "Ma")``, ``("alpha", "delta_e")``).

        Args:
            names: variables to vary; each must be sampled by this design (its range is kept)
                or given as ``name: (lo, hi)`` in a dict.
            levels: int (same for all) or one int per name.
            at: values for all other variables (default: ``fixed_values`` of this design, and
                the midpoint of the range for sampled variables not in ``names``).
        """
        if isinstance(names, str):
            names = (names,)
        if isinstance(names, dict):
            rng = {k: tuple(v) for k, v in names.items()}
            names = tuple(rng)
        else:
            rng = {}
            for n in names:
                if n not in self.ranges:
                    raise ValueError(f"slice variable {n!r} is not sampled by this design")
                rng[n] = self.ranges[n]
        if isinstance(levels, int):
            levels = (levels,) * len(names)
        fixed = dict(self.fixed_values)
        for v in self.variables:
            if v.name not in names:
                fixed[v.name] = 0.5 * (v.lo + v.hi)
        fixed.update(at or {})
        if any(n in ("V", "Ma") for n in names) or "Ma" in fixed:
            if "Ma" in names or "Ma" in fixed:
                fixed.pop("V", None)
        for n in names:
            fixed.pop(n, None)
        return Design(
            variables=tuple(Variable(n, *rng[n]) for n in names),
            fixed=tuple(fixed.items()),
            method="grid",
            seed=self.seed,
            levels=tuple(levels),
        )

    # -- points ---------------------------------------------------------------------------------
    def unit_points(self, n=None, start=0, stop=None) -> np.ndarray:
        """Points ``[start, stop)`` in the unit cube, shape (stop - start, d), float64."""
        N = self.size(n)
        stop = N if stop is None else min(int(stop), N)
        start = int(start)
        if not 0 <= start <= stop:
            raise ValueError(f"index range [{start}, {stop}) is outside [0, {N})")
        d = len(self.variables)
        idx = np.arange(start, stop, dtype=np.int64)
        if d == 0:
            return np.zeros((stop - start, 0))
        if self.method == "halton":
            return _scrambled_halton(idx, d, self.seed)
        if self.method == "uniform":
            bg = np.random.PCG64(self.seed)
            bg.advance(start * d)
            return np.random.Generator(bg).random((stop - start, d))
        if self.method == "lhs":
            return _latin_hypercube(N, d, self.seed)[start:stop]
        # grid: levels on [0, 1] including both ends (a single level sits at the midpoint)
        multi = np.unravel_index(idx, self.levels)
        cols = [
            (m / (L - 1)) if L > 1 else np.full(m.shape, 0.5) for m, L in zip(multi, self.levels)
        ]
        return np.stack(cols, axis=-1).astype(np.float64)

    def points(self, n=None, start=0, stop=None) -> dict:
        """Design points ``[start, stop)`` as ``{variable: float64 array}`` (sampled and fixed).

        Args:
            n: number of samples (ignored for grids, whose size is ``prod(levels)``).
            start, stop: index range (default: all).
        """
        u = self.unit_points(n, start, stop)
        out = {}
        for j, v in enumerate(self.variables):
            out[v.name] = v.lo + (v.hi - v.lo) * u[:, j]
        m = u.shape[0]
        for k, x in self.fixed_values.items():
            out[k] = np.full(m, x, dtype=np.float64)
        return out

    # -- JSON -----------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-JSON description (inverse: ``Design.from_dict``)."""
        d = {
            "variables": [{"name": v.name, "lo": v.lo, "hi": v.hi} for v in self.variables],
            "fixed": dict(self.fixed),
            "method": self.method,
            "seed": int(self.seed),
        }
        if self.method == "grid":
            d["levels"] = list(self.levels)
        return d

    def to_json(self) -> str:
        """Canonical JSON text of ``to_dict``."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d) -> Design:
        """Build from ``to_dict`` output (or a hand-written spec; see docs/data.md).

        Variables may be given as ``{"name", "lo", "hi"}`` (internal units) or with
        ``"lo_deg"``/``"hi_deg"`` for angles in degrees.
        """
        if not isinstance(d, dict) or "variables" not in d:
            raise ValueError("a design spec must be a JSON object with a 'variables' list")
        vs = []
        for v in d["variables"]:
            if not isinstance(v, dict) or "name" not in v:
                raise ValueError(f"bad variable entry in design spec: {v!r}")
            if "lo_deg" in v or "hi_deg" in v:
                lo, hi = v["lo_deg"] * units.DEG, v["hi_deg"] * units.DEG
            else:
                lo, hi = v["lo"], v["hi"]
            vs.append(Variable(str(v["name"]), float(lo), float(hi)))
        return cls(
            variables=tuple(vs),
            fixed=tuple((d.get("fixed") or {}).items()),
            method=d.get("method", "halton"),
            seed=int(d.get("seed", 0)),
            levels=tuple(d.get("levels", ())),
        )

    @classmethod
    def from_json(cls, text: str) -> Design:
        """Parse JSON text (see ``from_dict``)."""
        try:
            return cls.from_dict(json.loads(text))
        except json.JSONDecodeError as exc:
            raise ValueError(f"design spec is not valid JSON: {exc}") from exc

    @classmethod
    def load(cls, path) -> Design:
        """Read a JSON spec file (the CLI's ``--spec FILE``)."""
        with open(path) as f:
            return cls.from_json(f.read())


def table1(
    *,
    speed: str = "V",
    mach=(7.5, 11.0),
    altitude=(70000.0, 100000.0),
    method: str = "halton",
    seed: int = 0,
    variables=None,
    eta: str = "model",
) -> Design:
    """The paper's Table 1 ranges as a design, eta and eta_dot in the model's normalisation.

    V, alpha, delta_e and phi are Table 1's. Table 1's eta and eta_dot are in the paper's
    normalisation, not the model's (mass-normalised, docs/contract.md section 5), so by default
    (``eta="model"``) they are ``TABLE1``'s: the printed widths converted with
    ``jaxhsv.structure.eta_from_paper`` (a factor sqrt(18.62) = 4.315, reading B of
    docs/structure.md "The paper's normalisation of eta"), centred on the physics model's trims
    over Mach 7.7-9, 80,000-90,000 ft (``TRIM_ETA_CENTRE``; eta_dot on 0):

    ============ ===================== ==========================
    variable     ``eta="model"``       ``eta="paper"`` (printed)
    ============ ===================== ==========================
    eta1         -1.1213 ... 1.8993    -0.3 ... 0.4
    eta2         -0.2540 ... 0.04803   -0.03 ... 0.04
    eta3         0.002497 ... 0.03270  -0.003 ... 0.004
    eta_dot1     -15.103 ... 15.103    -3 ... 4
    eta_dot2     -1.5103 ... 1.5103    -0.3 ... 0.4
    eta_dot3     -0.15103 ... 0.15103  -0.03 ... 0.04
    ============ ===================== ==========================

    (The converted box alone, -1.726...1.295, -0.1726...0.1295, -0.01726...0.01295, misses the
    trims' eta3 = 0.0146...0.0205; centred, every trim of that envelope is inside with a margin
    of at least 80 % of the half-width. docs/data.md section 1.)

    Args:
        speed: ``"V"`` (Table 1: 7500-11000 ft/s) or ``"Ma"`` (range ``mach``).
        mach: (lo, hi) Mach range when ``speed="Ma"`` [ours: about Table 1's V range at
            85,000 ft, 7500/980.95 = 7.65 to 11000/980.95 = 11.2].
        altitude: (lo, hi) [ft] to sample, or a single float to hold fixed [ours; Table 1 has no
            altitude].
        method, seed: see ``Design``.
        variables: optional subset of variable names to sample (others fixed at
            ``DEFAULT_FIXED``).
        eta: ``"model"`` (default, above) or ``"paper"``: Table 1's eta, eta_dot numbers as
            printed (``PAPER_TABLE1``), read as the model's eta (what this preset sampled
            before; it misses every trim of the model).

    Source: paper Table 1 (alpha, delta_e in rad here); the eta, eta_dot boxes are ours.
    """
    if speed not in ("V", "Ma"):
        raise ValueError(f"speed={speed!r} must be 'V' or 'Ma'")
    if eta not in ETA_RANGES:
        raise ValueError(f"eta={eta!r} must be one of {list(ETA_RANGES)}")
    rng = dict(TABLE1 if eta == "model" else PAPER_TABLE1)
    fixed = {}
    if speed == "Ma":
        rng.pop("V")
        rng = {"Ma": tuple(mach), **rng}
    if np.ndim(altitude) == 0:
        rng.pop("h")
        fixed["h"] = float(altitude)
    else:
        rng["h"] = tuple(altitude)
    if variables is not None:
        unknown = set(variables) - set(rng)
        if unknown:
            raise ValueError(f"variables {sorted(unknown)} are not in Table 1 ({sorted(rng)})")
        rng = {k: v for k, v in rng.items() if k in variables}
    return Design(
        variables=tuple(Variable(k, float(lo), float(hi)) for k, (lo, hi) in rng.items()),
        fixed=tuple(fixed.items()),
        method=method,
        seed=seed,
    )


# -------------------------------------------------------------------------------------------
# Space-filling sequences (NumPy; scipy.stats.qmc is test-only, so written here)
# -------------------------------------------------------------------------------------------


def _scrambled_halton(idx: np.ndarray, d: int, seed: int) -> np.ndarray:
    """Halton points for integer indices ``idx`` with random digit permutations.

    Dimension j uses prime base p_j; digit position k of every index is mapped through its own
    random permutation of {0..p-1} (Owen-type "random permutation" scrambling restricted to one
    permutation per digit level, as in Mascagni & Chi 2004 / scipy's Halton). Enough digits are
    used to resolve 2^53 points. Source: Halton (1960); scrambling ours, following that scheme.
    """
    rng = np.random.default_rng([int(seed), 0x4A4853])  # fixed stream id ("JHS")
    out = np.empty((idx.size, d), dtype=np.float64)
    for j in range(d):
        p = _PRIMES[j]
        K = int(math.ceil(53 * math.log(2) / math.log(p)))
        perms = np.stack([rng.permutation(p) for _ in range(K)])
        x = np.zeros(idx.size, dtype=np.float64)
        n = idx.copy()
        scale = 1.0 / p
        for k in range(K):
            n, digit = np.divmod(n, p)
            x += perms[k][digit] * scale
            scale /= p
        out[:, j] = x
    return np.clip(out, 0.0, np.nextafter(1.0, 0.0))


def _latin_hypercube(n: int, d: int, seed: int) -> np.ndarray:
    """Latin hypercube of ``n`` points in ``d`` dimensions: each column has exactly one point in
    each of the ``n`` strata, uniformly placed inside it. Source: McKay, Beckman & Conover (1979).
    """
    rng = np.random.default_rng([int(seed), 0x4C4853])
    u = rng.random((n, d))
    perm = np.stack([rng.permutation(n) for _ in range(d)], axis=-1)
    return (perm + u) / n
