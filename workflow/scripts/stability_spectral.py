"""Rule stability_spectral: rho(C_p T) of the states -> spectral.csv, .md, figure (studies.spectral.spectral)."""

from studies.common import rule_log
from studies.spectral import spectral

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
spectral(sm.input.chains, p.chain_names, sm.input.quick_final_state, p.clusters, p.base, p.sweeps, sm.output,
         rule_log(sm))
