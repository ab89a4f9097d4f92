"""Bulk aerodynamic database generation: jit + vmap in fixed-size chunks, sharded over devices.

``generate(model, design, n)`` evaluates ``model.forces`` at the design points and returns a
``Database`` in memory; ``generate_to_file(..., out=PATH)`` writes each chunk to disk as it is
computed (memory flat in the number of samples), can ``resume`` after an interruption, and
assembles the final file, identical (array for array, header apart from ``created``) to an
uninterrupted run.

Chunks: every chunk has the same size (the last is padded by repeating its last point and
trimmed after), so there is exactly one compilation. Each chunk is split across this process's
devices (``jax.local_devices()``) with a ``NamedSharding`` over a 1-D mesh (the compiled size
is the chunk size rounded up so that every device's shard is a multiple of 8 samples, padded the
same way; chunk boundaries and files do not depend on the device count, so a run can be resumed
on a machine with other devices), so several GPUs of one host are used without code changes.
Per-sample computations are independent, so the result does not depend on the number of devices
(tested bit for bit with 4 forced host devices, including a chunk size that is not a multiple of
the device count).

Several processes or hosts (``group=``, ``jaxhsv.runtime``): process I of N computes the
chunks k with k % N == I on its local devices and writes them to the shared ``OUT.partial``;
process 0 assembles the one file when every process has finished. The chunks, and so the file,
are the same whatever the number of processes (tested).

Per-sample outputs: the inputs (``V, Ma, h, alpha, Q, delta_e, phi, eta1..3, eta_dot1..3``),
``L, D, T, M, N1..N{n_modes}``, ``qbar``, ``regime`` and the coefficients
``C_L = L/(qbar S)``, ``C_D``, ``C_T`` likewise, ``C_M = (M - z_T T)/(qbar S c_ref)``,
``C_Ni = N_i/(qbar S)`` (paper eq. 29 inverted; docs/contract.md §9).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import time
from collections.abc import Callable

import numpy as np

from . import io as dio
from .design import Design


INPUT_FIELDS = (
    "V",
    "Ma",
    "h",
    "alpha",
    "Q",
    "delta_e",
    "phi",
    "eta1",
    "eta2",
    "eta3",
    "eta_dot1",
    "eta_dot2",
    "eta_dot3",
)
_DESIGN_VARS = tuple(k for k in INPUT_FIELDS if k not in ("V", "Ma")) + ("speed",)

_LANES = 8  # pad per-device shards to a multiple of this (ours; see _Runner)
#: Smallest compiled chunk (ours): shorter chunks are padded up to it, so the small calls of one
#: program (the report's database, its fit-figure grids, tests) share one compiled chunk
#: program per model structure instead of compiling one per length (an FPM chunk program takes
#: seconds to compile, far longer than 2,048 points take to run).
MIN_CHUNK = 2048

#: Compiled chunk programs of this process, by everything that shapes them (see _Runner).
_PROGRAMS: dict = {}

# [parker] defaults, docs/contract.md §9, used when the model provides no reference quantities.
DEFAULT_S = 17.0  # ft^2/ft
DEFAULT_C_REF = 17.0  # ft
DEFAULT_Z_T = 8.36  # ft


def reference_quantities(model, S=None, c_ref=None, z_T=None) -> tuple[float, float, float]:
    """(S [ft^2/ft], c_ref [ft], z_T [ft]) for the coefficients of ``model``.

    Order of precedence: the arguments; attributes ``S``/``c_ref``/``z_T`` of the model (a
    ``CurveFitModel``); ``model.vehicle.S_ref``/``c_ref``/``z_T`` (the physics-based model);
    Parker's values 17, 17, 8.36 [parker].
    """

    def pick(given, names, default):
        if given is not None:
            return float(given)
        veh = getattr(model, "vehicle", None)
        for obj, attr in [(model, n) for n in names] + [(veh, n) for n in names]:
            if obj is not None:
                v = getattr(obj, attr, None)
                if v is not None and np.size(v) == 1:
                    try:
                        return float(np.asarray(v))
                    except (TypeError, ValueError):
                        pass
        return default

    S = pick(S, ("S", "S_ref"), DEFAULT_S)
    c = pick(c_ref, ("c_ref", "c_bar", "c"), DEFAULT_C_REF)
    zT = pick(z_T, ("z_T",), DEFAULT_Z_T)
    if not (S > 0 and c > 0 and math.isfinite(zT)):
        raise ValueError(f"reference quantities S={S}, c_ref={c} must be > 0 and z_T={zT} finite")
    return S, c, zT


def _density(model, h, F):
    """Freestream density from the model: ``model.density(h)``, else a ``rho`` field of the
    forces' breakdown, else US76 (the atmosphere of docs/contract.md §2)."""
    if hasattr(model, "density"):
        return model.density(h)
    rho = getattr(F.breakdown, "rho", None)
    if rho is not None:
        return rho
    from ..atmosphere import us76

    return us76(h).rho


