#!/usr/bin/env bash
# The GNU parallel path (tools/experiment-parallel) merges to the same summary as a
# sequential run of the same grid.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
alcal=${1:?usage: experiment_parallel_test.sh path/to/alcal}
tmp=$(mktemp -d)
# On failure, show what every step printed (it fails rarely, under load, so keep the evidence).
trap 'status=$?; [ $status -eq 0 ] || for f in "$tmp"/*.log; do echo "--- $f"; cat "$f"; done; rm -rf "$tmp"' EXIT
"$alcal" experiment --config "$root/data/tiny_grid.toml" --out "$tmp/seq" >"$tmp/seq.log" 2>&1
"$alcal" merge "$tmp/seq" >>"$tmp/seq.log" 2>&1
ALCAL_BIN="$alcal" "$root/tools/experiment-parallel" "$root/data/tiny_grid.toml" "$tmp/par" 3 1 >"$tmp/par.log" 2>&1
cmp "$tmp/seq/summary.csv" "$tmp/par/summary.csv"
cmp "$tmp/seq/results.csv" "$tmp/par/results.csv"
echo "experiment-parallel: 3 shards merge to the sequential summary"
