"""Tests for jaxhsv.structure (assumed-modes free-free beam; paper §2.1, docs/contract.md §5).

References used:
- free-free Euler-Bernoulli roots of cos(bL) cosh(bL) = 1: bL = 4.730041, 7.853205, 10.995608
  (Blevins, *Formulas for Natural Frequency and Mode Shape*, 1979, Table 8-1; Meirovitch,
  *Fundamentals of Vibrations*, 2001, §8.5); omega = (bL)^2 sqrt(EI / (m L^4)).
- an independent Hermite-cubic finite-element beam written here in NumPy and solved with
  scipy.linalg.eigh (test-only oracle);
- first-order perturbation theory: d omega_i / d m_k = -omega_i phi_i(xi_k)^2 / 2 for a point
  mass m_k at xi_k (Rayleigh quotient of a mass-normalised mode).
"""

import json
import os
import subprocess
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from _helpers import ROOT

from jaxhsv.structure import (
    ETA_TABLE7,
    OMEGA_PAPER,
    Beam,
    beam_matrices,
    calibrated_beam,
    free_free_roots,
    literature_beam,
    mass_distribution,
    modes,
    stiffness_distribution,
    total_mass,
)
from jaxhsv.structure._basis import basis_numpy, gauss_legendre_01, quadrature_tables
from jaxhsv.structure._beam import CALIBRATION_FILE


BL_REF = (4.730040744862704, 7.853204624095838, 10.995607838001671)

# A smooth, clearly non-uniform beam with point masses (used by several tests).
NONUNIFORM = dict(
    length=100.0,
    mass_per_length=2.5,
    ei=2.0e8,
    mass_shape=(0.3, -0.2, 0.1),
    ei_shape=(0.15, -0.4),
    point_positions=(30.0, 60.0),
    point_masses=(20.0, 10.0),
)


def _beam(n_basis=12, **over):
    kw = dict(NONUNIFORM)
    kw.update(over)
    length, m0, ei = kw.pop("length"), kw.pop("mass_per_length"), kw.pop("ei")
    return Beam(length, m0, ei, n_basis=n_basis, **kw)


# ----------------------------------------------------------------------------- basis


def test_free_free_roots_reference_values():
    b = free_free_roots(30)
    np.testing.assert_allclose(b[:3], BL_REF, rtol=1e-13)
    # every root satisfies the frequency equation (in its overflow-free form) ...
    np.testing.assert_allclose(np.cos(b) - 1.0 / np.cosh(b), 0.0, atol=1e-14)
    # ... and tends to (k + 1/2) pi
    assert abs(b[-1] - 30.5 * np.pi) < 1e-12


@pytest.mark.parametrize("n_basis", [12, 20, 30])
def test_quadrature_orthonormal_basis(n_basis):
    # The stable-form uniform-beam modes are orthonormal on [0, 1] and their curvatures are
    # orthogonal with norms b^4; this fails if the cosh/sinh cancellation is not handled.
    b = Beam(n_basis=n_basis)
    _, w, psi, psi2 = quadrature_tables(n_basis, b.n_quad)
    gram = (psi * w[:, None]).T @ psi
    np.testing.assert_allclose(gram, np.eye(n_basis + 2), atol=1e-12)
    k = (psi2 * w[:, None]).T @ psi2
    bl = free_free_roots(n_basis)
    np.testing.assert_allclose(k[2:, 2:] / np.outer(bl**2, bl**2), np.eye(n_basis), atol=1e-12)
    # classic (unstable) form agrees where it is still accurate (b < ~20)
    u = np.linspace(0.0, 1.0, 7)
    for i, bb in enumerate(bl[:5]):
        s = (np.cosh(bb) - np.cos(bb)) / (np.sinh(bb) - np.sin(bb))
        classic = np.cosh(bb * u) + np.cos(bb * u) - s * (np.sinh(bb * u) + np.sin(bb * u))
        np.testing.assert_allclose(basis_numpy(u, n_basis)[:, 2 + i], classic, atol=1e-9)


