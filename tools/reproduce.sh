#!/bin/sh
# Build rodlab and regenerate docs/REPRODUCTION.md and docs/figures/ from
# the thesis scenarios: tools/reproduce.sh [--quick | --long] [BUILD_DIR]
# (default BUILD_DIR: build). The HDF5 files of the runs go to BUILD_DIR/runs.
set -eu
mode=""
case "${1:-}" in --quick|--long) mode=$1; shift ;; esac
src=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$src/build"}
cmake -S "$src" -B "$build" >/dev/null
cmake --build "$build" -j2 --target rodlab
exec nice -n 10 "$build/rodlab" report $mode --runs "$build/runs"
