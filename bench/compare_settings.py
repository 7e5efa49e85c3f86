"""Time several settings of the model side by side in one process, on this machine.

    python bench/compare_settings.py --N 10480 --rounds 5 --steps 24 \
        --base "dt=4e-7 moment_init=warm dipole_iterations=1" \
        --variant "far_every=4 r_split=4" --variant "far_every=8 r_split=3"

One run (the paper's physics at 500 1/s from the random initial state, plus
``--base``) per setting; the runs take turns, one block of ``--steps`` steps
each per round, so that a change in the machine's load falls on all alike.
Prints each block's ms/step, then per setting the median and its ratio to
the first setting (the base alone). Choose ``--steps`` as a multiple of every
far_every compared, so each block holds whole multirate cycles.
"""

import argparse
import statistics
import sys

from simcore.bench import StepTimer, bench_config, machine_name
from simcore.params import parse_assignment


def settings(text):
    return dict(parse_assignment(item) for item in text.split())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, default=10480)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=24)
    ap.add_argument("--precision", default=None, choices=("float32", "float64"))
    ap.add_argument("--base", default="", help="KEY=VALUE settings for every run")
    ap.add_argument("--variant", action="append", default=[], help="KEY=VALUE settings of one more run")
    args = ap.parse_args(argv)
    base = settings(args.base)
    labels = ["base"] + args.variant
    timers = [StepTimer(bench_config(args.N, "cpu", args.precision, **{**base, **settings(v)}))
              for v in [""] + args.variant]
    print(f"machine: {machine_name('cpu')}; N = {args.N}; base: {args.base or '(paper)'}")
    times = [[] for _ in timers]
    for r in range(args.rounds):
        for k, t in enumerate(timers):
            times[k].append(t.block(args.steps)[0])
            print(f"round {r + 1} {labels[k]:>28}: {times[k][-1] * 1e3:8.2f} ms/step", file=sys.stderr, flush=True)
    med0 = statistics.median(times[0])
    print(f"{'setting':>32} {'ms/step (median)':>17} {'range':>17} {'speed-up':>9}")
    for label, ts in zip(labels, times):
        med = statistics.median(ts)
        print(f"{label:>32} {med * 1e3:17.2f} {min(ts) * 1e3:8.2f}-{max(ts) * 1e3:<8.2f} {med0 / med:9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
