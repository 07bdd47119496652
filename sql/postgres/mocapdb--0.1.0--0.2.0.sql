-- mocapdb 0.1.0 -> 0.2.0 (ALTER EXTENSION mocapdb UPDATE): similar() of a prepared query.
\echo Use "ALTER EXTENSION mocapdb UPDATE TO '0.2.0'" to load this file. \quit

-- The ranked hits for a query given as its prepared sequences (engine::EncodePrepared bytes, as
-- mocapdb.prepared.sequences stores them) prepared with configuration key `configuration`, which
-- must be this archive's current one; `exclude_id` (NULL = none) is left out. Each shard of a
-- sharded archive answers this for a query stored on another shard (docs/scale.md, Shards); for
-- a stored motion's own row and id the rows equal similar(id).
CREATE FUNCTION similar(query bytea, configuration text, exclude_id bigint DEFAULT NULL,
                        measure text DEFAULT 'altk', k integer DEFAULT 10,
                        mode text DEFAULT 'whole', slide integer DEFAULT NULL,
                        filter text DEFAULT NULL, candidates integer DEFAULT 0,
                        exact boolean DEFAULT false, with_path boolean DEFAULT false)
RETURNS TABLE (rank integer, motion_id bigint, name text, score double precision,
               raw_score double precision, start_frame integer, end_frame integer, path text,
               passed_filter integer, scored integer, skipped_short integer,
               other_layouts integer, coarse_filter text)
AS 'MODULE_PATHNAME', 'mocapdb_similar_prepared'
LANGUAGE C STABLE CALLED ON NULL INPUT PARALLEL RESTRICTED;
