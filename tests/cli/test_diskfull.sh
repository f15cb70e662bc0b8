#!/bin/bash
# A full disk: integrity_run.lua (300 records, about 1.5 MB of HDF5 and as much
# XDMF) writes onto tmpfs mounts of 12 sizes, from one too small for the
# file's skeleton to one that holds everything, so that the space runs out
# while the file is made, in every part of the run, and while the .xdmf is
# written. Each time: a run that could not write its records fails with a
# message naming the file and the cause (exit status 1), one that could
# succeeds even if its .xdmf could not be written (a warning); the file is
# absent or has records equal, bit for bit, to those of a reference run on
# the normal disk; a .xdmf is whole and describes no record the file lacks;
# no .part file is left. Then a sweep on a disk with room for 0 to 3 small
# files: it fails with the file and the cause, leaves no empty or partial
# record, and once there is room a second run completes every case.
# Needs root (mount); skipped otherwise.
# $1 is the rodlab binary, $2 the source directory.
source "$(dirname "$0")/harness.bash"
src=$(realpath "$2")
run="$src/tests/cli/integrity_run.lua" checker="$src/tests/cli/integrity_check.lua"
mnt="$tmp/mnt"
cleanup() { mountpoint -q "$mnt" 2>/dev/null && umount "$mnt"; }
cd "$tmp"
mkdir "$mnt"
if [ "$(id -u)" -ne 0 ] || ! mount -t tmpfs -o size=64k tmpfs "$mnt" 2>/dev/null; then
  echo "skipped: the full-disk test mounts a small tmpfs, which needs root"
  finish_checks
  exit
fi
umount "$mnt"

"$rodlab" run "$run" steps=300 out=ref.h5 >/dev/null 2>"$tmp/err"
check "the reference run" test -s ref.h5
for size in 16 48 96 192 320 512 768 1024 1280 1600 2300 4000; do
  mount -t tmpfs -o size=${size}k tmpfs "$mnt"
  "$rodlab" run "$run" steps=300 out="$mnt/run.h5" >"$tmp/out" 2>"$tmp/err"
  status=$?
  result=$("$rodlab" run "$checker" ref=ref.h5 file="$mnt/run.h5" 2>&1)
  echo "${size} KiB: exit status $status, $result"
  if [ "$status" -eq 0 ]; then
    check "$size KiB: a run that succeeded has all its records" test "$result" = "records 301"
    if [ ! -e "$mnt/run.xdmf" ]; then
      check "$size KiB: ... and says why it has no .xdmf" has err "warning: cannot write"
    fi
  else
    check "$size KiB: the run failed with the cause and the file (exit 1)" \
      eval 'test "$status" -eq 1 && has err "No space left on device" && has err "$mnt/run.h5"'
    check "$size KiB: the file is absent or its records are complete" \
      eval 'test "$result" = none || test "${result#records }" != "$result"'
    if [ "$result" != none ]; then
      reason=$("$rodlab" -e "print(rodlab.open('$mnt/run.h5'):attrs('/').stop_reason)" 2>&1)
      check "$size KiB: its attributes were left alone (stop_reason $reason)" test "$reason" = running
    fi
  fi
  check "$size KiB: no .part file left" eval '! ls "$mnt" | grep -q "\.part$"'
  umount "$mnt"
done

cat >fullsweep.lua <<'EOF'
local t = rodlab.sweep { output = rodlab.arg("out"), params = { k = { 1, 2, 3, 4 } },
                         run = function(p) return { v = p.k } end }
if t then print(string.format("table: %d done, %d skipped", t.counts.done, t.counts.skipped)) end
EOF
for room in 0 1 2 3; do
  mount -t tmpfs -o size=128k tmpfs "$mnt"
  dd if=/dev/zero of="$mnt/fill" bs=4k >/dev/null 2>&1 # until the disk is full
  truncate -s "-$((4 * room))k" "$mnt/fill"
  "$rodlab" run fullsweep.lua out="$mnt/sw" >"$tmp/out" 2>"$tmp/err"
  status=$?
  check "sweep, room for $room files: exit 1, naming the file and the cause" \
    eval 'test "$status" -eq 1 && has err "No space left on device" && has err "$mnt/sw"'
  check "... no empty or partial record left" \
    eval '! find "$mnt" -name "*.result*" -size -1 | grep -q . && ! find "$mnt" -name "*.tmp*" | grep -q .'
  rm "$mnt/fill"
  "$rodlab" run fullsweep.lua out="$mnt/sw" >"$tmp/out" 2>"$tmp/err"
  status=$?
  check "... with room, the second run completes every case" \
    eval 'test "$status" -eq 0 && has out "table: " && [ "$(grep -c ",done,\|,skipped," "$mnt/sw.csv")" -eq 4 ]'
  umount "$mnt"
done
finish_checks
