"""Cost per sample of the contact-graph topology (simcore.measure.topology) against networkx.

    python bench/topology_cost.py [results/quick/n10480/final_state.nc] [--repeats 5] [--steps 10]
    python bench/topology_cost.py --random 1000000 --repeats 3 --steps 2 --no-networkx \
        [--save-graph graph.npz]

On a snapshot (position, pinned; attributes h, a, contact), or with
``--random N`` on the random initial state of N particles at the paper's
defaults and 500 1/s after one time step (the plates pinned): the contact
pairs, then the core's topology (degrees, components, max flow), the same
max flow without the reduction of the graph to its carrying contacts
(``reachable_max_flow`` on every contact), and networkx's
maximum_flow_value on the same graph (unless ``--no-networkx``: it takes minutes at N = 10^6), each the
median of ``repeats`` timings after a warm-up call; all must give the same
number of load paths. ``--save-graph`` writes the contact pairs and the
pinning (npz: pairs, pinned), so that another version's ``load_paths`` can
be timed on the same graph. Then, in the same process and on the same state, the run's cost:
seconds per time step with the snapshot's own parameters (a CPU StepTimer,
blocks of ``steps`` steps), against one whole sample (simcore.measure.metrics.sample)
and its topology part (the contact pairs and pinning copied out of the
backend, then the topology). Prints seconds per sample and the ratios.
"""

import argparse
import statistics
import time

import numpy as np
import xarray as xr

from simcore.measure.metrics import contact_pairs
from simcore.measure.topology import reachable_max_flow, topology
from simcore.testing import networkx_load_paths


def median_time(fn, repeats):
    fn()  # warm-up (compile or cache load)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("state", nargs="?", default="results/quick/n10480/final_state.nc")
    ap.add_argument("--random", type=int, metavar="N", help="the random initial state of N particles instead")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=10, help="steps per timed block")
    ap.add_argument("--no-networkx", action="store_true", help="skip networkx's max flow")
    ap.add_argument("--save-graph", metavar="NPZ", help="write the contact pairs and the pinning here")
    args = ap.parse_args()
    timer = None
    if args.random:
        from simcore.bench import StepTimer

        timer = StepTimer({"N": args.random, "shear_rate": 500.0, "backend": "cpu"}, None, warmup=1)
        pos_a, pinned = timer.backend.state()
        pos, pinned = pos_a * timer.p.a, np.asarray(pinned, np.int8).copy()
        h, r = timer.p.h, timer.p.contact * timer.p.a
    else:
        with xr.open_dataset(args.state, engine="netcdf4") as ds:
            pos = ds["position"].values.astype(np.float64)
            pinned = ds["pinned"].values.astype(np.int8)
            h, r = float(ds.attrs["h"]), float(ds.attrs["contact"]) * float(ds.attrs["a"])
    n = len(pos)
    t_pairs, pairs = median_time(lambda: contact_pairs(pos, h, r), args.repeats)
    if args.save_graph:
        np.savez(args.save_graph, pairs=pairs, pinned=pinned)
    t_core, topo = median_time(lambda: topology(n, pairs, pinned), args.repeats)
    t_full, full = median_time(lambda: int(reachable_max_flow(n, pairs, pinned)), args.repeats)
    if full != topo[2]:
        raise SystemExit(f"load paths differ: core {topo[2]}, unreduced {full}")
    print(f"N = {n}, contacts {len(pairs)}, pinned top {(pinned > 0).sum()}, bottom {(pinned < 0).sum()}")
    print(f"n_branch_points {topo[0]}, largest chain {topo[1]}, n_load_paths {topo[2]}")
    print(f"contact pairs (k-d tree): {t_pairs:.4g} s")
    print(f"core topology (degrees, components, max flow): {t_core:.4g} s")
    print(f"the max flow alone without the reduction to carrying contacts: {t_full:.4g} s")
    if not args.no_networkx:
        t_nx, paths = median_time(lambda: networkx_load_paths(n, pairs, pinned), args.repeats)
        if paths != topo[2]:
            raise SystemExit(f"load paths differ: core {topo[2]}, networkx {paths}")
        print(f"networkx maximum_flow_value: {t_nx:.4g} s ({t_nx / t_core:.0f}x the core)")

    from simcore import SPEC
    from simcore.bench import StepTimer
    from simcore.measure.metrics import sample

    if timer is None:
        with xr.open_dataset(args.state, engine="netcdf4") as ds:
            config = {k: ds.attrs[k].item() if hasattr(ds.attrs[k], "item") else ds.attrs[k]
                      for k in SPEC if k in ds.attrs}
        config.update(backend="cpu", N=n)
        timer = StepTimer(config, (pos, pinned))
    be, p = timer.backend, timer.p
    steps, samples, topos = [], [], []
    for _ in range(args.repeats):  # alternate, so that the machine's load falls on each alike
        steps.append(timer.block(args.steps)[0])
        be.begin_step()
        t0 = time.perf_counter()
        sample(p, be)
        t1 = time.perf_counter()
        topology(n, be.contact_pairs(), be.state()[1])
        t2 = time.perf_counter()
        samples.append(t1 - t0)
        topos.append(t2 - t1)
        be.finish_step()
    t_step, t_sample, t_topo = (statistics.median(v) for v in (steps, samples, topos))
    every = int(p.metrics_every)
    print(f"time step ({p.dipole_model}, {p.dipole_iterations} sweep(s), dt = {p.dt:g} s): {t_step:.4g} s")
    print(f"one sample: {t_sample:.4g} s, of which the topology {t_topo:.4g} s "
          f"({t_topo / t_step:.2f} time steps)")
    print(f"with a sample every {every} steps the topology adds {100 * t_topo / (every * t_step):.1f} % "
          "to the run time")


if __name__ == "__main__":
    main()