# ----------------------------------------------------------------------------- uniform beam


@pytest.mark.parametrize("n_basis", [12, 20])
def test_uniform_beam_analytic_frequencies(n_basis):
    length, m, ei = 80.0, 2.0, 1.3e8
    md = modes(Beam(length, m, ei, n_basis=n_basis), n_modes=3)
    ref = np.asarray(BL_REF) ** 2 * np.sqrt(ei / (m * length**4))
    np.testing.assert_allclose(np.asarray(md.omega), ref, rtol=1e-8)


def test_literature_beam():
    b = literature_beam()
    assert float(total_mass(b)) == pytest.approx(300.0, rel=1e-12)
    om = np.asarray(modes(b).omega)
    assert om[0] == pytest.approx(OMEGA_PAPER[0], rel=1e-9)  # EI chosen for omega_1 (ours)
    # uniform-beam ratios (bL_2/bL_1)^2, (bL_3/bL_1)^2 = 2.7565, 5.4039, not the paper's
    np.testing.assert_allclose(
        om[1:] / om[0], np.asarray(BL_REF[1:]) ** 2 / BL_REF[0] ** 2, rtol=1e-9
    )


# ----------------------------------------------------------------------------- FE oracle


def _fe_frequencies(kw, n_el=240, n=3):
    """Independent Hermite-cubic FE model (NumPy/SciPy) of the same beam; nodes hit 30, 60 ft."""
    length = kw["length"]
    h = length / n_el
    xg, wg = np.polynomial.legendre.leggauss(5)
    t, wg = 0.5 * (xg + 1.0), 0.5 * wg
    ndof = 2 * (n_el + 1)
    kmat = np.zeros((ndof, ndof))
    mmat = np.zeros((ndof, ndof))

    def dist(level, coeffs, x):
        s = 2.0 * x / length - 1.0
        return level * np.exp(np.polynomial.legendre.legval(s, np.r_[0.0, coeffs]))

    n_ = np.stack(
        [
            1 - 3 * t**2 + 2 * t**3,
            h * (t - 2 * t**2 + t**3),
            3 * t**2 - 2 * t**3,
            h * (-(t**2) + t**3),
        ],
        axis=1,
    )
    b_ = np.stack([-6 + 12 * t, h * (-4 + 6 * t), 6 - 12 * t, h * (-2 + 6 * t)], axis=1) / h**2
    for e in range(n_el):
        x = (e + t) * h
        m = dist(kw["mass_per_length"], kw["mass_shape"], x)
        ei = dist(kw["ei"], kw["ei_shape"], x)
        sl = slice(2 * e, 2 * e + 4)
        mmat[sl, sl] += h * (n_.T * (wg * m)) @ n_
        kmat[sl, sl] += h * (b_.T * (wg * ei)) @ b_
    for xk, mk in zip(kw["point_positions"], kw["point_masses"]):
        node = int(round(xk / h))
        assert abs(node * h - xk) < 1e-9
        mmat[2 * node, 2 * node] += mk
    lam = scipy.linalg.eigh(kmat, mmat, eigvals_only=True)
    return np.sqrt(lam[2 : 2 + n])  # the first two are the rigid modes (~0)


def test_nonuniform_smooth_beam_matches_fe_oracle():
    kw = dict(NONUNIFORM, point_positions=(), point_masses=())
    om = np.asarray(modes(_beam(n_basis=16, point_positions=(), point_masses=())).omega)
    np.testing.assert_allclose(om, _fe_frequencies(kw), rtol=1e-7)


