import pytest

from jaxhsv.models.com import FITTED_COEFFICIENTS_PATH, CurveFitModel
from jaxhsv.models.registry import get_model


def test_fitted_com_from_a_given_file():
    m = get_model("fitted-com", coeffs=FITTED_COEFFICIENTS_PATH)
    assert isinstance(m, CurveFitModel)


def test_coeffs_errors_name_the_argument(tmp_path):
    with pytest.raises(ValueError, match="coeffs=.*fitted-com"):
        get_model("parker-com", coeffs=FITTED_COEFFICIENTS_PATH)
    with pytest.raises(ValueError, match="no such file"):
        get_model("fitted-com", coeffs=str(tmp_path / "missing.json"))
