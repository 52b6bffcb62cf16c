#!/usr/bin/env bash
# Whole-corpus ingest at 1 cm (as bench/corpus_at_1cm.sh: 0.177 units for the CMU-scale folders,
# 1.0 for Bandai) into SQLite and into PostgreSQL, as one process with --jobs 2 and as two
# processes with --jobs 1 that share the archive through claims (docs/scaling.md). Each run
# starts from an empty archive; PostgreSQL is a throwaway cluster (scripts/pg_cluster.sh).
# Prints one line of JSON per run: frames, seconds, frames/s, the largest peak RSS of its
# processes, and the archive's size as `mocarc report` gives it.
# Usage: bench/ingest_backends.sh MOCARC CORPUS [RUNS]     (RUNS of each case, default 1)
set -euo pipefail
mocarc=$(realpath "$1")
corpus=$2
runs=${3:-1}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/mocarc-bench.XXXXXX)
pgdir=$(mktemp -d /tmp/mocarc-pg.XXXXXX)  # its own: pg_cluster.sh gives it to the server's user
trap '"$here/../scripts/pg_cluster.sh" stop "$pgdir" || true; rm -rf "$work"' EXIT
pg_uri=$("$here/../scripts/pg_cluster.sh" start "$pgdir")

# One worker's whole-corpus ingest; its peak RSS (KB) goes to $2.
ingest_corpus() {  # DB RSS_FILE JOBS
  local db=$1 rss=$2 jobs=$3 folder tolerance
  for folder in cmu xia asf-amc fixtures bandai1; do
    tolerance=0.177
    [ "$folder" = bandai1 ] && tolerance=1.0
    /usr/bin/time -a -o "$rss" -f %M "$mocarc" ingest --db "$db" --jobs "$jobs" \
      --collection "$folder" --tolerance "$tolerance" "$corpus/$folder" > /dev/null
  done
}

case_number=0
run_case() {  # BACKEND PROCESSES JOBS
  local backend=$1 processes=$2 jobs=$3 db p
  case_number=$((case_number + 1))
  if [ "$backend" = sqlite ]; then
    db="$work/run$case_number.db"
  else
    psql "$pg_uri" -qc "CREATE DATABASE run$case_number" > /dev/null
    db=${pg_uri/\/postgres\?//run$case_number?}
  fi
  local start end
  start=$(date +%s.%N)
  for p in $(seq "$processes"); do
    ingest_corpus "$db" "$work/rss$case_number.$p" "$jobs" &
  done
  wait
  end=$(date +%s.%N)
  "$mocarc" report --db "$db" --json > "$work/report$case_number.json"
  /usr/bin/python3 - "$backend" "$processes" "$jobs" "$start" "$end" "$work" "$case_number" <<'PY'
import glob, json, sys
backend, processes, jobs, start, end, work, n = sys.argv[1:]
report = json.load(open(f"{work}/report{n}.json"))
rss_kb = max(int(line) for path in glob.glob(f"{work}/rss{n}.*") for line in open(path) if line.strip())
seconds = float(end) - float(start)

def container_share(report):
    """Everything but coded motion, models and search features, over the file less the search
    table (its bytes and its pages' slack); SQLite only, where the report has the b-trees."""
    btrees = {b["name"]: b for b in report.get("sqlite", {}).get("btrees", [])}
    if "search_features" not in btrees:
        return None
    streams = {k: v["bytes"] for k, v in report["by_stream"].items()}
    search = btrees["search_features"]["bytes"]
    search_slack = search - streams.get("search", 0)
    container = sum(streams.get(k, 0) for k in
                    ("headers", "framing", "skeletons", "metadata", "sqlite")) - search_slack
    return round(container / (report["db_file_bytes"] - search), 4)
print(json.dumps({
    "backend": backend, "processes": int(processes), "jobs": int(jobs),
    "clips": report["clips"], "frames": report["frames"], "seconds": round(seconds, 1),
    "frames_per_s": round(report["frames"] / seconds), "peak_rss_mb": round(rss_kb / 1024, 1),
    "stored_bytes": report["stored_bytes"], "db_file_bytes": report["db_file_bytes"],
    "container_share": container_share(report),
    "max_tolerance_use": report["errors"]["tolerance_use"]["max"]}))
PY
}

for _ in $(seq "$runs"); do
  for backend in sqlite postgres; do
    run_case "$backend" 1 2
    run_case "$backend" 2 1
  done
done
