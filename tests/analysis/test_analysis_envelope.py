"""linearize_envelope and its files, on Parker's COM (cheap; the physics-based
model's envelope is tested through the CLI in test_envelope_cli.py)."""

import json
import os

import numpy as np
import pytest

from jaxhsv.analysis import (
    classify_modes,
    linearize,
    linearize_envelope,
    load_envelope,
    poles,
    save_envelope,
    save_envelope_mat,
    transmission_zeros,
    trim,
)
from jaxhsv.analysis._envelope import read_envelope_header
from jaxhsv.models.parker import ParkerCOM


MACHS = np.array([6.0, 7.0, 8.0, 9.0])
ALTS = np.array([70000.0, 85000.0, 100000.0])


def _assert_same_roots(got, want, tol=1e-7):
    """Equal as sets (the order of a conjugate pair with equal real parts is arbitrary)."""
    assert got.shape == want.shape
    for w in want:
        d = np.abs(got - w)
        assert d.min() <= tol * max(1.0, abs(w)), (w, got)


@pytest.fixture(scope="module")
def env():
    return linearize_envelope(ParkerCOM(), MACHS, ALTS)


def test_every_point_equals_its_own_trim_and_linearisation(env):
    # Independent path: trim() from the default guess and linearize() (a fresh Jacobian) at
    # each point, then poles/zeros/modes of that StateSpace.
    m = ParkerCOM()
    assert env.shape == (4, 3)
    for i, ma in enumerate(MACHS):
        for j, h in enumerate(ALTS):
            r = trim(m, mach=float(ma), altitude=float(h))
            assert bool(env.converged[i, j]) == bool(r.converged), (ma, h)
            if not r.converged:
                assert np.all(np.isnan(env.A[i, j])) and np.all(np.isnan(env.poles[i, j]))
                assert env.reasons[i][j].startswith("Trim did not converge")
                continue
            assert env.reasons[i][j] == ""
            p = env.point(i, j)
            np.testing.assert_allclose([p.alpha, p.delta_e, p.phi], [r.alpha, r.delta_e, r.phi],
                                       rtol=1e-10, atol=1e-13)
            ss = linearize(m, r)
            np.testing.assert_allclose(env.A[i, j], ss.A, rtol=1e-8, atol=1e-12)
            np.testing.assert_allclose(env.B[i, j], ss.B, rtol=1e-8, atol=1e-12)
            np.testing.assert_array_equal(env.C[i, j], ss.C)
            _assert_same_roots(env.poles[i, j], poles(ss))
            for pair in (("delta_e", "V"), ("delta_e", "gamma"), ("delta_e", "h")):
                z_ref = transmission_zeros(ss, *pair)
                z = env.zeros[f"{pair[0]}->{pair[1]}"][i, j]
                assert np.all(np.isnan(z[z_ref.size:]))
                _assert_same_roots(z[:z_ref.size], z_ref)
            sp = [mo for mo in classify_modes(ss) if mo.name == "short_period"][0]
            assert env.short_period_pole[i, j] == pytest.approx(max(e.real for e in sp.eigenvalues),
                                                                rel=1e-7)


def test_parker_published_stability_at_85kft(env):
    # Parker et al. (2007) at their trim (Mach ~ 7.7, 85 kft): short period ~ +1.69 / -1.76 and a
    # RHP delta_e -> gamma zero ~ +3.5 [parker]. Our grid has Mach 7 and 8 on either side: the
    # published numbers must lie between the two grid columns.
    j = 1
    sp = env.short_period_pole[1:3, j]
    assert min(sp) < 1.69 < max(sp)
    zg = env.rightmost_zero(("delta_e", "gamma"))[1:3, j]
    assert min(zg) < 3.5 < max(zg)
    assert np.all(env.phugoid_real[env.converged] < 0)  # Parker: stable phugoid


def test_failures_listed_with_reasons(env):
    f = env.failures()
    assert len(f) == env.converged.size - env.n_converged >= 1  # Mach 6, 100 kft is infeasible
    assert {"mach", "altitude_ft", "reason"} == set(f[0])
    assert f[0]["mach"] == 6.0 and f[0]["altitude_ft"] == 100000.0
    assert "pinned at its bound" in f[0]["reason"]
    with pytest.raises(ValueError, match="did not converge"):
        env.state_space(0, 2)


