"""jaxhsv.models.registry.get_model."""

import pytest

from jaxhsv.models.parker import ParkerCOM
from jaxhsv.models.registry import MODEL_NAMES, get_model


def test_names_and_parker():
    assert MODEL_NAMES == ("fpm", "paper-com", "parker-com", "fitted-com", "fitted-com-extended")
    m = get_model("parker-com")
    assert isinstance(m, ParkerCOM) and m.n_modes == 0


def test_curve_fit_models_have_three_modes():
    assert get_model("paper-com").n_modes == 3


def test_errors():
    with pytest.raises(ValueError, match="not one of"):
        get_model("f16")
    with pytest.raises(ValueError, match="vehicle"):
        get_model("fpm", vehicle="moon")
