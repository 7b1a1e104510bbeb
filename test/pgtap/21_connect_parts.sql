-- connect_parts (issue 20 item 1): faces without address change their
-- postcode where that joins a region's parts; addressed faces never move;
-- a map without parts to join is the same map.
BEGIN;
SELECT plan(11);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- P Q Q P over four cells without address: M3 gives the middle two Q and
-- cuts P in two; the corridor joins P
CREATE TEMP TABLE cp_e(geom geometry);
INSERT INTO cp_e SELECT ST_SetSRID(ST_Boundary(ST_MakeEnvelope(10 * i, y, 10 * i + 10, y + 10)), 28992)
  FROM generate_series(0, 3) i, (VALUES (0), (10)) v(y);
CREATE TEMP TABLE cp_p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO cp_p SELECT 't' || i, ST_SetSRID(ST_Point(10 * i + 5, 15), 28992), '11',
                        CASE WHEN i IN (0, 3) THEN '1000AA' ELSE '1000BB' END FROM generate_series(0, 3) i;
INSERT INTO cp_p SELECT 'u' || i, ST_SetSRID(ST_Point(10 * i + 5, 5), 28992), '11', NULL FROM generate_series(0, 3) i;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('cp_e', 'cp_p', 'cp_plain')$$, 'without connect_parts');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('cp_e', 'cp_p', 'cp_joined', connect_parts => true)$$, 'with it');
SELECT is((SELECT n_parts FROM ppc_map_regions('cp_plain') WHERE postcode = '1000AA'), 2, 'M3 leaves 1000AA in two parts');
SELECT is((SELECT string_agg(postcode || ':' || n_parts || ':' || round(area), ' ' ORDER BY postcode) FROM ppc_map_regions('cp_joined')),
          '1000AA:1:600 1000BB:1:200', 'connect_parts joins them through the cells below 1000BB');
SELECT is_empty($$SELECT f.parcel_id FROM ppc_map_faces('cp_joined') f JOIN cp_p p USING (parcel_id)
                  WHERE p.postcode IS NOT NULL AND f.postcodes <> ARRAY[p.postcode]$$, 'addressed faces keep their postcode');
SELECT is((SELECT ARRAY[(stats->>'connect_parts_before')::int, (stats->>'connect_parts_after')::int,
                        (stats->>'connect_corridors')::int] || (parameters->>'connect_parts')::boolean::int
           FROM ppc.map WHERE name = 'cp_joined'), ARRAY[3, 2, 1, 1], 'the catalog row: parts before and after, the corridor, the option');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('cp_e', 'cp_p', 'cp_null', connect_parts => NULL)$$, '22004',
                 'ppc: connect_parts must not be NULL', 'connect_parts NULL: refused');
-- the same input in another row order: the same map
CREATE TEMP TABLE cp_p2 AS SELECT * FROM cp_p ORDER BY parcel_id DESC;
CREATE TEMP TABLE cp_e2 AS SELECT * FROM cp_e ORDER BY ST_XMin(geom) DESC, ST_YMin(geom);
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('cp_e2', 'cp_p2', 'cp_joined2', connect_parts => true)$$, 'rows reversed');
SELECT is((SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('cp_joined2')),
          (SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('cp_joined')), 'the same regions, byte for byte');
-- the town has no region in parts: connect_parts changes nothing
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'cp_town', connect_parts => true)$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'cp_town0')$$, 'the town, with and without');
SELECT is((SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('cp_town')),
          (SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('cp_town0')), 'the town: the same map');

SELECT * FROM finish();
ROLLBACK;
