#!/usr/bin/env bash
# Runs the bench binary of this checkout and of another commit alternately,
# three rounds, so that a shared machine's drift falls on both alike:
#
#     scripts/bench-against.sh <commit> [bench arguments, e.g. developed fast]
#
# The other commit is checked out under target/against/<commit> and built
# there with this checkout's examples/bench.rs (the bench reads only the
# public API), in its own target directory.
set -euo pipefail
commit=${1:?usage: scripts/bench-against.sh <commit> [bench arguments]}
shift
root=$(git rev-parse --show-toplevel)
other="$root/target/against/$commit"
if [ ! -d "$other" ]; then
    git -C "$root" worktree add --detach "$other" "$commit"
fi
cp "$root/examples/bench.rs" "$other/examples/bench.rs"
CARGO_TARGET_DIR="$other/target" cargo build --release --example bench --manifest-path "$other/Cargo.toml"
cargo build --release --example bench --manifest-path "$root/Cargo.toml"
for round in 1 2 3; do
    echo "## round $round: $commit"
    "$other/target/release/examples/bench" "$@"
    echo "## round $round: this checkout ($(git -C "$root" rev-parse --short HEAD))"
    "$root/target/release/examples/bench" "$@"
done
