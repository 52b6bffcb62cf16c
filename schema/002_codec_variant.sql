-- mocarc archive schema, version 2: what the codec chose for each clip ("coefficients k=3",
-- "ik k=8"; empty for codecs without variants), so that ls and report can show it without
-- decoding headers.
ALTER TABLE clips ADD COLUMN codec_variant TEXT NOT NULL DEFAULT '';
