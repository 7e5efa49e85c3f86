"""Compile every CUDA kernel to PTX for sm_90, without a GPU (run by test_cuda_compile.py).

The simulator runs the kernels as Python; this compiles them as numba-cuda
does on a GPU (typing, lowering, NVVM), so that a kernel that only the real
compiler rejects fails on a machine without a GPU. Needs libNVVM and NVRTC
(``pip install nvidia-nvvm nvidia-cuda-nvrtc``, or numba-cuda[cu13]); exits
with status 77 (skip) without them. Device functions ask the driver for the
compute capability; with no driver, that one query is answered here.

Each kernel is compiled with the argument types the backend launches it with.
"""
import sys
import types as _t
from pathlib import Path

try:
    from numba.cuda.cudadrv import nvrtc, nvvm

    nvvm.NVVM()
    nvrtc.get_supported_ccs()
    from numba.cuda import dispatcher as D

    D.get_current_device  # noqa: B018 - the hook this script answers
except Exception as e:  # noqa: BLE001
    print(f"skip: cannot compile CUDA here ({type(e).__name__}: {e})")
    sys.exit(77)
D.get_current_device = lambda: _t.SimpleNamespace(compute_capability=(9, 0))

import numpy as np
from numba import cuda, typeof, types
from simcore.model.params import make_params
from simcore.model.units import make_consts
import simcore
from simcore.backends.cuda import cells, chains, implicit, kernels, scan

print(f"simcore from {Path(simcore.__file__).parent}")

def arr(dt, nd): return types.Array(typeof(np.dtype(dt).type(0)), nd, "C")
p = make_params({"N": 300})
I32, I8, F64 = arr(np.int32, 1), arr(np.int8, 1), arr(np.float64, 1)
cg = typeof(make_consts(p, np.float64))
todo = [
    (cells.fill, (I32, types.int64)),
    (cells.fill, (F64, types.float64)),
    (cells.bin_count, (arr(np.float64, 2), types.int64, types.float64, I32, I32)),
    (cells.bin_fill, (I32, I32, I32, I32)),
    (cells.build_rows, (arr(np.float64, 2), types.int64, types.float64, I32, I32, types.float64, cg, arr(np.int32, 2), I32, I32)),

    (cells.sort_rows, (arr(np.int32, 2), I32, types.int64)),
    (cells.sort_rows_long, (arr(np.int32, 2), I32)),
    (scan._exclusive_scan, (I32, I32, types.int64)),
    (kernels.reset_report, (F64, types.int64)),
    (chains.init_parent, (I32, I32, I8, I8)),
    (chains.union_pairs, (arr(np.int32, 2), types.int64, I32)),
    (chains.count_roots, (I32, I8, I32, I8, I8, F64)),
    (chains.chain_sums, (I32, I8, I8, F64)),
]
P64 = arr(np.float64, 2)
todo += [  # the implicit contact stage (time_scheme rosenbrock): float64 whatever the precision
    (implicit.contact_rows, (P64, arr(np.int32, 2), I32, arr(np.float32, 2), cg, types.float64, arr(np.int32, 2),
                             arr(np.float64, 3), I32, I32)),
    (implicit.block_inverses, (arr(np.float64, 3), I32, types.float64, P64)),
    (implicit.start_x, (P64, P64, I8, types.int64, P64)),
    (implicit.keep_carry, (P64, P64, P64)),
    (implicit.cg_start, (P64, P64, arr(np.int32, 2), arr(np.float64, 3), I32, I8, types.float64, P64,
                         P64, P64, P64, P64, F64, F64, F64)),
    (implicit.cg_product, (P64, P64, P64, types.float64, arr(np.int32, 2), arr(np.float64, 3), I32, I8,
                           types.float64, F64)),
    (implicit.cg_update, (P64, P64, P64, P64, P64, types.float64, P64, I8, F64, F64)),
    (implicit.velocity_rows, (P64, P64)),
    (implicit.stage_predict, (P64, P64, cg, P64, P64, types.float64, I32)),
    (implicit.stage_correct, (P64, P64, P64, I8, cg, P64, I8, P64, types.float64, F64, types.int64,
                              types.float64)),
    (kernels.bulk_sums, (arr(np.float32, 2), P64, I8, F64, types.int64)),
]
todo += [
    (kernels.contact_count, (arr(np.float64, 2), arr(np.int32, 2), I32, cg, I32)),
    (kernels.contact_write, (arr(np.float64, 2), arr(np.int32, 2), I32, cg, I32, arr(np.int32, 2))),
]
for prec in ("float32", "float64"):
    k = kernels.for_precision(prec)
    c = typeof(make_consts(p, np.dtype(prec)))
    R = typeof(np.dtype(prec).type(0))
    P2, M2, F2 = arr(np.float64, 2), arr(prec, 2), arr(prec, 2)
    NB = arr(np.int32, 2)
    I64, F = types.int64, types.float64
    todo += [
        (k.dipole_sweep, (P2, M2, M2, NB, I32, cg, c, F64, I64, M2, I64)),
        (k.forces_predict, (P2, M2, NB, I32, R, I8, cg, c, F2, P2, P2, P2, F, F64, M2, I64)),
        (k.forces_correct, (P2, M2, NB, I32, R, P2, P2, I8, cg, c, P2, I8, P2, F, F64, M2, I64, F)),
        (k.forces_rhs, (P2, M2, NB, I32, R, I8, cg, c, P2, F64, M2, I64, P2)),
        (k.far_split, (P2, M2, NB, I32, R, R, cg, c, M2, M2, NB, I32, I32)),
        (k.cg_rhs, (M2, I64, c, M2)),
        (k.cg_start, (M2, M2, M2, M2, F64)),
        (k.cg_product, (M2, M2, M2, M2, F64)),
        (k.cg_update, (M2, M2, M2, M2, F, F64)),
        (k.cg_direction, (M2, M2, F)),
        (k.cutoff_count, (P2, NB, I32, cg, c, arr(np.int64, 1))),
        (k.nearest, (P2, NB, I32, cg, c, arr(prec, 1), I32)),
        (kernels.plate_sums, (F2, I8, F64)),
    ]
for kern, sig in todo:
    ptx, _ = cuda.compile_ptx(kern.py_func, sig, cc=(9, 0))
    print(f"{kern.py_func.__name__:16s} {len(ptx):7d} chars of PTX, {ptx.count('.f64')} float64 ops")
print(f"compiled {len(todo)} kernels")
