"""Generate docs/performance.md from the benchmark results, or check that it is current.

``python -m benchmarks.docs`` writes the page: one section per ``benchmarks/results/<topic>.json``
(the current numbers, the machine and load of the run that wrote them, the command that
reproduces them, each row's baseline and ratio), then the hand-written design notes
(``docs/performance_notes.md``) verbatim, less a leading HTML comment. ``python -m benchmarks.docs --check`` writes nothing
and exits 1, naming the sections that differ, when the page is not what the results and the
notes give, so the page cannot drift from the data. ``--results DIR``, ``--notes PATH`` and
``--page PATH`` point it elsewhere (the tests use temporary copies).

The page depends only on the results files and the notes: no clock, no machine state, no
imports of jax, so the check is fast and gives the same answer everywhere.
"""

import argparse
import glob
import json
import os
import sys
import tempfile


HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RESULTS = os.path.join(HERE, "results")
PAGE = os.path.join(ROOT, "docs", "performance.md")
NOTES = os.path.join(ROOT, "docs", "performance_notes.md")

#: Topics in page order, with a title and what the benchmark measures. A results file of a topic
#: not listed here gets a section too (after these, by name).
TOPICS = {
    "compile": (
        "Compile time and whole commands",
        "Every public program in a fresh process (benchmarks/bench_compile.py): jaxpr equations, "
        "StableHLO lines, trace and XLA compile seconds, best run time, peak RSS. Whole commands "
        "(`jaxhsv trim` / `linearize`, the README example, `jaxhsv reproduce --quick`) as wall "
        "time and peak RSS; cold = empty persistent compilation cache."),
    "research": (
        "Programs researchers compose",
        "`jax.jit`, `jax.jacfwd` and `jax.grad` of trim -> linearize -> max Re eig on the physics "
        "model as a user writes them, each in a fresh process with the compilation cache off "
        "(first call = trace + lower + compile + run), with XLA's defaults and with "
        "`jaxhsv.fast_compile_options()`; `jaxhsv sensitivity` cold and warm."),
    "fpm": (
        "Throughput of the vmapped physics model",
        "`jit(vmap(forces))` and `jaxhsv.chunked_vmap` over random Table 1 points, float64 and "
        "float32, against a Python loop of the jitted single point; FLOP per point by XLA's "
        "cost analysis and the share of a matmul peak measured in the same run."),
    "analysis": (
        "Trim, linearisation and rollouts",
        "Single and batched trims against SciPy's fsolve loop, the linearisation against central "
        "differences, batched rollouts against solve_ivp, gradients through rollouts against the "
        "rollout alone (Parker's COM and the physics model)."),
    "envelope": (
        "Linear-model envelope",
        "`trim_envelope` + linear models, poles, modes and zeros of the physics model over a "
        "Mach x altitude grid, as a library call and as `jaxhsv envelope` (cold)."),
    "data": (
        "Database generation and fitting",
        "`jaxhsv.data.generate` (evaluation, chunk files, assembly with checksum) and the COM "
        "fits (optax L-BFGS against exact least squares)."),
    "gas": (
        "Gas-dynamics kernels",
        "Oblique shocks, the signed turn and its gradient over 10^6 points against pygasflow."),
    "propulsion": (
        "Scramjet engine",
        "The vmapped quasi-1-D engine against a loop of the jitted single point."),
    "atmosphere": (
        "Atmosphere",
        "US-76 properties over 10^6 altitudes against ambiance."),
    "structure": (
        "Beam modes",
        "Vmapped assumed-modes frequencies (and their gradient) of random non-uniform beams "
        "against a NumPy assembly + `scipy.linalg.eigh` loop, at two XLA:CPU pool sizes (the "
        "pool deadlock of batched LAPACK calls: \"Notes: threads\" below)."),
    "uncertainty": (
        "Uncertainty sweeps",
        "Trim, linear model and eigenvalues over a batch of vehicles: the user's "
        "`jit(vmap(...))`, `vehicle_sweep` and `jaxhsv uncertainty`, first calls in fresh "
        "processes."),
}

#: Topics that get a section even without a results file (saying how to produce it).
EXPECTED = ("compile", "research", "fpm", "analysis", "envelope", "data", "gas", "propulsion",
            "atmosphere", "structure")

