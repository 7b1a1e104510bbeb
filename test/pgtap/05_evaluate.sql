-- Evaluation (issue 6): ppc_validate and its findings, ppc_buildings_cut,
-- the Voronoi baseline ppc_voronoi_map, and the acceptance of the issue:
-- on the generated town ppc agrees better with the ground truth and cuts
-- fewer buildings than the Voronoi map. Bad input: clear ERRORs.
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(74);

-- ---- ppc_validate on a good ppc map ----
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'ev_town')$$, 'the ppc map of town is built');
CREATE TEMP TABLE v_good AS SELECT * FROM ppc_validate('ev_town');
SELECT is((SELECT string_agg(kind, ' ' ORDER BY ord) FROM (SELECT kind, row_number() OVER () AS ord FROM ppc_validate('ev_town')) x),
          'gap overlap invalid_region addressed_cut several_parts several_postcodes no_postcode outside_extent q_min q_p10 q_median q_mean q_max q_map',
          'ppc_validate reports every check, in a fixed order');
SELECT is((SELECT n FROM v_good WHERE kind = 'gap'), 0::bigint, 'ppc map of town: no gaps');
SELECT is((SELECT n FROM v_good WHERE kind = 'overlap'), 0::bigint, 'ppc map of town: no overlaps');
SELECT is((SELECT n FROM v_good WHERE kind = 'invalid_region'), 0::bigint, 'ppc map of town: no invalid regions');
SELECT is((SELECT n FROM v_good WHERE kind = 'addressed_cut'), 0::bigint, 'ppc map of town: no addressed parcel cut');
SELECT is((SELECT n FROM v_good WHERE kind = 'several_postcodes'),
          (SELECT count(*) FROM ppc.map_region WHERE map = 'ev_town' AND cardinality(postcodes) > 1),
          'regions with several postcodes are counted (the apartment blocks)');
SELECT cmp_ok((SELECT n FROM v_good WHERE kind = 'several_postcodes'), '>', 0::bigint, 'the town has apartment blocks');
SELECT ok((SELECT abs(value - (SELECT avg(q) FROM ppc.map_face WHERE map = 'ev_town')) < 1e-12 FROM v_good WHERE kind = 'q_mean')
          AND (SELECT abs(value - (SELECT q FROM ppc.map WHERE name = 'ev_town')) < 1e-12 FROM v_good WHERE kind = 'q_map'),
          'q_mean is the mean face q and equals the stored Q');
SELECT ok((SELECT bool_and(a.value <= b.value) FROM v_good a JOIN v_good b
             ON (a.kind, b.kind) IN (('q_min', 'q_p10'), ('q_p10', 'q_median'), ('q_median', 'q_max'), ('q_min', 'q_mean'), ('q_mean', 'q_max'))),
          'min <= p10 <= median <= max and min <= mean <= max');
SELECT is((SELECT count(*) FROM ppc_validate_findings('ev_town') WHERE kind IN ('gap', 'overlap', 'invalid_region', 'addressed_cut')),
          0::bigint, 'no findings for the planarity checks of a good map');

-- ---- a deliberately broken copy ----
SELECT _ppc_store_map('public.ev_broken', m.srid, m.edges_table, m.parcels_table, m.parameters, m.stats, m.q,
                      ARRAY(SELECT f FROM ppc_map_faces('ev_town') f), NULL, ARRAY(SELECT g FROM ppc_map_regions('ev_town') g), NULL)
FROM ppc.map m WHERE m.name = 'ev_town';
CREATE FUNCTION pg_temp.run(q text) RETURNS void LANGUAGE plpgsql AS $$ BEGIN EXECUTE q; END $$;
-- overlap: region 1 also takes a circle of 0.3 m inside region 2
CREATE TEMP TABLE b_overlap AS
  SELECT ST_Buffer(ST_PointOnSurface(geom), 0.3) AS circle FROM ppc.map_region WHERE map = 'ev_broken' AND region_id = 2;
-- gap: a hole of 0.3 m inside the largest infrastructure part of region 3
CREATE TEMP TABLE b_gap AS
  SELECT ST_Buffer(ST_PointOnSurface(geom), 0.3) AS hole, geom AS face FROM ppc.map_face
  WHERE map = 'ev_broken' AND region_id = 3 AND origin = 'infrastructure' ORDER BY area DESC, face_id LIMIT 1;
