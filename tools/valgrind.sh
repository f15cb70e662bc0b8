#!/usr/bin/env bash
# Memory errors that ASan cannot see, inside liblua and libhdf5 (system
# libraries ASan does not instrument): the robustness tests under valgrind's
# memcheck, on a build without -march=native (valgrind does not know every
# instruction of this machine's CPU). Bounded: a fixed number of generated
# calls and mutated files, each case run under valgrind, about 10 minutes on
# two cores. tools/valgrind.sh [BUILD_DIR] (default build-valgrind); tools/test.sh runs it.
set -euo pipefail
cd "$(dirname "$0")/.."
src=$(pwd)
build=${1:-build-valgrind}
command -v valgrind >/dev/null || { echo "valgrind.sh: valgrind is missing (tools/install-deps.sh)" >&2; exit 1; }
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Debug -DRL_NATIVE=OFF -DCMAKE_C_FLAGS_DEBUG="-O1 -g" >/dev/null
cmake --build "$build" -j"$(nproc)" --target rodlab test_h5read test_h5_fuzz >/dev/null
# Errors only: leaks are LeakSanitizer's (tools/test.sh), and HDF5 keeps
# memory until exit by design.
vg=(valgrind -q --error-exitcode=99 --leak-check=no --track-origins=yes)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
failed=0
run() {
  echo "valgrind: $*"
  if ! "${vg[@]}" "$@" >"$work/out" 2>&1; then
    failed=$((failed + 1))
    echo "FAILED under valgrind: $*"
    tail -n 60 "$work/out"
  fi
}
run "$src/$build/rodlab" run "$src/tests/lua/test_lifetimes.lua"
run "$src/$build/rodlab" run "$src/tests/lua/test_fuzz_api.lua" seed=1 ops=600
run "$src/$build/rodlab" run "$src/tests/lua/test_fuzz_api.lua" seed=2 ops=600
run "$src/$build/rodlab" run "$src/tests/lua/test_h5.lua"
run "$src/$build/tests/test_h5read"
RL_FUZZ_CASES=60 run "$src/$build/tests/test_h5_fuzz"
# rodlab info on the crafted files of tests/cli/test_crafted.sh, in one run:
# it refuses some of them (exit 1), so only valgrind's own code counts here
cat >two.lua <<'LUA'
local a = rodlab.rod { n = 20, ds = 0.1 }
a:tether { node = 1, stiffness = 5, anchor = { 0, 0, 0 } }
local b = rodlab.rod { n = 10, ds = 0.1 }
local sim = rodlab.sim { rods = { a, b }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
sim:run { steps = 200, output = "two.h5", every = 100, record = { "forces" } }
LUA
"$src/$build/rodlab" run two.lua >/dev/null
mkdir crafted
"$src/$build/tests/test_h5read" craft two.h5 crafted >/dev/null
echo "valgrind: rodlab info on $(ls crafted | wc -l) crafted files"
set +e
"${vg[@]}" "$src/$build/rodlab" info crafted/* >"$work/out" 2>&1
rc=$?
set -e
if [ "$rc" -eq 99 ] || [ "$rc" -gt 1 ]; then
  failed=$((failed + 1))
  echo "FAILED under valgrind: rodlab info on the crafted files (exit $rc)"
  tail -n 60 "$work/out"
fi
echo "valgrind.sh: $failed failed"
[ "$failed" -eq 0 ]
