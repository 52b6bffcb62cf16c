#!/usr/bin/env bash
# One-second ranges served from each archive given (a file or a PostgreSQL URI), warm and cold
# (docs/performance.md, "Store"). Warm: 200 fixed ranges, asked over and over after a pass that
# puts each in the server's caches. Cold: the caches off (--frame-cache-mb 0 --head-cache-mb 0)
# and 5,000 random ranges of random clips, so that every request resolves its clip and reads its
# blocks from the archive. wrk, two connections, one request in flight on each. Prints one line
# of JSON per archive and case.
# Usage: bench/serve_backends.sh MOCARC SECONDS ARCHIVE...
set -euo pipefail
mocarc=$1
seconds=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/mocarc-bench.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT

serve() {  # ARCHIVE [OPTIONS...]: starts a server, sets $url and $server
  local db=$1
  shift
  "$mocarc" serve --db "$db" --port 0 --threads 1 --workers 2 --no-access-log "$@" \
    > "$work/serve.out" 2> "$work/serve.err" &
  server=$!
  for _ in $(seq 300); do grep -q http "$work/serve.out" 2>/dev/null && break; sleep 0.1; done
  url=$(grep -o 'http://[0-9.:]*' "$work/serve.out")
}

number=0
for db in "$@"; do
  number=$((number + 1))
  label="archive $number"
  # Request paths: one-second ranges (the clip's frame rate, rounded) at random starts.
  "$mocarc" ls --db "$db" --json > "$work/clips.json"
  /usr/bin/python3 - "$work" "$number" <<'PY'
import json, random, sys
work = sys.argv[1]
clips = json.load(open(f"{work}/clips.json"))
clips = clips["clips"] if isinstance(clips, dict) else clips
rng = random.Random(1)
def ranges(count):
    for _ in range(count):
        c = rng.choice(clips)
        length = min(c["frames"], max(1, round(1 / c["frame_time_s"])))
        first = rng.randrange(0, c["frames"] - length + 1)
        yield f"/clips/{c['id']}/frames?from={first}&to={first + length}&format=npy\n"
open(f"{work}/warm.txt", "w").writelines(ranges(200))
open(f"{work}/cold.txt", "w").writelines(ranges(5000))
print(json.dumps({"archive": int(sys.argv[2]), "clips": len(clips),
                  "frames": sum(c["frames"] for c in clips)}))
PY
  serve "$db"
  while read -r path; do curl -sf -o /dev/null "$url$path"; done < "$work/warm.txt"
  printf '{"%s": "warm", "result": ' "$label"
  REQUESTS="$work/warm.txt" wrk -t1 -c2 -d"${seconds}s" -s "$here/ranges.lua" "$url" | tail -1 | tr -d '\n'
  echo '}'
  kill "$server"; wait "$server" || true
  serve "$db" --frame-cache-mb 0 --head-cache-mb 0
  printf '{"%s": "cold", "result": ' "$label"
  REQUESTS="$work/cold.txt" wrk -t1 -c2 -d"${seconds}s" -s "$here/ranges.lua" "$url" | tail -1 | tr -d '\n'
  echo '}'
  kill "$server"; wait "$server" || true
done
