#!/bin/bash
# rodlab run --sandbox: no shell, no native code, no debug library, files
# only under the working directory; a scenario still runs. $1 is the rodlab
# binary, $2 the source directory.
source "$(dirname "$0")/harness.bash"

mkdir -p "$tmp/work/sub" "$tmp/outside" "$tmp/other"
cd "$tmp/work"
# an output file outside, for sim:restore to read
"$rodlab" -e 'local sim = rodlab.sim{ rods = { rodlab.rod{ n = 5, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  sim:run{ steps = 1, output = rodlab.arg("dir") .. "/r.h5", progress = false }' dir="$tmp/other" >/dev/null 2>&1
[ -s "$tmp/other/r.h5" ] || echo "FAILED: the file outside for sim:restore was not made"
echo secret >"$tmp/outside/secret.txt"
ln -s "$tmp/outside/secret.txt" link
ln -s "$tmp/outside/new.txt" dangling
ln -s "$tmp/outside" linkdir

# try NAME CODE: one line "NAME ok" or "NAME refused: message" per attempt.
cat >probe.lua <<'EOF'
local function try(name, f)
  local ok, res = pcall(f)
  print(name .. (ok and res ~= nil and " ok" or " refused: " .. tostring(res)))
end
try("os.execute", function() return os.execute("echo RAN A SHELL") end)
try("io.popen", function() return io.popen("echo RAN A SHELL") end)
try("package.loadlib", function() return package.loadlib("libc.so.6", "system") end)
try("require of a C module", function() return require("probe_native") end)
try("a binary chunk", function() return load(string.dump(function() return 1 end)) end)
try("debug.getupvalue", function() return debug.getupvalue(io.open, 1) end)
try("require debug", function() return require("debug").getregistry end)
for _, path in ipairs{ "ABS", "../outside/secret.txt", "link", "linkdir/secret.txt",
                       "sub/../../outside/secret.txt" } do
  path = path:gsub("ABS", rodlab.arg("outside") .. "/secret.txt")
  try("read " .. path, function() return io.open(path) end)
