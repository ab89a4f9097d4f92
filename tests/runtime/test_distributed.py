"""Multi-process generation on jax.distributed: several local processes give
the arrays of one process; a SIGKILLed worker makes the run fail with one line within a bounded
time, and --resume then gives the same arrays again; chunked envelopes equal one call.

Cheap models (Parker's COM) where the point is the plumbing; the physics-model envelope under
two processes is in the slow part. Every process is a real `python -m jaxhsv` (jax.distributed
must be initialised before JAX computes anything, so not inside pytest's process).
"""

import glob
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from jaxhsv import runtime as dist
from jaxhsv.analysis import linearize_envelope, linearize_envelope_chunked
from jaxhsv.models.registry import get_model


DB = ["database", "--preset", "table1", "--model", "parker-com", "--quiet", "--json"]
ENV = [
    "envelope",
    "--model",
    "parker-com",
    "--mach",
    "6",
    "9",
    "--altitude-ft",
    "75000",
    "100000",
    "--json",
]  # Mach 6 at 100,000 ft does not trim: a failure in the grid
# One xdist worker runs these one after another: each starts two or three jaxhsv processes,
# and the timing bounds assume they are not competing with each other.
pytestmark = pytest.mark.xdist_group("distributed")
BOUND_S = 60.0  # a failing run must end within this (it ends in a few seconds; CI margin)


def _jaxhsv(args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "jaxhsv", *args], capture_output=True, text=True, timeout=600, **kw
    )


def _arrays(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files if k != "__header__"}


def _assert_same_arrays(a, b):
    a, b = _arrays(a), _arrays(b)
    assert sorted(a) == sorted(b)
    for k in a:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k], equal_nan=True), k


def _one_error_line(stderr, command):
    """The launcher's / process 0's failure: no traceback, and the last line is the error."""
    assert "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith(f"jaxhsv {command}: error: "), stderr
    return last


# --- fast: the plumbing on Parker's COM --------------------------------------------------------


def test_database_two_local_processes_equal_one(tmp_path):
    one, two = tmp_path / "one.npz", tmp_path / "two.npz"
    args = [*DB, "--samples", "2000", "--chunk-size", "256"]  # 8 chunks, the last one short
    r1 = _jaxhsv([*args, "--out", str(one)])
    r2 = _jaxhsv([*args, "--out", str(two), "--local-processes", "2"])
    assert r1.returncode == 0 and r2.returncode == 0, r2.stderr
    _assert_same_arrays(one, two)
    s1, s2 = json.loads(r1.stdout), json.loads(r2.stdout)
    assert (s1["n_processes"], s2["n_processes"]) == (1, 2)
    assert s2["chunks"] == {"total": 8, "computed": 8, "resumed": 0}
    assert s2["n_devices"] == 2  # one CPU device in each process, not both in each
    assert sorted(os.listdir(tmp_path)) == ["one.npz", "two.npz"]  # no OUT.partial left


def test_envelope_two_local_processes_equal_one(tmp_path):
    one, two = tmp_path / "one.npz", tmp_path / "two.npz"
    args = [*ENV, "--grid", "4", "5", "--chunk-altitudes", "2"]  # 3 chunks, the last padded
    r1 = _jaxhsv([*args, "--out", str(one)])
    r2 = _jaxhsv([*args, "--out", str(two), "--local-processes", "2"])
    assert r1.returncode == 0 and r2.returncode == 0, r2.stderr
    _assert_same_arrays(one, two)
    s1, s2 = json.loads(r1.stdout), json.loads(r2.stdout)
    assert s1["failures"] and s1["n_converged"] < s1["n_points"]  # the failure path is covered
    s1.pop("file"), s2.pop("file")
    assert s1 == s2
    assert sorted(os.listdir(tmp_path)) == ["one.npz", "two.npz"]


def test_rank_1_keeps_its_executables_and_reuses_them(tmp_path):
    """JAX's persistent cache never serves a non-zero rank on CPU (writes from process 0 only;
    CPU keys hold the device assignment), so rank 1 keeps its compiled executables in the
    program store (jaxhsv._compile.aot): a second run loads them (not rewritten) and gives the same
    arrays."""
    cache = tmp_path / "cache"
    env = dict(os.environ, JAXHSV_CACHE_DIR=str(cache))
    args = [*ENV, "--grid", "4", "5", "--chunk-altitudes", "2", "--local-processes", "2"]
    r1 = _jaxhsv([*args, "--out", str(tmp_path / "a.npz")], env=env)
    assert r1.returncode == 0, r1.stderr
    ranks = lambda: {
        f: os.path.getmtime(cache / "exported" / f)
        for f in os.listdir(cache / "exported")
        if ".rank-" in f
    }
    first = ranks()
    assert "trim_flat_core" in {f.split("-")[0] for f in first}, first
    r2 = _jaxhsv([*args, "--out", str(tmp_path / "b.npz")], env=env)
    assert r2.returncode == 0, r2.stderr
    assert ranks() == first  # loaded, not compiled and rewritten
    _assert_same_arrays(tmp_path / "a.npz", tmp_path / "b.npz")


