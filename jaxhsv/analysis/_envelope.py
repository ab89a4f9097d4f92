"""Linear models across a Mach x altitude envelope (docs/contract.md §10, §12).

``linearize_envelope`` trims the whole grid in one compiled call (``trim_envelope``: a scan over
the Mach rows, a vmap over the altitudes, continuation in Mach) and takes the linear model at
every converged point from the solver's own last evaluation (``TrimResult.A``, ``.B``: the
Jacobians at the returned point, so no second compile of the model). Poles, the modes
(``classify_modes``) and the SISO zeros delta_e -> V, gamma, h are then computed point by point
in NumPy/SciPy, as for a single ``linearize``. Unconverged points carry NaN in every linear
quantity and a reason (``TrimResult.message``); they are never mixed into the numbers.

``save_envelope`` / ``load_envelope``: one ``.npz`` (format ``jaxhsv-envelope``), a JSON header
with the fields' dtype, shape, unit and SHA-256, the failures and the provenance, written
atomically (temporary file in the target folder, fsync, rename), as the database files
(``jaxhsv.data.io``). ``save_envelope_mat``: the same arrays for MATLAB (``scipy.io.savemat``),
matrices first so that ``A(:,:,i,j)`` is the model at ``mach(i)``, ``altitude_ft(j)`` (a MATLAB
``ss`` model array from ``ss(A, B, C, D)``).
"""

from __future__ import annotations

import dataclasses
import io as _io
import json
import math
import os
import zipfile

import jax
import numpy as np

from .._contracts.validate import check_range
from ..dynamics._eom import INPUTS, state_names
from ..models.base import AbstractModel
from ..runtime._io import atomic_path
from ..units import RAD
from ._linear import OUTPUTS, StateSpace, _output_matrix, classify_modes, poles, transmission_zeros
from ._trim import _TRIM_MESSAGES, TrimBounds, TrimCode, TrimResult, trim_envelope


#: The SISO pairs whose transmission zeros are computed at every point.
ZERO_PAIRS = (("delta_e", "V"), ("delta_e", "gamma"), ("delta_e", "h"))

FORMAT = "jaxhsv-envelope"
FORMAT_VERSION = 1
HEADER_KEY = "__header__"

_TRIM_ARRAYS = tuple(f.name for f in dataclasses.fields(TrimResult) if f.name != "n_modes")

_UNITS = {
    "mach": "-",
    "altitude": "ft",
    "alpha": "rad",
    "delta_e": "rad",
    "phi": "-",
    "eta": "ft*slug^0.5",
    "V": "ft/s",
    "h": "ft",
    "converged": "bool",
    "A": "docs/contract.md §1 state units per s",
    "B": "state units per s per input unit",
    "C": "output units per state unit",
    "D": "-",
    "poles": "1/s",
    "result": "jaxhsv.analysis.TrimCode",
    "regime": "jaxhsv.Regime bit flags",
}


def _pair_key(pair):
    return f"{pair[0]}->{pair[1]}"


def _mode_names(n_modes):
    return ("short_period", "phugoid", "altitude") + tuple(
        f"flex{k}" for k in range(1, n_modes + 1)
    )


def _mode_size(name):
    return 1 if name == "altitude" else 2


