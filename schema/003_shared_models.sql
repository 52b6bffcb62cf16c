-- mocarc archive schema, version 3: PGA models shared across segments and clips.
-- A model is stored once, found by content (content_hash: core/hash.h content_hash_hex of the
-- stored blob), and offered to later segments whose skeleton has the same topology
-- (topology_hash: joint names, parents and channel layout, not offsets, so that subjects of
-- different sizes share). components is the number of principal geodesics the blob holds.
ALTER TABLE models ADD COLUMN content_hash TEXT NOT NULL DEFAULT '';
ALTER TABLE models ADD COLUMN topology_hash TEXT NOT NULL DEFAULT '';
ALTER TABLE models ADD COLUMN components INTEGER NOT NULL DEFAULT 0;
CREATE UNIQUE INDEX models_by_content ON models(content_hash) WHERE content_hash <> '';
CREATE INDEX models_by_topology ON models(topology_hash);
