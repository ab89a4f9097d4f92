"""The single-host launcher (``--local-processes N``): ``python -m jaxhsv ARGV`` as N processes
on 127.0.0.1, watched until they finish; a failed or killed process stops the others and
becomes one line."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

from ._group import DistributedError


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
