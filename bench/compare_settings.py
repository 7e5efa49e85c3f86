"""Time several settings of the model side by side in one process, on this machine.

    python bench/compare_settings.py --N 10480 --rounds 5 --steps 24 \
        --base "dt=4e-7 moment_init=warm dipole_iterations=1" \
        --variant "far_every=4 r_split=4" --variant "far_every=8 r_split=3"

One run (the paper's physics at 500 1/s from the random initial state, plus
``--base``) per setting; the runs take turns, one block of ``--steps`` steps
each per round, so that a change in the machine's load falls on all alike.
Prints each block's ms/step, then per setting the median and its ratio to
the first setting (the base alone), and the wall time per simulated
millisecond with its ratio (settings with different dt compared at equal
simulated time). ``--initial RUN.nc`` starts every setting from the last
frame of a run (a chained state) instead of the random initial state. Choose ``--steps`` as a multiple of every
far_every compared, so each block holds whole multirate cycles.

Any config key can be set (``skin=0.3``, the Verlet skin [a], among them);
one setting of the CPU backend that is not a config key can be set the same
way: ``chunksize=1`` (numba's parallel chunk size,
set before each of the run's blocks: 0 splits the blocks of a pass evenly
between the threads in advance, 1 hands them out one at a time).
The column ``rebuilds`` counts the run's neighbour-list builds so far.
"""

import argparse
import statistics
import sys

from simcore.bench import StepTimer, bench_config, machine_name
from simcore.model.params import parse_assignment


BACKEND_KEYS = ("chunksize",)


def settings(text):
    return dict(parse_assignment(item) for item in text.split())


def split(cfg):
    """(config keys, backend settings) of one setting's assignments."""
    return ({k: v for k, v in cfg.items() if k not in BACKEND_KEYS},
            {k: v for k, v in cfg.items() if k in BACKEND_KEYS})


def make_timer(N, precision, cfg, initial=None):
    config, tune = split(cfg)
    precision = config.pop("precision", precision)  # a setting's own precision=... wins
    timer = StepTimer(bench_config(N, "cpu", precision, **config), initial)
    return timer, int(tune.get("chunksize", 0))


def final_frame(path):
    """(positions (N, 3) [m], pinned (N,)) of the last frame of a run file: a chained state."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        pos, pin = ds["position"], ds["pinned"]
        if "frame" in pos.dims:  # a run file; final_state.nc holds one frame
            pos, pin = pos.isel(frame=-1), pin.isel(frame=-1)
        return pos.values.copy(), pin.values.copy()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, default=10480)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=24)
    ap.add_argument("--precision", default=None, choices=("float32", "float64"))
    ap.add_argument("--base", default="", help="KEY=VALUE settings for every run")
    ap.add_argument("--variant", action="append", default=[], help="KEY=VALUE settings of one more run")
    ap.add_argument("--initial", default=None,
                    help="a run file whose last frame every setting starts from (N from it), e.g. a chained state")
    args = ap.parse_args(argv)
    base = settings(args.base)
    labels = ["base"] + args.variant
    initial = final_frame(args.initial) if args.initial else None
    if initial is not None:
        args.N = initial[0].shape[0]
    timers = [make_timer(args.N, args.precision, {**base, **settings(v)}, initial) for v in [""] + args.variant]
    import numba

    with open("/proc/loadavg") as fh:
        load = " ".join(fh.read().split()[:3])
    print(f"machine: {machine_name('cpu')}; N = {args.N}; base: {args.base or '(paper)'}; load average {load}")
    times = [[] for _ in timers]
    for r in range(args.rounds):
        for k, (t, chunk) in enumerate(timers):
            numba.set_parallel_chunksize(chunk)
            times[k].append(t.block(args.steps)[0])
            numba.set_parallel_chunksize(0)
            print(f"round {r + 1} {labels[k]:>28}: {times[k][-1] * 1e3:8.2f} ms/step", file=sys.stderr, flush=True)
    med0 = statistics.median(times[0])
    with open("/proc/loadavg") as fh:
        load = " ".join(fh.read().split()[:3])
    per_us0 = med0 / (timers[0][0].p.dt * 1e6)
    print(f"{'setting':>32} {'ms/step (median)':>17} {'range':>17} {'speed-up':>9} {'s per sim. ms':>13} "
          f"{'per sim. time':>13} {'rebuilds':>8}  (load average {load})")
    for label, ts, (t, _) in zip(labels, times, timers):
        med = statistics.median(ts)
        per_us = med / (t.p.dt * 1e6)  # wall seconds per simulated microsecond
        print(f"{label:>32} {med * 1e3:17.2f} {min(ts) * 1e3:8.2f}-{max(ts) * 1e3:<8.2f} {med0 / med:9.2f} "
              f"{per_us * 1e3:13.2f} {per_us0 / per_us:13.2f} {t.backend.neighbour_list_rebuilds():8d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
