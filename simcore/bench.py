"""``python -m simcore bench``: seconds per step at the paper's settings.

For each N: the paper's physics (mutual dipoles, 3 sweeps, R_c = 8a, k = 20,
dt = 5e-8 s, phi = 0.25) at a shear rate of 500 1/s, from the random initial
state. A few untimed steps compile and warm up; then ``repeats`` blocks of
``steps`` steps are timed and the median seconds per step is reported, with
the pair passes per second (unordered pairs inside R_c times the passes per
step: two Heun evaluations of ``dipole_iterations`` sweeps and one force
pass each) and the machine.
"""

from __future__ import annotations

import platform
import statistics
import sys
import time

import numpy as np

from .files import write_csv

PAPER_GTX480 = {1380: 0.011, 10480: 0.025, 103100: 0.179, 1000000: 1.69}
DEFAULT_N = (1380, 10480)


def bench_config(N, backend="cpu", precision=None, **extra):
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
        from .backends import create, select
        from .initial import random_state
        from .params import Params, make_params
        from .units import make_consts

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
    from .evaluation import evaluation_backend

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
        from .cuda import device_name

        return device_name()
    import numba

    from .cpu.backend import cpu_name

    return f"{cpu_name()} ({numba.get_num_threads()} threads, {platform.machine()})"


def peak_rss_mb():
    """The process's peak resident memory so far [MB] (Linux ru_maxrss is in kB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main(args) -> int:
    from .backends import select
    from .params import ConfigError, make_params, parse_assignment

    Ns = args.N or list(DEFAULT_N)
    rows = []
    name = None
    try:
        extra = dict(parse_assignment(item) for item in (getattr(args, "set", None) or []))
        for key in ("N", "backend", "precision"):
            if key in extra:
                raise ConfigError(key, "set it with the bench option --" + key.lower())
        make_params(bench_config(Ns[0], args.backend, args.precision, **extra))
    except ConfigError as e:
        print(f"bench: {e}", file=sys.stderr)
        return 2
    if extra:
        print("settings: " + ", ".join(f"{k}={v}" for k, v in extra.items()), file=sys.stderr)
    for N in Ns:
        p = make_params(bench_config(N, args.backend, args.precision, **extra))
        try:
            backend_name = select(p).name
        except ConfigError as e:
            print(f"bench: {e}", file=sys.stderr)
            return 2
        name = name or machine_name(backend_name)
        steps = args.steps or max(3, min(200, int(2e6 / N)))
        med, all_, be = time_steps(p, steps, args.repeats)
        pairs = be.pair_count_within_cutoff()
        passes = 2 * ((p.dipole_iterations if p.dipole_model == "mutual" else 0) + 1)
        rows.append({
            "N": N, "h_mm": p.h * 1e3, "backend": backend_name,
            "precision": p.resolved_precision(backend_name),
            "seconds_per_step": med, "min": min(all_), "max": max(all_),
            "pairs_per_second": pairs * passes / med, "pairs_in_cutoff": pairs,
            "neighbour_list_rebuilds": be.neighbour_list_rebuilds(),
            "paper_gtx480_s": PAPER_GTX480.get(N, ""), "machine": name,
            "peak_rss_mb": peak_rss_mb(), "settings": " ".join(f"{k}={v}" for k, v in extra.items()),
        })
        r = rows[-1]
        print(f"N={N:>8d}  {med * 1e3:9.2f} ms/step (median of {args.repeats}x{steps}; "
              f"{r['min'] * 1e3:.2f}-{r['max'] * 1e3:.2f})  {r['pairs_per_second']:.3g} pairs/s  "
              f"peak RSS {r['peak_rss_mb']:.0f} MB",
              file=sys.stderr, flush=True)
    print(f"machine: {name}")
    print(f"{'N':>8} {'h [mm]':>7} {'s/step':>10} {'pairs/s':>10} {'GTX480 s/step':>14} {'ratio':>7}")
    for r in rows:
        paper = r["paper_gtx480_s"]
        ratio = f"{paper / r['seconds_per_step']:.2f}" if paper else "-"
        print(f"{r['N']:>8} {r['h_mm']:>7.4f} {r['seconds_per_step']:>10.4g} {r['pairs_per_second']:>10.3g} "
              f"{paper if paper else '-':>14} {ratio:>7}")
    if args.out:
        write_csv(args.out, rows)
    return 0
