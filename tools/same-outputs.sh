#!/bin/sh
# tools/same-outputs.sh OLD_RODLAB NEW_RODLAB [--long]: run the reproduction
# report's scenarios (quick by default) with two rodlab binaries, each with
# its own Lua library, and compare every dataset of every HDF5 file the two
# write, bit for bit (tests/cli/h5same.lua; attributes such as the creation
# time are not compared). For a change that must not change any result.
set -eu
[ $# -ge 2 ] || { echo "usage: tools/same-outputs.sh OLD_RODLAB NEW_RODLAB [--long]" >&2; exit 2; }
old=$(readlink -f "$1") new=$(readlink -f "$2") mode=${3:---quick}
src=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for side in old new; do
  eval bin=\$$side
  mkdir -p "$work/$side"
  (cd "$work/$side" && "$bin" report "$mode" -o "$work/$side/report.md" \
     --figures "$work/$side/figures" --runs "$work/$side/runs" >"$work/$side/log" 2>&1) ||
    echo "$side: the report failed (see its log)" >&2
done
same=0 differ=0 missing=0
for a in "$work"/old/runs/*.h5; do
  b="$work/new/runs/$(basename "$a")"
  if [ ! -f "$b" ]; then
    echo "only in old: $(basename "$a")"; missing=$((missing + 1)); continue
  fi
  if out=$("$new" run "$src/tests/cli/h5same.lua" a="$a" b="$b" 2>&1); then
    same=$((same + 1))
  else
    echo "differs: $(basename "$a"): $out"; differ=$((differ + 1))
  fi
done
for b in "$work"/new/runs/*.h5; do
  [ -f "$work/old/runs/$(basename "$b")" ] || { echo "only in new: $(basename "$b")"; missing=$((missing + 1)); }
done
echo "$same files the same, $differ differ, $missing in one only"
[ "$differ" -eq 0 ] && [ "$missing" -eq 0 ]
