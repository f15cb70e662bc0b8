#!/bin/bash
# The thesis tables as sweeps (scenarios/thesis/table_4_*.lua): Table 4.3
# run serially, as `rodlab run --jobs 2` and, when rodlab is built with MPI
# and mpirun is there, over 2 ranks gives one results table, byte for byte,
# whose step counts (completed + 1) are the published ones
# (lua/rodlab/published.lua; tests/cli/table_check.lua). Also: values=
# restricts the cases, resume=true keeps the done ones, outdir="" writes no
# case files, and a blow-up is a failed case. $1 is the rodlab binary, $2
# the source directory.
source "$(dirname "$0")/harness.bash"
src=$(realpath "$2")
thesis=$src/scenarios/thesis
table_check() { "$rodlab" run "$src/tests/cli/table_check.lua" "$@" >>out 2>>err; }
cd "$tmp"

if [ "$(id -u)" -eq 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
mpi=0
if command -v mpirun >/dev/null && "$rodlab" -e 'os.exit(rodlab.mpi.built and 0 or 1)'; then mpi=1; fi

# Each way runs in a folder of its own, the sweep always runs/table_4_3.
same() { cmp -s serial/runs/table_4_3.h5 "$1/runs/table_4_3.h5" && cmp -s serial/runs/table_4_3.csv "$1/runs/table_4_3.csv"; }

mkdir serial jobs mpi
(cd serial && "$rodlab" run "$thesis/table_4_3.lua") >out 2>err
status=$?
check "Table 4.3 serially exits 0" [ $status -eq 0 ]
check "its results table has the published counts" table_check table=serial/runs/table_4_3.h5 id=table_4_3
check "the standard case: 5405 completed, printed 5406" \
  grep -q '^2,table_4_3_3.5,3.5,done,,.*,energy_below,.*,5405,1,.*,0.0005405,5406,' serial/runs/table_4_3.csv
check "each case wrote its file under the sweep's folder" \
  bash -c 'for v in 1.5 3.5 5.5 9.5 11.5; do [ -s serial/runs/table_4_3/table_4_3_$v.h5 ] || exit 1; done'
check "the rows are printed once" [ "$(grep -c '^table_4_3  a1 = a2 = ' out)" -eq 5 ] && has out "published 5406"
(cd serial && "$rodlab" run "$thesis/table_4_3.lua" values=3.5 dt=2e-7 outdir=other) >out 2>err
fails() { ! "$@"; }
check "the check fails on other counts (dt = 2e-7)" fails table_check table=serial/other/table_4_3.h5 id=table_4_3 values=3.5
check "... naming them" has err "case 1 (a = 3.5): 2703 completed, thesis convention 2704, published 5406"

(cd jobs && "$rodlab" run --jobs 2 "$thesis/table_4_3.lua") >out 2>err
status=$?
check "--jobs 2 exits 0" [ $status -eq 0 ]
check "--jobs 2: the same table, byte for byte" same jobs
check "--jobs 2: the rows printed once, by the process that wrote the table" \
  [ "$(grep -c '^table_4_3  a1 = a2 = ' out)" -eq 5 ]

if [ $mpi -eq 1 ]; then
  (cd mpi && mpirun --oversubscribe -n 2 "$rodlab" run "$thesis/table_4_3.lua") >out 2>err
  status=$?
  check "mpirun -n 2 exits 0" [ $status -eq 0 ]
  check "mpirun -n 2: the same table, byte for byte" same mpi
  check "mpirun -n 2: the rows printed once, by rank 0" [ "$(grep -c '^table_4_3  a1 = a2 = ' out)" -eq 5 ]
else
  echo "skipped: the MPI run (rodlab built without -DRL_MPI=ON, or no mpirun)"
fi

# a subset, another table; resumed; without case files
mkdir sub
(cd sub && "$rodlab" run "$thesis/table_4_4.lua" values=25.5,27.5,37.5) >out 2>err
check "values= runs those cases (Table 4.4)" table_check table=sub/runs/table_4_4.h5 id=table_4_4 values=25.5,27.5,37.5
(cd sub && "$rodlab" run "$thesis/table_4_4.lua" values=25.5,27.5,37.5 resume=true) >out 2>err
check "resume=true skips the done cases and keeps their values" \
  bash -c "[ \$(grep -c ': skipped' '$tmp/out') -eq 3 ] && grep -q '^3,table_4_4_37.5,37.5,skipped,,.*,2071,' sub/runs/table_4_4.csv"
(cd sub && "$rodlab" run "$thesis/table_4_4.lua" values=25.5,27.5,37.5) >out 2>err
check "by default every case runs again" [ "$(grep -c ': done' out)" -eq 3 ]
mkdir none
(cd none && "$rodlab" run "$thesis/table_4_6.lua" values=1.2 outdir="") >out 2>err
check "outdir=\"\": the table in ./table_4_6, no case file" \
  table_check table=none/table_4_6.h5 id=table_4_6 values=1.2
check "... and no HDF5 file of the case" [ -z "$(ls none/table_4_6/*.h5 2>/dev/null)" ]

# a blow-up is a failed case, with its message, and the row says so
(cd none && "$rodlab" run "$thesis/table_4_5.lua" values=0.4 dt=1e-5 outdir=blow) >out 2>err
status=$?
check "a case that blows up fails, the sweep exits 0" [ $status -eq 0 ] && \
  grep -q '^1,table_4_5_0.4,0.4,failed,.*unstable' none/blow/table_4_5.csv
check "... and its row is printed as failed" has out "table_4_5  b1 = b2 = 0.4          failed: sim:run: run went unstable"
finish_checks