def test_point_masses_convergence_and_fe_oracle():
    # Rayleigh-Ritz: frequencies decrease monotonically with the basis size (upper bounds) and
    # converge to the FE oracle; point masses make the convergence algebraic, not spectral.
    oms = np.array([np.asarray(modes(_beam(n_basis=nb)).omega) for nb in (6, 12, 24)])
    assert np.all(np.diff(oms, axis=0) <= 1e-9)
    fe = _fe_frequencies(NONUNIFORM)
    err = np.abs(oms / fe - 1.0)
    assert np.all(err[-1] < err[0])
    assert np.all(err[-1] < 1e-5)  # measured 1.9e-7, 3.3e-6, 5.3e-6 at n_basis 24
    assert np.all(oms[-1] >= fe * (1 - 1e-7))


# ----------------------------------------------------------------------------- mode properties


def test_mass_orthonormal_and_orthogonal_to_rigid_modes():
    b = _beam()
    md = modes(b)
    phi = lambda x: np.asarray(md.phi(jnp.asarray(x)))
    # distributed part of  int m phi_i phi_j  via an independent, finer quadrature rule
    u, w = gauss_legendre_01(400)
    xi = u * 100.0
    m = np.asarray(mass_distribution(b, jnp.asarray(xi)))
    p = phi(xi)
    pk = phi(np.asarray(NONUNIFORM["point_positions"]))
    mk = np.asarray(NONUNIFORM["point_masses"])
    gram = 100.0 * (p.T * (w * m)) @ p + (pk.T * mk) @ pk
    np.testing.assert_allclose(gram, np.eye(3), atol=1e-10)
    heave = 100.0 * (w * m) @ p + mk @ pk  # int m phi = 0 (no net translation)
    pitch = 100.0 * (w * m * xi) @ p + (mk * np.asarray(NONUNIFORM["point_positions"])) @ pk
    np.testing.assert_allclose(heave, 0.0, atol=1e-10)
    np.testing.assert_allclose(pitch, 0.0, atol=1e-8)  # int m xi phi = 0 (no net rotation)
    # sign convention (docs/contract.md §1) and the free-end conditions phi'' = 0 at both ends
    assert np.all(np.asarray(md.phi(0.0)) > 0)
    curv = np.asarray(md.ddphi(jnp.array([0.0, 100.0])))
    scale = np.abs(np.asarray(md.ddphi(jnp.linspace(0, 100, 101)))).max()
    assert np.all(np.abs(curv) < 1e-6 * scale)


def test_phi_shapes_slopes_and_domain():
    md = modes(literature_beam())
    xi = jnp.linspace(0.0, 100.0, 6).reshape(2, 3)
    assert md.phi(xi).shape == (2, 3, 3)
    assert md.dphi(xi).shape == (2, 3, 3)
    assert md.phi(5.0).shape == (3,)
    # slope = d phi / d xi (central difference of phi)
    x0, h = 37.0, 1e-4
    fd = (np.asarray(md.phi(x0 + h)) - np.asarray(md.phi(x0 - h))) / (2 * h)
    np.testing.assert_allclose(np.asarray(md.dphi(x0)), fd, rtol=1e-7)
    np.testing.assert_allclose(np.asarray(md.Phi1), np.asarray(md.dphi(0.0)), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(md.Phi2), np.asarray(md.dphi(100.0)), rtol=1e-14)
    # uniform beam: Phi1 = -2 sigma b / (L sqrt(m L)), and mode i has parity (-1)^(i+1)
    b = np.asarray(BL_REF)
    sigma = (np.cosh(b) - np.cos(b)) / (np.sinh(b) - np.sin(b))
    np.testing.assert_allclose(
        np.asarray(md.Phi1), -2 * sigma * b / 100.0 / np.sqrt(300.0), rtol=1e-9
    )
    np.testing.assert_allclose(np.asarray(md.Phi2), -np.asarray(md.Phi1) * [1, -1, 1], rtol=1e-9)
    # outside the body: NaN (and no overflow warnings); gradient through phi stays finite
    assert np.all(np.isnan(np.asarray(md.phi(jnp.array([-5.0, 120.0, 1e4])))))
    g = jax.grad(lambda x: md.phi(x)[0])(100.0)
    assert np.isfinite(g)


