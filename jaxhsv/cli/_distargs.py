"""The multi-process options of ``jaxhsv database`` and ``jaxhsv envelope`` (docs/data.md) and
the steps both commands take with them: check them, start the local processes
(``--local-processes``), join the group, and turn a failed run into one line."""

import sys

from ..runtime import (
    DEFAULT_HEARTBEAT_TIMEOUT_S,
    DistributedError,
    ProcessGroup,
    chunk_progress,
    initialize,
    launch_local,
    parse_coordinator,
    strip_option,
)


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


def run_reporting_failures(command: str, fn, args) -> int:
    """``fn(args)``, with a failed, dead or hung process (`DistributedError`) as one line
    ``jaxhsv COMMAND: error: ...`` and exit status 1."""
    try:
        return fn(args)
    except DistributedError as exc:
        print(f"jaxhsv {command}: error: {exc}", file=sys.stderr)
        return 1


def launch_from_arguments(command: str, args, pdir, n_chunks: int) -> int:
    """``--local-processes N``: run this same command line as N processes on 127.0.0.1 (each
    ``--quiet``; this process shows the chunk count of ``pdir``) and return its exit status."""
    argv = strip_option(args.argv, "--local-processes")
    if "--quiet" not in argv:
        argv = [*argv, "--quiet"]  # the launcher shows the progress
    return launch_local(
        command,
        argv,
        args.local_processes,
        pdir=pdir,
        progress=chunk_progress(pdir, n_chunks, quiet=args.quiet),
        quiet=args.quiet,
    )
