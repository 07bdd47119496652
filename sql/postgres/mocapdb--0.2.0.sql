-- mocapdb 0.2.0: the SQL surface of the SQLite functions (sql/sqlite_functions.h) in
-- PostgreSQL, over the archive that `mocapdb import postgresql://...` keeps in schema mocapdb.
\echo Use "CREATE EXTENSION mocapdb" to load this file. \quit

-- The ranked hits of `mocapdb query` for a stored motion (an id, or its name as text): the same
-- columns, ranks and scores as the SQLite similar(); the counts repeat on every row.
CREATE FUNCTION similar(query text, measure text DEFAULT 'altk', k integer DEFAULT 10,
                        mode text DEFAULT 'whole', slide integer DEFAULT NULL,
                        filter text DEFAULT NULL, candidates integer DEFAULT 0,
                        exact boolean DEFAULT false, with_path boolean DEFAULT false)
RETURNS TABLE (rank integer, motion_id bigint, name text, score double precision,
               raw_score double precision, start_frame integer, end_frame integer, path text,
               passed_filter integer, scored integer, skipped_short integer,
               other_layouts integer, coarse_filter text)
AS 'MODULE_PATHNAME', 'mocapdb_similar'
LANGUAGE C STABLE CALLED ON NULL INPUT PARALLEL RESTRICTED;

CREATE FUNCTION similar(query bigint, measure text DEFAULT 'altk', k integer DEFAULT 10,
                        mode text DEFAULT 'whole', slide integer DEFAULT NULL,
                        filter text DEFAULT NULL, candidates integer DEFAULT 0,
                        exact boolean DEFAULT false, with_path boolean DEFAULT false)
RETURNS TABLE (rank integer, motion_id bigint, name text, score double precision,
               raw_score double precision, start_frame integer, end_frame integer, path text,
               passed_filter integer, scored integer, skipped_short integer,
               other_layouts integer, coarse_filter text)
AS 'MODULE_PATHNAME', 'mocapdb_similar'
LANGUAGE C STABLE CALLED ON NULL INPUT PARALLEL RESTRICTED;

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

-- The score `mocapdb query` ranks stored motion b by for query a (larger = more similar).
CREATE FUNCTION similarity(a bigint, b bigint, measure text DEFAULT 'altk',
                           mode text DEFAULT 'whole', slide integer DEFAULT NULL)
RETURNS double precision
AS 'MODULE_PATHNAME', 'mocapdb_similarity'
LANGUAGE C STABLE CALLED ON NULL INPUT PARALLEL RESTRICTED;

-- A motion's label `key` (NULL when it has none), and all its labels as one JSON object.
CREATE FUNCTION label(id bigint, key text) RETURNS text
LANGUAGE sql STABLE PARALLEL SAFE
AS $$ SELECT l.value FROM mocapdb.labels AS l WHERE l.motion_id = $1 AND l.key = $2 $$;

CREATE FUNCTION labels(id bigint) RETURNS json
LANGUAGE sql STABLE PARALLEL SAFE
AS $$ SELECT coalesce(json_object_agg(l.key, l.value ORDER BY l.key), '{}'::json)
      FROM mocapdb.labels AS l WHERE l.motion_id = $1 $$;
