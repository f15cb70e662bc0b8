# Sourced by the tests/cli/*.sh scripts: $1 is the rodlab binary.
# Gives $rodlab, a scratch directory $tmp (removed at exit, after the
# script's own `cleanup`, if it defines one), check, has, and finish_checks.
set -u
rodlab=$(realpath "$1")
tmp=$(mktemp -d)
trap 'declare -F cleanup >/dev/null && cleanup; rm -rf "$tmp"' EXIT
passed=0 failed=0

# What a failed check shows; a script may redefine it.
show_failure() {
  echo "  stdout: $(head -c 600 "$tmp/out" 2>/dev/null)"
  echo "  stderr: $(head -c 600 "$tmp/err" 2>/dev/null)"
}

# check NAME CONDITION...: one line per check.
check() {
  local name=$1
  shift
  if "$@"; then
    passed=$((passed + 1))
    echo "ok: $name"
  else
    failed=$((failed + 1))
    echo "FAILED: $name"
    show_failure
  fi
}

# has FILE TEXT: $tmp/FILE contains TEXT.
has() { grep -qF -- "$2" "$tmp/$1"; }

# The closing line ctest's log and CI read; the exit status.
finish_checks() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
