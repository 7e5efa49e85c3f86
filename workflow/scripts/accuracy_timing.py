"""Seconds per step of every variant -> timing.csv.

Each variant is timed at each N it runs at, on one thread, starting from a
chained state: the final frame of the paper's run of the case that
``steps`` names for that N. After ``warmup`` untimed steps, ``repeats``
blocks of ``steps`` steps are timed; the blocks of all variants are
interleaved (variant 1 block 1, variant 2 block 1, ...), so that a change in
the load of a shared machine falls on every variant alike. Columns:
seconds_per_step (median) [s], min, max, products_per_evaluation (dipole
sweeps or CG products per force evaluation, mean over the timed steps),
dt [s], seconds_per_paper_step = seconds_per_step * paper_dt / dt [s] (the
wall time per paper_dt of simulated time: the cost of a variant at equal
simulated time), machine.
"""

import csv
import statistics
import time

import numba
import numpy as np
import xarray as xr

from io_helpers import atomic_output, setup_log
from simcore.bench import machine_name
from simcore.params import make_params
from simcore.runner import make_backend


def main(snakemake):
    log = setup_log(snakemake)
    numba.set_num_threads(1)
    warmup, repeats = snakemake.params.warmup, snakemake.params.repeats
    rows = []
    for path, (case, steps) in zip(snakemake.input.states, snakemake.params.steps.items()):
        with xr.open_dataset(path) as ds:
            pos_m = ds["position"].isel(frame=-1).values
            pinned = ds["pinned"].isel(frame=-1).values
        jobs = [j for j in snakemake.params.jobs if j["case"] == case]
        timed = []
        for j in jobs:
            p = make_params(j["params"])
            dtype = np.float32 if p.precision == "float32" else np.float64
            be = make_backend("cpu", p, dtype, pos_m / p.a, pinned)
            try:
                for _ in range(warmup):
                    be.begin_step()
                    be.finish_step()
            except Exception as e:  # noqa: BLE001 - an unstable variant is timed no further
                log.warning("%s/%s: not timed: %s", case, j["variant"], e)
                continue
            timed.append((j, p, be, []))
        log.info("%s: timing %d variants, %d x %d steps", case, len(timed), repeats, steps)
        for _ in range(repeats):
            for j, p, be, per_step in timed:
                if per_step is None:
                    continue
                sweeps0 = be.sweeps
                t0 = time.perf_counter()
                try:
                    for _ in range(steps):
                        be.begin_step()
                        be.finish_step()
                except Exception as e:  # noqa: BLE001
                    log.warning("%s/%s: stopped: %s", case, j["variant"], e)
                    per_step.clear()
                    continue
                per_step.append((time.perf_counter() - t0) / steps)
                j.setdefault("products", []).append((be.sweeps - sweeps0) / (2 * steps))
        machine = machine_name("cpu")
        for j, p, be, per_step in timed:
            if not per_step:
                continue
            med = statistics.median(per_step)
            rows.append({
                "case": case, "N": p.N, "variant": j["variant"], "dt": p.dt,
                "seconds_per_step": med, "min": min(per_step), "max": max(per_step),
                "seconds_per_paper_step": med * snakemake.params.paper_dt / p.dt,
                "products_per_evaluation": float(np.mean(j["products"])),
                "repeats": repeats, "steps": steps, "machine": machine,
            })
            log.info("%s/%s: %.3g ms/step, %.3g products/evaluation", case, j["variant"], med * 1e3,
                     rows[-1]["products_per_evaluation"])
    with atomic_output(snakemake.output[0]) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