-- addressed parcel cut: the first addressed face of region 4 gets another postcode
CREATE TEMP TABLE b_cut AS
  SELECT face_id, area FROM ppc.map_face WHERE map = 'ev_broken' AND region_id = 4 AND origin = 'addressed' ORDER BY face_id LIMIT 1;
SELECT ok((SELECT ST_Within(o.circle, r2.geom) AND NOT ST_Intersects(o.circle, r1.geom)
           FROM b_overlap o, ppc.map_region r1, ppc.map_region r2
           WHERE r1.map = 'ev_broken' AND r1.region_id = 1 AND r2.map = 'ev_broken' AND r2.region_id = 2)
          AND (SELECT ST_Within(hole, face) FROM b_gap) AND (SELECT count(*) = 1 FROM b_cut),
          'precondition: the circles lie inside their regions');
SELECT pg_temp.run(format('UPDATE %s SET geom = ST_Multi(ST_Union(geom, (SELECT circle FROM b_overlap))) WHERE region_id = 1',
                          ppc_map_table('ev_broken', 'regions')));
SELECT pg_temp.run(format('UPDATE %s SET geom = ST_Multi(ST_Difference(geom, (SELECT hole FROM b_gap))) WHERE region_id = 3',
                          ppc_map_table('ev_broken', 'regions')));
SELECT pg_temp.run(format($$UPDATE %s SET postcodes = '{9999ZZ}' WHERE face_id = (SELECT face_id FROM b_cut)$$,
                          ppc_map_table('ev_broken', 'faces')));
-- invalid: region 5 holds its polygon twice
SELECT pg_temp.run(format('UPDATE %s SET geom = ST_Collect(ST_GeometryN(geom, 1), ST_GeometryN(geom, 1)) WHERE region_id = 5',
                          ppc_map_table('ev_broken', 'regions')));
CREATE TEMP TABLE v_bad AS SELECT * FROM ppc_validate('ev_broken');
CREATE TEMP TABLE f_bad AS SELECT * FROM ppc_validate_findings('ev_broken');
SELECT is((SELECT n FROM v_bad WHERE kind = 'overlap'), 1::bigint, 'broken map: the overlap is reported');
SELECT ok((SELECT abs(area - (SELECT ST_Area(circle) FROM b_overlap)) < 1e-6 FROM v_bad WHERE kind = 'overlap'),
          'broken map: with the area of the circle');
SELECT is((SELECT id FROM f_bad WHERE kind = 'overlap'), '1/2', 'the overlap finding names the two regions');
SELECT ok((SELECT ST_Area(ST_SymDifference(f.geom, o.circle)) < 1e-6 FROM f_bad f, b_overlap o WHERE f.kind = 'overlap'),
          'the findings SRF returns the overlap geometry');
SELECT is((SELECT n FROM v_bad WHERE kind = 'gap'), 1::bigint, 'broken map: the gap is reported');
SELECT ok((SELECT ST_Area(ST_SymDifference(f.geom, g.hole)) < 1e-6 FROM f_bad f, b_gap g WHERE f.kind = 'gap'),
          'the findings SRF returns the gap geometry');
SELECT is((SELECT n FROM v_bad WHERE kind = 'invalid_region'), 1::bigint, 'broken map: the invalid region is reported');
SELECT is((SELECT id FROM f_bad WHERE kind = 'invalid_region'), '5', 'it is region 5');
SELECT is((SELECT id FROM f_bad WHERE kind = 'addressed_cut'), (SELECT face_id::text FROM b_cut),
          'broken map: the addressed face outside a region of its postcode is reported');
SELECT ok((SELECT abs(f.area - c.area) < 1e-6 FROM f_bad f, b_cut c WHERE f.kind = 'addressed_cut'),
          'with its whole area outside');
SELECT is((SELECT array_agg(id ORDER BY id) FROM f_bad WHERE kind = 'several_parts'), ARRAY['1'],
          'broken map: region 1 now has two parts (region 5 counts once: its duplicate is not a part)');