#: The linearisation and the trim unknowns: each entry to 1e-12 of itself (plus 1e-14 of its
#: array's largest entry, for entries that are zero or nearly so).
_PRIMARY = ("A", "B", "C", "D", "poles", "trim_alpha", "trim_delta_e", "trim_phi", "trim_eta",
            "trim_V", "trim_h", "trim_mach", "trim_x", "trim_u", "trim_cond", "trim_A", "trim_B")


def _assert_envelopes_agree(a, b, converged):
    """Same arrays to rounding. Integer and bool arrays and the NaN patterns are equal. The
    ``_PRIMARY`` floats agree entrywise to 1e-12 relative (plus 1e-14 of the array's largest
    finite entry); the rest -- residuals of converged trims, transmission zeros and mode
    properties, which are rounding noise or ill-conditioned where they are near zero -- to
    1e-10 of the array's largest finite entry plus 1e-13. Complex arrays (poles, zeros, mode
    eigenvalues) are compared as sorted real and sorted imaginary parts: the two members of a
    conjugate pair can swap places when their real parts differ in the last bit.
    ``trim_worst`` (the index of the largest residual entry) is compared at the points that
    did not converge only: at a converged point the entries are rounding noise, and so is
    their argmax."""
    assert sorted(a) == sorted(b)
    for name in a:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        assert x.dtype == y.dtype and x.shape == y.shape, name
        if name == "trim_worst":
            assert np.array_equal(x[~converged], y[~converged]), name
            continue
        if x.dtype.kind not in "fc":
            assert np.array_equal(x, y), name
            continue
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        if x.dtype.kind == "c":
            x = np.concatenate([np.sort(x.real, -1), np.sort(x.imag, -1)], -1)
            y = np.concatenate([np.sort(y.real, -1), np.sort(y.imag, -1)], -1)
        fin = np.isfinite(x)
        scale = np.max(np.abs(x[fin])) if fin.any() else 0.0
        if name in _PRIMARY:
            rtol, atol = 1e-12, 1e-14 * scale
        else:
            rtol, atol = 0.0, 1e-10 * scale + 1e-13
        np.testing.assert_allclose(y[fin], x[fin], rtol=rtol, atol=atol, err_msg=name)


def test_chunked_envelope_equals_one_call_to_rounding(tmp_path):
    # Chunks are altitude columns, so the continuation in Mach (which runs up each column)
    # is the same as in the whole grid: the same solver path at every point, the same
    # failures and reasons, iteration counts and result codes. The floats agree to rounding,
    # not bit for bit: XLA:CPU vectorises a batch of 1, 2 and 5 altitude columns differently
    # (measured: at most 4e-16 of each array's scale on A, B and the trims).
    m = get_model("parker-com")
    ms, hs = np.linspace(6.0, 9.0, 6), np.linspace(75000.0, 100000.0, 5)
    whole = linearize_envelope(m, ms, hs)
    assert 0 < whole.n_converged < whole.converged.size
    for k in (1, 2):
        env = linearize_envelope_chunked(
            m, ms, hs, partial_dir=tmp_path / f"p{k}", chunk_altitudes=k
        )
        _assert_envelopes_agree(whole.arrays(), env.arrays(), np.asarray(whole.converged))
        assert env.reasons == whole.reasons
    assert sorted(os.listdir(tmp_path / "p1")) == [f"chunk_{i:06d}.npz" for i in range(5)] + [
        "manifest.json"
    ]


def test_chunked_envelope_resume_refuses_another_job(tmp_path):
    m = get_model("parker-com")
    linearize_envelope_chunked(
        m, [7.0, 8.0], [80000.0, 85000.0], partial_dir=tmp_path, chunk_altitudes=1
    )
    with pytest.raises(ValueError, match="refusing to resume .* chunking"):
        linearize_envelope_chunked(
            m, [7.0, 8.0], [80000.0, 85000.0], partial_dir=tmp_path, chunk_altitudes=2, resume=True
        )
    with pytest.raises(ValueError, match="refusing to resume .* model, grid values or options"):
        linearize_envelope_chunked(
            m, [7.0, 8.5], [80000.0, 85000.0], partial_dir=tmp_path, chunk_altitudes=1, resume=True
        )


