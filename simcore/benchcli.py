"""``simcore bench``: the table of seconds per step at the paper's settings, printed and written.

    python -m simcore bench [--backend cpu] [--N 1380 10480 ...] [--steps S] [--repeats R] [--set KEY=VALUE ...] [--out CSV]
    python -m simcore bench --backend cuda [--N ...] [--steps S] [--repeats R] [--precision P] [--out CSV]

For each N, the timers of :mod:`simcore.bench` on the paper's physics
(mutual dipoles, 3 sweeps, R_c = 8a, k = 20, dt = 5e-8 s, phi = 0.25, 500
1/s) from the random initial state: the median seconds per step of
``repeats`` blocks of ``steps`` steps after warm-up, the pair passes per
second (unordered pairs inside R_c times the passes per step: two Heun
evaluations of ``dipole_iterations`` sweeps and one force pass each), the
machine, and the paper's GTX 480 seconds per step.

With ``--backend cuda`` the CUDA backend is first checked against the CPU
backend in float64 on one state (:func:`simcore.testing.compare`, float64
and float32, the tolerances of :data:`simcore.testing.TOL`; exit status 1
outside them, and no timings); the rows add the device memory and the
seconds of one measurement sample with the chains found on the host and on
the device, and the table goes to ``--out`` or else to ``cuda_<device>.csv`` in
the working directory. Under numba's CUDA simulator it runs too, at a tiny N:
``NUMBA_ENABLE_CUDASIM=1 python -m simcore bench --backend cuda --N 250 --steps 1 --repeats 1``.
"""

from __future__ import annotations

import re
import sys

#: The paper's seconds per step on a GTX 480 (Table 1), by N.
PAPER_GTX480 = {1380: 0.011, 10480: 0.025, 103100: 0.179, 1000000: 1.69}
DEFAULT_N = {"cpu": (1380, 10480), "cuda": (1380, 10480, 103100, 1000000)}
CUDA_CHECK_N = 1380  # the state of the CUDA check, unless --N gives sizes


def _passes(p):
    return 2 * ((p.dipole_iterations if p.dipole_model == "mutual" else 0) + 1)


def main(args) -> int:
    """``simcore bench``: the CPU table, or the CUDA check and table; the exit status."""
    return main_cuda(args) if args.backend == "cuda" else main_cpu(args)


def main_cpu(args) -> int:
    from .backends.registry import select
    from .bench import bench_config, machine_name, peak_rss_mb, time_steps
    from .files.atomic import write_csv
    from .model.params import ConfigError, make_params, parse_assignment

    Ns = args.N or list(DEFAULT_N["cpu"])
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
        except ConfigError as e:  # the named backend is unavailable or cannot run these settings
            print(f"bench: {e}", file=sys.stderr)
            return 2
        name = name or machine_name(backend_name)
        steps = args.steps or max(3, min(200, int(2e6 / N)))
        med, all_, be = time_steps(p, steps, args.repeats)
        pairs = be.pair_count_within_cutoff()
        rows.append({
            "N": N, "h_mm": p.h * 1e3, "backend": backend_name,
            "precision": p.resolved_precision(backend_name),
            "seconds_per_step": med, "min": min(all_), "max": max(all_),
            "pairs_per_second": pairs * _passes(p) / med, "pairs_in_cutoff": pairs,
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
    _print_table(rows, ("GTX480 s/step", 14), ("ratio", 7), "{:.2f}")
    if args.out:
        write_csv(args.out, rows)
    return 0


def _print_table(rows, paper_col, ratio_col, ratio_fmt):
    """The closing table of a bench: N, h [mm], s/step, pairs/s, the paper's GTX 480 s/step and
    its ratio to ours. ``paper_col``, ``ratio_col``: (heading, width); ``ratio_fmt`` formats
    paper / ours ('-' where the paper gives no time)."""
    (paper_head, pw), (ratio_head, rw) = paper_col, ratio_col
    print(f"{'N':>8} {'h [mm]':>7} {'s/step':>10} {'pairs/s':>10} {paper_head:>{pw}} {ratio_head:>{rw}}")
    for r in rows:
        paper = r["paper_gtx480_s"]
        ratio = ratio_fmt.format(paper / r["seconds_per_step"]) if paper else "-"
        print(f"{r['N']:>8} {r['h_mm']:>7.4f} {r['seconds_per_step']:>10.4g} {r['pairs_per_second']:>10.3g} "
              f"{paper if paper else '-':>{pw}} {ratio:>{rw}}")


def check_cuda(N, precisions=("float64", "float32")):
    """CUDA against the CPU in float64 on :func:`simcore.testing.random_pinned` at N; print one
    line per precision; True when every case is in tolerance."""
    from .bench import bench_config
    from .model.params import make_params
    from .testing import compare, evaluate_and_step, failures, random_pinned

    p = make_params(bench_config(N, "cuda"))
    pos, pinned = random_pinned(p)
    ref = evaluate_and_step("cpu", p, "float64", pos, pinned)
    ok = True
    for precision in precisions:
        got = evaluate_and_step("cuda", p, precision, pos, pinned)
        cases = compare(ref, got, pos, pinned, p.h / p.a, precision)
        bad = failures(cases)
        ok &= not bad
        print(f"check N={N} {precision}: " + ", ".join(
            f"{q} {err:.2e}" if isinstance(err, float) else f"{q} {err}" for q, err, _, _ in cases)
              + f"  {'OK' if not bad else 'FAILED: ' + ', '.join(f'{q} above {tol:g}' for q, _, tol, _ in bad)}",
              flush=True)
    return ok


def _slug(name):
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_") or "device"


def main_cuda(args) -> int:
    from .bench import bench_config, time_sample, time_steps
    from .backends.cuda import available, device_name
    from .backends.cuda.device import SIMULATOR
    from .files.atomic import write_csv
    from .model.params import make_params

    ok, reason = available()
    if not ok:
        print(f"bench: backend cuda unavailable: {reason}", file=sys.stderr)
        return 2
    name = device_name()
    precision = args.precision or "float32"
    Ns = list(args.N) if args.N else list(DEFAULT_N["cuda"])
    print(f"device: {name}", flush=True)

    if not check_cuda(min(Ns) if args.N else CUDA_CHECK_N):
        print("bench: CUDA disagrees with the CPU beyond tolerance; no timings", file=sys.stderr)
        return 1

    rows = []
    for N in Ns:
        p = make_params(bench_config(N, "cuda", precision))
        steps = args.steps or (20 if N >= 100000 else 50)
        med, all_, be = time_steps(p, steps, args.repeats, warmup=1 if SIMULATOR else 3)
        pairs = be.pair_count_within_cutoff()
        host_s, device_s, same = time_sample(p, be)
        if not same:
            print("bench: host and device chains differ", file=sys.stderr)
        paper = PAPER_GTX480.get(N, "")
        rows.append({
            "N": N, "h_mm": p.h * 1e3, "backend": "cuda", "precision": precision,
            "seconds_per_step": med, "min": min(all_), "max": max(all_),
            "pairs_in_cutoff": pairs, "pairs_per_second": pairs * _passes(p) / med,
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

    print()
    _print_table(rows, ("GTX 480 s/step", 15), ("speed-up", 9), "{:.1f}x")
    out = args.out or f"cuda_{_slug(name)}.csv"
    write_csv(out, rows)
    print(f"wrote {out}")
    return 0
