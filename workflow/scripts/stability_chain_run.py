"""Rule stability_chain_run: a short chain-forming run -> run.nc (studies.stability.chain_run)."""

from studies.common import rule_log
from studies.stability import chain_run

sm = snakemake  # noqa: F821 - provided by Snakemake
chain_run(sm.params.config, sm.threads, sm.output[0], rule_log(sm))
