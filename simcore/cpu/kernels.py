"""The CPU loops over the Verlet list: dipole sweeps, forces, measurements.

Each loop runs ``prange`` over particles i and sums i's terms over its sorted
neighbour row in a fixed order, so results do not depend on the thread
count. Positions (N, 3) and moments (N, 3) are in kernel units
(:mod:`simcore.units`); only pairs with r < R_c contribute.
"""

import math

import numpy as np
from numba import prange

from ..jit import cpu_func, cpu_kernel
from ..pairs import dipole_field, pair_energy, pair_force, separation


@cpu_kernel
def dipole_sweep(pos, m_old, m_new, start, index, c):
    """One Jacobi sweep of Eq. 12: m_i = y + beta sum_j H(r_ij; m_j^old)."""
    n = pos.shape[0]
    for i in prange(n):
        hx = c.zero
        hy = c.zero
        hz = c.zero
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], c)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < c.rc2:
                inv_r = c.one / math.sqrt(r2)
                fx, fy, fz = dipole_field(
                    m_old[j, 0], m_old[j, 1], m_old[j, 2], dx * inv_r, dy * inv_r, dz * inv_r, inv_r, c
                )
                hx += fx
                hy += fy
                hz += fz
        m_new[i, 0] = c.beta * hx
        m_new[i, 1] = c.one + c.beta * hy
        m_new[i, 2] = c.beta * hz


@cpu_kernel
def pair_forces(pos, m, start, index, c, force, rmin2):
    """Total pair force on each particle [F_u] and its nearest neighbour's r^2 [a^2].

    ``force`` (N, 3) and ``rmin2`` (N,) are overwritten.
    """
    n = pos.shape[0]
    for i in prange(n):
        fx = c.zero
        fy = c.zero
        fz = c.zero
        best = c.rc2
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], c)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < c.rc2:
                r = math.sqrt(r2)
                inv_r = c.one / r
                gx, gy, gz = pair_force(
                    m[i, 0], m[i, 1], m[i, 2], m[j, 0], m[j, 1], m[j, 2],
                    dx * inv_r, dy * inv_r, dz * inv_r, r, inv_r, c,
                )
                fx += gx
                fy += gy
                fz += gz
                if r2 < best:
                    best = r2
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        rmin2[i] = best


@cpu_kernel
def pair_energies(pos, m, start, index, c):
    """Per-particle half-sum of pair energies [F_u a]; their sum is the total energy."""
    n = pos.shape[0]
    e = np.zeros(n, np.float64)
    for i in prange(n):
        acc = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < c.rc2:
                r = math.sqrt(r2)
                inv_r = c.one / r
                acc += 0.5 * pair_energy(
                    m[i, 0], m[i, 1], m[i, 2], m[j, 0], m[j, 1], m[j, 2],
                    dx * inv_r, dy * inv_r, dz * inv_r, r, inv_r, c,
                )
        e[i] = acc
    return e


@cpu_kernel
def velocities(pos, force, pinned, c, vel):
    """Overdamped velocity (Eq. 18) [a / t_u]: v = gamma y x + F for free particles,
    0 for bottom-pinned and gamma h x for top-pinned ones."""
    n = pos.shape[0]
    for i in prange(n):
        p = pinned[i]
        if p == 0:
            vel[i, 0] = c.gamma * pos[i, 1] + force[i, 0]
            vel[i, 1] = force[i, 1]
            vel[i, 2] = force[i, 2]
        elif p > 0:
            vel[i, 0] = c.gamma * c.h
            vel[i, 1] = c.zero
            vel[i, 2] = c.zero
        else:
            vel[i, 0] = c.zero
            vel[i, 1] = c.zero
            vel[i, 2] = c.zero


@cpu_func
def contact_pairs(pos, start, index, c):
    """Connected pairs i < j with r_ij < contact (minimum image): (n_pairs, 2) int64."""
    n = pos.shape[0]
    count = 0
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if j > i:
                dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
                if dx * dx + dy * dy + dz * dz < c.contact2:
                    count += 1
    out = np.empty((count, 2), np.int64)
    q = 0
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if j > i:
                dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
                if dx * dx + dy * dy + dz * dz < c.contact2:
                    out[q, 0] = i
                    out[q, 1] = j
                    q += 1
    return out


@cpu_kernel
def pairs_within_cutoff(pos, start, index, c):
    """Unordered pairs with r < R_c (for benchmarks)."""
    n = pos.shape[0]
    cnt = np.zeros(n, np.int64)
    for i in prange(n):
        k_in = 0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if j > i:
                dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
                if dx * dx + dy * dy + dz * dz < c.rc2:
                    k_in += 1
        cnt[i] = k_in
    return cnt.sum()
