-- Hardening (issue 15): stored rows are untrusted input, one role cannot
-- change another's maps or answers, degenerate builds keep the old map,
-- arguments at their extremes get clear errors before any work.
BEGIN;
SELECT plan(44);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
CREATE SCHEMA t_h;
SET LOCAL search_path = t_h, public;

CREATE ROLE regress_ppc_alice;
CREATE ROLE regress_ppc_bob;
GRANT USAGE ON SCHEMA t_h TO regress_ppc_alice, regress_ppc_bob;
GRANT SELECT ON public.small_edges, public.small_parcels TO regress_ppc_alice, regress_ppc_bob;
-- a point inside each region of alice's map, to look up
CREATE TABLE t_h.probe(region_id integer, postcode text, p geometry);
GRANT SELECT ON t_h.probe TO regress_ppc_alice, regress_ppc_bob;

SET LOCAL ROLE regress_ppc_alice;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'alice')$$,
                'alice builds a map');
RESET ROLE;
INSERT INTO t_h.probe SELECT g.region_id, g.postcode, ST_PointOnSurface(g.geom) FROM ppc.map_region g
WHERE g.map = 'alice' AND g.postcode IS NOT NULL;
SELECT is((SELECT o.rolname::text FROM ppc.map m JOIN pg_roles o ON o.oid = m.owner WHERE m.name = 'alice'),
          'regress_ppc_alice', 'the map''s owner is stored as the role''s OID');

-- ---- crash 1: a region_id at the top of int4, written by hand ----
INSERT INTO ppc.map_region(map, region_id, postcode, postcodes, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
SELECT 'alice', 2147483647, 'HUGE1', '{HUGE1}', 1, 1, 0, 1, 1, 1, ST_Translate(g.geom, 100000, 0)
FROM ppc.map_region g WHERE g.map = 'alice' AND g.region_id = (SELECT min(region_id) FROM t_h.probe);
SET LOCAL ROLE regress_ppc_bob;
SELECT results_eq(
  $$SELECT l.postcode, l.region_id FROM ppc_locate_many(ARRAY[(SELECT ST_Translate(p, 100000, 0) FROM t_h.probe
                                                              ORDER BY region_id LIMIT 1)], 'alice') l$$,
  $$VALUES ('HUGE1'::text, 2147483647)$$,
  'region_id 2147483647 written by hand: answered, no crash');
SELECT is((SELECT count(*) FROM t_h.probe t JOIN ppc_locate_many((SELECT array_agg(p ORDER BY region_id) FROM t_h.probe), 'alice') l
           ON l.ord = (SELECT count(*) FROM t_h.probe u WHERE u.region_id <= t.region_id)
           WHERE l.region_id = t.region_id AND l.postcode = t.postcode),
          (SELECT count(*) FROM t_h.probe), 'and every other region still answers right');
RESET ROLE;
-- other hostile region rows: an id below 1, another SRID, an overlong postcode
INSERT INTO ppc.map_region(map, region_id, postcode, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
VALUES ('alice', -5, 'NEG', 1, 1, 0, 1, 1, 1, 'SRID=28992;POLYGON((0 0,1 0,1 1,0 0))');
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'alice')$$, 'XX001',
                 'ppc: map "alice": a row of ppc.map_region has region_id -5, not > 0', 'a region_id below 1: a clear error');
RESET ROLE;
UPDATE ppc.map_region SET region_id = 2147483646, geom = 'SRID=3857;POLYGON((0 0,1 0,1 1,0 0))' WHERE map = 'alice' AND region_id = -5;
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'alice')$$, 'XX001',
                 'ppc: map "alice": region 2147483646 is in SRID 3857, the map in SRID 28992', 'a region in another SRID: a clear error');
RESET ROLE;
UPDATE ppc.map_region SET geom = 'SRID=28992;POLYGON((0 0,1 0,1 1,0 0))', postcode = repeat('x', 3000)
WHERE map = 'alice' AND region_id = 2147483646;
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'alice')$$, 'XX001',
                 NULL, 'an overlong postcode: a clear error');
RESET ROLE;
UPDATE ppc.map_region SET region_id = 2147483645 WHERE map = 'alice' AND region_id = 2147483647;
SELECT throws_ok($$UPDATE ppc.map_region SET region_id = 2147483645, postcode = 'DUP'
                   WHERE map = 'alice' AND region_id = 2147483646$$, '23505',
                 NULL, 'a duplicate region_id cannot even be written (primary key)');
DELETE FROM ppc.map_region WHERE map = 'alice' AND region_id >= 2147483645;

-- ---- crash 2: a ring of 92,801 points zig-zagging between two corners ----
INSERT INTO ppc.map_region(map, region_id, postcode, n_faces, n_addressed, n_assigned, n_parts, q, area, geom)
SELECT 'alice', 2147483600, 'ZIGZAG', 1, 1, 0, 1, 1, 1,
       ST_SetSRID(ST_MakePolygon(ST_MakeLine(array_agg(CASE WHEN i % 2 = 0 THEN ST_MakePoint(-50000, -50000)
                                                            ELSE ST_MakePoint(-40000, -40000 + (i % 7)) END ORDER BY i))), 28992)
