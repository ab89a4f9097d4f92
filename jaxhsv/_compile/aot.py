"""Serialised programs on disk (``jax.export``), so a warm CLI call skips tracing and lowering.

JAX's persistent compilation cache skips XLA's *compile* on a second run, but every process
still traces the Python model to a jaxpr and lowers it to StableHLO before it can look the
executable up. For the physics model's value-and-Jacobian kernel that trace and lowering is a
large share of a warm ``jaxhsv trim`` (a cProfile of the command shows it beside the executable
load and ``import jax``). ``jax.export`` serialises the lowered
program; deserialising it and calling it needs no trace of the model, and its executable is
then a persistent-cache hit like any other.

``compiled(fn, store_name=name)`` (``jaxhsv._compile.jit``; `stored` here) wraps ``fn(*args)``
(arguments are pytrees, e.g. an ``eqx.Module`` and arrays). When a store directory is set (``enable(path)``; the CLI does this under its cache
directory) and every argument is concrete, the call is served from ``<store>/<name>-<key>.jaxexp``,
written atomically the first time (with the outputs' pickled tree structure beside it). Otherwise, and whenever anything about the call cannot be
keyed safely, it is an ordinary ``equinox.filter_jit`` call: same program, same numbers.

The key covers everything the traced program depends on besides the array *values*: the
function's name, the jaxhsv source (a hash of every file in the package, so editing the code
invalidates the store), the versions of jax and jaxlib, the x64 flag, the backend, the pytree
structure of the arguments with their static fields, the shapes and dtypes of the array
leaves, and the non-array leaves' ``repr`` (a ``repr`` holding a memory address, which would
never match twice, turns the store off for that call).

**Ranks other than 0 of a multi-process run** (``jax.distributed``) also keep their compiled
executable here (``<name>-<key>.rank-<tag>.xla``, ``jax.experimental.serialize_executable``):
JAX's persistent cache never serves them on CPU, because it writes entries from process 0 only
and the CPU cache key includes the device assignment (``jax/_src/compiler.py``,
``jax/_src/cache_key.py``, jax 0.10), so rank 1 recompiled every program in every run (27.6 s
for an FPM envelope chunk). The tag hashes the device id, the number of processes, ``XLA_FLAGS``
and the CPU (model name and feature flags), so a file is only loaded by a rank that would have
compiled the same executable; anything that fails to load is recompiled and rewritten.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pathlib
import tempfile

import equinox as eqx
import jax


_STORE: str | None = None
_SOURCE_HASH: str | None = None


def enable(path: str | os.PathLike | None) -> None:
    """Serve the stored programs from ``path`` (created if missing); ``None`` turns it off."""
    global _STORE
    if path is None:
        _STORE = None
        return
    try:  # jax.export serialises with flatbuffers (a jaxhsv dependency; checked, not assumed)
        import flatbuffers  # noqa: F401
    except ImportError:
        _STORE = None
        return
    os.makedirs(path, mode=0o700, exist_ok=True)
    _STORE = os.fspath(path)


def store_dir() -> str | None:
    """The directory in use, or None when the store is off."""
    return _STORE


def _source_hash() -> str:
    global _SOURCE_HASH
    if _SOURCE_HASH is None:
        h = hashlib.sha256()
        root = pathlib.Path(__file__).resolve().parents[1]  # the jaxhsv package
        for p in sorted(root.rglob("*")):
            if p.suffix in (".py", ".json") and p.is_file():
                h.update(str(p.relative_to(root)).encode())
                h.update(p.read_bytes())
        _SOURCE_HASH = h.hexdigest()
    return _SOURCE_HASH


def _key(name, treedef, leaves, static_leaves) -> str | None:
    import jaxlib

    statics = repr(static_leaves)
    if " at 0x" in statics:  # an object identified by its address: never the same twice
        return None
    h = hashlib.sha256()
    for part in (
        name,
        _source_hash(),
        jax.__version__,
        jaxlib.__version__,
        str(jax.config.jax_enable_x64),
        jax.default_backend(),
        str(treedef),
        repr([(tuple(x.shape), str(x.dtype)) for x in leaves]),
        statics,
    ):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:32]


def _write_atomic(path: str, data: bytes) -> None:
    d = os.path.dirname(path)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".jaxexp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def stored(fn, name: str, *, kind: str | None = None, inline_under_trace: bool = False):
    """``eqx.filter_jit(fn)``, served from the on-disk store when it is enabled (module doc).

    Reached through ``jaxhsv._compile.jit.compiled(fn, store_name=name, ...)``, whose docstring
    explains ``kind`` (the compiler options of both the plain jit and the stored program's
    executable) and ``inline_under_trace`` (with traced arguments call ``fn`` itself).
    """
    from .jit import _at_top_level, compiled

    jitted = compiled(fn, kind=kind, inline_under_trace=False)
    memo: dict = {}

    @functools.wraps(fn)
    def wrapper(*args):
        leaves_all, treedef = jax.tree_util.tree_flatten(args)
        traced = any(isinstance(x, jax.core.Tracer) for x in leaves_all)
        if traced and inline_under_trace:
            return fn(*args)
        if _STORE is None or traced or (kind and not _at_top_level()):
            return jitted(*args)  # (compiler options are for top-level programs only)
        is_arr = [eqx.is_array(x) for x in leaves_all]
        leaves = [x for x, a in zip(leaves_all, is_arr) if a]
        statics = [None if a else x for x, a in zip(leaves_all, is_arr)]
        key = _key(name, treedef, leaves, statics)
        if key is None:
            return jitted(*args)
        # Memo per store: after ``enable(other)`` the program is looked up (and written) there.
        call = memo.get((_STORE, key))
        if call is None:
            try:
                exp, out_tree = _load_or_export(name, key, fn, treedef, is_arr, statics, leaves)
            except Exception:  # not exportable (e.g. a custom call jax.export refuses): plain jit
                call = memo[(_STORE, key)] = False
            else:
                # One jit around the call: ``exp.call`` on concrete arrays dispatches as a
                # primitive whose cache missed again on the second call (two executable loads).
                from .xla import jit_kwargs

                kw = jit_kwargs(kind) if kind else {}
                run = jax.jit(exp.call, **kw)
                if jax.process_count() > 1 and jax.process_index() != 0:
                    run = _rank_executable(
                        name, key, run, jax.device_put(leaves, _device(leaves)), kw
                    )
                call = memo[(_STORE, key)] = lambda *a, _r=run, _t=out_tree: (
                    jax.tree_util.tree_unflatten(_t, _r(*a))
                )
        if call is False:
            return jitted(*args)
        # Committed inputs every time: jit keys its executables on committed-ness, and the
        # first trim step's (x, u) are uncommitted where later ones are not (one more load).
        return call(*jax.device_put(leaves, _device(leaves)))

    wrapper.jitted = jitted
    return wrapper


def _cpu_fingerprint() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            lines = f.read().splitlines()
    except OSError:
        import platform

        return platform.processor() or platform.machine()
    keep = [ln for ln in lines if ln.startswith(("model name", "flags", "Features"))]
    return "\n".join(sorted(set(keep)))


def _rank_executable(name, key, run, args, options=None):
    """``run``'s compiled executable for these (committed) ``args``, kept in the store for a rank
    other than 0 (module doc); on any failure to serialise or load, ``run`` itself."""
    import pickle

    from jax.experimental import serialize_executable as se

    dev = next(iter(args[0].devices())) if args else jax.local_devices()[0]
    h = hashlib.sha256()
    for part in (
        str(dev.id),
        str(jax.process_count()),
        os.environ.get("XLA_FLAGS", ""),
        repr(options),
        _cpu_fingerprint(),
    ):
        h.update(part.encode())
        h.update(b"\0")
    path = os.path.join(_STORE, f"{name}-{key}.rank-{h.hexdigest()[:16]}.xla")
    try:
        # Lower first, even to load: lowering the exported call registers the CPU's LAPACK
        # handlers, without which a loaded executable that calls them segfaults (measured:
        # a fresh process running a deserialised `jnp.linalg.solve`).
        lowered = run.lower(*args)
        if os.path.exists(path):
            try:
                with open(path, "rb") as f:
                    payload, in_tree, out_tree = pickle.load(f)
                return se.deserialize_and_load(
                    payload, in_tree, out_tree, backend=dev.client, execution_devices=[dev]
                )
            except Exception:  # truncated, foreign or stale: compile and rewrite below
                pass
        compiled = lowered.compile()
        _write_atomic(path, pickle.dumps(se.serialize(compiled)))
        return compiled
    except Exception:
        return run


def _device(leaves):
    for x in leaves:
        if isinstance(x, jax.Array) and getattr(x, "committed", False):
            return next(iter(x.devices()))
    return jax.local_devices()[0]  # this process's (jax.devices() is global under jax.distributed)


def _missing():
    from equinox._module._flatten import MISSING

    return MISSING


def _register_pickling() -> None:
    """Pickle equinox's MISSING sentinel as the singleton (its unflatten checks identity)."""
    import copyreg

    try:
        from equinox._module._flatten import _Missing
    except ImportError:  # equinox moved it: the round-trip check below then refuses the tree
        return
    copyreg.pickle(_Missing, lambda _: (_missing, ()))