def test_file_round_trip_header_and_corruption(env, tmp_path):
    path = tmp_path / "env.npz"
    save_envelope(path, env, {"note": "test"})
    back = load_envelope(path)
    a, b = env.arrays(), back.arrays()
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert back.reasons == env.reasons
    hdr = read_envelope_header(path)
    assert hdr["grid"] == [4, 3] and hdr["n_converged"] == env.n_converged
    assert hdr["provenance"] == {"note": "test"}
    assert hdr["fields"]["A"]["shape"] == [4, 3, 5, 5] and hdr["fields"]["altitude"]["unit"] == "ft"
    assert len(hdr["failures"]) == len(env.failures())
    # Plain NumPy reads it too.
    with np.load(path) as z:
        np.testing.assert_array_equal(z["poles"], env.poles)
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".tmp-")]
    # A flipped byte in an array is caught by its SHA-256 and named.
    raw = bytearray(path.read_bytes())
    k = raw.find(b"poles.npy")
    bad = tmp_path / "bad.npz"
    raw[k + 400] ^= 0xFF
    bad.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="field 'poles'"):
        load_envelope(bad)
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="cannot read the envelope header"):
        load_envelope(tmp_path / "junk.npz")


def test_mat_export_is_a_matlab_ss_array(env, tmp_path):
    import scipy.io

    path = save_envelope_mat(tmp_path / "env.mat", env)
    d = scipy.io.loadmat(path)
    assert d["A"].shape == (5, 5, 4, 3) and d["B"].shape == (5, 2, 4, 3)
    np.testing.assert_array_equal(d["A"][:, :, 2, 1], env.A[2, 1])
    np.testing.assert_array_equal(d["mach"].ravel(), MACHS)
    np.testing.assert_array_equal(d["converged"].astype(bool), env.converged)
    assert [str(s[0]) for s in d["state_names"].ravel()] == list(env.states)
    assert json.loads(str(d["header_json"][0]))["failures"] == env.failures()


def test_python_control_family(env):
    sys = env.to_python_control()
    assert len(sys) == 4 and all(len(row) == 3 for row in sys)
    assert sys[0][2] is None
    s = sys[2][1]
    np.testing.assert_array_equal(s.A, env.A[2, 1])
    assert list(s.input_labels) == ["delta_e", "phi"]


def test_maps_figure(env, tmp_path):
    from jaxhsv.plotting.envelope import _reason_lines, plot_envelope_maps

    out = plot_envelope_maps(env, tmp_path / "maps.png")
    assert out.stat().st_size > 10000
    lines = _reason_lines(env)
    assert len(lines) == 1 and lines[0].startswith("1 point(s) AT_BOUND") and "M 6 / 100 kft" in lines[0]


@pytest.mark.parametrize("mach, alt, match", [
    ([], [85000.0], "non-empty"),
    ([[8.0]], [85000.0], "1-D"),
    ([0.9, 8.0], [85000.0], "mach=0.9"),
    ([8.0], [85000.0, 3.0e5], "altitude=300000"),
    ([np.nan], [85000.0], "mach must be finite"),
])
def test_bad_input(mach, alt, match):
    with pytest.raises(ValueError, match=match):
        linearize_envelope(ParkerCOM(), mach, alt)


def test_float32_envelope_matches_float64():
    """dtype=float32 solves and linearises in float32 (the GPU path) and agrees with float64
    to single precision (measured on the FPM too: alpha 2.5e-5, delta_e 9e-7, phi 6e-6,
    short-period pole 4e-7 relative; docs/data.md)."""
    from jaxhsv.analysis import linearize_envelope
    from jaxhsv.models.parker import ParkerCOM

    m = ParkerCOM()
    machs, alts = np.array([7.5, 8.0]), np.array([80000.0, 85000.0])
    e64 = linearize_envelope(m, machs, alts)
    e32 = linearize_envelope(m, machs, alts, dtype="float32")
    assert np.asarray(e32.trim.alpha).dtype == np.float32
    assert np.all(e32.converged) and np.all(e64.converged)
    for f in ("alpha", "delta_e", "phi"):
        a, b = np.asarray(getattr(e32.trim, f), float), np.asarray(getattr(e64.trim, f))
        np.testing.assert_allclose(a, b, rtol=1e-4)
        assert np.max(np.abs(a - b) / np.abs(b)) > 0  # really computed in float32
    with pytest.raises(ValueError, match="dtype"):
        linearize_envelope(m, machs, alts, dtype="int32")
