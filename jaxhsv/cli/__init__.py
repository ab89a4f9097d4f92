"""Command-line interface: a thin argparse layer over the public API (no physics here).

Each sub-command lives in its own module ``jaxhsv/cli/_<name>.py`` exposing
``add_parser(subparsers)`` (which registers the parser and sets ``func``). The CLI runs in
float64 and uses JAX's persistent compilation cache so repeated calls skip compilation.
"""

import argparse
import importlib
import importlib.util
import os
import sys


COMMANDS = [
    "vehicle",
    "forces",
    "modes",
    "trim",
    "linearize",
    "envelope",
    "uncertainty",
    "simulate",
    "database",
    "fit",
    "reproduce",
    "sensitivity",
]


def _configure_jax():
    os.environ.setdefault("JAX_ENABLE_X64", "1")
    import warnings

    import jax

    jax.config.update("jax_enable_x64", True)
    from jaxhsv import enable_compilation_cache

    # Every program is cached, however small (a CLI call runs dozens of small ones), and the
    # model's kernels are stored as exported programs beside them (jaxhsv/_compile/cache.py).
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        enable_compilation_cache()
    for w in caught:
        print(f"jaxhsv: warning: {str(w.message).removeprefix('jaxhsv: ')}", file=sys.stderr)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors: ``jaxhsv CMD: error: ... (see jaxhsv CMD --help)``
    and exit status 2, like the commands' own ValueErrors (no usage block)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from jaxhsv import __version__

    parser = _Parser(
        prog="jaxhsv",
        description="Differentiable flexible air-breathing hypersonic vehicle model (JAX).",
    )
    parser.add_argument("--version", action="version", version=f"jaxhsv {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        modname = f"jaxhsv.cli._{name}"
        if importlib.util.find_spec(modname) is None:
            continue  # sub-command not built yet
        importlib.import_module(modname).add_parser(sub)
    return parser


def main(argv=None) -> int:
    _configure_jax()
    parser = build_parser()
    args = parser.parse_args(argv)
    # The raw arguments, for sub-commands that start copies of themselves (--local-processes).
    args.argv = list(sys.argv[1:] if argv is None else argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # bad user input: clear message, no traceback
        print(f"jaxhsv {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file that cannot be read or written: one line, no traceback
        what = f"{exc.filename}: " if exc.filename else ""
        print(f"jaxhsv {args.command}: error: {what}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except ImportError as exc:  # a missing package: its name and install line, no traceback
        from ..runtime._deps import MissingDependencyError

        if not isinstance(exc, MissingDependencyError):
            raise
        print(f"jaxhsv {args.command}: error: {exc}", file=sys.stderr)
        return 1


def _distributed_active() -> bool:
    try:
        from jax._src import distributed

        return distributed.global_state.client is not None
    except Exception:  # private API moved: assume it may be, and exit the normal way
        return True


def entry() -> None:
    """The ``jaxhsv`` console script: ``main()``, then exit without the interpreter's teardown.

    Tearing down a process that holds XLA executables and thousands of traced objects is a
    noticeable share of a warm ``jaxhsv trim``; everything the command
    writes is written and flushed before ``main`` returns (files atomically, the persistent
    cache synchronously), so the process ends with ``os._exit`` after flushing stdout and
    stderr. ``JAXHSV_FAST_EXIT=0`` restores the normal exit, and a process in a
    ``jax.distributed`` group always exits normally (its shutdown talks to the coordinator).
    """
    import logging

    rc = main()
    if os.environ.get("JAXHSV_FAST_EXIT", "1") != "0" and not _distributed_active():
        try:
            sys.stdout.flush()
            sys.stderr.flush()
            logging.shutdown()
        finally:
            os._exit(rc)
    raise SystemExit(rc)
