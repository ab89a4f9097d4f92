"""Running one job as several processes, chunk by chunk (``jaxhsv database``, ``jaxhsv
envelope``; docs/data.md).

The work is a list of independent chunks, each written to ``OUT.partial/chunk_NNNNNN.npz`` as
it finishes. With ``N`` processes, process ``I`` computes the chunks ``k`` with
``k % N == I`` on its own devices (``jax.local_devices()``); process 0 prepares the folder,
waits until every process has finished, assembles the one result file (atomically) and removes
the folder. ``--resume`` skips every valid chunk whichever process wrote it. The folder must be
on a file system that every process sees.

Parts, one module each:

- ``_group``: `ProcessGroup` and `initialize` (``jax.distributed``; process 0's values reach the
  others through the coordinator's key-value store).
- ``_markers``: heartbeat and completion markers in the folder; process 0 watches the
  workers and the workers watch process 0, so a dead or hung process ends the run with one
  line within the heartbeat timeout, never a hang.
- ``_launcher``: ``--local-processes N`` (N processes on 127.0.0.1, watched).
- ``_jobs``: `ChunkJob`, the resumable job itself (plan, resume, run, gather, assemble).
- ``_io``: atomic file writes (every file the library writes goes through it).
- ``_deps``: optional third-party dependencies, named with their install hint when missing.

The CLI's options for all this are in ``jaxhsv/cli/_distargs.py``.

The names below are imported on first use, so importing ``jaxhsv`` (whose file writes use
``_io``) does not load the process-group machinery.
"""

import importlib
from typing import TYPE_CHECKING


#: public name -> the module that defines it
_EXPORTS = {
    "DEFAULT_HEARTBEAT_TIMEOUT_S": "_group",
    "DEFAULT_INIT_TIMEOUT_S": "_group",
    "DistributedError": "_group",
    "ProcessGroup": "_group",
    "initialize": "_group",
    "parse_coordinator": "_group",
    "ChunkJob": "_jobs",
    "chunk_progress": "_launcher",
    "free_port": "_launcher",
    "launch_local": "_launcher",
    "strip_option": "_launcher",
    "HEARTBEAT_INTERVAL_S": "_markers",
    "Marker": "_markers",
    "clean_partial": "_markers",
    "marker_path": "_markers",
    "new_run_id": "_markers",
    "read_marker": "_markers",
    "wait_for_all": "_markers",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))


if TYPE_CHECKING:
    from ._group import (
        DEFAULT_HEARTBEAT_TIMEOUT_S as DEFAULT_HEARTBEAT_TIMEOUT_S,
        DEFAULT_INIT_TIMEOUT_S as DEFAULT_INIT_TIMEOUT_S,
        DistributedError as DistributedError,
        ProcessGroup as ProcessGroup,
        initialize as initialize,
        parse_coordinator as parse_coordinator,
    )
    from ._jobs import ChunkJob as ChunkJob
    from ._launcher import (
        chunk_progress as chunk_progress,
        free_port as free_port,
        launch_local as launch_local,
        strip_option as strip_option,
    )
    from ._markers import (
        HEARTBEAT_INTERVAL_S as HEARTBEAT_INTERVAL_S,
        Marker as Marker,
        clean_partial as clean_partial,
        marker_path as marker_path,
        new_run_id as new_run_id,
        read_marker as read_marker,
        wait_for_all as wait_for_all,
    )
