-- M3/M4, the stored map and reverse geocoding on a generated town: the
-- acceptance tests of the M3/M4 issue.
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(29);

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'town')$$, 'ppc_build_map runs');
SELECT is((SELECT count(*) FROM ppc.map WHERE name = 'town'), 1::bigint, 'the map is stored');
SELECT ok((SELECT bool_and(ST_IsValid(geom)) FROM ppc.map_region WHERE map = 'town'), 'every region is valid');
SELECT ok((SELECT abs(sum(area) - ST_Area(ST_Union(geom))) < 1e-6 * sum(area) FROM ppc.map_region WHERE map = 'town'),
          'regions do not overlap (sum of areas = area of the union)');
SELECT ok((SELECT abs((SELECT sum(area) FROM ppc.map_region WHERE map = 'town') - sum(area)) < 1e-6 * sum(area)
           FROM ppc.map_face WHERE map = 'town'), 'regions cover exactly the faces');
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map = 'town' AND postcodes IS NULL), 0::bigint,
          'every face got a postcode');
SELECT is((SELECT count(*) FROM ppc.map_face f WHERE f.map = 'town' AND f.origin = 'addressed' AND NOT EXISTS (
             SELECT 1 FROM ppc.map_region r WHERE r.map = 'town' AND r.postcodes = f.postcodes AND ST_CoveredBy(f.geom, r.geom))),
          0::bigint, 'every addressed parcel lies wholly in one region of its own postcode(s)');
SELECT is((SELECT count(*) FROM town_parcels p WHERE p.postcode IS NOT NULL
             AND (ppc_locate(p.geom, 'town')).postcodes IS DISTINCT FROM (SELECT array_agg(DISTINCT x ORDER BY x) FROM unnest(p.postcode) x)),
          0::bigint, 'ppc_locate at every addressed parcel point returns its postcode(s)');
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map = 'town' AND origin = 'addressed' AND iteration <> 0), 0::bigint,
          'addressed faces have iteration 0');
SELECT ok((SELECT q > 0 AND q <= 1 FROM ppc.map WHERE name = 'town'), 'map Q lies in (0, 1]');
SELECT ok((SELECT abs(m.q - (SELECT avg(f.q) FROM ppc.map_face f WHERE f.map = 'town')) < 1e-12 FROM ppc.map m WHERE m.name = 'town'),
          'map Q = 1/n sum 1/sqrt(i+1) over the faces');
SELECT is((SELECT count(*) FROM ppc_locate_many((SELECT array_agg(geom ORDER BY parcel_id) FROM town_parcels), 'town') l
           WHERE l.postcode IS NULL), 0::bigint, 'the batch form finds every parcel point');
-- Shuffled input: the same map.
CREATE TEMP TABLE e2 AS SELECT * FROM town_edges ORDER BY md5(edge_id::text);
CREATE TEMP TABLE p2 AS SELECT * FROM town_parcels ORDER BY md5(parcel_id);
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('e2', 'p2', 'town_shuffled')$$, 'the shuffled build runs');
SELECT is((SELECT md5(string_agg(postcode || ST_AsEWKB(geom)::text, '|' ORDER BY region_id)) FROM ppc.map_region WHERE map = 'town_shuffled'),
          (SELECT md5(string_agg(postcode || ST_AsEWKB(geom)::text, '|' ORDER BY region_id)) FROM ppc.map_region WHERE map = 'town'),
          'shuffled input rows give byte-identical regions');

-- The two-phase merge (paper recommendation 1): same guarantees, fewer branches.
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'town_2phase', two_phase => true)$$,
                'the two-phase build runs');
SELECT ok((SELECT abs(sum(area) - ST_Area(ST_Union(geom))) < 1e-6 * sum(area) AND bool_and(ST_IsValid(geom))
           FROM ppc.map_region WHERE map = 'town_2phase'), 'two-phase regions are valid and do not overlap');
