#!/bin/bash
# rodlab.sweep run three ways give one results table, byte for byte:
# serially, as `rodlab run --jobs 3`, as a Slurm job array (its variables
# set by hand, the tasks one after the other) and, when rodlab is built
# with MPI and mpirun is there, over 2 and 3 ranks. Also: failed cases
# (a blow-up, a Lua error) do not stop the others, a second run skips the
# done cases, and rodlab sweep-merge rebuilds the table from the records.
# $1 is the rodlab binary, $2 the source directory.
source "$(dirname "$0")/harness.bash"
src=$(realpath "$2")
sweep=$src/tests/cli/sweep_cases.lua
cd "$tmp"

# mpirun as CI runs it: as root (Open MPI refuses that without these), more
# ranks than cores
if [ "$(id -u)" -eq 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
mpi=0
if command -v mpirun >/dev/null && "$rodlab" -e 'os.exit(rodlab.mpi.built and 0 or 1)'; then mpi=1; fi

# Each way runs in a folder of its own, the sweep always named sw (the
# messages of failed cases name their output files).
# same DIR: DIR/sw.h5 and DIR/sw.csv are those of the serial run.
same() { cmp -s ref.h5 "$1/sw.h5" && cmp -s ref.csv "$1/sw.csv"; }

"$rodlab" run "$sweep" out=sw >out 2>err
status=$?
check "the serial sweep exits 0 despite failed cases" [ $status -eq 0 ]
check "6 cases: 2 done, 4 failed" has out "table sw.h5: 2 done, 0 skipped, 4 failed"
check "a blow-up is a failed case with its message" \
  grep -q '^[0-9]*,a=0.0015_dt=2e-6,0.0015,2e-6,failed,.*unstable' sw.csv
check "a Lua error is a failed case with its message" \
  grep -q '^5,a=9_dt=1e-7,9,1e-7,failed,.*a = 9 is refused' sw.csv
check "the traceback of a failed case goes to stderr" has err "stack traceback"
check "columns: case, name, parameters, status, message, results" \
  grep -qx 'case,name,a,dt,status,message,bend,energy,note,ranks,steps,z_end' sw.csv
check "a done case has its values" grep -q '^1,a=0.0015_dt=1e-7,0.0015,1e-7,done,,.*,n=20,1,50,' sw.csv
check "each case wrote its own output" [ -s sw/a=0.0015_dt=1e-7.h5 ] && [ -s sw/a=0.0035_dt=1e-7.h5 ]
check "the HDF5 table has one dataset per column" \
  bash -c "h5ls sw.h5 | grep -c Dataset | grep -qx 12 || ! command -v h5ls >/dev/null"
cp sw.h5 ref.h5
cp sw.csv ref.csv

"$rodlab" run "$sweep" out=sw >out 2>err
check "a second run skips the done cases, runs the failed ones again" \
  has out "table sw.h5: 0 done, 2 skipped, 4 failed"
check "and keeps their values" bash -c "sed 's/,skipped,/,done,/' sw.csv | cmp -s - ref.csv"

cp sw.h5 resumed.h5
cp sw.csv resumed.csv

mkdir jobs slurm mpi2 mpi3
(cd jobs && "$rodlab" run --jobs 3 "$sweep" out=sw) >out 2>err
status=$?
check "--jobs 3 exits 0" [ $status -eq 0 ]
check "--jobs 3: the same table, byte for byte" same jobs
check "--jobs 3: one table written" [ "$(grep -c '^table' out)" -eq 1 ]
check "--jobs 3: each case ran once" [ "$(grep -c ': case ' out)" -eq 6 ]
check "--jobs 3: no task markers left" [ -z "$(ls -A jobs/sw/.tasks)" ]
(cd jobs && "$rodlab" run --jobs 3 "$sweep" out=sw) >out 2>err
check "--jobs 3 resumed: the done cases skipped, as serially" has out "table sw.h5: 0 done, 2 skipped, 4 failed"
check "--jobs 3 resumed: the same table as the serial resumed one, byte for byte" \
  eval 'cmp -s resumed.h5 jobs/sw.h5 && cmp -s resumed.csv jobs/sw.csv'
(cd jobs && "$rodlab" run --jobs 3 "$sweep" out=sw) >out 2>err
check "--jobs 3 resumed twice: the same table again" \
  eval 'cmp -s resumed.h5 jobs/sw.h5 && cmp -s resumed.csv jobs/sw.csv'

# A resumed sweep takes a record only if it was made by the same script with
# the same parameters: another value of a parameter the sweep does not vary,
# or an edited script, runs every case again.
mkdir stale
(cd stale && "$rodlab" run "$sweep" out=sw) >out 2>err
(cd stale && "$rodlab" run "$sweep" out=sw steps=60) >out 2>err
check "another value of a parameter: nothing skipped" has out "table sw.h5: 2 done, 0 skipped, 4 failed"
check "... saying why the case runs again" \
  has out "case 1/6 a=0.0015_dt=1e-7: its record was made by another version of the script or with other parameters: running it again"
check "... and the results are the new ones" grep -q '^1,a=0.0015_dt=1e-7,0.0015,1e-7,done,,.*,n=20,1,60,' stale/sw.csv
(cd stale && "$rodlab" run "$sweep" out=sw steps=60) >out 2>err
check "the same parameters again: skipped" has out "table sw.h5: 0 done, 2 skipped, 4 failed"
{ cat "$sweep"; echo "-- an edit"; } >stale/edited.lua
(cd stale && "$rodlab" run edited.lua out=sw steps=60) >out 2>err
check "an edited script: nothing skipped" has out "table sw.h5: 2 done, 0 skipped, 4 failed"

# A record that cannot be read (a disk that filled, a crash of the machine)
# is no reason to stop: the case runs again, with a message.
: >"stale/sw/a=0.0015_dt=1e-7.result"
echo "return {" >"stale/sw/a=0.0035_dt=1e-7.result"
(cd stale && "$rodlab" run edited.lua out=sw steps=60) >out 2>err
status=$?
check "empty and malformed records: exit 0, those cases run again" \
  eval '[ $status -eq 0 ] && has out "table sw.h5: 2 done, 0 skipped, 4 failed"'
check "... saying the record is unreadable" \
  has out "case 1/6 a=0.0015_dt=1e-7: its record sw/a=0.0015_dt=1e-7.result is unreadable (the file is empty): running it again"
check "... each" has out "a=0.0035_dt=1e-7: its record sw/a=0.0035_dt=1e-7.result is unreadable ("
: >"stale/sw/a=0.0015_dt=1e-7.result"
(cd stale && "$rodlab" sweep-merge sw) >out 2>err
status=$?
check "sweep-merge: an unreadable record is a missing case, exit 1" \
  eval '[ $status -eq 1 ] && grep -q "^1,a=0.0015_dt=1e-7,.*,missing,its record .*is unreadable" stale/sw.csv'

# Two sweeps on one output at once: the second is refused, naming the first,
# which ends with every case done.
mkdir lock
cat >lock/slow.lua <<'EOF'
local t = rodlab.sweep { output = "lk", params = { k = { 1, 2, 3 } }, run = function(p)
  if p.k == 1 then
    io.open("started", "w"):close()
    for _ = 1, 200 do -- until the test says go, 20 s at most
      if io.open("go") then break end
      os.execute("sleep 0.1")
    end
  end
  return { v = p.k }
end }
if t then print(string.format("table: %d done, %d failed", t.counts.done, t.counts.failed)) end
EOF
(cd lock && exec "$rodlab" run slow.lua) >lock.out 2>lock.err &
first=$!
for _ in $(seq 100); do [ -e lock/started ] && break; sleep 0.1; done
(cd lock && "$rodlab" run slow.lua) >out 2>err
status=$?
check "a second sweep on the same output is refused (exit 1)" [ $status -eq 1 ]
check "... naming the first one's pid" \
  has err "rodlab.sweep: 'lk' is the output of another sweep running now (pid $first)"
(cd lock && "$rodlab" run --jobs 2 slow.lua) >out 2>err
status=$?
check "... also as --jobs 2 (exit 1, each job says why)" \
  eval '[ $status -eq 1 ] && [ "$(grep -c "another sweep running now (pid $first)" err)" -eq 2 ]'
touch lock/go
wait $first
status=$?
check "the first sweep exits 0 with every case done" \
  eval '[ $status -eq 0 ] && grep -q "table: 3 done, 0 failed" lock.out'
check "... and its table says so" eval '[ "$(grep -c ",done," lock/lk.csv)" -eq 3 ]'
(cd lock && "$rodlab" run --jobs 2 slow.lua) >out 2>err
check "once it ended, the output can be resumed, by --jobs too" has out "table: 0 done, 0 failed"

"$rodlab" run --jobs 0 "$sweep" >out 2>err
status=$?
check "--jobs 0 is a bad command line (exit 2)" [ $status -eq 2 ] && has err "'--jobs' needs a number of jobs"

for id in 4 6; do
  SLURM_ARRAY_JOB_ID=99 SLURM_ARRAY_TASK_ID=$id SLURM_ARRAY_TASK_MIN=4 SLURM_ARRAY_TASK_STEP=2 \
    SLURM_ARRAY_TASK_COUNT=2 bash -c "cd slurm && '$rodlab' run '$sweep' out=sw" >"out$id" 2>err
done
lacks() { ! has "$@"; }
check "job array: the first task writes no table" lacks out4 "table sw.h5"
check "job array: the last task writes it, the same" same slurm
SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_MIN=4 SLURM_ARRAY_TASK_STEP=2 SLURM_ARRAY_TASK_COUNT=2 \
  "$rodlab" run "$sweep" out=bad >out 2>err
check "a job array that is not a range is refused" has err "must be a range MIN-MAX[:STEP]"

cd slurm
rm sw.h5 sw.csv
"$rodlab" sweep-merge sw/ >../out 2>../err
cd ..
check "sweep-merge rebuilds the same table" same slurm
rm "slurm/sw/a=9_dt=1e-7.result"
(cd slurm && "$rodlab" sweep-merge sw) >out 2>err
status=$?
check "sweep-merge: a case without a record is missing, exit 1" \
  [ $status -eq 1 ] && grep -q '^5,a=9_dt=1e-7,.*,missing,' slurm/sw.csv
"$rodlab" sweep-merge nothing >out 2>err
check "sweep-merge of no sweep fails with a message" has err "no nothing/sweep.manifest"

"$rodlab" -e 'rodlab.sweep{ output = "x", params = { a = { 1 } }, run = print, retry = 1 }' >out 2>err
check "an unknown key is refused" has err "rodlab.sweep: unknown key 'retry'"
"$rodlab" -e 'rodlab.sweep{ output = "x", cases = { { a = 1 }, { a = 1 } }, run = print }' >out 2>err
check "two cases of one name are refused" has err "cases 1 and 2 have the same name 'a=1'"

# SIGTERM to `run --jobs` (as a batch system sends it) ends every job as it
# would end one run: each case's file closed with its stop reason, no job left
mkdir term
cat >term/long.lua <<'EOF'
rodlab.sweep { output = "lg", params = { k = { 1, 2 } }, run = function(p, out)
  local rod = rodlab.rod { n = 30, ds = 0.1 }
  rod:intrinsic { p.k, 0, 1 }
  local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  sim:run { steps = 100000000, output = out, every = 1000, progress = false }
end }
EOF
(cd term && exec "$rodlab" run --jobs 2 long.lua) >out 2>err &
parent=$!
for _ in $(seq 50); do [ -s term/lg/k=1.h5 ] && [ -s term/lg/k=2.h5 ] && break; sleep 0.2; done
children=$(pgrep -P $parent | tr '\n' ' ')
kill -TERM $parent
for _ in $(seq 100); do kill -0 $parent 2>/dev/null || break; sleep 0.1; done
wait $parent
status=$?
alive=""
for c in $children; do kill -0 "$c" 2>/dev/null && alive="$alive $c"; done
check "SIGTERM to run --jobs: exit 143 (got $status)" [ $status -eq 143 ]
check "... both jobs were running ($children) and none is left ($alive)" \
  [ "$(echo $children | wc -w)" -eq 2 -a -z "$alive" ]
for k in 1 2; do
  check "... case k=$k was interrupted by SIGTERM, its output kept" grep -q "interrupted by SIGTERM at step .*output kept in lg/k=$k.h5" err
  check "... case k=$k's file says why it stopped" \
    "$rodlab" -e "local f = rodlab.open('term/lg/k=$k.h5'); os.exit(f:attrs('/').stop_reason:find('^interrupted by SIGTERM at step') and 0 or 1)"
done

if [ $mpi -eq 1 ]; then
  for k in 2 3; do
    (cd mpi$k && mpirun --oversubscribe -n $k "$rodlab" run "$sweep" out=sw) >out 2>err
    status=$?
    check "mpirun -n $k exits 0" [ $status -eq 0 ]
    check "mpirun -n $k: the same table, byte for byte" same mpi$k
    check "mpirun -n $k: one table, on rank 0" [ "$(grep -c '^table' out)" -eq 1 ]
  done
  check "a case's sim stays on its own rank" grep -q '^1,.*,n=20,1,50,' mpi2/sw.csv
else
  echo "skipped: the MPI runs (rodlab built without -DRL_MPI=ON, or no mpirun)"
fi
finish_checks
