-- infrastructure => 'shape' (issue 20 item 3): where culture codes are
-- missing or doubtful, long and narrow faces without address that form a
-- network are the roads and waterways M2 splits; measured against the
-- codes where they exist.
BEGIN;
SELECT plan(12);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- the town without its culture codes: a cadastre that has none
CREATE TEMP VIEW ts_uncoded AS SELECT parcel_id, geom, NULL::text AS culture_code, postcode FROM town_parcels;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ts_codes')$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ts_shape', infrastructure => 'shape')$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('town_edges', 'ts_uncoded', 'ts_none')$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('town_edges', 'ts_uncoded', 'ts_uncoded', infrastructure => 'shape')$$,
                'the town by codes and by shape, with and without its codes');
SELECT ok((SELECT (stats->>'shape_precision_by_area')::float8 >= 0.99 AND (stats->>'shape_recall_by_area')::float8 >= 0.95
           FROM ppc.map WHERE name = 'ts_shape'), 'by shape, against the codes: precision >= 0.99 and recall >= 0.95 by area');
SELECT is((SELECT count(*)::int FROM ppc_map_faces('ts_none') WHERE origin = 'infrastructure'), 0,
          'without codes and by codes, nothing is a road: the streets are not split');
SELECT cmp_ok((SELECT count(*)::int FROM ppc_map_faces('ts_uncoded') WHERE origin = 'infrastructure'), '>', 40,
              'without codes, by shape: the streets are found and split');
-- the map's agreement with the generator's truth (its postcode polygons)
CREATE TEMP TABLE ts_agree AS
  SELECT m.name, sum(ST_Area(ST_Intersection(r.geom, t.geom))) / (SELECT sum(ST_Area(geom)) FROM town_truth) AS share
  FROM (VALUES ('ts_codes'), ('ts_none'), ('ts_uncoded')) m(name)
  CROSS JOIN LATERAL ppc_map_regions(m.name) r JOIN town_truth t ON t.postcode = r.postcode AND ST_Intersects(r.geom, t.geom)
  GROUP BY m.name;
SELECT cmp_ok((SELECT share FROM ts_agree WHERE name = 'ts_uncoded'), '>', (SELECT share FROM ts_agree WHERE name = 'ts_none') + 0.05,
              'by shape without codes agrees with the truth far better than without roads');
SELECT cmp_ok((SELECT share FROM ts_agree WHERE name = 'ts_uncoded'), '>=', (SELECT share FROM ts_agree WHERE name = 'ts_codes') - 0.02,
              '... and within 2 points of the build by codes');
SELECT is_empty($$SELECT * FROM ppc_validate('ts_uncoded') WHERE kind IN ('gap', 'overlap', 'invalid_region', 'addressed_cut') AND n > 0$$,
                'a valid map, no addressed parcel cut');
SELECT is((SELECT parameters->>'infrastructure' FROM ppc.map WHERE name = 'ts_uncoded'), 'shape', 'the catalog row keeps the mode');
-- 'both': the coded roads and those of road shape; 'codes' is the default
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ts_both', infrastructure => 'both')$$
                || $$ UNION ALL SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ts_codes2', infrastructure => 'codes')$$,
                'both, and codes named');
SELECT is((SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('ts_codes2')),
          (SELECT array_agg(ST_AsEWKB(geom) ORDER BY region_id) FROM ppc_map_regions('ts_codes')), '''codes'' is the default map');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ts_bad', infrastructure => 'SHAPE')$$,
                 '22023', 'ppc: infrastructure must be ''codes'', ''shape'' or ''both'', got ''SHAPE''', 'an unknown mode');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ts_bad', infrastructure => NULL)$$,
                 '22004', 'ppc: infrastructure must be ''codes'', ''shape'' or ''both'', got NULL', 'NULL');

SELECT * FROM finish();
ROLLBACK;
