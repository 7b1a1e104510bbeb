-- Cover the territory (issue 16): a map that tiles the whole extent, land
-- without parcels split like roads, unreachable islands, stray location
-- points, dangling edges without trace, and the errors.
BEGIN;
SELECT plan(36);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- A messy little town in 28992: blocks either side of a road cut in two
-- parcels, a sliver between two blocks, an unparcelled river (closed at its
-- ends by the cadastre's outline) between the north blocks and the rest, a
-- parcel reaching out of the extent, one outside it, an island of two
-- unaddressed parcels far away, and an addressed parcel whose location
-- point lies in the road (a sliver of it there).
CREATE TEMP TABLE m_edges(edge_id serial, geom geometry);
INSERT INTO m_edges(geom)
SELECT ST_SetSRID(ST_ExteriorRing(ST_MakeEnvelope(x0, y0, x1, y1)), 28992) FROM (VALUES
  (0, 0, 50, 40), (50.5, 0, 100, 40), (100, 0, 150, 40), (150, 0, 200, 40),  -- south blocks, a sliver at x 50..50.5
  (0, 40, 200, 50),                                                          -- the road
  (0, 50, 100, 90), (100, 50, 200, 90),                                      -- north of the road
  (0, 120, 100, 200), (100, 120, 200, 200),                                  -- north of the river
  (200, 0, 270, 40),                                                         -- reaches out of the extent
  (260, 60, 280, 80),                                                        -- outside it
  (300, 300, 320, 320)) v(x0, y0, x1, y1);                                   -- the island
INSERT INTO m_edges(geom) VALUES
  ('SRID=28992;LINESTRING(100 40, 100 50)'), ('SRID=28992;LINESTRING(310 300, 310 320)'),
  ('SRID=28992;LINESTRING(0 90, 0 120)'), ('SRID=28992;LINESTRING(200 90, 200 120)');
CREATE TEMP TABLE m_parcels(parcel_id text, geom geometry, culture_code text, postcode text[]);
INSERT INTO m_parcels VALUES
  ('aa', 'SRID=28992;POINT(25 20)', '11', '{1000AA}'), ('ab', 'SRID=28992;POINT(75 20)', '11', '{1000AB}'),
  ('ac', 'SRID=28992;POINT(125 20)', '11', '{1000AC}'), ('ad', 'SRID=28992;POINT(175 20)', '11', '{1000AD}'),
  ('r1', 'SRID=28992;POINT(50 45)', '41', NULL), ('r2', 'SRID=28992;POINT(150 45)', '41', NULL),
  ('ba', 'SRID=28992;POINT(50 70)', '11', '{1000BA}'), ('bb', 'SRID=28992;POINT(150 70)', '11', '{1000BB}'),
  ('ca', 'SRID=28992;POINT(50 160)', '11', '{1000CA}'), ('cb', 'SRID=28992;POINT(150 160)', '11', '{1000CB}'),
  ('east', 'SRID=28992;POINT(220 20)', '11', '{1000AE}'), ('far', 'SRID=28992;POINT(270 70)', '11', '{1000FF}'),
  ('isl1', 'SRID=28992;POINT(305 310)', '63', NULL), ('isl2', 'SRID=28992;POINT(315 310)', '63', NULL),
  ('sliver', 'SRID=28992;POINT(30 45)', '11', '{1000ZZ}');
CREATE TEMP TABLE m_extent AS SELECT 'SRID=28992;POLYGON((-50 -50, 250 -50, 250 250, -50 250, -50 -50))'::geometry AS geom;
CREATE TEMP TABLE m_river AS SELECT 'SRID=28992;POLYGON((0 90, 200 90, 200 120, 0 120, 0 90))'::geometry AS geom;

CREATE FUNCTION pg_temp.fingerprint(m text) RETURNS text LANGUAGE sql AS $$
  SELECT md5(string_agg(coalesce(postcode, '-') || encode(ST_AsEWKB(geom), 'hex'), '|' ORDER BY region_id))
  FROM ppc.map_region WHERE map = m
$$;

-- ---- the map tiles the extent
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr', extent => (SELECT geom FROM m_extent))$$,
                'a map with an extent');
SELECT is((SELECT n FROM ppc_validate('terr') WHERE kind = 'gap'), 0::bigint, 'no gap against the extent');
SELECT is((SELECT n FROM ppc_validate('terr') WHERE kind = 'outside_extent'), 0::bigint, 'nothing outside the extent');
SELECT is((SELECT n FROM ppc_validate('terr') WHERE kind = 'overlap'), 0::bigint, 'no overlaps');
SELECT is((SELECT n FROM ppc_validate('terr') WHERE kind = 'no_postcode'), 0::bigint, 'every face has a postcode');
SELECT ok(abs((SELECT sum(area) FROM ppc.map_region WHERE map = 'terr') - 90000) < 1e-6,
          'the regions'' areas add up to the extent''s (90,000 m²)');
SELECT is((SELECT count(*) FROM (SELECT ST_SetSRID(ST_MakePoint(-50 + 300 * random(), -50 + 300 * random()), 28992) AS p
                                 FROM generate_series(1, 400)) r WHERE ppc_postcode(r.p, 'terr') IS NULL),
          0::bigint, '400 random points in the extent all get a postcode');
SELECT is((SELECT extent FROM ppc.map WHERE name = 'terr'), (SELECT geom FROM m_extent), 'the map keeps its extent');
SELECT is((SELECT parameters->'extent'->>'area' FROM ppc.map WHERE name = 'terr'), '90000.000',
          'and a summary of it in the parameters');

