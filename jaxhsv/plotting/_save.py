"""Atomic figure saving and headless-safe pyplot import shared by every plot module."""

import os
import pathlib
import tempfile

from .._io import make_readable


def save_atomic(fig, path, dpi=130):
    """Save ``fig`` to ``path`` via a temporary file in the same folder, then rename."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix or ".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        make_readable(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def pyplot():
    import matplotlib

    # Headless unless the user chose a backend or has a display (keeps notebooks' inline one).
    if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
