"""Cost and error of the multirate far field, judged as the accuracy study judges.

    python bench/multirate_accuracy.py [--out results/accuracy/multirate]

Runs the accuracy study's long N = 1380 cases (config/accuracy.yaml: 0 and
500 1/s over 0.192 ms, samples every 1.6 us) with the quick study's settings
(variant ``x8_warm1``: dt = 4e-7 s, one warm sweep) and with far_every 2, 4
and 8 at r_split 3a and 4a on top of them (the ``x8_warm1_f*_r*`` variants
of config/accuracy.yaml), and compares each with the study's reference:

* steady errors (mean over the last quarter of the span, (X - X_ref) / |X_ref|)
  and time-series errors (rms of X(t) - X_ref(t) over mean |X_ref|) of c/c0,
  L/L0 and the stress, against the reference series stored in the committed
  ``results/accuracy/accuracy.nc`` (the same formulas as the study's table:
  :func:`simcore.measure.analysis.steady` and :func:`simcore.measure.analysis.series_error`);
* the trajectory error, mean |r - r_ref| / a at 1.92e-5 s, against a rerun of
  the reference over that short window (the committed dataset keeps errors,
  not the reference's positions);
* as a check of both, the rerun x8_warm1 against its committed series and
  trajectory error (equal to rounding when nothing else changed);
* the cost: the runs' seconds per step, taken side by side (blocks of steps
  in turns, :class:`simcore.bench.StepTimer`) at N = 1380 and 10480.

Writes ``OUT.csv`` and ``OUT.md``; run it from the repository root (it reads
config/accuracy.yaml and results/accuracy/accuracy.nc).
"""

import argparse
import os
import statistics
import sys

import numpy as np
import xarray as xr
import yaml

import simcore
from simcore.measure.analysis import series_error, steady
from simcore.bench import StepTimer, bench_config, machine_name
from simcore.model.geometry import minimum_image


BASE = "x8_warm1"
CASES = ("n1380_g0", "n1380_g500")
METRICS = ("c_over_c0", "L_over_L0", "stress")


def run_config(acc, case, variant, span):
    v, c = acc["variants"][variant], acc["cases"][case]
    cfg = {**acc["paper"], **v["set"], "N": c["N"], "shear_rate": c["shear_rate"], "t_end": span}
    steps = int(round(acc["sample_every"] / cfg["dt"]))
    cfg.update(metrics_every=steps, snapshot_every=steps)
    return cfg


def frame_at(ds, t):
    k = int(np.argmin(np.abs(ds["frame_time"].values - t)))
    assert abs(ds["frame_time"].values[k] - t) < 1e-12, (t, ds["frame_time"].values)
    return ds["position"].values[k]


def trajectory_error(ds, ref_pos, t, p):
    d = minimum_image(frame_at(ds, t) - ref_pos, p.h)
    return float(np.mean(np.linalg.norm(d, axis=1)) / p.a)


