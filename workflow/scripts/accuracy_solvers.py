"""Rule accuracy_solvers: the dipole solvers on fixed states -> solvers.csv, .md (studies.accuracy.solvers)."""

from studies.accuracy import solvers
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
solvers(sm.input.states, sm.params.frames, sm.params.settings, sm.params.repeats,
        {"csv": sm.output.csv, "md": sm.output.md}, rule_log(sm))