def _wait_until(proc, ready, timeout=300.0):
    """Poll ``ready()`` every 5 ms until it holds, ``proc`` has ended, or ``timeout`` s pass."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end and proc.poll() is None and not ready():
        time.sleep(0.005)


def _kill_worker_mid_run(cmd, pdir, n_chunks, min_chunks, tmp):
    """Start ``cmd``; once ``min_chunks`` chunk files exist (fewer than all), SIGKILL process 1
    (its pid from its marker file). Returns (completed process, seconds from kill to exit,
    chunks on disk at the kill). The launcher keeps the workers' logs of a failed run in a
    temporary folder (its message names it): ``TMPDIR=tmp`` keeps them out of the system's."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ, TMPDIR=str(tmp)))
    marker = dist.marker_path(pdir, 1)
    _wait_until(p, lambda: len(glob.glob(os.path.join(pdir, "chunk_*.npz"))) >= min_chunks
                and os.path.exists(marker))
    assert p.poll() is None, "the run ended before the worker could be killed"
    with open(marker) as f:
        pid = json.load(f)["pid"]
    at_kill = len(glob.glob(os.path.join(pdir, "chunk_*.npz")))
    os.kill(pid, signal.SIGKILL)
    t0 = time.monotonic()
    out, err = p.communicate(timeout=BOUND_S)
    return (
        subprocess.CompletedProcess(cmd, p.returncode, out, err),
        time.monotonic() - t0,
        (at_kill),
    )


def _assert_logs_kept(line, tmp):
    """The message names the kept log folder, which holds every worker's log."""
    logdir = line.split("logs in ", 1)[1].split(";", 1)[0].strip()
    assert os.path.dirname(logdir) == str(tmp), line
    assert {"process_0.log", "process_1.log"} <= set(os.listdir(logdir))


def test_database_sigkill_worker_fails_fast_then_resume_gives_same_arrays(tmp_path):
    ref, out = tmp_path / "ref.npz", tmp_path / "db.npz"
    args = [*DB, "--samples", "60000", "--chunk-size", "256"]  # 235 chunks: time to kill one
    assert _jaxhsv([*args, "--out", str(ref)]).returncode == 0
    cmd = [sys.executable, "-m", "jaxhsv", *args, "--out", str(out), "--local-processes", "2"]
    r, dt, at_kill = _kill_worker_mid_run(cmd, str(out) + ".partial", 235, 6, tmp_path)
    assert r.returncode == 1
    line = _one_error_line(r.stderr, "database")
    assert "process 1 of 2 was killed by SIGKILL" in line and "--resume" in line
    _assert_logs_kept(line, tmp_path)
    assert dt < BOUND_S
    print(f"kill -> launcher exit: {dt:.2f} s; {line}")  # for the notes (pytest -s)
    assert not out.exists()
    left = len(glob.glob(str(out) + ".partial/chunk_*.npz"))
    assert at_kill <= left < 235
    # Resumed by one process: the chunks do not depend on who wrote them.
    r = _jaxhsv([*args, "--out", str(out), "--resume"])
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["chunks"]["resumed"] >= at_kill and s["chunks"]["total"] == 235
    _assert_same_arrays(ref, out)