def test_delta_tau():
    md = modes(calibrated_beam())
    eta = jnp.asarray(ETA_TABLE7)
    d1, d2 = md.delta_tau(eta)
    assert float(d1) == pytest.approx(float(np.dot(md.Phi1, eta)), rel=1e-13)
    assert float(d2) == pytest.approx(float(np.dot(md.Phi2, eta)), rel=1e-13)
    batch = jnp.stack([eta, 2 * eta, -eta])
    b1, b2 = md.delta_tau(batch)
    np.testing.assert_allclose(np.asarray(b1), float(d1) * np.array([1, 2, -1]), rtol=1e-13)
    np.testing.assert_allclose(np.asarray(b2), float(d2) * np.array([1, 2, -1]), rtol=1e-13)
    # oscillation property: all phi_i'(0) < 0 when phi_i(0) > 0, so with the paper's all-negative
    # Table 7 eta, dtau1 > 0 -- the opposite sign to the paper's -2.3835 deg (docs/structure.md)
    assert np.all(np.asarray(md.Phi1) < 0) and float(d1) > 0


# ----------------------------------------------------------------------------- point masses


def test_point_mass_at_node_leaves_frequency_unchanged_to_first_order():
    base = _uniform_like(float(literature_beam().ei))
    md = modes(base)
    f = lambda x: float(md.phi(x)[0])
    node = scipy.optimize.brentq(f, 5.0, 40.0)  # first node of mode 1 (0.2242 L for uniform)
    assert node == pytest.approx(22.416, abs=1e-2)
    eps = 3.0  # 1 % of the total mass
    om1 = lambda x: float(_OMEGA(_uniform_like(base.ei, eps, x))[0])
    w0 = float(md.omega[0])
    d_node = abs(om1(node) / w0 - 1)
    d_off = abs(om1(35.0) / w0 - 1)
    # first-order prediction off the node: -eps phi^2 / 2
    pred = 0.5 * eps * float(md.phi(35.0)[0]) ** 2
    assert d_off == pytest.approx(pred, rel=0.05)
    # at the node the mode stays an exact eigenvector (the point mass sees no motion), so the
    # change is not just second order but zero to roundoff
    assert d_node < 1e-9 * max(1.0, d_off / 1e-3)


# ----------------------------------------------------------------------------- gradients


_JAC = eqx.filter_jit(jax.jacrev(lambda t: modes(t).omega))  # one compile for all leaves
_OMEGA = eqx.filter_jit(lambda t: modes(t).omega)


@pytest.fixture(scope="module")
def nonuniform_jacobian():
    b = _beam()
    return b, _JAC(b)


GRAD_LEAVES = [
    "ei",
    "ei_shape",
    "mass_per_length",
    "mass_shape",
    "point_masses",
    "point_positions",
    "length",
]


@pytest.mark.parametrize("path", GRAD_LEAVES)
def test_gradient_of_omega_matches_finite_differences(nonuniform_jacobian, path):
    beam, jac_tree = nonuniform_jacobian
    get = lambda t: getattr(t, path)
    jac = np.asarray(get(jac_tree))  # (3, *leaf shape)
    x0 = np.asarray(get(beam), dtype=np.float64)
    f = lambda x: np.asarray(_OMEGA(eqx.tree_at(get, beam, jnp.asarray(x))))
    flat = x0.reshape(-1)
    cols = []
    for i in range(flat.size):
        # h ~ 1e-4 relative: the eigenvalues carry ~1e-13 relative roundoff, so smaller steps
        # are noise-dominated; truncation error is then ~1e-8 relative
        h = 1e-4 * max(1.0, abs(flat[i]))
        xp, xm = flat.copy(), flat.copy()
        xp[i] += h
        xm[i] -= h
        cols.append((f(xp.reshape(x0.shape)) - f(xm.reshape(x0.shape))) / (2 * h))
    fd = np.stack(cols, axis=-1).reshape(jac.shape)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.abs(jac).max())


