"""Benchmark CSVs (one per N, from `python -m simcore bench`) -> table1.csv.

Columns: N, h_mm [mm], seconds_per_step [s] (median of the repeats), min and
max [s], backend, precision, machine, paper_gtx480_s [s] (the paper's
Table 1), ratio_to_gtx480 (seconds_per_step / paper_gtx480_s: > 1 is slower
than the paper's GTX 480), steps and repeats of the timing, pairs_per_second.
"""

import csv

from io_helpers import atomic_output, setup_log

COLUMNS = ("N", "h_mm", "seconds_per_step", "min", "max", "backend", "precision", "machine",
           "paper_gtx480_s", "ratio_to_gtx480", "steps", "repeats", "pairs_per_second")


def main(snakemake):
    log = setup_log(snakemake)
    rows = []
    for path in snakemake.input.bench:
        with open(path, newline="") as fh:
            found = list(csv.DictReader(fh))
        if not found:
            raise ValueError(f"{path}: no benchmark row")
        for row in found:
            paper = float(row["paper_gtx480_s"]) if row.get("paper_gtx480_s") else None
            seconds = float(row["seconds_per_step"])
            rows.append({
                "N": int(row["N"]), "h_mm": float(row["h_mm"]), "seconds_per_step": seconds,
                "min": float(row["min"]), "max": float(row["max"]),
                "backend": row["backend"], "precision": row["precision"], "machine": row["machine"],
                "paper_gtx480_s": "" if paper is None else paper,
                "ratio_to_gtx480": "" if paper is None else seconds / paper,
                "steps": snakemake.params.steps, "repeats": snakemake.params.repeats,
                "pairs_per_second": float(row["pairs_per_second"]),
            })
            log.info("N=%s: %.4g s/step on %s", row["N"], seconds, row["machine"])
    rows.sort(key=lambda r: r["N"])
    with atomic_output(snakemake.output[0]) as tmp:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=COLUMNS)
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