def timings(variants, acc, N, rounds, steps):
    timers = {v: StepTimer(bench_config(N, "cpu", None, **{k: x for k, x in acc["variants"][v]["set"].items()}))
              for v in variants}
    t = {v: [] for v in variants}
    for r in range(rounds):
        for v, timer in timers.items():
            t[v].append(timer.block(steps)[0])
        print(f"timing N={N} round {r + 1}/{rounds}", file=sys.stderr, flush=True)
    return {v: statistics.median(x) for v, x in t.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/accuracy/multirate")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--reference-cache", default=None,
                    help="an .npz file keeping the reference's positions at the trajectory time "
                         "(read when it exists, else written): reruns skip the reference runs")
    args = ap.parse_args(argv)
    acc = yaml.safe_load(open("config/accuracy.yaml"))["accuracy"]
    committed = xr.open_dataset("results/accuracy/accuracy.nc")
    variants = [BASE] + [v for v in acc["variants"] if v.startswith(BASE + "_f")]
    t_traj, frac, long = acc["trajectory_time"], acc["steady_fraction"], acc["spans"]["long"]
    rows = []
    cache = dict(np.load(args.reference_cache, allow_pickle=False)) if args.reference_cache and os.path.exists(args.reference_cache) else {}
    for case in CASES:
        if case not in cache:
            ref = simcore.run(run_config(acc, case, acc["reference_variant"], acc["spans"]["short"]), progress=False)
            cache[case] = frame_at(ref, t_traj)
            if args.reference_cache:
                np.savez(args.reference_cache, **cache)
        p = simcore.make_params(run_config(acc, case, BASE, long))
        ref_pos = cache[case]
        cref = committed.sel(case=case, variant=acc["reference_variant"])
        t = committed["time"].values
        for v in variants:
            print(f"{case} {v}", file=sys.stderr, flush=True)
            ds = simcore.run(run_config(acc, case, v, long), progress=False)
            idx = np.rint(ds["time"].values / acc["sample_every"]).astype(int)
            row = {"case": case, "variant": v, **{k: acc["variants"][v]["set"].get(k, 1 if k == "far_every" else "")
                                                   for k in ("far_every", "r_split")},
                   "traj_err": trajectory_error(ds, ref_pos, t_traj, p)}
            for m in METRICS:
                if m == "stress" and acc["cases"][case]["shear_rate"] == 0:
                    continue
                x = np.full(t.shape, np.nan)
                x[idx] = ds[m].values
                xr_ = cref[m].values
                mine, ref = steady(t, x, frac, end=long)[0], steady(t, xr_, frac, end=long)[0]
                row[f"err_{m}"] = (mine - ref) / abs(ref)
                row[f"ts_{m}"] = series_error(t, x, xr_)
                if v == BASE:
                    c_base = committed.sel(case=case, variant=BASE)[m].values
                    ok = np.isfinite(c_base) & np.isfinite(x)
                    row[f"check_{m}"] = float(np.max(np.abs(x[ok] - c_base[ok])) / np.max(np.abs(c_base[ok])))
            if v == BASE:
                tc = committed.sel(case=case, variant=BASE)["trajectory_error"].values
                row["check_traj"] = float(tc[int(round(t_traj / acc["sample_every"]))])
            rows.append(row)
    cost = {N: timings(variants, acc, N, args.rounds, 24) for N in (1380, 10480)}
    for row in rows:
        for N in cost:
            row[f"s_per_step_N{N}"] = cost[N][row["variant"]]
            row[f"speedup_N{N}"] = cost[N][BASE] / cost[N][row["variant"]]
    write(rows, args.out, machine_name("cpu"), acc)
    return 0


def write(rows, out, machine, acc):
    import csv

    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out + ".csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)
    pct = lambda x: "-" if x is None or x != x else f"{100 * x:+.2f}%"  # noqa: E731
    lines = [
        "# The multirate far field in the accuracy study",
        "",
        f"`python bench/multirate_accuracy.py` on {machine}. Cases: the accuracy study's long N = 1380 runs "
        f"(0.192 ms, config/accuracy.yaml). Every variant is `{BASE}` (the quick study's settings: dt = 4e-7 s, "
        "one warm-started sweep) with the far field held for far_every steps beyond r_split. Errors against the "
        "study's reference (float64, dt = 1.25e-8 s, CG to 1e-10): steady = mean over the last quarter; "
        "series = rms of X(t) - X_ref(t) over mean |X_ref|; traj = mean |r - r_ref| / a at 1.92e-5 s. "
        "Cost: median seconds per step of alternating 24-step blocks from the random initial state "
        "(speed-up against x8_warm1 at the same N).",
        "",
        "| variant | far_every | r_split [a] | traj g0 [a] | traj g500 [a] | c g0 | L g0 | c g500 | L g500 | stress g500 "
        "| worst steady | worst series | s/step N=1380 | s/step N=10480 | speed-up 1380 | speed-up 10480 |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    by = {(r["case"], r["variant"]): r for r in rows}
    for v in dict.fromkeys(r["variant"] for r in rows):
        g0, g5 = by[("n1380_g0", v)], by[("n1380_g500", v)]
        steady_errs = [abs(r[k]) for r in (g0, g5) for k in r if k.startswith("err_")]
        series = [abs(r[k]) for r in (g0, g5) for k in r if k.startswith("ts_")]
        lines.append(
            f"| {v} | {g0['far_every']} | {g0['r_split'] or '-'} | {g0['traj_err']:.3g} | {g5['traj_err']:.3g} "
            f"| {pct(g0['err_c_over_c0'])} | {pct(g0['err_L_over_L0'])} | {pct(g5['err_c_over_c0'])} "
            f"| {pct(g5['err_L_over_L0'])} | {pct(g5['err_stress'])} | {100 * max(steady_errs):.2f}% "
            f"| {100 * max(series):.2f}% | {g0['s_per_step_N1380']:.4g} | {g0['s_per_step_N10480']:.4g} "
            f"| {g0['speedup_N1380']:.2f} | {g0['speedup_N10480']:.2f} |")
    checks = [f"{r['case']}: series {max(r[k] for k in r if k.startswith('check_') and k != 'check_traj'):.2g} "
              f"(relative), trajectory error {r['traj_err']:.6g} against the committed {r['check_traj']:.6g}"
              for r in rows if r["variant"] == BASE]
    lines += ["", f"Check: the rerun {BASE} against its committed series in accuracy.nc: " + "; ".join(checks) + "."]
    with open(out + ".md", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
