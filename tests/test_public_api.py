"""The public API: every subpackage says what it exports (``__all__``) and every name exists."""

import importlib

import pytest


SUBPACKAGES = ("aero", "analysis", "atmosphere", "data", "dynamics", "fitting", "gas", "models",
               "propulsion", "structure", "vehicle")


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_subpackage_all_resolves(name):
    mod = importlib.import_module(f"jaxhsv.{name}")
    assert mod.__all__, name
    assert len(set(mod.__all__)) == len(mod.__all__)
    for attr in mod.__all__:
        assert hasattr(mod, attr), f"jaxhsv.{name}.{attr}"


def test_models_and_errors_are_exported():
    import jaxhsv
    from jaxhsv.models import CurveFitModel, ParkerCOM, PhysicsModel, get_model

    assert jaxhsv.PhysicsModel is PhysicsModel and jaxhsv.ParkerCOM is ParkerCOM
    assert jaxhsv.CurveFitModel is CurveFitModel and jaxhsv.get_model is get_model
    assert issubclass(jaxhsv.TrimError, RuntimeError)
    assert jaxhsv.sensitivity is jaxhsv.analysis.sensitivity
