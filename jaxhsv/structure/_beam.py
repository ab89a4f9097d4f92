"""The free-free Euler-Bernoulli beam that models the fuselage (paper §2.1, docs/contract.md
§5)."""

import json
import os

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from jaxhsv import paper as _paper
from jaxhsv._contracts import validate as _validate

from ._basis import free_free_roots, gauss_legendre_01, legendre_jax


#: Total vehicle mass per unit span [slug/ft] [parker] (Parker et al. 2007, m = 300 slug/ft).
#: The literature beam carries all of it. Inside a `jaxhsv.vehicle.Vehicle` the beam's total is
#: always the vehicle's m (`with_total_mass`, docs/vehicle.md "Mass").
M_TOTAL_PARKER = 300.0
#: Body length [ft] [lit] (docs/contract.md §4).
L_LIT = 100.0
#: Paper's first three elastic frequencies [rad/s] [paper] (eq. 27).
OMEGA_PAPER = _paper.OMEGA
#: Paper's trim modal coordinates [ft slug^1/2] [paper] (Table 7).
ETA_TABLE7 = _paper.TABLE7["eta"]
#: Paper's flexible rotations at the Table 7 trim [deg] [paper] (§3.1).
DELTA_TAU_PAPER_DEG = _paper.DELTA_TAU_DEG

MAX_BASIS = 40  # beyond this the elastic basis needs more than float64 offers (ours, tested to 30)


def _default_n_quad(n_basis: int) -> int:
    # Gauss-Legendre on [0, 1]: the basis products oscillate with up to 2 b_n ~ 2 pi (n + 1/2);
    # 3 nodes per basis function + a margin integrates them (and smooth m, EI) to ~1e-14 (ours,
    # checked in tests/structure/test_structure.py::test_quadrature_orthonormal_basis).
    return max(48, 3 * n_basis + 24)


class Beam(eqx.Module):
    """Free-free Euler-Bernoulli beam per unit span: mass, point masses, stiffness, basis size.

    Distributions (ours: a small log-Legendre parameterisation, positive by construction):

        m(xi)  = mass_per_length * exp(sum_j mass_shape[j] * P_{j+1}(s)),
        EI(xi) = ei * exp(sum_j ei_shape[j] * P_{j+1}(s)),       s = 2 xi / L - 1,

    with P_k the Legendre polynomials (so zero shape coefficients give a uniform beam), plus point
    masses ``point_masses`` [slug/ft] at ``point_positions`` [ft from the nose].

    Attributes:
        length: L [ft], > 0. Default 100 ft [lit].
        mass_per_length: m0 [slug/ft per ft of length, i.e. slug/ft^2 per unit span], > 0.
        mass_shape: (k_m,) log-Legendre coefficients of m(xi) [-], finite.
        ei: EI0 [lbf ft^2 per ft of span], > 0. Default (None): the literature value
            :func:`literature_ei` = 2.3362e8, whatever m0 and L are.
        ei_shape: (k_e,) log-Legendre coefficients of EI(xi) [-], finite.
        point_positions: (K,) positions [ft], each in [0, L].
        point_masses: (K,) masses [slug/ft], each >= 0.
        n_basis: number of elastic uniform-beam basis functions (static, 3..40; default 16).
        n_quad: Gauss-Legendre nodes (static; default max(48, 3 n_basis + 24)).

    Source: paper §2.1 (assumed modes, free-free beam), docs/contract.md §5; parameterisation
    ours.
    """

    length: jnp.ndarray
    mass_per_length: jnp.ndarray
    mass_shape: jnp.ndarray
    ei: jnp.ndarray
    ei_shape: jnp.ndarray
    point_positions: jnp.ndarray
    point_masses: jnp.ndarray
    n_basis: int = eqx.field(static=True)
    n_quad: int = eqx.field(static=True)

    def __init__(
        self,
        length=L_LIT,
        mass_per_length=M_TOTAL_PARKER / L_LIT,
        ei=None,
        *,
        mass_shape=(),
        ei_shape=(),
        point_positions=(),
        point_masses=(),
        n_basis: int = 16,
        n_quad: int | None = None,
    ):
        if ei is None:  # the literature value (a constant: it does not follow m0 or L)
            ei = literature_ei()
        dtype = jnp.result_type(length, mass_per_length, ei, float)
        f = lambda v: jnp.asarray(v, dtype=dtype)
        self.length = f(length)
        self.mass_per_length = f(mass_per_length)
        self.ei = f(ei)
        self.mass_shape = jnp.reshape(f(mass_shape), (-1,))
        self.ei_shape = jnp.reshape(f(ei_shape), (-1,))
        self.point_positions = jnp.reshape(f(point_positions), (-1,))
        self.point_masses = jnp.reshape(f(point_masses), (-1,))
        if isinstance(n_basis, bool) or not isinstance(n_basis, (int, np.integer)):
            raise ValueError(f"n_basis={n_basis!r} must be an int in [3, {MAX_BASIS}]")
        self.n_basis = int(n_basis)
        self.n_quad = _default_n_quad(self.n_basis) if n_quad is None else n_quad

    def __check_init__(self):
        _validate.check_range("n_basis", self.n_basis, 3, MAX_BASIS)
        if isinstance(self.n_quad, bool) or not isinstance(self.n_quad, (int, np.integer)):
            raise ValueError(f"n_quad={self.n_quad!r} must be an int >= 2 * (n_basis + 2)")
        _validate.check_range("n_quad", self.n_quad, 2 * (self.n_basis + 2), 4096)
        for name in ("length", "mass_per_length", "ei"):
            _validate.check_shape(name, getattr(self, name), ())
        _validate.check_range("length", self.length, 0.0, None, lo_open=True, unit="ft")
        _validate.check_range(
            "mass_per_length", self.mass_per_length, 0.0, None, lo_open=True, unit="slug/ft^2"
        )
        _validate.check_range("ei", self.ei, 0.0, None, lo_open=True, unit="lbf ft^2/ft")
        _validate.check_finite("mass_shape", self.mass_shape)
        _validate.check_finite("ei_shape", self.ei_shape)
        if self.point_positions.shape != self.point_masses.shape:
            raise ValueError(
                f"point_positions (shape {self.point_positions.shape}) and point_masses "
                f"(shape {self.point_masses.shape}) must have the same length"
            )
        if _validate.is_concrete(self.length):
            _validate.check_range(
                "point_positions", self.point_positions, 0.0, float(self.length), unit="ft"
            )
        _validate.check_range("point_masses", self.point_masses, 0.0, None, unit="slug/ft")


