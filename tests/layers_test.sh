#!/usr/bin/env bash
# ctest case: cmake/CheckLayers.cmake passes a tree that follows the area graph and
# fails one with a wrong-way include or an undeclared area. Usage: layers_test.sh CheckLayers.cmake
set -euo pipefail
check=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/include/alcal/"{core,nn,calib} "$work/src/nn"
echo '#include "alcal/core/a.hpp"' >"$work/include/alcal/nn/b.hpp"
echo '#include "alcal/nn/b.hpp"' >"$work/include/alcal/calib/c.hpp"
graph="core:|nn:core|calib:nn"
cmake -DROOT="$work" -DGRAPH="$graph" -P "$check"
echo '#include "alcal/calib/c.hpp"' >"$work/src/nn/b.cpp"
if cmake -DROOT="$work" -DGRAPH="$graph" -P "$check" 2>"$work/err"; then
  echo "FAIL: a wrong-way include passed"; exit 1
fi
grep -q "src/nn/b.cpp: '#include \"alcal/calib/c.hpp\"' reaches up into area 'calib'" "$work/err"
rm "$work/src/nn/b.cpp"
mkdir "$work/include/alcal/stray"
if cmake -DROOT="$work" -DGRAPH="$graph" -P "$check" 2>"$work/err"; then
  echo "FAIL: an undeclared area passed"; exit 1
fi
grep -q "include/alcal/stray/ belongs to no library area" "$work/err"
echo "layering check: passes the good tree, rejects both bad ones"
