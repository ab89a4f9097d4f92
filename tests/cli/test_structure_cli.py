"""Tests for ``jaxhsv modes`` (the beam-modes CLI) and the mode-shape / distribution figures."""

import json

import numpy as np
import pytest

from jaxhsv.cli import main
from jaxhsv.structure import OMEGA_PAPER, calibrated_beam, literature_beam, modes
from jaxhsv.vehicle import calibrated_vehicle


def test_modes_json_calibrated(tmp_path, capsys):
    rc = main(["modes", "--vehicle", "calibrated", "--json", "--out-dir", str(tmp_path)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "omega",
        "phi_prime_nose",
        "phi_prime_tail",
        "delta_tau1_deg",
        "delta_tau2_deg",
        "figure",
    ):
        assert key in out
    np.testing.assert_allclose(out["omega"], OMEGA_PAPER, rtol=1e-8)
    assert len(out["phi_prime_nose"]) == 3 and len(out["phi_prime_tail"]) == 3
    md = modes(calibrated_vehicle().structure)
    np.testing.assert_allclose(out["phi_prime_nose"], np.asarray(md.Phi1), rtol=1e-12)
    # the structure carries the vehicle's mass m, not the 300 slug/ft the beam was calibrated
    # with: same shapes and frequencies (stiffness scaled with it), slopes 1/sqrt(m/300)
    k = float(calibrated_vehicle().m) / 300.0
    np.testing.assert_allclose(np.asarray(md.Phi1) * np.sqrt(k),
                               np.asarray(modes(calibrated_beam()).Phi1), rtol=1e-10)
    # dtau1 = Phi1 . eta at Table 7 eta, in degrees
    eta = np.array([-0.15266, -0.013716, -0.0019934])
    assert out["delta_tau1_deg"] == pytest.approx(
        np.degrees(np.dot(out["phi_prime_nose"], eta)), rel=1e-12
    )
    assert out["delta_tau2_deg"] == pytest.approx(
        np.degrees(np.dot(out["phi_prime_tail"], eta)), rel=1e-12
    )
    fig = tmp_path / "modes_calibrated.png"
    assert out["figure"] == str(fig)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out["figure_distributions"] == str(tmp_path / "beam_calibrated.png")
    assert (tmp_path / "beam_calibrated.png").exists()


def test_modes_text_literature(tmp_path, capsys):
    rc = main(["modes", "--vehicle", "literature", "--out-dir", str(tmp_path)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "19.7437" in text and "54.4243" in text  # uniform beam: omega_2 = 2.7565 omega_1
    assert "figure:" in text and (tmp_path / "modes_literature.png").exists()
    assert not list(tmp_path.glob(".tmp-*"))  # atomic write leaves no temp file


def test_modes_no_figure(tmp_path, capsys):
    assert main(["modes", "--json", "--no-figure", "--out-dir", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["figure"] is None and out["vehicle"] == "calibrated"  # default vehicle
    assert not list(tmp_path.iterdir())


def test_modes_bad_vehicle_is_usage_error(capsys):
    # --vehicle takes calibrated | literature | a vehicle file (docs/vehicle.md)
    assert main(["modes", "--vehicle", "nonsense"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'nonsense' is not one of" in err[0]


def test_plot_functions(tmp_path):
    from jaxhsv.plotting.modes import plot_beam_distributions, plot_mode_shapes

    p = plot_mode_shapes(modes(literature_beam()), tmp_path / "sub" / "m.png", title="t")
    assert p.exists() and p.stat().st_size > 1000
    q = plot_beam_distributions(calibrated_beam(), tmp_path / "d.svg")
    assert q.read_text().lstrip().startswith("<?xml")
    with pytest.raises(ValueError, match="n_points"):
        plot_mode_shapes(modes(literature_beam()), tmp_path / "x.png", n_points=1)
