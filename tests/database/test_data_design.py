"""Sampling designs: Table 1 transcription, space-filling properties, chunk independence, JSON."""

import math

import numpy as np
import pytest
from scipy.stats import qmc

from jaxhsv.data.design import Design, Variable, table1


DEG = math.pi / 180


def test_table1_ranges_transcribed():
    # paper Table 1 (alpha, delta_e in degrees in the paper; rad here); eta as printed
    r = table1(eta="paper").ranges
    assert r["V"] == (7500.0, 11000.0)
    np.testing.assert_allclose(r["alpha"], (-5 * DEG, 5 * DEG), rtol=1e-15)
    np.testing.assert_allclose(r["delta_e"], (-10 * DEG, 10 * DEG), rtol=1e-15)
    assert r["phi"] == (0.05, 1.5)
    assert r["eta1"] == (-0.3, 0.4) and r["eta2"] == (-0.03, 0.04) and r["eta3"] == (-0.003, 0.004)
    assert r["eta_dot1"] == (-3.0, 4.0) and r["eta_dot2"] == (-0.3, 0.4)
    assert r["eta_dot3"] == (-0.03, 0.04)
    assert r["h"] == (70000.0, 100000.0)
    # the default differs from it in eta, eta_dot only
    m = table1().ranges
    assert {k: v for k, v in m.items() if not k.startswith("eta")} == {
        k: v for k, v in r.items() if not k.startswith("eta")}
    with pytest.raises(ValueError, match="eta='mass'"):
        table1(eta="mass")


def test_table1_eta_in_model_normalisation():
    # the default eta, eta_dot boxes: Table 1's printed box converted by eta_from_paper (its
    # width; the conversion's sign flips lo and hi), centred on TRIM_ETA_CENTRE (eta_dot on 0)
    from jaxhsv.data.design import TRIM_ETA_CENTRE
    from jaxhsv.structure import eta_from_paper

    m, p = table1().ranges, table1(eta="paper").ranges
    for q, centres in (("eta", TRIM_ETA_CENTRE), ("eta_dot", (0.0, 0.0, 0.0))):
        lo_p = np.array([p[f"{q}{i}"][0] for i in (1, 2, 3)])
        hi_p = np.array([p[f"{q}{i}"][1] for i in (1, 2, 3)])
        conv = np.sort(np.stack([np.asarray(eta_from_paper(lo_p)),
                                 np.asarray(eta_from_paper(hi_p))]), axis=0)
        width = conv[1] - conv[0]
        np.testing.assert_allclose(width, 4.3151 * (hi_p - lo_p), rtol=1e-4)  # sqrt(18.62)
        for i in range(3):
            lo, hi = m[f"{q}{i + 1}"]
            np.testing.assert_allclose(hi - lo, width[i], rtol=1e-13)
            np.testing.assert_allclose(0.5 * (lo + hi), centres[i], rtol=1e-13, atol=1e-15)
    # the converted box itself misses the model's trim eta3 at Table 7 (about 0.0174); the
    # centred one holds it
    assert np.max(np.asarray(eta_from_paper(np.array([[0, 0, -0.003], [0, 0, 0.004]])))) < 0.0174
    assert m["eta3"][0] < 0.0174 < m["eta3"][1]
    d = table1(speed="Ma", mach=(7.0, 9.0), altitude=85000.0)
    assert "Ma" in d.names and "V" not in d.names and "h" not in d.names
    assert d.fixed_values["h"] == 85000.0 and "V" not in d.fixed_values


@pytest.mark.parametrize("method", ["halton", "lhs", "uniform"])
def test_points_in_range_reproducible_and_chunk_independent(method):
    d = table1(method=method, seed=7)
    full = d.points(1000)
    for k, (lo, hi) in d.ranges.items():
        assert np.all(full[k] >= lo) and np.all(full[k] <= hi), k
    again = d.points(1000)
    parts = [d.points(1000, s, min(s + 137, 1000)) for s in range(0, 1000, 137)]
    for k in full:
        np.testing.assert_array_equal(full[k], again[k])
        np.testing.assert_array_equal(full[k], np.concatenate([p[k] for p in parts]))
    other = d.replace(seed=8).points(1000)
    assert not np.array_equal(full["alpha"], other["alpha"])
    assert np.all(full["Q"] == 0.0)  # unsampled: DEFAULT_FIXED


