#!/usr/bin/env bash
# Uploads sent one at a time (curl PUT) against `mocarc ingest --jobs 1` of the same files, each
# into a fresh archive (docs/performance.md, "Serving"). Prints both rates in source MB/s.
# Usage: bench/upload_rate.sh MOCARC FILE.bvh...
set -euo pipefail
mocarc=$1
shift
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
bytes=$(cat "$@" | wc -c)
seed=$1

"$mocarc" ingest --db "$work/ingest.db" "$seed" > /dev/null  # the same first clip in both
start=$(date +%s.%N)
"$mocarc" ingest --db "$work/ingest.db" --jobs 1 --collection c "$@" > /dev/null
ingest_s=$(echo "$(date +%s.%N) - $start" | bc)

"$mocarc" ingest --db "$work/serve.db" "$seed" > /dev/null
"$mocarc" serve --db "$work/serve.db" --port 0 --no-access-log > "$work/serve.out" &
for _ in $(seq 100); do grep -q http "$work/serve.out" 2>/dev/null && break; sleep 0.1; done
url=$(grep -o 'http://[0-9.:]*' "$work/serve.out")
start=$(date +%s.%N)
for f in "$@"; do
  name=$(basename "$f" .bvh)
  status=$(curl -s -o /dev/null -w '%{http_code}' -T "$f" "$url/collections/c/clips/$name")
  [ "$status" = 201 ] || echo "upload of $f: HTTP $status" >&2
done
upload_s=$(echo "$(date +%s.%N) - $start" | bc)
printf '{"files": %d, "source_bytes": %d, "ingest_jobs1_s": %.2f, "uploads_s": %.2f, "uploads_vs_ingest": %.2f}\n' \
  $# "$bytes" "$ingest_s" "$upload_s" "$(echo "$ingest_s / $upload_s" | bc -l)"
