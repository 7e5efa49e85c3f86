# Sourced by the side-by-side timing scripts (compare_versions.sh, compare_quick_study.sh):
#   source "$(dirname "$0")/worktrees.sh"; two_worktrees OLD_REV NEW_REV
# checks out the two revisions into $tmp/old and $tmp/new (a new temporary folder, in $tmp),
# and removes both worktrees and the folder when the script exits.
two_worktrees() {
    repo=$(git rev-parse --show-toplevel)
    tmp=$(mktemp -d)
    trap 'git -C "$repo" worktree remove --force "$tmp/old" >/dev/null 2>&1 || true;
          git -C "$repo" worktree remove --force "$tmp/new" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
    git -C "$repo" worktree add --detach "$tmp/old" "$1" >/dev/null
    git -C "$repo" worktree add --detach "$tmp/new" "$2" >/dev/null
}
