"""Station plot of the quasi-1-D scramjet (jaxhsv.propulsion). matplotlib is imported lazily."""

import os
import tempfile

import numpy as np

from ..runtime._io import make_readable


def plot_engine_stations(result, path, *, title=None):
    """Plot Mach number, pressures and temperatures at the engine stations and save atomically.

    Four panels over the stations inf, 1, 2, 3, 4, e (``jaxhsv.propulsion.STATION_NAMES``):
    Mach number; static and total pressure relative to the freestream static pressure (log
    scale); static and total temperature [degR]; stream-tube height [ft]. Captured height,
    mass flow, thrust and the regime are written in the title line.

    Args:
        result: a single-point :class:`jaxhsv.propulsion.EngineResult` (no batch axis; index a
            batched result first, e.g. ``jax.tree_util.tree_map(lambda a: a[i], res)``).
        path: output file; the format follows the extension (``.png``, ``.pdf``, ``.svg``...).
            Written to a temporary file in the same folder and renamed, so a reader never sees
            a half-written figure.
        title: optional first title line.

    Returns:
        The path written (str).

    Raises:
        ValueError: if ``result`` has a batch axis.
    """
    import matplotlib.pyplot as plt

    from .._contracts.results import names
    from ..propulsion import STATION_NAMES

    st = result.stations
    M = np.asarray(st.M)
    if M.shape != (len(STATION_NAMES),):
        raise ValueError(
            f"plot_engine_stations needs a single-point result; got stations of shape {M.shape}"
        )
    x = np.arange(len(STATION_NAMES))
    p_inf = float(np.asarray(st.p)[0])

    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.5), sharex=True)
    ax = axes[0, 0]
    ax.plot(x, M, "o-")
    ax.set_ylabel("Mach number [-]")
    ax = axes[0, 1]
    ax.semilogy(x, np.asarray(st.p) / p_inf, "o-", label="p / p_inf")
    ax.semilogy(x, np.asarray(st.p0) / p_inf, "s--", label="p0 / p_inf")
    ax.set_ylabel("pressure ratio [-]")
    ax.legend()
    ax = axes[1, 0]
    ax.plot(x, np.asarray(st.T), "o-", label="T")
    ax.plot(x, np.asarray(st.T0), "s--", label="T0")
    ax.set_ylabel("temperature [degR]")
    ax.legend()
    ax = axes[1, 1]
    ax.plot(x, np.asarray(st.A), "o-")
    ax.set_ylabel("stream-tube height [ft]")
    for a in axes.ravel():
        a.grid(True, alpha=0.3)
    for a in axes[1]:
        a.set_xticks(x)
        a.set_xticklabels(STATION_NAMES)
        a.set_xlabel("station")
    line = (
        f"h_capture = {float(result.capture_height):.3f} ft, "
        f"mdot = {float(result.mdot):.3f} slug/(s ft), "
        f"thrust = {float(result.thrust):.1f} lbf/ft, regime: {', '.join(names(result.regime))}"
    )
    fig.suptitle(line if title is None else f"{title}\n{line}", fontsize=9)
    fig.tight_layout()

    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    ext = os.path.splitext(path)[1].lstrip(".") or "png"
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix="." + ext)
    os.close(fd)
    try:
        fig.savefig(tmp, format=ext, dpi=120)
        make_readable(tmp)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
