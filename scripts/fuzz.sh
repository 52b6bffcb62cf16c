#!/usr/bin/env bash
# The libFuzzer targets of fuzz/ (docs/fuzzing.md), built with clang-14, ASan and UBSan in
# build-fuzz/.
#   scripts/fuzz.sh build                 configure and build every target
#   scripts/fuzz.sh smoke                 (CI) replay every target's committed corpus and
#                                         regression inputs, then a fixed number of runs with a
#                                         fixed seed; any crash fails
#   scripts/fuzz.sh run NAME SECONDS      fuzz one target (nice 19, one process), then merge what
#                                         it found into fuzz/corpus/NAME, minimised; crashes go to
#                                         fuzz/findings/ (not committed: fix, then move the input
#                                         to fuzz/regressions/NAME)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${MOCARC_FUZZ_BUILD:-build-fuzz}
smoke_runs=${MOCARC_FUZZ_SMOKE_RUNS:-500}

configure_and_build() {
  if [ ! -f "$build/CMakeCache.txt" ]; then
    launcher=()
    command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMOCARC_FUZZ=ON \
      -DMOCARC_BUILD_TESTS=OFF "${launcher[@]}" > /dev/null
  fi
  cmake --build "$build" -j"$(nproc)" --target fuzz
}

targets() {
  for source in fuzz/*_fuzz.cpp; do basename "$source" .cpp; done
}

# The options every run of NAME takes: its dictionary, and bounds that keep one input cheap.
options() {
  local name=$1
  # Text inputs past 8 kB add length, not structure, and slow every run.
  local max_len=65536
  [ -f "fuzz/dict/$name.dict" ] && max_len=8192
  # Wall-clock limit per input, generous: a loaded machine makes a slow round trip slower still.
  local opts=(-timeout=120 -rss_limit_mb=2048 -max_len=$max_len)
  [ -f "fuzz/dict/$name.dict" ] && opts+=("-dict=fuzz/dict/$name.dict")
  printf '%s\n' "${opts[@]}"
}

inputs_of() {
  local name=$1
  for dir in "fuzz/corpus/$name" "fuzz/seeds/$name" "fuzz/regressions/$name"; do
    [ -d "$dir" ] && find "$dir" -type f
  done
  return 0
}

smoke() {
  configure_and_build
  for name in $(targets); do
    mapfile -t opts < <(options "$name")
    mapfile -t files < <(inputs_of "$name" | sort)
    echo "fuzz smoke: $name: replaying ${#files[@]} inputs, then $smoke_runs runs (-seed=1)"
    if [ ${#files[@]} -gt 0 ]; then
      # Each file runs once; xargs keeps the command line short.
      printf '%s\0' "${files[@]}" |
        xargs -0 -n 500 "$build/fuzz/$name" "${opts[@]}" -runs=1 > "$build/$name.replay.log" 2>&1 ||
        { tail -n 40 "$build/$name.replay.log"; exit 1; }
    fi
    scratch=$(mktemp -d)
    dirs=("$scratch")
    for dir in "fuzz/corpus/$name" "fuzz/seeds/$name"; do [ -d "$dir" ] && dirs+=("$dir"); done
    "$build/fuzz/$name" "${opts[@]}" -seed=1 -runs="$smoke_runs" -artifact_prefix="$scratch/" \
      "${dirs[@]}" > "$build/$name.smoke.log" 2>&1 ||
      { tail -n 40 "$build/$name.smoke.log"; ls "$scratch"; exit 1; }
    rm -rf "$scratch"
  done
}

run() {
  local name=$1 seconds=$2
  configure_and_build
  mapfile -t opts < <(options "$name")
  local work found merged
  work=$(mktemp -d)
  mkdir -p fuzz/findings "fuzz/corpus/$name"
  dirs=("$work" "fuzz/corpus/$name")
  [ -d "fuzz/seeds/$name" ] && dirs+=("fuzz/seeds/$name")
  local status=0
  # CPU seconds, not wall: on a shared machine a niced run gets a fraction of a core.
  /usr/bin/time -f "cpu_seconds %U" -o "$build/$name.time" \
    nice -n 19 "$build/fuzz/$name" "${opts[@]}" -max_total_time="$seconds" -print_final_stats=1 \
    -artifact_prefix="fuzz/findings/$name-" "${dirs[@]}" > "$build/$name.run.log" 2>&1 || status=$?
  merged=$(mktemp -d)
  nice -n 19 "$build/fuzz/$name" "${opts[@]}" -merge=1 "$merged" "fuzz/corpus/$name" "$work" \
    > "$build/$name.merge.log" 2>&1
  rm -rf "fuzz/corpus/$name" && mv "$merged" "fuzz/corpus/$name" && chmod 755 "fuzz/corpus/$name"
  rm -rf "$work"
  found=$(grep -E '^#[0-9]+' "$build/$name.run.log" | tail -n 1 || true)
  echo "$name: ${seconds} s wall, $(tail -n 1 "$build/$name.time"), exit $status, last: $found"
  grep -E 'stat::number_of_executed_units|stat::peak_rss_mb' "$build/$name.run.log" || true
  echo "corpus: $(find "fuzz/corpus/$name" -type f | wc -l) files, $(du -sk "fuzz/corpus/$name" | cut -f1) kB"
  return $status
}

case "${1:-}" in
  build) configure_and_build ;;
  smoke) smoke ;;
  run) run "$2" "$3" ;;
  *) sed -n '2,12p' "$0"; exit 2 ;;
esac
