"""The CUDA backend: one Heun step of the model, entirely on the device.

State in kernel units (:mod:`simcore.model.units`), on the device: positions
(N, 3) float64 [a], moments (N, 3) [m0] in the run's precision, pinned (N,)
int8 (-1 bottom, 0 free, +1 top). Per evaluation the host reads one small
report (rebuild needed, first bad particle, the sweep norms of the
divergence guard), plus the list's longest row after a rebuild; positions,
forces and contacts cross to the host only when the runner asks for a
sample, a snapshot or a checkpoint.

Moments: the paper's method, a fixed number of Jacobi sweeps, with the
divergence guard of the CPU backend (:mod:`simcore.backends.guard`); Jacobi sweeps
until the change falls below ``dipole_tolerance`` (the host reads each
sweep's norms); or conjugate gradients (``dipole_solver: cg``), the dot
products summed per block on the device and over the blocks on the host in
a fixed order. Both algorithms are the CPU's (:mod:`simcore.backends.solvers`), over
this backend's kernels.

Multirate far field (``far_every > 1``), the scheme of the CPU backend
(:mod:`simcore.backends.cpu.backend`): every ``far_every`` steps a *far evaluation*
at x_n makes the full list current, solves the moments over it, and splits
it at r_split (:func:`simcore.backends.cuda.kernels.far_split`): the near rows, the
far pairs' field sum_far T m and their force are kept on the device. Every
other evaluation (and the predictor stage of a far step) runs over the near
rows at the current positions and adds the held far field to the sweeps and
the held far force to the forces. The full list is then not needed: it is
rebuilt at the next far evaluation when a particle left its skin, and it
must still hold every pair closer than contact·a (measurements), so the far
evaluation comes early when a particle has moved (R_c + skin - contact) / 2
from the list's reference positions (flagged by the corrector).
"""

import numpy as np
from numba import cuda

from .. import guard, solvers
from ..interface import Backend
from ...model.params import ConfigError
from ...model.units import make_consts, repulsion_inv_range
from . import chains, device_name, scan
from .cells import REALLOC_SLACK, ROW_SLACK, DeviceNeighbourList, _round_up, fill
from .device import BLOCK, REDUCE_BLOCK, grid
from .kernels import (BAD_FORCE, BAD_POS, CLOSE, FAR_DUE, REBUILD, SWEEP, bulk_sums, contact_count,
                      contact_write, for_precision, plate_sums, report_size, reset_report)



