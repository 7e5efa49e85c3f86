"""The CUDA backend: one Heun step of the model, entirely on the device.

State in kernel units (:mod:`simcore.units`), on the device: positions
(N, 3) float64 [a], moments (N, 3) [m0] in the run's precision, pinned (N,)
int8 (-1 bottom, 0 free, +1 top). Per evaluation the host reads one small
report (rebuild needed, first bad particle, the sweep norms of the
divergence guard), plus the list's longest row after a rebuild; positions,
forces and contacts cross to the host only when the runner asks for a
sample, a snapshot or a checkpoint.

The mutual moments use the paper's method, a fixed number of Jacobi sweeps
(``dipole_solver: jacobi``, ``dipole_tolerance: 0``); with the guard of the
CPU backend, a run whose sweeps diverge stops with a SimulationError.
"""

import numpy as np
from numba import cuda

from .. import guard
from ..backend import Backend
from ..params import ConfigError
from ..units import make_consts, repulsion_inv_range
from . import chains, device_name, scan
from .cells import DeviceNeighbourList, fill
from .device import BLOCK, REDUCE_BLOCK, grid
from .kernels import (BAD_FORCE, BAD_POS, CLOSE, REBUILD, SWEEP, for_precision, plate_sums, report_size,
                      reset_report)

SKIN = 0.5  # Verlet skin [a], as on the CPU; any skin gives the same sums (sorted rows)


