"""JIT options in one place.

``CPU_KERNEL`` compiles the parallel loops of the CPU backend, ``CPU_FUNC``
the small serial helpers, and :func:`shared` a pair formula that both the
CPU loops and the CUDA kernels call (numba compiles the same Python
function once per target). Everything is cached on disk, so that only the
first run on a machine pays the compile time, in a directory keyed on the
source it was compiled from (:mod:`simcore.cache`: an edit of any compiling
module, of these options or of numba's code-generation settings gives a new
key, so a stale kernel is never loaded).
"""

import numba

from . import cache

cache.activate()  # before the first cached function is defined

CPU_KERNEL = dict(cache=True, parallel=True, nogil=True, error_model="numpy")
CPU_FUNC = dict(cache=True, nogil=True, error_model="numpy")


def cpu_kernel(fn):
    """A parallel CPU loop (``prange`` over particles)."""
    return numba.njit(**CPU_KERNEL)(fn)


def cpu_func(fn):
    """A serial CPU function."""
    return numba.njit(**CPU_FUNC)(fn)


def cpu_inline(fn):
    """A serial CPU helper inlined into its caller's numba IR (``inline='always'``).

    The phases that several fused loops share (:mod:`simcore.backends.cpu.rows`): inlined,
    they compile to the same machine code as when written out in each loop.
    """
    return numba.njit(inline="always", **CPU_FUNC)(fn)


def shared(fn):
    """A pair formula shared by both backends.

    The returned CPU dispatcher keeps the plain Python function in ``.py_func``;
    the CUDA backend compiles that same function as a device function.
    """
    return numba.njit(inline="always", **CPU_FUNC)(fn)