class CUDABackend(Backend):
    """Advance a run on the GPU (the interface of :class:`simcore.backends.interface.Backend`).

    ``pos`` (N, 3) [a], ``pinned`` (N,) int8, ``moments`` (N, 3) [m0] or
    None: the warm-start moments carried over from a checkpoint.
    ``capacity``: initial neighbour-row capacity (default: from the density).
    """

    name = "cuda"

    @classmethod
    def supports(cls, p):
        """Every config: the options of docs/MODEL.md all run on the GPU."""
        return []

    def __init__(self, p, dtype, pos, pinned, moments=None, *, capacity=None, skin=None):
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
        self.mutual = p.dipole_model == "mutual" and p.dipole_iterations > 0
        # Jacobi sweeps launched back to back, their guard read after the forces; otherwise the
        # host reads each sweep's norms (tolerance) or each CG dot product
        self.fixed_sweeps = self.mutual and p.dipole_solver == "jacobi" and p.dipole_tolerance == 0
        self.sweeps_per_eval = p.dipole_iterations if self.mutual else 0
        self.report = cuda.device_array(report_size(self.sweeps_per_eval), np.float64)
        self.sweep_report = cuda.device_array(report_size(1), np.float64)  # for sweep() and CG
        self.nl = DeviceNeighbourList(n, p.cutoff, float(self.cg.h), p.skin if skin is None else skin, capacity)
        self.contact_counts = cuda.device_array(n, np.int32)
        self.contact_offsets = cuda.device_array(n + 1, np.int32)
        self.contact_out = cuda.device_array((max(n, 1), 2), np.int32)
        self.plates = cuda.device_array(2, np.float64)
        self.sums = cuda.device_array(4, np.float64)  # plates, virial, top F_y
        self.parent = cuda.device_array(n, np.int32)  # chains at sample steps
        self.chain_size = cuda.device_array(n, np.int32)
        self.chain_top = cuda.device_array(n, np.int8)
        self.chain_bottom = cuda.device_array(n, np.int8)
        self.chain_out = cuda.device_array(chains.RESULT_SIZE, np.float64)
        self.total = cuda.device_array(1, np.int64)
        self.rep_inv_r = self.dtype.type(repulsion_inv_range(p, self.dtype))
        self.multirate = p.far_every > 1
        self.far = None  # the held far part, see _far_evaluation
        self.far_lim2 = (0.5 * (self.nl.r_list - p.contact)) ** 2 if self.multirate else np.inf
        self.ir_split = self.dtype.type(1.0 / p.r_split) if self.multirate else self.dtype.type(0)
        self.near_row_max = cuda.device_array(1, np.int32)
        self.cg_work = None
        self.implicit = None
        if p.time_scheme == "rosenbrock":
            from .implicit import ContactSolver

            self.implicit = ContactSolver(n)
        self.step_index = 0
        self.sweeps = 0
        self._stale = True  # x_n left the skin of the current list (or there is none)
        self._contacts_total = None  # contact_out[:total] holds the pairs of x_n (None: not yet this step)
        self._stale_pred = False
        self._version = 0
        self._host = None
        self._rows = None  # (rows, row lengths, held) of the evaluation in progress

    # ---- moments ------------------------------------------------------------------
    def _sweep_start(self):
        """Where this evaluation's sweeps start: the last moments (warm) or C_p H0 y (cold)."""
        warm = self.p.moment_init == "warm" and self._m is not None
        return self._m if warm else self.cold

    def _held(self, rows=None):
        """(held far field, held far force, 1) for the near rows, else (unread arrays, 0);
        ``rows`` (nbr, n_nbr, held), by default those of the evaluation in progress."""
        _, _, held = self._rows if rows is None else rows
        if held:
            return self.far["h_far"], self.far["f_far"], 1
        return self.cold, self.cold, 0

    def _sweep(self, pos, src, dst, report, slot):
        nbr, n_nbr, _ = self._rows
        h_held, _, held = self._held()
        self.k.dipole_sweep[grid(self.n), BLOCK](pos, src, dst, nbr, n_nbr, self.cg, self.c, report, slot,
                                                 h_held, held)

    def moments_at(self, pos, sweeps=None):
        """Moments (N, 3) [m0] after ``sweeps`` (default: all) Jacobi sweeps at ``pos``,
        over the rows of the evaluation in progress, and those of the sweep before.

        The report must be reset. The start (a warm start's moments) is never
        overwritten, so an evaluation can be redone.
        """
        src = prev = start = self._sweep_start()
        for k in range(self.sweeps_per_eval if sweeps is None else sweeps):
            dst = next(b for b in self.buf if b is not src and b is not start)
            self._sweep(pos, src, dst, self.report, SWEEP + 2 * k)
            prev, src = src, dst
        self.sweeps += self.sweeps_per_eval if sweeps is None else sweeps
        return src, prev

    def _sweep_norms(self, k):
        """(||m^k - m^(k-1)||, ||m^k||) [m0] of sweep k (0-based) of the evaluation in progress."""
        d2, m2 = self.report[SWEEP + 2 * k:SWEEP + 2 * k + 2].copy_to_host()
        return float(np.sqrt(d2)), float(np.sqrt(m2))

    def _jacobi_to_tolerance(self, pos):
        """Sweeps until the change is below dipole_tolerance times ||m||
        (:func:`simcore.backends.solvers.jacobi`; the first sweep, as the CPU's fused into
        the geometry pass, is not tested against the tolerance)."""
        p = self.p
        state = {"src": self._sweep_start(), "k": 0}
        start = state["src"]

        def one_sweep():
            k = state["k"]
            dst = next(b for b in self.buf if b is not state["src"] and b is not start)
            self._sweep(pos, state["src"], dst, self.report, SWEEP + 2 * k)
            self.sweeps += 1
            state["src"], state["k"] = dst, k + 1
            return self._sweep_norms(k)

        done, last, size = 0, None, None
        if p.dipole_iterations > 0:
            (last, size), done = one_sweep(), 1
        solvers.jacobi(one_sweep, p.dipole_iterations, p.dipole_tolerance, True, self.step_index, self.dtype,
                       lambda sweeps: self._diverging_particle(pos, sweeps), done, last, size)
        return state["src"]

    def _dot_partials(self):
        """The sum of the CG kernels' per-block partial sums (float64, fixed order)."""
        return float(np.sum(self.cg_work["partial"].copy_to_host()))

    def _conjugate_gradients(self, pos):
        """(I - beta T) m = y + beta h_held by conjugate gradients (:func:`simcore.backends.solvers.conjugate_gradients`,
        no preconditioner, as :func:`simcore.backends.cpu.dipoles.cg`)."""
        p, k, n = self.p, self.k, self.n
        if self.cg_work is None:
            self.cg_work = {name: cuda.device_array((n, 3), self.dtype) for name in ("r", "d", "q", "b")}
            self.cg_work["partial"] = cuda.device_array(grid(n), np.float64)
            y = self.cold.copy_to_host()
            self.cg_work["y2"] = float(np.sum(y.astype(np.float64) * y))  # ||y||^2, as on the CPU
        w = self.cg_work
        r, d, q, b = w["r"], w["d"], w["q"], w["b"]
        blocks = grid(n)
        h_held, _, held = self._held()
        k.cg_rhs[blocks, BLOCK](h_held, held, self.c, b)
        start_m = self._sweep_start()
        x = next(buf for buf in self.buf if buf is not start_m)
        x.copy_to_device(start_m)

        def start():
            self._sweep(pos, x, d, self.sweep_report, SWEEP)  # d = sweep(x), then r = d = b - A x
            k.cg_start[blocks, BLOCK](x, d, r, d, w["partial"])
            rr = self._dot_partials()
            return rr, rr, w["y2"]

        def product(beta):
            if beta:
                k.cg_direction[blocks, BLOCK](d, r, beta)  # d = beta d + r
            self._sweep(pos, d, q, self.sweep_report, SWEEP)
            k.cg_product[blocks, BLOCK](d, q, b, q, w["partial"])  # q = A d
            return self._dot_partials()

        def update(alpha):
            k.cg_update[blocks, BLOCK](x, r, d, q, alpha, w["partial"])
            rr = self._dot_partials()
            return rr, rr

        tol, step = p.dipole_tolerance, self.step_index
        iterations = solvers.conjugate_gradients(
            start, product, update, tol, max(p.dipole_iterations, 1) - 1, step,
            not_reached=lambda done, residual: guard.cg_not_reached(step, tol, done + 1, residual),
            not_definite=lambda: guard.not_positive_definite(step))
        self.sweeps += iterations + 1
        return x

    def _moments(self, pos):
        """The moments of the evaluation in progress at ``pos`` (the report reset)."""
        if not self.mutual:
            return self.cold
        if self.p.dipole_solver == "cg":
            return self._conjugate_gradients(pos)
        if not self.fixed_sweeps:
            return self._jacobi_to_tolerance(pos)
        return self.moments_at(pos)[0]

    # ---- one force evaluation -------------------------------------------------
    def _full_rows(self):
        return (self.nl.nbr, self.nl.n_nbr, 0)

    def _near_rows(self):
        return (self.far["near"], self.far["n_near"], 1)

    def _evaluate(self, pos, rows, launch):
        """Reset the report, solve the moments at ``pos`` over ``rows``, run ``launch(m)``; returns m."""
        self._rows = rows
        reset_report[1, 32](self.report, self.n)
        m = self._moments(pos)
        launch(m)
        return m

    def _diverging_particle(self, pos, sweep):
        """The particle whose moment changed most in sweep ``sweep`` (1-based), as on the CPU.

        Redoes the evaluation's sweeps (they are deterministic) up to that one.
        """
        m, before = self.moments_at(pos, sweep)
        return guard.worst_particle(m.copy_to_host() - before.copy_to_host())

    def _read_report(self, pos, final):
        """Raise SimulationError for what the last evaluation flagged; returns (REBUILD, FAR_DUE).

        Checked in the CPU backend's order: diverging sweeps, non-finite
        forces, particles closer than one radius, non-finite positions.
        """
        rep = self.report.copy_to_host()
        n = self.n
        last = None
        for k in range(self.sweeps_per_eval if self.fixed_sweeps else 0):
            delta = float(np.sqrt(rep[SWEEP + 2 * k]))
            size = float(np.sqrt(rep[SWEEP + 2 * k + 1]))
            if guard.sweep_grew(last, delta, size, self.dtype):
                raise guard.diverging_sweeps(self.step_index, self._diverging_particle(pos, k + 1), last, delta,
                                             k + 1)
            last = delta
        if rep[BAD_FORCE] < n:
            raise guard.non_finite(self.step_index, int(rep[BAD_FORCE]))
        if rep[CLOSE] < n:
            self._raise_close(pos)
        if final and rep[BAD_POS] < n:
            raise guard.non_finite(self.step_index, int(rep[BAD_POS]), "position")
        return bool(rep[REBUILD]), bool(rep[FAR_DUE])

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

    def _launch_predict(self, rows):
        nbr, n_nbr, _ = rows
        _, f_held, held = self._held(rows)
        nl = self.nl

        def launch(m):
            self.k.forces_predict[grid(self.n), BLOCK](
                self.pos, m, nbr, n_nbr, self.rep_inv_r, self.pinned, self.cg, self.c,
                self.force, self.vel, self.x_pred, nl.ref, nl.lim2, self.report, f_held, held,
            )

        return launch

    # ---- the multirate far field ----------------------------------------------------
    def _far_due(self):
        far = self.far
        return far is None or self.step_index - far["step"] >= self.p.far_every or far["early"]

    def _near_arrays(self, capacity):
        far = self.far
        far["near"] = cuda.device_array((capacity, self.n), np.int32)
        far["n_near"] = cuda.device_array(self.n, np.int32)

    def _far_evaluation(self):
        """First evaluation at x_n over the full list, then the split at r_split.

        The moments are solved over the whole list; the near rows, the far
        field and the far force of the pairs with r >= r_split are kept; the
        forces are the near rows' plus the far force, at x_n.
        """
        n = self.n
        if self.far is None:
            self.far = {"h_far": cuda.device_array((n, 3), self.dtype),
                        "f_far": cuda.device_array((n, 3), self.dtype), "step": 0, "early": False}
            self._near_arrays(default_near_capacity(n, self.p.r_split, float(self.cg.h)))
        far = self.far
        self._rows = self._full_rows()
        reset_report[1, 32](self.report, n)
        m = self._moments(self.pos)
        while True:
            fill[1, 1](self.near_row_max, 0)
            self.k.far_split[grid(n), BLOCK](
                self.pos, m, self.nl.nbr, self.nl.n_nbr, self.rep_inv_r, self.ir_split, self.cg, self.c,
                far["h_far"], far["f_far"], far["near"], far["n_near"], self.near_row_max)
            longest = int(self.near_row_max.copy_to_host()[0])
            if longest <= far["near"].shape[0]:
                break
            self._near_arrays(_round_up(REALLOC_SLACK * longest + 8))
        far["step"], far["early"] = int(self.step_index), False
        self._rows = self._near_rows()
        self._launch_predict(self._rows)(m)
        return m

    # ---- the Heun step -------------------------------------------------------------
    def begin_step(self):
        """First evaluation at x_n: moments, forces (3, N) on the device, v1 and the
        predictor x~ for :meth:`finish_step`."""
        self._contacts_total = None
        if self.multirate and not self._far_due():
            m1 = self._evaluate(self.pos, self._near_rows(), self._launch_predict(self._near_rows()))
        else:
            if self._stale:
                self.nl.build(self.pos, self.cg)
                self._stale = False
            if self.multirate:
                m1 = self._far_evaluation()
            else:
                m1 = self._evaluate(self.pos, self._full_rows(), self._launch_predict(self._full_rows()))
        self._stale_pred = self._read_report(self.pos, final=False)[0]
        self._m = m1

    def finish_step(self):
        """Second evaluation at x~, corrector and pinning: x_n -> x_{n+1}; with
        ``time_scheme: rosenbrock`` the ROS2 stages of :mod:`simcore.model.motion` instead
        (:meth:`_rosenbrock_finish`)."""
        self._contacts_total = None
        if self.implicit is not None:
            return self._rosenbrock_finish()
        if self.multirate:
            rows = self._near_rows()  # the full list is not needed until the next far evaluation
        else:
            if self._stale_pred:
                self.nl.build(self.x_pred, self.cg)
            rows = self._full_rows()
        nl = self.nl
        nbr, n_nbr, _ = rows
        _, f_held, held = self._held(rows)

        def launch(m):
            self.k.forces_correct[grid(self.n), BLOCK](
                self.x_pred, m, nbr, n_nbr, self.rep_inv_r, self.pos, self.vel, self.pinned,
                self.cg, self.c, self.pos_new, self.pinned_new, nl.ref, nl.lim2, self.report,
                f_held, held, self.far_lim2,
            )

        self._end_step(self._evaluate(self.x_pred, rows, launch))

    def _end_step(self, m2):
        """After the corrector: read its flags, keep the second evaluation's moments ``m2`` (the
        next warm start) and make x_{n+1} the current state."""
        stale, early = self._read_report(self.x_pred, final=True)
        if self.multirate:  # the list was not rebuilt at x~: x_{n+1} is measured from the same reference
            self._stale = self._stale or stale
            self.far["early"] = early
        else:
            self._stale = stale
        self._m = m2
        self.pos, self.pos_new = self.pos_new, self.pos
        self.pinned, self.pinned_new = self.pinned_new, self.pinned
        self._version += 1
        self.step_index += 1

    def _rosenbrock_finish(self):
        """The two ROS2 stages: (I - g dt W) k1 = v1 at x_n, x~ = x_n + dt k1, (I - g dt W) k2 =
        V(x~) - 2 k1, x_{n+1} = x_n + dt/2 (3 k1 + k2) and pinning (:mod:`simcore.backends.cuda.implicit`)."""
        from . import implicit
        from ...model.motion import ROS2_GAMMA

        p, ct, n, nl = self.p, self.implicit, self.n, self.nl
        blocks = grid(n)
        rows = self._near_rows() if self.multirate else self._full_rows()
        nbr, n_nbr, _ = rows
        ct.assemble(self.pos, nbr, n_nbr, self._m, self.pinned, self.cg, p.implicit_range,
                    ROS2_GAMMA * float(self.cg.dt))
        w = ct.work
        implicit.velocity_rows[blocks, BLOCK](self.vel, w["b"])
        k1 = w["k1"]
        k1.copy_to_device(ct.solve(w["b"], 0, p.implicit_tolerance, p.implicit_iterations, self.step_index))
        fill[1, 1](ct.flag, 0)
        implicit.stage_predict[blocks, BLOCK](self.pos, k1, self.cg, self.x_pred, nl.ref, nl.lim2, ct.flag)
        if not self.multirate:
            if int(ct.flag.copy_to_host()[0]):
                nl.build(self.x_pred, self.cg)
            rows = self._full_rows()
            nbr, n_nbr, _ = rows
        _, f_held, held = self._held(rows)

        def launch(m):
            self.k.forces_rhs[blocks, BLOCK](self.x_pred, m, nbr, n_nbr, self.rep_inv_r, self.pinned, self.cg,
                                             self.c, k1, self.report, f_held, held, w["b"])

        m2 = self._evaluate(self.x_pred, rows, launch)
        k2 = ct.solve(w["b"], 1, p.implicit_tolerance, p.implicit_iterations, self.step_index)
        implicit.stage_correct[blocks, BLOCK](self.pos, k1, k2, self.pinned, self.cg, self.pos_new,
                                              self.pinned_new, nl.ref, nl.lim2, self.report, held, self.far_lim2)
        self._end_step(m2)

    # ---- measurements -----------------------------------------------------------
    def _current_list(self, contacts_only=False):
        """Make the list valid for x_n (it is after :meth:`begin_step`; the corrector
        flags when x_{n+1} left its skin).

        ``contacts_only``: the list need only hold the pairs closer than
        contact·a, as a multirate run's list does between far evaluations
        (their early trigger keeps it so), which is then not rebuilt.
        """
        if self._stale and not (contacts_only and self.multirate and self.nl.builds):
            self.nl.build(self.pos, self.cg)
            self._stale = False

    def _contacts_on_device(self):
        """Write the contact pairs of x_n to ``contact_out[:total]`` (rows ascending); returns total.

        Once per step: a step's sample (chain counts) and frame (contact pairs) share the pairs,
        as the CPU backend's cache does.
        """
        if self._contacts_total is not None:
            return self._contacts_total
        self._current_list(contacts_only=True)
        n = self.n
        contact_count[grid(n), BLOCK](self.pos, self.nl.nbr, self.nl.n_nbr, self.cg, self.contact_counts)
        scan.exclusive_scan(self.contact_counts, self.contact_offsets, n)
        total = int(self.contact_offsets[n:].copy_to_host()[0])
        if total > self.contact_out.shape[0]:
            self.contact_out = cuda.device_array((int(total * 1.2) + 16, 2), np.int32)
        contact_write[grid(n), BLOCK](self.pos, self.nl.nbr, self.nl.n_nbr, self.cg, self.contact_offsets,
                                      self.contact_out)
        self._contacts_total = total
        return total

    def contact_pairs(self):
        """Connected pairs (n, 2) int64, i < j, rows in ascending (i, j), at x_n, on the host."""
        total = self._contacts_on_device()
        return self.contact_out[:total].copy_to_host().astype(np.int64)

    def chain_counts(self):
        """(c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom) at x_n, on the device.

        c = contact pairs; the rest as :func:`simcore.measure.metrics.chain_statistics`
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

    def stress_sums(self):
        """(top F_x, bottom F_x, top F_y [F_u], sum_i y_i F_i,x [F_u a]) of the first
        evaluation of the step at x_n, reduced on the device; four numbers cross to the host."""
        fill[1, 4](self.sums, 0.0)
        plate_sums[grid(self.n, REDUCE_BLOCK), REDUCE_BLOCK](self.force, self.pinned, self.sums)
        bulk_sums[grid(self.n, REDUCE_BLOCK), REDUCE_BLOCK](self.force, self.pos, self.pinned, self.sums, 2)
        top, bottom, virial, top_y = self.sums.copy_to_host()
        return float(top), float(bottom), float(top_y), float(virial)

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
        """y + beta T v (N, 3) float64 [m0] at x_n over the full list (also in a multirate run),
        by the sweep kernel (after begin_step())."""
        self._current_list()
        src = cuda.to_device(np.ascontiguousarray(v, self.dtype))
        dst = cuda.device_array((self.n, 3), self.dtype)
        reset_report[1, 32](self.sweep_report, self.n)
        self.k.dipole_sweep[grid(self.n), BLOCK](self.pos, src, dst, self.nl.nbr, self.nl.n_nbr, self.cg, self.c,
                                                 self.sweep_report, SWEEP, self.cold, 0)
        return dst.copy_to_host().astype(np.float64)

    def checkpoint_state(self):
        """Positions, pinning, the warm-start moments, the list's reference positions and
        whether x_n left its skin, and the held far part (near rows as CSR), on the host."""
        pos, pinned = self.state()
        built = self.nl.builds > 0
        state = {"pos": pos.copy(), "pinned": pinned.copy(), "moments": self.moments(),
                 "ref": self.nl.ref.copy_to_host() if built else None, "stale": np.bool_(self._stale or not built)}
        far = self.far
        if far is not None:
            cnt = far["n_near"].copy_to_host().astype(np.int64)
            rows = far["near"].copy_to_host()
            state["far"] = {
                "start": np.concatenate([[0], np.cumsum(cnt)]).astype(np.int64),
                "index": np.concatenate([rows[:cnt[i], i] for i in range(self.n)] + [np.zeros(0, np.int32)]),
                "h_far": far["h_far"].copy_to_host(), "f_far": far["f_far"].copy_to_host(),
                "step": np.int64(far["step"]), "early": np.bool_(far["early"]),
            }
        if self.implicit is not None and self.implicit.carried:
            state["implicit_carry"] = {"stage1": self.implicit.carry[0].copy_to_host(),
                                       "stage2": self.implicit.carry[1].copy_to_host()}
        return state

    @classmethod
    def restore(cls, p, dtype, state):
        be = cls(p, dtype, state["pos"], state["pinned"], state.get("moments"))
        if state.get("ref") is not None:  # the same list as the run that wrote the checkpoint
            be.nl.build(cuda.to_device(np.ascontiguousarray(state["ref"], np.float64)), be.cg)
            be._stale = bool(state["stale"])
        far = state.get("far")
        if far is not None:
            start, index = np.asarray(far["start"], np.int64), np.asarray(far["index"], np.int32)
            cnt = np.diff(start)
            rows = np.zeros((max(1, _round_up(int(cnt.max(initial=0)))), be.n), np.int32)
            for i in range(be.n):
                rows[:cnt[i], i] = index[start[i]:start[i + 1]]
            be.far = {"h_far": cuda.to_device(np.ascontiguousarray(far["h_far"], be.dtype)),
                      "f_far": cuda.to_device(np.ascontiguousarray(far["f_far"], be.dtype)),
                      "near": cuda.to_device(rows), "n_near": cuda.to_device(cnt.astype(np.int32)),
                      "step": int(far["step"]), "early": bool(far["early"])}
        carry = state.get("implicit_carry")
        if carry is not None and be.implicit is not None:
            be.implicit.carry = [cuda.to_device(np.ascontiguousarray(carry["stage1"], np.float64)),
                                 cuda.to_device(np.ascontiguousarray(carry["stage2"], np.float64))]
            be.implicit.carried = True
        return be

    def neighbour_list_rebuilds(self):
        return int(self.nl.builds)

    def synchronize(self):
        cuda.synchronize()

    def device_bytes(self):
        """Device memory held by this backend [bytes]."""
        arrs = [self.pos, self.pos_new, self.x_pred, self.pinned, self.pinned_new, self.cold, *self.buf,
                self.force, self.vel, self.contact_counts, self.contact_offsets, self.contact_out,
                self.parent, self.chain_size, self.chain_top, self.chain_bottom]
        if self.far is not None:
            arrs += [self.far[k] for k in ("h_far", "f_far", "near", "n_near")]
        if self.cg_work is not None:
            arrs += [self.cg_work[k] for k in ("r", "d", "q", "b", "partial")]
        return int(sum(a.size * a.dtype.itemsize for a in arrs)) + self.nl.nbytes()

    def provenance(self):
        import numba_cuda

        out = {
            "device": device_name(),
            "numba_cuda_version": getattr(numba_cuda, "__version__", "unknown"),
            "cuda_position_precision": "float64",
            "cuda_neighbour_capacity": int(self.nl.cap),
            "cuda_neighbour_rebuilds": int(self.nl.builds),
            "cuda_neighbour_reallocations": int(self.nl.reallocations),
            "cuda_device_bytes": self.device_bytes(),
            "cuda_bytes_per_particle": bytes_per_particle(self.dtype, self.nl.cap, self.near_capacity(),
                                                          self.cg_work is not None),
        }
        if self.far is not None:
            out["cuda_near_capacity"] = self.near_capacity()
        return out

    def near_capacity(self):
        """Row capacity of the multirate near list (0 without one)."""
        return 0 if self.far is None else int(self.far["near"].shape[0])


def default_near_capacity(n, r_split, h):
    """Initial capacity of the multirate near rows: ROW_SLACK times the mean number of
    particles within ``r_split`` [a] in a uniform fluid of ``n`` in a box of side ``h`` [a], + 16."""
    mean = min(n - 1, n * 4.0 / 3.0 * np.pi * r_split ** 3 / h ** 3)
    return _round_up(ROW_SLACK * mean + 16)


def bytes_per_particle(precision, capacity, near_capacity=0, cg=False):
    """Device memory per particle [bytes] of a run with neighbour-row ``capacity``.

    float64 positions (x_n, x_{n+1}, x~, list reference: 4 x 24), velocities
    v1 (24), 4 moment arrays (cold, 3 sweep buffers) and the forces in the
    run's precision (5 x 3 x 4 or 8), pinned (2 x 1), cell and order (2 x 4),
    row lengths (4), contact counts, offsets and pairs (4 + 4 + 8), and the
    rows, 4 x capacity, and the chain work arrays (4 + 4 + 1 + 1). The cell
    grid (3 x 4 bytes per cell) comes on top. A multirate run
    (``near_capacity`` > 0) adds the held far field and force (2 x 3 x 4 or
    8), the near rows (4 x near_capacity) and their lengths (4); conjugate
    gradients (``cg``) four work arrays (4 x 3 x 4 or 8), and one float64 per
    thread block on top.
    """
    real = np.dtype(precision).itemsize
    out = 4 * 24 + 24 + 5 * 3 * real + 2 + 2 * 4 + 4 + 16 + 4 * int(capacity) + 10
    if near_capacity:
        out += 2 * 3 * real + 4 * int(near_capacity) + 4
    if cg:
        out += 4 * 3 * real
    return out
