"""Timers: seconds per step and per force evaluation at the paper's settings.

:func:`time_steps` and :class:`StepTimer` time blocks of Heun steps of the
paper's physics (:func:`bench_config`: mutual dipoles, 3 sweeps, R_c = 8a,
k = 20, dt = 5e-8 s, phi = 0.25, a shear rate of 500 1/s) from the random
initial state or a given one: a few untimed steps compile and warm up, then
the median seconds per step of the timed blocks. :func:`time_evaluations`
times one force evaluation at fixed positions, :func:`time_sample` one
measurement sample. ``simcore bench`` (:mod:`simcore.benchcli`) prints and
writes their table.
"""

from __future__ import annotations

import platform
import statistics
import time

import numpy as np

PAPER_GTX480 = {1380: 0.011, 10480: 0.025, 103100: 0.179, 1000000: 1.69}


def bench_config(N, backend="cpu", precision=None, **extra):
    """The config of the paper's physics at N particles and 500 1/s, no samples; ``extra`` overrides."""
    cfg = {"N": N, "shear_rate": 500.0, "backend": backend, "metrics_every": 10**9}
    if precision:
        cfg["precision"] = precision
    cfg.update(extra)
    return cfg


class StepTimer:
    """Times blocks of steps of one run: ``StepTimer(config, initial)``, then :meth:`block`.

    ``config``: parameters (mapping or Params; its ``backend`` picks the
    device); ``initial``: None (simcore's random initial state) or
    (positions (N, 3) [m], pinned (N,)). ``warmup`` untimed steps compile
    and warm up. Several timers can take turns, so that a change in the load
    of a shared machine falls on each alike.
    """

    def __init__(self, config, initial=None, warmup=3):
        from .backends.registry import create, select
        from .model.initial import random_state
        from .model.params import Params, make_params
        from .model.units import make_consts

        p = config if isinstance(config, Params) else make_params(config)
        name = select(p).name
        if initial is None:
            pos, pinned = random_state(p, make_consts(p, np.float64)), np.zeros(p.N, np.int8)
        else:
            pos, pinned = np.asarray(initial[0], np.float64) / p.a, np.asarray(initial[1], np.int8)
        self.p = p
        self.backend = create(name, p, pos, pinned)
        self.block(warmup)

    def block(self, steps):
        """(seconds per step, sweeps or CG products per force evaluation) of ``steps`` steps."""
        be = self.backend
        be.synchronize()
        sweeps0 = be.sweeps
        t0 = time.perf_counter()
        for _ in range(steps):
            be.begin_step()
            be.finish_step()
        be.synchronize()
        seconds = time.perf_counter() - t0
        return seconds / max(steps, 1), (be.sweeps - sweeps0) / max(2 * steps, 1)


def time_steps(config, steps, repeats, warmup=3, initial=None):
    """Median seconds per step of ``repeats`` blocks of ``steps`` steps after ``warmup``.

    Returns (median [s], per-block seconds per step [s], the timer's backend).
    """
    timer = StepTimer(config, initial, warmup)
    per_step = [timer.block(steps)[0] for _ in range(repeats)]
    return statistics.median(per_step), per_step, timer.backend


def time_evaluations(config, positions, pinned, repeats):
    """Median seconds of one force evaluation (geometry, moments, forces) at fixed
    positions (N, 3) [m] over ``repeats`` evaluations after a first untimed one, and the backend."""
    from .runs.evaluation import evaluation_backend

    _, be = evaluation_backend(config, positions, pinned)
    times = []
    for _ in range(repeats):
        be.synchronize()
        t0 = time.perf_counter()
        be.begin_step()
        be.synchronize()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), be


def machine_name(backend):
    if backend == "cuda":
        from .backends.cuda import device_name

        return device_name()
    import numba

    from .backends.cpu.backend import cpu_name

    return f"{cpu_name()} ({numba.get_num_threads()} threads, {platform.machine()})"


def peak_rss_mb():
    """The process's peak resident memory so far [MB] (Linux ru_maxrss is in kB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def time_sample(p, be):
    """Seconds of one measurement sample of backend ``be`` (run ``p``) after its ``begin_step()``:
    (with the contact pairs copied out and the chains found on the host, all on the device,
    whether both gave the same c and number of chains)."""
    from .measure.metrics import metrics, sample
    from .model.units import Scales

    be.begin_step()
    t0 = time.perf_counter()
    s = Scales(p)
    pos, pinned = be.state()
    host = metrics(p, be.forces() * s.force, pos * s.length, pinned, be.contact_pairs())
    t1 = time.perf_counter()
    dev = sample(p, be)
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, (host["c"], host["n_chains"]) == (dev["c"], dev["n_chains"])
