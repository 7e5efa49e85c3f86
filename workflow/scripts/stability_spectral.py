"""Rule stability_spectral: rho(C_p T) of the states -> spectral.csv (studies.spectral.spectral)."""

from studies.common import rule_log
from studies.spectral import spectral

sm = snakemake  # noqa: F821 - provided by Snakemake
spectral(sm.params.spec, sm.input.chains, sm.input.quick_final_state, sm.output[0], rule_log(sm))
