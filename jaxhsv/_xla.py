"""XLA compiler flags that jaxhsv applies for shorter CPU compiles (issue 10).

``--xla_cpu_use_fusion_emitters=false`` makes XLA:CPU generate its fused kernels with the
classic elemental emitter instead of the newer MLIR fusion emitters. On the physics model's
programs this roughly halves the compile time (measured with jaxlib 0.10.2 on the 2-core CI
machine, one A/B on the same code: the forces' Jacobian 8.3 s -> 4.7 s and the forces
1.7 s -> 1.0 s; docs/performance.md) for a run time within about 10 %.

The flag is appended to ``XLA_FLAGS`` when ``jaxhsv`` is imported, and only if all of these hold:

- the environment variable ``JAXHSV_XLA_FLAGS`` is not ``0``/``off``/``false`` (the opt-out);
- ``XLA_FLAGS`` does not already set ``xla_cpu_use_fusion_emitters`` (the user's choice wins);
- the installed jaxlib is a version it was tested with (`TESTED_JAXLIB`): XLA aborts the
  process on a flag it does not know, so an untested jaxlib gets no flag at all;
- no JAX backend has been initialised yet (XLA reads the variable once, at start-up).

It changes only how CPU kernels are compiled, never what they compute (the golden outputs of
tests/test_fpm_golden.py agree with and without it); GPU compiles ignore ``xla_cpu_*`` flags.
``jaxhsv.compile_flags_applied()`` says whether it was applied in this process.
"""

import os
import sys


FLAGS = ("--xla_cpu_use_fusion_emitters=false",)
TESTED_JAXLIB = ((0, 10),)  # (major, minor) of the jaxlib releases the flag was tested on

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
    """Append `FLAGS` to ``XLA_FLAGS`` if it is safe and wanted (module docstring)."""
    global _applied
    if os.environ.get("JAXHSV_XLA_FLAGS", "1").strip().lower() in ("0", "off", "false", "no"):
        return False
    existing = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_use_fusion_emitters" in existing:
        return False
    if _jaxlib_version() not in TESTED_JAXLIB or _backend_initialised():
        return False
    os.environ["XLA_FLAGS"] = " ".join([existing.strip(), *FLAGS]).strip()
    _applied = True
    return True


def compile_flags_applied() -> bool:
    """True if jaxhsv appended its XLA compile flags in this process."""
    return _applied
