#!/usr/bin/env bash
# Grows an archive for the size benchmarks (docs/performance.md, "Store"): adds COPIES copies
# of every clip it holds under new names (NAME#1, NAME#2, ...) and new ids, with their
# model links and search features, by SQL inside the archive: the blocks are copied, not
# re-encoded. ARCHIVE is an SQLite file or a PostgreSQL URI; `mocarc verify` passes after.
# Usage: bench/synthetic_archive.sh ARCHIVE COPIES
set -euo pipefail
db=$1
copies=$2

if [[ "$db" == postgres://* || "$db" == postgresql://* ]]; then
  sql() { psql "$db" -v ON_ERROR_STOP=1 -Atqc "$1"; }
  columns=$(sql "SELECT string_agg(column_name, ', ' ORDER BY ordinal_position)
                   FROM information_schema.columns WHERE table_name = 'clips' AND column_name <> 'id'")
else
  sql() { sqlite3 -bail "$db" "$1"; }
  columns=$(sql "SELECT group_concat(name, ', ') FROM pragma_table_info('clips') WHERE name <> 'id'")
fi
[ "$(sql "SELECT COUNT(*) FROM clips WHERE name LIKE '%#%'")" = 0 ] ||
  { echo "synthetic_archive.sh: $db holds copies already" >&2; exit 1; }
# The same columns with the name suffixed ("name || '#N'" in place of "name"), and ranks among
# the clips sharing a skeleton or model (docs/format.md, "Shares") after the originals' and the
# earlier copies': copy N of a clip of rank r among k takes N k + r.
selected=$(printf '%s' "$columns" | sed "s/^name,/name || '#@COPY@',/; s/skeleton_rank,/skeleton_rank + @COPY@ * (SELECT s.clip_count FROM skeletons s WHERE s.id = clips.skeleton_id),/")

for n in $(seq "$copies"); do
  # The originals are the names without '#'; each copy joins back to its original by name.
  link="FROM clips c1 JOIN clips c2 ON c2.collection_id = c1.collection_id AND c2.name = c1.name || '#$n'"
  sql "BEGIN;
       INSERT INTO clips ($columns) SELECT ${selected//@COPY@/$n} FROM clips WHERE name NOT LIKE '%#%';
       INSERT INTO clip_models (model_id, clip_id, clip_rank, segments)
         SELECT m.model_id, c2.id, m.clip_rank + $n * (SELECT clip_count FROM models WHERE id = m.model_id),
                m.segments $link JOIN clip_models m ON m.clip_id = c1.id;
       INSERT INTO search_features (clip_id, samples, problem, features)
         SELECT c2.id, f.samples, f.problem, f.features $link JOIN search_features f ON f.clip_id = c1.id;
       COMMIT;" > /dev/null
done
sql "UPDATE skeletons SET clip_count = clip_count * $((copies + 1));
     UPDATE models SET clip_count = clip_count * $((copies + 1))" > /dev/null
sql "SELECT COUNT(*) || ' clips, ' || SUM(frames) || ' frames' FROM clips"
