#!/usr/bin/env bash
# Whether two mocarc binaries store the same bytes: ingests the same clips with both, under the
# same settings, and compares every clip's stored blobs (the clips table's body and block_index,
# by collection and name) and the models table's payloads (by content hash). Exits 1 on any
# difference, naming it; 2 on a usage or setup error. For a change that must not change the
# format (a refactoring of a codec): run it with the binary before and after.
#
# Usage: scripts/same_bytes.sh OLD_MOCARC NEW_MOCARC CORPUS_DIR WORKDIR
#   CORPUS_DIR holds cmu/ (CMU BVH, ASF units) and bandai1/ (Bandai BVH, centimetres), as
#   /work/shared/corpus does. SAME_BYTES_CLIPS=N (default 15) takes the first N files of each
#   folder by name; 0 takes them all. Runs: pga and reference at 1 cm on the 3 cm shell (cmu),
#   at 1 cm on joint positions (bandai1), and pga at d = 5 capped at 5 cm (cmu: the distortion
#   path, dropped levels). One encoder at a time (--jobs 1), so that the models offered to each
#   clip do not depend on timing.
set -euo pipefail
if [ $# -ne 4 ]; then
  echo "usage: $0 OLD_MOCARC NEW_MOCARC CORPUS_DIR WORKDIR" >&2
  exit 2
fi
old=$(realpath "$1")
new=$(realpath "$2")
corpus=$(realpath "$3")
work=$4
clips=${SAME_BYTES_CLIPS:-15}
for bin in "$old" "$new"; do
  [ -x "$bin" ] || { echo "$0: $bin is not an executable" >&2; exit 2; }
done
for folder in cmu bandai1; do
  [ -d "$corpus/$folder" ] || { echo "$0: $corpus/$folder is missing" >&2; exit 2; }
done
mkdir -p "$work"
work=$(realpath "$work")

# The clips: links to the first $clips files of each folder (the names stay the files' stems).
for folder in cmu bandai1; do
  rm -rf "${work:?}/clips/$folder"
  mkdir -p "$work/clips/$folder"
  find "$corpus/$folder" -maxdepth 1 -name '*.bvh' | sort | awk -v n="$clips" 'n == 0 || NR <= n' |
    while read -r f; do ln -s "$f" "$work/clips/$folder/"; done
done
count() { find "$work/clips/$1" -name '*.bvh' | wc -l; }
echo "clips: $(count cmu) of cmu, $(count bandai1) of" \
  "bandai1 ($([ "$clips" -gt 0 ] && echo "the first $clips of each folder by name" ||
  echo "the whole folders"))"

# One run: an archive per binary, the same ingests into each.
# run NAME INGEST_ARGS...  (the last ingest argument is the collection's folder)
failed=0
run() {
  local name=$1
  shift
  local codes=()
  for side in old new; do
    local bin=$old
    [ "$side" = new ] && bin=$new
    local db="$work/$name-$side.db"
    rm -f "$db" "$db-wal" "$db-shm"
    local start
    start=$(date +%s)
    local code=0
    "$bin" ingest --db "$db" --jobs 1 "$@" > "$work/$name-$side.log" 2>&1 || code=$?
    codes+=("$code")
    echo "  $name, $side binary: exit $code in $(($(date +%s) - start)) s"
  done
  if [ "${codes[0]}" != "${codes[1]}" ]; then
    echo "DIFFERENT $name: ingest exit codes ${codes[0]} (old) and ${codes[1]} (new)"
    failed=1
  fi
  python3 - "$work/$name-old.db" "$work/$name-new.db" "$name" <<'EOF' || failed=1
import sqlite3, sys

def rows(path):
    db = sqlite3.connect(path)
    clips = {(c, n): (v, b, i) for c, n, v, b, i in db.execute(
        "SELECT collections.name, clips.name, codec_variant, body, block_index FROM clips "
        "JOIN collections ON collections.id = clips.collection_id")}
    models = dict(db.execute("SELECT content_hash, payload FROM models"))
    return clips, models

old_clips, old_models = rows(sys.argv[1])
new_clips, new_models = rows(sys.argv[2])
name = sys.argv[3]
differences = []
for key in sorted(set(old_clips) | set(new_clips)):
    clip = "/".join(key)
    if key not in new_clips or key not in old_clips:
        differences.append(f"{clip}: stored by the {'old' if key in old_clips else 'new'} "
                           "binary only")
        continue
    (ov, ob, oi), (nv, nb, ni) = old_clips[key], new_clips[key]
    for what, a, b in (("body", ob, nb), ("block_index", oi, ni), ("codec_variant", ov, nv)):
        if a != b:
            differences.append(f"{clip}: {what} differs ({len(a)} and {len(b)} bytes)")
for h in sorted(set(old_models) | set(new_models)):
    if old_models.get(h) != new_models.get(h):
        differences.append(f"model {h.hex()}: payload differs or is stored by one binary only")
body_bytes = sum(len(b) for _, b, _ in old_clips.values())
if differences:
    for d in differences:
        print(f"DIFFERENT {name}: {d}")
    sys.exit(1)
if not old_clips:
    print(f"DIFFERENT {name}: no clip was stored")
    sys.exit(1)
print(f"  {name}: same bytes: {len(old_clips)} clips ({body_bytes} body bytes), "
      f"{len(old_models)} models")
EOF
}

for codec in pga reference; do
  run "cmu-1cm-shell-$codec" --codec "$codec" --units cmu --tolerance 1cm --collection cmu \
    "$work/clips/cmu"
  run "bandai1-1cm-joints-$codec" --codec "$codec" --units cm --tolerance 1cm --shell-distance 0 \
    --collection bandai1 "$work/clips/bandai1"
done
run "cmu-d5-capped-pga" --codec pga --units cmu --target-distortion 5 --tolerance 5cm \
  --collection cmu "$work/clips/cmu"

if [ "$failed" -ne 0 ]; then
  echo "same_bytes: the binaries store different bytes (above)"
  exit 1
fi
echo "same_bytes: every run stored the same bytes with both binaries"