@dataclasses.dataclass(frozen=True)
class LinearEnvelope:
    """Trims and linear models over a Mach x altitude grid (from ``linearize_envelope``).

    Grid arrays have leading shape (n_m, n_h); entry [i, j] is at ``machs[i]``,
    ``altitudes[j]``. Every linear quantity is NaN where the trim did not converge.

    Attributes:
        machs: Mach numbers (n_m,) [-].
        altitudes: geometric altitudes (n_h,) [ft].
        trim: the batched ``TrimResult`` (fields (n_m, n_h, ...)).
        A, B, C, D: linear model xdot = A dx + B du, y = C dx + D du, shapes (n_m, n_h, n, n),
            (n_m, n_h, n, 2), (n_m, n_h, 4, n), (n_m, n_h, 4, 2); states, inputs and outputs
            as ``StateSpace`` (outputs V [ft/s], h [ft], gamma [rad], alpha [rad]).
        poles: eigenvalues of A, complex (n_m, n_h, n) [1/s], sorted by real part (descending).
        zeros: ``{"delta_e->V": z, ...}`` for ``ZERO_PAIRS``; each complex (n_m, n_h, n),
            sorted by real part (descending), padded with NaN (the count varies by point).
        mode_eigenvalues: ``{mode: complex (n_m, n_h, k)}`` (k = 2, or 1 for 'altitude').
        mode_frequency, mode_damping: ``{mode: (n_m, n_h)}`` [rad/s], [-] (``Mode``).
        reasons: per point, '' where converged, else ``TrimResult.message()`` (tuple of tuples).
        states, inputs, outputs: names.
    """

    machs: np.ndarray
    altitudes: np.ndarray
    trim: TrimResult
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    poles: np.ndarray
    zeros: dict
    mode_eigenvalues: dict
    mode_frequency: dict
    mode_damping: dict
    reasons: tuple
    states: tuple
    inputs: tuple = INPUTS
    outputs: tuple = OUTPUTS

    @property
    def shape(self) -> tuple[int, int]:
        return (self.machs.size, self.altitudes.size)

    @property
    def converged(self) -> np.ndarray:
        """Boolean (n_m, n_h): the trim converged (``TrimCode.SUCCESS``)."""
        return np.asarray(self.trim.result) == int(TrimCode.SUCCESS)

    @property
    def n_converged(self) -> int:
        return int(np.count_nonzero(self.converged))

    @property
    def modes(self) -> tuple[str, ...]:
        return tuple(self.mode_eigenvalues)

    @property
    def short_period_pole(self) -> np.ndarray:
        """Largest real part of the short-period eigenvalues (n_m, n_h) [1/s]: the unstable
        short-period pole where it is > 0."""
        return np.max(self.mode_eigenvalues["short_period"].real, axis=-1)

    @property
    def phugoid_real(self) -> np.ndarray:
        """Largest real part of the phugoid eigenvalues (n_m, n_h) [1/s] (> 0: unstable)."""
        return np.max(self.mode_eigenvalues["phugoid"].real, axis=-1)

    def rightmost_zero(self, pair=("delta_e", "V")) -> np.ndarray:
        """Real part of the rightmost zero of ``pair`` (n_m, n_h) [1/s]: the right-half-plane
        (non-minimum-phase) zero where it is > 0; NaN where unconverged or no finite zero."""
        z = self.zeros[_pair_key(pair) if not isinstance(pair, str) else pair]
        re = np.where(np.isnan(z.real), -np.inf, z.real)
        out = np.max(re, axis=-1) if z.shape[-1] else np.full(self.shape, -np.inf)
        return np.where(np.isfinite(out), out, np.nan)

    def point(self, i: int, j: int) -> TrimResult:
        """The unbatched ``TrimResult`` at grid point (i, j)."""
        return _at(self.trim, i, j)

    def state_space(self, i: int, j: int) -> StateSpace:
        """The ``StateSpace`` at grid point (i, j) (ValueError where the trim did not converge)."""
        if not self.converged[i, j]:
            raise ValueError(f"grid point ({i}, {j}) did not converge: {self.reasons[i][j]}")
        p = self.point(i, j)
        nan = np.asarray(np.nan)
        return StateSpace(
            A=self.A[i, j],
            B=self.B[i, j],
            C=self.C[i, j],
            D=self.D[i, j],
            x0=np.asarray(p.x),
            u0=np.asarray(p.u),
            fd_max_rel_diff=nan,
            states=self.states,
            inputs=self.inputs,
            outputs=self.outputs,
        )

    def to_python_control(self) -> list:
        """The whole family as python-control models: a list of n_m lists of n_h entries, each
        a ``control.StateSpace`` or None where the trim did not converge."""
        from ._linear import to_python_control

        return [
            [
                to_python_control(self.state_space(i, j)) if self.converged[i, j] else None
                for j in range(self.shape[1])
            ]
            for i in range(self.shape[0])
        ]

    def failures(self) -> list[dict]:
        """``[{mach, altitude_ft, reason}]`` for every unconverged point (row-major order)."""
        return [
            {
                "mach": float(self.machs[i]),
                "altitude_ft": float(self.altitudes[j]),
                "reason": self.reasons[i][j],
            }
            for i in range(self.shape[0])
            for j in range(self.shape[1])
            if not self.converged[i, j]
        ]

    def point_dict(self, i: int, j: int) -> dict:
        """JSON-able summary of grid point (i, j) (CLI ``--json`` ``points`` entries)."""
        p = self.point(i, j)
        ok = bool(self.converged[i, j])

        def num(x):
            x = float(x)
            return x if np.isfinite(x) else None

        def cplx(z):
            return [[float(v.real), float(v.imag)] for v in z if not np.isnan(v)]

        d = {
            "mach": float(self.machs[i]),
            "altitude_ft": float(self.altitudes[j]),
            "converged": ok,
            "alpha_deg": float(p.alpha) * RAD,
            "delta_e_deg": float(p.delta_e) * RAD,
            "phi": float(p.phi),
            "eta": [float(e) for e in np.asarray(p.eta)],
            "velocity_fps": float(p.V),
            "result": int(p.result),
            "regime": int(p.regime),
            "residual_norm": num(p.residual_norm),
            "iterations": int(p.iterations),
            "reason": None if ok else self.reasons[i][j],
            "poles": cplx(self.poles[i, j]) if ok else [],
            "short_period_pole": num(self.short_period_pole[i, j]) if ok else None,
            "phugoid_real": num(self.phugoid_real[i, j]) if ok else None,
            "zeros": {k: cplx(z[i, j]) if ok else [] for k, z in self.zeros.items()},
            "modes": {
                m: {
                    "eigenvalues": cplx(self.mode_eigenvalues[m][i, j]),
                    "frequency_rad_s": num(self.mode_frequency[m][i, j]),
                    "damping": num(self.mode_damping[m][i, j]),
                }
                if ok
                else None
                for m in self.modes
            },
        }
        return d

    def summary(self) -> dict:
        """``{n_points, n_converged, failures, points}`` (the CLI's JSON without ``file``)."""
        return {
            "n_points": int(self.converged.size),
            "n_converged": self.n_converged,
            "failures": self.failures(),
            "points": [
                self.point_dict(i, j) for i in range(self.shape[0]) for j in range(self.shape[1])
            ],
        }

    # --- arrays for the files -------------------------------------------------------------
    def arrays(self) -> dict:
        """Every array of the envelope by field name (the ``.npz`` entries)."""
        out = {
            "mach": np.asarray(self.machs, float),
            "altitude": np.asarray(self.altitudes, float),
            "converged": self.converged,
            "A": self.A,
            "B": self.B,
            "C": self.C,
            "D": self.D,
            "poles": self.poles,
        }
        for name in _TRIM_ARRAYS:
            out[f"trim_{name}"] = np.asarray(getattr(self.trim, name))
        for i, o in ZERO_PAIRS:
            out[f"zeros_{i}_{o}"] = self.zeros[_pair_key((i, o))]
        for m in self.modes:
            out[f"mode_{m}_eigenvalues"] = self.mode_eigenvalues[m]
            out[f"mode_{m}_frequency"] = self.mode_frequency[m]
            out[f"mode_{m}_damping"] = self.mode_damping[m]
        return out


