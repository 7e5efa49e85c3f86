"""The CPU backend: one Heun step of the model with numba-parallel loops.

State in kernel units (:mod:`simcore.units`): positions (N, 3) [a], moments
(N, 3) [m0], pinned (N,) int8 (-1 bottom, 0 free, +1 top).
"""

import numpy as np

from ..errors import SimulationError
from ..units import make_consts
from . import integrate, kernels
from .neighbors import VerletList

SKIN = 0.5  # Verlet skin [a]; shrunk to fit small boxes


class CPUBackend:
    """Advance a run on the CPU.

    ``pos`` (N, 3) [a], ``pinned`` (N,) int8, ``moments`` (N, 3) [m0] or None:
    the warm-start moments carried over from a checkpoint.
    """

    name = "cpu"

    def __init__(self, p, dtype, pos, pinned, moments=None):
        self.p = p
        self.dtype = np.dtype(dtype)
        self.c = make_consts(p, self.dtype)
        n = p.N
        self.pos = np.ascontiguousarray(pos, dtype=self.dtype)
        self.pinned = np.ascontiguousarray(pinned, dtype=np.int8)
        self.nl = VerletList(p.cutoff, float(self.c.h), SKIN, half=True)
        self.cold = np.zeros((n, 3), self.dtype)
        self.cold[:, 1] = 1
        self.buf = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.moments = None if moments is None else np.ascontiguousarray(moments, self.dtype)
        self.force = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.vel = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.x_pred = np.empty((n, 3), self.dtype)
        self.bufs = np.zeros((kernels.N_CHUNKS, n, 3), self.dtype)
        self.geom = None
        rc_rep = p.repulsion_cutoff if 0 < p.repulsion_cutoff < p.cutoff else 0.0
        self.rep_inv_r = 1.0 / rc_rep if rc_rep else 0.0
        self.rmin2 = np.inf
        self.step_index = 0
        self.sweeps = 0  # dipole sweeps done, for benchmarks

    # ---- one force evaluation -------------------------------------------------
    def _geometry(self, pos, fuse_into=None):
        nl = self.nl
        if nl.update(pos, self.c) or self.geom is None:
            e = int(nl.start[-1])
            self.geom = tuple(np.empty(e, self.dtype) for _ in range(4))
        self.rmin2 = kernels.pair_geometry(pos, nl.start, nl.index, self.c, self.geom, self.bufs, fuse_into)

    def evaluate(self, pos, slot):
        """Moments and pair forces at ``pos``; forces go to ``self.force[slot]``.

        Moments: C_p H0 y for the fixed model; otherwise ``dipole_iterations``
        Jacobi sweeps from C_p H0 y (cold, the first sweep fused into the
        geometry pass) or from the last evaluation's moments (warm).
        """
        p, c, nl = self.p, self.c, self.nl
        sweeps = p.dipole_iterations if p.dipole_model == "mutual" else 0
        warm = p.moment_init == "warm" and self.moments is not None
        if sweeps == 0:
            self._geometry(pos)
            m = self.cold
        elif warm:
            self._geometry(pos)
            m = self.moments
        else:
            m = self.buf[0]
            self._geometry(pos, fuse_into=m)
            sweeps -= 1
        for _ in range(sweeps):
            dst = self.buf[1] if m is self.buf[0] else self.buf[0]
            kernels.dipole_sweep(nl.start, nl.index, self.geom, m, dst, c, self.bufs)
            m = dst
        self.sweeps += p.dipole_iterations if p.dipole_model == "mutual" else 0
        self.moments = m
        f = self.force[slot]
        kernels.pair_forces(nl.start, nl.index, self.geom, m, c, self.bufs, f, self.rep_inv_r)
        self._check(pos, f)
        return m, f

    def _check(self, pos, f):
        bad = ~np.isfinite(f).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise SimulationError(self.step_index, i, "non-finite force (time step too large?)")
        if self.rmin2 < 1.0:
            i, j, rij = self._closest_pair(pos)
            raise SimulationError(
                self.step_index, i,
                f"particles {i} and {j} are {rij:.4f} a apart, closer than one radius "
                "(time step too large for the contact stiffness?)",
            )

    def _closest_pair(self, pos):
        """(i, j, r_ij [a]) of the closest pair in the half list (error reports only)."""
        nl, h = self.nl, float(self.c.h)
        best = (np.inf, -1, -1)
        for i in range(pos.shape[0]):
            js = nl.index[nl.start[i]:nl.start[i + 1]]
            if js.size == 0:
                continue
            d = pos[js].astype(np.float64) - pos[i]
            d[:, 0] -= h * np.rint(d[:, 0] / h)
            d[:, 2] -= h * np.rint(d[:, 2] / h)
            r = np.sqrt((d**2).sum(axis=1))
            k = int(np.argmin(r))
            if r[k] < best[0]:
                best = (float(r[k]), i, int(js[k]))
        return best[1], best[2], best[0]

    # ---- measurements -----------------------------------------------------------
    def contact_pairs(self):
        """Connected pairs (n, 2) at the current positions (after :meth:`begin_step`)."""
        return kernels.contact_pairs(self.pos, self.nl.start, self.nl.index, self.c)

    # ---- the Heun step -------------------------------------------------------------
    def begin_step(self):
        """First evaluation at x_n: returns (moments, forces) [kernel units] of x_n."""
        m1, f1 = self.evaluate(self.pos, 0)
        self._m1 = m1
        return m1, f1

    def finish_step(self):
        """Predictor, second evaluation, corrector and pinning: x_n -> x_{n+1}."""
        c = self.c
        v1, v2 = self.vel
        kernels.velocities(self.pos, self.force[0], self.pinned, c, v1)
        integrate.predict(self.pos, v1, c, self.x_pred)
        _, f2 = self.evaluate(self.x_pred, 1)
        kernels.velocities(self.x_pred, f2, self.pinned, c, v2)
        if integrate.correct_and_pin(self.pos, v1, v2, self.pinned, c):
            bad = ~np.isfinite(self.pos).all(axis=1)
            raise SimulationError(self.step_index, int(np.argmax(bad)), "non-finite position")
        self.step_index += 1

    def pair_count_within_cutoff(self):
        """Unordered pairs closer than R_c at the current positions."""
        self._geometry(self.pos)
        return int(np.count_nonzero(self.geom[3]))

    # ---- what the runner reads ---------------------------------------------------
    def state(self):
        """(positions (N, 3) float64 [a], pinned (N,) int8) of the current step."""
        return self.pos.astype(np.float64), self.pinned

    def forces_x(self, f):
        """x-components (N,) of forces ``f`` [F_u]."""
        return f[:, 0]

    def last_moments(self):
        """Moments of the last evaluation (the warm start of the next), or None."""
        return None if self.moments is None else self.moments.copy()

    def provenance(self):
        import numba

        return {"device": _cpu_name(), "numba_threads": int(numba.get_num_threads())}


def _cpu_name():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or platform.machine()
