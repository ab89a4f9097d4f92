"""LQR (jaxhsv.analysis.lqr, bryson) and ``jaxhsv simulate --feedback lqr``.

References: scipy.linalg.solve_continuous_are (an independent Riccati solver, test-only) and
the scalar Riccati equation's closed form.
"""

import json

import numpy as np
import pytest
import scipy.linalg

from jaxhsv.analysis import bryson, linearize, lqr, trim
from jaxhsv.cli import main
from jaxhsv.dynamics import doublet_input
from jaxhsv.models.parker import ParkerCOM


PARKER = ["--model", "parker-com", "--velocity-fps", "7702.0808", "--altitude-ft", "85000"]
DEG = np.pi / 180
# The documented default deviations (docs/analysis.md "LQR", `jaxhsv simulate --help`), written
# out here so that a change of the CLI's defaults shows up as a failure.
RIGID_DEV = [10.0, 0.5 * DEG, 1.0 * DEG, 0.5 * DEG, 50.0]
INPUT_DEV = [2.0 * DEG, 0.05]


def _scipy_lqr(A, B, Q, R):
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P), P


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def _spd(rng, n, *, rank=None):
    M = rng.normal(size=(n, rank or n))
    return M @ M.T + (0.0 if rank else 0.1) * np.eye(n)


def test_lqr_matches_scipy_on_random_systems():
    rng = np.random.default_rng(7)
    n_unstable = 0
    for _ in range(40):
        n, m = int(rng.integers(1, 9)), int(rng.integers(1, 4))
        A, B = rng.normal(size=(n, n)), rng.normal(size=(n, m))
        n_unstable += int(np.max(np.linalg.eigvals(A).real) > 0)
        # full or diagonal weights; a rank-deficient Q (semi-definite) on some
        Q = _spd(rng, n, rank=max(1, n - 1)) if rng.random() < 0.3 else _spd(rng, n)
        R = _spd(rng, m) if rng.random() < 0.5 else np.diag(rng.uniform(0.1, 10.0, m))
        K, P, poles = lqr((A, B), Q, R)
        K_ref, P_ref = _scipy_lqr(A, B, Q, R)
        assert _rel(K, K_ref) < 1e-8 and _rel(P, P_ref) < 1e-8, (n, m)
        assert K.shape == (m, n) and np.max(poles.real) < 0
        np.testing.assert_allclose(np.sort_complex(poles),
                                   np.sort_complex(np.linalg.eigvals(A - B @ K)), rtol=1e-10)
        assert np.all(np.diff(poles.real) <= 0)  # sorted, slowest first
    assert n_unstable > 10  # the draws include open-loop unstable plants


def test_lqr_scalar_closed_form():
    # xdot = a x + b u: P = r (a + sqrt(a^2 + b^2 q / r)) / b^2, pole -sqrt(a^2 + b^2 q / r)
    for a, b, q, r in ((2.0, 0.5, 3.0, 0.2), (-1.0, 4.0, 1e-3, 10.0), (0.0, 1.0, 1.0, 1.0)):
        K, P, poles = lqr(([[a]], [[b]]), [q], [r])
        s = np.sqrt(a**2 + b**2 * q / r)
        assert P[0, 0] == pytest.approx(r * (a + s) / b**2, rel=1e-12)
        assert K[0, 0] == pytest.approx((a + s) / b, rel=1e-12)
        assert poles[0] == pytest.approx(-s, rel=1e-12)


@pytest.fixture(scope="module")
def parker_ss():
    m = ParkerCOM()
    r = trim(m, velocity=7702.0808, altitude=85000.0, throw=True)
    return m, r, linearize(m, r)


def test_lqr_parker_linearisation_matches_scipy(parker_ss):
    _, _, ss = parker_ss
    A, B = np.asarray(ss.A), np.asarray(ss.B)
    assert np.max(np.linalg.eigvals(A).real) > 1.0  # the unstable short period
    Q, R = bryson(RIGID_DEV, INPUT_DEV)
    K, P, poles = lqr(ss, Q, R)
    K_ref, P_ref = _scipy_lqr(A, B, Q, R)
    assert _rel(K, K_ref) < 1e-8 and _rel(P, P_ref) < 1e-8
    np.testing.assert_allclose(K, K_ref, rtol=1e-8, atol=1e-8 * np.max(np.abs(K_ref)))
    assert np.max(poles.real) < 0
    # the Riccati equation itself, with the solver's P
    res = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T @ P) + Q
    assert np.linalg.norm(res) < 1e-10 * np.linalg.norm(A.T @ P)


