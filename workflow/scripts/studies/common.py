"""What every study shares: the rule's log and running one study point.

One way to run a study point (:func:`run_point`): in-process through
:func:`simcore.run`, on the threads Snakemake gave the job
(``numba.set_num_threads``), with one failure record: a run that stops with
a :class:`simcore.SimulationError` gives a Dataset with no data and the
attributes ``failed = 1``, ``error`` (the reason), ``error_step`` and
``error_particle`` (-1 when unknown) beside its parameters; a run that
finishes has ``failed = 0``. Any other exception (a bug, a missing file, a
full disk) and an interruption (SIGINT, SIGTERM) propagate: the job fails.
With a ``checkpoint`` path and ``checkpoint_every`` > 0 the run writes
checkpoints there and resumes from one left by a killed job. A run may
continue a finished shorter run of the same trajectory (``continue_from``,
:func:`simcore.run`): a checkpoint of its own, when a killed job left one,
comes first. Every file is written through :func:`simcore.atomic_output`.
With a ``log``, simcore's progress line (steps done, steps/s, ETA) goes to
it every PROGRESS_EVERY seconds, so a long job shows how far it is in its
log file.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import sys
import time

import numpy as np

import simcore
from simcore import atomic_output, read_csv, write_csv, write_text  # noqa: F401 - the writers of the studies


def setup_log(path, name) -> logging.Logger:
    """Send logging, warnings and any uncaught exception to the log file ``path`` (stderr if None)."""
    logging.basicConfig(filename=path, level=logging.INFO, force=True,
                        format="%(asctime)s %(levelname)s %(message)s")
    logging.captureWarnings(True)
    log = logging.getLogger(name)

    def excepthook(kind, value, tb):
        log.error("failed", exc_info=(kind, value, tb))
        sys.__excepthook__(kind, value, tb)

    sys.excepthook = excepthook
    return log


def rule_log(snakemake) -> logging.Logger:
    """:func:`setup_log` for the rule of an entry script."""
    return setup_log(snakemake.log[0] if snakemake.log else None, snakemake.rule)


def numbers(rows):
    """CSV rows with every value that reads as a float turned into one (in place); returns rows."""
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def failure_record(p, error):
    """The Dataset of a failed run: no data; its parameters, failed = 1, error, error_step, error_particle."""
    import xarray as xr

    attrs = dict(p.as_dict())
    attrs.update(h=p.h, L0=p.L0, c0=p.c0, n_steps=p.n_steps, failed=1, error=str(error.reason),
                 error_step=-1 if error.step is None else int(error.step),
                 error_particle=-1 if error.particle is None else int(error.particle))
    return xr.Dataset(attrs=attrs)


def failure_error(attrs):
    """The SimulationError a failure record stands for (``str()`` of it: "step S, particle P: reason")."""
    step, particle = int(attrs["error_step"]), int(attrs["error_particle"])
    return simcore.SimulationError(None if step < 0 else step, None if particle < 0 else particle, attrs["error"])


def remove_checkpoint(path):
    """Remove the checkpoint ``path`` of a run whose run file is written (no error when absent)."""
    if os.path.exists(path):
        os.remove(path)


def perturbed_initial(p, rms, seed=20111):
    """(positions (N, 3) [m], pinned (N,)): simcore's initial state plus noise of ``rms`` [a].

    x and z are wrapped, y is clamped to [a, h - a]; the noise is Gaussian per coordinate.
    """
    pos_m, pinned = simcore.random_state(p)
    pos = pos_m / p.a + rms * np.random.default_rng(seed).standard_normal(pos_m.shape)
    h = p.h / p.a
    pos[:, 0] = np.mod(pos[:, 0], h)
    pos[:, 2] = np.mod(pos[:, 2], h)
    pos[:, 1] = np.clip(pos[:, 1], 1.0, h - 1.0)
    return pos * p.a, pinned


PROGRESS_EVERY = 60.0  # [s] between progress lines in a run's log


class LogLines(io.TextIOBase):
    """A text stream that hands each complete line written to it to ``log.info``."""

    def __init__(self, log):
        self.log, self.pending = log, ""

    def write(self, text):
        self.pending += text
        *lines, self.pending = self.pending.split("\n")
        for line in lines:
            if line.strip():
                self.log.info("%s", line)
        return len(text)


def continued_failure(p, path):
    """The failure record of a run whose shorter run (``path``) failed: it fails the same way."""
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as old:
        if not int(old.attrs.get("failed", 0)):
            return None
        e = failure_error(old.attrs)
    return failure_record(p, simcore.SimulationError(e.step, e.particle, f"the run it continues failed: {e.reason}"))


def run_point(config, threads, initial=None, log=None, checkpoint=None, continue_from=None):
    """Run one study point; returns the run Dataset or its failure record (see the module).

    ``config``: complete or partial simcore parameters; ``threads``: the
    job's threads; ``initial``: as :func:`simcore.run`; ``checkpoint``: the
    checkpoint path (used when ``checkpoint_every`` > 0; the caller removes it
    once the run file is written); ``continue_from``: the run file of a
    shorter run to continue (a failed one gives a failure record). Adds
    ``wall_seconds``.
    """
    import numba

    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    p = config if isinstance(config, simcore.Params) else simcore.make_params(config)
    checkpoint = checkpoint if p.checkpoint_every else None
    if continue_from and checkpoint and os.path.exists(checkpoint):
        continue_from = None  # a killed continuation resumes from its own checkpoint
    t0 = time.perf_counter()
    ds = continued_failure(p, continue_from) if continue_from else None
    if ds is None:
        try:
            with contextlib.redirect_stderr(LogLines(log)) if log else contextlib.nullcontext():
                ds = simcore.run(p, initial, checkpoint=checkpoint, progress=log is not None,
                                 progress_every=PROGRESS_EVERY, continue_from=continue_from)
        except simcore.SimulationError as e:
            if log:
                log.warning("simulation failed: %s", e)
            ds = failure_record(p, e)
        else:
            ds.attrs["failed"] = 0
            if log and continue_from:
                log.info("continued %s from step %d of %d", continue_from, ds.attrs["resumed_from_step"], p.n_steps)
            elif log and ds.attrs.get("resumed_from_step"):
                log.info("resumed from the checkpoint %s at step %d of %d", checkpoint, ds.attrs["resumed_from_step"],
                         p.n_steps)
    ds.attrs["wall_seconds"] = time.perf_counter() - t0
    if log:
        (log.error if ds.attrs["failed"] else log.info)(
            "N=%d shear_rate=%g dt=%g: %s in %.1f s", p.N, p.shear_rate, p.dt,
            "FAILED (the study goes on without this point)" if ds.attrs["failed"] else "done",
            ds.attrs["wall_seconds"])
    return ds
