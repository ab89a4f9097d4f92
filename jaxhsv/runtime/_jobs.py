"""One resumable chunked job: plan -> resume -> run the chunks -> assemble.

A job is ``n_chunks`` independent pieces of work, each written atomically to
``PDIR/chunk_NNNNNN.npz`` as it finishes, and a ``PDIR/manifest.json`` that identifies the job
(its fingerprint, sizes, chunking). `ChunkJob` does the bookkeeping the database generator
(`jaxhsv.data.generate_to_file`) and the chunked envelope
(`jaxhsv.analysis.linearize_envelope_chunked`) share; they supply what a chunk is, how it is
checked and how the chunks become one result:

1. ``plan``: process 0 checks a resumed job's manifest against this one (or clears the folder
   and writes the manifest), removes the temporary and marker files of an interrupted run, and
   every process learns the plan (``run``, or ``finished`` when the caller says the result of
   the same job is already there) and checks the manifest itself.
2. ``run``: the chunks this process owns (``ProcessGroup.owns``: k % N == I), skipping on resume
   those the caller accepts as valid, inside a heartbeat `Marker` (``jaxhsv.runtime._markers``).
3. ``gather``: on process 0, wait for every process (``wait_for_all``) and return their stats.
4. ``collect`` / ``chunk_paths``: the chunks for assembly (each checked by the caller's loader,
   which verifies the chunk's SHA-256 sums); ``remove`` the folder after.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable

from ._group import ProcessGroup
from ._io import atomic_write_text
from ._markers import Marker, clean_partial, new_run_id, wait_for_all


MANIFEST = "manifest.json"


def chunk_name(i: int) -> str:
    """File name of chunk ``i`` in the job folder."""
    return f"chunk_{int(i):06d}.npz"


class ChunkJob:
    """The folder, plan and chunk loop of one resumable job (module docstring).

    Args:
        pdir: the job folder (``OUT.partial``; on a file system every process sees).
        manifest: JSON-able description of the job, written to ``PDIR/manifest.json``.
        n_chunks: number of chunks.
        check_resume: ``check_resume(old_manifest, manifest)`` raises ValueError (saying what
            differs) when an existing manifest is another job.
        resume: keep the valid chunks of an interrupted run of the same job.
        group: the `ProcessGroup` (default: this process alone).
        command: the sub-command, for the watchdog's one-line messages.
    """

    def __init__(
        self,
        pdir,
        manifest: dict,
        n_chunks: int,
        *,
        check_resume: Callable[[dict, dict], None],
        resume: bool = False,
        group: ProcessGroup | None = None,
        command: str = "jaxhsv",
    ):
        self.pdir = os.fspath(pdir)
        self.manifest = manifest
        self.n_chunks = int(n_chunks)
        self.check_resume = check_resume
        self.resume = bool(resume)
        self.group = ProcessGroup() if group is None else group
        self.command = command
        self.run_id = None
        self.stats = {}

    @property
    def manifest_path(self) -> str:
        return os.path.join(self.pdir, MANIFEST)

    def chunk_path(self, i: int) -> str:
        return os.path.join(self.pdir, chunk_name(i))

    def chunk_paths(self) -> list[str]:
        return [self.chunk_path(i) for i in range(self.n_chunks)]

    def _read_manifest(self) -> dict:
        with open(self.manifest_path) as f:
            return json.load(f)

    def plan(self, finished: Callable[[], bool] | None = None) -> bool:
        """Prepare the folder (process 0) and agree on the plan; every process calls it.

        ``finished()`` (process 0, on resume, only when the folder is gone) says whether the
        result of this same job already exists (it raises ValueError for another job's
        result). Returns False when there is nothing to do (the processes have left
        jax.distributed), True when the chunks are to be run.
        """
        g, plan = self.group, None
        if g.is_main:
            plan = "run"
            if self.resume and os.path.exists(self.manifest_path):
                self.check_resume(self._read_manifest(), self.manifest)
                keep = (MANIFEST, *(chunk_name(i) for i in range(self.n_chunks)))
                clean_partial(self.pdir, keep=keep)
            elif (self.resume and finished is not None and not os.path.exists(self.pdir)
                  and finished()):
                plan = "finished"
            else:
                clean_partial(self.pdir)
                os.makedirs(self.pdir, exist_ok=True)
                atomic_write_text(self.manifest_path,
                                  json.dumps(self.manifest, indent=1, sort_keys=True))
        self.run_id = new_run_id(g)
        plan = g.broadcast(f"{self.run_id}/plan", plan)
        if plan == "finished":
            g.disconnect()
            return False
        if not g.is_main:  # the same job on every process, or none
            self.check_resume(self._read_manifest(), self.manifest)
        return True

    def run(
        self,
        compute: Callable[[int], None],
        *,
        reuse: Callable[[int], bool] | None = None,
        stats: Callable[[], dict] | None = None,
    ) -> None:
        """Run this process's chunks.

        Args:
            compute: ``compute(i)`` computes chunk ``i`` and writes it (atomically) to
                ``chunk_path(i)``.
            reuse: on resume, ``reuse(i)`` says whether the chunk on disk is valid and kept
                (it may count it); an invalid or missing one is computed again.
            stats: this process's counts (JSON-able), put into its marker after each chunk
                for process 0's `gather`.
        """
        g = self.group
        with Marker(self.pdir, g, self.run_id, self.command) as marker:
            for i in range(self.n_chunks):
                if not g.owns(i) or (self.resume and reuse is not None and reuse(i)):
                    continue
                compute(i)
                if stats is not None:
                    marker.stats = stats()
            self.stats = marker.stats = stats() if stats is not None else {}
            # Leave jax.distributed before the marker says done: once it does, process 0 may
            # finish and take the coordination service with it.
            g.disconnect()

    def gather(self) -> list[dict] | None:
        """Process 0: every process's stats (process order) once all are done; waits for them
        under several processes. None on the other processes."""
        g = self.group
        if not g.is_main:
            return None
        if not g.distributed:
            return [self.stats]
        return [m["stats"] for m in wait_for_all(self.pdir, g, self.run_id)]

    def collect(self, load: Callable[[int], object | None]) -> list:
        """Every chunk through ``load(i)`` (None: missing or corrupted -> ValueError naming it)."""
        out = []
        for i in range(self.n_chunks):
            part = load(i)
            if part is None:
                raise ValueError(
                    f"{self.chunk_path(i)}: chunk {i} is missing or corrupted after the run; "
                    "rerun with --resume to recompute it"
                )
            out.append(part)
        return out

    def remove(self) -> None:
        """Remove the job folder (after the result is written)."""
        shutil.rmtree(self.pdir, ignore_errors=True)
