"""Probe: the near force pass with gather-compute-scatter over a block of rows, not per row.

    python bench/block_gcs_probe.py [--N 10480] [--rounds 7] [--cap 2048]

The quick study's settings (multirate far field, r_split = 4a) leave about 11 entries per row
in the near list, too few for the per-row element-wise loop of
:func:`simcore.backends.cpu.kernels._forces` to fill its vector lanes. This variant gathers a block of
rows (up to ``--cap`` entries: m_i and m_j per entry), computes every entry's force in one
element-wise loop, then sums and scatters row by row in list order: the same operations on
the same values in the same order, so its forces must equal the kernel's bit for bit (checked
here). Prints the medians of alternated timings of both and their ratio, with the CPU.
"""

import argparse
import platform
import statistics
import time

import numba
import numpy as np
from numba import prange

from simcore.backends.cpu import kernels
from simcore.backends.cpu.backend import CPUBackend
from simcore.model.initial import random_state
from simcore.model.pairs import contact_exp, pair_force_e
from simcore.model.params import make_params
from simcore.model.units import make_consts

U = np.uint64
N_CHUNKS = kernels.N_CHUNKS


@numba.njit(parallel=True, nogil=True, error_model="numpy")
def forces_block(start, index, ux, uy, uz, ir, m, c, bufs, win, rep_inv_r, cap):
    lo, hi, off = win
    n = m.shape[0]
    for ch in prange(N_CHUNKS):
        i0 = (n * ch) // N_CHUNKS
        i1 = (n * (ch + 1)) // N_CHUNKS
        bufs[off[ch]:off[ch + 1], :] = c.zero
        base = U(off[ch] - lo[ch])
        w = cap
        for i in range(i0, i1):
            w = max(w, start[i + 1] - start[i])
        ax = np.empty(w, m.dtype)  # m_i per entry
        ay = np.empty(w, m.dtype)
        az = np.empty(w, m.dtype)
        bx = np.empty(w, m.dtype)  # m_j
        by = np.empty(w, m.dtype)
        bz = np.empty(w, m.dtype)
        ex = np.empty(w, m.dtype)
        near = np.empty(w, U)
        ox = np.empty(w, m.dtype)
        oy = np.empty(w, m.dtype)
        oz = np.empty(w, m.dtype)
        r0 = i0
        while r0 < i1:
            s_lo = start[r0]
            r1 = r0 + 1
            while r1 < i1 and start[r1 + 1] - s_lo <= w:
                r1 += 1
            ne = U(0)
            for ii in range(r0, r1):  # (1) gather m_i and m_j per entry
                i = U(ii)
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                for qq in range(start[i], start[i + U(1)]):
                    q = U(qq)
                    e = q - U(s_lo)
                    j = U(index[q])
                    ax[e] = mix
                    ay[e] = miy
                    az[e] = miz
                    bx[e] = m[j, 0]
                    by[e] = m[j, 1]
                    bz[e] = m[j, 2]
                    ex[e] = c.zero
                    near[ne] = e
                    ne += U(1) if ir[q] > rep_inv_r else U(0)
            for t in range(ne):
                e = near[t]
                ex[e] = contact_exp(ir[U(s_lo) + e], rep_inv_r, c)
            s0 = U(s_lo)
            nk = U(start[r1]) - s0
            for k in range(nk):  # (2) every entry of the block, element-wise
                q = s0 + k
                gx, gy, gz = pair_force_e(ax[k], ay[k], az[k], bx[k], by[k], bz[k], ux[q], uy[q], uz[q], ir[q],
                                          ex[k], c)
                ox[k] = gx
                oy[k] = gy
                oz[k] = gz
            for ii in range(r0, r1):  # (3) sums and scatters, row by row in list order
                i = U(ii)
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for qq in range(start[i], start[i + U(1)]):
                    q = U(qq)
                    e = q - s0
                    j = base + U(index[q])
                    fx += ox[e]
                    fy += oy[e]
                    fz += oz[e]
                    bufs[j, 0] -= ox[e]
                    bufs[j, 1] -= oy[e]
                    bufs[j, 2] -= oz[e]
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
            r0 = r1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=10480)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--cap", type=int, default=2048)
    a = ap.parse_args()
    p = make_params({"N": a.N, "far_every": 8, "r_split": 4.0, "moment_init": "warm", "dipole_iterations": 1,
                     "dt": 4e-7, "seed": 0})
    x0 = random_state(p, make_consts(p, np.float64))
    be = CPUBackend(p, np.dtype("float64"), x0, np.zeros(p.N, np.int8))
    be.begin_step()
    m, _ = be._far_evaluation(be.pos, 0)
    far = be.far
    start, index = far["start"], far["index"]
    ux, uy, uz, ir = be.near_geom
    win = be.near_win
    rep = m.dtype.type(be.rep_inv_r)
    print(f"N = {a.N}: {index.shape[0]} near entries, {index.shape[0] / a.N:.1f} per row; cap {a.cap}")
    ref = np.empty((p.N, 3))
    new = np.empty((p.N, 3))
    t_old, t_new = [], []
    for r in range(a.rounds + 1):
        t0 = time.perf_counter()
        for _ in range(20):
            kernels._forces(start, index, ux, uy, uz, ir, m, be.c, be.bufs, win, rep)
        t1 = time.perf_counter()
        kernels._reduce_sum(be.bufs, win, be.c, ref, be.zeros)
        t2 = time.perf_counter()
        for _ in range(20):
            forces_block(start, index, ux, uy, uz, ir, m, be.c, be.bufs, win, rep, a.cap)
        t3 = time.perf_counter()
        kernels._reduce_sum(be.bufs, win, be.c, new, be.zeros)
        if r:  # the first round compiles
            t_old.append((t1 - t0) / 20)
            t_new.append((t3 - t2) / 20)
        np.testing.assert_array_equal(ref, new)
    o, n = statistics.median(t_old), statistics.median(t_new)
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")),
               platform.processor())
    print(f"near force pass, {numba.get_num_threads()} threads, on {cpu}: per row {o * 1e3:.3f} ms, "
          f"block {n * 1e3:.3f} ms (medians of {a.rounds}), ratio {o / n:.2f}; forces bit-identical")


if __name__ == "__main__":
    main()
