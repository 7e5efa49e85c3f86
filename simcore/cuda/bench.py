"""``python -m simcore bench --backend cuda``: the GPU script, in one call.

1. Check: the CUDA backend against the CPU backend (float64) on a small
   system at the paper's settings, step by step: forces and moments of the
   first Heun evaluation, positions after each step (error relative to the
   largest displacement), the contact pairs. Both precisions are checked;
   the script stops with status 1 when an error is outside ``TOLERANCE``.
2. Timing: seconds per step (median of ``repeats`` blocks of ``steps``
   steps after warm-up, synchronised) for N = 1380, 10480, 103100, 10^6 (or
   ``--N``), beside the paper's GTX 480 numbers with the speed-up; and the
   seconds of one measurement sample with the chains found on the host (the
   contact pairs copied out) and on the device.
3. The table, with the device's name, goes to
   ``results/bench/cuda_<device>.csv`` (or ``--out``).

Under numba's CUDA simulator it runs too (for the tests), at a tiny N:
``NUMBA_ENABLE_CUDASIM=1 python -m simcore bench --backend cuda --N 300 --steps 1 --repeats 1``.
"""

from __future__ import annotations

import os
import re
import sys

import numpy as np

from ..bench import PAPER_GTX480, bench_config, time_steps
from ..geometry import minimum_image
from ..files import write_csv

DEFAULT_N = (1380, 10480, 103100, 1000000)
CHECK_N = 1380
CHECK_STEPS = 5
# Largest relative errors accepted against the CPU in float64. On a GPU,
# fma contraction and a different summation order give differences of a few
# ulps that the dynamics carries over a few steps; in float32, the float32
# rounding of the pair terms (docs/cuda.md).
TOLERANCE = {"float64": 1e-10, "float32": 1e-4}


def _rel(a, b):
    """max |a - b| / max |b|."""
    scale = float(np.abs(b).max())
    return float(np.abs(np.asarray(a, np.float64) - b).max()) / (scale if scale > 0 else 1.0)


def _pair_set(pairs):
    """Contact pairs as a set of (min, max) tuples (the order of a list is not physics)."""
    pairs = np.sort(np.asarray(pairs, np.int64), axis=1)
    return set(map(tuple, pairs.tolist()))


def compare_with_cpu(p, precision, steps):
    """Largest relative errors of the CUDA backend in ``precision`` against the CPU in float64.

    Returns a dict: force, moment (first Heun evaluation, over all steps),
    position (max |x_cuda - x_cpu| / max |x_cpu - x_0| after each step),
    contacts (pairs in one list and not the other, summed over steps).
    """
    from ..backends import create
    from ..initial import random_state
    from ..units import make_consts

    x0 = random_state(p, make_consts(p, np.float64))
    pin = np.zeros(p.N, np.int8)
    h = p.h / p.a
    cpu = create("cpu", p, x0.copy(), pin.copy(), dtype=np.float64)
    gpu = create("cuda", p, x0.copy(), pin.copy(), dtype=precision)
    err = {"force": 0.0, "moment": 0.0, "position": 0.0, "contacts": 0}
    for _ in range(steps):
        cpu.begin_step()
        gpu.begin_step()
        err["force"] = max(err["force"], _rel(gpu.forces(), cpu.forces()))
        err["moment"] = max(err["moment"], _rel(gpu.moments(), cpu.moments()))
        a = _pair_set(cpu.contact_pairs())
        b = _pair_set(gpu.contact_pairs())
        err["contacts"] += len(a ^ b)
        cpu.finish_step()
        gpu.finish_step()
        xc = cpu.state()[0]
        disp = np.abs(minimum_image(xc - x0, h)).max()
        err["position"] = max(err["position"], float(np.abs(minimum_image(gpu.state()[0] - xc, h)).max() / disp))
    return err


def check(N, steps, precisions):
    """Run :func:`compare_with_cpu` for each precision; print; True when all are in tolerance."""
    from ..params import make_params

    p = make_params(bench_config(N, "cuda"))
    ok = True
    for prec in precisions:
        e = compare_with_cpu(p, prec, steps)
        tol = TOLERANCE[prec]
        worst = max(e["force"], e["moment"], e["position"])
        # a float32 contact at exactly the threshold may flip; float64 must agree
        good = worst <= tol and (e["contacts"] == 0 or prec == "float32" and e["contacts"] <= 2)
        ok &= good
        print(f"check N={N} {steps} steps {prec}: max rel. error force {e['force']:.2e}, "
              f"moment {e['moment']:.2e}, position {e['position']:.2e} (tolerance {tol:.0e}); "
              f"contact pairs differing {e['contacts']}  {'OK' if good else 'FAILED'}", flush=True)
    return ok


