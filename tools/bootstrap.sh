#!/usr/bin/env bash
# Install what is missing, build, and run the default scenario (thesis 4.1:
# a free straight rod relaxing to its helix).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
mkdir -p runs
exec build/rodlab run scenarios/default.lua out=runs/default.h5
