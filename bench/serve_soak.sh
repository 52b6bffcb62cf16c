#!/usr/bin/env bash
# 60 s of 24-frame ranges at 64 connections against `mocarc serve` (docs/performance.md,
# "Serving"): errors, and the server's RSS every 5 s after a 10 s warm-up, which should stay
# flat. Prints one line of JSON.
# Usage: bench/serve_soak.sh MOCARC DB [SECONDS]      (default 60)
set -euo pipefail
mocarc=$1
db=$2
seconds=${3:-60}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/mocarc-bench.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT

"$mocarc" serve --db "$db" --port 0 --threads 2 --no-access-log > "$work/serve.out" &
server=$!
for _ in $(seq 100); do grep -q http "$work/serve.out" 2>/dev/null && break; sleep 0.1; done
url=$(grep -o 'http://[0-9.:]*' "$work/serve.out")
"$mocarc" ls --db "$db" --json |
  /usr/bin/python3 -c 'import json, sys
for c in json.load(sys.stdin):
    print("/clips/%d/frames %d" % (c["id"], c["frames"]))' > "$work/ranges.txt"

rss_kb() { awk '/^VmRSS/ {print $2}' "/proc/$server/status"; }
RANGES="$work/ranges.txt" RANGE_FRAMES=24 QUERY=format=json wrk -t2 -c64 -d10s \
  -s "$here/ranges.lua" "$url" > /dev/null
RANGES="$work/ranges.txt" RANGE_FRAMES=24 QUERY=format=json wrk -t2 -c64 -d"${seconds}s" \
  -s "$here/ranges.lua" "$url" | tail -1 > "$work/wrk.json" &
load=$!
: > "$work/rss.txt"
while kill -0 "$load" 2>/dev/null; do rss_kb >> "$work/rss.txt"; sleep 5; done
wait "$load"
/usr/bin/python3 - "$work" <<'PY'
import json, sys
work = sys.argv[1]
rss = [int(line) for line in open(f"{work}/rss.txt") if line.strip()]
result = json.load(open(f"{work}/wrk.json"))
print(json.dumps({"wrk": result, "rss_mb": [round(r / 1024, 1) for r in rss],
                  "rss_spread": round((max(rss) - min(rss)) / min(rss), 4)}))
PY
