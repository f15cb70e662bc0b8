#!/bin/bash
# ParaView reads the .xdmf sidecar of a real run (two rods: the default
# scenario's relaxing helix and a tethered straight rod) with its default
# reader: pvpython under xvfb-run checks the time steps, points, arrays and
# last positions against the .h5 and renders the rods as tubes into
# test_paraview.png (in the working directory). tools/install-deps.sh installs
# ParaView and xvfb; without pvpython or xvfb-run the test fails under CI
# (CI=true) and is skipped with a message elsewhere. $1 is the rodlab binary,
# $2 the source directory.
source "$(dirname "$0")/harness.bash"
out_png="$PWD/test_paraview.png"
src=$(realpath "$2")

if ! command -v pvpython >/dev/null || ! command -v xvfb-run >/dev/null; then
  if [ "${CI:-}" = true ]; then
    check "pvpython and xvfb-run are installed (tools/install-deps.sh)" false
  else
    echo "skipped: ParaView check (no pvpython/xvfb-run: tools/install-deps.sh installs paraview and xvfb)"
  fi
  finish_checks
  exit
fi

cd "$tmp"
cat >run.lua <<'LUA'
local helix = rodlab.rod{ n = 100, ds = 0.1 }
helix:intrinsic{ 1, 0, math.pi / 2 }
local points, frames = {}, {}
for k = 1, 30 do
  points[k], frames[k] = { 3, 0, 0.1 * (k - 1) }, { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }
end
local straight = rodlab.rod{ ds = 0.1, points = points, frames = frames }
straight:tether{ node = 1, stiffness = 0.5, anchor = { 3.5, 0, 0 } }
local sim = rodlab.sim{ rods = { helix, straight }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
sim:run{ steps = 6000, output = "run.h5", every = 300, progress = false }
local f = rodlab.open("run.h5")
local out = assert(io.open("expected.txt", "w"))
out:write("times ", table.concat(f:read("/time"), " "), "\n")
out:write("npoints 130\nncells 2\nlast")
for r = 1, 2 do
  local x = f:read("/rod" .. r .. "/positions")
  for _, node in ipairs(x[#x]) do out:write(string.format(" %.17g %.17g %.17g", node[1], node[2], node[3])) end
end
out:write("\n")
out:close()
LUA
"$rodlab" run run.lua >"$tmp/out" 2>"$tmp/err"
check "the run wrote run.h5 and run.xdmf" test -s run.h5 -a -s run.xdmf -a -s expected.txt
# the absolute path: ParaView 5.11's Xdmf3 reader misplaces the .h5 of a bare
# relative .xdmf name
# a server number of its own (xvfb-run -a races with other Xvfb on a shared
# machine), and again if the X server was lost
for attempt in 1 2 3; do
  timeout 300 xvfb-run -n $((100 + RANDOM % 800)) -s "-screen 0 1280x1024x24" \
    pvpython "$src/tests/paraview/check_xdmf.py" "$tmp/run.xdmf" "$tmp/expected.txt" \
    "$out_png" >"$tmp/pv" 2>"$tmp/pverr"
  status=$?
  grep -qE "bad X server connection|Xvfb failed|GLXBadContext" "$tmp/pverr" || break
  echo "the X server was lost (attempt $attempt)"
done
grep -E "^(ok|FAILED):" "$tmp/pv"
show_failure() { grep -v "^ *[0-9]* *0x" "$tmp/pverr" | tail -15; }
check "pvpython read the file as rodlab.open does, and rendered it" test "$status" -eq 0
finish_checks
