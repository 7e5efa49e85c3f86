"""Time each pair pass of the CPU backend on one state, for side-by-side comparisons of versions.

    PYTHONPATH=<tree> python bench/kernel_times.py --N 10480 --repeats 15 [--precision float64 float32]
    python bench/kernel_times.py --compare OLD_TREE NEW_TREE --rounds 5 -- --N 10480 --repeats 15

One state of the paper's system (random initial positions, the first step's
half Verlet list in cell order, the moments of three cold sweeps), then each
pass of :mod:`simcore.backends.cpu.kernels` through its Python entry point
(``pair_geometry`` in its three fuse modes, ``dipole_sweep``, ``pair_forces``,
``far_part`` at r_split = 4a), each called ``--repeats`` times in a row after
a first (compiling) call: the median and the fastest call (wall clock) and
the median process CPU time, in ms. On a shared machine the CPU time of a
one-thread run (``NUMBA_NUM_THREADS=1``) is the steadier measure; with two
threads it also counts the time a thread spins at the end of a pass. The entry
points are the same in every version since 528b80e, so the script runs
against any tree on ``PYTHONPATH``.

``--compare`` runs the script from both trees in turn, ``--rounds`` times
(separate processes, alternating, so that a change in the machine's load
falls on both alike), and prints per pass the median over rounds of each
tree's medians and the ratio OLD / NEW.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def measure(N, repeats, precision):
    import numpy as np

    from simcore.backends.cpu import kernels
    from simcore.backends.cpu.backend import CPUBackend
    from simcore.model.initial import random_state
    from simcore.model.params import make_params
    from simcore.model.units import make_consts

    p = make_params({"N": N, "shear_rate": 500.0, "precision": precision})
    dt = np.dtype(precision)
    be = CPUBackend(p, dt, random_state(p, make_consts(p, np.float64)), np.zeros(N, np.int8))
    be.begin_step()  # list, geometry, moments of the paper's 3 cold sweeps
    nl, c, c64 = be.nl, be.c, be.c64
    win = (nl.lo, nl.hi, nl.offset)
    m = be._m.copy()
    out = np.empty_like(m)
    force = np.empty_like(m)
    fbufs = np.zeros_like(be.bufs)
    h_far, f_far = np.empty_like(m), np.empty_like(m)
    zeros = be.zeros
    passes = {
        "geometry": lambda: kernels.pair_geometry(be.pos, nl.start, nl.index, c, c64, be.geom, be.bufs, win, zeros),
        "geometry+cold": lambda: kernels.pair_geometry(be.pos, nl.start, nl.index, c, c64, be.geom, be.bufs, win,
                                                       zeros, out),
        "geometry+warm": lambda: kernels.pair_geometry(be.pos, nl.start, nl.index, c, c64, be.geom, be.bufs, win,
                                                       zeros, out, m),
        "sweep": lambda: kernels.dipole_sweep(nl.start, nl.index, be.geom, m, out, c, be.bufs, win, zeros),
        "forces": lambda: kernels.pair_forces(nl.start, nl.index, be.geom, m, c, be.bufs, win, force, be.rep_inv_r,
                                              zeros),
        "far": lambda: kernels.far_part(nl.start, nl.index, be.geom, m, c, be.bufs, fbufs, win, be.rep_inv_r,
                                        0.25, h_far, f_far),
    }
    res = {}
    for name, fn in passes.items():
        fn()
        ts, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            ts.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        res[name] = {"median_ms": statistics.median(ts) * 1e3, "best_ms": min(ts) * 1e3,
                     "cpu_ms": statistics.median(cpu) * 1e3}
    return {"entries": int(nl.start[-1]), "results": res}


def compare(old, new, rounds, rest):
    here = os.path.abspath(__file__)
    runs = {"old": [], "new": []}
    for r in range(rounds):
        for tag, tree in (("old", old), ("new", new)):
            env = dict(os.environ, PYTHONPATH=tree)
            out = subprocess.run([sys.executable, here, "--json", *rest], env=env, capture_output=True, text=True,
                                 check=True, cwd=tree).stdout
            runs[tag].append(json.loads(out.strip().splitlines()[-1]))
            print(f"round {r + 1} {tag} done", file=sys.stderr, flush=True)
    with open("/proc/loadavg") as fh:
        load = fh.read().split()[:3]
    print(f"old = {old}, new = {new}; {rounds} alternating rounds; load average now {' '.join(load)}")
    print(f"{'precision':>9} {'pass':>14} {'old ms':>8} {'new ms':>8} {'ratio':>6} {'range':>11}"
          f" {'old CPU ms':>10} {'new CPU ms':>10} {'CPU ratio':>9} {'range':>11}")
    for prec in runs["old"][0]:
        for name in runs["old"][0][prec]["results"]:
            row = f"{prec:>9} {name:>14}"
            for key in ("median_ms", "cpu_ms"):
                o = [x[prec]["results"][name][key] for x in runs["old"]]
                n = [x[prec]["results"][name][key] for x in runs["new"]]
                ratios = [a / b for a, b in zip(o, n)]
                row += (f" {statistics.median(o):8.2f} {statistics.median(n):8.2f} "
                        f"{statistics.median(o) / statistics.median(n):6.2f} {min(ratios):5.2f}-{max(ratios):<5.2f}")
            print(row)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--compare":
        ap = argparse.ArgumentParser()
        ap.add_argument("--compare", nargs=2, metavar=("OLD_TREE", "NEW_TREE"))
        ap.add_argument("--rounds", type=int, default=5)
        split = argv.index("--") if "--" in argv else len(argv)
        args = ap.parse_args(argv[:split])
        compare(os.path.abspath(args.compare[0]), os.path.abspath(args.compare[1]), args.rounds, argv[split + 1:])
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=10480)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--precision", nargs="+", default=["float64", "float32"])
    ap.add_argument("--json", action="store_true", help="one JSON line (for --compare)")
    args = ap.parse_args(argv)
    res = {prec: measure(args.N, args.repeats, prec) for prec in args.precision}
    if args.json:
        print(json.dumps(res))
        return 0
    import numba

    print(f"N = {args.N}, {numba.get_num_threads()} threads")
    for prec, r in res.items():
        for name, t in r["results"].items():
            print(f"{prec:>8} {name:>14} {t['median_ms']:8.2f} ms (best {t['best_ms']:.2f}, CPU {t['cpu_ms']:.2f}), "
                  f"{r['entries'] / t['median_ms'] / 1e3:6.1f} M entries/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