def _point_outputs(model, p, speed_var, S, c, zT):
    import jax.numpy as jnp

    h = p["h"]
    a = model.speed_of_sound(h)
    if speed_var == "Ma":
        V = p["speed"] * a
        Ma = p["speed"]
    else:
        V = p["speed"]
        Ma = V / a
    nm = int(model.n_modes)
    eta_all = jnp.stack([p["eta1"], p["eta2"], p["eta3"]])
    etad_all = jnp.stack([p["eta_dot1"], p["eta_dot2"], p["eta_dot3"]])
    if nm <= 3:
        eta, eta_dot = eta_all[:nm], etad_all[:nm]
    else:
        pad = jnp.zeros((nm - 3,), eta_all.dtype)
        eta, eta_dot = jnp.concatenate([eta_all, pad]), jnp.concatenate([etad_all, pad])
    F = model.forces(V, h, p["alpha"], p["Q"], eta, eta_dot, p["delta_e"], p["phi"])
    dt = V.dtype
    rho = jnp.asarray(_density(model, h, F), dt)
    qbar = 0.5 * rho * V**2
    qS = qbar * S
    out = {k: p[k] for k in _DESIGN_VARS if k != "speed"}
    out["V"] = V
    out["Ma"] = jnp.asarray(Ma, dt)
    L, D, T, M = (jnp.asarray(x, dt) for x in (F.L, F.D, F.T, F.M))
    out.update(L=L, D=D, T=T, M=M, qbar=qbar, regime=jnp.asarray(F.regime, jnp.int32))
    N = jnp.asarray(F.N, dt).reshape(-1)
    for i in range(min(nm, 3)):
        out[f"N{i + 1}"] = N[i]
    out["C_L"] = L / qS
    out["C_D"] = D / qS
    out["C_T"] = T / qS
    out["C_M"] = (M - zT * T) / (qS * c)
    for i in range(min(nm, 3)):
        out[f"C_N{i + 1}"] = N[i] / qS
    return out


def output_fields(model) -> tuple:
    """Names of the per-sample fields ``generate`` writes for ``model`` (in file order)."""
    nm = min(int(model.n_modes), 3)
    return (
        INPUT_FIELDS
        + ("L", "D", "T", "M")
        + tuple(f"N{i + 1}" for i in range(nm))
        + ("qbar", "regime", "C_L", "C_D", "C_T", "C_M")
        + tuple(f"C_N{i + 1}" for i in range(nm))
    )


class _Progress:
    """A hand-written progress bar on stderr: percent, count, rate and ETA."""

    def __init__(self, total, quiet=False, stream=None, label="samples"):
        self.total = int(total)
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.label = label
        self.t0 = time.perf_counter()
        self.done = 0
        self.computed = 0
        self._last = 0.0

    def update(self, done, computed_delta=0, force=False):
        self.done = int(done)
        self.computed += int(computed_delta)
        if self.quiet:
            return
        now = time.perf_counter()
        if not force and now - self._last < 0.25 and self.done < self.total:
            return
        self._last = now
        el = max(now - self.t0, 1e-9)
        rate = self.computed / el
        left = self.total - self.done
        eta = left / rate if rate > 0 else float("nan")
        frac = self.done / self.total if self.total else 1.0
        width = 28
        bar = "#" * int(round(width * frac)) + "." * (width - int(round(width * frac)))
        self.stream.write(
            f"\r[{bar}] {100 * frac:5.1f}% {self.done}/{self.total} {self.label} "
            f"{_si(rate)}/s ETA {_hms(eta)}  "
        )
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _si(x):
    if not math.isfinite(x):
        return "-"
    for unit, div in (("M", 1e6), ("k", 1e3)):
        if x >= div:
            return f"{x / div:.1f}{unit}"
    return f"{x:.1f}"


