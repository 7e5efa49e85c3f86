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
    # the checkout under test first: a script's own folder, not the working directory, starts
    # sys.path, so without this the child would compile whichever simcore is installed
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(SCRIPT.parents[2]), env.get("PYTHONPATH")]))
    proc = subprocess.run([sys.executable, str(SCRIPT)], cwd=SCRIPT.parents[2], env=env,
                          capture_output=True, text=True, timeout=600)
    if proc.returncode == 77:
        pytest.skip(proc.stdout.strip())
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "compiled" in proc.stdout
    assert f"simcore from {SCRIPT.parents[2] / 'simcore'}" in proc.stdout, proc.stdout[:400]
