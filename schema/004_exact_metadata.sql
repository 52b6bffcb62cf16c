-- mocarc archive schema, version 4: a clip's metadata_bytes is measured, not estimated. It is the
-- bytes of its clips row, its segments rows and its blocks rows as SQLite's record format stores
-- them, less the header and payload blobs (counted on their own): mocarc_record_bytes
-- (store/record_bytes.h, registered on every mocarc connection) takes a row's columns, all of
-- them in table order, the INTEGER PRIMARY KEY as NULL (it is the rowid, not in the record), and
-- each blob as zeroblob(length(blob)): the same size, and the blob itself is never read.
-- Index entries and page structure are SQLite overhead in the report. A migration that adds a
-- column to these tables must add it below too.
-- The default variant's name is no longer written out in every row ("k=3 -2 levels", was
-- "coefficients k=3 -2 levels"; "ik k=8" keeps its name).
UPDATE segments SET variant = substr(variant, 14) WHERE variant LIKE 'coefficients k=%';
UPDATE clips SET codec_variant = replace(codec_variant, 'coefficients k=', 'k=')
WHERE codec_variant LIKE '%coefficients k=%';

CREATE VIEW clip_metadata_bytes AS
SELECT c.id AS clip_id,
       mocarc_record_bytes(NULL, c.collection_id, c.name, c.skeleton_id, c.source_path,
                           c.source_format, c.source_hash, c.source_bytes, c.frames,
                           c.frame_time_s, c.channels, c.raw_f32_bytes, c.units, c.codec,
                           c.error_target_kind, c.error_target, c.max_err, c.mean_err,
                           c.distortion, zeroblob(length(c.header)), c.header_format_version,
                           c.header_checksum, c.metadata_bytes, c.stored_bytes, c.ingested_at, c.codec_variant)
         - length(c.header)
       + COALESCE((SELECT SUM(mocarc_record_bytes(NULL, s.clip_id, s.first_frame, s.frame_count,
                                                  s.model_id, s.variant))
                   FROM segments s WHERE s.clip_id = c.id), 0)
       + COALESCE((SELECT SUM(mocarc_record_bytes(NULL, b.clip_id, b.segment_id, b.stream,
                                                  b.first_frame, b.frame_count, b.format_version,
                                                  b.checksum, zeroblob(length(b.payload)))
                                  - length(b.payload))
                   FROM blocks b WHERE b.clip_id = c.id), 0) AS metadata_bytes
FROM clips c;

-- metadata_bytes and stored_bytes are in the clip's own row, so its size depends on their values:
-- three rounds reach the fixed point (a round changes the row's size only when one of them
-- crosses a size step of the record format: 2^7, 2^15, 2^23, ...).
UPDATE clips SET stored_bytes = stored_bytes - metadata_bytes + m.measured,
                 metadata_bytes = m.measured
FROM (SELECT clip_id, metadata_bytes AS measured FROM clip_metadata_bytes) m
WHERE m.clip_id = clips.id;
UPDATE clips SET stored_bytes = stored_bytes - metadata_bytes + m.measured,
                 metadata_bytes = m.measured
FROM (SELECT clip_id, metadata_bytes AS measured FROM clip_metadata_bytes) m
WHERE m.clip_id = clips.id;
UPDATE clips SET stored_bytes = stored_bytes - metadata_bytes + m.measured,
                 metadata_bytes = m.measured
FROM (SELECT clip_id, metadata_bytes AS measured FROM clip_metadata_bytes) m
WHERE m.clip_id = clips.id;