-- ---- the river without parcels is split between its banks, near its middle
SELECT ok((SELECT count(DISTINCT r.postcode) FROM ppc.map_region r, m_river v
           WHERE r.map = 'terr' AND ST_Area(ST_Intersection(r.geom, v.geom)) > 100) >= 3,
          'the river is shared by the postcodes of both banks');
SELECT ok((SELECT sum(ST_Area(ST_Intersection(r.geom, v.geom))) FROM ppc.map_region r, m_river v
           WHERE r.map = 'terr' AND r.postcode IN ('1000BA', '1000BB')) BETWEEN 0.4 * 6000 AND 0.6 * 6000,
          'the south bank''s postcodes get about half of the river');
SELECT ok((SELECT stats->>'faces_without_parcel_split' FROM ppc.map WHERE name = 'terr')::int >= 2,
          'the river and the land outside the cadastre were split like infrastructure');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr_whole', gap_area => 0,
                                                      extent => (SELECT geom FROM m_extent))$$, 'gap_area => 0');
SELECT is((SELECT count(DISTINCT r.postcode) FROM ppc.map_region r, m_river v
           WHERE r.map = 'terr_whole' AND ST_Area(ST_Intersection(r.geom, v.geom)) > 1), 1::bigint,
          'gap_area => 0: the river goes whole to one neighbour');

-- ---- clipping by the extent
SELECT is((SELECT count(*) FROM ppc.map_anomaly WHERE map = 'terr' AND kind = 'clipped_by_extent' AND parcel_id = 'east'),
          1::bigint, 'a parcel reaching out of the extent is clipped and reported');
SELECT is((SELECT string_agg(parcel_id, ',' ORDER BY parcel_id) FROM ppc.map_anomaly WHERE map = 'terr' AND kind = 'parcel_outside'),
          'far,isl1,isl2', 'parcels outside the extent are reported');

-- ---- a location point in another parcel's road face
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'terr' AND postcode = '1000ZZ'), 0::bigint,
          'a stray location point in a road does not address the road');
SELECT is((SELECT face_id IS NOT NULL FROM ppc.map_anomaly WHERE map = 'terr' AND kind = 'point_in_infrastructure'
           AND parcel_id = 'sliver'), true, 'it is reported');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr_keep', stray_points => 'keep',
                                                      extent => (SELECT geom FROM m_extent))$$, 'stray_points => keep');
SELECT is((SELECT count(*) FROM ppc.map_region WHERE map = 'terr_keep' AND postcode LIKE '%1000ZZ%'), 1::bigint,
          'stray_points => keep: the point counts for the road face');

-- ---- without an extent: the union of the faces, and the island
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'no_extent')$$, 'the map without extent');
SELECT ok((SELECT area FROM ppc_validate('no_extent', extent => (SELECT geom FROM m_extent)) WHERE kind = 'gap') > 40000,
          'checked against the extent, the map without it leaves the margin uncovered');
SELECT is((SELECT count(*) FROM ppc.map_face f WHERE f.map = 'no_extent' AND f.parcel_id IN ('isl1', 'isl2')
           AND f.postcodes IS NOT NULL), 2::bigint, 'the unreachable island gets a postcode');
SELECT is((SELECT count(*) FROM ppc.map_anomaly WHERE map = 'no_extent' AND kind = 'face_unreachable'), 1::bigint,
          'one unreachable group, reported');
SELECT ok((SELECT min(f.iteration) FROM ppc.map_face f WHERE f.map = 'no_extent' AND f.parcel_id IN ('isl1', 'isl2')) >
          (SELECT max(f.iteration) FROM ppc.map_face f WHERE f.map = 'no_extent' AND f.parcel_id NOT IN ('isl1', 'isl2')),
          'its rounds come after every other face''s (a lower q)');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'no_extent_null', unreachable => 'null')$$,
                'unreachable => null');
SELECT is((SELECT n FROM ppc_validate('no_extent_null') WHERE kind = 'no_postcode'), 2::bigint,
          'unreachable => null: the island keeps no postcode');

-- ---- a dangling line across the road's boundary leaves no trace
INSERT INTO m_edges(geom) VALUES ('SRID=28992;LINESTRING(20 45, 20 60)'), ('SRID=28992;LINESTRING(120 44, 130 47)');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr_dangling', extent => (SELECT geom FROM m_extent))$$,
                'the map with two dangling lines');
SELECT is(pg_temp.fingerprint('terr_dangling'), pg_temp.fingerprint('terr'), 'the same regions, bit for bit');

-- ---- bad extents and options: clear errors, the old map kept
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr', extent => 'SRID=28992;LINESTRING(0 0, 1 1)')$$,
                 '22023', NULL, 'an extent that is no polygon');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr',
                   extent => 'SRID=28992;POLYGON((-50 -50, 250 250, 250 -50, -50 250, -50 -50))')$$,
                 '22023', NULL, 'an invalid (bow-tie) extent');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr',
                   extent => ST_Transform((SELECT geom FROM m_extent), 4326))$$,
                 '22023', NULL, 'an extent in another SRID');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr', gap_area => -1)$$,
                 '22023', NULL, 'a negative gap_area');
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('m_edges', 'm_parcels', 'terr', stray_points => 'drop')$$,
                 '22023', NULL, 'an unknown stray_points');
SELECT throws_ok($$SELECT count(*) FROM ppc_assign('m_edges', 'm_parcels', unreachable => NULL)$$,
                 '22004', NULL, 'a NULL unreachable');
SELECT is(pg_temp.fingerprint('terr'), pg_temp.fingerprint('terr_dangling'), 'after the failed rebuilds the map is unchanged');

SELECT * FROM finish();
ROLLBACK;
