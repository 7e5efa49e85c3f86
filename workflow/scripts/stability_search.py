"""Rule stability_search: the largest stable dt of one setting -> trials.csv (studies.stability.search)."""

from studies.common import rule_log
from studies.stability import search

sm = snakemake  # noqa: F821 - provided by Snakemake
search(dict(sm.params.config), sm.params.point, sm.params.search, sm.threads, sm.output[0], rule_log(sm))
