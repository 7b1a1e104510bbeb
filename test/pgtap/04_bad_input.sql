-- Bad input for every SQL function: a clear ERROR (with the SQLSTATE
-- below), the backend alive afterwards, stored maps untouched; and the
-- privilege rules of stored maps.
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(64);
CREATE SCHEMA t_bad;
SET LOCAL search_path = t_bad, public;

CREATE TABLE t_bad.e(geom geometry);
INSERT INTO e VALUES ('SRID=28992;LINESTRING(0 0,10 0,20 0,20 10,10 10,0 10,0 0)'), ('SRID=28992;LINESTRING(10 0,10 10)');
CREATE TABLE t_bad.p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p VALUES ('A', 'SRID=28992;POINT(5 5)', '11', '1234AB'), ('R', 'SRID=28992;POINT(15 5)', '41', NULL);
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('e', 'p', 'keep')$$, 'a good map is built');

-- NULL for each argument in turn (pgRouting's no-crash pattern)
SELECT throws_ok($$SELECT * FROM ppc_skeletonize(NULL, 'p')$$, '22004', NULL, 'skeletonize: NULL edges');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', NULL)$$, '22004', NULL, 'skeletonize: NULL parcels');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', steiner_spacing => NULL)$$, '22004', NULL, 'skeletonize: NULL steiner_spacing');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', junctions => NULL)$$, '22004', NULL, 'skeletonize: NULL junctions');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', branches => NULL)$$, '22004', NULL, 'skeletonize: NULL branches');
SELECT throws_ok($$SELECT * FROM ppc_build_map(NULL, 'p')$$, '22004', NULL, 'build_map: NULL edges');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', NULL)$$, '22004', NULL, 'build_map: NULL parcels');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', NULL)$$, '22023', NULL, 'build_map: NULL map name');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', '')$$, '22023', NULL, 'build_map: empty map name');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'x', skeletonize => NULL)$$, '22004', NULL, 'build_map: NULL skeletonize');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'x', snap => NULL)$$, '22004', NULL, 'build_map: NULL snap');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'x', two_phase => NULL)$$, '22004', NULL, 'build_map: NULL two_phase');
-- bad option values
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', junctions => 'zigzag')$$, '22023', NULL, 'unknown junction rule');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', branches => 'all')$$, '22023', NULL, 'unknown branch rule');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', steiner_spacing => -1)$$, '22023', NULL, 'negative Steiner spacing');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', steiner_spacing => 0.001)$$, '22023', NULL, 'tiny Steiner spacing');
SELECT throws_ok($$SELECT * FROM ppc_skeletonize('e', 'p', false2_max_area => 'NaN')$$, '22023', NULL, 'NaN false2_max_area');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'x', snap => -1)$$, '22023', NULL, 'negative snap');
-- tables
SELECT throws_ok($$SELECT * FROM ppc_build_map('no_such_table', 'p', 'x')$$, '42P01', NULL, 'missing table');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'x', location_column => 'nope')$$, '42703', NULL, 'missing column');
CREATE TABLE t_bad.e_empty(geom geometry);
SELECT throws_ok($$SELECT * FROM ppc_build_map('e_empty', 'p', 'x')$$, '22023', NULL, 'empty edges table');
CREATE TABLE t_bad.p_dup(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_dup SELECT * FROM p UNION ALL SELECT * FROM p;
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p_dup', 'x')$$, '22023', NULL, 'duplicate parcel ids');
CREATE TABLE t_bad.e_3857(geom geometry);
INSERT INTO e_3857 SELECT ST_SetSRID(geom, 3857) FROM e;
SELECT throws_ok($$SELECT * FROM ppc_build_map('e_3857', 'p', 'x')$$, '22023', NULL, 'edges and parcels in different SRIDs');
SELECT is((SELECT count(*) FROM ppc.map WHERE name = 'x'), 0::bigint, 'failed builds leave no map behind');
-- a failed rebuild leaves the old map intact
SELECT throws_ok($$SELECT * FROM ppc_build_map('e_empty', 'p', 'keep')$$, '22023', NULL, 'failed rebuild of an existing map');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'keep'), 1::bigint, 'the old map is intact after a failed rebuild');
-- map names are identifiers: quoted, quotes and semicolons are just names
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('e', 'p', 'it''s; DROP TABLE ppc.map; --')$$, '42602', NULL,
                 'an unquoted map name that is no identifier is refused');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('e', 'p', '"it''s; DROP TABLE ppc.map; --"')$$, 'a map name with quotes and semicolons');
