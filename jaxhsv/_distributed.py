"""Several processes sharing one chunked job (``jaxhsv database``, ``jaxhsv envelope``).

The work is a list of independent chunks, each written to ``OUT.partial/chunk_NNNNNN.npz`` as
it finishes. With ``N`` processes, process ``I`` computes the chunks ``k`` with
``k % N == I`` on its own devices (``jax.local_devices()``); process 0 prepares the folder,
waits until every process has finished, assembles the one result file (atomically) and removes
the folder. ``--resume`` skips every valid chunk whichever process wrote it. The folder must be
on a file system that every process sees (docs/data.md).

Processes meet through ``jax.distributed`` (the coordinator's key-value store: the run id,
which process 0 publishes once the folder is ready) and watch each other through the shared
folder: every process rewrites ``OUT.partial/process_III.json`` every
``HEARTBEAT_INTERVAL_S`` and marks it ``done`` (or ``error`` with its message) at the end.
Process 0 fails with one line naming the process as soon as a marker says ``error``, or when a
marker has not changed for ``heartbeat_timeout`` seconds (a killed or hung process), also while
it computes its own share (a watchdog thread), and never hangs. The coordinator client is
jax's own (``jax._src.distributed.global_state.client``: not public API, used for the
key-value store only).

jax's coordination service normally aborts every process (SIGABRT and a C++ stack trace) when
one task dies; we turn on ``jax_enable_recoverability`` so that a dead worker leaves process 0
alive to report it (measured with jax 0.10: without it process 0 aborts within a second of a
SIGKILLed peer). A worker whose coordinator (process 0) dies is still aborted by jax; the
``--local-processes`` launcher turns that into one line too.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid

from ._io import atomic_write_text


HEARTBEAT_INTERVAL_S = 1.0  # ours: rewrite period of the process markers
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


# --- markers: heartbeat and completion of every process ------------------------------------


def marker_path(pdir, process_id: int) -> str:
    return os.path.join(os.fspath(pdir), f"process_{int(process_id):03d}.json")


class Marker:
    """This process's marker file: a heartbeat thread while running, then ``done``/``error``.

    Use as a context manager around the chunk loop; ``stats`` (JSON-able) goes into the final
    marker for process 0 to sum up.
    """

    def __init__(self, pdir, group: ProcessGroup, run_id: str, command: str = "jaxhsv"):
        self.pdir, self.command = pdir, command
        self.path = marker_path(pdir, group.process_id)
        self.group, self.run_id = group, run_id
        self.beat = 0
        self.stats = {}
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = None

    def _write(self, state, message=None):
        with self._lock:
            self.beat += 1
            doc = {
                "run": self.run_id,
                "process_id": self.group.process_id,
                "num_processes": self.group.num_processes,
                "state": state,
                "beat": self.beat,
                "host": socket.gethostname(),
                "pid": os.getpid(),
                "stats": self.stats,
            }
            if message:
                doc["message"] = message
            with contextlib.suppress(OSError):  # a missed beat is not fatal; many are
                atomic_write_text(self.path, json.dumps(doc))

    def _loop(self):
        # Process 0 also watches the others while it computes its own share, so a dead worker
        # ends the run after heartbeat_timeout, not after process 0's whole share: the main
        # thread may be inside XLA, so the watchdog ends the process itself (os._exit; the
        # finished chunks stay for --resume).
        watch = _Watch(self.pdir, self.group, self.run_id) if self.group.is_main else None
        while not self._stop.wait(HEARTBEAT_INTERVAL_S):
            self._write("running")
            if watch is not None:
                try:
                    watch.check(skip=(0,))
                except DistributedError as exc:
                    if self._stop.is_set():
                        return  # the main thread is done; wait_for_all reports it
                    print(f"jaxhsv {self.command}: error: {exc}", file=sys.stderr, flush=True)
                    os._exit(1)

    def __enter__(self):
        if self.group.distributed:
            self._write("running")
            self._thread = threading.Thread(target=self._loop, daemon=True, name="jaxhsv-heartbeat")
            self._thread.start()
        return self

    def __exit__(self, et, ev, tb):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self.group.distributed:
            if et is None:
                self._write("done")
            else:
                self._write("error", f"{et.__name__}: {_first_line(ev)}")
        return False


def read_marker(pdir, process_id):
    try:
        with open(marker_path(pdir, process_id)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


class _Watch:
    """Process 0's view of the other processes' markers (``check`` raises on a failed or
    silent one; the silence is timed on process 0's clock, so the hosts' clocks need not
    agree)."""

    def __init__(self, pdir, group: ProcessGroup, run_id: str):
        self.pdir, self.group, self.run_id = pdir, group, run_id
        self.last = {p: (None, time.monotonic()) for p in range(group.num_processes)}

    def check(self, skip=()) -> dict:
        """The ``done`` markers by process; raises ``DistributedError`` as described."""
        n, pdir, done = self.group.num_processes, self.pdir, {}
        for p in range(n):
            if p in skip:
                continue
            m = read_marker(pdir, p)
            if m is not None and m.get("run") != self.run_id:
                m = None  # a marker of an earlier run
            key = None if m is None else (m.get("beat"), m.get("state"))
            if m is not None and m.get("state") == "error":
                raise DistributedError(
                    f"process {p} of {n} failed: {m.get('message', '?')}; the finished chunks "
                    f"are kept in {pdir}: fix the cause and rerun with --resume"
                )
            if m is not None and m.get("state") == "done":
                done[p] = m
                continue
            now = time.monotonic()
            if key != self.last[p][0]:
                self.last[p] = (key, now)
            elif now - self.last[p][1] > self.group.heartbeat_timeout:
                seen = "no marker" if m is None else f"marker unchanged ({marker_path(pdir, p)})"
                raise DistributedError(
                    f"process {p} of {n} stopped: {seen} for "
                    f"{self.group.heartbeat_timeout:.0f} s, so it died or hung; the finished "
                    f"chunks are kept in {pdir}: rerun with --resume to compute the rest"
                )
        return done


def wait_for_all(
    pdir, group: ProcessGroup, run_id: str, *, poll_s: float = 0.2, on_poll=None
) -> list[dict]:
    """Process 0: block until every process's marker says ``done`` for ``run_id``; returns the
    markers (process order).

    Raises:
        DistributedError: a marker says ``error`` (its message is passed on), or one has not
            changed for ``group.heartbeat_timeout`` seconds (process 0's clock: no reliance on
            the hosts' clocks agreeing).
    """
    watch = _Watch(pdir, group, run_id)
    while True:
        done = watch.check()
        if len(done) == group.num_processes:
            return [done[p] for p in range(group.num_processes)]
        if on_poll is not None:
            on_poll()
        time.sleep(poll_s)


def new_run_id(group: ProcessGroup) -> str:
    """One id for this run, the same on every process (process 0 draws it)."""
    return group.broadcast("run_id", uuid.uuid4().hex if group.is_main else None)


def clean_partial(pdir, keep=()):
    """Remove the chunk, marker and temporary files of an earlier run from ``pdir``."""
    import glob

    for pattern in ("chunk_*.npz", "process_*.json", ".tmp-*", "manifest.json"):
        for f in glob.glob(os.path.join(os.fspath(pdir), pattern)):
            if os.path.basename(f) not in keep:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(f)


# --- the single-host launcher (--local-processes N) ----------------------------------------


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def strip_option(argv, name, nargs=1):
    """``argv`` without ``name`` and its ``nargs`` values (``--name V`` or ``--name=V``)."""
    out, skip = [], 0
    for a in argv:
        if skip:
            skip -= 1
        elif a == name:
            skip = nargs
        elif not a.startswith(name + "="):
            out.append(a)
    return out


def _describe_exit(code) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    if code == 134:
        return "was aborted by jax.distributed (exit 134: its coordinator or a peer died)"
    return f"exited with status {code}"


def _last_error_line(log) -> str | None:
    try:
        with open(log, errors="replace") as f:
            lines = [ln.strip() for ln in f.read().splitlines()[-50:]]
    except OSError:
        return None
    for ln in reversed(lines):
        if ": error: " in ln and ln.startswith("jaxhsv "):
            return ln
    return None


def launch_local(command: str, argv, n: int, *, pdir, progress=None, quiet=False) -> int:
    """Run ``python -m jaxhsv ARGV`` as ``n`` processes on 127.0.0.1 and watch them.

    Each child gets ``--coordinator 127.0.0.1:PORT --num-processes n --process-id i`` (a free
    port; the coordinator binds to 127.0.0.1 only); their output goes to log files. When every
    child exits 0, process 0's standard output is printed and 0 returned. As soon as one exits
    otherwise, the others are stopped (SIGKILL) and one line says
    which failed and how (``DistributedError``); a child's own ``error:`` line is passed on with
    its exit status 2 (bad input found late).

    Args:
        command: the sub-command (for messages).
        argv: the sub-command's arguments without ``--local-processes``.
        pdir: the ``OUT.partial`` folder (for the progress count and messages).
        progress: optional callable run every poll (a progress bar from the chunk files).
    """
    port = free_port()
    logdir = tempfile.mkdtemp(prefix=f"jaxhsv-{command}-")
    env = dict(os.environ, PYTHONUNBUFFERED="1", JAX_COORDINATOR_BIND_ADDRESS=f"127.0.0.1:{port}")
    procs, outs, logs = [], [], []
    try:
        for i in range(n):
            out = os.path.join(logdir, f"process_{i}.out")
            log = os.path.join(logdir, f"process_{i}.log")
            cmd = [
                sys.executable,
                "-m",
                "jaxhsv",
                *argv,
                "--coordinator",
                f"127.0.0.1:{port}",
                "--num-processes",
                str(n),
                "--process-id",
                str(i),
            ]
            with open(out, "wb") as fo, open(log, "wb") as fe:
                procs.append(
                    subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env, stdin=subprocess.DEVNULL)
                )
            outs.append(out)
            logs.append(log)
        if not quiet:
            print(
                f"jaxhsv {command}: {n} process{'es' if n != 1 else ''} on 127.0.0.1:{port} "
                f"(logs in {logdir})",
                file=sys.stderr,
                flush=True,
            )
        while True:
            codes = [p.poll() for p in procs]
            if any(c not in (None, 0) for c in codes[1:]):
                break  # a worker failed or died
            if codes[0] is not None and codes[0] != 0 and None in codes[1:]:
                break  # process 0 failed or died while others still run
            if codes[0] is not None and (codes[0] == 0 or None not in codes[1:]):
                # Process 0 finished (it writes the result only when every process is done):
                # pass on its output and exit status (envelope: 1 where no point trimmed).
                for p in procs[1:]:
                    with contextlib.suppress(subprocess.TimeoutExpired):
                        p.wait(timeout=30)
                _stop(procs)
                if progress is not None and not quiet and codes[0] == 0:
                    progress(final=True)
                    sys.stderr.write("\n")
                with open(outs[0], errors="replace") as f:
                    sys.stdout.write(f.read())
                sys.stdout.flush()
                msg = _last_error_line(logs[0]) if codes[0] else None
                if msg:
                    print(msg, file=sys.stderr)
                _rmtree(logdir)
                return codes[0]
            if progress is not None:
                progress()
            time.sleep(0.1)
        if progress is not None and not quiet:
            sys.stderr.write("\n")  # end the progress line before the message
        time.sleep(0.5)  # let a cascade (jax aborting the peers of a dead process) settle
        codes = [p.poll() for p in procs]
        failed = [(i, c) for i, c in enumerate(codes) if c not in (None, 0)]
        _stop(procs)
        for i, _ in failed:
            msg = _last_error_line(logs[i])
            if msg is not None and codes[i] == 2:
                print(msg, file=sys.stderr)
                return 2
        what = "; ".join(f"process {i} of {n} {_describe_exit(c)}" for i, c in failed)
        first = next((m for m in (_last_error_line(logs[i]) for i, _ in failed) if m), None)
        raise DistributedError(
            f"{what}{' (' + first + ')' if first else ''}; the others were stopped; logs in "
            f"{logdir}; the finished chunks are kept in {pdir}: rerun with --resume to compute "
            "the rest"
        )
    except BaseException:
        _stop(procs)
        raise


def _stop(procs):
    # SIGKILL, not SIGTERM: a SIGTERMed process 0 ran on until a 5 s grace ran out (measured:
    # 5.9 s from a worker's death to the launcher's exit, 0.9 s with SIGKILL; jax.distributed
    # installs a SIGTERM handler for preemption). Chunks are written atomically, so a kill loses
    # at most the chunk in progress (its temporary file is removed on --resume).
    for p in procs:
        if p.poll() is None:
            with contextlib.suppress(OSError):
                p.kill()
    for p in procs:
        p.wait()


def _rmtree(d):
    import shutil

    shutil.rmtree(d, ignore_errors=True)


# --- CLI glue shared by the sub-commands ----------------------------------------------------


def add_arguments(parser):
    """The multi-process options of ``jaxhsv database`` and ``jaxhsv envelope``."""
    g = parser.add_argument_group(
        "multi-process (docs/data.md)",
        "Split the chunks over several processes (jax.distributed). OUT.partial must be on a "
        "file system every process sees; process 0 writes the result.",
    )
    g.add_argument(
        "--coordinator",
        metavar="HOST:PORT",
        help="process 0's address (jax.distributed.initialize); with "
        "--num-processes and --process-id",
    )
    g.add_argument("--num-processes", type=int, metavar="N", help="number of processes")
    g.add_argument("--process-id", type=int, metavar="I", help="this process, 0..N-1")
    g.add_argument(
        "--distributed",
        action="store_true",
        help="take the three from the cluster launcher's environment (SLURM, "
        "Open MPI, ...; jax's auto-detection)",
    )
    g.add_argument(
        "--local-processes",
        type=int,
        metavar="N",
        help="start N processes on 127.0.0.1 and wait for them (single host)",
    )
    g.add_argument(
        "--heartbeat-timeout",
        type=float,
        default=DEFAULT_HEARTBEAT_TIMEOUT_S,
        metavar="S",
        help="seconds without a sign of life before a process is declared dead "
        f"(default {DEFAULT_HEARTBEAT_TIMEOUT_S:g})",
    )


def check_arguments(args):
    """Validate the multi-process options (ValueError with one clear line)."""
    import math

    t = args.heartbeat_timeout
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"--heartbeat-timeout={t} must be a finite number > 0 [s]")
    triple = (args.coordinator, args.num_processes, args.process_id)
    if args.local_processes is not None:
        if args.local_processes < 1:
            raise ValueError(f"--local-processes={args.local_processes} must be >= 1")
        if args.distributed or any(v is not None for v in triple):
            raise ValueError(
                "--local-processes starts its own processes; do not combine it "
                "with --coordinator/--num-processes/--process-id/--distributed"
            )
    if args.coordinator is not None:
        parse_coordinator(args.coordinator)
    if args.num_processes is not None and args.num_processes < 1:
        raise ValueError(f"--num-processes={args.num_processes} must be >= 1")
    if (
        args.process_id is not None
        and args.num_processes is not None
        and not 0 <= args.process_id < args.num_processes
    ):
        raise ValueError(
            f"--process-id={args.process_id} must be in 0..{args.num_processes - 1}"
            f" (--num-processes={args.num_processes})"
        )
    if args.process_id is not None and args.process_id < 0:
        raise ValueError(f"--process-id={args.process_id} must be >= 0")
    if not args.distributed and any(v is not None for v in triple) and None in triple:
        raise ValueError(
            "--coordinator, --num-processes and --process-id go together; give "
            "all three (or --distributed, or --local-processes N)"
        )
    if args.distributed and any(v is not None for v in triple):
        raise ValueError(
            "--distributed detects the cluster itself; do not combine it with "
            "--coordinator/--num-processes/--process-id"
        )


def group_from_arguments(args) -> ProcessGroup:
    """``initialize`` from the CLI options (after ``check_arguments``)."""
    return initialize(
        args.coordinator,
        args.num_processes,
        args.process_id,
        auto=args.distributed,
        heartbeat_timeout=args.heartbeat_timeout,
    )


def chunk_progress(pdir, total_chunks, quiet=False, stream=None):
    """A poll callback printing how many of ``total_chunks`` chunk files exist in ``pdir``."""
    import glob

    stream = stream or sys.stderr
    state = {"last": -1, "t": 0.0}

    def poll(final=False):
        if quiet:
            return
        now = time.monotonic()
        if now - state["t"] < 1.0 and not final:
            return
        state["t"] = now
        k = total_chunks if final else len(glob.glob(os.path.join(os.fspath(pdir), "chunk_*.npz")))
        if k != state["last"]:
            state["last"] = k
            stream.write(f"\r{k}/{total_chunks} chunks on disk  ")
            stream.flush()

    return poll