def test_gradient_point_mass_matches_perturbation_theory(nonuniform_jacobian):
    b, jac_tree = nonuniform_jacobian
    md = modes(b)
    phik = np.asarray(md.phi(b.point_positions))  # (K, n_modes)
    expect = -0.5 * np.asarray(md.omega)[:, None] * phik.T**2
    np.testing.assert_allclose(np.asarray(jac_tree.point_masses), expect, rtol=1e-7)


def _uniform_like(ei, eps=0.0, x_eps=50.0):
    """A uniform beam with the same pytree structure as NONUNIFORM (reuses compilations)."""
    return _beam(
        mass_per_length=3.0,
        ei=ei,
        mass_shape=(0.0, 0.0, 0.0),
        ei_shape=(0.0, 0.0),
        point_positions=(x_eps, 50.0),
        point_masses=(eps, 0.0),
    )


def test_gradient_analytic_scalings_uniform_beam():
    ei = float(literature_beam().ei)
    b = _uniform_like(ei)
    om = np.asarray(_OMEGA(b))
    g = _JAC(b)
    np.testing.assert_allclose(np.asarray(g.ei), om / (2 * ei), rtol=1e-9)
    np.testing.assert_allclose(np.asarray(g.mass_per_length), -om / (2 * 3.0), rtol=1e-9)
    np.testing.assert_allclose(np.asarray(g.length), -2 * om / 100.0, rtol=1e-9)  # m, EI per ft
    # first-order effect of antisymmetric (P1, P3) variations vanishes by symmetry; a symmetric
    # P2 mass variation (heavier ends) lowers every frequency
    assert np.all(np.abs(np.asarray(g.mass_shape)[:, [0, 2]]) < 1e-9 * om[:, None])
    assert np.all(np.abs(np.asarray(g.ei_shape)[:, 0]) < 1e-9 * om)
    assert np.all(np.asarray(g.mass_shape)[:, 1] < -1e-3 * om)


_DTAU = eqx.filter_jit(lambda t: jnp.stack(modes(t).delta_tau(jnp.asarray(ETA_TABLE7))))


def test_gradient_of_delta_tau_matches_finite_differences():
    # eigenvector derivatives (through Phi1, Phi2), not only eigenvalues, for the calibrations
    b = _beam()
    jac = eqx.filter_jit(jax.jacrev(_DTAU))(b)
    for path in ("ei_shape", "mass_shape", "point_positions", "length"):
        get = lambda t, path=path: getattr(t, path)
        x0 = np.asarray(get(b)).reshape(-1)
        cols = []
        for i in range(x0.size):
            h = 1e-4 * max(1.0, abs(x0[i]))
            xp, xm = x0.copy(), x0.copy()
            xp[i] += h
            xm[i] -= h
            fp = np.asarray(_DTAU(eqx.tree_at(get, b, jnp.asarray(xp.reshape(get(b).shape)))))
            fm = np.asarray(_DTAU(eqx.tree_at(get, b, jnp.asarray(xm.reshape(get(b).shape)))))
            cols.append((fp - fm) / (2 * h))
        fd = np.stack(cols, axis=-1).reshape(np.shape(get(jac)))
        ad = np.asarray(get(jac))
        np.testing.assert_allclose(ad, fd, rtol=1e-5, atol=1e-6 * np.abs(ad).max(), err_msg=path)


def test_gradient_finite_at_calibrated_beam_and_through_slopes():
    b = calibrated_beam()

    def scalar(t):
        md = modes(t)
        d1, d2 = md.delta_tau(jnp.asarray(ETA_TABLE7))
        return jnp.sum(md.omega) + 1e3 * (d1 + d2) + jnp.sum(md.phi(jnp.array([10.0, 90.0])))

    g = eqx.filter_jit(eqx.filter_grad(scalar))(b)
    for leaf in jax.tree_util.tree_leaves(g):
        assert np.all(np.isfinite(np.asarray(leaf)))