def _hms(s):
    if not math.isfinite(s):
        return "--:--"
    s = int(round(s))
    h, r = divmod(s, 3600)
    m, s = divmod(r, 60)
    return f"{h:d}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


@dataclasses.dataclass
class GenerationReport:
    """What a generation run did.

    Attributes:
        path: final file (None for in-memory runs).
        n_samples: number of samples.
        n_invalid: samples with an invalidating regime flag or non-finite output.
        chunks_total, chunks_computed, chunks_skipped: chunk bookkeeping (skipped = resumed).
        compile_s: lowering + compilation time [s]; run_s: evaluation + writing time [s].
        samples_per_s: computed samples / run_s.
        n_devices: devices the chunks were sharded over.
    """

    path: str | None
    n_samples: int
    n_invalid: int
    chunks_total: int
    chunks_computed: int
    chunks_skipped: int
    compile_s: float
    run_s: float
    samples_per_s: float
    n_devices: int


def _dtype(dtype):
    import jax
    import jax.numpy as jnp

    if dtype is None:
        return np.float64 if jax.config.jax_enable_x64 else np.float32
    dt = np.dtype(dtype)
    if dt not in (np.float32, np.float64):
        raise ValueError(f"dtype={dtype} must be float32 or float64")
    if dt == np.float64 and not jax.config.jax_enable_x64:
        raise ValueError("dtype=float64 needs JAX_ENABLE_X64=1 set before importing jax")
    del jnp
    return dt


class _Runner:
    """Compiled, sharded chunk evaluator (one compilation for all chunks)."""

    def __init__(self, model, design: Design, chunk_size, dtype, S, c, zT):
        import equinox as eqx
        import jax
        from jax.sharding import Mesh, NamedSharding, PartitionSpec as P

        # Local devices only: under jax.distributed, jax.devices() also lists the other
        # processes' devices, which this process cannot address.
        self.devices = jax.local_devices()
        nd = len(self.devices)
        # Each device's shard is padded to a multiple of _LANES: XLA:CPU evaluates a remainder
        # that does not fill a SIMD vector with scalar code whose last-ulp rounding can differ
        # (measured: 50 samples on 1 vs 4 devices differed by 1 ulp in 3 of 200 values; with
        # shards that are multiples of 8 the results are bit-identical).
        per = _LANES * math.ceil(max(int(chunk_size), MIN_CHUNK) / (nd * _LANES))
        self.chunk = int(per * nd)
        self.dtype = dtype
        self.speed_var = design.speed_variable
        mesh = Mesh(np.asarray(self.devices), ("samples",))
        self.batch = NamedSharding(mesh, P("samples"))
        self.repl = NamedSharding(mesh, P())
        params, static = eqx.partition(model, eqx.is_array)
        self.params = jax.device_put(params, self.repl)
        speed_var = self.speed_var

        def chunk_fn(params, pts):
            m = eqx.combine(params, static)
            return jax.vmap(lambda p: _point_outputs(m, p, speed_var, S, c, zT))(pts)

        from .._compile.xla import jit_kwargs

        self._jit = jax.jit(
            chunk_fn, in_shardings=(self.repl, self.batch), out_shardings=self.batch,
            **jit_kwargs("bulk"),
        )
        leaves, tree = jax.tree_util.tree_flatten(params)
        try:
            self._key = (static, tree, tuple((a.shape, str(a.dtype)) for a in leaves),
                         speed_var, float(S), float(c), float(zT), self.chunk, str(dtype),
                         tuple(d.id for d in self.devices))
            hash(self._key)
        except TypeError:  # a static part that does not hash: compile for this runner only
            self._key = None
        self._compiled = _PROGRAMS.get(self._key) if self._key is not None else None
        self.compile_s = 0.0

    def _design_arrays(self, pts: dict, m: int):
        speed = pts["Ma"] if self.speed_var == "Ma" else pts["V"]
        arrs = {k: pts[k] for k in _DESIGN_VARS if k != "speed"}
        arrs["speed"] = speed
        out = {}
        for k, a in arrs.items():
            a = np.asarray(a, dtype=self.dtype)
            if m < self.chunk:  # pad by repeating the last point (trimmed after)
                a = np.concatenate([a, np.full(self.chunk - m, a[-1], dtype=self.dtype)])
            out[k] = a
        return out

    def __call__(self, pts: dict) -> dict:
        import jax

        m = len(next(iter(pts.values())))
        x = jax.device_put(self._design_arrays(pts, m), self.batch)
        if self._compiled is None:
            t0 = time.perf_counter()
            self._compiled = self._jit.lower(self.params, x).compile()
            self.compile_s = time.perf_counter() - t0
            if self._key is not None:
                _PROGRAMS[self._key] = self._compiled
        out = self._compiled(self.params, x)
        return {k: np.asarray(v)[:m] for k, v in out.items()}


