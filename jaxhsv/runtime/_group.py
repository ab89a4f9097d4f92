"""The process group of a multi-process run: ``jax.distributed`` set up once, this process's
place in the run, and process 0's values broadcast through the coordinator's key-value store.

jax's coordination service normally aborts every process (SIGABRT and a C++ stack trace) when
one task dies; `initialize` turns on ``jax_enable_recoverability`` so that a dead worker leaves
process 0 alive to report it (measured with jax 0.10: without it process 0 aborts within a
second of a SIGKILLed peer). The coordinator client is jax's own
(``jax._src.distributed.global_state.client``: not public API, used for the key-value store
only).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os


DEFAULT_HEARTBEAT_TIMEOUT_S = 60.0  # ours: > the longest stall seen (an FPM compile, ~20 s)
DEFAULT_INIT_TIMEOUT_S = 300  # jax.distributed.initialize's own default


class DistributedError(RuntimeError):
    """A multi-process run cannot finish (a process died, hung or failed); the message says
    which and what to do."""


@dataclasses.dataclass(frozen=True)
class ProcessGroup:
    """This process's place in a run: ``process_id`` of ``num_processes``.

    The single-process default (0 of 1) needs no ``jax.distributed``.
    """

    process_id: int = 0
    num_processes: int = 1
    heartbeat_timeout: float = DEFAULT_HEARTBEAT_TIMEOUT_S
    timeout_s: float = DEFAULT_INIT_TIMEOUT_S

    @property
    def is_main(self) -> bool:
        return self.process_id == 0

    @property
    def distributed(self) -> bool:
        return self.num_processes > 1

    def owns(self, k: int) -> bool:
        """Whether chunk ``k`` is this process's share (round robin)."""
        return k % self.num_processes == self.process_id

    def _client(self):
        from jax._src import distributed as _jd  # the coordinator client jax itself uses

        if _jd.global_state.client is None:
            raise DistributedError("jax.distributed is not initialised in this process")
        return _jd.global_state.client

    def broadcast(self, key: str, value: str | None = None) -> str:
        """Process 0's ``value`` of ``key``, on every process (the coordinator's store)."""
        if not self.distributed:
            return value
        c = self._client()
        if self.is_main:
            c.key_value_set(f"jaxhsv/{key}", value)
            return value
        try:
            return c.blocking_key_value_get(f"jaxhsv/{key}", int(1000 * self.timeout_s))
        except Exception as exc:  # jax raises XlaRuntimeError (DEADLINE_EXCEEDED, UNAVAILABLE)
            raise DistributedError(
                f"process {self.process_id}: no {key!r} from process 0 within "
                f"{self.timeout_s:.0f} s ({_first_line(exc)}); did process 0 start?"
            ) from exc

    def disconnect(self):
        """Leave the coordination service (so that process 0 ending later is harmless)."""
        if self.distributed and not self.is_main:
            import jax

            with contextlib.suppress(Exception):
                jax.distributed.shutdown()


def _first_line(exc) -> str:
    s = str(exc).strip().splitlines()
    return s[0][:200] if s else type(exc).__name__


def parse_coordinator(text: str) -> tuple[str, int]:
    """``HOST:PORT`` -> (host, port); ValueError naming the option otherwise."""
    host, sep, port = str(text).rpartition(":")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ValueError(f"--coordinator {text!r}: give HOST:PORT with a port in 1..65535")
    return host, int(port)