FROM generate_series(0, 92800) i;
CREATE FUNCTION t_h.try_locate(map_name text) RETURNS text LANGUAGE plpgsql AS $$
BEGIN
  PERFORM count(*) FROM ppc_locate_many((SELECT array_agg(p) FROM t_h.probe), map_name);
  RETURN 'answered';
EXCEPTION WHEN OTHERS THEN RETURN SQLSTATE;
END $$;
SET LOCAL ROLE regress_ppc_bob;
SELECT ok(t_h.try_locate('alice') IN ('answered', '54000', '53200'),
          'a 92,801-point zig-zag ring written by hand: answered or a clear resource error, no crash');
SELECT is((SELECT count(*) FROM t_h.probe t JOIN ppc_locate_many((SELECT array_agg(p ORDER BY region_id) FROM t_h.probe), 'alice') l
           ON l.ord = (SELECT count(*) FROM t_h.probe u WHERE u.region_id <= t.region_id)
           WHERE l.region_id = t.region_id),
          (SELECT count(*) FROM t_h.probe), 'and the regions are still answered right');
RESET ROLE;
DELETE FROM ppc.map_region WHERE map = 'alice' AND region_id = 2147483600;

-- ---- the locator cache sees rows changed by hand ----
SET LOCAL ROLE regress_ppc_bob;
SELECT is((SELECT l.postcode FROM ppc_locate_many(ARRAY[(SELECT p FROM t_h.probe ORDER BY region_id LIMIT 1)], 'alice') l),
          (SELECT postcode FROM t_h.probe ORDER BY region_id LIMIT 1), 'cached: the first region answers');
RESET ROLE;
DELETE FROM ppc.map_region WHERE map = 'alice' AND region_id = (SELECT min(region_id) FROM t_h.probe);
SELECT is((SELECT rows_changed FROM ppc.map WHERE name = 'alice'), 10::bigint, 'the map row counts the rows changed by hand');
SET LOCAL ROLE regress_ppc_bob;
SELECT is((SELECT l.postcode FROM ppc_locate_many(ARRAY[(SELECT p FROM t_h.probe ORDER BY region_id LIMIT 1)], 'alice') l),
          NULL, 'after its rows were deleted by hand the cached locator is rebuilt: no answer');
RESET ROLE;

-- ---- a degenerate rebuild keeps the old map ----
CREATE TABLE t_h.open_edges(geom geometry);
INSERT INTO t_h.open_edges VALUES ('SRID=28992;LINESTRING(0 0,10 0,10 10)');
CREATE TABLE t_h.far_parcels AS SELECT parcel_id, ST_Translate(geom, 1e6, 0) AS geom, culture_code, postcode FROM public.small_parcels;
GRANT SELECT ON t_h.open_edges, t_h.far_parcels TO regress_ppc_alice;
SET LOCAL ROLE regress_ppc_alice;
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('t_h.open_edges', 'public.small_parcels', 'alice')$$, '22023',
                 'ppc: the edges enclose no face, so the map would have no region', 'edges that close no ring: an ERROR');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.far_parcels', 'alice')$$, '22023',
                 'ppc: no face of the map got a postcode, so the map would have no postcode region',
                 'every parcel outside the faces: an ERROR');
SELECT is(ppc_postcode((SELECT p FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'alice'),
          (SELECT postcode FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'and the old map still answers');
RESET ROLE;

-- ---- another role cannot touch alice's map ----
SET LOCAL ROLE regress_ppc_bob;
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'alice')$$, '42501',
                 'ppc: map "alice" belongs to role regress_ppc_alice', 'bob cannot replace alice''s_map');
SELECT throws_ok($$SELECT ppc_drop_map('alice')$$, '42501', NULL, 'nor drop it');
SELECT throws_ok($$SELECT * FROM _ppc_store_map('alice', 28992, '', '', '{}', '{}', 1, NULL, NULL, NULL, NULL)$$,
                 '42501', NULL, 'nor overwrite it through the internal store');
SELECT throws_ok($$SELECT count(*) FROM ppc_voronoi_map('public.small_parcels', NULL, 'alice')$$, '42501', NULL,
                 'nor with a Voronoi map');
SELECT lives_ok($$SELECT * FROM _ppc_store_map('bob', 28992, '', '', '{}', '{}', 1, NULL, NULL, NULL, NULL)$$,
                'the internal store writes only the caller''s own map');
SELECT is((SELECT owner FROM ppc.maps WHERE name = 'bob'), 'regress_ppc_bob'::name, 'owned by the caller');
RESET ROLE;

-- ---- a dropped owner: the map stays, nobody inherits it ----
CREATE ROLE regress_ppc_carol;
GRANT SELECT ON public.small_edges, public.small_parcels TO regress_ppc_carol;
SET LOCAL ROLE regress_ppc_carol;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'carol')$$,
                'carol builds a map');