def _n_invalid(arrs: dict) -> int:
    from .._contracts.results import INVALID

    ok = (arrs["regime"] & int(INVALID)) == 0
    for k, a in arrs.items():
        if k != "regime":
            ok &= np.isfinite(a)
    return int(np.sum(~ok))


def provenance(model, design: Design, n: int, dtype, S, c, zT, extra=None) -> dict:
    """The provenance block of a database header (docs/contract.md §12)."""
    prov = {
        **dio.model_provenance(model),
        "design": design.to_dict(),
        "seed": int(design.seed),
        "n_samples": int(n),
        "dtype": np.dtype(dtype).name,
        "reference": {"S": S, "c_ref": c, "z_T": zT},
        "model_constants": _model_constants(model, S, c, zT),
    }
    if extra:
        prov["extra"] = extra
    return prov


def _model_constants(model, S, c, zT) -> dict:
    """Mass properties and modal data of ``model`` (a fitted COM reuses them)."""
    d = {"S": S, "c_ref": c, "z_T": zT}
    for k in ("mass", "Iyy", "g"):
        try:
            d[k] = float(np.asarray(getattr(model, k)))
        except Exception:  # property may need x64 / arrays; provenance is best effort
            pass
    for k in ("omega", "zeta"):
        try:
            d[k] = [float(x) for x in np.asarray(getattr(model, k)).reshape(-1)]
        except Exception:
            pass
    return d


def _chunk_bounds(n, chunk):
    return [(s, min(s + chunk, n)) for s in range(0, n, chunk)]


def generate(
    model,
    design: Design,
    n: int | None = None,
    *,
    chunk_size: int = 4096,
    dtype=None,
    S=None,
    c_ref=None,
    z_T=None,
    progress: bool = False,
) -> dio.Database:
    """Evaluate ``model`` at ``n`` points of ``design`` in memory.

    Args:
        model: any ``jaxhsv.models.base.AbstractModel``.
        design: the sampling design (``jaxhsv.data.design``).
        n: number of samples (ignored for grid designs).
        chunk_size: samples per chunk (the compiled call is padded up to a multiple of 8 per
            device, and to at least `MIN_CHUNK` samples, so short calls share one compiled
            program per model structure within a process; padding never changes a value).
        dtype: float32 or float64 (default: float64 if x64 is enabled, else float32).
        S, c_ref, z_T: reference quantities for the coefficients (see
            ``reference_quantities``) [ft^2/ft, ft, ft].
        progress: show the progress bar on stderr.

    Returns:
        A ``Database`` (fields of ``output_fields(model)``; header with provenance and
        SHA-256 of every array, as it would be written to disk).
    """
    N, dt, (S, c, zT), runner = _setup(model, design, n, chunk_size, dtype, S, c_ref, z_T)
    bar = _Progress(N, quiet=not progress)
    pieces = {k: [] for k in output_fields(model)}
    for start, stop in _chunk_bounds(N, int(chunk_size)):
        out = runner(design.points(N, start, stop))
        for k in pieces:
            pieces[k].append(out[k])
        bar.update(stop, stop - start)
    arrays = {k: np.concatenate(v) for k, v in pieces.items()}
    prov = provenance(model, design, N, dt, S, c, zT)
    meta = {k: {"dtype": a.dtype, "sha256": dio.sha256_array(a)} for k, a in arrays.items()}
    return dio.Database(arrays=arrays, header=dio.make_header(meta, N, prov))


