"""table1.csv -> table1.md: Table 1 of the paper, next to this machine's timings."""

import csv

from io_helpers import setup_log, write_text


def _g(value, fmt):
    return format(float(value), fmt) if value not in ("", None) else "-"


def render(rows) -> str:
    lines = [
        "# Table 1: seconds per time step",
        "",
        "The paper's physics (mutual dipoles, 3 sweeps, R_c = 8a, k = 20, dt = 5e-8 s, "
        "phi = 0.25, shear rate 500 1/s), timed by dedicated short benchmark jobs "
        "(`python -m simcore bench`: the median of the timed repeats, after warm-up steps), "
        "not by the study's long runs. The paper's column is its GTX 480 in float32.",
        "",
        "| N | h [mm] | s/step (this machine) | backend | precision | machine | GTX 480 s/step (paper) | this / GTX 480 |",
        "| ---: | ---: | ---: | --- | --- | --- | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {int(r['N'])} | {_g(r['h_mm'], '.3f')} | {_g(r['seconds_per_step'], '.4g')} | {r['backend']} "
            f"| {r['precision']} | {r['machine']} | {_g(r['paper_gtx480_s'], 'g')} | {_g(r['ratio_to_gtx480'], '.3g')} |"
        )
    if rows:
        r = rows[0]
        lines += ["", f"Timing: {r['repeats']} repeats of {r['steps']} steps per N."]
    return "\n".join(lines) + "\n"


def main(snakemake):
    log = setup_log(snakemake)
    with open(snakemake.input[0], newline="") as fh:
        rows = list(csv.DictReader(fh))
    log.info("%d rows", len(rows))
    write_text(snakemake.output[0], render(rows))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - provided by Snakemake
