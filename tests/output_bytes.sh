#!/usr/bin/env bash
# The bytes users see, pinned: a fixed set of small runs of every command whose output
# is deterministic (tiny grids and their merge, calibrate for each model kind in pool
# and query mode, select, identify, train, predict, fk, sample, perturb, export), each
# output file's SHA-256 compared with the record in tests/output_bytes/.
#
#   tests/output_bytes.sh ALCAL RECORD            compare (the ctest case)
#   tests/output_bytes.sh ALCAL RECORD --record   write RECORD from this build
#
# Refactorings must leave every line unchanged; a change of bytes that is a fix is
# recorded again with --record, and the commit says which outputs changed and why.
# A record holds for one variant of the kernels (ALCAL_ISA: generic, avx2, avx512) in a
# portable build (ALCAL_NATIVE=OFF: the rest targets the x86-64 baseline, the same on every
# machine), with GCC 12.2 or clang 14 (they give the same bytes); tests/CMakeLists.txt
# registers one case per variant for such builds. Exit 77 (skipped): this CPU cannot run
# the variant ALCAL_ISA names.
set -euo pipefail
alcal=$1 record=$(realpath -m "$2") mode=${3:-compare}
if ! why=$("$alcal" --version 2>&1 >/dev/null); then
  case $why in
    *"cannot run it"*) echo "tests/output_bytes.sh: skipped: $why"; exit 77 ;;
    *) echo "$why" >&2; exit 1 ;;
  esac
fi
echo "tests/output_bytes.sh: $("$alcal" --version)"
data="$(cd "$(dirname "$0")/../data" && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
run() { "$alcal" "$@" >/dev/null; }

# kinematics
run sample --n 50 --seed 3 --out q.csv
run sample --n 300 --seed 4 --label --out labeled.csv
run sample --n 200 --seed 5 --label --out test.csv
run fk --in q.csv --out fk.csv
run fk --robot "$data/franka_panda.urdf" --tip panda_hand_tcp --in q.csv --out fk_panda.csv --clamp
run perturb --seed 6 --out true_robot.toml
run sample --n 120 --seed 7 --label --true-robot true_robot.toml --noise-pos 0.1 --noise-rot 0.05 --out measured.csv
run identify --labeled measured.csv --out identified.toml
# networks
run train --labeled labeled.csv --epochs 3 --seed 8 --out model.alm
run predict --model model.alm --in q.csv --out predicted.csv
run train --labeled measured.csv --hybrid identified.toml --epochs 3 --seed 9 --out hybrid.alm
run predict --model hybrid.alm --in q.csv --out predicted_hybrid.csv
run export --model model.alm --format c --out model.h
# selection
run sample --n 400 --seed 10 --out pool.csv
for method in random gsx igs mcd; do
  run select --method "$method" --k 5 --seed 11 --pool pool.csv --labeled labeled.csv --model model.alm \
    --out "select_pool_$method.csv"
done
run select --method gsx --mode query --k 3 --evals 60 --seed 12 --labeled labeled.csv --out select_query_gsx.csv
# calibration: every model kind, pool and query
cal=(--scenario "$data/scenarios/compliant.toml" --preset default --pose-counts 10,20 --pool-size 300
     --pretrain-samples 200 --pretrain-epochs 2 --train-epochs 2 --train-steps 40 --evals 40 --seed 13)
for kind in mlp hybrid dh; do
  for m in pool query; do
    run calibrate "${cal[@]}" --model-kind "$kind" --mode "$m" --method gsx --out "calibrate_${kind}_$m.csv"
  done
done
run calibrate "${cal[@]}" --model-kind dh --method maxdet --out calibrate_dh_maxdet.csv
# grids: run, merge
for grid in tiny_grid tiny_realistic_grid; do
  run experiment --config "$data/$grid.toml" --out "$grid"
  run merge "$grid"
done

digests=$(mktemp)
trap 'rm -rf "$work" "$digests"' EXIT
# Everything but wall times (timing files) and the claim files of the runner.
find . -type f ! -name '*timing.csv' ! -path '*/claims/*' | LC_ALL=C sort | xargs sha256sum > "$digests"
if [ "$mode" = --record ]; then
  cp "$digests" "$record"
  echo "tests/output_bytes.sh: recorded $(wc -l < "$digests") outputs in $record"
  exit 0
fi
if ! diff -u "$record" "$digests"; then
  echo "tests/output_bytes.sh: the outputs above changed bytes (- recorded, + this build)" >&2
  exit 1
fi
echo "tests/output_bytes.sh: all $(wc -l < "$digests") outputs have their recorded bytes"
