"""jaxhsv._xla: the compile flag is applied only when it is safe and wanted."""

import importlib

import pytest


@pytest.fixture
def xla(monkeypatch):
    mod = importlib.import_module("jaxhsv._xla")
    monkeypatch.setattr(mod, "_applied", False)
    monkeypatch.setattr(mod, "_backend_initialised", lambda: False)
    monkeypatch.setattr(mod, "_jaxlib_version", lambda: mod.TESTED_JAXLIB[0])
    monkeypatch.delenv("JAXHSV_XLA_FLAGS", raising=False)
    monkeypatch.setenv("XLA_FLAGS", "--xla_force_host_platform_device_count=4")
    return mod


def test_appends_to_existing_flags(xla, monkeypatch):
    import os

    assert xla.apply()
    assert os.environ["XLA_FLAGS"] == ("--xla_force_host_platform_device_count=4 "
                                       "--xla_cpu_use_fusion_emitters=false")
    assert xla.compile_flags_applied()


@pytest.mark.parametrize("value", ["0", "off", "false", "No"])
def test_opt_out(xla, monkeypatch, value):
    import os

    monkeypatch.setenv("JAXHSV_XLA_FLAGS", value)
    assert not xla.apply()
    assert "fusion_emitters" not in os.environ["XLA_FLAGS"]


def test_user_setting_wins(xla, monkeypatch):
    import os

    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=true")
    assert not xla.apply()
    assert os.environ["XLA_FLAGS"] == "--xla_cpu_use_fusion_emitters=true"


def test_untested_jaxlib_gets_no_flag(xla, monkeypatch):
    """XLA aborts on an unknown flag, so an untested jaxlib must get none."""
    monkeypatch.setattr(xla, "_jaxlib_version", lambda: (99, 0))
    assert not xla.apply()
    monkeypatch.setattr(xla, "_jaxlib_version", lambda: None)
    assert not xla.apply()


def test_no_effect_after_backend_start(xla, monkeypatch):
    monkeypatch.setattr(xla, "_backend_initialised", lambda: True)
    assert not xla.apply()


def test_applied_in_the_test_process():
    """The suite itself runs with the flag (conftest imports jaxhsv before any computation)."""
    import os

    import jaxhsv

    if jaxhsv._xla._jaxlib_version() in jaxhsv._xla.TESTED_JAXLIB and os.environ.get(
            "JAXHSV_XLA_FLAGS", "1") not in ("0", "off", "false"):
        assert "--xla_cpu_use_fusion_emitters=false" in os.environ.get("XLA_FLAGS", "")
