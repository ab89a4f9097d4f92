"""Run the benchmark suite: ``python -m benchmarks.run [--quick] [--only TOPIC ...]``.

Discovers ``benchmarks/bench_*.py``; each module's ``run(quick)`` returns result rows. Prints a
table and writes ``benchmarks/results/<topic>.json`` (float64 unless a row says otherwise).
"""

import argparse
import importlib
import os
import pkgutil
import sys


os.environ.setdefault("JAX_ENABLE_X64", "1")

# jaxhsv before anything starts a JAX backend: its process-wide XLA flags (jaxhsv._compile.xla) are
# applied at import and only before the backend starts, which `machine_info` does (jax.devices).
# Imported later, the in-process rows would run without the flags a user who imports jaxhsv
# first gets.
import jaxhsv  # noqa: E402,F401,I001
import jax  # noqa: E402


jax.config.update("jax_enable_x64", True)

from benchmarks import _harness  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    p.add_argument("--only", nargs="*", help="topics to run (bench_<topic>.py)")
    p.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results"))
    args = p.parse_args(argv)
    here = os.path.dirname(__file__)
    topics = sorted(
        m.name[len("bench_"):] for m in pkgutil.iter_modules([here]) if m.name.startswith("bench_")
    )
    if args.only:
        topics = [t for t in topics if t in args.only]
    print("machine:", _harness.machine_info())
    for t in topics:
        mod = importlib.import_module(f"benchmarks.bench_{t}")
        print(f"\n== {t} ==", flush=True)
        rows = mod.run(quick=args.quick)
        _harness.print_table(rows)
        _harness.save(rows, os.path.join(args.out, f"{t}{'_quick' if args.quick else ''}.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