def time_sample(p, be):
    """Seconds for one measurement sample: (as the runner takes it now, with the contact
    pairs copied out and the chains found on the host; all on the device)."""
    import time

    from ..measure import metrics, sample
    from ..units import Scales

    be.begin_step()
    t0 = time.perf_counter()
    fx = be.forces()[:, 0] * Scales(p).force
    host = metrics(p, fx, be.state()[1], be.contact_pairs())
    t1 = time.perf_counter()
    dev = sample(p, be)
    t2 = time.perf_counter()
    if host["c"] != dev["c"] or host["n_chains"] != dev["n_chains"]:
        print(f"bench: host and device chains differ: {host} vs {dev}", file=sys.stderr)
    return t1 - t0, t2 - t1


def _slug(name):
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_") or "device"


def main(args) -> int:
    from ..params import make_params
    from . import available, device_name
    from .device import SIMULATOR

    ok, reason = available()
    if not ok:
        print(f"bench: backend cuda unavailable: {reason}", file=sys.stderr)
        return 2
    name = device_name()
    precision = args.precision or "float32"
    Ns = list(args.N) if args.N else list(DEFAULT_N)
    print(f"device: {name}", flush=True)

    check_n = min(Ns) if args.N else CHECK_N
    check_steps = 1 if SIMULATOR else CHECK_STEPS
    if not check(check_n, check_steps, ("float64", "float32")):
        print("bench: CUDA disagrees with the CPU beyond tolerance; no timings", file=sys.stderr)
        return 1

    rows = []
    for N in Ns:
        p = make_params(bench_config(N, "cuda", precision))
        steps = args.steps or (20 if N >= 100000 else 50)
        med, all_, be = time_steps(p, steps, args.repeats, warmup=1 if SIMULATOR else 3)
        pairs = be.pair_count_within_cutoff()
        host_s, device_s = time_sample(p, be)
        passes = 2 * ((p.dipole_iterations if p.dipole_model == "mutual" else 0) + 1)
        paper = PAPER_GTX480.get(N, "")
        rows.append({
            "N": N, "h_mm": p.h * 1e3, "backend": "cuda", "precision": precision,
            "seconds_per_step": med, "min": min(all_), "max": max(all_),
            "pairs_in_cutoff": pairs, "pairs_per_second": pairs * passes / med,
            "neighbour_list_rebuilds": be.neighbour_list_rebuilds(), "neighbour_capacity": be.nl.cap,
            "device_MB": be.device_bytes() / 1e6, "bytes_per_particle": be.device_bytes() / N,
            "sample_host_chains_s": host_s, "sample_device_chains_s": device_s,
            "paper_gtx480_s": paper, "speedup_vs_gtx480": paper / med if paper else "",
            "steps": steps, "repeats": args.repeats, "device": name,
        })
        print(f"N={N:>8d}  {med * 1e3:9.3f} ms/step (median of {args.repeats}x{steps}; "
              f"{min(all_) * 1e3:.3f}-{max(all_) * 1e3:.3f})  {be.device_bytes() / 1e6:.0f} MB; "
              f"sample {host_s * 1e3:.1f} ms with host chains, {device_s * 1e3:.1f} ms on the device", flush=True)
        del be

    print(f"\n{'N':>8} {'h [mm]':>7} {'s/step':>10} {'pairs/s':>10} {'GTX 480 s/step':>15} {'speed-up':>9}")
    for r in rows:
        paper = r["paper_gtx480_s"]
        up = f"{r['speedup_vs_gtx480']:.1f}x" if paper else "-"
        print(f"{r['N']:>8} {r['h_mm']:>7.4f} {r['seconds_per_step']:>10.4g} {r['pairs_per_second']:>10.3g} "
              f"{paper if paper else '-':>15} {up:>9}")
    out = args.out or os.path.join("results", "bench", f"cuda_{_slug(name)}.csv")
    write_csv(out, rows)
    print(f"wrote {out}")
    return 0
