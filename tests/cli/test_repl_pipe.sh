#!/bin/bash
# The REPL driven through a pipe: expressions print their value, incomplete
# statements continue, an error does not end the session, no prompts are
# written. $1 is the rodlab binary, $2 the source directory.
source "$(dirname "$0")/harness.bash"

# input LINE...: the lines the next repl reads on its stdin.
input() { printf '%s\n' "$@" >"$tmp/in"; }
# repl ARGS...: runs rodlab with stdin from the input file (a pipe, not a
# terminal), keeping stdout, stderr and the exit status.
repl() {
  cat "$tmp/in" | "$rodlab" "$@" >"$tmp/out" 2>"$tmp/err"
  status=${PIPESTATUS[1]}
}

# line N TEXT: line N of stdout is exactly TEXT.
line() { [ "$(sed -n "$1p" "$tmp/out")" = "$2" ]; }

cd "$tmp"

input 'print(1+1)'
repl
check "echo 'print(1+1)' | rodlab exits 0" test "$status" -eq 0
check "... and prints 2, without a prompt" eval '[ "$(cat "$tmp/out")" = 2 ]'

input '1 + 2' '"a", 2^10' '=math.pi > 3'
repl
check "expressions print their values" eval 'line 1 3 && line 2 "a	1024.0" && line 3 true'

input 'local s = 0' 'for i = 1, 4 do' '  s = s + i' 'end' 'total = 0' \
              'for i = 1, 4 do' 'total = total + i' 'end' 'total'
repl
check "an incomplete statement continues on the next lines" line 1 10

input 'function f(x)' '  return x * 3' 'end' 'print(f(' '5' '))'
repl
check "a call spread over lines" line 1 15

input 'x = 7' 'error("first")' 'nosuch.field = 1' 'x * 6'
repl
check "errors do not end the session" line 1 42
check "an error prints its message" has err "stdin:1: first"
check "an error prints a traceback" has err "stack traceback:"
check "the second error is reported too" has err "attempt to index a nil value (global 'nosuch')"
check "a session with errors exits 1 on a pipe" test "$status" -eq 1

input 'x = = 1' 'print("after")'
repl
check "a syntax error is reported and the session goes on" \
  eval 'has err "stdin:1:" && line 1 after'

input 'for i = 1, 2 do'
repl
check "input ending inside a statement reports <eof>" has err "near <eof>"

input 'r = rodlab.rod{ n = 5, ds = 0.1 }' 'type(r)' '#r:positions()'
repl
check "rodlab is loaded in the REPL" eval 'line 1 userdata && line 2 5'

printf '%s\n' 'print(k, rodlab.arg("k", 0))' >"$tmp/script.lua"
input 'print("repl", k2)'
repl -i "$tmp/script.lua"
check "-i runs the script, then the REPL" eval 'line 1 "nil	0" && line 2 "repl	nil"'
printf '%s\n' 'k2 = rodlab.arg("k", 0) * 2' >"$tmp/script.lua"
input 'k2'
repl -i "$tmp/script.lua" k=21
check "-i keeps the script's globals and parameters" eval 'test "$status" -eq 0 && line 1 42'

cat >"$tmp/locals.lua" <<'EOF'
local rod = rodlab.rod{ n = 5, ds = 0.1 }
local sim = rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
sim:step(rodlab.arg("steps", 2))
local n = 1
local n = 2
if rodlab.arg("fail", false) then local where = "inside"; error("failed here") end
local after = "end"
EOF
input 'sim.steps, rod.n, n, after'
repl -i "$tmp/locals.lua" steps=3
check "-i: the script's locals are globals in the REPL" eval 'test "$status" -eq 0 && line 1 "3	5	2	end"'
check "-i says which locals it kept" has err "the script's locals are globals: after, n, rod, sim"
input 'sim.steps, where, after' 'print("still here")'
repl -i "$tmp/locals.lua" fail=true
check "-i: after an error the REPL opens, with the locals at the error" \
  eval 'line 1 "2	inside	nil" && line 2 "still here"'
check "... after printing the error" eval 'has err "locals.lua:6: failed here" && has err "the REPL after the error"'
check "... and the exit status is the script's" test "$status" -eq 1

input 'rod = rodlab.rod{ n = 5, ds = 0.1 }' 'rod:moduli()' '{ 1, "two", { x = 3 } }' 'rod'
repl
check "tables print as tables" \
  eval 'line 1 "{ a1 = 0.0035, a2 = 0.0035, a3 = 0.0035, b1 = 0.8, b2 = 0.8, b3 = 0.8 }" && line 2 "{ 1, \"two\", { x = 3 } }"'
check "objects print as tostring does" eval 'line 3 "rodlab.rod: 5 nodes, ds = 0.1, Omega = (0, 0, 0), 0 tether(s)"'

input 'help(rodlab.sim)' 'help' 'help("sim.t")'
repl
check "help(rodlab.sim) prints the documented signature" \
  has out "rodlab.sim{ rods = { rod, ... }, mu = MU, eps = EPS, dt = DT [, threads = N]"
check "help alone lists the topics" has out "help(x) or help(\"name\") shows the signature"
check "help of a field" has out '`sim.t` (s)'

input 'print("x")'
repl repl
check "'rodlab repl' reads the pipe too" eval 'test "$status" -eq 0 && line 1 x'

finish_checks
