#!/usr/bin/env bash
# Load on `mocarc serve` with wrk, on loopback (docs/performance.md, "Serving"). Prints one line
# of JSON per case. The archive should hold the corpus (bench/corpus_at_1cm.sh makes one).
# Usage: bench/serve_load.sh MOCARC DB [SECONDS]      (SECONDS per case, default 10)
set -euo pipefail
mocarc=$1
db=$2
seconds=${3:-10}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT

"$mocarc" serve --db "$db" --port 0 --threads 2 --no-access-log > "$work/serve.out" &
server=$!
for _ in $(seq 100); do grep -q http "$work/serve.out" 2>/dev/null && break; sleep 0.1; done
url=$(grep -o 'http://[0-9.:]*' "$work/serve.out")
port=${url##*:}

# The clips by frame rate: "PATH FRAMES" lines for 24 fps-ish (frame time > 1/60 s) and 120 fps.
/usr/bin/python3 - "$url" "$work" <<'PY'
import json, sys, urllib.request
url, work = sys.argv[1], sys.argv[2]
clips = json.load(urllib.request.urlopen(url + "/clips"))["clips"]
with open(work + "/slow.txt", "w") as slow, open(work + "/fast.txt", "w") as fast:
    for c in clips:
        line = f"/clips/{c['id']}/frames {c['frames']}\n"
        (fast if c["frame_time_s"] < 1 / 60 else slow).write(line)
PY

run() {  # label ranges frames query connections [extra wrk args]
  local label=$1 ranges=$2 frames=$3 query=$4 connections=$5
  # Warm: every range once through the caches.
  RANGES=$ranges RANGE_FRAMES=$frames QUERY=$query wrk -t2 -c"$connections" -d3s \
    -s "$here/ranges.lua" "$url" > /dev/null
  printf '{"case": "%s", "connections": %d, "result": ' "$label" "$connections"
  RANGES=$ranges RANGE_FRAMES=$frames QUERY=$query wrk -t2 -c"$connections" -d"${seconds}s" \
    -s "$here/ranges.lua" "$url" | tail -1 | tr -d '\n'
  echo '}'
}

suite() {  # prefix
  for c in 64 4; do
    run "$1json 24" "$work/slow.txt" 24 "format=json" $c
    run "$1json positions 24" "$work/slow.txt" 24 "format=json&values=positions" $c
    run "$1npy 24" "$work/slow.txt" 24 "format=npy" $c
  done
}

suite ""
if [ -s "$work/fast.txt" ]; then
  run "json 120 (120 fps, 1 s)" "$work/fast.txt" 120 "format=json" 64
  run "npy 120 (120 fps, 1 s)" "$work/fast.txt" 120 "format=npy" 64
fi

/usr/bin/python3 "$here/hold_clients.py" 127.0.0.1 "$port" idle 1000 > "$work/idle.out" &
holder=$!
for _ in $(seq 100); do grep -q holding "$work/idle.out" 2>/dev/null && break; sleep 0.1; done
suite "1000 idle + "
kill $holder

/usr/bin/python3 "$here/hold_clients.py" 127.0.0.1 "$port" slowloris 200 > "$work/slow.out" &
holder=$!
for _ in $(seq 100); do grep -q holding "$work/slow.out" 2>/dev/null && break; sleep 0.1; done
printf '{"case": "200 slowloris + /health", "connections": 4, "result": '
echo "/health 0" > "$work/health.txt"
RANGES=$work/health.txt RANGE_FRAMES=0 QUERY=x=1 wrk -t2 -c4 -d"${seconds}s" \
  -s "$here/ranges.lua" "$url" | tail -1 | tr -d '\n'
echo '}'
run "200 slowloris + json 24" "$work/slow.txt" 24 "format=json" 64
run "200 slowloris + npy 24" "$work/slow.txt" 24 "format=npy" 64
kill $holder

printf '{"case": "server RSS after the runs", "rss_kb": %s}\n' "$(ps -o rss= -p $server)"
kill -TERM $server
wait $server
