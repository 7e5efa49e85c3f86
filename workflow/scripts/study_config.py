"""Rule study_config: the study's config (less from_datasets) -> config.yaml, a report item."""

import yaml

from studies.common import rule_log, write_text

sm = snakemake  # noqa: F821 - provided by Snakemake
rule_log(sm).info("%d keys", len(sm.params.config))
write_text(sm.output[0], yaml.safe_dump(dict(sm.params.config), sort_keys=False, default_flow_style=False))
