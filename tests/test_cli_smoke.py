import subprocess
import sys


def test_cli_help_runs():
    out = subprocess.run(
        [sys.executable, "-m", "jaxhsv", "--help"], capture_output=True, text=True, check=True
    )
    assert "jaxhsv" in out.stdout
