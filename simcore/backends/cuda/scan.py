"""Exclusive prefix sums on the device (cell starts, contact-pair offsets).

One block of ``SCAN_BLOCK`` threads: thread t sums its contiguous chunk of
the input, the chunk totals are scanned in shared memory (Hillis-Steele),
and each thread writes its chunk's running sums. One launch, no host round
trip; O(n / SCAN_BLOCK) work per thread, which is small next to a force pass
for the sizes used here (cells: <= 6e5, particles on sample steps).
"""

from numba import cuda, int64

from .device import SCAN_BLOCK, kernel


@kernel
def _exclusive_scan(x, out, n):
    """out[k] = sum(x[:k]) for k in 0..n (out[n] is the total); x (n,), out (n+1,) int."""
    t = cuda.threadIdx.x
    nt = cuda.blockDim.x
    part = cuda.shared.array(SCAN_BLOCK, int64)
    chunk = (n + nt - 1) // nt
    lo = min(t * chunk, n)
    hi = min(lo + chunk, n)
    s = 0
    for k in range(lo, hi):
        s += x[k]
    part[t] = s
    cuda.syncthreads()
    d = 1
    while d < nt:
        v = 0
        if t >= d:
            v = part[t - d]
        cuda.syncthreads()
        part[t] += v
        cuda.syncthreads()
        d *= 2
    acc = part[t] - s
    for k in range(lo, hi):
        out[k] = acc
        acc += x[k]
    if t == nt - 1:
        out[n] = part[t]


def exclusive_scan(x, out, n):
    """Launch the scan of device arrays ``x`` (>= n,) into ``out`` (>= n+1,)."""
    _exclusive_scan[1, SCAN_BLOCK](x, out, n)