#: Columns every table may have, in order: (row key, header, format). A column appears when
#: at least one row of the file has a value for it.
COLUMNS = [
    ("n", "n", "int"),
    ("jaxpr_eqns", "jaxpr eqns", "int"),
    ("stablehlo_lines", "StableHLO lines", "int"),
    ("trace_s", "trace", "s"),
    ("compile_s", "compile", "s"),
    ("first_call_s", "first call", "s"),
    ("run_s", "run", "s"),
    ("wall_s", "wall", "s"),
    ("throughput_per_s", "per second", "rate"),
    ("peak_rss_mb", "peak RSS", "mb"),
]

#: Topic-specific columns, after the common ones and before the baseline.
EXTRA_COLUMNS = {
    "compile": [("ratio_to_forward", "run / forward", "x"), ("compiler_options", "options", "text")],
    "research": [("load_avg_1min", "load", "load")],
    "fpm": [("dtype", "dtype", "text"), ("chunk_size", "chunk", "int"),
            ("flops_per_point", "FLOP / point", "int"),
            ("fraction_of_peak", "of matmul peak", "pct"),
            ("meets_throughput_target", ">= 3e5/s and <= 20 kFLOP", "bool")],
    "analysis": [("converged", "converged", "text"), ("grad_over_rollout", "grad / rollout", "x"),
                 ("dt", "dt", "text")],
    "envelope": [("converged_share", "converged", "pct")],
    "data": [("model", "model", "text"), ("file_mb", "file", "mb")],
    "structure": [("intra_op_threads", "pool threads", "int")],
    "uncertainty": [("load_avg_1min", "load", "load")],
}

#: Row fields listed as notes under a table.
NOTE_KEYS = [("note", "note"), ("includes", "includes"), ("command", "command"),
             ("error", "error")]

#: Row fields that hold a load average.
LOAD_KEYS = ("load_avg_1min", "load_avg_1min_before", "load_before", "load_after")


def _sig(v):
    """Three significant digits, trailing zeros kept (4.00, 18.0, 0.382), thousands grouped."""
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    return f"{v:#.3g}".rstrip(".")


def _fmt(v, kind):
    if v is None or v == "":
        return "–"
    if kind == "bool" or isinstance(v, bool):
        return "yes" if v else "**no**"
    if kind == "text":
        return str(v)
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    v = float(v)
    if kind == "int":
        return f"{v:,.0f}"
    if kind == "s":
        a = abs(v)
        if a >= 1.0:
            return f"{_sig(v)} s"
        if a >= 1e-3:
            return f"{_sig(v * 1e3)} ms"
        return f"{_sig(v * 1e6)} µs"
    if kind == "rate":
        return _sig(v) if v < 1e4 else f"{v:.3e}".replace("e+0", "e").replace("e+", "e")
    if kind == "mb":
        return f"{v:,.0f} MB" if v >= 10 else f"{v:.2g} MB"
    if kind == "x":
        return f"{_sig(v)}x"
    if kind == "pct":
        return f"{100 * v:.3g} %"
    if kind == "load":
        return f"{v:.2f}"
    return f"{v:.4g}"


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return out


def load_results(results_dir):
    """``{topic: payload}`` for every ``<topic>.json`` in ``results_dir`` (quick runs left out)."""
    out = {}
    for path in sorted(glob.glob(os.path.join(results_dir, "*.json"))):
        topic = os.path.basename(path)[:-len(".json")]
        if topic.endswith("_quick"):
            continue
        with open(path) as f:
            out[topic] = json.load(f)
    return out


def _machine_line(m):
    parts = []
    if m.get("cpu_count") is not None:
        parts.append(f"{m['cpu_count']} CPU cores")
    if m.get("devices"):
        parts.append("devices " + ", ".join(m["devices"]))
    if m.get("platform"):
        parts.append(m["platform"])
    soft = [f"Python {m['python']}"] if m.get("python") else []
    soft += [f"{k} {m[k]}" for k in ("jax", "jaxlib") if m.get(k)]
    if "x64" in m:
        soft.append("float64 " + ("on" if m["x64"] else "off"))
    line = "Machine: " + "; ".join(parts)
    if soft:
        line += "; " + ", ".join(soft)
    flags = m.get("xla_flags")
    line += f"; XLA_FLAGS `{flags}`" if flags else "; XLA_FLAGS empty"
    if "jaxhsv_xla_flags_applied" in m:
        line += (" (jaxhsv's process-wide flags applied)" if m["jaxhsv_xla_flags_applied"]
                 else " (jaxhsv's process-wide flags **not** applied)")
    if m.get("time"):
        line += f". Written {m['time']}."
    return line


