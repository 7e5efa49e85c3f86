"""The CPU backend: one Heun step of the model with numba-parallel loops.

State in kernel units (:mod:`simcore.model.units`): positions (N, 3) float64 [a],
moments (N, 3) [m0] in the run's precision, pinned (N,) int8 (-1 bottom, 0
free, +1 top). Positions, velocities and the Heun stages are float64 in
every run, as on CUDA; only the pair arithmetic (geometry, sweeps, forces)
is in float32 in a float32 run.

Multirate far field (``far_every > 1``): every ``far_every`` steps a *far
evaluation* at x_n updates the Verlet list (re-sorting the particles when it
is rebuilt) and computes
the full physics over the Verlet list and splits it at r_split: the pairs
closer than r_split then form the *near list*, and the far pairs' field
sum_far T m and force are stored. Every other evaluation (and the
predictor stage of a far step) recomputes only the near list at the
current positions and adds the held far field to the sweeps and the held
far force to the forces. Each pair is thus counted once: fresh if it was
near at the last far evaluation, held otherwise. Between far evaluations the
Verlet list is not needed and not updated; it must still hold every pair
closer than contact·a (measurements), so a far evaluation also comes early
if a particle has moved (R_c + skin - contact) / 2 since the list was built.

Internally the particles are kept in cell order (re-sorted at neighbour-list
rebuilds at the start of a step) so that neighbours are near in memory;
``perm[k]`` is the original index of internal particle k. Everything the
interface returns (:class:`simcore.backends.interface.Backend`) is in the original order.
"""

import numpy as np

from .. import guard
from ..interface import Backend
from ...errors import SimulationError
from ...model.geometry import minimum_image
from ...measure.metrics import force_sums, host_chain_counts
from ...model.motion import ROS2_GAMMA
from ...model.units import make_consts, repulsion_inv_range
from . import dipoles, implicit, integrate, kernels
from .neighbors import VerletList, count_within, max_displacement2, scatter_windows