def _check_axis(name, values, lo, hi, lo_open, unit=""):
    a = np.atleast_1d(np.asarray(values, dtype=float))
    if a.ndim != 1 or a.size < 1:
        raise ValueError(f"{name} must be a non-empty 1-D sequence; got shape {np.shape(values)}")
    check_range(name, a, lo, hi, lo_open=lo_open, unit=unit)
    return a


def linearize_envelope(
    model: AbstractModel,
    mach,
    altitude,
    *,
    bounds: TrimBounds | None = None,
    max_steps: int = 100,
    solver=None,
    tol: float | None = None,
    retry: bool = True,
    dtype=None,
) -> LinearEnvelope:
    """Trim and linearise ``model`` over the grid ``mach`` x ``altitude``.

    Args:
        model: any ``AbstractModel`` (physics-based or a COM).
        mach: Mach numbers, shape (n_m,), each > 1.
        altitude: geometric altitudes [ft], shape (n_h,), within -16,404 ... 282,152 ft.
        bounds, max_steps, solver, tol, retry, dtype: as for ``trim_envelope`` (``dtype``
            float32 solves and linearises in float32; the poles and zeros are then computed
            from the float32 A, B in float64).

    Returns:
        ``LinearEnvelope``: the batched trims, A, B, C, D, poles, modes and the zeros
        delta_e -> V, gamma, h at every converged point (NaN elsewhere) and the reason of every
        failure.

    Raises:
        ValueError: an empty or non-1-D axis, Mach <= 1, altitude outside the atmosphere,
            non-finite values.

    References:
        docs/contract.md §10; docs/data.md §9.
    """
    ms = _check_axis("mach", mach, 1.0, None, True)
    hs = _check_axis("altitude", altitude, -16404.0, 282152.0, False, unit="ft")
    res = trim_envelope(
        model,
        ms,
        hs,
        bounds=bounds,
        max_steps=max_steps,
        solver=solver,
        tol=tol,
        retry=retry,
        dtype=dtype,
    )
    res = jax.tree_util.tree_map(np.asarray, res)
    return _analyse(model.n_modes, ms, hs, res)


