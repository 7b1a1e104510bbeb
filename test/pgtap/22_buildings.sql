-- buildings => footprints (issue 20 item 2; the paper's section 5.2,
-- recommendation 5): the faces a footprint reaches into keep one postcode
-- set, so no region boundary cuts it, apart from the footprints the input
-- itself makes a cut of (over two addresses of different postcodes), which
-- are reported.
BEGIN;
SELECT plan(30);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- north row (y 20..40): A (x 0..20, y 20..30, 1000AA), G above it (no
-- address), B (20..40, no address: 10 m along A, 20 m along C), C (40..60,
-- 1000BB), D (60..80, 1000CC); the street (y 0..20, culture 41) across;
-- south row (y -20..0): E (0..40, 1000DD) and F (40..80, 1000EE)
CREATE TEMP TABLE bd_e(geom geometry);
INSERT INTO bd_e VALUES
  ('SRID=28992;LINESTRING(0 -20,80 -20,80 40,0 40,0 -20)'), ('SRID=28992;LINESTRING(0 0,80 0)'),
  ('SRID=28992;LINESTRING(0 20,80 20)'), ('SRID=28992;LINESTRING(0 30,20 30)'), ('SRID=28992;LINESTRING(20 20,20 40)'),
  ('SRID=28992;LINESTRING(40 20,40 40)'), ('SRID=28992;LINESTRING(60 20,60 40)'), ('SRID=28992;LINESTRING(40 0,40 -20)');
CREATE TEMP TABLE bd_p(parcel_id text PRIMARY KEY, geom geometry, culture_code text, postcode text);
INSERT INTO bd_p VALUES
  ('A', 'SRID=28992;POINT(10 25)', '11', '1000AA'), ('G', 'SRID=28992;POINT(10 35)', '11', NULL),
  ('B', 'SRID=28992;POINT(30 30)', '11', NULL), ('C', 'SRID=28992;POINT(50 30)', '11', '1000BB'),
  ('D', 'SRID=28992;POINT(70 30)', '11', '1000CC'), ('street', 'SRID=28992;POINT(5 10)', '41', NULL),
  ('E', 'SRID=28992;POINT(20 -10)', '11', '1000DD'), ('F', 'SRID=28992;POINT(60 -10)', '11', '1000EE');
-- footprints: over A and B; across the street's centreline (the paper's
-- town hall on a road parcel); over C and D (a cut the input makes)
CREATE TEMP TABLE bd_b(building_id text PRIMARY KEY, geom geometry);
INSERT INTO bd_b VALUES ('ab', 'SRID=28992;POLYGON((15 22,25 22,25 28,15 28,15 22))'),
  ('street', 'SRID=28992;POLYGON((50 6,56 6,56 14,50 14,50 6))'),
  ('cd', 'SRID=28992;POLYGON((58 25,62 25,62 35,58 35,58 25))');

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_plain')$$, 'without buildings');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_held', buildings => 'bd_b')$$, 'with buildings');
SELECT is((SELECT string_agg(building_id, ' ' ORDER BY building_id) FROM ppc_buildings_cut_list('bd_plain', 'bd_b')),
          'ab cd street', 'without: M3 and the skeleton cut all three');
SELECT is((SELECT string_agg(building_id, ' ' ORDER BY building_id) FROM ppc_buildings_cut_list('bd_held', 'bd_b')),
          'cd', 'with: only the footprint over two addresses is cut');
SELECT is((SELECT string_agg(kind || ': ' || detail, E'\n') FROM ppc_map_anomalies('bd_held') WHERE kind LIKE 'building%'),
          'building_cut_unavoidable: building cd reaches into addressed faces of 2 postcode sets ({1000BB}, {1000CC}): '
          'a region boundary must cut it; the faces without postcode among them are assigned on their own',
          'and it is reported, with the postcodes');
SELECT ok((SELECT ST_HausdorffDistance(geom, (SELECT ST_Buffer(geom, -0.05) FROM bd_b WHERE building_id = 'cd')) < 0.001
           FROM ppc_map_anomalies('bd_held') WHERE kind = 'building_cut_unavoidable'),
          'the report''s geometry is the footprint (shrunk by the tolerance)');
SELECT is((SELECT postcodes || iteration::text FROM ppc_map_faces('bd_held') WHERE parcel_id = 'B'), ARRAY['1000AA', '1'],
          'B takes the postcode of the house it shares with A, in the first round');
SELECT is((SELECT postcodes FROM ppc_map_faces('bd_plain') WHERE parcel_id = 'B'), ARRAY['1000BB'],
          '(without: the longer boundary, 1000BB)');
SELECT is((SELECT count(DISTINCT f.postcodes)::int FROM ppc_map_faces('bd_held') f, bd_b b
           WHERE b.building_id = 'street' AND ST_Intersects(f.geom, ST_Buffer(b.geom, -0.05))), 1,
          'the street''s pieces under the footprint have one postcode');
SELECT is((SELECT count(*)::int FROM ppc_map_faces('bd_held') f, bd_b b
           WHERE b.building_id = 'street' AND ST_Intersects(f.geom, ST_Buffer(b.geom, -0.05))), 2,
          '(two pieces: the skeleton still runs through it)');
SELECT is((SELECT ARRAY[(stats->>'buildings')::int, (stats->>'building_groups')::int, (stats->>'buildings_cut_unavoidable')::int]
           FROM ppc.map WHERE name = 'bd_held'), ARRAY[3, 3, 1], 'the catalog row: footprints, groups, unavoidable cuts');
