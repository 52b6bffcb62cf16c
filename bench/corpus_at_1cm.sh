#!/usr/bin/env bash
# The whole corpus at a 1 cm tolerance, into one archive per codec: CMU-scale folders (cmu, xia,
# asf-amc, fixtures) at 0.177 units (1 unit = 5.644 cm), Bandai at 1.0 (centimetres).
# Usage: bench/corpus_at_1cm.sh MOCARC CORPUS OUTDIR [CODEC...]   (codecs default: pga reference)
set -euo pipefail
mocarc=$1
corpus=$2
out=$3
shift 3
codecs=("$@")
[ ${#codecs[@]} -eq 0 ] && codecs=(pga reference)
mkdir -p "$out"
for codec in "${codecs[@]}"; do
  db="$out/corpus-1cm-$codec.db"
  rm -f "$db" "$db-wal" "$db-shm"
  start=$(date +%s.%N)
  for folder in cmu xia asf-amc fixtures; do
    /usr/bin/time -f "$codec $folder: %e s, peak RSS %M KB" "$mocarc" ingest --db "$db" \
      --codec "$codec" --collection "$folder" --tolerance 0.177 "$corpus/$folder" > /dev/null
  done
  /usr/bin/time -f "$codec bandai1: %e s, peak RSS %M KB" "$mocarc" ingest --db "$db" \
    --codec "$codec" --collection bandai1 --tolerance 1.0 "$corpus/bandai1" > /dev/null
  end=$(date +%s.%N)
  sqlite3 "$db" "PRAGMA wal_checkpoint(TRUNCATE);" > /dev/null
  frames=$(sqlite3 "$db" "SELECT SUM(frames) FROM clips")
  printf '%s: %s frames in %.1f s (%.0f frames/s), file %s bytes, max tolerance use %s\n' \
    "$codec" "$frames" "$(echo "$end - $start" | bc)" "$(echo "$frames / ($end - $start)" | bc -l)" \
    "$(stat -c %s "$db")" \
    "$(sqlite3 "$db" "SELECT printf('%.4f', MAX(max_err / error_target)) FROM clips")"
done
