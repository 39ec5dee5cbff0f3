"""The hand-written stubs of the extension module match it (mypy.stubtest)."""

import subprocess
import sys


def test_core_stubs_match_the_runtime():
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "sailcore._core"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