def literature_ei() -> float:
    """EI of the literature beam [lbf ft^2/ft]: 2.3362e8 (ours).

    Chosen so that the uniform 300 slug/ft, 100 ft beam has omega_1 = 19.7437 rad/s (paper
    eq. 27): omega_1 = b_1^2 sqrt(EI / (m L^4))  =>  EI = omega_1^2 m L^4 / b_1^4.
    """
    b1 = float(free_free_roots(1)[0])
    return OMEGA_PAPER[0] ** 2 * (M_TOTAL_PARKER / L_LIT) * L_LIT**4 / b1**4


def mass_distribution(beam: Beam, xi):
    """Distributed mass m(xi) [slug/ft per ft of length, per unit span] at ``xi`` [ft].

    Args:
        beam: the beam.
        xi: positions from the nose [ft], any shape, valid 0 <= xi <= L.

    Returns:
        m(xi), shape of ``xi``. Source: the Beam parameterisation (ours).
    """
    return beam.mass_per_length * _shape_factor(beam, beam.mass_shape, xi)


def stiffness_distribution(beam: Beam, xi):
    """Bending stiffness EI(xi) [lbf ft^2 per ft of span] at ``xi`` [ft] (any shape, 0..L)."""
    return beam.ei * _shape_factor(beam, beam.ei_shape, xi)


def _shape_factor(beam, coeffs, xi):
    xi = jnp.asarray(xi, dtype=beam.length.dtype)
    s = 2.0 * xi / beam.length - 1.0
    p = legendre_jax(s, coeffs.shape[0])
    return jnp.exp(p @ coeffs)


def _mass_shape_integral(beam):
    """int_0^L m(xi) dxi / m0 [ft]: the distributed mass per unit level, by the beam's own
    Gauss-Legendre rule (exact to ~1e-14 for these smooth shapes)."""
    u, w = gauss_legendre_01(beam.n_quad)
    dt = beam.length.dtype
    shape = _shape_factor(beam, beam.mass_shape, jnp.asarray(u, dt) * beam.length)
    return beam.length * jnp.sum(jnp.asarray(w, dt) * shape)