def test_halton_stratification_and_discrepancy():
    # Digit-permutation scrambling keeps the Halton net property: the first p^k points of the
    # base-p coordinate fall one in each interval of length p^-k (Halton 1960).
    d = Design(
        variables=tuple(Variable("alpha", 0.0, 1.0) for _ in range(1))
        + (Variable("phi", 0.0, 1.0), Variable("eta1", 0.0, 1.0)),
        seed=3,
    )
    for j, (p, k) in enumerate([(2, 9), (3, 6), (5, 4)]):
        u = d.unit_points(p**k)[:, j]
        counts = np.bincount(np.floor(u * p**k).astype(int), minlength=p**k)
        assert np.all(counts == 1), (p, k)
    # space filling: centred L2 discrepancy (scipy, test-only oracle) well below i.i.d. uniform
    d6 = table1(seed=1)
    u_h = d6.unit_points(512)
    u_r = d6.replace(method="uniform").unit_points(512)
    assert qmc.discrepancy(u_h) < 0.5 * qmc.discrepancy(u_r)


def test_lhs_one_point_per_stratum():
    n = 200
    u = table1(method="lhs", seed=2).unit_points(n)
    for j in range(u.shape[1]):
        assert np.array_equal(np.sort(np.floor(u[:, j] * n).astype(int)), np.arange(n))


def test_grid_and_slice():
    d = table1()
    s = d.slice(("alpha", "delta_e"), levels=(5, 3), at={"phi": 0.6})
    assert s.method == "grid" and s.size() == 15
    p = s.points()
    np.testing.assert_allclose(np.unique(p["alpha"]), np.linspace(-5 * DEG, 5 * DEG, 5))
    np.testing.assert_allclose(np.unique(p["delta_e"]), [-10 * DEG, 0.0, 10 * DEG], atol=1e-17)
    assert np.all(p["phi"] == 0.6)
    np.testing.assert_allclose(p["V"], 0.5 * (7500 + 11000))  # midpoint of a sampled variable
    # one-variable-at-a-time
    one = d.slice("alpha", 11).points()
    assert one["alpha"].shape == (11,) and np.ptp(one["delta_e"]) == 0


def test_json_round_trip(tmp_path):
    for d in (
        table1(seed=5),
        table1(speed="Ma", altitude=85000.0, method="lhs"),
        table1().slice(("alpha", "V"), 4),
    ):
        d2 = Design.from_json(d.to_json())
        assert d2 == d
        for k, v in d.points(50).items():
            np.testing.assert_array_equal(v, d2.points(50)[k])
    f = tmp_path / "spec.json"
    f.write_text(
        '{"variables": [{"name": "alpha", "lo_deg": -2, "hi_deg": 3}], '
        '"fixed": {"h": 80000}, "method": "uniform", "seed": 4}'
    )
    d = Design.load(f)
    np.testing.assert_allclose(d.ranges["alpha"], (-2 * DEG, 3 * DEG))
    assert d.fixed_values["h"] == 80000.0 and d.method == "uniform" and d.seed == 4


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(variables=(("alfa", 0, 1),)), "alfa"),
        (dict(variables=(("alpha", 1, 0),)), "lo <= hi"),
        (dict(variables=(("V", 1, 2), ("Ma", 1, 2))), "either V or Ma"),
        (dict(variables=(("alpha", 0, 1),), method="sobol"), "method"),
        (dict(variables=(("alpha", 0, 1),), method="grid"), "level"),
        (dict(variables=(("alpha", 0, 1),), seed=-1), "seed"),
    ],
)
def test_bad_designs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Design(**kwargs)


def test_bad_sizes():
    with pytest.raises(ValueError, match="samples"):
        table1().points(0)
    with pytest.raises(ValueError, match="JSON"):
        Design.from_json("{not json")
