"""Trials of every setting -> trials.csv, table.csv, table.md and the stability map figure.

Per setting: ``dt_stable`` [s], the largest stable trial below the smallest
unstable one; ``dt_unstable`` [s], that smallest unstable trial (the limit
lies between them); ``dt_stable_over_paper`` = dt_stable / 5e-8 s; the
smallest pair distance of the dt_stable trial (min r / 2a) and why the
dt_unstable trial failed. ``monotone`` is false when some stable trial lies
above an unstable one.
"""

import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from io_helpers import atomic_output, setup_log, write_text  # noqa: E402


def read(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        r["dt"] = float(r["dt"])
        r["stable"] = r["stable"] == "True"
    return rows


def summarise(rows, keys, paper_dt):
    stable = [r for r in rows if r["stable"]]
    unstable = [r for r in rows if not r["stable"]]
    hi = min(unstable, key=lambda r: r["dt"]) if unstable else None
    below = [r for r in stable if hi is None or r["dt"] < hi["dt"]]
    lo = max(below, key=lambda r: r["dt"]) if below else None
    out = {k: rows[0][k] for k in keys}
    out.update(
        dt_stable=lo["dt"] if lo else math.nan,
        dt_unstable=hi["dt"] if hi else math.nan,
        dt_stable_over_paper=(lo["dt"] / paper_dt) if lo else math.nan,
        min_gap_at_dt_stable=float(lo["min_gap"]) if lo else math.nan,
        c_over_c0_end_at_dt_stable=float(lo["c_over_c0_end"]) if lo else math.nan,
        failure_at_dt_unstable=hi["reason"] if hi else "none up to dt_max",
        trials=len(rows),
        monotone=not any(s["dt"] > hi["dt"] for s in stable) if hi else True,
    )
    return out


def render(table, keys, search):
    lines = [
        "# Stability map: the largest stable time step",
        "",
        f"N = {table[0].get('N', 1380)}, the paper's physics otherwise; each trial runs "
        f"{search['t_end']:g} s from the random initial state (seed 0). Stable: no SimulationError "
        f"(r < a, non-finite value, diverging sweeps), all values finite, min r_ij / 2a >= "
        f"{search['min_gap']} in every checked snapshot. Bisection: the limit lies in "
        "[dt_stable, dt_unstable]. Dipoles: fixed = the fixed model; mutual3 = the paper's 3 Jacobi sweeps "
        "from the cold start; warm2 = 2 Jacobi sweeps from the previous evaluation's moments.",
        "",
        "| " + " | ".join(keys) + " | dt_stable [s] | dt_unstable [s] | dt_stable / 5e-8 s | min r/2a at dt_stable "
        "| c/c0 at t_end | why dt_unstable failed |",
        "| " + " | ".join("---" for _ in keys) + " | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in table:
        lines.append("| " + " | ".join(str(r[k]) for k in keys)
                     + f" | {r['dt_stable']:.3g} | {r['dt_unstable']:.3g} | {r['dt_stable_over_paper']:.1f} "
                     f"| {r['min_gap_at_dt_stable']:.3f} | {r['c_over_c0_end_at_dt_stable']:.3f} "
                     f"| {r['failure_at_dt_unstable'][:140]} |")
    ok = [r["dt_stable"] for r in table if np.isfinite(r["dt_stable"])]
    if ok:
        worst = min(table, key=lambda r: r["dt_stable"])
        lines += ["", f"Smallest dt_stable over the map: {min(ok):.3g} s ({min(ok) / 5e-8:.1f} x the paper's 5e-8 s), "
                  f"at " + ", ".join(f"{k} = {worst[k]}" for k in keys) + "."]
    if not all(r["monotone"] for r in table):
        lines += ["", "Not monotone (a stable trial above an unstable one): "
                  + ", ".join("/".join(str(r[k]) for k in keys) for r in table if not r["monotone"])]
    return "\n".join(lines) + "\n"


def figure(table, keys, out, paper_dt, search):
    rows_keys = keys[:2]  # precision and dipoles: rows; k_rep and shear rate: columns
    col_keys = [k for k in keys if k not in rows_keys]
    row_vals = list(dict.fromkeys(tuple(r[k] for k in rows_keys) for r in table))
    col_vals = list(dict.fromkeys(tuple(r[k] for k in col_keys) for r in table))
    grid = np.full((len(row_vals), len(col_vals)), np.nan)
    for r in table:
        grid[row_vals.index(tuple(r[k] for k in rows_keys)), col_vals.index(tuple(r[k] for k in col_keys))] = r["dt_stable"]
    fig, ax = plt.subplots(figsize=(1.5 * len(col_vals) + 2.5, 0.9 * len(row_vals) + 2))
    im = ax.imshow(grid, cmap="viridis", norm=LogNorm(vmin=np.nanmin(grid), vmax=np.nanmax(grid)), aspect="auto")
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.2g} s\n({grid[i, j] / paper_dt:.0f}x)", ha="center", va="center",
                        fontsize=7, color="w" if grid[i, j] < np.sqrt(np.nanmin(grid) * np.nanmax(grid)) else "k")
    ax.set_xticks(range(len(col_vals)))
    ax.set_xticklabels(["\n".join(f"{k}={v}" for k, v in zip(col_keys, c)) for c in col_vals], fontsize=7)
    ax.set_yticks(range(len(row_vals)))
    ax.set_yticklabels([", ".join(str(v) for v in r) for r in row_vals], fontsize=8)
    fig.colorbar(im, ax=ax, label="largest stable dt [s]")
    ax.set_title("largest stable time step (bisection), N = 1380", fontsize=10)
    for key in ("png", "pdf"):
        with atomic_output(out[key]) as tmp:
            fig.savefig(tmp, dpi=150, bbox_inches="tight", format=key)
    plt.close(fig)
    write_text(out["caption"], f"""Stability map: the largest stable time step of each setting (rows:
precision and dipoles: fixed model, mutual3 = the paper's 3 cold Jacobi
sweeps, warm2 = 2 warm-started sweeps, the accuracy study's cheapest setting
within 1%; columns: k_rep and shear rate [1/s]), by bisection on dt (resolution
2^(1/{2 ** search['bisections']})) at N = 1380, the paper's physics otherwise,
runs of {search['t_end']:g} s from the random initial state (seed 0). Stable:
no SimulationError (no pair closer than one radius, no non-finite value, no
diverging sweeps), all values finite, and min r_ij / 2a >= {search['min_gap']}
in every checked snapshot. In brackets: the ratio to the paper's 5e-8 s.
Table: table.md; every trial: trials.csv.
""")


def main(snakemake):
    log = setup_log(snakemake)
    keys = list(snakemake.params.settings)
    all_rows, table = [], []
    for path in snakemake.input.trials:
        rows = read(path)
        all_rows += rows
        table.append(summarise(rows, keys + ["N"], snakemake.params.paper_dt))
        log.info("%s: dt_stable %.3g s", path, table[-1]["dt_stable"])
    for path, rows in ((snakemake.output.trials, all_rows), (snakemake.output.table, table)):
        with atomic_output(path) as tmp:
            with open(tmp, "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=list(rows[0]))
                w.writeheader()
                w.writerows(rows)
    write_text(snakemake.output.md, render(table, keys, snakemake.params.search))
    figure(table, keys, snakemake.output, snakemake.params.paper_dt, snakemake.params.search)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