def test_bryson_weights():
    Q, R = bryson([2.0, np.inf], [0.5])
    np.testing.assert_array_equal(Q, np.diag([0.25, 0.0]))
    np.testing.assert_array_equal(R, [[4.0]])
    for dx, du in (([0.0, 1.0], [1.0]), ([-1.0], [1.0]), ([np.nan], [1.0]), ([1.0], [np.inf]),
                   ([1.0], [0.0])):
        with pytest.raises(ValueError, match="max_dev"):
            bryson(dx, du)


@pytest.mark.parametrize("Q, R, match", [
    (-np.eye(2), np.eye(1), "Q must be positive semi-definite"),
    (np.eye(3), np.eye(1), r"Q must have shape \(2, 2\)"),
    (np.eye(2), np.zeros((1, 1)), "R must be positive definite"),
    (np.eye(2), [[1.0, 0.0]], r"R must have shape \(1, 1\)"),
    ([[1.0, 0.5], [0.0, 1.0]], np.eye(1), "Q must be symmetric"),
    ([np.nan, 1.0], np.eye(1), "Q must be finite"),
])
def test_lqr_bad_weights(Q, R, match):
    A, B = np.array([[1.0, 1.0], [0.0, -2.0]]), np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match=match):
        lqr((A, B), Q, R)


def test_lqr_bad_systems():
    with pytest.raises(ValueError, match="not stabilisable"):  # the unstable mode has no input
        lqr((np.diag([1.0, -1.0]), np.array([[0.0], [1.0]])), np.eye(2), [1.0])
    with pytest.raises(ValueError, match="B must have shape"):
        lqr((np.eye(2), np.ones((3, 1))), np.eye(2), [1.0])
    with pytest.raises(ValueError, match="A must be square"):
        lqr((np.ones((2, 3)), np.ones((2, 1))), np.eye(2), [1.0])
    # marginal modes that Q does not weight: no stabilising solution exists
    for A, B in ((np.zeros((1, 1)), np.ones((1, 1))),
                 (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]))):
        n = A.shape[0]
        with pytest.raises(ValueError, match="no stabilising solution"):
            lqr((A, B), np.zeros((n, n)), [1.0])
        # with a weight on the state the same plant has one (and it is scipy's)
        K, _, _ = lqr((A, B), np.eye(n), [1.0])
        assert _rel(K, _scipy_lqr(A, B, np.eye(n), np.eye(1))[0]) < 1e-8


def _no_nan(text):
    def bad(c):
        raise AssertionError(f"non-JSON constant {c} in the output")
    return json.loads(text, parse_constant=bad)


