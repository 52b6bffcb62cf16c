#!/usr/bin/env bash
# Sets up the dependencies, builds mocarc and runs the whole test suite through CTest (with a
# throwaway PostgreSQL cluster, MOCARC_TEST_POSTGRES_URI), then the fuzz smoke (scripts/fuzz.sh:
# every fuzz target's corpus and regressions replayed, then a fixed number of runs with a fixed
# seed).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"
# A throwaway PostgreSQL cluster for the PostgreSQL backend's tests (scripts/pg_cluster.sh), removed
# on exit whether or not the tests pass. Under /tmp: the socket path must be short, and reachable
# by the postgres user when running as root. Its directory is exported too, for a test that
# would restart it (scripts/pg_cluster.sh restart); tests that restart a server while others run
# make their own cluster instead.
pgdir="$(mktemp -d /tmp/mocarc-pg.XXXXXX)"
trap 'scripts/pg_cluster.sh stop "$pgdir"' EXIT
MOCARC_TEST_POSTGRES_URI="$(scripts/pg_cluster.sh start "$pgdir")"
MOCARC_TEST_POSTGRES_DIR="$pgdir"
export MOCARC_TEST_POSTGRES_URI MOCARC_TEST_POSTGRES_DIR
ctest --test-dir build --output-on-failure -j"$(nproc)"
scripts/fuzz.sh smoke
