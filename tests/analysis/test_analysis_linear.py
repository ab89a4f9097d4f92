"""Linearisation, poles, zeros and modes (docs/contract.md §10) on Parker's rigid COM."""

import control
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.signal

from jaxhsv.analysis import trim
from jaxhsv.analysis._linear import (
    classify_modes,
    linearize,
    poles,
    to_python_control,
    transmission_zeros,
)
from jaxhsv.dynamics import eom
from jaxhsv.models.parker import ParkerCOM


V0, H0 = 7702.0808, 85000.0


@pytest.fixture(scope="module")
def setup():
    m = ParkerCOM()
    r = trim(m, velocity=V0, altitude=H0)
    return m, r, linearize(m, r, check=True)


def test_short_period_poles(setup):
    # Parker et al. (2007): short period approximately +1.69 and -1.76 rad/s.
    _, _, ss = setup
    p = poles(ss)
    real = np.sort(p[np.abs(p.imag) < 1e-9].real)
    # published to two decimals: agree to half a unit in the last digit
    assert np.min(np.abs(real - 1.69)) < 5e-3
    assert np.min(np.abs(real + 1.76)) < 5e-3


def test_rhp_zero_flight_path_and_altitude(setup):
    # Right-half-plane zero of gamma (and h) from delta_e near +3.5 rad/s (Parker et al. 2007).
    _, _, ss = setup
    for out in ("gamma", "h"):
        z = transmission_zeros(ss, "delta_e", out)
        rhp = z[(z.real > 0.5) & (np.abs(z.imag) < 1e-9)]
        assert rhp.size == 1 and abs(rhp[0].real - 3.5) < 0.05, (out, z)


def test_ad_jacobian_vs_central_differences(setup):
    m, r, ss = setup
    assert float(ss.fd_max_rel_diff) < 1e-6
    # An independent NumPy central difference on a few columns.
    x0, u0 = np.asarray(r.x), np.asarray(r.u)
    for j, h in ((0, 1e-2), (1, 1e-7), (4, 1e-1)):
        e = np.zeros(5)
        e[j] = h
        col = (np.asarray(eom(m, x0 + e, u0)) - np.asarray(eom(m, x0 - e, u0))) / (2 * h)
        np.testing.assert_allclose(ss.A[:, j], col, rtol=1e-5, atol=1e-10)


@pytest.mark.parametrize("inp", ["delta_e", "phi"])
@pytest.mark.parametrize("out", ["V", "h", "gamma", "alpha"])
def test_zeros_vs_python_control_and_scipy(setup, inp, out):
    _, _, ss = setup
    z = transmission_zeros(ss, inp, out)
    j, i = ss.inputs.index(inp), ss.outputs.index(out)
    A, B, C = (np.asarray(a) for a in (ss.A, ss.B, ss.C))
    sys = control.ss(A, B[:, [j]], C[[i]], 0)
    zc = np.asarray(control.zeros(sys))
    num, _ = scipy.signal.ss2tf(A, B[:, [j]], C[[i]], np.zeros((1, 1)))
    zs = np.roots(np.trim_zeros(num[0], "f"))
    for ref in (zc,):
        # same zeros (numerically-zero ones compared in absolute terms)
        assert len(ref) == len(z)
        for zz in ref:
            assert np.min(np.abs(z - zz)) < 1e-6 * max(1.0, abs(zz))
    big = z[np.abs(z) > 1e-3]
    for zz in big:  # transfer-function numerator roots agree on the non-negligible zeros
        assert np.min(np.abs(zs - zz)) < 1e-4 * max(1.0, abs(zz))


