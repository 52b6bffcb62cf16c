-- mocarc archive layout 2, SQLite. Earlier layouts were never released and are refused
-- (store/sqlite_connection.cpp). Layout and accounting: docs/format.md.
--
-- The container is kept small: a clip is one row, its coded blocks one body blob beside a
-- small block index (store/clip_index.h); hashes are 16-byte blobs, times integer seconds;
-- only the indexes that lookups need. Stored blobs (skeleton definitions, models, the codec's
-- header and blocks inside a body) carry their own framing: version, kind, size and an
-- XXH3-64 checksum (core/blob.h).

-- The archive format: 1 is the first released one (docs/format.md, "Format policy"). An archive
-- without this table was written by an unreleased build and is refused (store/schema.cpp).
CREATE TABLE archive_format (
  version INTEGER PRIMARY KEY
);
INSERT INTO archive_format (version) VALUES (1);

CREATE TABLE collections (
  id   INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE
);

-- Shared by every clip with the same definition (Skeleton::serialize() bytes), found by content:
-- content_hash is the XXH3-128 of the definition. clip_count: the clips using it, whose
-- skeleton_rank are 0 to clip_count - 1; a clip's exact share of the row comes from its rank
-- (docs/format.md, "Shares").
CREATE TABLE skeletons (
  id            INTEGER PRIMARY KEY,
  content_hash  BLOB    NOT NULL UNIQUE,
  joint_count   INTEGER NOT NULL,
  channel_count INTEGER NOT NULL,
  definition    BLOB    NOT NULL,
  clip_count    INTEGER NOT NULL DEFAULT 0
);

-- PGA pose models, stored once by content (XXH3-128 of the framed payload) and offered to later
-- segments whose skeleton has the same topology (joint names, parents, channel layout).
CREATE TABLE models (
  id            INTEGER PRIMARY KEY,
  skeleton_id   INTEGER NOT NULL REFERENCES skeletons(id),
  kind          TEXT    NOT NULL,
  content_hash  BLOB    NOT NULL UNIQUE,
  topology_hash BLOB    NOT NULL,
  components    INTEGER NOT NULL,
  payload       BLOB    NOT NULL,
  clip_count    INTEGER NOT NULL DEFAULT 0  -- clips using it; their clip_rank 0 to n - 1
);

-- AUTOINCREMENT: clip ids are what users type (mocarc rm 12), so a removed clip's id is never
-- given to another clip. The (name, collection_id) key serves lookups by name alone too.
-- body holds the codec's header and blocks; block_index says where each lies. Both come last,
-- so that reading the other columns never touches the body's overflow pages.
CREATE TABLE clips (
  id                INTEGER PRIMARY KEY AUTOINCREMENT,
  name              TEXT    NOT NULL,
  collection_id     INTEGER NOT NULL REFERENCES collections(id),
  skeleton_id       INTEGER NOT NULL REFERENCES skeletons(id),
  skeleton_rank     INTEGER NOT NULL,  -- among the clips of its skeleton (skeletons.clip_count)
  frames            INTEGER NOT NULL,
  frame_time_s      REAL    NOT NULL,
  channels          INTEGER NOT NULL,  -- per frame in the source
  raw_f32_bytes     INTEGER NOT NULL,  -- 4 x channels x frames, the ratio basis
  source_path       TEXT    NOT NULL,
  source_format     TEXT    NOT NULL,  -- 'bvh' or 'asf-amc'
  source_hash       BLOB    NOT NULL,  -- XXH3-128 of the source bytes
  source_bytes      INTEGER NOT NULL,
  units             TEXT    NOT NULL,  -- '' when neither declared nor detected
  units_detected    INTEGER NOT NULL,  -- 1: found from the skeleton's size
  codec             TEXT    NOT NULL,
  codec_variant     TEXT    NOT NULL,
  error_target_kind TEXT    NOT NULL,  -- 'tolerance' or 'distortion'
  error_target      REAL    NOT NULL,
  shell_distance    REAL    NOT NULL,  -- the tolerance's metric: ACL's shell, 0 for joints
  tolerance_cap     REAL    NOT NULL,  -- a tolerance beside a target distortion (0: none)
  max_err           REAL    NOT NULL,
  mean_err          REAL    NOT NULL,
  metric_max_err    REAL    NOT NULL,
  distortion        REAL    NOT NULL,
  ingested_at       INTEGER NOT NULL,  -- Unix seconds, UTC
  block_index       BLOB    NOT NULL,
  body              BLOB    NOT NULL,
  UNIQUE (name, collection_id)
);
-- Ranks are unique per skeleton; removing a clip moves the last-ranked one into its rank.
CREATE UNIQUE INDEX clips_by_skeleton ON clips(skeleton_id, skeleton_rank);

-- Which clips use which models (the body's index says which segment uses which): model sharing
-- in the report, and a model is removed with the last clip that uses it.
CREATE TABLE clip_models (
  model_id  INTEGER NOT NULL REFERENCES models(id),
  clip_id   INTEGER NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  clip_rank INTEGER NOT NULL,  -- among the clips using the model (models.clip_count)
  segments  INTEGER NOT NULL,
  PRIMARY KEY (model_id, clip_rank)
) WITHOUT ROWID;
-- A clip's models, and the cascade from clips; a clip names a model once.
CREATE UNIQUE INDEX clip_models_by_clip ON clip_models(clip_id, model_id);

-- Features for search by example (search/pose_features.h, docs/search.md), one row per clip,
-- written in the clip's own transaction or by `mocarc reindex`. A clip whose skeleton has no
-- body roles has a row with the reason in `problem` and no features. features is a framed blob
-- (core/blob.h kind 7).
CREATE TABLE search_features (
  clip_id  INTEGER PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
  samples  INTEGER NOT NULL,
  problem  TEXT    NOT NULL,
  features BLOB
);

-- Ingest workers sharing the archive claim a clip before encoding it (Archive::claim_source);
-- the claim goes with the clip's insert, or expires.
CREATE TABLE ingest_claims (
  collection TEXT    NOT NULL,
  name       TEXT    NOT NULL,
  worker     TEXT    NOT NULL,
  expires_at INTEGER NOT NULL,  -- Unix seconds
  PRIMARY KEY (collection, name)
) WITHOUT ROWID;