class CPUBackend(Backend):
    """Advance a run on the CPU.

    ``pos`` (N, 3) [a], ``pinned`` (N,) int8 and ``moments`` (N, 3) [m0] or
    None (the warm-start moments) are in the original particle order.
    """

    name = "cpu"

    def __init__(self, p, dtype, pos, pinned, moments=None):
        self.p = p
        self.dtype = np.dtype(dtype)
        self.c = make_consts(p, self.dtype)  # pair arithmetic
        self.c64 = make_consts(p, np.float64)  # positions and the Heun stages
        n = p.N
        self.pos = np.ascontiguousarray(pos, dtype=np.float64)
        self.pinned = np.ascontiguousarray(pinned, dtype=np.int8)
        self.perm = np.arange(n, dtype=np.int64)
        self._m = None if moments is None else np.ascontiguousarray(moments, self.dtype)
        self.nl = VerletList(p.cutoff, float(self.c64.h), p.skin, n_chunks=kernels.N_CHUNKS)
        self.cold = np.zeros((n, 3), self.dtype)
        self.cold[:, 1] = 1
        self.buf = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.force = [np.empty((n, 3), self.dtype), np.empty((n, 3), self.dtype)]
        self.vel = [np.empty((n, 3)), np.empty((n, 3))]
        self.x_pred = np.empty((n, 3))
        self.zeros = np.zeros((n, 3), self.dtype)  # the "extra" term of a plain evaluation
        self.far = None  # multirate state, see _far_evaluation
        self.fbufs = None  # second block buffer of the far pass
        self.geom_stale = False  # geom from an earlier far evaluation (multirate)
        self.bufs = None
        self.geom = None
        self.cg_work = None
        self.rep_inv_r = repulsion_inv_range(p, self.dtype)
        self.rmin2 = np.inf
        self.step_index = 0
        self.sweeps = 0  # dipole sweeps done, for benchmarks
        self._contacts = None  # contact_pairs() of the current x_n (a sample and a frame both ask)
        self.implicit = implicit.ContactSolver(n) if p.time_scheme == "rosenbrock" else None
        self.perm_version = 0  # counts the re-sorts: rows built in another order are rebuilt
        self.k1 = np.empty((n, 3)) if self.implicit is not None else None

    @classmethod
    def supports(cls, p):
        """Every config: the CPU backend has every option of docs/MODEL.md."""
        return []

    # ---- checkpoints ------------------------------------------------------------
    def checkpoint_state(self):
        """Everything a resumed run needs to continue bit for bit."""
        return {
            "pos": self.pos.copy(), "pinned": self.pinned.copy(), "perm": self.perm.copy(),
            "moments": None if self._m is None else self._m.copy(),
            "ref": None if self.nl.ref is None else self.nl.ref.copy(),
            "far": None if self.far is None else {k: np.copy(v) for k, v in self.far.items()},
            "implicit_carry": self._carry_state(),
        }

    def _carry_state(self):
        """The implicit stages' starting corrections (each stage's k - b of the last step), or None."""
        carry = None if self.implicit is None else self.implicit.carry
        if carry is None or carry[0] is None:
            return None
        return {"stage1": carry[0].copy(), "stage2": carry[1].copy()}

    @classmethod
    def restore(cls, p, dtype, state):
        be = cls(p, dtype, state["pos"], state["pinned"], state.get("moments"))
        be.perm = np.array(state["perm"], np.int64)
        if state.get("ref") is not None:
            be.nl.rebuild_in_place(np.ascontiguousarray(state["ref"], np.float64), be.c64)
            be._new_list()
        if state.get("far") is not None:
            be.far = dict(state["far"])
            be._near_buffers()
        if state.get("implicit_carry") is not None and be.implicit is not None:
            c = state["implicit_carry"]
            be.implicit.carry = [np.array(c["stage1"], np.float64), np.array(c["stage2"], np.float64)]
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
        self.perm_version += 1
        if self.implicit is not None and self.implicit.carry[0] is not None:
            self.implicit.carry = [np.ascontiguousarray(c[order]) for c in self.implicit.carry]
        self.pos = np.ascontiguousarray(self.pos[order])
        self.pinned = np.ascontiguousarray(self.pinned[order])
        self.perm = self.perm[order]
        if self._m is not None:
            self._m = np.ascontiguousarray(self._m[order])

    def _update_list(self, at_step_start):
        pos = self.pos if at_step_start else self.x_pred
        res = self.nl.update(pos, self.c64, allow_sort=at_step_start)
        if res is None:
            return False
        if at_step_start:
            self._reorder(res)
        self._new_list()
        return at_step_start  # re-sorted

    # ---- one force evaluation -------------------------------------------------
    def _evaluate_full(self, pos, slot):
        """Moments and pair forces at ``pos`` (internal order; list current).

        Moments: C_p H0 y for the fixed model; otherwise ``dipole_iterations``
        Jacobi sweeps from C_p H0 y (cold) or from the last evaluation's
        moments (warm), the first sweep fused into the geometry pass. Forces
        go to ``self.force[slot]`` [F_u]. Over the whole Verlet list.
        """
        nl = self.nl
        m, f = self._evaluate_list(pos, slot, nl.start, nl.index, self.geom,
                                   (nl.lo, nl.hi, nl.offset), self.zeros, self.zeros)
        self.geom_stale = not self._mutual()  # the fixed model's pass stores no geometry
        return m, f

    def _evaluate_list(self, pos, slot, start, index, geom, win, h_extra, f_extra):
        """One evaluation over the pair list (start, index), plus a held field and force."""
        f = self.force[slot]
        if not self._mutual():  # the moments need no geometry: one pass, none stored
            self.rmin2 = kernels.geometry_forces(pos, start, index, self.c, self.c64, self.cold, self.bufs, win, f,
                                                 self.rep_inv_r, f_extra)
            self._m = self.cold
            self.geom_stale = True
            self._check(pos, f)
            return self.cold, f
        m = self._moments_list(pos, start, index, geom, win, h_extra)
        kernels.pair_forces(start, index, geom, m, self.c, self.bufs, win, f, self.rep_inv_r, f_extra)
        self._check(pos, f)
        return m, f

    def _mutual(self):
        return self.p.dipole_model == "mutual" and self.p.dipole_iterations > 0

    def _moments_list(self, pos, start, index, geom, win, h_extra):
        """Pair geometry of the list at ``pos`` and the moments from it (plus the held field)."""
        p, c = self.p, self.c
        mutual = self._mutual()
        warm = p.moment_init == "warm" and self._m is not None
        # the first Jacobi sweep is fused into the geometry pass, from y (cold) or from the
        # last moments (warm), into the buffer that does not hold them
        fuse, m_src = None, None
        if mutual and p.dipole_solver == "jacobi":
            m_src = self._m if warm else None
            fuse = self.buf[1] if m_src is self.buf[0] else self.buf[0]
        self.rmin2 = kernels.pair_geometry(pos, start, index, c, self.c64, geom, self.bufs, win, h_extra,
                                           fuse, m_src)

        def sweep(src, dst):
            kernels.dipole_sweep(start, index, geom, src, dst, c, self.bufs, win, h_extra)

        try:
            m, done = self._solve_moments(p, sweep, mutual, warm, fuse, h_extra)
        except SimulationError as e:  # report the particle by its original index
            if e.particle is None:
                raise
            raise SimulationError(e.step, int(self.perm[e.particle]), e.reason) from None
        self.sweeps += done
        if m is not self.cold and m is not self.buf[0] and m is not self.buf[1]:
            self.buf[0][...] = m  # keep the moments out of the CG work arrays
            m = self.buf[0]
        self._m = m
        return m

    # ---- the multirate far field --------------------------------------------------
    def _far_evaluation(self, pos, slot):
        """Full evaluation at ``pos``, then split at r_split: new near list, held far field and force.

        The moments are solved over the whole list, as in :meth:`evaluate`.
        The far field sum_far T m [m0 units of T m] and the far force [F_u]
        come from the pairs with r >= r_split; the forces returned are the
        near list's, at ``pos``, plus the far force.
        """
        nl, c = self.nl, self.c
        win = (nl.lo, nl.hi, nl.offset)
        m = self._moments_list(pos, nl.start, nl.index, self.geom, win, self.zeros)
        self.geom_stale = False
        ir_split = 1.0 / self.p.r_split
        start, index = kernels.near_rows(nl.start, nl.index, self.geom[3], self.dtype.type(ir_split))
        h_far = np.empty_like(self.zeros)
        f_far = np.empty_like(self.zeros)
        if self.fbufs is None or self.fbufs.shape != self.bufs.shape:
            self.fbufs = np.zeros_like(self.bufs)
        kernels.far_part(nl.start, nl.index, self.geom, m, c, self.bufs, self.fbufs, win,
                         self.rep_inv_r, ir_split, h_far, f_far)
        self.far = {"start": start, "index": index, "h_far": h_far, "f_far": f_far,
                    "step": np.int64(self.step_index)}
        self._near_buffers()
        # the near forces at the same positions, so that this step's forces are near + held far
        f = self.force[slot]
        kernels.pair_geometry(pos, start, index, c, self.c64, self.near_geom, self.bufs,
                              self.near_win, self.zeros)
        kernels.pair_forces(start, index, self.near_geom, m, c, self.bufs, self.near_win, f,
                            self.rep_inv_r, f_far)
        self._check(pos, f)
        return m, f

    def _near_buffers(self):
        far = self.far
        n = self.p.N
        self.near_geom = tuple(np.empty(far["index"].shape[0], self.dtype) for _ in range(4))
        self.near_win = scatter_windows(far["start"], far["index"], n, kernels.N_CHUNKS)

    def _near_evaluation(self, pos, slot):
        """The near list at ``pos`` plus the held far field and far force."""
        far = self.far
        self.geom_stale = True
        return self._evaluate_list(pos, slot, far["start"], far["index"], self.near_geom,
                                   self.near_win, far["h_far"], far["f_far"])

    def _far_due(self):
        if self.far is None or self.step_index - int(self.far["step"]) >= self.p.far_every:
            return True
        # sooner if the un-updated list might miss a pair closer than contact·a (never at
        # sane settings: it takes a displacement of (R_c + skin - contact) / 2, about 3a)
        lim = 0.5 * (self.nl.r_list - self.p.contact)
        return float(max_displacement2(self.pos, self.nl.ref, self.c64)) > lim * lim

    def _solve_moments(self, p, sweep, mutual, warm, fuse, h_extra):
        if not mutual:
            m, done = self.cold, 0
        elif p.dipole_solver == "cg":
            if self.cg_work is None:
                self.cg_work = [np.empty_like(self.cold) for _ in range(4)]
            # the sweeps add the held far field: the right-hand side is y + beta h_held
            rhs = None if h_extra is self.zeros else self.cold + self.c.beta * h_extra
            m, done = dipoles.cg(p, sweep, self._m if warm else self.cold, self.cold,
                                 self.cg_work, self.step_index, rhs)
        elif warm:
            m, done = dipoles.jacobi(p, sweep, fuse, self.buf, self.step_index, start=self._m)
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
        self._contacts = None
        if self.p.far_every == 1:
            self._update_list(at_step_start=True)
            self._evaluate_full(self.pos, 0)
        elif self._far_due():
            # the Verlet list is needed (and updated, re-sorting the particles) only here
            self._update_list(at_step_start=True)
            self._far_evaluation(self.pos, 0)
        else:
            self._near_evaluation(self.pos, 0)

    def finish_step(self):
        """Predictor, second evaluation, corrector and pinning: x_n -> x_{n+1}.

        Heun, or with ``time_scheme: rosenbrock`` the ROS2 stages of :mod:`simcore.model.motion`:
        each stage's velocity is replaced by the solution k of (I - g dt W) k = b, W the
        contact stiffness at x_n (:mod:`simcore.backends.cpu.implicit`).
        """
        c = self.c64
        self._contacts = None
        v1, v2 = self.vel
        kernels.velocities(self.pos, self.force[0], self.pinned, c, v1)
        stage1 = v1 if self.implicit is None else self._implicit_stage(v1, first=True)
        integrate.predict(self.pos, stage1, c, self.x_pred)
        if self.p.far_every == 1:
            self._update_list(at_step_start=False)
            _, f2 = self._evaluate_full(self.x_pred, 1)
        else:
            _, f2 = self._near_evaluation(self.x_pred, 1)
        kernels.velocities(self.x_pred, f2, self.pinned, c, v2)
        if self.implicit is not None:  # k2 from V(x~) - 2 k1; x_{n+1} = x_n + dt/2 (3 k1 + k2)
            v2 -= 2.0 * self.k1
            v2[...] = self._implicit_stage(v2, first=False)
            v1[...] = 3.0 * self.k1
        if integrate.correct_and_pin(self.pos, v1, v2, self.pinned, c):
            bad = ~np.isfinite(self.pos).all(axis=1)
            raise guard.non_finite(self.step_index, int(self.perm[int(np.argmax(bad))]), "position")
        self.step_index += 1

    def _implicit_stage(self, b, first):
        """k (N, 3) [a / t_u] of one ROS2 stage, (I - g dt W) k = b; the first stage
        builds W at x_n from the step's pair list and moments and keeps k1 in ``self.k1``."""
        p, solver = self.p, self.implicit
        if first:
            if p.far_every == 1:
                start, index, version = self.nl.start, self.nl.index, ("list", self.nl.builds, self.perm_version)
            else:
                start, index, version = self.far["start"], self.far["index"], ("far", int(self.far["step"]),
                                                                                self.perm_version)
            solver.assemble(self.pos, start, index, self._m, self.pinned, self.c64, p.implicit_range,
                            ROS2_GAMMA * float(self.c64.dt), version)
        k = solver.solve(b, 0 if first else 1, p.implicit_tolerance, p.implicit_iterations, self.step_index)
        if first:
            self.k1[...] = k
            return self.k1
        return k

    # ---- the interface (original order) ------------------------------------------
    def _original(self, a):
        out = np.empty_like(a)
        out[self.perm] = a
        return out

    def state(self):
        """(positions (N, 3) float64 [a], pinned (N,) int8) of the current step."""
        return self._original(self.pos), self._original(self.pinned)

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

    def stress_sums(self):
        """The plate and virial sums of :func:`simcore.measure.metrics.force_sums` [F_u], [F_u a],
        in float64 in original order, from forces() and x_n."""
        pos, pinned = self.state()
        return force_sums(self.forces(), pos, pinned)

    def contact_pairs(self):
        """Connected pairs (n, 2) int64, i < j, rows ascending, original indices, at x_n."""
        if self._contacts is None:
            pairs = self.perm[kernels.contact_pairs(self.pos, self.nl.start, self.nl.index, self.c64)]
            n = np.int64(self.p.N)
            lo = np.minimum(pairs[:, 0], pairs[:, 1]).astype(np.int64)
            hi = np.maximum(pairs[:, 0], pairs[:, 1]).astype(np.int64)
            key = np.sort(lo * n + hi)  # rows by (i, j): one sort of one key (N^2 < 2^63)
            self._contacts = np.stack([key // n, key % n], axis=1)
        return self._contacts.copy()

    def chain_counts(self):
        """Contacts, chains and pinned counts at x_n (host union-find, :mod:`simcore.measure.metrics`)."""
        return host_chain_counts(self.contact_pairs(), self._original(self.pinned))

    def sweep(self, v):
        """y + beta T v (N, 3) float64 [m0] at x_n (the full list, also in a multirate run)."""
        nl = self.nl
        win = (nl.lo, nl.hi, nl.offset)
        self._current_geometry()
        src = np.ascontiguousarray(np.asarray(v, self.dtype)[self.perm])
        dst = np.empty_like(src)
        kernels.dipole_sweep(nl.start, nl.index, self.geom, src, dst, self.c, self.bufs, win, self.zeros)
        return self._original(dst).astype(np.float64)

    def _current_geometry(self):
        """The full list's geometry at x_n, computed if the last evaluation left none (a near
        evaluation, or the fixed model's single pass)."""
        if self.geom_stale:
            nl = self.nl
            kernels.pair_geometry(self.pos, nl.start, nl.index, self.c, self.c64, self.geom, self.bufs,
                                  (nl.lo, nl.hi, nl.offset), self.zeros)
            self.geom_stale = False

    def neighbour_list_rebuilds(self):
        return int(self.nl.builds)

    def synchronize(self):
        """Nothing to wait for: the CPU kernels return when they are done."""

    def pair_count_within_cutoff(self):
        """Unordered pairs closer than R_c at the current positions (no evaluation, no state change
        but a list build when the run has none yet: the first step would build the same list)."""
        if self.nl.ref is None:
            self._update_list(at_step_start=True)
        return int(count_within(self.pos, self.nl.start, self.nl.index, self.c64))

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