# ----------------------------------------------------------------------------- jit / vmap / dtype


def test_vmap_equals_loop():
    base = _beam()
    eis = jnp.array([1.5e8, 2.0e8, 2.7e8])
    shapes = jnp.array([[0.1, -0.3], [0.0, 0.0], [-0.2, 0.5]])

    def om(ei, sh):
        return modes(eqx.tree_at(lambda t: (t.ei, t.ei_shape), base, (ei, sh))).omega

    batched = jax.vmap(om)(eis, shapes)
    looped = jnp.stack([om(e, s) for e, s in zip(eis, shapes)])
    np.testing.assert_allclose(np.asarray(batched), np.asarray(looped), rtol=1e-12)


def test_float32_in_float32_out():
    b64 = _beam()
    b32 = jax.tree_util.tree_map(lambda x: x.astype(jnp.float32), b64)
    m32 = modes(b32)
    assert m32.omega.dtype == jnp.float32
    assert m32.phi(3.0).dtype == jnp.float32
    assert m32.Phi1.dtype == jnp.float32
    d1, _ = m32.delta_tau(jnp.asarray(ETA_TABLE7, jnp.float32))
    assert d1.dtype == jnp.float32
    assert modes(b64).omega.dtype == jnp.float64
    # the flexibility-form eigen-solve keeps float32 at ~1e-7 relative for the kept modes
    # (the mass-Cholesky form lost 1e-4..1e-3 at n_basis 24..40: regression guard)
    for big64 in (b64, calibrated_beam()):
        big32 = jax.tree_util.tree_map(lambda x: x.astype(jnp.float32), big64)
        a32, a64 = modes(big32), modes(big64)
        np.testing.assert_allclose(np.asarray(a32.omega), np.asarray(a64.omega), rtol=3e-6)
        np.testing.assert_allclose(np.asarray(a32.Phi1), np.asarray(a64.Phi1), rtol=1e-5)
        np.testing.assert_allclose(np.asarray(a32.Phi2), np.asarray(a64.Phi2), rtol=1e-5)


def test_import_creates_no_jax_arrays_and_respects_late_x64():
    # jaxhsv.structure imported with x64 off, x64 switched on afterwards: results are float64.
    code = (
        "import os; os.environ.pop('JAX_ENABLE_X64', None)\n"
        "import jaxhsv.structure as s\n"
        "import jax; jax.config.update('jax_enable_x64', True)\n"
        "print(s.modes(s.literature_beam()).omega.dtype)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    env["JAX_PLATFORMS"] = "cpu"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "float64"


# ----------------------------------------------------------------------------- calibration file


def test_calibrated_beam_reproduces_paper_frequencies():
    b = calibrated_beam()
    om = np.asarray(modes(b).omega)
    np.testing.assert_allclose(om, OMEGA_PAPER, rtol=1e-4)  # the eq. 27 frequencies to 1e-4
    np.testing.assert_allclose(om, OMEGA_PAPER, rtol=1e-8)  # what the committed fit achieves
    assert float(total_mass(b)) == pytest.approx(300.0, rel=1e-10)
    xi = jnp.linspace(0.0, 100.0, 201)
    assert np.all(np.asarray(mass_distribution(b, xi)) > 0)
    assert np.all(np.asarray(stiffness_distribution(b, xi)) > 0)
    with open(CALIBRATION_FILE) as f:
        data = json.load(f)
    assert {"beam", "targets", "achieved", "provenance"} <= set(data)
    np.testing.assert_allclose(data["achieved"]["omega"], om, rtol=1e-10)
    assert "delta_tau_study" in data  # stage-2 diagnostic recorded with the beam


def test_beam_matrices_symmetric_positive():
    mass, stiff = beam_matrices(_beam())
    np.testing.assert_allclose(np.asarray(mass), np.asarray(mass).T, rtol=1e-13)
    assert np.all(np.linalg.eigvalsh(np.asarray(mass)) > 0)
    np.testing.assert_allclose(np.asarray(stiff)[:2], 0.0, atol=0)  # rigid modes store no energy


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(length=0.0), "length"),
        (dict(length=-5.0), "length"),
        (dict(mass_per_length=0.0), "mass_per_length"),
        (dict(mass_per_length=-1.0), "mass_per_length"),
        (dict(ei=0.0), "ei"),
        (dict(ei=float("nan")), "ei"),
        (dict(point_positions=(30.0, 120.0)), "point_positions"),
        (dict(point_positions=(-1.0, 60.0)), "point_positions"),
        (dict(point_masses=(20.0, -1.0)), "point_masses"),
        (dict(point_masses=(20.0,)), "point_masses"),
        (dict(mass_shape=(0.1, float("inf"))), "mass_shape"),
        (dict(ei_shape=(float("nan"),)), "ei_shape"),
    ],
)
def test_bad_beam_raises(kwargs, name):
    with pytest.raises(ValueError, match=name):
        _beam(**kwargs)


