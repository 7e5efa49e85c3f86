"""accuracy.nc + timing.csv -> table.csv (one row per case and variant) and table.md.

Errors of a variant against the reference run of the same case:

* trajectory_error: mean |r - r_ref| / a at ``trajectory_time`` (accuracy.nc);
* steady values: the mean of a long run's samples in the last
  ``steady_fraction`` of its span; ``err_<metric>`` = (X - X_ref) / |X_ref|
  for c/c0, L/L0 and, where the shear rate is not zero, the stress;
* ``ts_<metric>``: rms over the sample times t > 0 of X(t) - X_ref(t), over
  the mean |X_ref(t)|: the time-series error;
* ``spread_<metric>``: the seed spread of the case, the standard deviation
  (ddof 1) of the steady values over the seed variants over their mean
  magnitude; ``chaos_<metric>``: |X_chaos - X_paper| / |X_paper|, the same
  settings from an initial state displaced by 1e-6 a;
* cutoff variants: ``cutref_err_<metric>`` against the cutoff reference;
* ``chaos_separation``: mean |r_chaos - r_paper| / a at ``trajectory_time``
  (the same for every row of a case).

Per variant, over the long runs at N = 1380 (the cases with statistics):
``worst_err`` (largest |err| over every metric and case), ``within_1pct``
and ``within_spread`` (every |err| <= 0.01, or <= the seed spread of its
metric and case), ``worst_ts`` and ``within_1pct_series`` (the same for the
time-series errors), and ``speedup`` = the paper's seconds_per_paper_step over
the variant's (same N): > 1 is cheaper than the paper at equal simulated time.
"""

import math
from types import SimpleNamespace

import numpy as np
import xarray as xr

from simcore.measure import analysis

from .common import read_csv, write_csv, write_text

METRICS = ("c_over_c0", "L_over_L0", "stress")
SHORT = {"c_over_c0": "c", "L_over_L0": "L", "stress": "stress"}


def metrics_of(case_shear):
    return METRICS if case_shear > 0 else METRICS[:2]


def read_timing(path):
    return {(r["case"], r["variant"]): r for r in read_csv(path)}


def settings(spec):
    """The study's settings the table and the figures read, as attributes: variants,
    cases, reference, cutoff_reference, seed_variants, chaos_variant, figure_variants,
    spans, paper_dt [s]."""
    cfg = spec.settings
    return SimpleNamespace(variants=cfg["variants"], cases=cfg["cases"], reference=cfg["reference_variant"],
                           cutoff_reference=cfg["cutoff_reference"], seed_variants=cfg["seed_variants"],
                           chaos_variant=cfg["chaos_variant"], figure_variants=cfg["figure_variants"],
                           spans=cfg["spans"], paper_dt=float(cfg["paper"]["dt"]))