SELECT is((SELECT parameters->>'buildings' || ' ' || (parameters->>'building_tolerance') FROM ppc.map WHERE name = 'bd_held'),
          'pg_temp_' || (SELECT substring(nspname FROM 'pg_temp_(.*)') FROM pg_namespace WHERE oid = pg_my_temp_schema())
          || '.bd_b 0.05', '... and the arguments');
SELECT is_empty($$SELECT * FROM ppc_validate('bd_held') WHERE kind IN ('gap', 'overlap', 'invalid_region', 'addressed_cut') AND n > 0$$,
                'a valid map: no gaps, overlaps, invalid regions or addressed parcels cut');

-- the same footprints in another SRID, in another order: the same map
CREATE TEMP TABLE bd_b2 AS SELECT building_id, ST_Transform(geom, 4326) AS geom FROM bd_b ORDER BY building_id DESC;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_held2', buildings => 'bd_b2')$$, 'footprints in EPSG:4326');
SELECT is((SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('bd_held2')),
          (SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('bd_held')), 'the same regions, byte for byte');
-- the generated town's houses lie inside their parcels: the same map
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'bd_town', buildings => 'town_buildings')$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'bd_town0')$$, 'the town, with and without');
SELECT is((SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('bd_town')),
          (SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('bd_town0')), 'the town: the same map');

-- the messy town (SRID 3035, a river, gaps and slivers, an extent) with
-- its houses and a round footprint over the middle of every tenth street
-- centreline (a passage over the street): the skeleton cuts those, and the
-- option holds each one's pieces together
CREATE TEMP TABLE bd_messy AS
  SELECT building_id, geom FROM messy_buildings
  UNION ALL SELECT 1000000 + street_id, ST_Buffer(ST_LineInterpolatePoint(geom, 0.5), 0.35 * width)
  FROM messy_centrelines WHERE street_id % 10 = 0;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', 'bd_messy0', extent => (SELECT geom FROM messy_extent))$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', 'bd_messy',
                                                               extent => (SELECT geom FROM messy_extent), buildings => 'bd_messy')$$,
                'the messy town, without and with its footprints');
SELECT cmp_ok((SELECT n_cut FROM ppc_buildings_cut('bd_messy0', 'bd_messy')), '>=', 10::bigint,
              'without: the passages over the streets are cut');
SELECT is((SELECT n_cut FROM ppc_buildings_cut('bd_messy', 'bd_messy')), 0::bigint, 'with: none');
SELECT is_empty($$SELECT * FROM ppc_validate('bd_messy', extent => (SELECT geom FROM messy_extent))
                  WHERE kind IN ('gap', 'overlap', 'invalid_region', 'addressed_cut', 'outside_extent') AND n > 0$$,
                'and the map still tiles the extent: no gaps, overlaps or addressed parcels cut');

-- bad input: clear errors, nothing stored
CREATE TEMP TABLE bd_points(geom geometry);
INSERT INTO bd_points VALUES ('SRID=28992;POLYGON((1 1,2 1,2 2,1 1))'), ('SRID=28992;POINT(1 1)');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_bad', buildings => 'bd_points')$$, '22023',
                 NULL, 'a footprint that is a point: refused');
CREATE TEMP TABLE bd_nogeom(building_id text, outline text);
SELECT throws_like($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_bad', buildings => 'bd_nogeom')$$,
                   'ppc: table pg_temp%.bd_nogeom (buildings) has no geometry column and none named "geom"', 'no geometry column');
CREATE TEMP TABLE bd_nosrid(geom geometry);
INSERT INTO bd_nosrid VALUES ('POLYGON((1 1,2 1,2 2,1 1))');
SELECT throws_like($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_bad', buildings => 'bd_nosrid')$$,
                   '%has SRID 0, the edges have 28992', 'a footprint without SRID');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_bad', buildings => 'bd_b', building_tolerance => 0)$$,
                 '22023', NULL, 'building_tolerance 0: refused');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_bad', buildings => 'bd_b', building_tolerance => NULL)$$,
                 '22004', 'ppc: building_tolerance must not be NULL', 'building_tolerance NULL: refused');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('bd_e', 'bd_p', 'bd_bad', buildings => 'bd_b', two_phase => true)$$,
                 '0A000', 'ppc: buildings cannot be combined with two_phase', 'with two_phase: refused');
-- another role's footprints it may not read
CREATE TABLE bd_private AS SELECT * FROM bd_b;
REVOKE ALL ON bd_private FROM PUBLIC;
CREATE ROLE regress_ppc_bd_bob;
CREATE SCHEMA bd_bob AUTHORIZATION regress_ppc_bd_bob;
GRANT SELECT ON town_edges, town_parcels TO regress_ppc_bd_bob;
SET LOCAL ROLE regress_ppc_bd_bob;
SELECT throws_like($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'bd_bob.bd_bad', buildings => 'bd_private')$$,
                   'ppc: permission denied for table %bd_private', 'another role''s footprints it may not read: refused');
RESET ROLE;
SELECT is_empty($$SELECT 1 FROM ppc.map WHERE name = 'bd_bad'$$, 'nothing stored by the refused calls');
SELECT is_empty($$SELECT 1 FROM pg_tables WHERE schemaname = 'bd_bob'$$, '... and no table left in the other role''s schema');

SELECT * FROM finish();
ROLLBACK;
