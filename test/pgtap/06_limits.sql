-- The memory ceiling (ppc.max_memory) and atomicity: a build stopped by the
-- ceiling is a clear ERROR (53200 with a hint), the backend goes on, the
-- old map under the same name is untouched (its tables kept, none retired)
-- and a new name leaves no rows and no tables.
-- (Cancel and statement_timeout cannot be caught inside a pgTAP
-- transaction: test/reliability/cancel.sh tests them.)
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(20);

LOAD 'ppc';
SELECT is(current_setting('ppc.max_memory'), '4GB', 'the default ceiling is 4 GB');

-- a map to keep
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', 'lim_keep')$$, 'a map is built');
CREATE TEMP TABLE lim_before AS
  SELECT region_id, postcode, md5(ST_AsEWKB(geom)) AS h FROM ppc.map_region WHERE map = 'lim_keep';
CREATE TEMP TABLE lim_before_tables AS
  SELECT face_table, edge_table, region_table, anomaly_table FROM ppc.map WHERE name = 'lim_keep';

SET LOCAL ppc.max_memory = '1MB';
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'lim_new')$$, '53200', NULL,
                 'build_map past the ceiling: ERROR 53200');
SELECT is((SELECT count(*) FROM ppc.map WHERE name = 'lim_new'), 0::bigint, 'no ppc.map row of the failed build');
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map = 'lim_new'), 0::bigint, 'no faces of the failed build');
SELECT is((SELECT count(*) FROM ppc.map_edge WHERE map = 'lim_new'), 0::bigint, 'no edges of the failed build');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'lim_new'), 0::bigint, 'no regions of the failed build');
SELECT is((SELECT count(*) FROM pg_class WHERE relname LIKE 'lim\_new\_ppc%'), 0::bigint, 'no tables of the failed build');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'lim_keep')$$, '53200', NULL,
                 'rebuilding an existing map past the ceiling: ERROR 53200');
SELECT set_eq($$SELECT region_id, postcode, md5(ST_AsEWKB(geom)) FROM ppc.map_region WHERE map = 'lim_keep'$$,
              $$SELECT * FROM lim_before$$, 'the old map is unchanged');
SELECT results_eq($$SELECT face_table, edge_table, region_table, anomaly_table FROM ppc.map WHERE name = 'lim_keep'$$,
                  $$SELECT * FROM lim_before_tables$$, 'the old map keeps its tables');
SELECT is((SELECT count(*) FROM ppc.retired WHERE map_name = 'lim_keep'), 0::bigint, 'none of them is retired');
SELECT is((SELECT count(*) FROM pg_class WHERE relname LIKE 'lim\_keep\_ppc%' AND relkind = 'r'), 4::bigint,
          'and the failed rebuild left no tables of its own');
-- The ceiling counts growth of the backend's resident memory: memory the
-- failed builds above freed is reused without growth, so M1 and M2 alone
-- get an input nine times the town (3 x 3 copies, 10 km apart).
CREATE TEMP TABLE lim_edges AS
  SELECT i * 100000 + e.edge_id AS edge_id, ST_Translate(e.geom, (i % 3) * 10000, (i / 3) * 10000) AS geom
  FROM town_edges e, generate_series(0, 8) i;
CREATE TEMP TABLE lim_parcels AS
  SELECT i || '/' || p.parcel_id AS parcel_id, ST_Translate(p.geom, (i % 3) * 10000, (i / 3) * 10000) AS geom,
         p.culture_code, p.postcode
  FROM town_parcels p, generate_series(0, 8) i;
SELECT throws_ok($$SELECT count(*) FROM ppc_faces('lim_edges', 'lim_parcels')$$, '53200', NULL,
                 'ppc_faces past the ceiling');
SELECT throws_ok($$SELECT count(*) FROM ppc_skeletonize('lim_edges', 'lim_parcels')$$, '53200', NULL,
                 'ppc_skeletonize past the ceiling');
SELECT throws_ok($$SET LOCAL ppc.max_memory = -1$$, '22023', NULL, 'a negative ceiling is refused');

-- 0 switches the ceiling off; the backend works on
SET LOCAL ppc.max_memory = 0;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'lim_new')$$,
                'without a ceiling the same build succeeds');
SELECT cmp_ok((SELECT count(*) FROM ppc.map_region WHERE map = 'lim_new'), '>', 100::bigint, 'and stores its regions');
SELECT ok((SELECT (stats->>'max_poll_gap_M1_load')::float8 >= 0 FROM ppc.map WHERE name = 'lim_new'),
          'the longest stretch between interrupt checks is recorded per phase');
RESET ppc.max_memory;
SELECT is(current_setting('ppc.max_memory'), '4GB', 'RESET restores the default');

SELECT * FROM finish();
ROLLBACK;