class _Unsupported(Exception):
    pass


def _tree_round_trips(tree) -> bytes | None:
    import pickle

    try:
        data = pickle.dumps(tree)
        back = pickle.loads(data)
        back.unflatten([0] * back.num_leaves)
        return data if back == tree else None
    except Exception:
        return None


def _load_or_export(name, key, fn, treedef, is_arr, statics, leaves):
    """(exported program of the flat leaves -> flat outputs, the outputs' tree structure).

    The program returns the outputs' leaves and their ``PyTreeDef`` is pickled beside it (jax's
    own serialisation refuses pytree node types it has not been told about, such as our
    modules). A structure that does not survive a pickle round trip is recorded as unsupported
    (an empty ``.tree`` file): that function then runs as a plain jit in every process.
    """
    import pickle

    from jax import export

    _register_pickling()
    path = os.path.join(_STORE, f"{name}-{key}.jaxexp")
    tree_path = path + ".tree"
    if os.path.exists(tree_path) and os.path.getsize(tree_path) == 0:
        raise _Unsupported(name)
    if os.path.exists(path) and os.path.exists(tree_path):
        try:
            with open(tree_path, "rb") as f:
                out_tree = pickle.load(f)
            with open(path, "rb") as f:
                return export.deserialize(bytearray(f.read())), out_tree
        except Exception:  # a truncated or foreign file: rebuild it below
            pass

    out_tree = []

    def flat(*arrays):
        it = iter(arrays)
        full = [next(it) if a else s for a, s in zip(is_arr, statics)]
        out, tree = jax.tree_util.tree_flatten(fn(*jax.tree_util.tree_unflatten(treedef, full)))
        out_tree.append(tree)
        return out

    exp = export.export(jax.jit(flat))(*leaves)
    tree = out_tree[-1]
    data = _tree_round_trips(tree)
    try:
        if data is None:
            _write_atomic(tree_path, b"")
            raise _Unsupported(name)
        _write_atomic(tree_path, data)
        _write_atomic(path, bytes(exp.serialize()))
    except OSError:
        pass  # a read-only store still gives the exported program for this process
    return exp, tree