SELECT is((SELECT count(*) FROM ppc.map WHERE name = 'it''s; DROP TABLE ppc.map; --'), 1::bigint, 'stored under that name');
-- the internal row functions of ppc_build_map: rows only of the build being stored
SELECT throws_ok($$SELECT count(*) FROM _ppc_pending_faces()$$, '55000', NULL, 'no rows without a pending build');
-- a build started from inside the storing of another (here: an event
-- trigger a superuser put on CREATE TABLE, which fires when the build makes
-- the map's tables) is refused, and the rows never come from a replaced build
CREATE FUNCTION t_bad.nested_build() RETURNS event_trigger LANGUAGE plpgsql AS $$
BEGIN PERFORM count(*) FROM public.ppc_build_map('t_bad.e', 't_bad.p', 'nested'); END $$;
CREATE EVENT TRIGGER regress_ppc_nested ON ddl_command_end WHEN TAG IN ('CREATE TABLE') EXECUTE FUNCTION t_bad.nested_build();
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('e', 'p', 'outer')$$, '55000',
                 'ppc: ppc_build_map cannot run inside another ppc_build_map of this session',
                 'a build inside the storing of another is refused');
DROP EVENT TRIGGER regress_ppc_nested;
SELECT is((SELECT count(*) FROM ppc.map WHERE name IN ('outer', 'nested')), 0::bigint, 'and neither is stored');
CREATE FUNCTION t_bad.read_pending() RETURNS event_trigger LANGUAGE plpgsql AS $$
BEGIN PERFORM count(*) FROM public._ppc_pending_regions(); END $$;
CREATE EVENT TRIGGER regress_ppc_read_pending ON ddl_command_end WHEN TAG IN ('CREATE INDEX')
  EXECUTE FUNCTION t_bad.read_pending();
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('e', 'p', 'outer')$$,
                'reading the pending build beside ppc_build_map (a superuser''s event trigger) is safe');
DROP EVENT TRIGGER regress_ppc_read_pending;
SELECT throws_ok($$SELECT count(*) FROM _ppc_pending_edges()$$, '55000', NULL, 'stored: no rows pending');
-- locate / geocode
SELECT throws_ok($$SELECT ppc_locate('SRID=28992;POINT(5 5)'::geometry, 'no_such_map')$$, '42704', NULL, 'locate in a missing map');
SELECT throws_ok($$SELECT ppc_locate('POINT(5 5)'::geometry, 'keep')$$, '22023', NULL, 'locate a point without SRID');
SELECT is((ppc_locate('SRID=28992;POINT(500 500)'::geometry, 'keep')).postcode, NULL, 'a point outside the map gives NULL');
SELECT is((ppc_locate(ST_Transform('SRID=28992;POINT(5 5)'::geometry, 4326), 'keep')).postcode, '1234AB',
          'a point in another SRID is transformed');
SELECT is((ppc_locate('SRID=28992;POINT(10 5)'::geometry, 'keep')).face_id, 1, 'a point on a boundary goes to the lowest face id');
SELECT is((SELECT count(*) FROM ppc_geocode('9999ZZ', 'keep')), 0::bigint, 'geocoding an unknown postcode gives no row');
SELECT throws_ok($$SELECT * FROM ppc_coarse_regions('keep', 7)$$, '22023', NULL, 'coarse map with 7 positions');

-- privileges: a map is read by those granted SELECT on its tables; another
-- role may neither replace, drop, write, lock nor truncate it
CREATE ROLE regress_ppc_other;
GRANT USAGE ON SCHEMA t_bad TO regress_ppc_other;
SET LOCAL ROLE regress_ppc_other;
SELECT throws_ok($$SELECT * FROM ppc_faces('e', 'p')$$, '42501', NULL, 'a role without SELECT cannot read the input');
SELECT is((SELECT count(*) FROM ppc.maps WHERE name = 'keep'), 0::bigint, 'a map not granted to a role is not among its ppc.maps');
SELECT throws_ok($$SELECT ppc_postcode('SRID=28992;POINT(5 5)'::geometry, 'keep')$$, '42501', NULL,
                 'nor can it look up in it');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'keep')$$, '42501', NULL,
                 'nor build a map where it may not create tables');