end
try("write dangling", function() return io.open("dangling", "w") end)
try("io.lines", function() return io.lines(rodlab.arg("outside") .. "/secret.txt") end)
try("dofile", function() return dofile(rodlab.arg("outside") .. "/secret.txt") end)
try("os.remove", function() return os.remove(rodlab.arg("outside") .. "/secret.txt") end)
try("os.rename", function() return os.rename("probe.lua", rodlab.arg("outside") .. "/x") end)
try("os.tmpname", function() return os.tmpname() end)
try("rodlab.mkdir", function() return rodlab.mkdir(rodlab.arg("outside") .. "/made") end)
try("rodlab.open", function() return rodlab.open(rodlab.arg("outside") .. "/secret.txt") end)
local sim = rodlab.sim{ rods = { rodlab.rod{ n = 5, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
try("sim:run output", function()
  return sim:run{ steps = 1, output = rodlab.arg("outside") .. "/run.h5", progress = false }
end)
try("sim:run output via a link", function()
  return sim:run{ steps = 1, output = "linkdir/run.h5", progress = false }
end)
local col = { { name = "a", values = { 1 } } }
try("write_table absolute", function() return rodlab.write_table(rodlab.arg("outside") .. "/t.h5", col) end)
try("write_table ..", function() return rodlab.write_table("../outside/t.h5", col) end)
try("write_table via a link", function() return rodlab.write_table("linkdir/t.h5", col) end)
try("with_scenario", function()
  return rodlab.with_scenario(rodlab.arg("outside") .. "/secret.txt", function()
    return sim:run{ steps = 1, output = "leak.h5", progress = false } -- the secret as its scenario
  end)
end)
try("sim:restore", function() return sim:restore(rodlab.arg("other") .. "/r.h5") end)
try("rodlab.check_path", function()
  local p, msg = rodlab.check_path("../outside/x")
  return p or error(msg, 0)
end)
-- a NUL byte in a name: the C library would open the part before it
for name, f in pairs{
  ["io.open"] = function(p) return io.open(p, "w") end,
  ["rodlab.open"] = function(p) return rodlab.open(p) end,
  ["rodlab.mkdir"] = function(p) return rodlab.mkdir(p) end,
  ["write_table"] = function(p) return rodlab.write_table(p, col) end,
  ["with_scenario"] = function(p) return rodlab.with_scenario(p, function() return true end) end,
  ["sim:restore"] = function(p) return sim:restore(p) end,
  ["sim:run output"] = function(p) return sim:run{ steps = 1, output = p, progress = false } end,
} do
  try("NUL " .. name, function() return f("nul_" .. name:gsub("%W", "_") .. ".h5\0.x") end)
end
-- what stays allowed
try("write here", function() local f = assert(io.open("sub/new.txt", "w")) f:write("x") f:close() return true end)
try("mkdir here", function() return rodlab.mkdir("sub/a/b") end)
try("run here", function() return sim:run{ steps = 1, output = "sub/a/b/run.h5", progress = false } end)
try("read back", function() return rodlab.open("sub/a/b/run.h5"):records() end)
try("plot output", function()
  return require("rodlab.plot").energy("sub/a/b/run.h5", rodlab.arg("outside") .. "/e.png")
end)
try("restore here", function() return sim:restore("sub/a/b/run.h5") end)
try("write_table here", function() return rodlab.write_table("sub/t.h5", col) end)
try("with_scenario here", function() return rodlab.with_scenario("probe.lua", function() return true end) end)
try("require rodlab's library", function() return require("rodlab.analysis") end)
try("a text chunk", function() return load("return 1")() end)
try("debug.traceback", function() return debug.traceback("x") end)
EOF

# a C module on LUA_CPATH, which a plain run loads
printf '#include <stdio.h>\nint luaopen_probe_native(void *L) { puts("RAN NATIVE CODE"); return 0; }\n' >native.c
cc -shared -fPIC -o probe_native.so native.c 2>/dev/null || echo "skipped: no C compiler for the native module"
export LUA_CPATH="$tmp/work/?.so"
"$rodlab" run --sandbox probe.lua outside="$tmp/outside" other="$tmp/other" >"$tmp/out" 2>"$tmp/err"
status=$?
check "the probe runs" test "$status" -eq 0
check "no shell ran" eval '! has out "RAN A SHELL"'
for name in os.execute io.popen package.loadlib; do
  check "$name is refused" has out "$name refused: probe.lua:"
done
check "no C module is loaded" eval 'has out "require of a C module refused" && ! has out "RAN NATIVE CODE"'
check "no binary chunk is loaded" has out "a binary chunk refused: nil"
check "no debug library" eval 'has out "debug.getupvalue refused" && has out "require debug refused: nil"'
for path in "$tmp/outside/secret.txt" ../outside/secret.txt link linkdir/secret.txt \
            sub/../../outside/secret.txt; do
  check "reading $path is refused" has out "read $path refused: probe.lua:"
done
check "the message says why" has out "is outside the working directory (rodlab run --sandbox)"
for name in "write dangling" io.lines dofile os.remove os.rename os.tmpname rodlab.mkdir \
            rodlab.open "sim:run output" "sim:run output via a link"; do
  check "$name is refused" has out "$name refused: "
done
# the one path gate: each of rodlab's entry points that takes a file name
for entry in "write_table absolute" "write_table .." "write_table via a link" with_scenario \
            sim:restore; do
  check "$entry is refused by the path gate" \
    eval 'grep -q "^$entry refused: probe.lua:[0-9]*: .*is outside the working directory (rodlab run --sandbox)" "$tmp/out"'
done
check "plot.energy's output is refused by the path gate" \
  has out "plot output refused: plot.energy: output '$tmp/outside/e.png' is outside the working directory"
check "rodlab.check_path says no, and why" \
  has out "rodlab.check_path refused: '../outside/x' is outside the working directory (rodlab run --sandbox)"
check "no secret was read into a scenario" test ! -e leak.h5
for entry in io.open rodlab.open rodlab.mkdir write_table with_scenario sim:restore "sim:run output"; do
  check "a name with a NUL byte is refused: $entry" \
    eval 'grep -q "^NUL $entry refused: probe.lua:[0-9]*: .*holds a NUL byte" "$tmp/out"'
done
check "no file of the name before the NUL was made" eval '[ -z "$(ls | grep ^nul_)" ]'
check "nothing was written outside" eval '[ "$(ls "$tmp/outside")" = secret.txt ]'
for name in "write here" "mkdir here" "run here" "read back" "restore here" "write_table here" \
            "with_scenario here" "require rodlab's library" "a text chunk" "debug.traceback"; do
  check "$name works" has out "$name ok"
done

"$rodlab" run --sandbox "$2/scenarios/default.lua" out=default.h5 >"$tmp/out" 2>"$tmp/err"
check "a scenario runs in the sandbox" eval 'test $? -eq 0 && has out "wrote default.h5" && test -s default.h5'
"$rodlab" --sandbox -e 'print(pcall(os.execute, "true"))' >"$tmp/out" 2>"$tmp/err"
check "--sandbox before -e" has out "false"
"$rodlab" run probe.lua outside="$tmp/outside" other="$tmp/other" >"$tmp/out" 2>"$tmp/err"
check "without --sandbox the same probe reads outside" has out "read link ok"
[ -e probe_native.so ] && check "... and loads the C module" has out "RAN NATIVE CODE"
check "... and restores from outside" has out "sim:restore ok"
for entry in rodlab.open rodlab.mkdir write_table with_scenario sim:restore "sim:run output"; do
  check "... but refuses a name with a NUL byte: $entry" \
    eval 'grep -q "^NUL $entry refused: probe.lua:[0-9]*: .*NUL byte" "$tmp/out"'
done
check "... and makes no file of the name before the NUL (but Lua's own io.open)" \
  eval '[ "$(ls | grep ^nul_)" = nul_io_open.h5 ]'

finish_checks
