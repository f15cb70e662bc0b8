#!/usr/bin/env bash
# The full test suite: a Release build with MPI (-DRL_MPI=ON: the sweeps and
# many-rod runs under mpirun, tests/cli/test_mpi.sh and test_sweep.sh) and an
# ASan+UBSan build without MPI (the default configuration; Open MPI's own
# allocations would flood LeakSanitizer), each through ctest; then the
# robustness tests under valgrind (tools/valgrind.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
jobs=$(nproc)

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DRL_MPI=ON >/dev/null
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure -j"$jobs")

cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DRL_SANITIZE=ON -DRL_NATIVE=ON -DRL_MPI=OFF \
      -DCMAKE_C_FLAGS_DEBUG="-O1 -g" >/dev/null
cmake --build build-asan -j"$jobs"
(cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
   UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
   ctest --output-on-failure -j"$jobs")

tools/valgrind.sh build-valgrind