RESET ROLE;
DO $$ DECLARE k text; BEGIN
  FOREACH k IN ARRAY ARRAY['faces', 'edges', 'regions', 'anomalies'] LOOP
    EXECUTE format('GRANT SELECT ON %s TO regress_ppc_other', ppc_map_table('keep', k));
  END LOOP;
END $$;
GRANT SELECT ON t_bad.e, t_bad.p TO regress_ppc_other;
GRANT CREATE ON SCHEMA t_bad TO regress_ppc_other;
SET LOCAL ROLE regress_ppc_other;
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'keep'), 1::bigint, 'granted SELECT, it reads the map');
SELECT is(ppc_postcode('SRID=28992;POINT(5 5)'::geometry, 'keep'), '1234AB', 'and looks up in it');
SELECT throws_ok($$SELECT * FROM ppc_build_map('e', 'p', 'keep')$$, '42501', NULL,
                 'nobody replaces another role''s map, even where it may create tables');
SELECT is((SELECT count(*) FROM ppc_build_map('e', 'p', 'other''s')), 1::bigint, 'another role builds a map of its own');
SELECT is((SELECT count(*) FROM ppc_voronoi_map('p', 'SRID=28992;POLYGON((0 0,20 0,20 10,0 10,0 0))'::geometry,
                                                '"other''s voronoi"')), 1::bigint,
          'and a Voronoi map of its own');
SELECT throws_ok($$SELECT ppc_drop_map('keep')$$, '42501', NULL, 'nor drops it');
SELECT throws_ok($$DELETE FROM ppc.map WHERE name = 'keep'$$, '42501', NULL, 'nor deletes its catalog row');
SELECT throws_ok(format('DELETE FROM %s', ppc_map_table('keep', 'regions')), '42501', NULL, 'nor its rows');
SELECT throws_ok($$DELETE FROM ppc.map WHERE name = 'other''s'$$, '42501', NULL,
                 'a role writes not even its own maps'' catalog rows by hand');
SELECT throws_ok(format('INSERT INTO %s(region_id, n_faces, n_addressed, n_assigned, n_parts, q, area, geom) '
                        'VALUES (99, 0, 0, 0, 0, 0, 0, ''SRID=28992;POINT(0 0)'')', ppc_map_table('keep', 'regions')),
                 '42501', NULL, 'nor adds rows to it');
SELECT throws_ok($$INSERT INTO ppc.map_region(map, region_id, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
                   VALUES ('keep', 1, 0, 0, 0, 0, 0, 0, 'SRID=28992;POINT(0 0)')$$, NULL, NULL,
                 'nor writes through the views of all maps (read-only)');
SELECT throws_ok($$LOCK TABLE ppc.map IN ACCESS EXCLUSIVE MODE$$, '42501', NULL, 'nor locks the catalog');
SELECT throws_ok(format('LOCK TABLE %s IN SHARE MODE', ppc_map_table('keep', 'regions')), '42501', NULL,
                 'nor the map''s tables, not even in SHARE mode');
SELECT throws_ok(format('TRUNCATE %s', ppc_map_table('keep', 'faces')), '42501', NULL, 'nor truncates them');
SELECT throws_ok($$UPDATE ppc.map SET q = 0$$, '42501', NULL, 'nor updates the catalog');
SELECT throws_ok(format('ALTER TABLE %s ADD COLUMN x integer', ppc_map_table('keep', 'faces')), '42501', NULL,
                 'nor alters the map''s tables');
SELECT throws_ok($$SELECT count(*) FROM _ppc_pending_faces()$$, '55000', NULL,
                 'the internal row functions give another role nothing (no build of its own is pending)');
RESET ROLE;
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'keep'), 1::bigint, 'the map survives (deleting its rows directly does nothing)');

SELECT * FROM finish();
ROLLBACK;