def test_bad_basis_and_mode_counts_raise():
    with pytest.raises(ValueError, match="n_basis"):
        Beam(n_basis=2)
    with pytest.raises(ValueError, match="n_basis"):
        Beam(n_basis=3.5)
    with pytest.raises(ValueError, match="n_quad"):
        Beam(n_basis=12, n_quad=10)
    b = literature_beam()
    with pytest.raises(ValueError, match="n_modes"):
        modes(b, n_modes=0)
    with pytest.raises(ValueError, match="n_modes"):
        modes(b, n_modes=13)
    with pytest.raises(ValueError, match="beam"):
        modes("not a beam")
    with pytest.raises(ValueError, match="eta"):
        modes(b).delta_tau(jnp.zeros(2))
    with pytest.raises(ValueError, match="eta"):
        modes(b).delta_tau(jnp.array([0.0, jnp.nan, 0.0]))


def test_validation_skipped_under_tracing():
    # constructing a Beam from traced values inside grad must not try to validate them
    def f(ei):
        return modes(Beam(100.0, 3.0, ei)).omega[0]

    g = jax.grad(f)(2.0e8)
    assert np.isfinite(float(g)) and float(g) > 0
    # the default EI is a constant, so a traced m0 works too: d omega_1 / d m0 = -omega_1/(2 m0)
    g = jax.grad(lambda m: modes(Beam(100.0, m)).omega[0])(3.0)
    assert float(g) == pytest.approx(-OMEGA_PAPER[0] / 6.0, rel=1e-9)


def test_end_slope_signs_oscillation_property():
    # Free-free beams: phi_i(0) phi_i'(0) < 0 and phi_i(L) phi_i'(L) > 0 for every elastic mode
    # (Gantmacher-Krein oscillation property). With docs/contract.md §1's phi_i(0) > 0 this fixes
    # the sign of dtau1 at the paper's all-negative Table 7 eta (docs/structure.md). 16 random
    # beams.
    rng = np.random.default_rng(0)
    base = _beam()
    n = 16
    ms = jnp.asarray(rng.normal(0.0, 0.7, (n, 3)))
    es = jnp.asarray(rng.normal(0.0, 0.7, (n, 2)))
    xk = jnp.asarray(rng.uniform(0.0, 100.0, (n, 2)))
    mk = jnp.asarray(rng.uniform(0.0, 100.0, (n, 2)))

    def ends(a, b, c, d):
        t = eqx.tree_at(
            lambda t: (t.mass_shape, t.ei_shape, t.point_positions, t.point_masses),
            base,
            (a, b, c, d),
        )
        md = modes(t)
        return md.phi(0.0) * md.Phi1, md.phi(100.0) * md.Phi2

    nose, tail = jax.vmap(ends)(ms, es, xk, mk)
    assert np.all(np.asarray(nose) < 0) and np.all(np.asarray(tail) > 0)


