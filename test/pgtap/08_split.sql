-- The paper's recommendation 3 as an option: ppc_build_map(..., split_multi
-- => true) splits every face with k > 1 postcodes into k parts of equal
-- area, one postcode each, so that no region carries several postcodes.
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(19);

-- the parcels with several postcodes of the fixture town
CREATE TEMP TABLE multi AS
  SELECT parcel_id, geom, (SELECT array_agg(DISTINCT x ORDER BY x) FROM unnest(postcode) x) AS codes
  FROM town_parcels WHERE cardinality(postcode) > 1;
SELECT cmp_ok((SELECT count(*) FROM multi), '>', 0::bigint, 'the town has parcels with several postcodes');

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'split_default')$$,
                'the default build runs');
SELECT cmp_ok((SELECT count(*) FROM ppc.map_region WHERE map = 'split_default' AND cardinality(postcodes) > 1), '>',
              0::bigint, 'by default, regions with several postcodes (the paper''s choice)');

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'split', split_multi => true)$$,
                'the build with split_multi runs');
SELECT is((SELECT parameters->>'split_multi' FROM ppc.map WHERE name = 'split'), 'true', 'the option is recorded');
SELECT is((SELECT (stats->>'split_faces')::bigint FROM ppc.map WHERE name = 'split'), (SELECT count(*) FROM multi),
          'every face with several postcodes was split');
SELECT is((SELECT (stats->>'split_parts')::bigint FROM ppc.map WHERE name = 'split'),
          (SELECT sum(cardinality(codes)) FROM multi), 'into as many parts as it has postcodes (the town''s are convex)');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'split' AND cardinality(postcodes) > 1), 0::bigint,
          'no region carries several postcodes');
SELECT is((SELECT count(*) FROM ppc.map_anomaly WHERE map = 'split' AND kind = 'split_failed'), 0::bigint,
          'no split failed');

-- every postcode of a split parcel got one part of 1/k of the parcel's area
SELECT is((SELECT count(*) FROM multi m, unnest(m.codes) c WHERE NOT EXISTS (
             SELECT 1 FROM ppc.map_face f WHERE f.map = 'split' AND f.parcel_id = m.parcel_id AND f.postcodes = ARRAY[c])),
          0::bigint, 'each postcode of a split parcel has a part of that parcel');
SELECT is((SELECT count(*) FROM (
             SELECT m.parcel_id FROM multi m JOIN ppc.map_face f ON f.map = 'split' AND f.parcel_id = m.parcel_id
             GROUP BY m.parcel_id, cardinality(m.codes)
             HAVING max(f.area) - min(f.area) > 1e-6 * sum(f.area)
                 OR count(*) <> cardinality(m.codes)) x), 0::bigint,
          'the parts of a parcel have equal areas');
SELECT is((SELECT count(*) FROM multi m JOIN ppc.map_face f ON f.map = 'split' AND f.parcel_id = m.parcel_id
           WHERE f.origin <> 'addressed' OR f.iteration <> 0), 0::bigint, 'parts stay addressed faces of iteration 0');
SELECT is((SELECT count(*) FROM ppc.map_edge e
           JOIN ppc.map_face l ON l.map = e.map AND l.face_id = e.left_face
           JOIN ppc.map_face r ON r.map = e.map AND r.face_id = e.right_face
           WHERE e.map = 'split' AND e.kind = 'split' AND l.parcel_id IS DISTINCT FROM r.parcel_id), 0::bigint,
          'split edges separate parts of one parcel (edge kind split)');

-- the map is still a planar partition, and lookups answer with one postcode
SELECT ok((SELECT abs(sum(area) - ST_Area(ST_Union(geom))) < 1e-6 * sum(area) AND bool_and(ST_IsValid(geom))
           FROM ppc.map_region WHERE map = 'split'), 'regions are valid and do not overlap');
SELECT ok((SELECT abs((SELECT sum(area) FROM ppc.map_region WHERE map = 'split') - sum(area)) < 1e-6 * sum(area)
           FROM ppc.map_face WHERE map = 'split'), 'regions cover exactly the faces');
SELECT is((SELECT count(*) FROM multi m WHERE NOT (SELECT ARRAY[ppc_postcode(m.geom, 'split')] <@ m.codes)),
          0::bigint, 'at a split parcel''s location point: one of its postcodes');

-- shuffled input rows: the same split map
CREATE TEMP TABLE e2 AS SELECT * FROM town_edges ORDER BY md5(edge_id::text);
CREATE TEMP TABLE p2 AS SELECT * FROM town_parcels ORDER BY md5(parcel_id);
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('e2', 'p2', 'split_shuffled', split_multi => true)$$,
                'the shuffled build runs');
SELECT is((SELECT md5(string_agg(postcode || ST_AsEWKB(geom)::text, '|' ORDER BY region_id)) FROM ppc.map_region WHERE map = 'split_shuffled'),
          (SELECT md5(string_agg(postcode || ST_AsEWKB(geom)::text, '|' ORDER BY region_id)) FROM ppc.map_region WHERE map = 'split'),
          'shuffled input rows give byte-identical regions');

-- bad input
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'split_null', split_multi => NULL)$$,
                 '22004', 'ppc: split_multi must not be NULL', 'split_multi NULL is refused');

SELECT * FROM finish();
ROLLBACK;
