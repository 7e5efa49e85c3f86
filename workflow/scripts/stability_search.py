"""The largest stable time step of one setting, by bisection on dt -> trials.csv.

A trial runs the setting for ``t_end`` [s] at time step dt [s] from the
random initial state. It is stable when simcore raises no SimulationError
(r < a, non-finite forces or positions, diverging sweeps), every sample and
every snapshot is finite, and the smallest pair distance (minimum image in x
and z) over the checked snapshots stays >= ``min_gap`` * 2a. Snapshots are
checked every step, or at most ``frames`` evenly spaced ones.

Search: from ``dt_start`` double while stable (or halve while unstable) to a
bracket [stable, unstable], then ``bisections`` geometric bisections. The
largest stable trial below the smallest unstable one is the result; this
assumes stability is monotone in dt, which the trials of the map support (no
stable trial above an unstable one is seen, or the table says so).
Columns: dt [s], stable, reason, min_gap (min r / 2a), fail_step, steps,
c_over_c0_end, L_over_L0_end, wall_seconds [s], and the setting's parameters.
"""

import csv
import math
import time

import numba
import numpy as np
from scipy.spatial import cKDTree

import simcore
from io_helpers import atomic_output, setup_log


def min_gap(positions, h, a):
    """min over frames of the smallest pair distance / 2a; positions (F, N, 3) [m]."""
    best = math.inf
    box = np.array([h, 4.0 * h, h])  # y is not periodic: a box 4h tall never wraps it
    for pos in positions:
        p = pos.copy()
        p[:, 0] = np.mod(p[:, 0], h)
        p[:, 2] = np.mod(p[:, 2], h)
        p[:, [0, 2]] = np.where(p[:, [0, 2]] >= h, 0.0, p[:, [0, 2]])
        p[:, 1] = np.clip(p[:, 1], 0.0, 4.0 * h * (1 - 1e-12))
        d, _ = cKDTree(p, boxsize=box).query(p, k=2)
        best = min(best, float(d[:, 1].min()))
    return best / (2.0 * a)


def trial(base, dt, search, log):
    prm = dict(base, dt=dt, t_end=search["t_end"])
    p = simcore.make_params(prm)
    every = max(1, p.n_steps // search["frames"])
    prm.update(snapshot_every=every, metrics_every=every)
    row = {"dt": dt, "steps": p.n_steps, "fail_step": "", "min_gap": math.nan,
           "c_over_c0_end": math.nan, "L_over_L0_end": math.nan}
    t0 = time.perf_counter()
    try:
        ds = simcore.run(prm, progress=False)
    except simcore.SimulationError as e:
        row.update(stable=False, reason=str(e), fail_step=e.step)
    else:
        finite = all(np.isfinite(ds[v].values).all() for v in ("position", "moment", "stress", "c_over_c0"))
        gap = min_gap(ds["position"].values, ds.attrs["h"], p.a) if finite else math.nan
        row.update(min_gap=gap, c_over_c0_end=float(ds["c_over_c0"][-1]), L_over_L0_end=float(ds["L_over_L0"][-1]))
        if not finite:
            row.update(stable=False, reason="non-finite value in the run")
        elif gap < search["min_gap"]:
            row.update(stable=False, reason=f"contact overlap: min r / 2a = {gap:.3f} < {search['min_gap']}")
        else:
            row.update(stable=True, reason="")
    row["wall_seconds"] = time.perf_counter() - t0
    log.info("dt = %.4g s: %s %s (min r/2a %.4f, %.1f s)", dt, "stable" if row["stable"] else "UNSTABLE",
             row["reason"], row["min_gap"], row["wall_seconds"])
    return row


def search_dt(base, search, log):
    rows = []

    def run(dt):
        rows.append(trial(base, dt, search, log))
        return rows[-1]["stable"]

    lo = hi = None
    dt = search["dt_start"]
    if run(dt):
        lo = dt
        while dt * 2 <= search["dt_max"]:
            dt *= 2
            if not run(dt):
                hi = dt
                break
            lo = dt
    else:
        hi = dt
        while dt / 2 >= search["dt_min"]:
            dt /= 2
            if run(dt):
                lo = dt
                break
            hi = dt
    if lo is not None and hi is not None:
        for _ in range(search["bisections"]):
            mid = math.sqrt(lo * hi)
            if run(mid):
                lo = mid
            else:
                hi = mid
    return rows


def main(snakemake):
    log = setup_log(snakemake)
    numba.set_num_threads(snakemake.threads)
    base = dict(snakemake.params.config)
    rows = search_dt(base, snakemake.params.search, log)
    setting = dict(snakemake.params.point)
    setting.update({k: base[k] for k in ("dipole_model", "dipole_iterations", "moment_init", "N") if k not in setting})
    with atomic_output(snakemake.output[0]) as tmp:
        with open(tmp, "w", newline="") as fh:
            fields = list(setting) + ["dt", "stable", "reason", "min_gap", "fail_step", "steps",
                                      "c_over_c0_end", "L_over_L0_end", "wall_seconds"]
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            for r in rows:
                w.writerow({**setting, **r})


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
