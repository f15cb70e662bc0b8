#!/bin/bash
# The interactive REPL on a terminal, driven by tmux (send-keys and
# capture-pane): prompts, continuation, errors, Ctrl-C at the prompt and
# during a command (a Lua loop and a long sim:step), history, Ctrl-D.
# Skips when tmux is not installed. $1 is the rodlab binary, $2 the source
# directory.
if ! command -v tmux >/dev/null; then
  echo "skipped: tmux not found (Debian package tmux)"
  echo "0 passed, 0 failed"
  exit 0
fi
source "$(dirname "$0")/harness.bash"
tm() { tmux -S "$tmp/socket" "$@"; }
cleanup() { tm kill-server 2>/dev/null; }

screen() { tm capture-pane -p -J -S -500 -t repl 2>/dev/null; }
show_failure() {
  echo "  screen:"
  screen | tail -n 25 | sed 's/^/    /'
}

# shows TEXT: waits (at most 30 s) until the terminal shows TEXT.
shows() {
  local i
  for i in $(seq 300); do
    screen | grep -qF -- "$1" && return 0
    sleep 0.1
  done
  return 1
}
# showsline TEXT: a whole line of the terminal is TEXT (trailing blanks aside).
showsline() {
  local i
  for i in $(seq 300); do
    screen | sed 's/ *$//' | grep -qxF -- "$1" && return 0
    sleep 0.1
  done
  return 1
}
keys() { tm send-keys -t repl "$@"; }
line() { tm send-keys -t repl -l "$1" && tm send-keys -t repl Enter; }

mkdir "$tmp/home"
tm new-session -d -s repl -x 150 -y 40 \
  "cd '$tmp' && HOME='$tmp/home' '$rodlab'; echo \"exit status \$?\" >'$tmp/exit'"

check "banner names rodlab and Lua" shows "Ctrl-D exits"
check "prompt 'rodlab> '" shows "rodlab> "

line "6 * 7"
check "an expression prints its value" showsline "42"

line "for i = 1, 2 do"
check "an incomplete statement gets the prompt 'rodlab>> '" shows "rodlab>> "
line "print('loop ' .. i) end"
check "the continued statement runs" eval 'showsline "loop 1" && showsline "loop 2"'

line "error('deliberate')"
check "an error prints its message" showsline "stdin:1: deliberate"
check "an error prints a traceback" shows "stack traceback:"
line "print('still ' .. 'here')"
check "the session goes on after an error" showsline "still here"

keys "half a line"
sleep 0.3
keys C-c
line "print('fresh ' .. 'prompt')"
check "Ctrl-C at the prompt abandons the line and gives a fresh prompt" showsline "fresh prompt"

line "if true then"
shows "rodlab>> " >/dev/null
keys C-c
line "print('after ' .. 'cancel')"
check "Ctrl-C at the continuation prompt drops the statement" showsline "after cancel"

line "while true do end"
sleep 0.5
keys C-c
check "Ctrl-C interrupts a Lua loop" shows "interrupted!"
line "print('alive ' .. 'after loop')"
check "the session goes on after the interrupt" showsline "alive after loop"

line "r = rodlab.rod{ n = 100, ds = 0.1 }; s = rodlab.sim{ rods = { r }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }"
line "s:step(1000000000)"
sleep 1
keys C-c
check "Ctrl-C interrupts a long sim:step" shows "sim:step: interrupted"
line "print('steps ' .. tostring(s.steps > 0 and s.steps < 1000000000))"
check "the sim stopped part way and the session goes on" showsline "steps true"

keys "string.for" Tab
sleep 0.3
line "('completed %d', 1)"
check "Tab completes a field of a table" showsline "completed 1"
keys "#r:posi" Tab
sleep 0.3
line "()"
check "Tab completes a method of a rod" showsline "100"

keys "print('len ' .. r.len" Tab
sleep 0.3
line ")"
check "Tab completes a field that C computes (rod.length)" showsline "len 9.9"
keys "print('t ' .. s.st" Tab Tab
sleep 0.3
check "Tab lists the field and the method (sim.steps, sim.step)" eval 'screen | grep -q "s\.step  *s\.steps"'
keys "eps)" Enter
sleep 0.3

line "print('history ' .. 'one')"
showsline "history one" >/dev/null
keys Up
sleep 0.3
keys Enter
check "Up recalls the previous line" eval '[ "$(screen | sed "s/ *$//" | grep -cxF "history one")" -eq 2 ]'

keys C-d
for i in $(seq 300); do [ -e "$tmp/exit" ] && break; sleep 0.1; done
check "Ctrl-D ends the REPL with exit status 0" grep -qx "exit status 0" "$tmp/exit"
check "the history file keeps the lines" grep -qxF "print('history ' .. 'one')" "$tmp/home/.rodlab_history"

finish_checks
