#!/usr/bin/env bash
# Download into .whl/ (git-ignored) the wheels that the GPU machine's image lacks, for CPython 3.12
# on manylinux x86_64, so that a GPU run can carry them (docs/cuda.md, "The GPU check"):
#   netCDF4 and cftime   read results/quick/summary.nc through xarray (else the check falls back to h5py)
#   certifi, packaging   netCDF4 imports them; installed only where they are missing
#   numba-cuda           installed only when the image's numba-cuda cannot run the backend
# Versions: environment.txt's pins; cftime, certifi and packaging (not pinned there) as installed here.
#
#   bash bench/gpu_wheels.sh        # run where pip reaches the package registry
set -eu
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
pin() {  # pin NAME: NAME==VERSION from environment.txt
    local line
    line=$(grep -i -E "^$1==" environment.txt) || { echo "gpu_wheels.sh: $1 is not pinned in environment.txt" >&2; exit 2; }
    echo "$line"
}
here() {  # here NAME: NAME==VERSION as installed here
    local v
    v=$($PY -c "import importlib.metadata as m; print(m.version('$1'))") || { echo "gpu_wheels.sh: $1 is not installed here" >&2; exit 2; }
    echo "$1==$v"
}
WANT=("$(pin netCDF4)" "$(here cftime)" "$(here certifi)" "$(here packaging)" "$(pin numba-cuda)")
rm -rf .whl
mkdir -p .whl
$PY -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_24_x86_64 \
    --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 --platform manylinux1_x86_64 \
    -d .whl "${WANT[@]}"
ls -l .whl
du -sh .whl