SELECT is((SELECT n FROM v_bad WHERE kind = 'no_postcode'), 0::bigint, 'broken map: no face without postcode');

-- ---- ppc_buildings_cut on a hand-made case ----
CREATE TEMP TABLE sq_e(geom geometry);
INSERT INTO sq_e VALUES ('SRID=28992;LINESTRING(0 0,10 0,20 0,20 10,10 10,0 10,0 0)'), ('SRID=28992;LINESTRING(10 0,10 10)');
CREATE TEMP TABLE sq_p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO sq_p VALUES ('A', 'SRID=28992;POINT(5 5)', '11', '1111AA'), ('B', 'SRID=28992;POINT(15 5)', '11', '1111AB');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('sq_e', 'sq_p', 'ev_squares')$$, 'two square regions');
CREATE TEMP TABLE sq_b(id integer PRIMARY KEY, geom geometry);
INSERT INTO sq_b VALUES
  (1, 'SRID=28992;POLYGON((8 4,12 4,12 6,8 6,8 4))'),          -- straddles x = 10
  (2, 'SRID=28992;POLYGON((7 4,10 4,10 6,7 6,7 4))'),          -- touches the boundary
  (3, 'SRID=28992;POLYGON((2 2,4 2,4 4,2 4,2 2))'),            -- inside A
  (4, 'SRID=28992;POLYGON((7 7,10.03 7,10.03 8,7 8,7 7))');    -- 3 cm into B
SELECT is((SELECT n_cut FROM ppc_buildings_cut('ev_squares', 'sq_b')), 1::bigint,
          'one building cut: not the one touching the boundary, nor the one 3 cm over it (tolerance 5 cm)');
SELECT is((SELECT (n_buildings, n_cut, share)::text FROM ppc_buildings_cut('ev_squares', 'sq_b')), '(4,1,0.25)',
          'summary row: buildings, cut, share');
SELECT is((SELECT array_agg(building_id || ':' || array_to_string(postcodes, '+') ORDER BY building_id) FROM ppc_buildings_cut_list('ev_squares', 'sq_b')),
          ARRAY['1:1111AA+1111AB'], 'the list names the cut building and its postcodes');
SELECT is((SELECT n_cut FROM ppc_buildings_cut('ev_squares', 'sq_b', tolerance => 0)), 2::bigint,
          'tolerance 0: the 3 cm overhang counts, the touching building still does not');
SELECT is((SELECT n_cut FROM ppc_buildings_cut('ev_squares', 'sq_b', tolerance => 0.02)), 2::bigint,
          'tolerance 2 cm: the 3 cm overhang counts');
CREATE TEMP TABLE sq_b4326 AS SELECT id AS bid, ST_Transform(geom, 4326) AS footprint FROM sq_b;
SELECT is((SELECT array_agg(building_id ORDER BY building_id) FROM ppc_buildings_cut_list('ev_squares', 'sq_b4326', 0.05, 'footprint', 'bid')),
          ARRAY['1'], 'footprints in another SRID are transformed; other column names');

-- ---- the Voronoi baseline ----
SELECT lives_ok($$SELECT count(*) FROM ppc_voronoi_map('town_parcels', (SELECT ST_Union(geom) FROM ppc.map_region WHERE map = 'ev_town'), 'ev_voronoi')$$,
                'the Voronoi map of town is built');
CREATE TEMP TABLE v_vor AS SELECT * FROM ppc_validate('ev_voronoi');
SELECT is((SELECT array_agg(n ORDER BY kind) FROM v_vor WHERE kind IN ('gap', 'overlap', 'invalid_region')), ARRAY[0, 0, 0]::bigint[],
          'the Voronoi map is a planar partition: no gaps, overlaps or invalid regions');
SELECT ok((SELECT abs(sum(area) - (SELECT sum(area) FROM ppc.map_region WHERE map = 'ev_town')) < 1e-6 * sum(area)
           FROM ppc.map_region WHERE map = 'ev_voronoi'), 'it covers the same area as the ppc map (its clip)');
SELECT is((SELECT (parameters->>'method') || ' ' || (stats->>'sites') || ' ' || q FROM ppc.map WHERE name = 'ev_voronoi'),
          'voronoi ' || (SELECT count(*) FROM town_parcels WHERE postcode IS NOT NULL) || ' 1',
          'stored in ppc.map: method voronoi, one site per address point, Q 1');