def _loads(payload):
    vals = [r[k] for r in payload.get("results", []) for k in LOAD_KEYS
            if isinstance(r.get(k), (int, float)) and not isinstance(r.get(k), bool)]
    m = payload.get("machine", {})
    if isinstance(m.get("load_avg_1min"), (int, float)):
        vals.append(m["load_avg_1min"])
    return vals


def _load_line(payload):
    vals = _loads(payload)
    if not vals:
        return "Load: not recorded in this file."
    lo, hi = min(vals), max(vals)
    span = f"{lo:.2f}" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f}–{hi:.2f}"
    return (f"Load: 1-minute load average {span} during the run "
            f"({payload.get('machine', {}).get('cpu_count', '?')} cores).")


def _title(topic):
    return TOPICS.get(topic, (topic.replace("_", " ").capitalize(), ""))[0]


def _heading(topic):
    return f"## {topic}: {_title(topic)}"


def topic_section(topic, payload):
    """The Markdown lines of one topic's section (``payload`` None: no results file)."""
    title, what = TOPICS.get(topic, (_title(topic), ""))
    cmd = f"`python -m benchmarks.run --only {topic}`"
    lines = [_heading(topic), ""]
    if what:
        lines += [what, ""]
    if payload is None:
        return lines + [f"No results yet: {cmd} writes `benchmarks/results/{topic}.json`.", ""]
    rows = payload.get("results", [])
    lines += [f"Command: {cmd} (`benchmarks/results/{topic}.json`).",
              "", _machine_line(payload.get("machine", {})), "", _load_line(payload), ""]
    cols = [c for c in COLUMNS + EXTRA_COLUMNS.get(topic, [])
            if any(r.get(c[0]) is not None for r in rows)]
    has_base = any(r.get("baseline") is not None for r in rows)
    has_target = any(r.get("target") for r in rows)
    header = ["row"] + [h for _, h, _ in cols]
    if has_base:
        header += ["baseline", "ratio"]
    if has_target:
        header += ["target", "met"]
    baselines, body, notes = [], [], []
    for r in rows:
        cells = [f"`{r.get('name', '?')}`"] + [_fmt(r.get(k), kind) for k, _, kind in cols]
        if has_base:
            b = r.get("baseline")
            if b is None:
                cells += ["–", "–"]
            else:
                if b not in baselines:
                    baselines.append(b)
                tag = f"b{baselines.index(b) + 1}"
                cell = f"{tag}: {_fmt(r.get('baseline_s'), 's')}"
                if r.get("same_work") is False:
                    cell += " (other work)"
                cells += [cell, _fmt(r.get("ratio"), "x")]
        if has_target:
            met = r.get("meets_target")
            cells += [r.get("target") or "–", "–" if met is None else _fmt(met, "bool")]
        body.append(cells)
        for key, label in NOTE_KEYS:
            if r.get(key):
                val = r[key] if not isinstance(r[key], list) else "; ".join(map(str, r[key]))
                notes.append(f"- `{r.get('name', '?')}`, {label}: {val}")
    lines += _table(header, body) + [""]
    if has_base:
        lines += ["Ratio = baseline time / our time (above 1: ours is faster). Baselines:", ""]
        lines += [f"- b{i + 1}: {b}" for i, b in enumerate(baselines)] + [""]
    if notes:
        lines += ["Row notes:", ""] + notes + [""]
    return lines


def _targets_section(results, topics):
    body = []
    for t in topics:
        for r in (results.get(t) or {}).get("results", []):
            if r.get("target"):
                met = r.get("meets_target")
                body.append([t, f"`{r.get('name', '?')}`", r["target"],
                             "–" if met is None else _fmt(met, "bool")])
    lines = ["## Targets", ""]
    if not body:
        return lines + ["No row has a target.", ""]
    missed = sum(1 for b in body if b[3] == "**no**")
    lines += [f"{len(body)} rows have a target; {missed} missed. Each row's numbers are in its "
              "topic's section below.", ""]
    return lines + _table(["topic", "row", "target", "met"], body) + [""]


