"""The shipped fits cover their own trims: trimmed at Table 7 and over the fit envelope, the
fitted COMs stay inside the ranges they were fitted over (no ``OUT_OF_FIT_RANGE`` from eta).

The database of scripts/fit_com.py samples eta in the model's normalisation, centred on the
physics model's trims (docs/data.md section 1); with Table 1's eta numbers as printed every
fitted trim was outside the fit's eta2, eta3 box. The envelope is Mach 7.7-9, 80,000-90,000 ft,
inset here by about 1 % of each range: the fit ranges are the samples' min/max, a few 1e-5 inside
the design's box, so a trim exactly at Mach 7.7 would be flagged for Mach.
"""

import numpy as np
import pytest

from jaxhsv import Regime
from jaxhsv.analysis import trim, trim_envelope
from jaxhsv.models.registry import get_model


MACHS = (7.71, 8.0, 8.5, 8.99)
ALTITUDES = (80100.0, 85000.0, 89900.0)


def _inside(value, rng):
    return rng[0] <= value <= rng[1]


@pytest.mark.parametrize("name", ["fitted-com", "fitted-com-extended"])
def test_fitted_trim_at_table7_is_inside_the_fit_ranges(name):
    m = get_model(name)
    r = trim(m, mach=8.0, altitude=85000.0)
    assert bool(r.converged), r.message()
    assert [d for d in r.outside_ranges(m) if d["source"] == "fit range"] == []
    assert r.warnings(m) == []
    assert not int(r.regime) & int(Regime.OUT_OF_FIT_RANGE)
    # the trim's eta is inside the fit's eta box, and well away from its edges in eta2, eta3
    rng = m.coeffs.range_dict
    for i, e in enumerate(np.asarray(r.eta), 1):
        lo, hi = rng[f"eta{i}"]
        assert lo + 0.25 * (hi - lo) < e < hi - 0.25 * (hi - lo), (i, e, (lo, hi))


@pytest.mark.parametrize("name", ["fitted-com", "fitted-com-extended"])
def test_fitted_trims_over_the_envelope_are_inside_the_fit_ranges(name):
    m = get_model(name)
    env = trim_envelope(m, np.array(MACHS), np.array(ALTITUDES))
    assert bool(np.all(np.asarray(env.converged)))
    rng = m.coeffs.range_dict
    eta = np.asarray(env.eta)
    de = np.asarray(env.delta_e)
    flagged = (np.asarray(env.regime) & int(Regime.OUT_OF_FIT_RANGE)) != 0
    for i in range(3):  # every trim's eta inside the fit range
        assert np.all((eta[..., i] >= rng[f"eta{i + 1}"][0])
                      & (eta[..., i] <= rng[f"eta{i + 1}"][1])), i
    if name == "fitted-com-extended":
        assert not flagged.any(), np.argwhere(flagged)
    else:
        # the eq. 30 fit trims at delta_e up to ~11.9 deg at 89,900 ft and Mach <= 8.5 (the
        # physics model: <= 9.2 deg), past Table 1's 10 deg: a real extrapolation by the fit's
        # error in delta_e, not by eta. Below that altitude every point is clean, and the
        # flagged ones are flagged for delta_e alone.
        assert flagged[0, -1] and not flagged[:, :-1].any(), np.argwhere(flagged)
        for j, k in np.argwhere(flagged):
            assert not _inside(de[j, k], rng["delta_e"]), (j, k, np.degrees(de[j, k]))
            r = trim(m, mach=MACHS[j], altitude=ALTITUDES[k])
            assert [d["variable"] for d in r.outside_ranges(m)] == ["delta_e"]
