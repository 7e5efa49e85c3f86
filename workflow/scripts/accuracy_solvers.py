"""Rule accuracy_solvers: the dipole solvers on fixed states -> solvers.csv (studies.accuracy.solvers)."""

from studies.accuracy import solvers
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
solvers(sm.params.spec, sm.input.states, sm.output[0], rule_log(sm))