#: Points per chunk of ``linearize_envelope_chunked`` by default (ours: small enough for a
#: resume to lose little, large enough that the vmapped trim keeps its vector width).
CHUNK_POINTS = 64


def default_chunk_altitudes(n_m: int, n_h: int) -> int:
    """Altitude columns per chunk by default: about ``CHUNK_POINTS`` points, at least one
    column, at most the whole grid (which is then one chunk, today's single call)."""
    return int(min(n_h, max(1, math.ceil(CHUNK_POINTS / max(n_m, 1)))))


def envelope_chunks(n_h: int, chunk_altitudes: int) -> list[tuple[int, int]]:
    """``[(first, stop), ...]``: the altitude columns of each chunk."""
    k = int(chunk_altitudes)
    return [(a, min(a + k, n_h)) for a in range(0, n_h, k)]


def _take_columns(env: LinearEnvelope, stop: int) -> LinearEnvelope:
    """The first ``stop`` altitude columns of ``env`` (drops a chunk's padding)."""
    col = lambda a: np.asarray(a)[:, :stop]
    return dataclasses.replace(
        env,
        altitudes=env.altitudes[:stop],
        trim=jax.tree_util.tree_map(col, env.trim),
        A=col(env.A),
        B=col(env.B),
        C=col(env.C),
        D=col(env.D),
        poles=col(env.poles),
        zeros={k: col(v) for k, v in env.zeros.items()},
        mode_eigenvalues={k: col(v) for k, v in env.mode_eigenvalues.items()},
        mode_frequency={k: col(v) for k, v in env.mode_frequency.items()},
        mode_damping={k: col(v) for k, v in env.mode_damping.items()},
        reasons=tuple(tuple(r[:stop]) for r in env.reasons),
    )


def concat_altitudes(parts) -> LinearEnvelope:
    """Join envelopes of the same Mach values side by side (altitude columns in order)."""
    first = parts[0]
    cat = lambda *a: np.concatenate([np.asarray(x) for x in a], axis=1)

    def dicts(name):
        return {k: cat(*(getattr(p, name)[k] for p in parts)) for k in getattr(first, name)}

    return dataclasses.replace(
        first,
        altitudes=np.concatenate([p.altitudes for p in parts]),
        trim=jax.tree_util.tree_map(cat, *(p.trim for p in parts)),
        **{k: cat(*(getattr(p, k) for p in parts)) for k in ("A", "B", "C", "D", "poles")},
        zeros=dicts("zeros"),
        mode_eigenvalues=dicts("mode_eigenvalues"),
        mode_frequency=dicts("mode_frequency"),
        mode_damping=dicts("mode_damping"),
        reasons=tuple(
            tuple(x for p in parts for x in p.reasons[i]) for i in range(first.machs.size)
        ),
    )