SELECT is((SELECT count(*) FROM ppc.map_face WHERE map = 'ev_voronoi' AND (origin <> 'addressed' OR iteration <> 0)), 0::bigint,
          'every Voronoi cell is an addressed face of iteration 0');
SELECT is((SELECT count(*) FROM town_parcels p WHERE p.postcode IS NOT NULL
             AND (ppc_locate(p.geom, 'ev_voronoi')).postcodes IS DISTINCT FROM (SELECT array_agg(DISTINCT x ORDER BY x) FROM unnest(p.postcode) x)),
          0::bigint, 'ppc_locate on the Voronoi map returns the postcode(s) at every address point');
SELECT is((SELECT count(*) FROM ppc.map_edge e
           LEFT JOIN ppc.map_face l ON l.map = e.map AND l.face_id = e.left_face
           LEFT JOIN ppc.map_face r ON r.map = e.map AND r.face_id = e.right_face
           WHERE e.map = 'ev_voronoi' AND (e.left_face = e.right_face OR (l.face_id IS NULL AND e.left_face <> 0)
             OR (r.face_id IS NULL AND e.right_face <> 0) OR NOT ST_DWithin(coalesce(l.geom, r.geom), e.geom, 1e-6)
             OR NOT ST_DWithin(coalesce(r.geom, l.geom), e.geom, 1e-6))), 0::bigint,
          'the Voronoi map''s edges run along the faces they separate');
-- duplicate points: several parcels on one location
CREATE TEMP TABLE dup_p(pid text, pt geometry, codes text[]);
INSERT INTO dup_p VALUES ('a', 'SRID=28992;POINT(0 0)', '{1111AA}'), ('b', 'SRID=28992;POINT(0 0)', '{1111AB}'),
  ('c', 'SRID=28992;POINT(10 0)', '{1111AC}'), ('d', 'SRID=28992;POINT(20 0)', '{1111AC}'),
  ('e', 'SRID=28992;POINT(10 10)', '{" 1111AD ", ""}'), ('f', 'SRID=28992;POINT(5 5)', NULL);
SELECT lives_ok($$SELECT count(*) FROM ppc_voronoi_map('dup_p', 'SRID=28992;POLYGON((-5 -5,25 -5,25 15,-5 15,-5 -5))', 'ev_dup',
                                                        parcel_id_column => 'pid', location_column => 'pt', postcode_column => 'codes')$$,
                'duplicate points do not break the Voronoi diagram');
SELECT is((SELECT array_agg(postcode ORDER BY region_id) FROM ppc.map_region WHERE map = 'ev_dup'),
          ARRAY['1111AA,1111AB', '1111AC', '1111AD'], 'the shared point carries both postcodes; postcodes are trimmed');
SELECT is((SELECT n_faces || ' ' || n_parts FROM ppc.map_region WHERE map = 'ev_dup' AND postcode = '1111AC'), '2 1',
          'two cells merged into one region');
SELECT is((SELECT array_agg(parcel_id ORDER BY parcel_id) FROM ppc.map_anomaly WHERE map = 'ev_dup' AND kind = 'several_parcels_at_point'),
          ARRAY['a', 'b'], 'the parcels sharing a point are reported');

-- a clip that cuts a cell apart, with the cell's site outside the clip: a
-- C open to the left, A in its notch, A's cell (x < 22.5) meets it in two bands
CREATE TEMP TABLE c_p(pid text, pt geometry, codes text[]);
INSERT INTO c_p VALUES ('a', 'SRID=28992;POINT(10 10)', '{1111AA}'), ('b', 'SRID=28992;POINT(35 10)', '{1111AB}'),
  ('c', 'SRID=28992;POINT(38 18)', NULL);
SELECT lives_ok($$SELECT count(*) FROM ppc_voronoi_map('c_p', 'SRID=28992;POLYGON((0 0,40 0,40 20,0 20,0 15,30 15,30 5,0 5,0 0))',
                                                        'ev_c', parcel_id_column => 'pid', location_column => 'pt', postcode_column => 'codes')$$,
                'a clip that cuts a cell apart');
