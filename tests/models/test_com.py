"""Control-oriented curve-fit models: paper tables, forces by hand, ranges, dtype, gradients."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv._contracts.results import Regime
from jaxhsv.atmosphere import us76
from jaxhsv.models.com import (
    PAPER_FITTING_ERRORS,
    CoefficientSet,
    CurveFitModel,
    paper_coefficients,
    paper_com,
)


DEG = math.pi / 180
# Table 7 trim (paper): Mach 8, 85,000 ft
A7, DE7, PHI7 = 0.5758 * DEG, 7.9968 * DEG, 0.51914
ETA7 = np.array([-0.15266, -0.013716, -0.0019934])


def test_paper_tables_transcribed():
    c = paper_coefficients()
    # spot checks against the paper's text (Tables 2-6)
    assert c.coefficient("C_L", "alpha") == 5.84425
    assert c.coefficient("C_L", "Ma") == -0.00578253
    assert c.coefficient("C_L", "eta_dot2") == -0.00413381
    assert c.coefficient("C_D", "alpha*delta_e") == 1.98468
    assert c.coefficient("C_D", "alpha^2") == 7.72588
    assert c.coefficient("C_D", "1") == -0.109122
    assert c.coefficient("C_T", "Ma*phi") == -126.8976
    assert c.coefficient("C_T", "eta1") == 132.3165
    assert c.coefficient("C_T", "alpha^3*phi") == 0.0081
    assert c.coefficient("C_M", "delta_e") == -25.1464
    assert c.coefficient("C_M", "eta_dot3") == -0.0868456
    assert c.coefficient("C_N1", "alpha") == -0.4515
    assert c.coefficient("C_N2", "delta_e") == -0.0869  # first of the duplicated rows (errata)
    assert c.coefficient("C_N3", "1") == -0.0044
    assert [len(c.terms_of(f)) for f in c.forces] == [7, 11, 11, 7, 7, 7, 7]
    assert c.provenance["dropped_rows"]["C_N2^{delta_c}"] == -0.0926
    assert list(PAPER_FITTING_ERRORS.values()) == [
        0.0672,
        0.009,
        0.232,
        0.0057,
        0.0066,
        0.0029,
        0.0021,
    ]
    assert "C_M^{eta1}" in paper_coefficients.__doc__  # errata list in the docstring


def test_forces_by_hand_at_table7():
    m = paper_com()
    st = us76(85000.0)
    rho, a = float(st.rho), float(st.a)
    V = 8 * a
    F = m.forces(V, 85000.0, A7, 0.0, jnp.asarray(ETA7), jnp.zeros(3), DE7, PHI7)
    q = 0.5 * rho * V**2
    e1, e2, e3 = ETA7
    CL = (
        -0.00578253 * 8
        + 5.84425 * A7
        + 0.755975 * DE7
        - 0.0522466 * e1
        - 0.0954033 * e3
        + 0.0621356
    )
    CT = (
        0.0059 * 8
        - 0.4255 * A7
        - 0.7297 * PHI7
        + 0.0081 * A7**3 * PHI7
        + 0.01 * A7**2 * PHI7
        + 0.0157 * A7 * PHI7
        - 126.8976 * 8 * PHI7
        + 132.3165 * e1
        - 9.3163 * e2
        + 0.1239 * e3
        - 0.0429
    )
    CM = 0.52405 * 8 + 31.7904 * A7 - 25.1464 * DE7 - 0.325935 * e1 - 0.887385
    CN1 = -0.0003 * 8 - 0.4515 * A7 - 0.1517 * DE7 + 0.0042 * e1 + 0.001 * e2 + 0.0087 * e3 - 0.0027
    np.testing.assert_allclose(float(F.L), q * 17 * CL, rtol=1e-12)
    np.testing.assert_allclose(float(F.T), q * 17 * CT, rtol=1e-12)
    np.testing.assert_allclose(float(F.M), 8.36 * q * 17 * CT + q * 17 * 17 * CM, rtol=1e-12)
    np.testing.assert_allclose(float(F.N[0]), q * 17 * CN1, rtol=1e-12)
    # the printed thrust table is not self-consistent: C_T ~ -547 at the trim (docstring)
    assert -550 < CT < -545 and float(F.breakdown.C_T) == pytest.approx(CT, rel=1e-12)
    assert int(F.regime) == 0
    np.testing.assert_allclose(float(F.breakdown.Ma), 8.0, rtol=1e-14)


def test_fit_range_flag_and_invalid_inputs():
    m = paper_com()
    z = jnp.zeros(3)
    f = jax.jit(lambda al, h: m.forces(9000.0, h, al, 0.0, z, z, 0.0, 0.5))
    assert int(f(0.0, 85000.0).regime) == 0
    assert int(f(6 * DEG, 85000.0).regime) == int(Regime.OUT_OF_FIT_RANGE)
    assert np.isfinite(float(f(6 * DEG, 85000.0).L))  # a warning, the number is kept
    r = f(jnp.nan, 85000.0)
    assert int(r.regime) & int(Regime.NONFINITE_INPUT) and np.isnan(float(r.L))
    r = f(0.0, 300000.0)
    assert int(r.regime) & int(Regime.ATMOSPHERE_RANGE) and np.isnan(float(r.L))


def test_dtype_vmap_and_gradients():
    m = paper_com()
    z32 = jnp.zeros(3, jnp.float32)
    F32 = m.forces(
        jnp.float32(8000.0),
        jnp.float32(85000.0),
        jnp.float32(0.01),
        jnp.float32(0.0),
        z32,
        z32,
        jnp.float32(0.05),
        jnp.float32(0.5),
    )
    assert F32.L.dtype == jnp.float32 and F32.N.dtype == jnp.float32 and F32.M.dtype == jnp.float32
    F64 = m.forces(8000.0, 85000.0, 0.01, 0.0, jnp.zeros(3), jnp.zeros(3), 0.05, 0.5)
    np.testing.assert_allclose(float(F32.L), float(F64.L), rtol=1e-5)

    # vmap == loop
    al = jnp.linspace(-0.05, 0.05, 5)
    z = jnp.zeros(3)
    L1 = jax.jit(lambda a: m.forces(8000.0, 85000.0, a, 0.0, z, z, 0.05, 0.5).L)
    Lv = jax.jit(jax.vmap(L1))(al)
    Ll = jnp.stack([L1(a) for a in al])
    np.testing.assert_allclose(Lv, Ll, rtol=1e-14)

    # d/d(alpha, V) of M vs central differences (float64)
    def Mfun(x):
        return m.forces(x[0], 85000.0, x[1], 0.0, jnp.asarray(ETA7), z, 0.05, 0.5).M

    x0 = jnp.array([8000.0, 0.01])
    g = jax.jit(jax.grad(Mfun))(x0)
    Mfun = jax.jit(Mfun)
    for i, hstep in enumerate((1e-2, 1e-6)):
        e = jnp.zeros(2).at[i].set(hstep)
        fd = (Mfun(x0 + e) - Mfun(x0 - e)) / (2 * hstep)
        np.testing.assert_allclose(float(g[i]), float(fd), rtol=1e-6)

    # gradient with respect to the coefficients: dL/dC_L^alpha = qbar S alpha
    def L_of(cs):
        return CurveFitModel(cs).forces(8000.0, 85000.0, 0.01, 0.0, z, z, 0.05, 0.5).L

    gc = jax.jit(jax.grad(L_of))(paper_coefficients())
    q = 0.5 * float(us76(85000.0).rho) * 8000.0**2
    ia = paper_coefficients().terms_of("C_L").index("alpha")
    np.testing.assert_allclose(float(gc.values[0][ia]), q * 17 * 0.01, rtol=1e-12)


def test_bad_inputs():
    cs = paper_coefficients()
    with pytest.raises(ValueError, match="S="):
        CurveFitModel(cs, S=0.0)
    with pytest.raises(ValueError, match="omega"):
        CurveFitModel(cs, omega=(1.0, 2.0))
    with pytest.raises(ValueError, match="CoefficientSet"):
        CurveFitModel({"C_L": {}})
    with pytest.raises(ValueError, match="atmosphere"):
        CurveFitModel(cs, atmosphere="isa")
    with pytest.raises(ValueError, match="force"):
        CoefficientSet.from_dict({"C_X": {"1": 0.0}})
    with pytest.raises(ValueError, match="unknown variable"):
        CoefficientSet.from_dict({"C_L": {"beta": 0.0}})
    with pytest.raises(ValueError, match="not in"):
        cs.coefficient("C_L", "phi")


def test_generate_fit_round_trip_recovers_paper_tables():
    # data generated from the paper COM, fitted with the eq. 30 terms, gives Tables 2-6 back
    from jaxhsv.data import generate, table1
    from jaxhsv.fitting import fit

    db = generate(paper_com(), table1(seed=2), 400, chunk_size=400)
    cs = fit(db, method="lstsq")
    ref = paper_coefficients().as_dict()
    for f, tv in cs.as_dict().items():
        r = np.array(list(ref[f].values()))
        # tolerance relative to the largest coefficient: e.g. C_T's alpha^3*phi column is
        # ~1e-6 of the C_T scale, so its coefficient is only determined to ~1e-10 absolute
        np.testing.assert_allclose(
            list(tv.values()), r, rtol=1e-8, atol=1e-10 * np.max(np.abs(r)), err_msg=f
        )
