"""Compile tuning: how jaxhsv's programs are compiled, stored and batched (private).

- ``xla``: the process-wide XLA flag and the per-program compiler options (point, bulk);
  ``jaxhsv/__init__.py`` applies the flag before anything can start a JAX backend, so this
  package imports nothing at its top level.
- ``jit``: `compiled`, the one wrapper that jits a library program (public-boundary jit,
  inlined under a trace; compiler options; the on-disk program store).
- ``aot``: the on-disk store of exported programs behind ``compiled(..., store_name=...)``.
- ``cache``: ``jaxhsv.enable_compilation_cache`` (JAX's persistent cache + the store).
- ``fusion``: kernel boundaries (``materialise``).
- ``ad``: ``jacfwd_columns``, the forward Jacobian one column per loop iteration.
- ``batch``: ``jaxhsv.chunked_vmap``.

docs/compile.md and docs/performance_notes.md explain the measures.
"""
