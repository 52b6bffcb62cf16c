-- mocarc archive schema, version 7: features for search by example (search/pose_features.h,
-- docs/search.md), one row per clip, written in the clip's own transaction at ingest (or by
-- `mocarc reindex`) and removed with it. A clip whose skeleton has no body roles has a row with
-- the reason in `problem` and no features, so that `search --explain` can say why it is left out.
-- features is a framed blob (core/blob.h kind 7); checksum is XXH3-64 of it, as for blocks.
CREATE TABLE search_features (
  clip_id        INTEGER PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
  samples        INTEGER NOT NULL,
  format_version INTEGER NOT NULL,
  checksum       INTEGER NOT NULL,
  problem        TEXT    NOT NULL DEFAULT '',
  features       BLOB
);
