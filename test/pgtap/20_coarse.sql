-- ppc_coarse_regions with a tolerance (issue 20 item 5): a generalized
-- 5- or 4-position map whose shared boundaries are simplified once, so
-- that it still tiles what the map tiles (no gap, no overlap, valid
-- polygons), stays within the tolerance of the exact dissolve, and keeps
-- the topology where a simplification would change it.
BEGIN;
SELECT plan(26);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'coarse_town')$$, 'the town map');
CREATE TEMP TABLE exact AS
  SELECT left(pc, 5) AS code, ST_Union(r.geom) AS geom
    FROM ppc_map_regions('coarse_town') r, unnest(r.postcodes) pc GROUP BY 1;
-- the generalized map gives a region with postcodes of several codes to
-- the smallest: its exact counterpart
CREATE TEMP TABLE dissolve AS
  SELECT (SELECT min(left(pc, 5)) FROM unnest(r.postcodes) pc) AS code, ST_Union(r.geom) AS geom
    FROM ppc_map_regions('coarse_town') r GROUP BY 1;
-- tolerance 0: the dissolve, as before
SELECT is_empty($$SELECT c.postcode FROM ppc_coarse_regions('coarse_town', 5) c FULL JOIN exact e ON e.code = c.postcode
                  WHERE c.postcode IS NULL OR e.code IS NULL OR NOT ST_Equals(c.geom, e.geom)
                     OR c.n_parts <> ST_NumGeometries(c.geom)$$,
                'tolerance 0: each code the union of its regions');

-- tolerance 5 m and 50 m at 5 positions, 25 m at 4
CREATE TEMP TABLE gen AS
  SELECT 5 AS tol, 5 AS pos, c.* FROM ppc_coarse_regions('coarse_town', 5, 5) c
  UNION ALL SELECT 50, 5, c.* FROM ppc_coarse_regions('coarse_town', 5, 50) c
  UNION ALL SELECT 25, 4, c.* FROM ppc_coarse_regions('coarse_town', 4, 25) c;
CREATE TEMP TABLE town_area AS SELECT sum(area) AS a FROM ppc_map_faces('coarse_town');
SELECT is((SELECT count(*) FROM gen WHERE tol = 5), (SELECT count(*) FROM dissolve), 'a row per 5-position code');
SELECT ok((SELECT bool_and(ST_IsValid(geom) AND GeometryType(geom) = 'MULTIPOLYGON') FROM gen), 'valid multipolygons');
SELECT is_empty($$SELECT a.tol, a.postcode, b.postcode FROM gen a JOIN gen b
                    ON a.tol = b.tol AND a.pos = b.pos AND a.postcode < b.postcode AND a.geom && b.geom
                  WHERE ST_Area(ST_Intersection(a.geom, b.geom)) > 1e-6$$, 'no two codes overlap');
SELECT is_empty($$SELECT g.tol FROM gen g, town_area t GROUP BY g.tol, g.pos, t.a
                  HAVING abs(sum(ST_Area(g.geom)) - t.a) > 1e-6 * t.a OR abs(ST_Area(ST_Union(g.geom)) - t.a) > 1e-6 * t.a$$,
                'no gap: the areas add up to the map''s, and so does their union');
SELECT ok((SELECT sum(ST_NPoints(geom)) FROM gen WHERE tol = 5) < (SELECT sum(ST_NPoints(geom)) FROM exact) / 3,
          'simplified: fewer than a third of the vertices');
SELECT is_empty($$SELECT g.postcode FROM gen g JOIN dissolve e ON e.code IS NOT DISTINCT FROM g.postcode
                  WHERE g.tol = 5 AND ST_HausdorffDistance(g.geom, e.geom) > 5 + 1e-6$$,
                'each code within the tolerance of its exact dissolve');
