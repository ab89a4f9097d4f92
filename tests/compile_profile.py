"""Table the compile profile written by ``JAXHSV_TEST_COMPILE_LOG=DIR pytest ...`` (conftest.py):
``python -m tests.compile_profile DIR [--top N]`` prints the seconds of tracing, lowering and XLA
compilation per test and per function, heaviest first, and the functions compiled more than once
(the candidates for a shared program or a signature that changes for no reason)."""

import argparse
import collections
import glob
import json
import os


def load(directory):
    rows = []
    for path in glob.glob(os.path.join(directory, "compile-*.jsonl")):
        with open(path) as f:
            rows.extend(json.loads(line) for line in f if line.strip())
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("directory")
    ap.add_argument("--top", type=int, default=30)
    args = ap.parse_args(argv)
    rows = load(args.directory)
    if not rows:
        raise SystemExit(f"no compile-*.jsonl files in {args.directory}")
    events = sorted({r["event"] for r in rows})
    by_test = collections.defaultdict(lambda: collections.Counter())
    by_fun = collections.defaultdict(lambda: collections.Counter())
    count = collections.Counter()
    for r in rows:
        by_test[r["test"]][r["event"]] += r["s"]
        by_fun[r["fun"]][r["event"]] += r["s"]
        if r["event"] == "backend_compile_duration":
            count[r["fun"]] += 1
    total = collections.Counter()
    for c in by_test.values():
        total.update(c)
    print("total seconds: " + ", ".join(f"{e} {total[e]:.1f}" for e in events))
    for title, table in (("per test", by_test), ("per function", by_fun)):
        print(f"\n{title} (seconds; heaviest first)")
        print("  " + " ".join(f"{e.replace('_duration', ''):>16s}" for e in events) + "  name")
        for name, c in sorted(table.items(), key=lambda kv: -sum(kv[1].values()))[:args.top]:
            extra = f"  (x{count[name]})" if title == "per function" else ""
            print("  " + " ".join(f"{c[e]:16.1f}" for e in events) + f"  {name}{extra}")


if __name__ == "__main__":
    main()