def initialize(
    coordinator: str | None = None,
    num_processes: int | None = None,
    process_id: int | None = None,
    *,
    auto: bool = False,
    heartbeat_timeout: float = DEFAULT_HEARTBEAT_TIMEOUT_S,
    timeout_s: float = DEFAULT_INIT_TIMEOUT_S,
) -> ProcessGroup:
    """Join a multi-process run through ``jax.distributed.initialize`` (before any JAX
    computation in this process).

    Args:
        coordinator: ``HOST:PORT`` of process 0's coordination service; with
            ``num_processes`` and ``process_id`` (the standard triple).
        auto: instead of the triple, let jax detect the cluster launcher's environment
            (SLURM, Open MPI, ...; ``jax.distributed.initialize()`` with no arguments).
        heartbeat_timeout: seconds without a sign of life after which process 0 declares
            another process dead.
        timeout_s: how long to wait for every process to join (and at each barrier).

    Returns:
        ``ProcessGroup`` (0 of 1 when neither the triple nor ``auto`` is given).

    Raises:
        ValueError: an incomplete or inconsistent triple.
        DistributedError: the coordinator could not be reached or not every process joined.
    """
    triple = (coordinator, num_processes, process_id)
    if not auto and all(v is None for v in triple):
        return ProcessGroup(heartbeat_timeout=heartbeat_timeout, timeout_s=timeout_s)
    if not auto and any(v is None for v in triple):
        raise ValueError(
            "--coordinator, --num-processes and --process-id go together; give all three "
            "(or --distributed under a cluster launcher, or --local-processes N)"
        )
    if auto and any(v is not None for v in triple):
        raise ValueError(
            "--distributed detects the cluster itself; do not combine it with "
            "--coordinator/--num-processes/--process-id"
        )
    if not auto:
        parse_coordinator(coordinator)
        if int(num_processes) < 1:
            raise ValueError(f"--num-processes={num_processes} must be >= 1")
        if not 0 <= int(process_id) < int(num_processes):
            raise ValueError(
                f"--process-id={process_id} must be in 0..{int(num_processes) - 1} "
                f"(--num-processes={num_processes})"
            )
    import jax

    # A dead worker must not take process 0 down with it (module docstring).
    jax.config.update("jax_enable_recoverability", True)
    # jax aborts a worker whose coordinator (process 0) died, with a C++ stack trace: filter
    # the worker's stderr so that this ends it with one line.
    if process_id is not None and int(process_id) != 0 and not _FILTERED[0]:
        _filter_stderr(int(process_id))
        _FILTERED[0] = True
    try:
        _initialize(jax, auto, coordinator, num_processes, process_id, timeout_s)
    except ValueError as exc:  # jax: nothing detected / bad values
        raise ValueError(f"jax.distributed.initialize: {_first_line(exc)}") from exc
    except Exception as exc:  # XlaRuntimeError: deadline exceeded, connection refused
        raise DistributedError(
            f"jax.distributed.initialize failed ({_first_line(exc)}); check --coordinator "
            "and that every process was started"
        ) from exc
    return ProcessGroup(jax.process_index(), jax.process_count(), heartbeat_timeout, timeout_s)


def _initialize(jax, auto, coordinator, num_processes, process_id, timeout_s):
    if auto:
        jax.distributed.initialize(initialization_timeout=int(timeout_s))
    else:
        jax.distributed.initialize(
            coordinator, int(num_processes), int(process_id),
            initialization_timeout=int(timeout_s),
        )


# The filter between a worker's stderr (fd 2: Python's and the C++ runtime's) and the real
# one. It passes every line on at once, except glog-style lines ("E1224 13:21:02.01 ..."), held
# (with their continuation lines) until a line of another kind shows they were a passing
# warning. When the worker ends after
# jax's fatal error of a lost coordination service (its check-failure stack trace and abort),
# the held lines and the trace are replaced by one line naming the sub-command and the chunk
# folder, which the worker announces on a line of its own (`announce_job`).
_FILTER = r"""
import re, sys
out = sys.stderr.buffer
cmd, proc, pdir = "jaxhsv", sys.argv[1], None
glog = re.compile(rb"^[EFWI]\d{4} \d\d:\d\d:\d\d")
held, fatal = [], False
for line in sys.stdin.buffer:
    if line.startswith(b"\0jaxhsv-job="):
        c, _, pdir = line[len(b"\0jaxhsv-job="):].rstrip(b"\n").decode(errors="replace").partition("\t")
        cmd = "jaxhsv " + c
        continue
    if fatal:
        continue
    if (b"detected fatal errors" in line or b"Check failure stack trace" in line
            or b"Failed to send RPC to coordination service" in line):
        fatal = True
        continue
    if glog.match(line) or (held and (line[:1] in b" \t:*@" or line.startswith(b"Additional"))):
        held.append(line)  # a glog line, or a continuation line of one
        continue
    out.write(b"".join(held) + line)
    held = []
    out.flush()
if fatal:
    kept = (f"the finished chunks are kept in {pdir}: rerun with --resume to compute the rest"
            if pdir else "rerun the command")
    out.write((f"{cmd}: error: process {proc}: lost the coordination service of process 0, "
               f"which died or cannot be reached; {kept}\n").encode())
else:
    out.write(b"".join(held))
out.flush()
"""


def _filter_stderr(process_id: int) -> None:
    """Route this worker's fd 2 through `_FILTER` (above), so that a dead process 0 ends it
    with one line instead of jax's C++ stack trace. Best effort: on any failure stderr stays as
    it is."""
    import subprocess
    import sys

    try:
        sys.stderr.flush()
        f = subprocess.Popen(
            [sys.executable, "-c", _FILTER, str(process_id)],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, start_new_session=True,
        )
        os.dup2(f.stdin.fileno(), 2)
        f.stdin.close()
    except OSError:
        return


def announce_job(command: str, pdir) -> None:
    """Tell this worker's stderr filter (if any) the sub-command and the chunk folder, for its
    one-line message."""
    import sys

    if _FILTERED[0]:
        sys.stderr.flush()
        os.write(2, b"\0jaxhsv-job=" + f"{command}\t{os.fspath(pdir)}".encode() + b"\n")


_FILTERED = [False]