SELECT is_empty($$SELECT g.postcode FROM gen g
                  WHERE g.n_parts <> ST_NumGeometries(g.geom)
                     OR g.n_enclaves <> (SELECT sum(ST_NumInteriorRings(d.geom)) FROM ST_Dump(g.geom) d)$$,
                'n_parts and n_enclaves count the polygons and their holes');
SELECT is_empty($$SELECT g.postcode FROM gen g JOIN dissolve e ON e.code IS NOT DISTINCT FROM g.postcode
                  WHERE g.tol = 5 AND (g.n_parts <> ST_NumGeometries(e.geom)
                                       OR g.n_enclaves <> (SELECT sum(ST_NumInteriorRings(d.geom)) FROM ST_Dump(e.geom) d))$$,
                'as many parts and holes as the exact dissolve: none lost or split');
-- every addressed face's point stays in its own code at 5 m
SELECT is_empty($$SELECT f.face_id FROM ppc_map_faces('coarse_town') f
                  JOIN ppc_map_regions('coarse_town') r USING (region_id)
                  WHERE f.origin = 'addressed' AND ST_Area(f.geom) > 200
                    AND NOT EXISTS (SELECT 1 FROM gen g WHERE g.tol = 5
                                    AND g.postcode = (SELECT min(left(pc, 5)) FROM unnest(r.postcodes) pc)
                                    AND ST_Intersects(g.geom, ST_PointOnSurface(f.geom)))$$,
                'the point inside each addressed face (over 200 m²) stays in its code');
SELECT is((SELECT array_agg(ST_AsBinary(geom) ORDER BY postcode) FROM ppc_coarse_regions('coarse_town', 5, 5)),
          (SELECT array_agg(ST_AsBinary(geom) ORDER BY postcode) FROM gen WHERE tol = 5), 'the same bytes twice');

-- the messy town with its extent: the coarse map tiles the extent
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', 'coarse_messy',
                                                      extent => (SELECT geom FROM messy_extent))$$, 'the messy map');
SELECT ok((SELECT abs(ST_Area(ST_Union(c.geom)) - ST_Area(e.geom)) < 1e-6 * ST_Area(e.geom)
                  AND abs(sum(ST_Area(c.geom)) - ST_Area(e.geom)) < 1e-6 * ST_Area(e.geom)
           FROM ppc_coarse_regions('coarse_messy', 5, 10) c, messy_extent e GROUP BY e.geom),
          'the messy town at 10 m: its coarse map tiles the extent exactly');

-- a boundary that a simplification would move across an island: A (west,
-- with a bulge east), C (east), and the island B inside A's bulge. At 30 m
-- Douglas-Peucker makes the A|C boundary straight, which would put B in C:
-- the simplification is refused, the boundary kept as it was
CREATE TEMP TABLE isle_e(geom geometry);
INSERT INTO isle_e VALUES ('SRID=28992;LINESTRING(0 0,100 0,100 100,0 100,0 0)'),
  ('SRID=28992;LINESTRING(50 0,50 40,70 40,70 60,50 60,50 100)'), ('SRID=28992;LINESTRING(60 48,65 48,65 52,60 52,60 48)');
CREATE TEMP TABLE isle_p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO isle_p VALUES ('a', 'SRID=28992;POINT(10 50)', '11', '1000AA'), ('c', 'SRID=28992;POINT(90 50)', '11', '1000CC'),
  ('b', 'SRID=28992;POINT(62 50)', '11', '1000BB');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('isle_e', 'isle_p', 'coarse_isle')$$, 'the bulge and the island');
CREATE TEMP TABLE isle AS SELECT * FROM ppc_coarse_regions('coarse_isle', 6, 30);
SELECT is((SELECT string_agg(postcode || ' ' || n_parts || ' ' || n_enclaves || ' ' || round(ST_Area(geom)), ', ' ORDER BY postcode) FROM isle),
          '1000AA 1 1 5380, 1000BB 1 0 20, 1000CC 1 0 4600', 'the island stays in A: three codes, each whole, B a hole of A');
