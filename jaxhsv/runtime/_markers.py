"""Heartbeat and completion markers of the processes of a run, in the shared chunk folder.

Every process rewrites ``PDIR/process_III.json`` every `HEARTBEAT_INTERVAL_S` and marks it
``done`` (or ``error`` with its message) at the end. Process 0 watches the others' markers (also
while it computes its own share: a watchdog thread) and fails with one line naming the process
when one says ``error`` or has not changed for the heartbeat timeout; the other processes watch
process 0's marker the same way, so a dead process 0 ends every worker with one line too. The
silence is timed on the watching process's clock, so the hosts' clocks need not agree.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import threading
import time
import uuid

from . import _group
from ._group import DistributedError, ProcessGroup, _first_line
from ._io import atomic_write_text


HEARTBEAT_INTERVAL_S = 1.0  # ours: rewrite period of the process markers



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
        # The other processes watch process 0 the same way (a hung process 0; a dead one is
        # also reported by the coordination service, `_group._coordination_error`).
        g = self.group
        watch = _Watch(self.pdir, g, self.run_id)
        skip = (0,) if g.is_main else tuple(p for p in range(g.num_processes) if p != 0)
        while not self._stop.wait(HEARTBEAT_INTERVAL_S):
            self._write("running")
            if watch is not None:
                try:
                    watch.check(skip=skip)
                except DistributedError as exc:
                    if self._stop.is_set():
                        return  # the main thread is done; wait_for_all reports it
                    print(f"jaxhsv {self.command}: error: {exc}", file=sys.stderr, flush=True)
                    os._exit(1)

    def __enter__(self):
        _group.announce_job(self.command, self.pdir)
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
