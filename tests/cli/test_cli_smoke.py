import subprocess
import sys


def test_cli_help_runs():
    out = subprocess.run(
        [sys.executable, "-m", "jaxhsv", "--help"], capture_output=True, text=True, check=True
    )
    assert "jaxhsv" in out.stdout


def _cli(*args, **env):
    import os

    return subprocess.run(
        [sys.executable, "-m", "jaxhsv", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, **env),
    )


def test_fast_exit_keeps_output_and_exit_status():
    """The console entry ends with os._exit after flushing: the full output and the status
    must be those of the normal exit (JAXHSV_FAST_EXIT=0)."""
    import json

    args = ("trim", "--model", "parker-com", "--mach", "8", "--altitude-ft", "85000", "--json")
    fast, slow = _cli(*args), _cli(*args, JAXHSV_FAST_EXIT="0")
    assert fast.returncode == slow.returncode == 0, fast.stderr[-2000:]
    assert json.loads(fast.stdout) == json.loads(slow.stdout)
    bad = _cli("trim", "--model", "parker-com", "--mach", "0.5", "--altitude-ft", "85000")
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1].startswith("jaxhsv trim: error:")
