"""Figures 7 and 8 (fit surface over model points): files written, data used are the model's."""

import numpy as np
from _toy import ToyModel

from jaxhsv.models.com import CurveFitModel, paper_coefficients
from jaxhsv.plotting import fits


def test_figures_written(tmp_path):
    cs = paper_coefficients()
    com = CurveFitModel(
        cs, atmosphere=lambda h: (ToyModel().density(h), ToyModel().speed_of_sound(h))
    )
    paths = fits.plot_fits(ToyModel(), cs, tmp_path, com=com)
    assert [p.name for p in paths] == ["fig7_lift_fit.png", "fig8_moment_fit.png"]
    for p in paths:
        assert p.exists() and p.stat().st_size > 10_000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the grid helper returns the model's own numbers at the plotted points
    A, M, L = fits._grid(
        ToyModel(), {"alpha": fits.ALPHA_RANGE, "Ma": (7.0, 9.0)}, (3, 2), None, "L"
    )
    assert A.shape == (3, 2) and np.allclose(np.unique(M), [7.0, 9.0])
    assert np.all(np.diff(L[:, 0]) > 0)  # lift grows with alpha (C_L^alpha > 0 planted)