def test_cli_parker_lqr_stays_valid_and_reports_the_gain(capsys, tmp_path, parker_ss):
    m, r, ss = parker_ss
    csv = tmp_path / "sim.csv"
    common = [*PARKER, "--input", "doublet", "--amplitude", "0.1", "--duration", "10",
              "--figure", "", "--csv", str(csv)]
    # open loop, the unstable short period leaves the envelope ...
    assert main(["simulate", *common, "--json"]) == 1
    d0 = _no_nan(capsys.readouterr().out)
    assert d0["result"] != 0 and d0["feedback"] == {"type": "none"}
    assert "feedback=none" in csv.read_text().splitlines()[0]
    # ... and the LQR loop holds it
    assert main(["simulate", *common, "--json", "--feedback", "lqr"]) == 0
    d = _no_nan(capsys.readouterr().out)
    assert d["result"] == 0 and d["t_exit"] is None
    fb = d["feedback"]
    assert fb["type"] == "lqr" and fb["states"] == ["V", "alpha", "Q", "theta", "h"]
    assert fb["inputs"] == ["delta_e", "phi"]
    Q, R = bryson(RIGID_DEV, INPUT_DEV)
    np.testing.assert_allclose(fb["Q_diag"], np.diag(Q), rtol=1e-14)
    np.testing.assert_allclose(fb["R_diag"], np.diag(R), rtol=1e-14)
    K_ref, _ = _scipy_lqr(np.asarray(ss.A), np.asarray(ss.B), Q, R)
    K = np.asarray(fb["K"])
    assert K.shape == (2, 5) and _rel(K, K_ref) < 1e-8
    poles = np.asarray(fb["closed_loop_poles"])
    assert poles.shape == (5, 2) and np.max(poles[:, 0]) < 0
    assert fb["max_real_pole"] == pytest.approx(np.max(poles[:, 0]))
    assert fb["dt"] == 0.01 and fb["dt_source"] == "default"
    # the CSV's inputs are the law u = u_trim + doublet - K (x - x_trim) at the saved points
    lines = csv.read_text().splitlines()
    assert "feedback=lqr" in lines[0] and "rows delta_e:" in lines[0]
    data = np.loadtxt(csv, delimiter=",", skiprows=2)
    ts, xs, us = data[:, 0], data[:, 1:6], data[:, 6:8]
    u_open = np.array([np.asarray(doublet_input(t, t_on=1.0, width=1.0, amplitude=0.1 * DEG,
                                                channel=0, base=r.u)) for t in ts])
    np.testing.assert_allclose(us, u_open - (xs - np.asarray(r.x)) @ K_ref.T, rtol=1e-9,
                               atol=1e-10)
    assert np.degrees(np.ptp(xs[:, 1])) > 1e-4  # the doublet moved the vehicle

    # text mode: weights, the gain table with state names, the poles
    assert main(["simulate", *common, "--feedback", "lqr",
                 "--lqr-max-dev", "alpha=0.25deg", "--lqr-max-dev", "h=inf"]) == 0
    out = capsys.readouterr().out
    assert "feedback: LQR" in out and "alpha=0.004363" in out and "h=inf" in out
    head = next(ln for ln in out.splitlines() if ln.strip().startswith("K "))
    assert head.split()[1:] == ["V", "alpha", "Q", "theta", "h"]
    assert any(ln.strip().startswith("delta_e") for ln in out.splitlines())
    assert "closed-loop poles" in out and "max real part -" in out and "rollout 10 s: ok" in out


@pytest.mark.parametrize("extra, match", [
    (["--feedback", "lqr", "--dt", "0.5"], "--dt=0.5 s is too coarse"),
    (["--feedback", "lqr", "--lqr-max-dev", "beta=1"], "NAME one of V, alpha"),
    (["--feedback", "lqr", "--lqr-max-dev", "alpha=-1"], "must be > 0"),
    (["--feedback", "lqr", "--lqr-max-dev", "phi=inf"], "finite for an input"),
    (["--feedback", "lqr", "--lqr-max-dev", "V=1deg"], "'deg' suffix is for"),
    (["--feedback", "lqr", "--lqr-max-dev", "eta=0.1"], "NAME one of"),  # a rigid model
    (["--lqr-max-dev", "V=5"], "needs --feedback lqr"),
])
def test_cli_lqr_bad_input(capsys, tmp_path, extra, match):
    rc = main(["simulate", *PARKER, "--duration", "1", "--figure", "",
               "--csv", str(tmp_path / "s.csv"), *extra])
    err = capsys.readouterr().err
    assert rc == 2 and "jaxhsv simulate: error:" in err and "Traceback" not in err
    assert match in err


@pytest.mark.slow
def test_cli_fpm_doublet_open_loop_exits_lqr_holds(capsys, tmp_path):
    common = ["--model", "fpm", "--mach", "8", "--altitude-ft", "85000", "--input", "doublet",
              "--amplitude", "0.1", "--duration", "10", "--figure", "",
              "--csv", str(tmp_path / "s.csv"), "--json"]
    assert main(["simulate", *common, "--feedback", "none"]) == 1
    d0 = _no_nan(capsys.readouterr().out)
    assert d0["result"] != 0 and 1.0 < d0["t_exit"] < 10.0
    assert main(["simulate", *common, "--feedback", "lqr"]) == 0
    d = _no_nan(capsys.readouterr().out)
    assert d["result"] == 0 and d["t_exit"] is None
    fb = d["feedback"]
    assert np.asarray(fb["K"]).shape == (2, 11) and len(fb["closed_loop_poles"]) == 11
    # the step resolves the fastest closed-loop pole (bending modes, elevator loop)
    assert fb["fastest_pole_abs"] * d["dt"] <= 1.0
    assert max(p[0] for p in fb["closed_loop_poles"]) < 0
