"""XLA compiler flags and options that jaxhsv applies for shorter CPU compiles and faster loops.

Two measures, one opt-out (``JAXHSV_XLA_FLAGS=0``):

1. a process-wide flag (below, `FLAGS`), and
2. per-program compiler options for the *point programs* (`point_options`).

**Point programs** evaluate one flight condition -- the forces at a point, the EOM and its
Jacobian (the kernel of ``trim`` and ``linearize``), the trim's steps, the beam's modes. Their
run time is a fraction of a millisecond and their compile time seconds, so they are compiled
for a short compile (`POINT_OPTIONS`):

- LLVM's optimisation level 0 (``xla_backend_optimization_level=0``): most of XLA:CPU's compile
  time is LLVM optimising and generating code for the fused kernels, and O0 skips most of that,
  while a point program's run time stays within the noise and its outputs equal to rounding
  (``python -m benchmarks.bench_compile`` compares the two).
- XLA:CPU's classic elemental kernel emitter instead of its newer MLIR fusion emitters
  (``xla_cpu_use_fusion_emitters=False``): it compiles the point programs faster, but
  vectorised kernels (a vmapped database chunk, the gas, engine and atmosphere functions over
  large arrays) run slower with it, so it is a per-program option, not a process-wide flag.
  Rollouts compile and run alike either way.

The library's own batched physics-model programs -- the trim envelope's cores and the database
chunks -- get the classic emitter only (`BULK_OPTIONS`): for them it shortens the compile and
leaves the run time within the noise. Everything else keeps XLA's defaults: rollouts, the gas, atmosphere and engine
functions, and anything a user jits or vmaps around the model (the point programs are inlined
there, so the user's program is compiled with the user's options; for your own program that is
compiled once and run a few times, pass ``compiler_options=jaxhsv.fast_compile_options()``). O0
is not used for vmapped chunks: it compiles them faster but they run several times slower. Only
the CPU backend gets the options; other backends get none.

The process-wide flag:

``--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1000000`` lets XLA:CPU
compile a while loop whose body reads and writes less than 1 MB an iteration (XLA's cost
analysis of one iteration) as one kernel (its ``SmallWhileLoopHoistingPass``), instead of running
the body as a graph of small kernels ("thunks") that the runtime dispatches one by one, and on
two threads hands back and forth. The default threshold in jaxlib 0.10 is far smaller, so a
rollout -- a loop over steps and Runge-Kutta stages whose body is one model evaluation -- pays
the dispatch of a few hundred kernels per evaluation; its gradient's loops more, and the two
runtime threads can end up waking each other many times a call. As one kernel, a rollout, its
gradient and the trim's loop run without that dispatch. Vmapped work is unchanged: its loop
bodies are larger than 1 MB, so they keep the thunk runtime and its threads. The cost: programs
with a small loop compile longer, because the hoisted loop is one large function for LLVM (the
forces' Jacobian as a column loop, the trim, the linearisation). The default rollout gradient's
loops move a few 1e5 bytes an iteration, so 1e6 leaves room for more modes; vmapped loops over
a batch are far above it. ``python -m benchmarks.run --only analysis`` (rollouts) and
``bench_compile`` time both sides (docs/performance.md). ``jax.jit``'s
``compiler_options`` cannot carry this map-typed option, so it is process-wide.

The flag is appended to ``XLA_FLAGS`` when ``jaxhsv`` is imported, and only if all of these hold:

- the environment variable ``JAXHSV_XLA_FLAGS`` is not ``0``/``off``/``false`` (the opt-out);
- ``XLA_FLAGS`` does not already set ``xla_backend_extra_options`` (the user's choice wins);
- the installed jaxlib is a version it was tested with (`TESTED_JAXLIB`): XLA aborts the
  process on a flag it does not know, so an untested jaxlib gets no flag at all;
- no JAX backend has been initialised yet (XLA reads the variable once, at start-up).

The flag and the options change only how CPU kernels are compiled, never what they compute (the
golden outputs of tests/models/test_fpm_golden.py agree with and without them, to rounding); GPU
compiles ignore ``xla_cpu_*`` flags and options.
``jaxhsv.compile_flags_applied()`` says whether it was applied in this process.
"""

import os
import sys


#: (the option a flag sets, as it appears in XLA_FLAGS; the flag) -- a user setting of the option wins
_FLAG_TABLE = (
    ("xla_backend_extra_options",
     "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1000000"),
)
FLAGS = tuple(flag for _, flag in _FLAG_TABLE)
TESTED_JAXLIB = ((0, 10),)  # (major, minor) of the jaxlib releases the flag was tested on

#: XLA compile options of the point programs on CPU (module docstring).
POINT_OPTIONS = {"xla_backend_optimization_level": 0, "xla_cpu_use_fusion_emitters": False}