def _setup(model, design, n, chunk_size, dtype, S, c_ref, z_T):
    if not isinstance(design, Design):
        raise ValueError(f"design must be a jaxhsv.data.Design; got {type(design).__name__}")
    if int(chunk_size) < 1:
        raise ValueError(f"chunk_size={chunk_size} must be >= 1")
    N = design.size(n)
    dt = _dtype(dtype)
    ref = reference_quantities(model, S, c_ref, z_T)
    runner = _Runner(model, design, chunk_size, dt, *ref)
    return N, dt, ref, runner


def partial_dir(out) -> str:
    """The sidecar folder holding finished chunks of ``out`` (``OUT.partial``)."""
    return os.fspath(out) + ".partial"


def generate_to_file(
    model,
    design: Design,
    n: int | None = None,
    *,
    out,
    resume: bool = False,
    chunk_size: int = 4096,
    dtype=None,
    S=None,
    c_ref=None,
    z_T=None,
    progress: bool = True,
    callback: Callable[[int, int], None] | None = None,
    keep_partial: bool = False,
    group=None,
) -> GenerationReport:
    """Generate a database straight to disk, chunk by chunk, resumable.

    Each finished chunk is written atomically to ``OUT.partial/chunk_NNNNNN.npz`` (same format
    as the final file, with its own SHA-256 per array); ``OUT.partial/manifest.json`` records
    the provenance fingerprint. With ``resume=True`` valid chunks with the same fingerprint are
    skipped (a corrupted chunk is recomputed) and a differing design/model is refused. When all
    chunks exist they are streamed into ``out`` (atomic) and the sidecar folder is removed.

    Args:
        model, design, n, chunk_size, dtype, S, c_ref, z_T: as in ``generate``.
        out: final ``.npz`` path.
        resume: continue an interrupted run (else any old sidecar folder is cleared).
        progress: progress bar on stderr (rate and ETA).
        callback: called as ``callback(chunk_index, n_chunks)`` after each computed chunk is
            safely on disk (for monitoring; raising in it interrupts the run cleanly).
        keep_partial: keep the sidecar folder after success.
        group: a ``jaxhsv.runtime.ProcessGroup`` to share the chunks between processes
            (every process calls this with the same arguments; ``OUT.partial`` on a file
            system they all see); default: this process alone.

    Returns:
        ``GenerationReport`` (on process 0 the whole run's counts; on the others ``path`` is
        None and the counts are their own share).

    Raises:
        ValueError: bad arguments, or ``resume`` against a different design/model/size.
        jaxhsv.runtime.DistributedError: another process failed, died or hung.
    """
    from ..runtime import ChunkJob

    out = os.fspath(out)
    N, dt, (S, c, zT), runner = _setup(model, design, n, chunk_size, dtype, S, c_ref, z_T)
    prov = provenance(model, design, N, dt, S, c, zT)
    fields = output_fields(model)
    bounds = _chunk_bounds(N, int(chunk_size))
    manifest = {
        "format": "jaxhsv-database-partial",
        "fingerprint": dio.fingerprint(prov),
        "n_samples": N,
        "chunk_size": int(chunk_size),
        "n_chunks": len(bounds),
        "fields": list(fields),
        "design": design.to_dict(),
        "model_class": prov["model_class"],
    }
    pdir = partial_dir(out)
    job = ChunkJob(pdir, manifest, len(bounds), resume=resume, group=group, command="database",
                   check_resume=lambda old, new: _check_resume(old, new, out))
    group = job.group

    def finished():  # resumed after success: the same job's file is there
        if not os.path.exists(out):
            return False
        if dio.fingerprint(dio.read_header(out).get("provenance", {})) != manifest["fingerprint"]:
            raise ValueError(
                f"refusing to resume: {out} exists and was made with a different "
                "design/model; remove it or choose another --out"
            )
        return True

    if not job.plan(finished):
        # Resumed after success: nothing computed; the counts are those of the file there.
        n_bad = _n_invalid(dio.load_database(out).arrays) if group.is_main else 0
        return GenerationReport(
            out if group.is_main else None, N, n_bad, len(bounds), 0, len(bounds), 0.0, 0.0,
            float("nan"), len(runner.devices)
        )

    # The bar counts this process's share (process 0's only, under several processes).
    share = sum(b - a for i, (a, b) in enumerate(bounds) if group.owns(i))
    bar = _Progress(share, quiet=not (progress and group.is_main))
    count = {"computed": 0, "skipped": 0, "n_invalid": 0, "samples_computed": 0, "done": 0}
    t0 = time.perf_counter()

    def stats():  # this process's counts, for its marker file (read by process 0)
        return {**{k: count[k] for k in ("computed", "skipped", "n_invalid",
                                         "samples_computed")},
                "n_devices": len(runner.devices)}

    def reuse(i):  # a valid chunk of this job on disk (a corrupted one is recomputed)
        start, stop = bounds[i]
        if not os.path.exists(job.chunk_path(i)):
            return False
        try:
            db = dio.load_database(job.chunk_path(i))
        except dio.DatabaseError:
            return False
        if (db.n_samples != stop - start
                or db.provenance.get("fingerprint") != manifest["fingerprint"]):
            return False
        count["skipped"] += 1
        count["n_invalid"] += _n_invalid(db.arrays)
        count["done"] += stop - start
        bar.update(count["done"], 0)
        return True

    def compute(i):
        start, stop = bounds[i]
        arrs = runner(design.points(N, start, stop))
        count["n_invalid"] += _n_invalid(arrs)
        dio.save_database(
            job.chunk_path(i),
            {k: arrs[k] for k in fields},
            provenance={"fingerprint": manifest["fingerprint"], "chunk": i, "start": start},
            created="",
        )
        count["computed"] += 1
        count["samples_computed"] += stop - start
        count["done"] += stop - start
        bar.update(count["done"], stop - start)
        if callback is not None:
            callback(i, len(bounds))

    job.run(compute, reuse=reuse, stats=stats)
    totals = job.gather()
    run_s = time.perf_counter() - t0 - runner.compile_s
    if totals is None:  # not process 0: its own share
        st = stats()
        return GenerationReport(
            None, N, st["n_invalid"], len(bounds), st["computed"], st["skipped"],
            runner.compile_s, run_s,
            st["samples_computed"] / run_s if run_s > 0 else float("nan"), len(runner.devices),
        )
    n_comp, n_skip, n_bad, n_comp_samples, n_dev = (
        sum(st[k] for st in totals)
        for k in ("computed", "skipped", "n_invalid", "samples_computed", "n_devices")
    )
    _assemble(out, job.chunk_paths(), fields, N, prov)
    if not keep_partial:
        job.remove()
    run_s = time.perf_counter() - t0 - runner.compile_s
    return GenerationReport(
        path=out,
        n_samples=N,
        n_invalid=n_bad,
        chunks_total=len(bounds),
        chunks_computed=n_comp,
        chunks_skipped=n_skip,
        compile_s=runner.compile_s,
        run_s=run_s,
        samples_per_s=n_comp_samples / run_s if run_s > 0 else float("nan"),
        n_devices=n_dev,
    )


