"""The probe's input: one state of the paper's system, as the CPU backend holds it.

    python bench/simd_probe/make_data.py [--N 10480] [--order cell|subcell] [--out /tmp/simd_probe/data.npz]

Everything comes from simcore itself, so the probe loops see the data the
real kernels see: random initial positions (``simcore.model.initial.random_state``),
the cell-ordered half Verlet list with skin 0.5 a and its per-block scatter
windows (``VerletList.update``), the stored geometry (ux, uy, uz, 1/r per
entry, zeros beyond R_c) from ``pair_geometry`` in float64 and in float32,
and moments m (N, 3) [m0] after the three cold Jacobi sweeps of the paper's
physics (float64; the float32 copy is rounded from it).

``--order subcell`` keeps the cell order but sorts the particles inside
each cell by the Morton index of its 4 x 4 x 4 sub-cells (side about
2.3 a), so that runs of consecutive particles are compact; the list is
then built by the same ``VerletList.update`` (its counting sort is stable,
so the order inside a cell is kept) and its rows stay ascending.

j-clusters (``--clusters 4 8``): the particles in cell order cut into runs of
W consecutive indices; particle i's cluster row lists, ascending, every
cluster holding one of its half-list neighbours. The lanes of row i (W per
cluster, ``cstart[i] * W`` onwards) carry the half list's geometry where
(i, j) is a list entry and zeros elsewhere (j <= i, j >= N, or j beyond the
list radius), so sums over the lanes add the same non-zero terms in the same
order as sums over the list. Arrays are padded to a multiple of W particles.
"""

import argparse
import os
import time

import numpy as np
from numba import njit

from simcore.backends.cpu import kernels
from simcore.backends.cpu.neighbors import VerletList
from simcore.model.initial import random_state
from simcore.model.params import make_params
from simcore.model.units import make_consts


def subcell_order(pos, h, r_list):
    """A permutation of ``pos`` (N, 3) [a]: by list cell (side >= r_list, as bin_particles),
    then by the Morton index of the cell's 4 x 4 x 4 sub-cells."""
    nc = max(1, int(h / r_list))
    size = h / nc
    cell = np.clip((pos / size).astype(np.int64), 0, nc - 1)
    key = (cell[:, 0] * nc + cell[:, 1]) * nc + cell[:, 2]
    sub = np.clip(((pos - cell * size) / (size / 4)).astype(np.int64), 0, 3)
    morton = np.zeros(pos.shape[0], np.int64)
    for bit in range(2):
        for d in range(3):
            morton |= ((sub[:, d] >> bit) & 1) << (3 * bit + 2 - d)
    return np.lexsort((np.arange(pos.shape[0]), morton, key))


def cluster_rows(start, index, n, w):
    """The j-cluster list of a half list: (cstart (N+1,) int64, cid (n_clusters,) int32)."""
    row = np.repeat(np.arange(n), np.diff(start))
    cl = index.astype(np.int64) // w
    keep = np.ones(cl.shape[0], bool)
    keep[1:] = (cl[1:] != cl[:-1]) | (row[1:] != row[:-1])
    cstart = np.zeros(n + 1, np.int64)
    cstart[1:] = np.cumsum(np.bincount(row[keep], minlength=n))
    return cstart, cl[keep].astype(np.int32)


@njit(cache=True)
def _lane_geometry(start, index, cstart, cid, w, ux, uy, uz, ir, lux, luy, luz, lir):
    for i in range(start.shape[0] - 1):
        a = cstart[i]
        for q in range(start[i], start[i + 1]):
            j = index[q]
            while cid[a] != j // w:
                a += 1
            lane = a * w + j - cid[a] * w
            lux[lane] = ux[q]
            luy[lane] = uy[q]
            luz[lane] = uz[q]
            lir[lane] = ir[q]


def lane_geometry(start, index, cstart, cid, w, geom):
    """Per-lane copies of the list geometry ``geom`` (4 arrays), zeros on lanes not in the list."""
    nl = cid.shape[0] * w
    out = tuple(np.zeros(nl, geom[0].dtype) for _ in range(4))
    _lane_geometry(start, index, cstart, cid, w, *geom, *out)
    return out