def table(spec, collected_path, timing_path, out, log):
    """accuracy.nc + timing.csv -> ``out["csv"]`` and ``out["md"]`` (see the module);
    ``spec``: the study's (:func:`settings`)."""
    ds = xr.open_dataset(collected_path).load()
    timing = read_timing(timing_path)
    prm = settings(spec)
    fraction = ds.attrs["steady_fraction"]
    t = ds["time"].values
    t_traj = ds.attrs["trajectory_time"]
    jt = int(round(t_traj / ds.attrs["sample_every"]))
    ref, cutref, seeds, chaos = prm.reference, prm.cutoff_reference, list(prm.seed_variants), prm.chaos_variant
    # timing per (N, variant): a variant is timed once per N; seeds cost the paper's
    cost = {}
    for (case, variant), r in timing.items():
        cost[(int(r["N"]), variant)] = r
    rows = []
    for case in ds["case"].values.tolist():
        c = prm.cases[case]
        n, shear = int(c["N"]), float(c["shear_rate"])
        sub = ds.sel(case=case)
        ms = metrics_of(shear)

        def steady_of(variant):
            span = float(sub["span"].sel(variant=variant))
            return {m: analysis.steady(t, sub[m].sel(variant=variant).values, fraction, end=span)[0] for m in ms}

        has_stats = c["span"] == "long"
        ref_steady = steady_of(ref) if has_stats else {}
        spread, chaos_d = {}, {}
        if has_stats:
            vals = {m: [steady_of(v)[m] for v in seeds if (sub["span"].sel(variant=v) == sub["span"].sel(variant=ref))]
                    for m in ms}
            for m in ms:
                v = np.array(vals[m])
                spread[m] = float(np.std(v, ddof=1) / abs(np.mean(v))) if len(v) > 1 else math.nan
            if np.isfinite(float(sub["span"].sel(variant=chaos))):
                sp, sc = steady_of("paper"), steady_of(chaos)
                chaos_d = {m: abs(sc[m] - sp[m]) / abs(sp[m]) for m in ms}
        paper_cost = float(cost[(n, "paper")]["seconds_per_paper_step"]) if (n, "paper") in cost else math.nan
        for variant in ds["variant"].values.tolist():
            span = float(sub["span"].sel(variant=variant))
            if not np.isfinite(span):
                continue
            v = prm.variants[variant]
            timed = cost.get((n, "paper" if v["group"] == "seed" else variant))
            failed = bool(sub["failed"].sel(variant=variant))
            row = {
                "case": case, "N": n, "shear_rate": shear, "variant": variant, "group": v["group"],
                "dt": float(sub["dt"].sel(variant=variant)), "span": span,
                "status": "unstable: " + str(sub["error"].sel(variant=variant).values) if failed else "ok",
                "seconds_per_step": float(timed["seconds_per_step"]) if timed else math.nan,
                "seconds_per_paper_step": float(timed["seconds_per_paper_step"]) if timed else math.nan,
                "products_per_evaluation": float(timed["products_per_evaluation"]) if timed else math.nan,
                "trajectory_error": float(sub["trajectory_error"].sel(variant=variant).values[jt]),
                "trajectory_error_cutref": float(sub["trajectory_error_cutref"].sel(variant=variant).values[jt]),
                "moment_error_final": float(sub["moment_error_final"].sel(variant=variant)),
                "machine": timed["machine"] if timed else "",
                "chaos_separation": float(sub["chaos_separation"].values[jt]),
            }
            if v["group"] == "seed":  # another initial state: a spread, not an error
                row["trajectory_error"] = row["trajectory_error_cutref"] = math.nan
            row["speedup"] = paper_cost / row["seconds_per_paper_step"]
            is_long = has_stats and abs(span - float(sub["span"].sel(variant=ref))) < 1e-12
            st = steady_of(variant) if is_long and not failed else {}
            cst = steady_of(cutref) if is_long and v["group"] == "cutoff" and not failed else {}
            for m in METRICS:
                k = SHORT[m]
                use = m in ms and bool(st)
                row[f"steady_{k}"] = st[m] if use else math.nan
                row[f"err_{k}"] = (st[m] - ref_steady[m]) / abs(ref_steady[m]) if use else math.nan
                row[f"ts_{k}"] = (analysis.series_error(t, sub[m].sel(variant=variant).values,
                                                        sub[m].sel(variant=ref).values) if use else math.nan)
                row[f"spread_{k}"] = spread.get(m, math.nan)
                row[f"chaos_{k}"] = chaos_d.get(m, math.nan)
                row[f"cutref_err_{k}"] = (st[m] - cst[m]) / abs(cst[m]) if use and cst else math.nan
            rows.append(row)
    # per-variant verdicts over the long runs at N = 1380
    for variant in {r["variant"] for r in rows}:
        mine = [r for r in rows if r["variant"] == variant]
        # the long cases this variant runs in (a variant of one convention is judged on its cases)
        stats_cases = [c for c, cc in prm.cases.items() if cc["span"] == "long"
                       and prm.variants[variant]["runs"].get(c) == "long"]
        judged = [r for r in mine if r["case"] in stats_cases and np.isfinite(r["err_c"])]
        errs = [(abs(r[f"err_{SHORT[m]}"]), r[f"spread_{SHORT[m]}"]) for r in judged
                for m in metrics_of(r["shear_rate"])]
        series = [r[f"ts_{SHORT[m]}"] for r in judged for m in metrics_of(r["shear_rate"])]
        complete = len(judged) == len(stats_cases) and not any(r["status"] != "ok" for r in mine)
        worst = max((e for e, _ in errs), default=math.nan)
        for r in mine:
            r["worst_err"] = worst
            r["worst_ts"] = max(series, default=math.nan)
            r["stats_cases"] = len(judged)
            r["within_1pct"] = bool(complete and all(e <= 0.01 for e, _ in errs))
            r["within_spread"] = bool(complete and all(e <= s for e, s in errs))
            r["within_1pct_series"] = bool(complete and all(e <= 0.01 for e in series))
    if rows:
        write_csv(out["csv"], rows)
    write_text(out["md"], render(rows, timing, prm, t_traj))
    log.info("%d rows", len(rows))


def _f(x, fmt=".3g"):
    return "-" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, fmt)


def _pct(x):
    return "-" if not np.isfinite(x) else f"{100 * x:+.2f}%"


