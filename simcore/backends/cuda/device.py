"""CUDA compilation in one place: kernel options, launch sizes, the shared formulas.

The pair formulas of :mod:`simcore.model.pairs` and the per-particle formulas of
:mod:`simcore.model.motion` are compiled here as CUDA device functions from their
plain Python source (``fn.py_func``), so both backends run the same physics. A formula that calls another (``separation`` calls
``periodic_fold``) is re-bound to the device version of the callee, so that
the whole call tree is compiled for the GPU from the same source.

Under numba's CUDA simulator the formulas are called as plain Python
functions: they never touch the ``cuda`` module, and the simulator's
device-function wrapper (which swaps module globals on every call) would cost
several microseconds per pair.
"""

import types

from numba import cuda
from numba.cuda.core import config

from ...model import motion, pairs

SIMULATOR = bool(config.ENABLE_CUDASIM)
# the one-thread launches (report resets, counters) are small by design
config.CUDA_LOW_OCCUPANCY_WARNINGS = 0

# IEEE division and square root (no fast math), so that float64 agrees with
# the CPU backend to rounding; NVVM still contracts a*b+c into fma.
KERNEL = dict(fastmath=False)
DEVICE = dict(device=True, forceinline=True)

# Threads per block. The simulator runs every thread as a Python thread, so it
# gets small blocks; scans run in one block.
BLOCK = 64 if SIMULATOR else 128
SCAN_BLOCK = 32 if SIMULATOR else 1024
REDUCE_BLOCK = BLOCK  # must be a power of two (tree reduction in shared memory)
SORT_THREADS = 32 if SIMULATOR else 128  # threads sorting one neighbour row
SORT_MAX = 1024  # longest row sorted in shared memory (4 KB); close packing gives ~450


def kernel(fn):
    """A CUDA kernel with the project's options."""
    return cuda.jit(**KERNEL)(fn)


def device(fn):
    """A CUDA device function with the project's options.

    Under the simulator, a function that does not use the ``cuda`` module is
    returned as it is (see the module docstring); one that does keeps the
    simulator's wrapper, which gives it the simulated thread's ``cuda``.
    """
    if SIMULATOR:
        return fn if "cuda" not in fn.__code__.co_names else cuda.jit(device=True)(fn)
    return cuda.jit(**DEVICE)(fn)


def grid(n, block=BLOCK):
    """Blocks needed to cover ``n`` threads (at least one)."""
    return max(1, (n + block - 1) // block)


def _rebind(fn, table):
    """A copy of plain function ``fn`` whose globals name the entries of ``table``."""
    glb = dict(fn.__globals__)
    glb.update(table)
    out = types.FunctionType(fn.__code__, glb, fn.__name__, fn.__defaults__, fn.__closure__)
    out.__doc__ = fn.__doc__
    out.__qualname__ = fn.__qualname__
    out.__module__ = fn.__module__
    return out


# the shared formulas, callees before their callers
SHARED = (
    (pairs, ("periodic_fold", "wrap", "separation", "in_contact", "unit_separation", "dipole_field",
             "moment_from_field", "far_pair", "contact_exp", "pair_force_e", "contact_stiffness")),
    (motion, ("velocity", "predict", "correct", "pin", "coupling_add", "sym3_inverse", "block_add",
              "block_jacobi", "residual_row", "direction_row", "update_row")),
)


def _compile_shared():
    """Device versions of the shared formulas (:data:`SHARED`)."""
    table = {}
    for module, names in SHARED:
        for name in names:
            table[name] = device(_rebind(getattr(module, name).py_func, table))
    return types.SimpleNamespace(**table)


formulas = _compile_shared()