def _runs_section(results, topics):
    body = []
    for t in topics:
        p = results.get(t)
        if p is None:
            body.append([t, "no results file", "–", "–"])
            continue
        m = p.get("machine", {})
        vals = _loads(p)
        load = "–" if not vals else (f"{min(vals):.2f}" if f"{min(vals):.2f}" == f"{max(vals):.2f}"
                                     else f"{min(vals):.2f}–{max(vals):.2f}")
        body.append([t, m.get("time", "–"),
                     f"{m.get('cpu_count', '?')} cores, {', '.join(m.get('devices', [])) or '?'}",
                     load])
    return (["## Runs", "",
             "When and where each results file was written. Timings from different runs (or "
             "different machines) are not comparable with each other; compare within a table, "
             "where a ratio's two sides come from the same run.", ""]
            + _table(["topic", "written", "machine", "load"], body) + [""])


def topics_in_order(results):
    """The page's topics: those with results or expected, in ``TOPICS`` order, then the rest."""
    known = [t for t in TOPICS if t in results or t in EXPECTED]
    return known + sorted(t for t in results if t not in TOPICS)


def render(results, notes_text):
    """The whole page from ``results`` (``load_results``) and the notes' text."""
    topics = topics_in_order(results)
    present = [t for t in topics if t in results]
    lines = [
        "<!-- Generated by `python -m benchmarks.docs` from benchmarks/results/*.json and "
        "docs/performance_notes.md. Do not edit: edit the notes or re-run the benchmarks, then "
        "regenerate; `python -m benchmarks.docs --check` fails when this page is stale. -->",
        "",
        "# Performance",
        "",
        "The current benchmark numbers, one section per results file, then design notes: what "
        "was tried for compile time, run time and throughput, and why it was kept or dropped. "
        "Re-run a topic with `python -m benchmarks.run --only TOPIC`, then "
        "`python -m benchmarks.docs` to regenerate this page.",
        "",
    ]
    lines += _runs_section(results, topics)
    lines += _targets_section(results, present)
    for t in topics:
        lines += topic_section(t, results.get(t))
    page = "\n".join(lines).rstrip("\n") + "\n"
    notes = notes_text.strip()
    if notes.startswith("<!--") and "-->" in notes:  # the notes file's own editing hint
        notes = notes[notes.index("-->") + 3:].strip()
    return page + ("\n" + notes + "\n" if notes else "")


def sections(text):
    """``[(heading, body)]`` of a page, split at its ``## `` headings (first: the preamble)."""
    out, head, body = [], "(top of the page)", []
    for line in text.splitlines():
        if line.startswith("## "):
            out.append((head, "\n".join(body)))
            head, body = line, []
        else:
            body.append(line)
    out.append((head, "\n".join(body)))
    return out


def differences(expected, actual):
    """Human-readable list of the sections where ``actual`` differs from ``expected``."""
    exp, act = sections(expected), sections(actual)
    act_d = dict(act)
    exp_heads = [h for h, _ in exp]
    out = []
    for h, b in exp:
        if h not in act_d:
            out.append(f"section missing from the page: {h}")
        elif act_d[h] != b:
            out.append(f"section differs: {h}")
    out += [f"section not in the results or notes: {h}" for h, _ in act if h not in exp_heads]
    if not out and [h for h, _ in act] != exp_heads:
        out.append("sections are in a different order")
    if not out and expected != actual:
        out.append("whitespace differs")
    return out


def _write_atomic(path, text):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.docs",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if the page differs from what the results give")
    p.add_argument("--results", default=RESULTS, help="folder of <topic>.json results")
    p.add_argument("--notes", default=NOTES, help="hand-written notes included verbatim")
    p.add_argument("--page", default=PAGE, help="the generated page")
    args = p.parse_args(argv)
    if not os.path.isdir(args.results):
        p.error(f"--results: {args.results!r} is not a folder")
    if not os.path.isfile(args.notes):
        p.error(f"--notes: {args.notes!r} is not a file")
    with open(args.notes, encoding="utf-8") as f:
        notes = f.read()
    text = render(load_results(args.results), notes)
    if args.check:
        try:
            with open(args.page, encoding="utf-8") as f:
                current = f.read()
        except FileNotFoundError:
            print(f"{args.page}: missing; run `python -m benchmarks.docs`", file=sys.stderr)
            return 1
        diff = differences(text, current)
        if diff:
            print(f"{args.page} is not what {args.results} and {args.notes} give:",
                  file=sys.stderr)
            for d in diff:
                print(f"  {d}", file=sys.stderr)
            print("run `python -m benchmarks.docs` to regenerate it", file=sys.stderr)
            return 1
        print(f"{args.page} is current")
        return 0
    _write_atomic(args.page, text)
    print(f"wrote {args.page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