#: XLA compile options of the library's own batched physics-model programs on CPU (the trim
#: envelope's cores, the database chunks): the classic emitter only (module docstring).
BULK_OPTIONS = {"xla_cpu_use_fusion_emitters": False}

_applied = False


def _jaxlib_version():
    try:
        from importlib.metadata import version

        parts = version("jaxlib").split(".")
        return int(parts[0]), int(parts[1])
    except Exception:  # not installed / unparseable: treat as untested
        return None


def _backend_initialised() -> bool:
    if "jax" not in sys.modules:
        return False
    try:
        from jax._src import xla_bridge

        return bool(getattr(xla_bridge, "_backends", {}))
    except Exception:  # private API moved: assume initialised (do nothing)
        return True


def apply() -> bool:
    """Append `FLAGS` to ``XLA_FLAGS`` if it is safe and wanted, leaving out any whose option
    ``XLA_FLAGS`` already sets (module docstring). True if a flag was appended; warns if it is
    too late (a JAX backend already started)."""
    global _applied
    if _opted_out():
        return False
    existing = os.environ.get("XLA_FLAGS", "")
    todo = [flag for key, flag in _FLAG_TABLE if key not in existing]
    if not todo or _jaxlib_version() not in TESTED_JAXLIB:
        return False
    if _backend_initialised():
        import warnings

        warnings.warn(
            "jaxhsv was imported after a JAX backend started, so its XLA flags "
            f"({' '.join(todo)}) were not applied: rollouts and their gradients run 2-5x "
            "slower without them. Import jaxhsv "
            "before the first JAX computation, or set the flags in XLA_FLAGS yourself "
            "(JAXHSV_XLA_FLAGS=0 silences this).", RuntimeWarning, stacklevel=3)
        return False
    os.environ["XLA_FLAGS"] = " ".join([existing.strip(), *todo]).strip()
    _applied = True
    return True


def _opted_out() -> bool:
    return os.environ.get("JAXHSV_XLA_FLAGS", "1").strip().lower() in ("0", "off", "false", "no")


def _cpu_options(options):
    if _opted_out() or _jaxlib_version() not in TESTED_JAXLIB:
        return None
    import jax

    if jax.default_backend() != "cpu":
        return None
    return dict(options)


def point_options():
    """``compiler_options`` for a point program: `POINT_OPTIONS` on the CPU backend, else None.

    Called when the program is first compiled (the backend is known by then; asking at import
    would start it before ``jax.distributed.initialize`` could run). None when opted out with
    ``JAXHSV_XLA_FLAGS=0``, on an untested jaxlib, or on any backend other than CPU.
    """
    return _cpu_options(POINT_OPTIONS)


def bulk_options():
    """``compiler_options`` for the library's batched physics-model programs: `BULK_OPTIONS`
    on the CPU backend, else None (as `point_options`)."""
    return _cpu_options(BULK_OPTIONS)


def jit_kwargs(kind: str) -> dict:
    """``{"compiler_options": ...}`` for ``jax.jit`` / ``eqx.filter_jit`` of a ``"point"`` or
    ``"bulk"`` program, or ``{}``."""
    opts = {"point": point_options, "bulk": bulk_options}[kind]()
    return {} if opts is None else {"compiler_options": opts}


def point_jit_kwargs() -> dict:
    """``{"compiler_options": point_options()}`` for ``jax.jit`` / ``eqx.filter_jit``, or ``{}``."""
    return jit_kwargs("point")


def fast_compile_options() -> dict:
    """The point programs' compiler options, for your own ``jax.jit``: ``{}`` where jaxhsv uses
    none (not CPU, untested jaxlib, ``JAXHSV_XLA_FLAGS=0``).

    ``jax.jit(f, compiler_options=jaxhsv.fast_compile_options())`` compiles ``f`` with LLVM O0 and
    the classic kernel emitter on CPU: worth it for a program that is compiled once and run a few
    times: it compiles faster and runs slower (docs/performance.md compares both for a rollout's
    gradient); a vmapped chunk of force evaluations runs several times slower, so keep the
    default for bulk work.
    """
    return point_options() or {}


def bulk_compile_options() -> dict:
    """The library's batched programs' compiler options, for your own ``jax.jit`` of batched
    physics-model work: ``{}`` where jaxhsv uses none (not CPU, untested jaxlib,
    ``JAXHSV_XLA_FLAGS=0``).

    ``jax.jit(jax.vmap(model.forces), compiler_options=jaxhsv.bulk_compile_options())`` compiles
    with XLA:CPU's classic kernel emitter (module docstring): for the FPM's forces over many
    points it compiles faster at the same throughput within the run-to-run noise
    (``benchmarks/bench_fpm.py`` times it). Not for the gas, atmosphere or engine functions
    alone, whose vectorised kernels run slower with it.
    """
    return bulk_options() or {}


def compile_flags_applied() -> bool:
    """True if jaxhsv appended its process-wide XLA flag in this process."""
    return _applied
