-- ppc_culture_check (issue 20 item 3): culture codes checked by the
-- shape of their faces. On the generated town shape and codes agree; a
-- road recoded as a house plot, and a house plot coded road with its
-- postcode, are found with a score; bad arguments are refused.
BEGIN;
SELECT plan(20);
SET LOCAL client_min_messages = warning;

SELECT is((SELECT count(*) FROM ppc_culture_check('town_edges', 'town_parcels')), 0::bigint,
          'the generated town: no finding');
SELECT is((SELECT count(*) FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true)),
          (SELECT count(*) FROM ppc_faces('town_edges', 'town_parcels') WHERE parcel_id IS NOT NULL AND area > 0),
          'all_faces: every face with a parcel');
SELECT is_empty($$SELECT c.face_id FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true) c
                    JOIN ppc_faces('town_edges', 'town_parcels') f USING (face_id)
                  WHERE abs(c.width - 2 * f.area / ST_Perimeter(f.geom)) > 1e-9 * c.width
                     OR abs(c.elongation - ST_Perimeter(f.geom) ^ 2 / (4 * f.area)) > 1e-9 * c.elongation
                     OR c.parcel_id IS DISTINCT FROM f.parcel_id$$,
                'width = 2 area / perimeter and elongation = perimeter^2 / (4 area) of its M1 face');
SELECT cmp_ok((SELECT sum(area) FILTER (WHERE shape_kind = 'infrastructure' AND coded_kind <> 'other')
                      / sum(area) FILTER (WHERE coded_kind <> 'other')
               FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true)), '>=', 0.95::float8,
              'the town: the shape finds at least 95 % of the coded road and water area');
SELECT is((SELECT count(*) FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true)
            WHERE shape_kind = 'infrastructure' AND coded_kind = 'other'), 0::bigint,
          'and nothing else');

-- the longest road parcel recoded 11 (a house plot), a house plot coded 41
CREATE TEMP TABLE cc_p AS SELECT * FROM town_parcels;
CREATE TEMP TABLE cc_pick AS
  SELECT (SELECT c.parcel_id FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true) c
           WHERE c.culture_code = '41' ORDER BY c.elongation DESC, c.parcel_id LIMIT 1) AS road,
         (SELECT c.parcel_id FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true) c
           JOIN town_parcels p USING (parcel_id)
           WHERE c.culture_code = '11' AND p.postcode IS NOT NULL ORDER BY c.elongation, c.parcel_id LIMIT 1) AS house;
UPDATE cc_p SET culture_code = '11' WHERE parcel_id = (SELECT road FROM cc_pick);
UPDATE cc_p SET culture_code = '41' WHERE parcel_id = (SELECT house FROM cc_pick);
CREATE TEMP TABLE cc AS SELECT * FROM ppc_culture_check('town_edges', 'cc_p');
SELECT is((SELECT count(*) FROM cc), 2::bigint, 'two findings');
SELECT is((SELECT finding FROM cc WHERE parcel_id = (SELECT road FROM cc_pick)), 'looks_like_infrastructure',
          'the recoded road looks like infrastructure');
SELECT ok((SELECT score > 0.5 AND score <= 1 AND touches_infrastructure AND coded_kind = 'other' AND shape_kind = 'infrastructure'
             FROM cc WHERE finding = 'looks_like_infrastructure'),
          'with a score above 0.5, touching the coded roads');
SELECT is((SELECT finding FROM cc WHERE parcel_id = (SELECT house FROM cc_pick)), 'addressed_infrastructure',
          'the house plot coded road: addressed infrastructure');
SELECT ok((SELECT score > 0.5 AND score <= 1 AND coded_kind = 'road' AND shape_kind = 'other'
             FROM cc WHERE finding = 'addressed_infrastructure'), 'with a score above 0.5');
SELECT ok((SELECT bool_and(geom IS NOT NULL AND ST_Area(geom) > 0) FROM cc), 'each with its face');
-- infrastructure_codes decide what is coded infrastructure
SELECT is((SELECT count(*) FROM ppc_culture_check('town_edges', 'town_parcels', infrastructure_codes => ARRAY['11'])
            WHERE finding = 'looks_like_infrastructure'),
          (SELECT count(*) FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => true)
            WHERE shape_kind = 'infrastructure'),
          'with infrastructure_codes => {11} the roads and waters look like infrastructure');

-- bad input
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'town_parcels', max_width => 0)$$, '22023', NULL, 'max_width 0');
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'town_parcels', max_width => 'NaN')$$, '22023', NULL, 'max_width NaN');
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'town_parcels', min_elongation => 3)$$, '22023', NULL,
                 'min_elongation below a square''s 4');
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'town_parcels', min_area => -1)$$, '22023', NULL, 'min_area -1');
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'town_parcels', all_faces => NULL)$$, '22004', NULL, 'all_faces NULL');
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'no_such_parcels')$$, '42P01', NULL, 'a missing table');
-- another role reads nothing it may not read
CREATE TABLE cc_private AS SELECT * FROM town_parcels;
REVOKE ALL ON cc_private FROM PUBLIC;
CREATE ROLE regress_ppc_cc_bob;
GRANT SELECT ON town_edges TO regress_ppc_cc_bob;
SET LOCAL ROLE regress_ppc_cc_bob;
SELECT throws_ok($$SELECT * FROM ppc_culture_check('town_edges', 'cc_private')$$, '42501', NULL,
                 'another role''s parcels it may not read: refused');
RESET ROLE;
SELECT lives_ok($$SELECT * FROM ppc_culture_check('town_edges', 'cc_private')$$, 'the owner reads them');

SELECT * FROM finish();
ROLLBACK;
