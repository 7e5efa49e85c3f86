"""Rule accuracy_solvers_table: solvers.csv -> solvers.md (studies.accuracy.solvers_table)."""

from studies.accuracy import solvers_table
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
solvers_table(sm.input[0], sm.output[0], rule_log(sm))
