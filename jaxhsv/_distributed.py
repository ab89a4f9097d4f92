"""Former home of the multi-process machinery, now `jaxhsv.runtime` (process group, markers,
local launcher, chunked jobs); these names stay importable from here."""

from .runtime import (  # noqa: F401
    DEFAULT_HEARTBEAT_TIMEOUT_S,
    DEFAULT_INIT_TIMEOUT_S,
    HEARTBEAT_INTERVAL_S,
    ChunkJob,
    DistributedError,
    Marker,
    ProcessGroup,
    chunk_progress,
    clean_partial,
    free_port,
    initialize,
    launch_local,
    marker_path,
    new_run_id,
    parse_coordinator,
    read_marker,
    strip_option,
    wait_for_all,
)
