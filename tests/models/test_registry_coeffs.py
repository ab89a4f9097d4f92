import dataclasses

import numpy as np
import pytest

from jaxhsv.models.com import FITTED_COEFFICIENTS_PATH, CoefficientSet, fitted_com
from jaxhsv.models.registry import get_model


# A point inside the shipped fit's ranges near the Table 7 trim (V ft/s, h ft, rad, eta in
# ft*slug^0.5; the fit's eta box is centred on the physics model's trims, docs/data.md section 1).
POINT = dict(V=7850.0, h=85000.0, alpha=0.01, Q=0.002, eta=np.array([0.38, -0.1, 0.017]),
             eta_dot=np.array([0.2, 0.02, 0.002]), delta_e=0.14, phi=0.5)


def _forces(m):
    f = m.forces(**POINT)
    return {k: np.asarray(getattr(f, k)) for k in ("L", "D", "T", "M", "N", "regime")}


def test_fitted_com_from_a_given_file():
    # The registry with an explicit file gives the same model as fitted_com() on that file.
    got = _forces(get_model("fitted-com", coeffs=FITTED_COEFFICIENTS_PATH))
    want = _forces(fitted_com(FITTED_COEFFICIENTS_PATH))
    assert int(want["regime"]) == 0
    for k in got:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)


def test_fitted_com_follows_the_file(tmp_path):
    # ... and it really reads the given file: doubling every C_L coefficient doubles L only.
    cs = CoefficientSet.load(FITTED_COEFFICIENTS_PATH)
    i = cs.forces.index("C_L")
    values = tuple(2.0 * v if j == i else v for j, v in enumerate(cs.values))
    p = dataclasses.replace(cs, values=values).save(tmp_path / "doubled.json")
    base, doubled = _forces(fitted_com(FITTED_COEFFICIENTS_PATH)), _forces(get_model(
        "fitted-com", coeffs=p))
    np.testing.assert_allclose(doubled["L"], 2.0 * base["L"], rtol=1e-14)
    for k in ("D", "T", "M", "N"):
        np.testing.assert_array_equal(doubled[k], base[k], err_msg=k)


def test_coeffs_errors_name_the_argument(tmp_path):
    with pytest.raises(ValueError, match="coeffs=.*fitted-com"):
        get_model("parker-com", coeffs=FITTED_COEFFICIENTS_PATH)
    with pytest.raises(ValueError, match="no such file"):
        get_model("fitted-com", coeffs=str(tmp_path / "missing.json"))