SELECT is_empty($$SELECT 1 FROM isle a JOIN isle b ON a.postcode < b.postcode WHERE ST_Area(ST_Intersection(a.geom, b.geom)) > 1e-9$$,
                'and nothing overlaps');
SELECT ok((SELECT ST_Covers(geom, 'SRID=28992;POINT(62 50)'::geometry) FROM isle WHERE postcode = '1000BB')
          AND (SELECT ST_Covers(geom, 'SRID=28992;POINT(65 41)'::geometry) FROM isle WHERE postcode = '1000AA'),
          'the bulge is A''s');

-- two parts of one code that touch at two nodes around a part of another:
-- C (1000CA west, 1000CB east) meets itself only at the diamond E's top and
-- bottom corners, T and B between; E is not C's, though C's boundary
-- encloses it (found on a 5,000-parcel town: an area built from a code's
-- boundary lines alone took such a diamond)
CREATE TEMP TABLE dia_e(geom geometry);
INSERT INTO dia_e VALUES ('SRID=28992;LINESTRING(0 0,40 0,40 40,0 40,0 0)'),
  ('SRID=28992;LINESTRING(20 30,25 20,20 10,15 20,20 30)'),
  ('SRID=28992;LINESTRING(10 40,20 30,30 40)'), ('SRID=28992;LINESTRING(10 0,20 10,30 0)');
CREATE TEMP TABLE dia_p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO dia_p VALUES ('x', 'SRID=28992;POINT(5 20)', '11', '1000CA'), ('y', 'SRID=28992;POINT(35 20)', '11', '1000CB'),
  ('e', 'SRID=28992;POINT(20 20)', '11', '1000EA'), ('t', 'SRID=28992;POINT(20 37)', '11', '1000TA'),
  ('b', 'SRID=28992;POINT(20 3)', '11', '1000BA');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('dia_e', 'dia_p', 'coarse_dia')$$, 'the diamond');
CREATE TEMP TABLE dia AS SELECT * FROM ppc_coarse_regions('coarse_dia', 5, 1);
SELECT is((SELECT string_agg(postcode || ' ' || n_parts || ' ' || round(ST_Area(geom)), ', ' ORDER BY postcode) FROM dia),
          '1000B 1 100, 1000C 2 1300, 1000E 1 100, 1000T 1 100', 'C in two parts, the diamond E''s');
SELECT is_empty($$SELECT 1 FROM dia a JOIN dia b ON a.postcode < b.postcode WHERE ST_Area(ST_Intersection(a.geom, b.geom)) > 1e-9$$,
                'and nothing overlaps');

-- bad input
SELECT throws_ok($$SELECT * FROM ppc_coarse_regions('coarse_town', 5, -1)$$, '22023', NULL, 'a negative tolerance');
SELECT throws_ok($$SELECT * FROM ppc_coarse_regions('coarse_town', 5, 'NaN')$$, '22023', NULL, 'tolerance NaN');
SELECT throws_ok($$SELECT * FROM ppc_coarse_regions('coarse_town', 5, NULL)$$, '22023', NULL, 'tolerance NULL');
SELECT throws_ok($$SELECT * FROM ppc_coarse_regions('no_such_map', 5, 5)$$, '42704', NULL, 'an unknown map');
CREATE TEMP TABLE et AS SELECT ppc_map_table('coarse_town', 'edges') AS t;
SELECT format('UPDATE %s SET geom = ST_StartPoint(geom) WHERE edge_id = (SELECT min(edge_id) FROM %s WHERE left_face = 0)', t, t) AS q
  FROM et \gset
:q;
SELECT throws_ok($$SELECT * FROM ppc_coarse_regions('coarse_town', 5, 5)$$, 'XX001', NULL, 'a hand-edited edge that is a point');

SELECT * FROM finish();
ROLLBACK;
