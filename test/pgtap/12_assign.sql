-- ppc_assign: the faces after M1-M3 are the faces ppc_build_map stores.
BEGIN;
SELECT plan(6);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'assign_town')$$, 'the town''s_map');
SELECT set_eq(
  $$SELECT face_id, source_face_id, parcel_id, origin, postcodes, iteration, q, area, ST_AsEWKB(geom)
    FROM ppc_assign('town_edges', 'town_parcels')$$,
  $$SELECT face_id, source_face_id, parcel_id, origin, postcodes, iteration, q, area, ST_AsEWKB(geom)
    FROM ppc.map_face WHERE map = 'assign_town'$$,
  'ppc_assign returns the faces ppc_build_map stores, bit for bit');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', 'assign_small', two_phase => true,
                                                      split_multi => true, steiner_spacing => 10)$$,
                'a map with two_phase, split_multi and other Steiner points');
SELECT set_eq(
  $$SELECT face_id, source_face_id, parcel_id, origin, postcodes, iteration, q, area, ST_AsEWKB(geom)
    FROM ppc_assign('small_edges', 'small_parcels', two_phase => true, split_multi => true, steiner_spacing => 10)$$,
  $$SELECT face_id, source_face_id, parcel_id, origin, postcodes, iteration, q, area, ST_AsEWKB(geom)
    FROM ppc.map_face WHERE map = 'assign_small'$$,
  'and with the same options ppc_assign gives the same faces');
SELECT is((SELECT count(*) FILTER (WHERE origin = 'infrastructure')
           FROM ppc_assign('small_edges', 'small_parcels', skeletonize => false)),
          (SELECT count(*) FILTER (WHERE is_infrastructure) FROM ppc_faces('small_edges', 'small_parcels')),
          'skeletonize => false: the infrastructure faces stay whole, as M1 made them');
SELECT throws_ok($$SELECT count(*) FROM ppc_assign('small_edges', 'small_parcels', two_phase => NULL)$$, '22004',
                 'ppc: two_phase must not be NULL', 'a NULL option: a clear error');
SELECT * FROM finish();
ROLLBACK;
