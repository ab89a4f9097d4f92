"""Atomic figure saving and headless-safe pyplot import shared by every plot module."""

import os
import pathlib

from ..runtime._io import atomic_path


def save_atomic(fig, path, dpi=130):
    """Save ``fig`` to ``path`` via a temporary file in the same folder, then rename."""
    path = pathlib.Path(path)
    with atomic_path(path, path.suffix or ".png") as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    return path


def pyplot():
    import matplotlib

    # Headless unless the user chose a backend or has a display (keeps notebooks' inline one).
    if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
