"""The CPU backend: one Heun step of the model with numba-parallel loops.

State in kernel units (:mod:`simcore.units`): positions (N, 3) [a], moments
(N, 3) [m0], pinned (N,) int8 (-1 bottom, 0 free, +1 top).

Internally the particles are kept in cell order (re-sorted at neighbour-list
rebuilds at the start of a step) so that neighbours are near in memory;
``perm[k]`` is the original index of internal particle k. Everything the
interface returns (:class:`simcore.backend.Backend`) is in the original order.
"""

import numpy as np

from .. import guard
from ..backend import Backend
from ..errors import SimulationError
from ..geometry import minimum_image
from ..measure import host_chain_counts
from ..units import make_consts, repulsion_inv_range
from . import dipoles, integrate, kernels
from .neighbors import VerletList

SKIN = 0.5  # Verlet skin [a]; shrunk to fit small boxes


class CPUBackend(Backend):
    """Advance a run on the CPU.

    ``pos`` (N, 3) [a], ``pinned`` (N,) int8 and ``moments`` (N, 3) [m0] or
    None (the warm-start moments) are in the original particle order.
    """

    name = "cpu"

    def __init__(self, p, dtype, pos, pinned, moments=None):
        self.p = p
        self.dtype = np.dtype(dtype)
        self.c = make_consts(p, self.dtype)
        n = p.N
        self.pos = np.ascontiguousarray(pos, dtype=self.dtype)
        self.pinned = np.ascontiguousarray(pinned, dtype=np.int8)
        self.perm = np.arange(n, dtype=np.int64)
        self._m = None if moments is None else np.ascontiguousarray(moments, self.dtype)
        self.nl = VerletList(p.cutoff, float(self.c.h), SKIN, n_chunks=kernels.N_CHUNKS)
        self.cold = np.zeros((n, 3), self.dtype)
        self.cold[:, 1] = 1
        self.buf = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.force = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.vel = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.x_pred = np.empty((n, 3), self.dtype)
        self.bufs = None
        self.geom = None
        self.cg_work = None
        self.rep_inv_r = repulsion_inv_range(p, self.dtype)
        self.rmin2 = np.inf
        self.step_index = 0
        self.sweeps = 0  # dipole sweeps done, for benchmarks

    # ---- checkpoints ------------------------------------------------------------
    def checkpoint_state(self):
        """Everything a resumed run needs to continue bit for bit."""
        return {
            "pos": self.pos.copy(), "pinned": self.pinned.copy(), "perm": self.perm.copy(),
            "moments": None if self._m is None else self._m.copy(),
            "ref": None if self.nl.ref is None else self.nl.ref.copy(),
        }

    @classmethod
    def restore(cls, p, dtype, state):
        be = cls(p, dtype, state["pos"], state["pinned"], state["moments"])
        be.perm = np.array(state["perm"], np.int64)
        if state["ref"] is not None:
            be.nl.rebuild_in_place(np.ascontiguousarray(state["ref"], be.dtype), be.c)
            be._new_list()
        return be

    # ---- neighbour list -----------------------------------------------------------
    def _new_list(self):
        nl = self.nl
        self.geom = tuple(np.empty(int(nl.start[-1]), self.dtype) for _ in range(4))
        size = int(nl.offset[-1])
        if self.bufs is None or self.bufs.shape[0] < size:
            self.bufs = np.zeros((max(size, 1), 3), self.dtype)

    def _reorder(self, order):
        """Apply the cell order ``order`` to every per-particle state array."""
        self.pos = np.ascontiguousarray(self.pos[order])
        self.pinned = np.ascontiguousarray(self.pinned[order])
        self.perm = self.perm[order]
        if self._m is not None:
            self._m = np.ascontiguousarray(self._m[order])

    def _update_list(self, at_step_start):
        pos = self.pos if at_step_start else self.x_pred
        res = self.nl.update(pos, self.c, allow_sort=at_step_start)
        if res is None:
            return
        if at_step_start:
            self._reorder(res)
        self._new_list()

    # ---- one force evaluation -------------------------------------------------
    def evaluate(self, pos, slot):
        """Moments and pair forces at ``pos`` (internal order; list current).

        Moments: C_p H0 y for the fixed model; otherwise ``dipole_iterations``
        Jacobi sweeps from C_p H0 y (cold, the first sweep fused into the
        geometry pass) or from the last evaluation's moments (warm). Forces
        go to ``self.force[slot]`` [F_u].
        """
        p, c, nl = self.p, self.c, self.nl
        win = (nl.lo, nl.hi, nl.offset)
        mutual = p.dipole_model == "mutual" and p.dipole_iterations > 0
        warm = p.moment_init == "warm" and self._m is not None
        fuse = self.buf[0] if mutual and p.dipole_solver == "jacobi" and not warm else None
        self.rmin2 = kernels.pair_geometry(pos, nl.start, nl.index, c, self.geom, self.bufs, win, fuse)

        def sweep(src, dst):
            kernels.dipole_sweep(nl.start, nl.index, self.geom, src, dst, c, self.bufs, win)

        try:
            m, done = self._solve_moments(p, sweep, mutual, warm, fuse)
        except SimulationError as e:  # report the particle by its original index
            if e.particle is None:
                raise
            raise SimulationError(e.step, int(self.perm[e.particle]), e.reason) from None
        self.sweeps += done
        if m is not self.cold and m is not self.buf[0] and m is not self.buf[1]:
            self.buf[0][...] = m  # keep the moments out of the CG work arrays
            m = self.buf[0]
        self._m = m
        f = self.force[slot]
        kernels.pair_forces(nl.start, nl.index, self.geom, m, c, self.bufs, win, f, self.rep_inv_r)
        self._check(pos, f)
        return m, f

    def _solve_moments(self, p, sweep, mutual, warm, fuse):
        if not mutual:
            m, done = self.cold, 0
        elif p.dipole_solver == "cg":
            if self.cg_work is None:
                self.cg_work = [np.empty_like(self.cold) for _ in range(4)]
            m, done = dipoles.cg(p, sweep, self._m if warm else self.cold, self.cold,
                                 self.cg_work, self.step_index)
        elif warm:
            m, done = dipoles.jacobi(p, sweep, self._m, self.buf, self.step_index)
        else:
            m, done = dipoles.jacobi(p, sweep, fuse, self.buf, self.step_index, start=self.cold)
        return m, done

    def _check(self, pos, f):
        bad = ~np.isfinite(f).all(axis=1)
        if bad.any():
            raise guard.non_finite(self.step_index, int(self.perm[int(np.argmax(bad))]))
        if self.rmin2 < 1.0:
            i, j = self._closest_pair(pos)
            raise guard.too_close(self.step_index, self._original(pos), i, j, float(self.c.h))

    def _closest_pair(self, pos):
        """(i, j) of the closest listed pair, original indices (error reports only)."""
        nl, h = self.nl, float(self.c.h)
        best = (np.inf, -1, -1)
        for i in range(pos.shape[0]):
            js = nl.index[nl.start[i]:nl.start[i + 1]]
            if js.size == 0:
                continue
            r = np.sqrt((minimum_image(pos[js].astype(np.float64) - pos[i], h) ** 2).sum(axis=1))
            k = int(np.argmin(r))
            if r[k] < best[0]:
                best = (float(r[k]), i, int(js[k]))
        return int(self.perm[best[1]]), int(self.perm[best[2]])

    # ---- the Heun step -------------------------------------------------------------
    def begin_step(self):
        """First evaluation at x_n (moments, forces into ``self.force[0]``)."""
        self._update_list(at_step_start=True)
        self.evaluate(self.pos, 0)

    def finish_step(self):
        """Predictor, second evaluation, corrector and pinning: x_n -> x_{n+1}."""
        c = self.c
        v1, v2 = self.vel
        kernels.velocities(self.pos, self.force[0], self.pinned, c, v1)
        integrate.predict(self.pos, v1, c, self.x_pred)
        self._update_list(at_step_start=False)
        _, f2 = self.evaluate(self.x_pred, 1)
        kernels.velocities(self.x_pred, f2, self.pinned, c, v2)
        if integrate.correct_and_pin(self.pos, v1, v2, self.pinned, c):
            bad = ~np.isfinite(self.pos).all(axis=1)
            raise guard.non_finite(self.step_index, int(self.perm[int(np.argmax(bad))]), "position")
        self.step_index += 1

    # ---- the interface (original order) ------------------------------------------
    def _original(self, a):
        out = np.empty_like(a)
        out[self.perm] = a
        return out

    def state(self):
        """(positions (N, 3) float64 [a], pinned (N,) int8) of the current step."""
        return self._original(self.pos).astype(np.float64), self._original(self.pinned)

    def moments(self):
        """Moments (N, 3) float64 [m0] of the last evaluation, or None before the first."""
        return None if self._m is None else self._original(self._m).astype(np.float64)

    def forces(self):
        """Forces (N, 3) float64 [F_u] of the first evaluation of the current step."""
        return self._original(self.force[0]).astype(np.float64)

    def plate_forces(self):
        """(sum F_x over top-pinned, over bottom-pinned) [F_u], summed in float64 in original order."""
        fx = self.forces()[:, 0]
        pinned = self._original(self.pinned)
        return float(np.sum(fx[pinned > 0])), float(np.sum(fx[pinned < 0]))

    def contact_pairs(self):
        """Connected pairs (n, 2) int64, i < j, rows ascending, original indices, at x_n."""
        pairs = self.perm[kernels.contact_pairs(self.pos, self.nl.start, self.nl.index, self.c)]
        pairs = np.sort(pairs.reshape(-1, 2), axis=1)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].astype(np.int64)

    def chain_counts(self):
        """Contacts, chains and pinned counts at x_n (host union-find, :mod:`simcore.measure`)."""
        return host_chain_counts(self.contact_pairs(), self._original(self.pinned))

    def sweep(self, v):
        """y + beta T v (N, 3) float64 [m0] at x_n (the geometry of the last begin_step())."""
        nl = self.nl
        src = np.ascontiguousarray(np.asarray(v, self.dtype)[self.perm])
        dst = np.empty_like(src)
        kernels.dipole_sweep(nl.start, nl.index, self.geom, src, dst, self.c, self.bufs, (nl.lo, nl.hi, nl.offset))
        return self._original(dst).astype(np.float64)

    def neighbour_list_rebuilds(self):
        return int(self.nl.builds)

    def synchronize(self):
        """Nothing to wait for: the CPU kernels return when they are done."""

    def pair_count_within_cutoff(self):
        """Unordered pairs closer than R_c at the current positions."""
        self.begin_step()
        return int(np.count_nonzero(self.geom[3]))

    def provenance(self):
        import numba

        return {"device": cpu_name(), "numba_threads": int(numba.get_num_threads())}


def cpu_name():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or platform.machine()
