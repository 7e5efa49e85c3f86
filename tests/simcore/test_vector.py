"""The CPU pair loops vectorise: packed arithmetic in the compiled assembly of every hot kernel.

bench/vector_report.py --check compiles simcore's kernels in a fresh cache (numba shows no
assembly for code loaded from its cache), runs a few steps in both precisions (cold and warm
starts, the multirate far field), and requires in each of _geometry, _sweep, _forces and _far
the element-wise loops of the gather-compute-sum pattern with packed arithmetic on the widest
vector register this CPU offers (ymm with AVX2): an edit that makes LLVM give up on one (a
branch, a call, a signed index, a reduction in the element-wise loop) fails here. The loop
parser itself is checked on a small assembly text.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import vector_report  # noqa: E402

ASM = """
.LBB0_1:
    vmovupd (%rax,%rcx,8), %ymm0
    vmulpd %ymm0, %ymm0, %ymm1
    vaddpd %ymm1, %ymm2, %ymm2
    vsqrtpd %ymm2, %ymm3
    vdivpd %ymm3, %ymm4, %ymm5
    vmulpd %ymm5, %ymm0, %ymm6
    vsubpd %ymm6, %ymm1, %ymm7
    vmulpd %ymm7, %ymm7, %ymm8
    vaddpd %ymm8, %ymm1, %ymm9
    addq $4, %rcx
    cmpq %rcx, %rdx
    jne .LBB0_1
.LBB0_2:
    vmovsd (%rax,%rcx,8), %xmm0
    vaddsd %xmm0, %xmm1, %xmm1
    vmulsd %xmm0, %xmm1, %xmm1
    vaddsd %xmm0, %xmm1, %xmm1
    incq %rcx
    jne .LBB0_2
"""


def test_loop_parser_counts_packed_and_scalar_loops():
    vec, scalar = vector_report.vector_loops(ASM)
    assert scalar == 1
    assert len(vec) == 1
    assert vec[0]["packed_arith"] == 8
    assert vec[0]["packed_sqrt_div"] == 2
    assert vec[0]["widest"] == "ymm"


@pytest.mark.slow
def test_hot_kernels_have_packed_arithmetic():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "vector_report.py"), "--check"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "every hot kernel vectorised as expected" in proc.stdout