SELECT is((SELECT array_agg(postcode || ' ' || n_faces || ' ' || n_parts || ' ' || round(area::numeric, 6) ORDER BY region_id)
           FROM ppc.map_region WHERE map = 'ev_c'),
          ARRAY['1111AA 2 2 225.000000', '1111AB 1 1 275.000000'],
          'both pieces of the cell keep its site''s postcode, though the site lies outside the clip');
SELECT is((SELECT array_agg(kind || ' ' || parcel_id) FROM ppc.map_anomaly WHERE map = 'ev_c'), ARRAY['parcel_outside_clip a'],
          'only the site outside the clip is an anomaly (not the linework, not the parcel without postcode)');
SELECT is((SELECT array_agg(parcel_id || ' ' || origin || ' ' || iteration ORDER BY face_id) FROM ppc.map_face WHERE map = 'ev_c'),
          ARRAY['a addressed 0', 'a addressed 0', 'b addressed 0'], 'every piece is an addressed face of its site');
SELECT is((SELECT (stats->>'parcels') || ' ' || (stats->>'parcels_with_postcode') || ' ' || (stats->>'sites') || ' '
                  || (stats->>'sites_outside_clip') || ' ' || (stats->>'faces_given_nearest_site') || ' ' || edges_table
           FROM ppc.map WHERE name = 'ev_c'), '3 2 2 1 3 ', 'the counts of the user''s table and of the sites (every piece took its nearest site)');
SELECT is((SELECT ppc_postcode('SRID=28992;POINT(5 2)', 'ev_c') || ' ' || ppc_postcode('SRID=28992;POINT(5 18)', 'ev_c')
                  || ' ' || ppc_postcode('SRID=28992;POINT(25 18)', 'ev_c')),
          '1111AA 1111AA 1111AB', 'lookups in both pieces and across the bisector');
-- one site: the clip is its cell
CREATE TEMP TABLE one_p(pid text, pt geometry, codes text[]);
INSERT INTO one_p VALUES ('a', 'SRID=28992;POINT(5 5)', '{1111AA}'), ('b', 'SRID=28992;POINT(5 5)', '{1111AB}');
SELECT is((SELECT array_agg(postcode || ' ' || n_faces || ' ' || area) FROM ppc_voronoi_map('one_p', 'SRID=28992;POLYGON((0 0,10 0,10 10,0 10,0 0))',
                                                        'ev_one', 'pid', 'pt', 'codes')),
          ARRAY['1111AA,1111AB 1 100'], 'one site (two parcels on one point): the clip is its cell');
SELECT throws_ok($$SELECT * FROM _ppc_build_voronoi_map('c_p', 'c_p', 'x', 'pt', 'pid', 'pt', NULL, 'codes', 0.001, 0.01, NULL, 25, 0,
                   'jones', 'closest', false, false, false, false, NULL, 0, 'ignore', 'nearest', NULL, '{}', 'c_p')$$,
                 '22023', NULL, 'the internal build refuses NULL map parameters');
SELECT throws_ok($$SELECT * FROM _ppc_build_voronoi_map('c_p', 'c_p', 'x', 'pt', 'pid', 'pt', NULL, 'codes', 0.001, 0.01, NULL, 25, 0,
                   'jones', 'closest', false, false, false, false, NULL, 0, 'ignore', 'nearest', '[1]', '{}', 'c_p')$$,
                 '22023', NULL, 'the internal build refuses map parameters that are no JSON object');

-- ---- acceptance: ppc against Voronoi on the generated town ----
CREATE TEMP TABLE agree AS
  SELECT m.map, sum(ST_Area(ST_Intersection(t.geom, r.geom))) / (SELECT sum(ST_Area(geom)) FROM town_truth) AS share
  FROM (VALUES ('ev_town'), ('ev_voronoi')) m(map)
  JOIN town_truth t ON true
  JOIN ppc.map_region r ON r.map = m.map AND r.postcodes = ARRAY[t.postcode] AND r.geom && t.geom
  GROUP BY m.map;
