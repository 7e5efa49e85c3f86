#!/usr/bin/env bash
# Compare the bits of two git revisions' runs on this machine.
#
#   bash bench/compare_bits.sh OLD_REV NEW_REV
#
# Each revision is checked out into a temporary worktree and runs
# bench/run_hashes.py (this checkout's copy, so both run the same cases) with
# its own simcore and an empty numba cache. Prints both lists of hashes and
# exits 1 when a case differs. Bits are compared on one machine: another CPU
# may round differently (docs/guarantees.md).
set -euo pipefail
old=$1; new=$2
script="$(cd "$(dirname "$0")" && pwd)/run_hashes.py"
source "$(dirname "$0")/worktrees.sh"
two_worktrees "$old" "$new"
for tag in old new; do
    mkdir "$tmp/cache-$tag"
    (cd "$tmp" && PYTHONPATH="$tmp/$tag" NUMBA_CACHE_DIR="$tmp/cache-$tag" SIMCORE_CACHE_DIR="$tmp/cache-$tag" \
        python "$script" | grep -v "^simcore from" > "$tmp/$tag.txt")
    echo "$tag ($( [[ $tag == old ]] && echo "$old" || echo "$new" )):"; cat "$tmp/$tag.txt"
done
if diff -q "$tmp/old.txt" "$tmp/new.txt" >/dev/null; then
    echo "every case bit-identical ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'))"
else
    echo "cases differ:"; diff "$tmp/old.txt" "$tmp/new.txt" || true; exit 1
fi
