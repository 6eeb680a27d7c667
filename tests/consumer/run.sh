#!/usr/bin/env bash
# ctest case: installs the built tree into a scratch prefix, builds tests/consumer
# against it with find_package(alcal), and checks that it computes the same poses as
# the CLI. Twice: with the library's own flags and with this machine's instruction set
# (-march=native), which the package must allow (Eigen's layouts and heap alignment are
# fixed by the definitions the package exports, cmake/AlcalTargets.cmake).
# Usage: run.sh BUILD_DIR ALCAL_BIN
set -euo pipefail
build=$1 alcal=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
"$alcal" sample --n 50 --seed 7 --out "$work/configs.csv"
"$alcal" fk --in "$work/configs.csv" --out "$work/cli.csv"
for flags in "" "-march=native"; do
  tree="$work/build${flags:+-native}"
  cmake -S "$here" -B "$tree" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS="$flags" >/dev/null
  cmake --build "$tree" >/dev/null
  "$tree/consumer" "$work/configs.csv" >"$work/consumer.csv"
  cmp "$work/cli.csv" "$work/consumer.csv"
  label=${flags:-none beyond the package\'s}
  echo "consumer of the installed package (flags: $label): poses equal the CLI's"
done