def linearize_envelope_chunked(
    model: AbstractModel,
    mach,
    altitude,
    *,
    partial_dir,
    resume: bool = False,
    chunk_altitudes: int | None = None,
    group=None,
    fingerprint_extra=None,
    **kwargs,
) -> LinearEnvelope | None:
    """``linearize_envelope`` in chunks of altitude columns, each written to ``partial_dir``
    as it finishes (resumable; shared between processes with ``group``).

    A chunk is every Mach value at ``chunk_altitudes`` consecutive altitudes, so the
    continuation in Mach of ``trim_envelope`` (each point warm-started from the same altitude
    one Mach row down) runs inside a chunk exactly as in the whole grid: every point gets the
    same solver path, and the assembled arrays equal one ``linearize_envelope`` call with the
    same converged points, failure reasons, iteration counts and result codes, and the floats
    equal to rounding, not bit for bit: XLA:CPU vectorises a batch of 1, 2 or 5 altitude
    columns differently (measured on Parker's COM, 6 x 5 grid with failing points, 1 and 2
    chunks: at most 4e-16 of each array's largest entry on A, B and the trims; tested to
    1e-12). A last-bit difference can swap the order of a complex-conjugate pair of zeros.
    A grid of at most ``CHUNK_POINTS`` points is one
    chunk by default, i.e. exactly one ``linearize_envelope`` call. For a given chunking the
    result does not depend on the number of processes (tested bit for bit). The last chunk is
    padded by repeating its last altitude (one compilation for all chunks) and trimmed after.

    Files: ``partial_dir/manifest.json`` (the fingerprint of model, grid, chunking and
    options) and ``chunk_NNNNNN.npz`` (``save_envelope`` files of the chunk's columns, their
    SHA-256 checked on resume and assembly). With ``resume`` valid chunks are kept, whichever
    process wrote them, and a different model/grid/chunking is refused; without it the folder
    is cleared. The caller writes the result and removes the folder.

    Args:
        model, mach, altitude, **kwargs: as for ``linearize_envelope``.
        partial_dir: the chunk folder (``OUT.partial``; on a file system every process sees).
        resume: keep valid chunks of an interrupted run.
        chunk_altitudes: altitude columns per chunk (default ``default_chunk_altitudes``).
        group: a ``jaxhsv.runtime.ProcessGroup`` (default: this process alone); process
            I computes chunks k with k % N == I.
        fingerprint_extra: JSON-able options to include in the fingerprint (CLI options).

    Returns:
        The assembled ``LinearEnvelope`` on process 0; None on the others.

    Raises:
        ValueError: bad grid, ``chunk_altitudes`` < 1, or ``resume`` against another job.
        jaxhsv.runtime.DistributedError: another process failed, died or hung.
    """
    from ..data import io as dio
    from ..runtime import ChunkJob

    ms = _check_axis("mach", mach, 1.0, None, True)
    hs = _check_axis("altitude", altitude, -16404.0, 282152.0, False, unit="ft")
    k = default_chunk_altitudes(ms.size, hs.size) if chunk_altitudes is None else chunk_altitudes
    if int(k) < 1:
        raise ValueError(f"chunk_altitudes={chunk_altitudes} must be >= 1")
    k = int(min(int(k), hs.size))
    chunks = envelope_chunks(hs.size, k)
    opts = {n: repr(v) for n, v in sorted(kwargs.items())}  # bounds, solver, tol, dtype, ...
    fp = dio.fingerprint(
        {
            **dio.model_provenance(model),
            "machs": ms.tolist(),
            "altitudes": hs.tolist(),
            "chunk_altitudes": k,
            "options": opts,
            "extra": fingerprint_extra or {},
        }
    )
    manifest = {
        "format": FORMAT + "-partial",
        "fingerprint": fp,
        "grid": [ms.size, hs.size],
        "chunk_altitudes": k,
        "n_chunks": len(chunks),
    }
    pdir = os.fspath(partial_dir)
    job = ChunkJob(pdir, manifest, len(chunks), resume=resume, group=group, command="envelope",
                   check_resume=lambda old, new: _check_envelope_resume(old, new, pdir))
    job.plan()

    def valid(i):
        a, b = chunks[i]
        try:
            hdr = read_envelope_header(job.chunk_path(i))
            if hdr.get("provenance", {}).get("fingerprint") != fp or hdr["grid"] != [
                ms.size,
                b - a,
            ]:
                return None
            return load_envelope(job.chunk_path(i))
        except (OSError, ValueError, KeyError):
            return None  # missing, truncated or corrupted: recompute

    count = {"computed": 0}

    def compute(i):
        a, b = chunks[i]
        cols = hs[a:b]
        if cols.size < k:  # pad: one compiled shape for every chunk
            cols = np.concatenate([cols, np.full(k - cols.size, cols[-1])])
        env = _take_columns(linearize_envelope(model, ms, cols, **kwargs), b - a)
        save_envelope(
            job.chunk_path(i), env, {"fingerprint": fp, "chunk": i, "columns": [a, b]},
            created="",
        )
        count["computed"] += 1

    job.run(compute, reuse=lambda i: valid(i) is not None, stats=lambda: dict(count))
    if job.gather() is None:
        return None
    return dataclasses.replace(concat_altitudes(job.collect(valid)), machs=ms, altitudes=hs)


