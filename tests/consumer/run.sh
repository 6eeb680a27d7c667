#!/usr/bin/env bash
# ctest case: installs the built tree into a scratch prefix, builds tests/consumer
# against it with find_package(alcal), and checks that it computes the same poses as
# the CLI. Usage: run.sh BUILD_DIR ALCAL_BIN
set -euo pipefail
build=$1 alcal=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$here" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" >/dev/null
"$alcal" sample --n 50 --seed 7 --out "$work/configs.csv"
"$alcal" fk --in "$work/configs.csv" --out "$work/cli.csv"
"$work/build/consumer" "$work/configs.csv" >"$work/consumer.csv"
cmp "$work/cli.csv" "$work/consumer.csv"
echo "consumer of the installed package: poses equal the CLI's"
