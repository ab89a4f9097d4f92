"""Test configuration: float64 on (before jax is imported), headless matplotlib, and one
persistent XLA compilation cache shared by the pytest-xdist workers and the CLI subprocesses of a
run, so the large physics-model programs compile once per run (not once per process).
"""

import contextlib
import os
import pathlib


os.environ.setdefault("JAX_ENABLE_X64", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
_cache = os.environ.get(
    "JAXHSV_TEST_CACHE_DIR", str(pathlib.Path(__file__).resolve().parents[1] / ".jax_cache")
)
if _cache.lower() == "off":
    os.environ.setdefault("JAXHSV_CACHE_DIR", "off")
else:
    os.environ.setdefault("JAXHSV_CACHE_DIR", _cache)  # read by the CLI (jaxhsv.cli)

# LLVM O0 for every program the suite compiles: most of XLA:CPU's compile time is
# LLVM optimising the fused kernels, and the suite is compile-bound. The library already compiles
# its point programs this way (jaxhsv._compile.xla.point_options); this extends it to the tests' own
# jits, the vmapped and batched programs and the CLI subprocesses (they inherit XLA_FLAGS). The
# numbers agree with the default level to rounding (jaxhsv trim: 6e-15 relative);
# tests/test_fpm_golden.py::test_golden_at_default_optimisation_level checks the goldens in a
# subprocess at XLA's default level. JAXHSV_TEST_OPT_LEVEL=default runs the whole suite at it
# (and with the fusion emitters, below).
# Likewise XLA:CPU's classic kernel emitter, which jaxhsv gives only its point programs and its
# own batched physics-model programs (about half the compile time, slower vectorised kernels:
# jaxhsv/_compile/xla.py).
_SUITE_FLAGS = {"xla_backend_optimization_level": "--xla_backend_optimization_level=0",
                "xla_cpu_use_fusion_emitters": "--xla_cpu_use_fusion_emitters=false"}
if os.environ.get("JAXHSV_TEST_OPT_LEVEL", "0") != "default":
    os.environ["XLA_FLAGS"] = " ".join(
        [os.environ.get("XLA_FLAGS", "").strip()]
        + [f for k, f in _SUITE_FLAGS.items() if k not in os.environ.get("XLA_FLAGS", "")]
    ).strip()

import jaxhsv  # noqa: E402,F401,I001  (applies its XLA compile flag before any backend starts)
import jax  # noqa: E402
import pytest  # noqa: E402


jax.config.update("jax_enable_x64", True)
if _cache.lower() != "off":
    os.makedirs(_cache, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", _cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)


# Heaviest first (`make test` runs every test in one pytest-xdist run). xdist hands
# out work in collection order, so a 60-100 s test collected last leaves the other worker idle
# for its whole run; started first, it overlaps with the many short tests. Prefixes of node ids,
# roughly in decreasing cost measured on the 2-core machine (pytest --durations).
HEAVY_FIRST = (
    "tests/report/test_reproduce.py",
    "tests/test_install.py",
    "tests/runtime/test_distributed.py::test_fpm_envelope",
    "tests/analysis/test_eigen_sensitivity.py",
    "tests/analysis/test_design_study.py::test_quick_study_json",
    "tests/models/test_fpm_trim.py",
    "tests/models/test_fpm.py::test_gradients_wrt_vehicle_parameters",
    "tests/test_readme.py",
    "tests/analysis/test_analysis_example.py::test_lqr_tuning_example_fpm_default_model",
    "tests/report/test_report_flex.py",
    "tests/plotting/test_fpm_figures.py",
    "tests/runtime/test_distributed.py",
    "tests/models/test_fpm_golden.py",
    "tests/models/test_fpm.py",
    "tests/gas/test_gas_turn.py",
    "tests/cli/test_envelope_cli.py",
    "tests/cli/test_fpm_cli.py",
    "tests/propulsion/test_propulsion.py",
    "tests/structure/test_structure.py",
)


def pytest_collection_modifyitems(config, items):
    def rank(item):
        for i, prefix in enumerate(HEAVY_FIRST):
            if item.nodeid.startswith(prefix):
                return i
        return len(HEAVY_FIRST)

    items.sort(key=rank)  # stable: the order within each rank is pytest's own


# Opt-in compile profile of the suite: JAXHSV_TEST_COMPILE_LOG=DIR makes every pytest
# process append one JSON line per JAX tracing / lowering / XLA compile event (function name,
# seconds, the test that caused it) to DIR/compile-<pid>.jsonl; `python -m tests.compile_profile
# DIR` tables them per test and per function. CLI subprocesses are not covered (their time is in
# the test's duration). Off by default: nothing is registered.
_compile_log_dir = os.environ.get("JAXHSV_TEST_COMPILE_LOG")
_current_test = {"id": "<collection>"}

if _compile_log_dir:
    import json as _json

    os.makedirs(_compile_log_dir, exist_ok=True)
    _compile_log = open(os.path.join(_compile_log_dir, f"compile-{os.getpid()}.jsonl"), "a")

    def _record(event, duration, **kw):
        if not event.startswith("/jax/core/compile/"):
            return
        _compile_log.write(_json.dumps({"test": _current_test["id"], "event": event.rsplit("/", 1)[-1],
                                        "fun": str(kw.get("fun_name", "?")), "s": duration}) + "\n")
        _compile_log.flush()

    jax.monitoring.register_event_duration_secs_listener(_record)


def pytest_runtest_setup(item):
    _current_test["id"] = item.nodeid


@pytest.fixture(scope="session")
def fpm_model():
    """The physics-based model of the calibrated (default) vehicle, built once per test process
    and shared by every test that only evaluates it (equinox models are immutable). A test that
    needs another vehicle, or changes one, builds its own model."""
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.vehicle import calibrated_vehicle

    return PhysicsModel(calibrated_vehicle())


@pytest.fixture(scope="session")
def table7_trim(fpm_model):
    """``fpm_model``'s trim at the paper's Table 7 flight condition (Mach 8, 85,000 ft), once per
    test process; a trim that does not converge raises (``throw=True``) in every test using it."""
    from jaxhsv.analysis import trim

    return trim(fpm_model, mach=8.0, altitude=85000.0, throw=True)


@pytest.fixture
def count_traces():
    """``with count_traces("fun") as traces:`` collects one entry per JAX trace of the function
    named ``fun`` inside the block (a ``jax.monitoring`` listener, removed on exit): a test that
    a call reuses a compiled program instead of tracing the model again."""

    @contextlib.contextmanager
    def counting(fun_name):
        traces = []

        def listen(event, duration, **kw):
            if event == "/jax/core/compile/jaxpr_trace_duration" and kw.get("fun_name") == fun_name:
                traces.append(duration)

        jax.monitoring.register_event_duration_secs_listener(listen)
        try:
            yield traces
        finally:
            jax.monitoring.unregister_event_duration_listener(listen)

    return counting
