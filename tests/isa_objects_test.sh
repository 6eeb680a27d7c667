#!/usr/bin/env bash
# ctest case: the objects compiled with an instruction set beyond the baseline (the kernels'
# variants, src/*/isa/) define no weak symbol. An inline function emitted there would be
# built with AVX-512 or AVX2 under a name other objects share, and the linker may keep that
# copy for every caller: a crash on a CPU without those instructions.
# Usage: isa_objects_test.sh OBJECT...
set -euo pipefail
status=0
for object in "$@"; do
  weak=$(nm -C --defined-only "$object" | awk '$2 ~ /^[WVu]$/')
  if [ -n "$weak" ]; then
    echo "$object defines weak symbols:" >&2
    echo "$weak" >&2
    status=1
  fi
done
[ "$status" = 0 ] && echo "$# per-ISA objects: no weak symbol"
exit "$status"