SELECT is((SELECT count(*) FROM ppc.map_face f WHERE f.map = 'town_2phase' AND f.origin = 'addressed' AND NOT EXISTS (
             SELECT 1 FROM ppc.map_region r WHERE r.map = 'town_2phase' AND r.postcodes = f.postcodes AND ST_CoveredBy(f.geom, r.geom))),
          0::bigint, 'two-phase: every addressed parcel lies in a region of its own postcode(s)');
SELECT cmp_ok((SELECT (stats->>'branches')::int FROM ppc.map WHERE name = 'town_2phase'), '<',
              (SELECT (stats->>'branches')::int FROM ppc.map WHERE name = 'town'), 'two-phase needs fewer branches');

-- The rows of a map follow its ppc.map row (triggers, not foreign keys).
CREATE TEMP TABLE n_2phase AS
  SELECT (SELECT count(*) FROM ppc.map_face WHERE map = 'town_2phase') AS faces,
         (SELECT count(*) FROM ppc.map_edge WHERE map = 'town_2phase') AS edges,
         (SELECT count(*) FROM ppc.map_region WHERE map = 'town_2phase') AS regions;
UPDATE ppc.map SET name = 'town_renamed' WHERE name = 'town_2phase';
SELECT is((SELECT (SELECT count(*) FROM ppc.map_face WHERE map = 'town_renamed') = faces
                  AND (SELECT count(*) FROM ppc.map_edge WHERE map = 'town_renamed') = edges
                  AND (SELECT count(*) FROM ppc.map_region WHERE map = 'town_renamed') = regions FROM n_2phase),
          true, 'renaming a map renames its faces, edges and regions');
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map = 'town_2phase') + (SELECT count(*) FROM ppc.map_region WHERE map = 'town_2phase'),
          0::bigint, 'no rows are left under the old name');
DELETE FROM ppc.map WHERE name = 'town_renamed';
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map = 'town_renamed') + (SELECT count(*) FROM ppc.map_edge WHERE map = 'town_renamed')
          + (SELECT count(*) FROM ppc.map_region WHERE map = 'town_renamed') + (SELECT count(*) FROM ppc.map_anomaly WHERE map = 'town_renamed'),
          0::bigint, 'deleting the ppc.map row deletes the map''s rows');
SELECT ok(ppc_vacuum_maps() >= 0, 'vacuum after a catalog row was deleted by hand');
SELECT is((SELECT count(*) FROM ppc.retired WHERE map_name LIKE 'town\_2phase\_ppc%'), 4::bigint,
          'its four tables, named by no catalog row, are retired (to be dropped once nobody sees them)');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'town'), (SELECT count(*) FROM ppc.map_region WHERE map = 'town_shuffled'),
          'other maps keep their rows');
SELECT ok(NOT EXISTS (SELECT 1 FROM pg_catalog.pg_constraint WHERE contype = 'f' AND conrelid = ppc_map_table('town', 'edges')),
          'no per-row foreign key checks on the map tables');
CREATE TEMP TABLE n_maps AS SELECT count(*) * 4 AS n FROM ppc.map;
TRUNCATE ppc.map;
SELECT is((SELECT count(*) FROM ppc.map_face) + (SELECT count(*) FROM ppc.map_edge) + (SELECT count(*) FROM ppc.map_region),
          0::bigint, 'truncating ppc.map empties the views of all maps');
SELECT ok(ppc_vacuum_maps() >= 0, 'vacuum after truncating the catalog by hand');
SELECT ok((SELECT count(*) FROM ppc.retired) >= (SELECT n FROM n_maps), 'every map''s tables are retired');
SELECT is((SELECT count(*) FROM pg_catalog.pg_depend d WHERE d.refobjid = (SELECT oid FROM pg_extension WHERE extname = 'ppc')
             AND d.classid = 'pg_class'::regclass AND d.deptype = 'n'
             AND NOT EXISTS (SELECT 1 FROM ppc.retired r WHERE r.relid::oid = d.objid)), 0::bigint,
          'no table of ppc''s is left that neither a map nor ppc.retired names');

SELECT * FROM finish();
ROLLBACK;
