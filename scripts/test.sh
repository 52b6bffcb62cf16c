#!/usr/bin/env bash
# Sets up the dependencies, builds mocarc and runs the whole test suite through CTest, then the
# fuzz smoke (scripts/fuzz.sh: every fuzz target's corpus and regressions replayed, then a fixed
# number of runs with a fixed seed).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
scripts/fuzz.sh smoke
