-- Batch reverse geocoding, ppc_locate_many: answered in C by a grid over the
-- region rings, kept in the backend per map. It must give exactly what a
-- GiST search per point gives (ppc_postcode), boundaries included, and
-- notice when the map it cached is rebuilt, dropped, or when the name means
-- another map (another schema first in search_path).
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(20);

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'lm')$$, 'a map is built');

-- parcel points, random points around the map, every region vertex, and
-- the midpoints of the map's two-point edges (points on boundaries)
CREATE TEMP TABLE pts AS
  SELECT row_number() OVER () AS i, g FROM (
    SELECT geom AS g FROM town_parcels
    UNION ALL
    SELECT ST_SetSRID(ST_MakePoint(ST_XMin(e) - 50 + (ST_XMax(e) - ST_XMin(e) + 100) * ((k * 7919) % 1000) / 1000.0,
                                   ST_YMin(e) - 50 + (ST_YMax(e) - ST_YMin(e) + 100) * ((k * 104729) % 997) / 997.0), 28992)
    FROM (SELECT ST_Extent(geom)::geometry AS e FROM ppc.map_region WHERE map = 'lm') x, generate_series(1, 5000) k
    UNION ALL
    SELECT (ST_DumpPoints(geom)).geom FROM ppc.map_region WHERE map = 'lm'
    UNION ALL
    SELECT ST_LineInterpolatePoint(geom, 0.5) FROM ppc.map_edge WHERE map = 'lm' AND ST_NPoints(geom) = 2) s;
CREATE TEMP TABLE got AS SELECT * FROM ppc_locate_many((SELECT array_agg(g ORDER BY i) FROM pts), 'lm');
SELECT is((SELECT count(*) FROM got), (SELECT count(*) FROM pts), 'one row per point');
SELECT is((SELECT count(*) FROM got g JOIN pts p ON p.i = g.ord), (SELECT count(*) FROM pts), 'ord numbers the points 1..n');
SELECT is((SELECT count(*) FROM pts p JOIN got g ON g.ord = p.i WHERE g.postcode IS DISTINCT FROM ppc_postcode(p.g, 'lm')),
          0::bigint, 'the same postcode as a GiST search per point, at every point (vertices and edges included)');
SELECT is((SELECT count(*) FROM got g JOIN ppc.map_region r ON r.map = 'lm' AND r.region_id = g.region_id
           WHERE r.postcode IS DISTINCT FROM g.postcode), 0::bigint, 'region_id and postcode agree');
SELECT cmp_ok((SELECT count(*) FROM got WHERE postcode IS NULL), '>', 0::bigint, 'points outside the map get NULL');

-- NULL, empty and foreign-SRID points
SELECT results_eq(
  $$SELECT ord, postcode FROM ppc_locate_many(ARRAY[NULL, 'SRID=28992;POINT EMPTY'::geometry,
      (SELECT ST_Transform(geom, 4326) FROM town_parcels ORDER BY parcel_id LIMIT 1)], 'lm')$$,
  $$VALUES (1, NULL::text), (2, NULL), (3, (SELECT ppc_postcode(geom, 'lm') FROM town_parcels ORDER BY parcel_id LIMIT 1))$$,
  'NULL and empty points give NULL; a point in another SRID is transformed');
SELECT is((SELECT count(*) FROM ppc_locate_many('{}'::geometry[], 'lm')), 0::bigint, 'no points, no rows');

-- bad input: clear errors
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'no_such_map')$$,
                 '42704', 'ppc: there is no map "no_such_map"', 'an unknown map is an error');
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry,
                   'SRID=28992;POLYGON((0 0,1 0,1 1,0 0))'], 'lm')$$,
                 '22023', 'ppc: element 2 of points is a ST_Polygon, not a point', 'a non-point element is an error');
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['POINT(0 0)'::geometry], 'lm')$$,
                 '22023', NULL, 'a point without SRID is an error');

-- The cached grid follows the map: rebuilt without M2, the regions change
CREATE TEMP TABLE before AS SELECT * FROM got;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'lm', skeletonize => false)$$,
                'the map is rebuilt with other regions');
CREATE TEMP TABLE after AS SELECT * FROM ppc_locate_many((SELECT array_agg(g ORDER BY i) FROM pts), 'lm');
SELECT is((SELECT count(*) FROM pts p JOIN after a ON a.ord = p.i WHERE a.postcode IS DISTINCT FROM ppc_postcode(p.g, 'lm')),
          0::bigint, 'after the rebuild the answers are the new map''s');
SELECT cmp_ok((SELECT count(*) FROM before b JOIN after a USING (ord) WHERE a.region_id IS DISTINCT FROM b.region_id), '>',
              0::bigint, 'and they did change');
-- A map of the same name in a schema earlier in search_path: the name now
-- means that map, and the cache follows (it is keyed on the map, not the name)
CREATE SCHEMA lm_other;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'lm_other.lm')$$,
                'a map of that name in another schema, as first built');
SET LOCAL search_path = lm_other, public;
CREATE TEMP TABLE other AS SELECT * FROM ppc_locate_many((SELECT array_agg(g ORDER BY i) FROM pts), 'lm');
SELECT is((SELECT count(*) FROM before b JOIN other o USING (ord) WHERE o.region_id IS DISTINCT FROM b.region_id
             OR o.postcode IS DISTINCT FROM b.postcode), 0::bigint,
          'with that schema first in search_path, ''lm'' is answered from that map');
SELECT is((SELECT count(*) FROM ppc_locate_many((SELECT array_agg(g ORDER BY i) FROM pts), 'public.lm') a
           JOIN after USING (ord) WHERE a.region_id IS DISTINCT FROM after.region_id), 0::bigint,
          'and ''public.lm'' from the rebuilt one');
RESET search_path;
SELECT is((SELECT count(*) FROM pts p JOIN ppc_locate_many((SELECT array_agg(g ORDER BY i) FROM pts), 'lm') a ON a.ord = p.i
           WHERE a.postcode IS DISTINCT FROM ppc_postcode(p.g, 'lm')), 0::bigint,
          'back on the default search_path, the rebuilt map again');
SELECT lives_ok($$SELECT ppc_drop_map('lm')$$, 'the map is dropped');
SELECT throws_ok($$SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(0 0)'::geometry], 'lm')$$,
                 '42704', NULL, 'a dropped map is not answered from the cache');

SELECT * FROM finish();
ROLLBACK;
