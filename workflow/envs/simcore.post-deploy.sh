#!/usr/bin/env bash
# Snakemake runs this once in a freshly created simcore.yaml environment, from
# its working directory: the repository root of the workflow. It installs
# simcore from that checkout (editable, its dependencies already pinned).
set -euo pipefail
if ! grep -qs '^name = "simcore"' pyproject.toml; then
    echo "simcore.post-deploy.sh: run Snakemake from the repository root (no simcore pyproject.toml in $PWD)" >&2
    exit 1
fi
python -m pip install --no-deps -e .
