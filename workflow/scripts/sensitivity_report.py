"""Rule sensitivity_report: every sub-study's summary.nc and the stability trials ->
table.csv/.md, exponents.csv/.md, stability.csv, figures (studies.sensitivity.report)."""

from studies.common import rule_log
from studies.sensitivity import report

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
files = list(sm.output.figures)
figures = {k: dict(zip(("png", "pdf", "caption"), files[3 * i:3 * i + 3])) for i, k in enumerate(p.figure_parameters)}
out = {"table": sm.output.table, "table_md": sm.output.table_md, "exponents": sm.output.exponents,
       "exponents_md": sm.output.exponents_md, "stability": sm.output.stability, "figures": figures}
report(dict(zip(p.subs, sm.input.summaries)), p.sub_info, p.runs, sm.input.trials, p.stab_settings, p.study_dt,
       p.fits, p.paper_peak, p.base, out, rule_log(sm))
