"""Rule trajectory: a run file -> its AMBER NetCDF trajectory (studies.runs.trajectory:
simcore.write_trajectory; a file without frames for a failed run)."""

from studies.common import rule_log
from studies.runs import trajectory

sm = snakemake  # noqa: F821 - provided by Snakemake
log = rule_log(sm)
log.info("%s: %d frames", sm.output[0], trajectory(sm.input.run, sm.output[0], log))