SELECT cmp_ok((SELECT share FROM agree WHERE map = 'ev_town'), '>', (SELECT share FROM agree WHERE map = 'ev_voronoi'),
              'acceptance: ppc agrees with the ground truth on more area than the Voronoi map');
SELECT cmp_ok((SELECT n_cut FROM ppc_buildings_cut('ev_town', 'town_buildings')), '<',
              (SELECT n_cut FROM ppc_buildings_cut('ev_voronoi', 'town_buildings')),
              'acceptance: ppc cuts fewer buildings than the Voronoi map');
SELECT is((SELECT n_cut FROM ppc_buildings_cut('ev_town', 'town_buildings')), 0::bigint, 'ppc cuts no building of the town');

-- ---- bad input ----
SELECT throws_ok($$SELECT * FROM ppc_validate(NULL)$$, '22004', NULL, 'validate: NULL map');
SELECT throws_ok($$SELECT * FROM ppc_validate('no_such_map')$$, '42704', 'ppc: there is no map "no_such_map"', 'validate: unknown map');
SELECT throws_ok($$SELECT * FROM ppc_validate_findings('"it''s; DROP TABLE ppc.map; --"')$$, '42704', NULL,
                 'findings: a map name with quotes and semicolons is just an unknown name');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut(NULL, 'sq_b')$$, '22004', NULL, 'buildings_cut: NULL map');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', NULL)$$, '22004', NULL, 'buildings_cut: NULL table');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('no_such_map', 'sq_b')$$, '42704', NULL, 'buildings_cut: unknown map');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', 'no_such_table')$$, '42P01', NULL, 'buildings_cut: missing table');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', 'sq_b', geom_column => 'nope')$$, '42703', NULL, 'buildings_cut: missing column');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut_list('ev_squares', 'sq_b', geom_column => 'id')$$, '42804', NULL,
                 'buildings_cut: the geometry column is an integer');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', 'sq_b', tolerance => -1)$$, '22023', NULL, 'buildings_cut: negative tolerance');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', 'sq_b', tolerance => 'NaN')$$, '22023', NULL, 'buildings_cut: NaN tolerance');
SELECT throws_ok($$SELECT * FROM ppc_validate('ev_squares', min_area => -1)$$, '22023', NULL, 'validate: negative min_area');
CREATE TEMP TABLE sq_bad(id integer, geom geometry);
INSERT INTO sq_bad VALUES (1, 'POLYGON((8 4,12 4,12 6,8 6,8 4))');
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', 'sq_bad')$$, '22023', NULL, 'buildings_cut: footprints without SRID');
UPDATE sq_bad SET geom = 'SRID=28992;LINESTRING(8 4,12 4)';
SELECT throws_ok($$SELECT * FROM ppc_buildings_cut('ev_squares', 'sq_bad')$$, '22023', NULL, 'buildings_cut: a line is not a footprint');
SELECT throws_ok($$SELECT * FROM ppc_voronoi_map(NULL, NULL, 'x')$$, '22004', NULL, 'voronoi: NULL parcels');
SELECT throws_ok($$SELECT * FROM ppc_voronoi_map('dup_p', NULL, NULL, 'pid', 'pt', 'codes')$$, '22023', NULL, 'voronoi: NULL map name');
SELECT throws_ok($$SELECT * FROM ppc_voronoi_map('dup_p', NULL, 'x', 'pid', 'pt', 'pt')$$, '42804', NULL, 'voronoi: postcode column not text');
SELECT throws_ok($$SELECT * FROM ppc_voronoi_map('dup_p', 'POLYGON((0 0,1 0,1 1,0 0))', 'x', 'pid', 'pt', 'codes')$$, '22023', NULL,
                 'voronoi: a clip without SRID');
SELECT lives_ok($$SELECT count(*) FROM ppc_voronoi_map('dup_p', NULL, '"it''s; DROP TABLE ppc.map; --"', 'pid', 'pt', 'codes')$$,
                'voronoi: a map name with quotes and semicolons (clip: the convex hull)');
SELECT is((SELECT count(*) FROM ppc_validate('"it''s; DROP TABLE ppc.map; --"') WHERE kind IN ('gap', 'overlap') AND n = 0), 2::bigint,
          'stored and validated under that name');

SELECT * FROM finish();
ROLLBACK;
