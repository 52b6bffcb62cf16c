#!/usr/bin/env bash
# The main job on the bundled sample: ingest, list, extract a range to BVH, report.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$(nproc)" --target mocarc
mkdir -p out
rm -f out/sample.db out/sample.db-wal out/sample.db-shm
set -x
build/mocarc ingest --db out/sample.db --collection sample --tolerance 0.01 samples
build/mocarc ls --db out/sample.db
build/mocarc extract --db out/sample.db cmu/02_01 --frames 100:200 --format bvh -o out/02_01_100-200.bvh
head -n 8 out/02_01_100-200.bvh
build/mocarc report --db out/sample.db
build/mocarc verify --db out/sample.db
