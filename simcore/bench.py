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

import csv
import os
import platform
import statistics
import sys
import time

import numpy as np

PAPER_GTX480 = {1380: 0.011, 10480: 0.025, 103100: 0.179, 1000000: 1.69}
DEFAULT_N = (1380, 10480)


def bench_config(N, backend="cpu", precision=None, **extra):
    cfg = {"N": N, "shear_rate": 500.0, "backend": backend, "metrics_every": 10**9}
    if precision:
        cfg["precision"] = precision
    cfg.update(extra)
    return cfg


def time_backend(p, steps, repeats, warmup=3, backend_name="cpu", sync=None, pos=None):
    """Median seconds per step of ``repeats`` blocks of ``steps`` steps, and the backend.

    Starts from ``pos`` (N, 3) [a], nothing pinned, or from the random
    initial state of ``p`` when None. Returns (median, per-block seconds per
    step, the backend).
    """
    from .initial import random_state
    from .runner import make_backend
    from .units import make_consts

    dtype = np.float32 if p.resolved_precision(backend_name) == "float32" else np.float64
    if pos is None:
        pos = random_state(p, make_consts(p, np.float64))
    be = make_backend(backend_name, p, dtype, pos, np.zeros(p.N, np.int8))
    sync = sync or (lambda: None)
    for _ in range(warmup):
        be.begin_step()
        be.finish_step()
    sync()
    per_step = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            be.begin_step()
            be.finish_step()
        sync()
        per_step.append((time.perf_counter() - t0) / steps)
    return statistics.median(per_step), per_step, be


def machine_name(backend):
    if backend == "cuda":
        from .cuda import device_name

        return device_name()
    from .cpu.backend import _cpu_name

    import numba

    return f"{_cpu_name()} ({numba.get_num_threads()} threads, {platform.machine()})"


def main(args) -> int:
    from .params import make_params
    from .runner import select_backend

    Ns = args.N or list(DEFAULT_N)
    rows = []
    name = None
    for N in Ns:
        p = make_params(bench_config(N, args.backend, args.precision))
        backend_name, reason = select_backend(p)
        if backend_name != args.backend:
            print(f"bench: backend {args.backend} unavailable: {reason}", file=sys.stderr)
            return 2
        name = name or machine_name(backend_name)
        steps = args.steps or max(3, min(200, int(2e6 / N)))
        med, all_, be = time_backend(p, steps, args.repeats, backend_name=backend_name)
        pairs = be.pair_count_within_cutoff()
        passes = 2 * ((p.dipole_iterations if p.dipole_model == "mutual" else 0) + 1)
        rows.append({
            "N": N, "h_mm": p.h * 1e3, "backend": backend_name,
            "precision": p.resolved_precision(backend_name),
            "seconds_per_step": med, "min": min(all_), "max": max(all_),
            "pairs_per_second": pairs * passes / med, "pairs_in_cutoff": pairs,
            "neighbour_list_rebuilds": be.nl.builds if hasattr(be, "nl") else "",
            "paper_gtx480_s": PAPER_GTX480.get(N, ""), "machine": name,
        })
        r = rows[-1]
        print(f"N={N:>8d}  {med * 1e3:9.2f} ms/step (median of {args.repeats}x{steps}; "
              f"{r['min'] * 1e3:.2f}-{r['max'] * 1e3:.2f})  {r['pairs_per_second']:.3g} pairs/s",
              file=sys.stderr, flush=True)
    print(f"machine: {name}")
    print(f"{'N':>8} {'h [mm]':>7} {'s/step':>10} {'pairs/s':>10} {'GTX480 s/step':>14} {'ratio':>7}")
    for r in rows:
        paper = r["paper_gtx480_s"]
        ratio = f"{paper / r['seconds_per_step']:.2f}" if paper else "-"
        print(f"{r['N']:>8} {r['h_mm']:>7.4f} {r['seconds_per_step']:>10.4g} {r['pairs_per_second']:>10.3g} "
              f"{paper if paper else '-':>14} {ratio:>7}")
    if args.out:
        write_csv(rows, args.out)
    return 0


def write_csv(rows, path):
    """Write a list of equal-keyed dicts as CSV, creating the folder."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
