"""Rule accuracy_figure: one figure of the accuracy study (studies.accuracy_figures.figure)."""

from studies.accuracy_figures import figure
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
rule_log(sm)
figure(sm.wildcards.accfig, dict(sm.input.items()), sm.output,
       variants=p.variants, cases=p.cases, reference=p.reference, seed_variants=p.seed_variants,
       chaos_variant=p.chaos_variant, figure_variants=p.figure_variants, spans=p.spans)
