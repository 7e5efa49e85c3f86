"""float32 and the positions: how much of each step's motion survives rounding.

Not a test: a script whose output docs/cuda.md quotes. For N particles at
the paper's settings (shear rate 500 1/s) it runs the CPU backend in float64
(the reference) and in float32, where positions live in float32 as in the
paper, for a few steps from the same state, and prints

* the per-step error of the coordinate increments of the float32 run,
  |dx32 - dx64| / |dx64| (median and 90th percentile over all coordinates
  that moved in the float64 run), and the fraction of increments lost
  entirely (the float32 coordinate did not change);
* the trajectory error after the last step, per particle relative to its
  own displacement, median_i |x32_i - x64_i| / |x64_i - x0_i|.

With ``--cuda`` it adds the CUDA backend in float32 (float64 positions),
which must run under the simulator on a machine without a GPU:

    NUMBA_ENABLE_CUDASIM=1 python tests/simcore/cuda_float32_study.py --N 300 --steps 3 --cuda
    python tests/simcore/cuda_float32_study.py --N 1380 10480 103100 --steps 10
"""

import argparse
import sys

import numpy as np

from simcore.model.geometry import minimum_image as folded


def trajectory(make, steps, h):
    """Positions after each step (list of (N, 3) float64) of backend ``make()``."""
    be = make()
    out = [be.state()[0].copy()]
    for _ in range(steps):
        be.begin_step()
        be.finish_step()
        out.append(np.array(be.state()[0], np.float64))
    return out


def increment_errors(ref, run, h):
    """Per-step increment errors of ``run`` against ``ref`` (lists of positions)."""
    rel, lost, moved = [], 0, 0
    for n in range(len(ref) - 1):
        d64 = folded(ref[n + 1] - ref[n], h).ravel()
        d32 = folded(run[n + 1] - run[n], h).ravel()
        m = d64 != 0
        moved += int(m.sum())
        lost += int(((d32 == 0) & m).sum())
        rel.append(np.abs(d32[m] - d64[m]) / np.abs(d64[m]))
    rel = np.concatenate(rel)
    return np.median(rel), np.percentile(rel, 90), lost / max(moved, 1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, nargs="+", default=[1380, 10480])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--cuda", action="store_true", help="also the CUDA backend in float32")
    args = ap.parse_args(argv)

    from simcore.backends.cpu.backend import CPUBackend
    from simcore.model.initial import random_state
    from simcore.model.params import make_params
    from simcore.model.units import make_consts

    print(f"{'N':>7} {'h [a]':>6} {'run':>24} {'median':>9} {'p90':>9} {'lost':>7} {'traj.':>9}")
    for N in args.N:
        p = make_params({"N": N, "shear_rate": 500.0})
        h = p.h / p.a
        x0 = random_state(p, make_consts(p, np.float64))
        pin = np.zeros(N, np.int8)
        ref = trajectory(lambda: CPUBackend(p, np.float64, x0.copy(), pin.copy()), args.steps, h)
        runs = {"cpu float32 (f32 positions)": lambda: CPUBackend(p, np.float32, x0.copy(), pin.copy())}
        if args.cuda:
            from simcore.backends.cuda.backend import CUDABackend

            runs["cuda float32 (f64 positions)"] = lambda: CUDABackend(p, np.float32, x0.copy(), pin.copy())
        for name, make in runs.items():
            run = trajectory(make, args.steps, h)
            med, p90, lost = increment_errors(ref, run, h)
            err = np.linalg.norm(folded(run[-1] - ref[-1], h), axis=1)
            disp = np.linalg.norm(folded(ref[-1] - ref[0], h), axis=1)
            traj = np.median(err[disp > 0] / disp[disp > 0])
            print(f"{N:>7} {h:>6.1f} {name:>24} {med:>9.2e} {p90:>9.2e} {lost:>7.2%} {traj:>9.2e}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
