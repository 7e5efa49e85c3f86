#!/usr/bin/env bash
# Time the paper's physics with two git revisions of simcore, alternating, on this machine.
#
#   bash bench/compare_versions.sh OLD_REV NEW_REV [ROUNDS] [-- bench options]
#
# Each revision is checked out into a temporary worktree; `python -m simcore
# bench` runs from each in turn, ROUNDS times (default 3), with the bench
# options given after `--` (default: --N 10480 --repeats 3 --steps 20). Prints
# every run's ms/step line, tagged with its revision, then the median per
# revision and N and the ratio OLD/NEW: a ratio measured side by side, so
# that a change in the machine's load falls on both alike.
set -euo pipefail
old=$1; new=$2; rounds=${3:-3}
shift $(( $# >= 3 ? 3 : $# ))
[[ "${1:-}" == "--" ]] && shift
opts=("$@"); [[ ${#opts[@]} -eq 0 ]] && opts=(--N 10480 --repeats 3 --steps 20)
source "$(dirname "$0")/worktrees.sh"
two_worktrees "$old" "$new"
log="$tmp/runs.txt"
for r in $(seq "$rounds"); do
  for tag in old new; do
    (cd "$tmp/$tag" && PYTHONPATH="$tmp/$tag" python -m simcore bench "${opts[@]}" 2>&1 \
       | grep "ms/step" | sed "s/^/$tag /") | tee -a "$log"
  done
done
python - "$log" "$old" "$new" <<'PY'
import re, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    m = re.match(r"(old|new) N=\s*(\d+)\s+([\d.]+) ms/step", line)
    if m:
        runs.setdefault((m.group(1), int(m.group(2))), []).append(float(m.group(3)))
for N in sorted({n for _, n in runs}):
    o, n = statistics.median(runs[("old", N)]), statistics.median(runs[("new", N)])
    print(f"N={N}: {sys.argv[2]} {o:.2f} ms/step, {sys.argv[3]} {n:.2f} ms/step (medians of {len(runs[('old', N)])}), ratio {o / n:.2f}")
PY