class CUDABackend(Backend):
    """Advance a run on the GPU (the interface of :class:`simcore.backend.Backend`).

    ``pos`` (N, 3) [a], ``pinned`` (N,) int8, ``moments`` (N, 3) [m0] or
    None: the warm-start moments carried over from a checkpoint.
    ``capacity``: initial neighbour-row capacity (default: from the density).
    """

    name = "cuda"

    @classmethod
    def supports(cls, p):
        """Why this backend cannot run ``p``: the options only the CPU backend has."""
        reasons = []
        if p.far_every > 1:
            reasons.append(f"far_every={p.far_every}: the multirate far field runs on the cpu backend only")
        if p.dipole_model == "mutual" and p.dipole_iterations > 0:
            if p.dipole_solver != "jacobi":
                reasons.append(f"dipole_solver={p.dipole_solver}: the cuda backend runs jacobi sweeps only")
            if p.dipole_tolerance > 0:
                reasons.append("dipole_tolerance > 0: the cuda backend runs exactly dipole_iterations sweeps")
        return reasons

    def __init__(self, p, dtype, pos, pinned, moments=None, *, capacity=None, skin=SKIN):
        reasons = self.supports(p)
        if reasons:
            raise ConfigError("backend", "the cuda backend cannot run this config: " + "; ".join(reasons))
        self.p = p
        self.dtype = np.dtype(dtype)
        self.c = make_consts(p, self.dtype)
        self.cg = make_consts(p, np.float64)  # box geometry and the Heun stages
        self.k = for_precision(self.dtype.name)
        n = self.n = p.N
        self.pos = cuda.to_device(np.ascontiguousarray(pos, np.float64))
        self.pos_new = cuda.device_array((n, 3), np.float64)
        self.x_pred = cuda.device_array((n, 3), np.float64)
        self.pinned = cuda.to_device(np.ascontiguousarray(pinned, np.int8))
        self.pinned_new = cuda.device_array(n, np.int8)
        cold = np.zeros((n, 3), self.dtype)
        cold[:, 1] = 1
        self.cold = cuda.to_device(cold)
        # three buffers, so that the sweeps never overwrite a warm start's moments
        self.buf = [cuda.device_array((n, 3), self.dtype) for _ in range(3)]
        self._m = None if moments is None else cuda.to_device(np.ascontiguousarray(moments, self.dtype))
        self.force = cuda.device_array((3, n), self.dtype)
        self.vel = cuda.device_array((3, n), np.float64)
        self.sweeps_per_eval = p.dipole_iterations if p.dipole_model == "mutual" else 0
        self.report = cuda.device_array(report_size(self.sweeps_per_eval), np.float64)
        self.sweep_report = cuda.device_array(report_size(1), np.float64)  # for sweep()
        self.nl = DeviceNeighbourList(n, p.cutoff, float(self.cg.h), skin, capacity)
        self.contact_counts = cuda.device_array(n, np.int32)
        self.contact_offsets = cuda.device_array(n + 1, np.int32)
        self.contact_out = cuda.device_array((max(n, 1), 2), np.int32)
        self.plates = cuda.device_array(2, np.float64)
        self.parent = cuda.device_array(n, np.int32)  # chains at sample steps
        self.chain_size = cuda.device_array(n, np.int32)
        self.chain_top = cuda.device_array(n, np.int8)
        self.chain_bottom = cuda.device_array(n, np.int8)
        self.chain_out = cuda.device_array(chains.RESULT_SIZE, np.float64)
        self.total = cuda.device_array(1, np.int64)
        self.rep_inv_r = self.dtype.type(repulsion_inv_range(p, self.dtype))
        self.step_index = 0
        self.sweeps = 0
        self._stale = True  # x_n left the skin of the current list (or there is none)
        self._stale_pred = False
        self._version = 0
        self._host = None

    # ---- one force evaluation -------------------------------------------------
    def _sweep_start(self):
        """Where this evaluation's sweeps start: the last moments (warm) or C_p H0 y (cold)."""
        warm = self.p.moment_init == "warm" and self._m is not None
        return self._m if warm else self.cold

    def moments_at(self, pos, sweeps=None):
        """Moments (N, 3) [m0] after ``sweeps`` (default: all) Jacobi sweeps at ``pos``.

        The list must be current and the report reset. The start (a warm
        start's moments) is never overwritten, so an evaluation can be redone.
        Returns (moments, moments of the sweep before).
        """
        src = prev = start = self._sweep_start()
        for k in range(self.sweeps_per_eval if sweeps is None else sweeps):
            dst = next(b for b in self.buf if b is not src and b is not start)
            self.k.dipole_sweep[grid(self.n), BLOCK](pos, src, dst, self.nl.nbr, self.nl.n_nbr, self.cg, self.c,
                                                     self.report, SWEEP + 2 * k)
            prev, src = src, dst
        self.sweeps += self.sweeps_per_eval if sweeps is None else sweeps
        return src, prev

    def _evaluate(self, pos, launch):
        """Reset the report, sweep the moments at ``pos``, run ``launch(m)``; returns m."""
        reset_report[1, 32](self.report, self.n)
        m, _ = self.moments_at(pos) if self.sweeps_per_eval else (self.cold, None)
        launch(m)
        return m

    def _diverging_particle(self, pos, sweep):
        """The particle whose moment changed most in sweep ``sweep`` (1-based), as on the CPU.

        Redoes the evaluation's sweeps (they are deterministic) up to that one.
        """
        m, before = self.moments_at(pos, sweep)
        return guard.worst_particle(m.copy_to_host() - before.copy_to_host())

    def _read_report(self, pos, final):
        """Raise SimulationError for what the last evaluation flagged; returns REBUILD.

        Checked in the CPU backend's order: diverging sweeps, non-finite
        forces, particles closer than one radius, non-finite positions.
        """
        rep = self.report.copy_to_host()
        n = self.n
        last = None
        for k in range(self.sweeps_per_eval):
            delta = float(np.sqrt(rep[SWEEP + 2 * k]))
            size = float(np.sqrt(rep[SWEEP + 2 * k + 1]))
            if guard.sweep_grew(last, delta, size, self.dtype):
                raise guard.diverging_sweeps(
                    self.step_index, self._diverging_particle(pos, k + 1), last, delta, k + 1,
                    remedy="use a smaller dt or dipole_model: fixed (dipole_solver: cg runs on the CPU backend)")
            last = delta
        if rep[BAD_FORCE] < n:
            raise guard.non_finite(self.step_index, int(rep[BAD_FORCE]))
        if rep[CLOSE] < n:
            self._raise_close(pos)
        if final and rep[BAD_POS] < n:
            raise guard.non_finite(self.step_index, int(rep[BAD_POS]), "position")
        return bool(rep[REBUILD])

    def _raise_close(self, pos):
        """Report the closest pair (i < j) at ``pos``, as the CPU backend does."""
        n = self.n
        rmin2 = cuda.device_array(n, self.dtype)
        jmin = cuda.device_array(n, np.int32)
        self.k.nearest[grid(n), BLOCK](pos, self.nl.nbr, self.nl.n_nbr, self.cg, self.c, rmin2, jmin)
        r2 = rmin2.copy_to_host()
        a = int(np.argmin(r2))
        b = int(jmin.copy_to_host()[a])
        raise guard.too_close(self.step_index, pos.copy_to_host(), a, b, float(self.cg.h))

    # ---- the Heun step -------------------------------------------------------------
    def begin_step(self):
        """First evaluation at x_n: moments, forces (3, N) on the device, v1 and the
        predictor x~ for :meth:`finish_step`."""
        if self._stale:
            self.nl.build(self.pos, self.cg)
            self._stale = False
        nl = self.nl

        def launch(m):
            self.k.forces_predict[grid(self.n), BLOCK](
                self.pos, m, nl.nbr, nl.n_nbr, self.rep_inv_r, self.pinned, self.cg, self.c,
                self.force, self.vel, self.x_pred, nl.ref, nl.lim2, self.report,
            )

        m1 = self._evaluate(self.pos, launch)
        self._stale_pred = self._read_report(self.pos, final=False)
        self._m = m1

    def finish_step(self):
        """Second evaluation at x~, corrector and pinning: x_n -> x_{n+1}."""
        if self._stale_pred:
            self.nl.build(self.x_pred, self.cg)
        nl = self.nl

        def launch(m):
            self.k.forces_correct[grid(self.n), BLOCK](
                self.x_pred, m, nl.nbr, nl.n_nbr, self.rep_inv_r, self.pos, self.vel, self.pinned,
                self.cg, self.c, self.pos_new, self.pinned_new, nl.ref, nl.lim2, self.report,
            )

        m2 = self._evaluate(self.x_pred, launch)
        self._stale = self._read_report(self.x_pred, final=True)
        self._m = m2
        self.pos, self.pos_new = self.pos_new, self.pos
        self.pinned, self.pinned_new = self.pinned_new, self.pinned
        self._version += 1
        self.step_index += 1

    # ---- measurements -----------------------------------------------------------
    def _current_list(self):
        """Make the list valid for x_n (it is after :meth:`begin_step`; the corrector
        flags when x_{n+1} left its skin)."""
        if self._stale:
            self.nl.build(self.pos, self.cg)
            self._stale = False

    def _contacts_on_device(self):
        """Write the contact pairs of x_n to ``contact_out[:total]`` (rows ascending); returns total."""
        self._current_list()
        n = self.n
        self.k.contact_count[grid(n), BLOCK](self.pos, self.nl.nbr, self.nl.n_nbr, self.cg, self.c,
                                             self.contact_counts)
        scan.exclusive_scan(self.contact_counts, self.contact_offsets, n)
        total = int(self.contact_offsets[n:].copy_to_host()[0])
        if total > self.contact_out.shape[0]:
            self.contact_out = cuda.device_array((int(total * 1.2) + 16, 2), np.int32)
        self.k.contact_write[grid(n), BLOCK](self.pos, self.nl.nbr, self.nl.n_nbr, self.cg, self.c,
                                             self.contact_offsets, self.contact_out)
        return total

    def contact_pairs(self):
        """Connected pairs (n, 2) int64, i < j, rows in ascending (i, j), at x_n, on the host."""
        total = self._contacts_on_device()
        return self.contact_out[:total].copy_to_host().astype(np.int64)

    def chain_counts(self):
        """(c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom) at x_n, on the device.

        c = contact pairs; the rest as :func:`simcore.measure.chain_statistics`
        and the pinned counts. Only six numbers cross to the host.
        """
        total = self._contacts_on_device()
        stats = chains.statistics(self.contact_out, total, self.pinned, self.parent, self.chain_size,
                                  self.chain_top, self.chain_bottom, self.chain_out)
        return (total, *stats)

    def plate_forces(self):
        """(sum of F_x over top-pinned, over bottom-pinned particles) [F_u] of the first
        evaluation of the step, reduced on the device.

        The shear stresses are tau = -top / h^2 and tau_bottom = +bottom / h^2.
        """
        fill[1, 2](self.plates, 0.0)
        plate_sums[grid(self.n, REDUCE_BLOCK), REDUCE_BLOCK](self.force, self.pinned, self.plates)
        top, bottom = self.plates.copy_to_host()
        return float(top), float(bottom)

    def pair_count_within_cutoff(self):
        """Unordered pairs closer than R_c at the current positions."""
        self._current_list()
        fill[1, 1](self.total, 0)
        self.k.cutoff_count[grid(self.n), BLOCK](self.pos, self.nl.nbr, self.nl.n_nbr, self.cg, self.c,
                                                 self.total)
        return int(self.total.copy_to_host()[0])

    # ---- what the runner reads ---------------------------------------------------
    def state(self):
        """(positions (N, 3) float64 [a], pinned (N,) int8) of the current step, on the host.

        Copied once per step however often it is asked for; treat as read-only.
        """
        if self._host is None or self._host[0] != self._version:
            self._host = (self._version, self.pos.copy_to_host(), self.pinned.copy_to_host())
        return self._host[1], self._host[2]

    def forces(self):
        """Forces (N, 3) float64 [F_u] of the first evaluation of the step, on the host."""
        return np.ascontiguousarray(self.force.copy_to_host().T, np.float64)

    def moments(self):
        """Moments (N, 3) float64 [m0] of the last evaluation on the host, or None."""
        return None if self._m is None else self._m.copy_to_host().astype(np.float64)

    def sweep(self, v):
        """y + beta T v (N, 3) float64 [m0] at x_n, by the sweep kernel (after begin_step())."""
        self._current_list()
        src = cuda.to_device(np.ascontiguousarray(v, self.dtype))
        dst = cuda.device_array((self.n, 3), self.dtype)
        reset_report[1, 32](self.sweep_report, self.n)
        self.k.dipole_sweep[grid(self.n), BLOCK](self.pos, src, dst, self.nl.nbr, self.nl.n_nbr, self.cg, self.c,
                                                 self.sweep_report, SWEEP)
        return dst.copy_to_host().astype(np.float64)

    def checkpoint_state(self):
        """Positions, pinning and the warm-start moments, on the host."""
        pos, pinned = self.state()
        return {"pos": pos.copy(), "pinned": pinned.copy(), "moments": self.moments()}

    @classmethod
    def restore(cls, p, dtype, state):
        return cls(p, dtype, state["pos"], state["pinned"], state.get("moments"))

    def neighbour_list_rebuilds(self):
        return int(self.nl.builds)

    def synchronize(self):
        cuda.synchronize()

    def device_bytes(self):
        """Device memory held by this backend [bytes]."""
        arrs = [self.pos, self.pos_new, self.x_pred, self.pinned, self.pinned_new, self.cold, *self.buf,
                self.force, self.vel, self.contact_counts, self.contact_offsets, self.contact_out,
                self.parent, self.chain_size, self.chain_top, self.chain_bottom]
        return int(sum(a.size * a.dtype.itemsize for a in arrs)) + self.nl.nbytes()

    def provenance(self):
        import numba_cuda

        return {
            "device": device_name(),
            "numba_cuda_version": getattr(numba_cuda, "__version__", "unknown"),
            "cuda_position_precision": "float64",
            "cuda_neighbour_capacity": int(self.nl.cap),
            "cuda_neighbour_rebuilds": int(self.nl.builds),
            "cuda_neighbour_reallocations": int(self.nl.reallocations),
            "cuda_device_bytes": self.device_bytes(),
            "cuda_bytes_per_particle": bytes_per_particle(self.dtype, self.nl.cap),
        }


def bytes_per_particle(precision, capacity):
    """Device memory per particle [bytes] of a run with neighbour-row ``capacity``.

    float64 positions (x_n, x_{n+1}, x~, list reference: 4 x 24), velocities
    v1 (24), 4 moment arrays (cold, 3 sweep buffers) and the forces in the
    run's precision (5 x 3 x 4 or 8), pinned (2 x 1), cell and order (2 x 4),
    row lengths (4), contact counts, offsets and pairs (4 + 4 + 8), and the
    rows, 4 x capacity, and the chain work arrays (4 + 4 + 1 + 1). The cell
    grid (3 x 4 bytes per cell) comes on top.
    """
    real = np.dtype(precision).itemsize
    return 4 * 24 + 24 + 5 * 3 * real + 2 + 2 * 4 + 4 + 16 + 4 * int(capacity) + 10

