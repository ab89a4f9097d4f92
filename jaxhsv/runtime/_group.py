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
    try:
        if auto:
            jax.distributed.initialize(initialization_timeout=int(timeout_s))
        else:
            jax.distributed.initialize(
                coordinator,
                int(num_processes),
                int(process_id),
                initialization_timeout=int(timeout_s),
            )
    except ValueError as exc:  # jax: nothing detected / bad values
        raise ValueError(f"jax.distributed.initialize: {_first_line(exc)}") from exc
    except Exception as exc:  # XlaRuntimeError: deadline exceeded, connection refused
        raise DistributedError(
            f"jax.distributed.initialize failed ({_first_line(exc)}); check --coordinator "
            "and that every process was started"
        ) from exc
    return ProcessGroup(jax.process_index(), jax.process_count(), heartbeat_timeout, timeout_s)