def render(rows, timing, prm, t_traj):
    machine = next(iter(timing.values()))["machine"] if timing else "?"
    cases = list(dict.fromkeys(r["case"] for r in rows))
    long_cases = [c for c in cases if prm.cases[c]["span"] == "long"]
    lines = [
        "# Accuracy study: error against cost",
        "",
        f"Cost: seconds per step (median of the timed repeats) on {machine}, on a chained state, "
        f"and per paper time step of simulated time ({prm.paper_dt:g} s); speed-up = the paper's "
        "cost / the variant's at equal simulated time. Errors against the reference of each case "
        "(float64, dt = paper/4, CG to 1e-10). Trajectory error: mean |r - r_ref| / a at "
        f"t = {t_traj:g} s. Steady errors: (X - X_ref) / X_ref of the mean over the last quarter of "
        "the 0.192 ms window. Within the spread: every steady error at most the seed spread (1 sigma "
        "over 3 seeds) of its metric and case. Worst series: the largest time-series error (rms over "
        "the samples of X(t) - X_ref(t), over mean |X_ref|) of c/c0, L/L0, stress. Cutoff variants also "
        "compared with cut10.",
        "",
        "## Noise floor (paper's settings)",
        "",
        "Seed spread: 1 sigma of the steady value over the seeds, over their mean. Perturbed: the "
        "steady value of the paper's settings from the same initial state displaced by 1e-6 a (rms), "
        "against the unperturbed run; its trajectory separation is in the last column.",
        "",
        "| case | metric | seed spread (1 sigma) | perturbed by 1e-6 a: steady difference | perturbed: mean separation "
        f"at {t_traj:g} s [a] |",
        "| --- | --- | ---: | ---: | ---: |",
    ]
    for c in long_cases:
        r = next(r for r in rows if r["case"] == c and r["variant"] == prm.reference)
        for m in metrics_of(r["shear_rate"]):
            k = SHORT[m]
            lines.append(f"| {c} | {m} | {_f(100 * r[f'spread_{k}'], '.2f')}% | {_f(100 * r[f'chaos_{k}'], '.2g')}% "
                         f"| {_f(r['chaos_separation'])} |")
    head = ["variant", "group", "dt [s]", "s/step", "products/eval", "speed-up"]
    head += [f"traj err {c} [a]" for c in cases]
    for c in long_cases:
        shear = prm.cases[c]["shear_rate"]
        head += [f"{SHORT[m]} {c}" for m in metrics_of(shear)]
    head += ["worst", "within 1%", "within spread", "worst series", "series within 1%"]
    lines += ["", "## Variants (N = 1380 cost; steady errors of the long runs)", "",
              "| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for variant in dict.fromkeys(r["variant"] for r in rows):
        mine = {r["case"]: r for r in rows if r["variant"] == variant}
        first = mine.get(long_cases[0]) or next(iter(mine.values()))
        cells = [variant, first["group"], _f(first["dt"], "g"), _f(first["seconds_per_step"]),
                 _f(first["products_per_evaluation"], ".3g"), _f(first["speedup"], ".3g")]
        for c in cases:
            r = mine.get(c)
            cells.append("-" if r is None else ("unstable" if r["status"] != "ok" else _f(r["trajectory_error"])))
        for c in long_cases:
            for m in metrics_of(prm.cases[c]["shear_rate"]):
                r = mine.get(c)
                cells.append("-" if r is None else _pct(r[f"err_{SHORT[m]}"]))
        cells += [_pct(first["worst_err"]) if np.isfinite(first["worst_err"]) else "-",
                  "yes" if first["within_1pct"] else "no", "yes" if first["within_spread"] else "no",
                  _pct(first["worst_ts"]).lstrip("+") if np.isfinite(first["worst_ts"]) else "-",
                  "yes" if first["within_1pct_series"] else "no"]
        lines.append("| " + " | ".join(cells) + " |")
    cut = [r for r in rows if r["group"] == "cutoff" and np.isfinite(r["cutref_err_c"])]
    if cut:
        lines += ["", f"## Cutoff against {prm.cutoff_reference}", "",
                  "| variant | case | traj err vs cut10 [a] | c/c0 | L/L0 | stress |", "| --- | --- | ---: | ---: | ---: | ---: |"]
        for r in cut:
            lines.append(f"| {r['variant']} | {r['case']} | {_f(r['trajectory_error_cutref'])} | {_pct(r['cutref_err_c'])} "
                         f"| {_pct(r['cutref_err_L'])} | {_pct(r['cutref_err_stress'])} |")
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        lines += ["", "## Unstable runs", ""]
        lines += [f"- {r['variant']} ({r['case']}, dt = {r['dt']:g} s): {r['status']}" for r in bad]
    return "\n".join(lines) + "\n"