RESET ROLE;
DROP OWNED BY regress_ppc_carol;
DROP ROLE regress_ppc_carol;
SELECT is((SELECT owner FROM ppc.maps WHERE name = 'carol'), NULL, 'her role dropped, the map stays without owner name');
SELECT ok((SELECT ppc_postcode((SELECT p FROM t_h.probe ORDER BY region_id DESC LIMIT 1), 'carol')) IS NOT NULL,
          'and still answers');
CREATE ROLE regress_ppc_carol;
GRANT SELECT ON public.small_edges, public.small_parcels TO regress_ppc_carol;
SET LOCAL ROLE regress_ppc_carol;
SELECT throws_ok($$SELECT ppc_drop_map('carol')$$, '42501', NULL, 'a new role of the same name does not inherit it');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'carol')$$,
                 '42501', NULL, 'nor replaces it');
RESET ROLE;
SELECT is(ppc_drop_map('carol'), true, 'a superuser drops it');
DROP OWNED BY regress_ppc_carol;
DROP ROLE regress_ppc_carol;

-- ---- arguments at their extremes: clear errors before any work ----
SET LOCAL ROLE regress_ppc_alice;
SELECT throws_ok(format($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', %L)$$, repeat('m', 300)),
                 '42622', 'ppc: map_name is 300 bytes long, at most 256 are allowed', 'a map name too long for the index');
SELECT throws_ok(format($$SELECT * FROM _ppc_store_map(%L, 28992, '', '', '{}', '{}', 1, NULL, NULL, NULL, NULL)$$, repeat('m', 300)),
                 '42622', NULL, 'also for the internal store');
SELECT throws_ok(format($$SELECT count(*) FROM ppc_voronoi_map('public.small_parcels', NULL, %L)$$, repeat('m', 300)),
                 '42622', NULL, 'and for a Voronoi map');
SELECT is(ppc_drop_map(repeat('m', 300), if_exists => true), false, 'no map has such a name to drop');
SELECT throws_ok($$SELECT ppc_drop_map('no_such_map')$$, '42704', 'ppc: there is no map "no_such_map"',
                 'dropping a map that does not exist: an error, as for DROP TABLE');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', snap => 1e-300)$$,
                 '22023', NULL, 'snap 1e-300');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', snap => 1e300)$$,
                 '22023', NULL, 'snap 1e300');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', arc_tolerance => 1e-300)$$,
                 '22023', NULL, 'arc_tolerance 1e-300 (below snap)');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', steiner_spacing => 1e-300)$$,
                 '22023', NULL, 'steiner_spacing 1e-300');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', steiner_spacing => 1e300,
                                                      false2_max_area => 1e300, arc_tolerance => 1e300)$$,
                'steiner_spacing, false2_max_area and arc_tolerance 1e300 are just large');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'x', steiner_spacing => -1e-300)$$,
                 '22023', NULL, 'steiner_spacing below 0');
RESET ROLE;
CREATE TABLE t_h.p_long AS SELECT * FROM public.small_parcels;
UPDATE t_h.p_long SET postcode = ARRAY[repeat('9', 65)] WHERE parcel_id = (SELECT min(parcel_id) FROM t_h.p_long WHERE postcode IS NOT NULL);
CREATE TABLE t_h.p_many AS SELECT * FROM t_h.p_long;
UPDATE t_h.p_many SET postcode = (SELECT array_agg(lpad(i::text, 4, '0') || 'AB') FROM generate_series(1, 300) i)
WHERE parcel_id = (SELECT min(parcel_id) FROM t_h.p_long WHERE postcode IS NOT NULL);
CREATE TABLE t_h.e_unknown_srid AS SELECT ST_SetSRID(geom, 990001) AS geom FROM public.small_edges;
CREATE TABLE t_h.p_unknown_srid AS SELECT parcel_id, ST_SetSRID(geom, 990001) AS geom, culture_code, postcode FROM public.small_parcels;
CREATE TABLE t_h.p_cols AS SELECT * FROM public.small_parcels;
GRANT SELECT ON t_h.p_long, t_h.p_many, t_h.e_unknown_srid, t_h.p_unknown_srid TO regress_ppc_alice;
GRANT SELECT (parcel_id, geom, culture_code, postcode) ON t_h.p_cols TO regress_ppc_alice;
SET LOCAL ROLE regress_ppc_alice;
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.p_long', 'x')$$, '22023', NULL,
                 'a postcode of 65 characters');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.p_many', 'x')$$, '22023', NULL,
                 'a parcel with 300 postcodes');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('t_h.e_unknown_srid', 't_h.p_unknown_srid', 'x')$$, '22023',
                 'ppc: SRID 990001 is not in spatial_ref_sys', 'an SRID PostGIS does not know');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('public.small_edges', 't_h.p_cols', 'cols')$$,
                'a caller with column privileges only builds');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'cols'),
          (SELECT count(*) FROM ppc_build_map('public.small_edges', 'public.small_parcels', 'full')),
          'the same map as with SELECT on the whole table');
RESET ROLE;

SELECT * FROM finish();
ROLLBACK;
