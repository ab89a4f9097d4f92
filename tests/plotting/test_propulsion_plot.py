"""Station plot of the scramjet (jaxhsv.plotting.engine)."""

import math
import os

import jax
import numpy as np
import pytest

from jaxhsv.plotting.engine import plot_engine_stations
from jaxhsv.propulsion import LITERATURE_ENGINE, scramjet_engine


def _result():
    return scramjet_engine(8.0, 46.35, 400.42, 6.78 * math.pi / 180, 0.5, **LITERATURE_ENGINE)


def test_plot_engine_stations_writes_png_atomically(tmp_path):
    out = tmp_path / "sub" / "engine.png"
    got = plot_engine_stations(_result(), out, title="Mach 8, 85 kft")
    assert got == str(out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert os.listdir(out.parent) == ["engine.png"]  # no temporary file left behind


def test_plot_engine_stations_rejects_batched_result(tmp_path):
    r = _result()
    batched = jax.tree_util.tree_map(lambda a: np.stack([a, a]), r)
    with pytest.raises(ValueError, match="single-point"):
        plot_engine_stations(batched, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
