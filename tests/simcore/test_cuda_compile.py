"""The CUDA kernels compile for a real GPU (sm_90 PTX), on a machine without one.

Runs tests/simcore/cuda_compile_check.py in a child interpreter without the
simulator; skipped where libNVVM/NVRTC are not installed.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).with_name("cuda_compile_check.py")


def test_kernels_compile_to_ptx():
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_ENABLE_CUDASIM"}
    proc = subprocess.run([sys.executable, str(SCRIPT)], cwd=SCRIPT.parents[2], env=env,
                          capture_output=True, text=True, timeout=600)
    if proc.returncode == 77:
        pytest.skip(proc.stdout.strip())
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "compiled" in proc.stdout
