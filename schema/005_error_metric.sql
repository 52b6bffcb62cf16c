-- mocarc archive schema, version 5: the metric a clip's tolerance holds, and both targets at once.
-- shell_distance: ACL's shell metric at this distance (source units; motion/shell.h), or joint
-- and End Site positions at 0 (every clip before this version). tolerance_cap: a tolerance held
-- on every frame beside a target distortion (0: none). metric_max_err: the largest error reached
-- on the clip's metric (max_err where shell_distance is 0).
ALTER TABLE clips ADD COLUMN shell_distance REAL NOT NULL DEFAULT 0;
ALTER TABLE clips ADD COLUMN tolerance_cap REAL NOT NULL DEFAULT 0;
ALTER TABLE clips ADD COLUMN metric_max_err REAL NOT NULL DEFAULT 0;
UPDATE clips SET metric_max_err = max_err;

-- The measured metadata (schema/004_exact_metadata.sql) counts every column of the row.
DROP VIEW clip_metadata_bytes;
CREATE VIEW clip_metadata_bytes AS
SELECT c.id AS clip_id,
       mocarc_record_bytes(NULL, c.collection_id, c.name, c.skeleton_id, c.source_path,
                           c.source_format, c.source_hash, c.source_bytes, c.frames,
                           c.frame_time_s, c.channels, c.raw_f32_bytes, c.units, c.codec,
                           c.error_target_kind, c.error_target, c.max_err, c.mean_err,
                           c.distortion, zeroblob(length(c.header)), c.header_format_version,
                           c.header_checksum, c.metadata_bytes, c.stored_bytes, c.ingested_at,
                           c.codec_variant, c.shell_distance, c.tolerance_cap, c.metric_max_err)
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

-- The new columns change each row's size: the same three rounds as version 4 reach the fixed
-- point.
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