def _check_resume(old: dict, new: dict, out):
    for key, what in (
        ("design", "sampling design"),
        ("n_samples", "number of samples"),
        ("chunk_size", "chunk size"),
        ("model_class", "model"),
        ("fingerprint", "model/vehicle parameters or options"),
    ):
        if old.get(key) != new.get(key):
            raise ValueError(
                f"refusing to resume {out}: the {what} differ from the interrupted run "
                f"({key}: {json.dumps(old.get(key))[:120]} != {json.dumps(new.get(key))[:120]}); "
                "rerun without --resume to start over"
            )


def _assemble(out, paths, fields, N, prov):
    """Stream the chunk files into the final database (memory: one chunk of one field)."""
    headers = [dio.read_header(p) for p in paths]
    meta = {}

    def pieces(k):
        for p, hdr in zip(paths, headers):
            with np.load(p, allow_pickle=False) as z:
                a = z[k]
            if dio.sha256_array(a) != hdr["fields"][k]["sha256"]:
                raise dio.DatabaseError(f"{p}: field {k!r} fails its SHA-256 check")
            yield a

    with dio.NpzStreamWriter(out) as w:
        for k in fields:
            dtype = np.dtype(headers[0]["fields"][k]["dtype"])
            meta[k] = {"dtype": dtype, "sha256": w.write_array(k, dtype, N, pieces(k))}
        w.write_header(dio.make_header(meta, N, prov))
