#!/bin/sh
# The measurements of docs/SCALING.md: bench/scaling.lua on 1 and 2 MPI
# ranks with 1 and 2 threads each. tools/scaling.sh [BUILD_DIR] (default
# build, configured with -DRL_MPI=ON); about 3 minutes on 2 idle cores.
set -eu
src=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$src/build"}
rodlab="$build/rodlab"
"$rodlab" -e 'os.exit(rodlab.mpi.built and 0 or 1)' ||
  { echo "scaling.sh: $rodlab is built without -DRL_MPI=ON" >&2; exit 1; }
if [ "$(id -u)" -eq 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
bench="$src/bench/scaling.lua"
run() { # ranks threads rods n steps
  mpirun --oversubscribe -n "$1" "$rodlab" run "$bench" threads="$2" rods="$3" n="$4" steps="$5"
}
uptime
echo "strong: 64 filaments x 100 nodes"
for rt in "1 1" "1 2" "2 1" "2 2"; do set -- $rt; run "$1" "$2" 64 100 10; done
echo "weak: pairs per core constant (3200 nodes on 1 core, 4500 on 2, 6400 on 4)"
run 1 1 32 100 20
run 1 2 45 100 10
run 2 1 45 100 10
run 2 2 64 100 10
echo "small: the fixed cost of an evaluation"
for rt in "1 1" "2 1"; do set -- $rt; run "$1" "$2" 1 100 2000; run "$1" "$2" 10 100 200; done
uptime
