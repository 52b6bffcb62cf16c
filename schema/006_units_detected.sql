-- mocarc archive schema, version 6: whether a clip's units were declared (--units) or detected
-- from the skeleton's size (service/unit_detection.h). 1: detected; 0: declared, or none ('').
ALTER TABLE clips ADD COLUMN units_detected INTEGER NOT NULL DEFAULT 0;

-- The new column is part of the clip's row, so its measured metadata counts it (as 004 says).
DROP VIEW clip_metadata_bytes;
CREATE VIEW clip_metadata_bytes AS
SELECT c.id AS clip_id,
       mocarc_record_bytes(NULL, c.collection_id, c.name, c.skeleton_id, c.source_path,
                           c.source_format, c.source_hash, c.source_bytes, c.frames,
                           c.frame_time_s, c.channels, c.raw_f32_bytes, c.units, c.codec,
                           c.error_target_kind, c.error_target, c.max_err, c.mean_err,
                           c.distortion, zeroblob(length(c.header)), c.header_format_version,
                           c.header_checksum, c.metadata_bytes, c.stored_bytes, c.ingested_at,
                           c.codec_variant, c.shell_distance, c.tolerance_cap, c.metric_max_err,
                           c.units_detected)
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

-- Each row grows by the new column's byte: three rounds reach the fixed point again (004).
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
