"""The backend interface: what the runner, the bench and :func:`simcore.evaluate`
call, implemented in full by the CPU backend (:mod:`simcore.backends.cpu.backend`) and
the CUDA backend (:mod:`simcore.backends.cuda.backend`). This module is only the
interface and imports neither backend; :mod:`simcore.backends` is the registry
that selects and makes them.

A backend holds the state of one run in kernel units (:mod:`simcore.model.units`):
positions (N, 3) [a], moments (N, 3) [m0], pinned (N,) int8 (-1 bottom,
0 free, +1 top). Every array crossing this interface is on the host, in the
caller's particle order, with (N, 3) shapes; forces are in [F_u].

One step of the run is ``begin_step()`` (the first Heun evaluation at x_n,
the one every measurement of step n reads) and ``finish_step()`` (predictor,
second evaluation, corrector, pinning). Failures raise
:class:`simcore.SimulationError` (see :mod:`simcore.backends.guard`).
"""

from __future__ import annotations

import abc

import numpy as np

from ..model.params import Params


class Backend(abc.ABC):
    """One run advancing on a device. ``Backend(p, dtype, pos, pinned, moments=None)``:
    ``pos`` (N, 3) [a], ``pinned`` (N,) int8, ``moments`` (N, 3) [m0] or None
    (the warm start carried over, e.g. from a checkpoint)."""

    name: str
    step_index: int  # the step that begin_step() evaluates next (set by the runner on resume)
    sweeps: int  # dipole sweeps (or CG products) done so far, for benchmarks

    # ---- what it can run ----------------------------------------------------------
    @classmethod
    @abc.abstractmethod
    def supports(cls, p: Params) -> list[str]:
        """Why this backend cannot run config ``p``: one reason per option it lacks
        (empty when it can). :func:`simcore.backends.select` reads it."""

    # ---- the Heun step ----------------------------------------------------------
    @abc.abstractmethod
    def begin_step(self) -> None:
        """First evaluation at x_n: moments and forces of step n."""

    @abc.abstractmethod
    def finish_step(self) -> None:
        """Predictor, second evaluation, corrector and pinning: x_n -> x_{n+1}."""

    # ---- what begin_step() computed (host, original order) ----------------------
    @abc.abstractmethod
    def moments(self):
        """Moments (N, 3) float64 [m0] of the last evaluation, or None before the first.

        After begin_step() these are the moments of step n's forces; after
        finish_step() those of the second evaluation (the next warm start).
        """

    @abc.abstractmethod
    def forces(self):
        """Forces (N, 3) float64 [F_u] of the first evaluation of the current step."""

    @abc.abstractmethod
    def plate_forces(self):
        """(sum of F_x over the top-pinned, over the bottom-pinned particles) [F_u],
        of the first evaluation of the current step."""

    @abc.abstractmethod
    def stress_sums(self):
        """(sum F_x over the top-pinned, sum F_x over the bottom-pinned, sum F_y over the
        top-pinned particles [F_u], sum_i y_i F_i,x over every particle [F_u a]) of the
        first evaluation of the current step, at x_n (:func:`simcore.measure.metrics.force_sums`).

        The forces are those forces() returns: every pair's, held far ones included
        in a multirate run, no drag.
        """

    @abc.abstractmethod
    def contact_pairs(self):
        """Connected pairs (n, 2) int64, i < j, rows ascending, at x_n."""

    @abc.abstractmethod
    def chain_counts(self):
        """(c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom) at x_n.

        c: contact pairs; chains: connected components of >= 2 particles;
        members: particles in chains; spanning: chains holding a top- and a
        bottom-pinned particle (:func:`simcore.measure.metrics.chain_statistics`).
        """

    @abc.abstractmethod
    def state(self):
        """(positions (N, 3) float64 [a], pinned (N,) int8) of the current step; read-only."""

    @abc.abstractmethod
    def sweep(self, v):
        """One dipole sweep y + beta T v (N, 3) float64 [m0] at x_n, from v (N, 3) [m0].

        y = (0, 1, 0) per particle is C_p H0 in kernel units; beta T is C_p T.
        Valid after begin_step().
        """

    # ---- checkpoints, benchmarks, provenance ------------------------------------
    @abc.abstractmethod
    def checkpoint_state(self) -> dict:
        """Everything :meth:`restore` needs to continue the run."""

    @classmethod
    @abc.abstractmethod
    def restore(cls, p: Params, dtype, state: dict) -> "Backend":
        """A backend continuing from :meth:`checkpoint_state`'s dict."""

    @abc.abstractmethod
    def pair_count_within_cutoff(self) -> int:
        """Unordered pairs closer than R_c at the current positions."""

    @abc.abstractmethod
    def neighbour_list_rebuilds(self) -> int:
        """Neighbour-list builds so far."""

    @abc.abstractmethod
    def synchronize(self) -> None:
        """Wait until the device has finished all queued work (for timings)."""

    @abc.abstractmethod
    def provenance(self) -> dict:
        """Attributes of the run file that describe the device (``device`` at least)."""

    # ---- shared -----------------------------------------------------------------
    def dipole_residual(self) -> float:
        """Relative residual ||C_p H0 - (I - C_p T) m|| / ||C_p H0|| of the last
        begin_step()'s moments m, measured with one more sweep (kernel units:
        ||y - m + beta T m|| / ||y|| = ||sweep(m) - m|| / sqrt(N))."""
        m = self.moments()
        r = self.sweep(m) - m
        return float(np.sqrt(np.square(r).sum() / m.shape[0]))
