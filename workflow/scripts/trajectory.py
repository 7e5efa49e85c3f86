"""Rule trajectory: a run file -> its AMBER NetCDF trajectory (simcore.export.write_trajectory)."""

from simcore.export import write_trajectory
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
log = rule_log(sm)
log.info("%s: %d frames", sm.output[0], write_trajectory(sm.input.run, sm.output[0]))