def _check_envelope_resume(old, new, where):
    for key, what in (
        ("grid", "grid"),
        ("chunk_altitudes", "chunking (--chunk-altitudes)"),
        ("fingerprint", "model, grid values or options"),
    ):
        if old.get(key) != new.get(key):
            raise ValueError(
                f"refusing to resume from {where}: the {what} differ from the "
                f"interrupted run; rerun without --resume to start over"
            )


def _at(tree, i, j):
    """Grid point (i, j) of a batched pytree."""
    return jax.tree_util.tree_map(lambda a: a[i, j], tree)


def _analyse(n_modes, ms, hs, res: TrimResult) -> LinearEnvelope:
    n_m, n_h = ms.size, hs.size
    n = 5 + 2 * n_modes
    names = state_names(n_modes)
    ok = np.asarray(res.result) == int(TrimCode.SUCCESS)
    nan_c = complex(np.nan, np.nan)
    A = np.where(ok[..., None, None], np.asarray(res.A, float), np.nan)
    B = np.where(ok[..., None, None], np.asarray(res.B, float), np.nan)
    C = np.where(ok[..., None, None], _output_matrix(n)[None, None], np.nan)
    D = np.where(ok[..., None, None], np.zeros((len(OUTPUTS), 2))[None, None], np.nan)
    P = np.full((n_m, n_h, n), nan_c)
    Z = {_pair_key(p): np.full((n_m, n_h, n), nan_c) for p in ZERO_PAIRS}
    mnames = _mode_names(n_modes)
    Me = {m: np.full((n_m, n_h, _mode_size(m)), nan_c) for m in mnames}
    Mf = {m: np.full((n_m, n_h), np.nan) for m in mnames}
    Md = {m: np.full((n_m, n_h), np.nan) for m in mnames}
    reasons = [["" for _ in range(n_h)] for _ in range(n_m)]
    for i in range(n_m):
        for j in range(n_h):
            if not ok[i, j]:
                reasons[i][j] = _at(res, i, j).message()
                continue
            ss = StateSpace(
                A=A[i, j],
                B=B[i, j],
                C=C[i, j],
                D=D[i, j],
                x0=res.x[i, j],
                u0=res.u[i, j],
                fd_max_rel_diff=np.asarray(np.nan),
                states=names,
            )
            P[i, j] = poles(ss)
            for p in ZERO_PAIRS:
                z = transmission_zeros(ss, *p)
                Z[_pair_key(p)][i, j, : z.size] = z
            for mode in classify_modes(ss):
                Me[mode.name][i, j, : len(mode.eigenvalues)] = mode.eigenvalues
                Mf[mode.name][i, j] = mode.frequency
                Md[mode.name][i, j] = mode.damping
    return LinearEnvelope(
        machs=ms,
        altitudes=hs,
        trim=res,
        A=A,
        B=B,
        C=C,
        D=D,
        poles=P,
        zeros=Z,
        mode_eigenvalues=Me,
        mode_frequency=Mf,
        mode_damping=Md,
        reasons=tuple(tuple(r) for r in reasons),
        states=names,
    )


# --- files ------------------------------------------------------------------------------------


def _unit(name):
    base = name[5:] if name.startswith("trim_") else name
    if name.startswith("zeros_") or name.endswith("_eigenvalues"):
        return "1/s"
    if name.endswith("_frequency"):
        return "rad/s"
    if name.endswith("_damping"):
        return "-"
    return _UNITS.get(base, "")


def envelope_provenance(model, machs, altitudes, options=None, extra=None) -> dict:
    """Provenance block of an envelope file (docs/contract.md §12): versions, the model's
    parameters and options, the grid and the trim options."""
    from ..data import io as dio

    prov = {
        **dio.model_provenance(model),
        "machs": [float(m) for m in np.atleast_1d(machs)],
        "altitudes_ft": [float(h) for h in np.atleast_1d(altitudes)],
        "options": options or {},
        "dtype": np.dtype(jax.numpy.result_type(float)).name,
    }
    if extra:
        prov["extra"] = extra
    return prov