def test_dead_worker_without_launcher_fails_within_heartbeat_timeout(tmp_path):
    # Processes started by hand (as srun/ssh would): process 0 must notice that process 1
    # stopped (its marker no longer changes) and exit 1 with one line, not hang -- and do so
    # while it is still computing its own share (its watchdog thread), not after it.
    out = tmp_path / "db.npz"
    port = dist.free_port()
    n_chunks = 9766  # 10^7 samples: process 0's own share takes far longer than the test
    args = [
        *DB,
        "--samples",
        "10000000",
        "--chunk-size",
        "1024",
        "--out",
        str(out),
        "--coordinator",
        f"127.0.0.1:{port}",
        "--num-processes",
        "2",
        "--heartbeat-timeout",
        "3",
    ]
    env = dict(os.environ, JAX_COORDINATOR_BIND_ADDRESS=f"127.0.0.1:{port}")
    worker = subprocess.Popen(
        [sys.executable, "-m", "jaxhsv", *args, "--process-id", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    try:
        main = subprocess.Popen(
            [sys.executable, "-m", "jaxhsv", *args, "--process-id", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        pdir = str(out) + ".partial"
        # until the worker is in its chunk loop
        _wait_until(main, lambda: os.path.exists(dist.marker_path(pdir, 1)))
        worker.kill()
        t0 = time.monotonic()
        _, err = main.communicate(timeout=BOUND_S)
        dt = time.monotonic() - t0
    finally:
        worker.kill()
        worker.wait()
    assert main.returncode == 1, err
    line = _one_error_line(err, "database")
    assert "process 1 of 2 stopped" in line and "for 3 s" in line and "--resume" in line
    assert 3.0 <= dt < 3.0 + 17.0  # loose for a loaded CI machine; mid-share is the point
    assert len(glob.glob(str(out) + ".partial/chunk_*.npz")) < n_chunks // 2  # mid-share
    print(f"kill -> process 0 exit: {dt:.2f} s; {line}")  # for the notes (pytest -s)
    assert not out.exists()


def test_dead_process_0_ends_the_worker_with_one_line(tmp_path):
    # Processes started by hand: when process 0 dies, jax aborts the worker with a C++ stack
    # trace of its own; the worker's stderr filter turns that into one line (and the launcher
    # of --local-processes passes it on in its own line).
    out = tmp_path / "db.npz"
    port = dist.free_port()
    args = [*DB, "--samples", "10000000", "--chunk-size", "1024", "--out", str(out),
            "--coordinator", f"127.0.0.1:{port}", "--num-processes", "2",
            "--heartbeat-timeout", "3"]
    env = dict(os.environ, JAX_COORDINATOR_BIND_ADDRESS=f"127.0.0.1:{port}")
    worker = subprocess.Popen([sys.executable, "-m", "jaxhsv", *args, "--process-id", "1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              env=env)
    main = subprocess.Popen([sys.executable, "-m", "jaxhsv", *args, "--process-id", "0"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        pdir = str(out) + ".partial"
        # until the worker is in its chunk loop
        _wait_until(worker, lambda: os.path.exists(dist.marker_path(pdir, 1)))
        main.kill()
        t0 = time.monotonic()
        _, err = worker.communicate(timeout=BOUND_S)
        dt = time.monotonic() - t0
    finally:
        for p in (main, worker):
            p.kill()
            p.wait()
    assert worker.returncode != 0
    assert "Check failure" not in err and "@ 0x" not in err, err
    line = _one_error_line(err, "database")
    assert "process 1: lost the coordination service of process 0" in line, line
    assert pdir in line and "--resume" in line
    assert dt < 3.0 + 17.0  # within the heartbeat timeout (loose for a loaded CI machine)
    print(f"kill process 0 -> worker exit: {dt:.2f} s; {line}")  # for the notes (pytest -s)


# --- slow: envelope kill/resume, and the physics model under two processes -------------------


@pytest.mark.slow
def test_envelope_sigkill_worker_then_resume_gives_same_arrays(tmp_path):
    ref, out = tmp_path / "ref.npz", tmp_path / "env.npz"
    args = [*ENV, "--grid", "4", "40", "--chunk-altitudes", "1"]  # 40 chunks
    assert _jaxhsv([*args, "--out", str(ref)]).returncode == 0
    cmd = [sys.executable, "-m", "jaxhsv", *args, "--out", str(out), "--local-processes", "2"]
    r, dt, at_kill = _kill_worker_mid_run(cmd, str(out) + ".partial", 40, 4, tmp_path)
    assert r.returncode == 1
    line = _one_error_line(r.stderr, "envelope")
    assert "process 1 of 2 was killed by SIGKILL" in line
    _assert_logs_kept(line, tmp_path)
    assert dt < BOUND_S and not out.exists()
    r = _jaxhsv([*args, "--out", str(out), "--local-processes", "2", "--resume"])
    assert r.returncode == 0, r.stderr
    _assert_same_arrays(ref, out)


@pytest.mark.slow
@pytest.mark.xdist_group("distributed_fpm")  # no timing bounds: may overlap the group above
def test_fpm_envelope_two_local_processes_equal_one_and_jaxhsv_trim(tmp_path):
    # Chunked == one call is checked to rounding on Parker's COM
    # (test_chunked_envelope_equals_one_call_to_rounding); here one chunked run against the same
    # chunks from two processes, and the CLI trim, so the physics model's envelope programs
    # compile once (an unchunked run would be a third compile of the envelope programs).
    one, two = (tmp_path / f"{n}.npz" for n in ("one", "two"))
    args = [
        "envelope",
        "--model",
        "fpm",
        "--mach",
        "7.5",
        "8",
        "--altitude-ft",
        "80000",
        "85000",
        "--grid",
        "2",
        "2",
        "--json",
    ]
    r1 = _jaxhsv([*args, "--out", str(one), "--chunk-altitudes", "1"])
    r2 = _jaxhsv([*args, "--out", str(two), "--chunk-altitudes", "1", "--local-processes", "2"])
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    _assert_same_arrays(one, two)  # the same chunks, computed by one process or by two
    t = json.loads(
        _jaxhsv(
            ["trim", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000", "--json"]
        ).stdout
    )
    (p,) = [
        q
        for q in json.loads(r2.stdout)["points"]
        if (q["mach"], q["altitude_ft"]) == (8.0, 85000.0)
    ]
    for k in ("alpha_deg", "delta_e_deg", "phi", "velocity_fps"):
        assert p[k] == pytest.approx(t[k], rel=1e-10, abs=1e-13), k