def cluster_windows(cstart, cid, n, w, n_chunks):
    """Per block of rows, the (padded) particle range its cluster lanes touch: (lo, hi, offset)."""
    lo = np.empty(n_chunks, np.int64)
    hi = np.empty(n_chunks, np.int64)
    off = np.zeros(n_chunks + 1, np.int64)
    for k in range(n_chunks):
        i0, i1 = (n * k) // n_chunks, (n * (k + 1)) // n_chunks
        c = cid[cstart[i0]:cstart[i1]]
        top = max(i1, (int(c.max()) + 1) * w if c.size else i1)
        lo[k], hi[k] = i0, top
        off[k + 1] = off[k] + top - i0
    return lo, hi, off


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=10480)
    ap.add_argument("--clusters", type=int, nargs="*", default=[4, 8])
    ap.add_argument("--order", choices=("cell", "subcell"), default="cell")
    ap.add_argument("--out", default="/tmp/simd_probe/data.npz")
    args = ap.parse_args()
    t0 = time.perf_counter()
    p = make_params({"N": args.N})
    c64 = make_consts(p, np.float64)
    c32 = make_consts(p, np.float32)
    pos = random_state(p, c64)
    nl = VerletList(p.cutoff, float(c64.h), p.skin, n_chunks=kernels.N_CHUNKS)
    if args.order == "subcell":
        pos = np.ascontiguousarray(pos[subcell_order(pos, float(c64.h), nl.r_list)])
    order = nl.update(pos, c64)
    if args.order == "subcell":
        assert np.array_equal(order, np.arange(pos.shape[0])), "the list builder changed the order"
    pos = np.ascontiguousarray(pos[order])
    n = pos.shape[0]
    start, index = nl.start, nl.index
    win = (nl.lo, nl.hi, nl.offset)
    ne = int(start[-1])
    zeros = np.zeros((n, 3))
    bufs = np.zeros((int(nl.offset[-1]), 3))
    geom = tuple(np.empty(ne) for _ in range(4))
    m = np.empty((n, 3))
    kernels.pair_geometry(pos, start, index, c64, c64, geom, bufs, win, zeros, m_first=m)
    m2 = np.empty_like(m)
    for _ in range(p.dipole_iterations - 1):
        kernels.dipole_sweep(start, index, geom, m, m2, c64, bufs, win, zeros)
        m, m2 = m2, m
    geom32 = tuple(np.empty(ne, np.float32) for _ in range(4))
    kernels.pair_geometry(pos, start, index, c32, c64, geom32, bufs.astype(np.float32), win,
                          np.zeros((n, 3), np.float32))
    out = dict(pos=pos, m=m, start=start, index=index, lo=nl.lo, hi=nl.hi, off=nl.offset,
               ux=geom[0], uy=geom[1], uz=geom[2], ir=geom[3],
               ux32=geom32[0], uy32=geom32[1], uz32=geom32[2], ir32=geom32[3],
               h=float(c64.h), cutoff=p.cutoff, r_list=nl.r_list, dipole_iterations=p.dipole_iterations,
               clusters=np.array(args.clusters, np.int64), order=args.order)
    for w in args.clusters:
        cstart, cid = cluster_rows(start, index, n, w)
        lo, hi, off = cluster_windows(cstart, cid, n, w, kernels.N_CHUNKS)
        out.update({f"c{w}_start": cstart, f"c{w}_id": cid, f"c{w}_lo": lo, f"c{w}_hi": hi, f"c{w}_off": off})
        for tag, g in (("", geom), ("32", geom32)):
            for name, arr in zip(("ux", "uy", "uz", "ir"), lane_geometry(start, index, cstart, cid, w, g)):
                out[f"c{w}_{name}{tag}"] = arr
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    np.savez(args.out, **out)
    inside = int(np.count_nonzero(geom[3]))
    print(f"N {n}, box side {c64.h:.3f} a, list radius {nl.r_list} a: {ne} half-list entries "
          f"({ne / n:.1f} per particle), {inside} inside R_c = {p.cutoff} a, longest row {np.diff(start).max()}")
    for w in args.clusters:
        lanes = out[f"c{w}_id"].shape[0] * w
        print(f"W = {w}: {out[f'c{w}_id'].shape[0]} cluster entries, {lanes} lanes "
              f"({lanes / ne:.2f} per list entry, {inside / lanes:.1%} of the lanes inside R_c)")
    print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