@pytest.mark.slow
def test_calibrated_beam_is_basis_converged():
    # the shipped fit (n_basis = 24) describes the physical beam, not its discretisation:
    # a richer basis moves the frequencies by < 1e-7 relative
    b = calibrated_beam()
    rich = Beam(
        b.length, b.mass_per_length, b.ei, mass_shape=b.mass_shape, ei_shape=b.ei_shape, n_basis=36
    )
    np.testing.assert_allclose(np.asarray(modes(rich).omega), OMEGA_PAPER, rtol=1e-7)


@pytest.mark.slow
def test_calibration_script_reproduces_frequencies(tmp_path):
    out = tmp_path / "beam.json"
    res = subprocess.run(
        [sys.executable, "scripts/calibrate_beam.py", "--skip-stage2", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert res.returncode == 0, res.stderr
    assert "meets 1e-4" in res.stdout
    with open(out) as f:
        data = json.load(f)
    np.testing.assert_allclose(data["achieved"]["omega"], OMEGA_PAPER, rtol=1e-8)


_MANY_BEAMS = r"""
import sys
import equinox as eqx, jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
from jaxhsv.structure import modes, modes_batched
from jaxhsv.analysis._sweep import lapack_calls_ordered
from jaxhsv.vehicle import calibrated_vehicle

beam = calibrated_vehicle().beam
n = int(sys.argv[1])
scale = jnp.asarray(np.random.default_rng(0).uniform(0.8, 1.2, n))
beams = jax.tree_util.tree_map(
    lambda a: scale.reshape((n,) + (1,) * a.ndim) * a if eqx.is_inexact_array(a) else a, beam)
f = jax.jit(jax.vmap(lambda b: modes(b, 3).omega))
n_calls, ordered = lapack_calls_ordered(f.lower(beams).compile().as_text())
assert n_calls >= 3 and ordered, (n_calls, ordered)
for _ in range(5):
    om = np.asarray(f(beams))
g = jax.jit(jax.grad(lambda bs: modes_batched(bs, 3).omega.sum()))
small = jax.tree_util.tree_map(lambda a: a[:32] if eqx.is_array(a) else a, beams)
assert lapack_calls_ordered(g.lower(small).compile().as_text())[0] == 0
jax.block_until_ready(g(small))
np.testing.assert_allclose(np.asarray(modes_batched(small, 3).omega), om[:32], rtol=1e-12)
print("ok", n_calls)
"""


def test_vmapped_modes_make_one_chain_of_lapack_calls():
    """The guard itself, fast: the batched LAPACK calls of jax.vmap(modes) are ordered by data
    dependencies (the 2 x 2 rigid solve is written out), so no two run at once."""
    from jaxhsv.analysis._sweep import lapack_calls_ordered
    from jaxhsv.vehicle import calibrated_vehicle

    beam = calibrated_vehicle().beam
    beams = jax.tree_util.tree_map(
        lambda a: jnp.stack([a, 1.1 * a]) if eqx.is_inexact_array(a) else a, beam)
    f = jax.jit(jax.vmap(lambda b: modes(b, 3).omega))
    n_calls, ordered = lapack_calls_ordered(f.lower(beams).compile().as_text())
    assert n_calls >= 3 and ordered
    np.testing.assert_allclose(np.asarray(f(beams))[0], np.asarray(modes(beam, 3).omega),
                               rtol=1e-12)


@pytest.mark.slow
def test_many_beams_cannot_deadlock_the_lapack_pool():
    """jax.vmap(modes) makes one chain of batched LAPACK calls (no two can hold jaxlib 0.10's
    CPU pool at once) and modes_batched's gradient none; run with a pool of 2 workers, the
    size at which two independent batched calls deadlock (scripts/repro_lapack_deadlock.py),
    under a timeout."""
    env = dict(os.environ, PJRT_NPROC="2", JAX_ENABLE_X64="1")
    r = subprocess.run(["timeout", "240", sys.executable, "-c", _MANY_BEAMS, "4096"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("ok")
