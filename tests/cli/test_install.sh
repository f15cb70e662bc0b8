#!/bin/bash
# cmake --install: the installed program finds its Lua library under the
# install prefix, and no search path reaches into the working directory.
# $1 is the rodlab binary (in the build directory), $2 the source directory.
source "$(dirname "$0")/harness.bash"

build=$(dirname "$rodlab")
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/out" 2>"$tmp/err"
check "cmake --install succeeds" test $? -eq 0
check "it installs the program" test -x "$prefix/bin/rodlab"
check "it installs the Lua library under share/rodlab" test -f "$prefix/share/rodlab/lua/rodlab/plot.lua"
check "it installs the scenarios" test -f "$prefix/share/rodlab/scenarios/default.lua"

mkdir -p "$tmp/work" && cd "$tmp/work"
where=$(env -u RODLAB_LUA_PATH "$prefix/bin/rodlab" -e 'print(package.searchpath("rodlab.plot", package.path))' 2>&1)
check "the installed program's Lua library is the installed one ($where)" \
  test "$where" = "$prefix/bin/../share/rodlab/lua/rodlab/plot.lua"

echo 'help(rodlab.sim)' | env -u RODLAB_LUA_PATH "$prefix/bin/rodlab" >"$tmp/out" 2>&1
check "the installed REPL's help reads the installed docs" has out "rodlab.sim{ rods = { rod, ... }"

# Code in the working directory is not picked up unless asked for.
echo 'print("RAN FROM CWD")' >evil.lua
echo 'print("RAN FROM CWD")' >plot.lua
mkdir -p rodlab/cmd && echo 'print("RAN FROM CWD")' >rodlab/cmd/evil.lua
env -u LUA_PATH -u LUA_PATH_5_4 "$rodlab" -e 'print(pcall(require, "evil"))' >"$tmp/out" 2>&1
check "require does not load ./evil.lua" eval '! has out "RAN FROM CWD"'
env -u LUA_PATH -u LUA_PATH_5_4 "$rodlab" evil >"$tmp/out" 2>&1
check "'rodlab evil' does not run ./rodlab/cmd/evil.lua" eval '! has out "RAN FROM CWD"'
env -u LUA_PATH -u LUA_PATH_5_4 "$rodlab" -e 'print(package.path, package.cpath)' >"$tmp/out" 2>&1
check "no ./ entry in package.path or cpath" eval '! grep -q "\./?" "$tmp/out"'
LUA_PATH='./?.lua' "$rodlab" -e 'require "evil"' >"$tmp/out" 2>&1
check "LUA_PATH asking for ./ is honoured" has out "RAN FROM CWD"

finish_checks
