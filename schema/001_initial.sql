-- mocarc archive schema, version 1. Applied by store/archive.cpp in one transaction that also
-- sets PRAGMA application_id and user_version; never edit an applied migration, add 002_*.sql.
--
-- Every stored blob (skeleton definition, clip header, block and model payload) is a framed blob
-- (core/blob.h). format_version repeats the version from its framing so that queries can find
-- blobs an old or new codec wrote; checksum is XXH3-64 of the whole stored blob, framing included,
-- with the uint64 bit pattern stored as a signed INTEGER.

CREATE TABLE collections (
  id   INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE
);

-- Skeletons are shared by every clip (and model) with the same definition, found by content:
-- content_hash is core/hash.h content_hash_hex of `definition`, Skeleton::serialize() bytes.
CREATE TABLE skeletons (
  id             INTEGER PRIMARY KEY,
  content_hash   TEXT    NOT NULL UNIQUE,
  joint_count    INTEGER NOT NULL,
  channel_count  INTEGER NOT NULL,
  format_version INTEGER NOT NULL,
  checksum       INTEGER NOT NULL,
  definition     BLOB    NOT NULL
);

-- AUTOINCREMENT: clip ids are what users type (mocarc rm 12), so a removed clip's id is never
-- given to another clip.
CREATE TABLE clips (
  id                    INTEGER PRIMARY KEY AUTOINCREMENT,
  collection_id         INTEGER NOT NULL REFERENCES collections(id),
  name                  TEXT    NOT NULL,
  skeleton_id           INTEGER NOT NULL REFERENCES skeletons(id),
  source_path           TEXT    NOT NULL,
  source_format         TEXT    NOT NULL,  -- 'bvh' or 'asf-amc'
  source_hash           TEXT    NOT NULL,  -- XXH3-128 hex of the source bytes
  source_bytes          INTEGER NOT NULL,
  frames                INTEGER NOT NULL,
  frame_time_s          REAL    NOT NULL,
  channels              INTEGER NOT NULL,  -- channels per frame in the source
  raw_f32_bytes         INTEGER NOT NULL,  -- 4 x channels x frames, the ratio basis
  units                 TEXT    NOT NULL DEFAULT '',  -- '' when not declared
  codec                 TEXT    NOT NULL,
  error_target_kind     TEXT    NOT NULL,  -- 'tolerance' or 'distortion'
  error_target          REAL    NOT NULL,
  max_err               REAL    NOT NULL,
  mean_err              REAL    NOT NULL,
  distortion            REAL    NOT NULL,
  header                BLOB    NOT NULL,
  header_format_version INTEGER NOT NULL,
  header_checksum       INTEGER NOT NULL,
  -- Estimated bytes of this row and of its block rows' non-payload columns (see archive.cpp).
  metadata_bytes        INTEGER NOT NULL,
  -- header + block payloads + metadata_bytes. The clip's share of shared rows (its skeleton,
  -- later its models) changes as clips come and go, so it is added when the clip is read.
  stored_bytes          INTEGER NOT NULL,
  ingested_at           TEXT    NOT NULL,  -- UTC, ISO 8601 ('2024-05-01T12:00:00Z')
  UNIQUE (collection_id, name)
);
CREATE INDEX clips_by_skeleton ON clips(skeleton_id);
CREATE INDEX clips_by_name ON clips(name);

-- PGA pose models, shared by the segments of similar clips.
CREATE TABLE models (
  id             INTEGER PRIMARY KEY,
  skeleton_id    INTEGER NOT NULL REFERENCES skeletons(id),
  kind           TEXT    NOT NULL,
  format_version INTEGER NOT NULL,
  checksum       INTEGER NOT NULL,
  payload        BLOB    NOT NULL
);
CREATE INDEX models_by_skeleton ON models(skeleton_id);

-- A clip's frames [first_frame, first_frame + frame_count) coded with one model.
CREATE TABLE segments (
  id          INTEGER PRIMARY KEY,
  clip_id     INTEGER NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  first_frame INTEGER NOT NULL,
  frame_count INTEGER NOT NULL,
  model_id    INTEGER REFERENCES models(id),
  variant     TEXT    NOT NULL DEFAULT ''
);
CREATE INDEX segments_by_clip ON segments(clip_id, first_frame);
CREATE INDEX segments_by_model ON segments(model_id);

-- Coded data of one stream (root trajectory, end-joint trajectory, residuals, reference-codec
-- channels ...) over frames [first_frame, first_frame + frame_count).
CREATE TABLE blocks (
  id             INTEGER PRIMARY KEY,
  clip_id        INTEGER NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  segment_id     INTEGER REFERENCES segments(id) ON DELETE CASCADE,
  stream         TEXT    NOT NULL,
  first_frame    INTEGER NOT NULL,
  frame_count    INTEGER NOT NULL,
  format_version INTEGER NOT NULL,
  checksum       INTEGER NOT NULL,
  payload        BLOB    NOT NULL
);
CREATE INDEX blocks_by_clip_frame ON blocks(clip_id, first_frame);
CREATE INDEX blocks_by_segment ON blocks(segment_id);
