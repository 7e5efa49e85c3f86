#!/usr/bin/env bash
# The GPU check: verify and time the CUDA backend in one command (docs/cuda.md, "The GPU check").
#
#   bash bench/gpu_check.sh OUT_DIR                            # on a GPU machine: at most 8 minutes
#   SIMCORE_GPU_CHECK_SIM=1 bash bench/gpu_check.sh OUT_DIR    # rehearsal under numba's CUDA simulator
#
# Writes OUT_DIR/gpu_check.json, gpu_check.md (the result, rewritten after every case), gpu_check.log
# (the whole output) and env.txt (the machine). Exit status: 0 all agreement cases in tolerance,
# 1 a case failed (or none ran), 2 no usable GPU or bad input, 124 the time limit cut the check short
# (the files then hold everything measured until then).
#
# Environment: PYTHON (default python3), SIMCORE_GPU_CHECK_LIMIT (seconds for the whole script;
# default 470, 420 for the rehearsal), SIMCORE_GPU_CHECK_WHEELS=force (install the carried wheels
# even when netCDF4 imports).
set -u
if [ $# -ne 1 ]; then
    echo "usage: bash bench/gpu_check.sh OUT_DIR" >&2
    exit 2
fi
T0=$(date +%s)
mkdir -p "$1" || exit 2
OUT=$(cd "$1" && pwd)
cd "$(dirname "$0")/.." || exit 2
ROOT=$PWD
PY=${PYTHON:-python3}
export PYTHONUNBUFFERED=1
export PYTHONPATH=$ROOT${PYTHONPATH:+:$PYTHONPATH}
SIM=()
if [ "${SIMCORE_GPU_CHECK_SIM:-0}" = 1 ]; then
    export NUMBA_ENABLE_CUDASIM=1
    SIM=(--sim)
    LIMIT=${SIMCORE_GPU_CHECK_LIMIT:-420}
else
    LIMIT=${SIMCORE_GPU_CHECK_LIMIT:-470}
fi
LOG=$OUT/gpu_check.log
: >"$LOG"
say() { echo "gpu_check.sh: $*" | tee -a "$LOG" >&2; }

# ---- the machine ------------------------------------------------------------------------
{
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "host: $(uname -srm)"
    echo "cpus: $(nproc)"
    echo "git: $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo none)" \
         "$(git -C "$ROOT" status --porcelain 2>/dev/null | grep -q . && echo '(with local changes)')"
    echo "python: $($PY --version 2>&1) at $(command -v "$PY")"
    if command -v nvidia-smi >/dev/null; then
        nvidia-smi --query-gpu=name,driver_version,memory.total,memory.used,temperature.gpu,clocks.sm \
            --format=csv 2>&1
    else
        echo "nvidia-smi: not found"
    fi
    $PY -m pip list 2>/dev/null | grep -i -E '^(numba|numba-cuda|llvmlite|numpy|xarray|netCDF4|cftime|h5py|scipy|PyYAML|cuda-bindings|cuda-core|cuda-pathfinder|nvidia-cuda-runtime|nvidia-nvvm|nvidia-cuda-nvrtc|nvidia-nvjitlink)[^a-z]' \
        || echo "pip list: failed"
} >"$OUT/env.txt" 2>&1
cat "$OUT/env.txt" >>"$LOG"

# ---- carried wheels: netCDF4 (to read the committed summary.nc), numba-cuda as a fallback ----
SITE=$(mktemp -d /tmp/simcore-gpu-site.XXXXXX)
install_wheels() {  # install_wheels PATTERN...: the carried wheels matching the patterns into $SITE
    local files=()
    for pat in "$@"; do
        for f in "$ROOT"/.whl/$pat; do [ -e "$f" ] && files+=("$f"); done
    done
    if [ ${#files[@]} -eq 0 ]; then
        say "no carried wheel matches $* (run bench/gpu_wheels.sh where pip reaches the registry)"
        return 1
    fi
    $PY -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade \
        --find-links "$ROOT/.whl" --target "$SITE" "${files[@]}" >>"$LOG" 2>&1 || { say "pip install failed"; return 1; }
    export PYTHONPATH=$SITE:$PYTHONPATH
    say "installed $(basename -a "${files[@]}" | tr '\n' ' ')into $SITE"
}
if [ "${SIMCORE_GPU_CHECK_WHEELS:-}" = force ] || ! $PY -c "import netCDF4" 2>/dev/null; then
    NEED=('netcdf4-*.whl' 'cftime-*.whl')
    for dep in certifi packaging; do  # what netCDF4 imports, only where the image lacks it
        $PY -c "import $dep" 2>/dev/null || NEED+=("$dep-*.whl")
    done
    install_wheels "${NEED[@]}" || say "netCDF4 missing: summary.nc will be read with h5py"
fi
$PY -c "import netCDF4, cftime; print('netCDF4', netCDF4.__version__, 'cftime', cftime.__version__, 'from', netCDF4.__file__)" \
    >>"$LOG" 2>&1 || say "netCDF4 not importable"

# ---- is the CUDA backend usable? (one retry with the carried numba-cuda) ----------------------
probe() {
    $PY -c "
import sys
from simcore.backends.cuda import available
ok, why = available()
print('simcore.backends.cuda.available():', ok, why)
sys.exit(0 if ok else 3)" 2>&1 | tee -a "$LOG"
    return "${PIPESTATUS[0]}"
}
if ! probe; then
    if [ ${#SIM[@]} -eq 0 ] && install_wheels 'numba_cuda-*.whl'; then
        say "retrying with the carried numba-cuda"
        probe || say "CUDA still unusable: the check stops at its device section"
    fi
fi

# ---- the check ---------------------------------------------------------------------------------
LEFT=$((LIMIT - ($(date +%s) - T0)))
BUDGET=$((LEFT - 25))  # the sections' own time boxes end first; timeout is the last resort
if [ $BUDGET -lt 30 ]; then
    say "only ${LEFT} s left of ${LIMIT} s: no time for the check"
    exit 124
fi
STUDY=(--config config/config.yaml --summary results/quick/n10480/summary.nc)
say "python bench/gpu_check.py $OUT ${STUDY[*]} ${SIM[*]:-} --budget $BUDGET (hard limit $LEFT s)"
set -o pipefail
timeout -k 10 "$LEFT" $PY bench/gpu_check.py "$OUT" "${STUDY[@]}" ${SIM[@]+"${SIM[@]}"} --budget "$BUDGET" 2>&1 \
    | grep --line-buffered -v -E 'NumbaPerformanceWarning|^  warn\(NumbaPerformanceWarning|Grid size [0-9]+ will likely' \
    | tee -a "$LOG"
RC=${PIPESTATUS[0]}
set +o pipefail
[ $RC -eq 124 ] || [ $RC -eq 137 ] && say "the time limit ($LEFT s) stopped the check: $OUT holds what it measured"
rm -rf "$SITE"
[ -f "$OUT/gpu_check.md" ] && cat "$OUT/gpu_check.md"
say "exit status $RC after $(($(date +%s) - T0)) s"
exit $RC
