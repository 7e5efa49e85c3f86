"""What every study shares: the rule's log, figure files, and running one study point.

One way to run a study point (:func:`run_point`): in-process through
:func:`simcore.run`, on the threads Snakemake gave the job
(``numba.set_num_threads``), with one failure record: a run that stops with
a :class:`simcore.SimulationError` gives a Dataset with no data and the
attributes ``failed = 1``, ``error`` (the reason), ``error_step`` and
``error_particle`` (-1 when unknown) beside its parameters; a run that
finishes has ``failed = 0``. Any other exception (a bug, a missing file, a
full disk) and an interruption (SIGINT, SIGTERM) propagate: the job fails.
With a ``checkpoint`` path and ``checkpoint_every`` > 0 the run writes
checkpoints there and resumes from one left by a killed job. Every file is
written through :func:`simcore.atomic_output`.
"""

from __future__ import annotations

import logging
import sys
import time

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


def save_figure(fig, out, caption, **savefig):
    """Write ``fig`` to ``out["png"]`` (150 dpi) and ``out["pdf"]``, ``caption`` to
    ``out["caption"]``, atomically, and close the figure. ``savefig``: extra
    arguments of matplotlib's savefig (e.g. bbox_inches="tight")."""
    import matplotlib.pyplot as plt

    for key in ("png", "pdf"):
        with atomic_output(out[key]) as tmp:
            fig.savefig(tmp, format=key, dpi=150, **savefig)
    plt.close(fig)
    write_text(out["caption"], caption.strip() + "\n")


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
    import os

    if os.path.exists(path):
        os.remove(path)


def run_point(config, threads, initial=None, log=None, checkpoint=None):
    """Run one study point; returns the run Dataset or its failure record (see the module).

    ``config``: complete or partial simcore parameters; ``threads``: the
    job's threads; ``initial``: as :func:`simcore.run`; ``checkpoint``: the
    checkpoint path (used when ``checkpoint_every`` > 0; the caller removes it
    once the run file is written). Adds ``wall_seconds``.
    """
    import numba

    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    p = config if isinstance(config, simcore.Params) else simcore.make_params(config)
    t0 = time.perf_counter()
    try:
        ds = simcore.run(p, initial, checkpoint=checkpoint if p.checkpoint_every else None, progress=False)
    except simcore.SimulationError as e:
        if log:
            log.warning("simulation failed: %s", e)
        ds = failure_record(p, e)
    else:
        ds.attrs["failed"] = 0
        if log and ds.attrs.get("resumed_from_step"):
            log.info("resumed from the checkpoint %s at step %d of %d", checkpoint, ds.attrs["resumed_from_step"],
                     p.n_steps)
    ds.attrs["wall_seconds"] = time.perf_counter() - t0
    if log:
        (log.error if ds.attrs["failed"] else log.info)(
            "N=%d shear_rate=%g dt=%g: %s in %.1f s", p.N, p.shear_rate, p.dt,
            "FAILED (the study goes on without this point)" if ds.attrs["failed"] else "done",
            ds.attrs["wall_seconds"])
    return ds