def save_envelope(path, env: LinearEnvelope, provenance: dict | None = None, created=None) -> str:
    """Write ``env`` to one ``.npz`` atomically (module docstring); returns the path.

    Each entry is a standard ``.npy`` (``np.load`` reads the file without jaxhsv);
    ``__header__`` is UTF-8 JSON: format, grid shape, fields (dtype, shape, unit, SHA-256),
    states/inputs/outputs, zero pairs, modes, failures, provenance and creation time.
    """
    from ..data import io as dio

    arrays = env.arrays()
    fields = {}
    for k, a in arrays.items():
        a = np.ascontiguousarray(a)
        arrays[k] = a
        fields[k] = {
            "dtype": np.lib.format.dtype_to_descr(a.dtype),
            "shape": list(a.shape),
            "sha256": dio.sha256_array(a),
            "unit": _unit(k),
        }
    header = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "grid": list(env.shape),
        "n_points": int(env.converged.size),
        "n_converged": env.n_converged,
        "n_modes": int(env.trim.n_modes),
        "states": list(env.states),
        "inputs": list(env.inputs),
        "outputs": list(env.outputs),
        "zero_pairs": [list(p) for p in ZERO_PAIRS],
        "modes": list(env.modes),
        "failures": env.failures(),
        "fields": fields,
        "provenance": provenance or {},
        "created": created if created is not None else dio.utc_now(),
    }
    path = os.fspath(path)
    with (
        atomic_path(path, ".npz") as tmp,
        zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf,
    ):
        for k, a in arrays.items():
            with zf.open(k + ".npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, a, allow_pickle=False)
        raw = json.dumps(header, indent=1, sort_keys=True).encode()
        buf = _io.BytesIO()
        np.lib.format.write_array(buf, np.frombuffer(raw, np.uint8), allow_pickle=False)
        zf.writestr(HEADER_KEY + ".npy", buf.getvalue())
    return path


def read_envelope_header(path) -> dict:
    """The JSON header of an envelope file (ValueError if it is not one; FileNotFoundError)."""
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            header = json.loads(bytes(z[HEADER_KEY]).decode()) if HEADER_KEY in z.files else None
    except FileNotFoundError:
        raise
    except Exception as exc:  # not a zip (np.load: ValueError), BadZipFile, EOFError, OSError
        raise ValueError(
            f"{path}: cannot read the envelope header ({type(exc).__name__}: "
            f"{exc}); the file is truncated, corrupted or not an envelope"
        ) from exc
    if not isinstance(header, dict):
        raise ValueError(f"{path}: not a jaxhsv envelope file (no {HEADER_KEY} entry)")
    if header.get("format") != FORMAT:
        raise ValueError(f"{path}: not a jaxhsv envelope file (format={header.get('format')!r})")
    if int(header.get("format_version", 0)) != FORMAT_VERSION:
        raise ValueError(f"{path}: unsupported format_version={header.get('format_version')}")
    return header


def load_envelope(path) -> LinearEnvelope:
    """Read a file of ``save_envelope`` back, checking every field's SHA-256 and shape.

    Raises:
        ValueError: not an envelope file, truncated/corrupted (the message names the field).
        FileNotFoundError: no such file.
    """
    from ..data import io as dio

    header = read_envelope_header(path)
    arrs = {}
    with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
        for k, meta in header["fields"].items():
            if k not in z.files:
                raise ValueError(f"{path}: field {k!r} is missing (file truncated?)")
            try:
                a = z[k]
            except Exception as exc:  # zipfile.BadZipFile (CRC), EOFError, ...
                raise ValueError(
                    f"{path}: field {k!r} cannot be read ({type(exc).__name__}: "
                    f"{exc}); the file is truncated or corrupted"
                ) from exc
            if list(a.shape) != meta["shape"] or dio.sha256_array(a) != meta["sha256"]:
                raise ValueError(
                    f"{path}: field {k!r} fails its shape/SHA-256 check: the file is corrupted"
                )
            arrs[k] = a
    n_modes = int(header["n_modes"])
    res = TrimResult(**{n: arrs[f"trim_{n}"] for n in _TRIM_ARRAYS}, n_modes=n_modes)
    ms, hs = arrs["mach"], arrs["altitude"]
    reasons = [["" for _ in range(hs.size)] for _ in range(ms.size)]
    ok = arrs["converged"]
    for i in range(ms.size):
        for j in range(hs.size):
            if not ok[i, j]:
                reasons[i][j] = _at(res, i, j).message()
    modes = header["modes"]
    return LinearEnvelope(
        machs=ms,
        altitudes=hs,
        trim=res,
        A=arrs["A"],
        B=arrs["B"],
        C=arrs["C"],
        D=arrs["D"],
        poles=arrs["poles"],
        zeros={_pair_key(p): arrs[f"zeros_{p[0]}_{p[1]}"] for p in header["zero_pairs"]},
        mode_eigenvalues={m: arrs[f"mode_{m}_eigenvalues"] for m in modes},
        mode_frequency={m: arrs[f"mode_{m}_frequency"] for m in modes},
        mode_damping={m: arrs[f"mode_{m}_damping"] for m in modes},
        reasons=tuple(tuple(r) for r in reasons),
        states=tuple(header["states"]),
        inputs=tuple(header["inputs"]),
        outputs=tuple(header["outputs"]),
    )


def save_envelope_mat(path, env: LinearEnvelope, provenance: dict | None = None) -> str:
    """Write the envelope as a MATLAB ``.mat`` file (``scipy.io.savemat``), atomically.

    Variables: ``mach`` (1 x n_m), ``altitude_ft`` (1 x n_h); ``A`` (n x n x n_m x n_h), ``B``,
    ``C``, ``D`` likewise, matrix axes first, so ``sys = ss(A, B, C, D)`` is a MATLAB model
    array and ``A(:,:,i,j)`` the model at ``mach(i)``, ``altitude_ft(j)`` (NaN where the trim
    did not converge); ``converged``, ``alpha_rad``, ``delta_e_rad``, ``phi``, ``result``
    (n_m x n_h); ``eta`` (n_m x n_h x n_modes); ``poles`` and ``zeros_delta_e_V`` etc.
    (n_m x n_h x n, complex, NaN-padded); ``state_names``, ``input_names``, ``output_names``
    (cell arrays); ``header_json`` (the provenance and failures as JSON text). Units as the
    ``.npz`` file (docs/contract.md §1: ft, s, rad).
    """
    import scipy.io

    def cell(names):
        c = np.empty((len(names),), dtype=object)
        c[:] = list(names)
        return c

    mats = {k: np.moveaxis(getattr(env, k), (2, 3), (0, 1)) for k in ("A", "B", "C", "D")}
    t = env.trim
    data = {
        "mach": env.machs,
        "altitude_ft": env.altitudes,
        **mats,
        "converged": env.converged,
        "alpha_rad": np.asarray(t.alpha),
        "delta_e_rad": np.asarray(t.delta_e),
        "phi": np.asarray(t.phi),
        "eta": np.asarray(t.eta),
        "result": np.asarray(t.result),
        "velocity_fps": np.asarray(t.V),
        "poles": env.poles,
        **{f"zeros_{i}_{o}": env.zeros[_pair_key((i, o))] for i, o in ZERO_PAIRS},
        "short_period_pole": env.short_period_pole,
        "phugoid_real": env.phugoid_real,
        "state_names": cell(env.states),
        "input_names": cell(env.inputs),
        "output_names": cell(env.outputs),
        "header_json": json.dumps(
            {"format": FORMAT + "-mat", "failures": env.failures(), "provenance": provenance or {}},
            sort_keys=True,
        ),
    }
    path = os.fspath(path)
    with atomic_path(path, ".mat") as tmp, open(tmp, "wb") as f:
        scipy.io.savemat(f, data, do_compression=True, oned_as="row")
    return path


def failure_reason_code(env: LinearEnvelope, i: int, j: int) -> str:
    """Short reason of an unconverged point: the ``TrimCode`` name and its meaning."""
    code = TrimCode(int(np.asarray(env.trim.result)[i, j]))
    return f"{code.name}: {_TRIM_MESSAGES[code]}"