def test_classify_modes(setup):
    _, _, ss = setup
    modes = {md.name: md for md in classify_modes(ss)}
    assert set(modes) == {"short_period", "phugoid", "altitude"}
    sp = modes["short_period"]
    # Parker et al. (2007) publish the short period as +1.69 and -1.76 rad/s (two decimals;
    # docs/contract.md §9): agreement to half a unit in the last published digit.
    assert sorted(e.real for e in sp.eigenvalues) == pytest.approx([-1.76, 1.69], abs=5e-3)
    assert all(abs(e.imag) < 1e-9 for e in sp.eigenvalues)  # a real pair, not an oscillation
    assert not sp.stable and {s for s, _ in sp.dominant_states} == {"alpha", "Q"}
    ph = modes["phugoid"]
    assert abs(ph.eigenvalues[0].imag) > 0 and ph.frequency < 0.1
    d = sp.to_dict()
    assert d["name"] == "short_period" and len(d["eigenvalues"]) == 2


def test_python_control_export(setup):
    _, _, ss = setup
    sys = to_python_control(ss)
    np.testing.assert_allclose(np.sort_complex(sys.poles()), np.sort_complex(poles(ss)),
                               rtol=1e-8, atol=1e-12)
    assert list(sys.input_labels) == ["delta_e", "phi"]


def test_bad_inputs(setup):
    m, r, ss = setup
    with pytest.raises(ValueError, match="shape"):
        linearize(m, jnp.zeros(4), jnp.zeros(2))
    with pytest.raises(ValueError, match="output"):
        transmission_zeros(ss, "delta_e", "q")
    bad = trim(m, velocity=V0, altitude=30000.0)
    with pytest.raises(ValueError, match="did not converge"):
        linearize(m, bad)


def test_fd_check_is_opt_in(setup):
    """Without check=True no finite-difference program runs and the field says so (NaN);
    A and B are the same either way."""
    m, r, ss = setup
    plain = linearize(m, r)
    assert np.isnan(float(plain.fd_max_rel_diff))
    np.testing.assert_array_equal(np.asarray(plain.A), np.asarray(ss.A))
    np.testing.assert_array_equal(np.asarray(plain.B), np.asarray(ss.B))


def test_sort_roots_is_stable_under_last_bit_differences_in_a_pair():
    """A conjugate pair whose real parts differ in the last bits keeps one order (the FPM's
    delta_e -> V zeros swapped under a 1-ulp change of A with an exact sort key)."""
    from jaxhsv.analysis._linear import sort_roots

    re = -0.3
    a = np.array([re + 2j, np.nextafter(re, 0.0) - 2j, 1.5 + 0j, -4.0 + 0j])
    b = np.array([np.nextafter(re, 0.0) + 2j, re - 2j, -4.0 + 0j, 1.5 + 0j])
    sa, sb = sort_roots(a), sort_roots(b)
    np.testing.assert_array_equal(sa.imag, [0.0, -2.0, 2.0, 0.0])
    np.testing.assert_array_equal(sa.imag, sb.imag)
    np.testing.assert_allclose(sa, sb, rtol=1e-15)
    assert sort_roots(np.array([])).size == 0


def test_fd_check_from_the_kernel_equals_the_traced_program(setup):
    """check=True with concrete inputs takes its central differences from the shared compiled
    kernel (no second program); the traced path (one vmapped program, used under
    transformations) gives the same number to rounding, and a wrong A is caught by both."""
    import jax

    from jaxhsv.analysis._linear import _fd_check, _fd_check_kernel, _fd_steps

    m, r, ss = setup
    steps = jnp.asarray(_fd_steps(np.asarray(r.x), np.asarray(r.u), jnp.float64))
    eager = float(_fd_check_kernel(m, ss.x0, ss.u0, ss.A, ss.B, steps))
    traced = float(_fd_check(m, ss.x0, ss.u0, ss.A, ss.B, steps))
    assert eager == float(ss.fd_max_rel_diff)
    assert eager < 1e-6 and abs(eager - traced) < 1e-9
    A_bad = ss.A.at[2, 1].multiply(1.01)
    assert float(_fd_check_kernel(m, ss.x0, ss.u0, A_bad, ss.B, steps)) > 5e-3
    assert float(_fd_check(m, ss.x0, ss.u0, A_bad, ss.B, steps)) > 5e-3
    # under a transformation the traced path runs (and stays differentiable)
    g = jax.grad(lambda x: linearize(m, x, r.u, check=True).fd_max_rel_diff)(r.x)
    assert g.shape == r.x.shape
