#!/usr/bin/env bash
# Time the quick study, `snakemake --cores 2` from an empty results/quick/, with two git
# revisions on this machine, alternating.
#
#   bash bench/compare_quick_study.sh OLD_REV NEW_REV [ROUNDS] [cold|warm]
#
# Each revision is checked out into a temporary worktree and runs the whole quick study
# (every simulation, the aggregation, the figures and Table 1's benchmarks) ROUNDS times
# (default 1), old then new, from an empty results/quick/ and .snakemake/. The numba cache:
# `cold` (the default) gives every run an empty one (SIMCORE_CACHE_DIR and NUMBA_CACHE_DIR),
# what a new user waits for; `warm` gives each revision one cache, filled by an untimed first
# run. Prints every run's wall time in seconds, the medians and the ratio NEW/OLD, with the
# machine's CPU: a ratio measured side by side, so that the machine's drift falls on both.
set -euo pipefail
old=$1; new=$2; rounds=${3:-1}; cache=${4:-cold}
[[ "$cache" == cold || "$cache" == warm ]] || { echo "cache state must be cold or warm, not '$cache'" >&2; exit 2; }
source "$(dirname "$0")/worktrees.sh"
two_worktrees "$old" "$new"
log="$tmp/times.txt"

one_run() {  # one_run TAG CACHE_DIR -> seconds on stdout
    local tag=$1 dir=$2
    (cd "$tmp/$tag" && rm -rf results/quick .snakemake &&
     start=$(date +%s.%N) &&
     SIMCORE_CACHE_DIR="$dir" NUMBA_CACHE_DIR="$dir" PYTHONPATH="$tmp/$tag" \
        snakemake --cores 2 --quiet all >"$tmp/$tag.log" 2>&1 &&
     python -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$start" "$(date +%s.%N)") \
    || { echo "the $tag run failed; its log:" >&2; tail -30 "$tmp/$tag.log" >&2; exit 1; }
}

if [[ "$cache" == warm ]]; then
    for tag in old new; do
        echo "filling the $tag revision's numba cache (untimed run)" >&2
        one_run "$tag" "$tmp/cache-$tag" >/dev/null
    done
fi
for r in $(seq "$rounds"); do
    for tag in old new; do
        dir="$tmp/cache-$tag"
        [[ "$cache" == cold ]] && dir="$tmp/cache-$tag-$r"
        s=$(one_run "$tag" "$dir")
        echo "$tag round $r: $s s" | tee -a "$log"
    done
done
python - "$log" "$old" "$new" "$cache" <<'PY'
import platform, re, statistics, sys
t = {"old": [], "new": []}
for line in open(sys.argv[1]):
    m = re.match(r"(old|new) round \d+: ([\d.]+) s", line)
    if m:
        t[m.group(1)].append(float(m.group(2)))
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
           platform.processor())
o, n = statistics.median(t["old"]), statistics.median(t["new"])
print(f"quick study, snakemake --cores 2, numba cache {sys.argv[4]}, on {cpu}: "
      f"{sys.argv[2]} {o:.1f} s, {sys.argv[3]} {n:.1f} s (medians of {len(t['old'])}), new/old {n / o:.2f}")
PY