def total_mass(beam: Beam):
    """Total beam mass per unit span [slug/ft]: int_0^L m dxi + sum of point masses.

    Integrated by the beam's own Gauss-Legendre rule (exact to ~1e-14 for these smooth m).
    """
    return beam.mass_per_length * _mass_shape_integral(beam) + jnp.sum(beam.point_masses)


def with_total_mass(beam: Beam, total):
    """``beam`` with its distributed mass level m0 set so that its total mass is ``total``.

    The shape of m(xi) (``mass_shape``) and the point masses are kept; the distributed part
    carries ``total - sum(point_masses)``. This is how a `jaxhsv.vehicle.Vehicle` ties its
    structure to its one mass ``m`` (docs/vehicle.md, "Mass"). Differentiable in ``total`` and
    the beam (usable under jit with traced values).

    Args:
        beam: the beam (its own ``mass_per_length`` is not used).
        total: total mass per unit span [slug/ft], > sum of the point masses.

    Returns:
        A new `Beam` (``eqx.tree_at``; static fields unchanged).
    """
    dt = beam.length.dtype
    m0 = (jnp.asarray(total, dt) - jnp.sum(beam.point_masses)) / _mass_shape_integral(beam)
    return eqx.tree_at(lambda b: b.mass_per_length, beam, m0.astype(beam.mass_per_length.dtype))


def literature_beam(n_basis: int = 12) -> Beam:
    """The uncalibrated literature beam: uniform, L = 100 ft, m = 300 slug/ft in total.

    Mass: m = 3.0 slug/ft^2 uniform (300 slug/ft per unit span [parker], spread over L = 100 ft
    [lit]); no point masses. Stiffness: uniform EI chosen [ours] so that the first elastic
    frequency equals the paper's omega_1 = 19.7437 rad/s (eq. 27), EI = 2.3362e8 lbf ft^2/ft.
    A uniform beam cannot match the paper's omega_2, omega_3 (frequency ratios 2.757, 5.404
    versus 2.420, 4.803); see :func:`calibrated_beam`.
    """
    return Beam(L_LIT, M_TOTAL_PARKER / L_LIT, literature_ei(), n_basis=n_basis)


CALIBRATION_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "calibrated_beam.json")


def beam_from_record(p: dict) -> Beam:
    """A :class:`Beam` from its JSON record (keys length, mass_per_length, ei, mass_shape,
    ei_shape, point_positions, point_masses, n_basis, as ``scripts/calibrate_beam.py`` and
    ``scripts/calibrate_deflections.py`` write them)."""
    return Beam(
        p["length"],
        p["mass_per_length"],
        p["ei"],
        mass_shape=tuple(p["mass_shape"]),
        ei_shape=tuple(p["ei_shape"]),
        point_positions=tuple(p["point_positions"]),
        point_masses=tuple(p["point_masses"]),
        n_basis=int(p["n_basis"]),
    )


def load_beam(path) -> Beam:
    """Build a :class:`Beam` from a calibration JSON file (its ``beam`` record, see
    :func:`beam_from_record`)."""
    with open(path) as f:
        data = json.load(f)
    return beam_from_record(data["beam"])


def calibrated_beam() -> Beam:
    """The paper-calibrated beam: mass/stiffness distribution fitted to eq. 27's frequencies.

    Loaded from ``jaxhsv/structure/calibrated_beam.json`` (written by
    ``scripts/calibrate_beam.py``, which records the achieved errors and provenance there).
    Total mass 300 slug/ft [parker]; the calibrated vehicle scales its mass to the vehicle's m
    and its stiffness by the same factor, which keeps the frequencies (docs/vehicle.md "Mass").
    This is a calibration, not a validation: the paper does not describe its beam.
    """
    return load_beam(CALIBRATION_FILE)


__all__ = [
    "Beam",
    "mass_distribution",
    "stiffness_distribution",
    "total_mass",
    "with_total_mass",
    "literature_beam",
    "calibrated_beam",
    "load_beam",
    "literature_ei",
    "M_TOTAL_PARKER",
    "OMEGA_PAPER",
    "ETA_TABLE7",
    "DELTA_TAU_PAPER_DEG",
]
