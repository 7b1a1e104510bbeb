-- Every function of ppc (but those that resolve a map name, listed below)
-- runs with a fixed search_path: pg_catalog first
-- (a function or operator of the same name and argument types in a
-- writable schema never wins over the built-in one), then the extension's
-- schema and the schema PostGIS lives in, pg_temp last (a temporary table
-- never hides one of ppc's). Callers' search_path cannot redirect the names
-- used inside. Where a name could still resolve to an object in a writable
-- schema (a built-in function taking "any" or a polymorphic type, which a
-- function with exact argument types would beat), ppc's SQL qualifies it
-- with pg_catalog.; test/pgtap/11_hostile_path.sql checks both.
DO $ppc$
DECLARE
  postgis_schema name;
  fn regprocedure;
BEGIN
  SELECT n.nspname INTO postgis_schema
  FROM pg_catalog.pg_extension e JOIN pg_catalog.pg_namespace n ON n.oid = e.extnamespace
  WHERE e.extname = 'postgis';
  FOR fn IN
    SELECT p.oid::regprocedure FROM pg_catalog.pg_proc p
    WHERE p.pronamespace = '@extschema@'::regnamespace
      AND (p.proname LIKE 'ppc\_%' OR p.proname LIKE '\_ppc\_%')
      -- these take a map name and resolve it through the caller's
      -- search_path, as a table name is (their bodies qualify every name)
      AND p.proname NOT IN ('_ppc_map_id', '_ppc_qualify_map', '_ppc_qualify_new_map', '_ppc_check_new_map', 'ppc_partition_map',
                            'ppc_map_faces',
                            'ppc_map_edges', 'ppc_map_regions', 'ppc_map_anomalies', 'ppc_locate_many',
                            'ppc_coarse_regions', 'ppc_validate', 'ppc_validate_findings', 'ppc_buildings_cut', 'ppc_to_topology',
                            'ppc_buildings_cut_list', 'ppc_voronoi_map', 'ppc_build_map', '_ppc_build_voronoi_map', 'ppc_drop_map',
                            'ppc_locate', 'ppc_postcode', 'ppc_geocode', 'ppc_map_table')
  LOOP
    EXECUTE pg_catalog.format('ALTER FUNCTION %s SET search_path = pg_catalog, %I, %I, pg_temp',
                              fn, '@extschema@', postgis_schema);
  END LOOP;
END
$ppc$;

-- The map writers run without JIT: on a large map their INSERT ... SELECT
-- statements pass PostgreSQL's JIT cost threshold, and compiling them
-- (0.08 s a statement on the 100k town: inlining 0.06 s) saves nothing for
-- a few expressions per row.
ALTER FUNCTION ppc_build_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                             float8, float8, text, text, boolean, boolean, boolean, boolean, geometry, float8, text,
                             text, boolean, regclass, float8, text) SET jit = off;
ALTER FUNCTION _ppc_voronoi_map(regclass, geometry, text, name, name, name, float8) SET jit = off;
ALTER FUNCTION _ppc_store_stitched(text, regclass, regclass, integer, float8, float8, float8, text, text, text, jsonb,
                                   jsonb, geometry) SET jit = off;
ALTER FUNCTION _ppc_build_voronoi_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                                      float8, float8, text, text, boolean, boolean, boolean, boolean, geometry, float8,
                                      text, text, jsonb, jsonb, text) SET jit = off;

-- ppc_validate's main statement is costed far above the JIT thresholds even
-- on a small map: compiling it took 9 s where running it takes 0.3 s (a
-- 500-parcel town).
ALTER FUNCTION _ppc_validate_rows(text, float8, geometry) SET jit = off;
ALTER FUNCTION _ppc_validate(text, float8, geometry) SET jit = off;
