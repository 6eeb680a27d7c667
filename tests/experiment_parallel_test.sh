#!/usr/bin/env bash
# The GNU parallel path (tools/experiment-parallel) merges to the same summary as a
# sequential run of the same grid.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
alcal=${1:?usage: experiment_parallel_test.sh path/to/alcal}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$alcal" experiment --config "$root/data/tiny_grid.toml" --out "$tmp/seq" >/dev/null
"$alcal" merge "$tmp/seq" >/dev/null
ALCAL_BIN="$alcal" "$root/tools/experiment-parallel" "$root/data/tiny_grid.toml" "$tmp/par" 3 1 >/dev/null
cmp "$tmp/seq/summary.csv" "$tmp/par/summary.csv"
cmp "$tmp/seq/results.csv" "$tmp/par/results.csv"
echo "experiment-parallel: 3 shards merge to the sequential summary"
