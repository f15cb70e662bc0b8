#!/bin/bash
# A clone is all there is: no file of the project cites or reads the
# session folder ../shared or its thesis-simulations.md (the thesis is cited by its title, section and
# table numbers; data it gives is copied into the project). $2 is the
# source directory.
source "$(dirname "$0")/harness.bash"
src=$(realpath "$2")
self=tests/cli/$(basename "$0")

# refs DIR: the lines under DIR's project files that name ../shared.
refs() {
  (cd "$1" && grep -rnIs --exclude-dir=.git -e '\.\./shared' -e 'thesis-simulations\.md' -- src lua scenarios tools docs tests \
     bench cmake README.md CMakeLists.txt) | grep -v "^$self:"
}

refs "$src" >"$tmp/out"
check "no file refers to ../shared" test ! -s "$tmp/out"

# The check itself: a citation of ../shared is found.
mkdir -p "$tmp/tree/docs"
echo 'values of ../shared/spec/x.md' >"$tmp/tree/docs/a.md"
refs "$tmp/tree" >"$tmp/err"
check "... a citation is found" has err "docs/a.md:1:"
finish_checks
