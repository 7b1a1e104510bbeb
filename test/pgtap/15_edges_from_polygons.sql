-- ppc_edges_from_polygons with ppc's own noding (issue 18; snap > 0):
-- shared boundaries once, T-junctions and crossings noded, holes and
-- multipolygons, gaps and overlaps counted from the noding itself, the same
-- edges in any row order, the same lines as GEOS's overlay where the input
-- is on the grid, and the errors.
BEGIN;
SELECT plan(19);
SET LOCAL client_min_messages = warning;

-- A | B share x = 10 (B shorter: a 10 m2 gap under C, closed by F, and
-- A's corner (10, 10) is a T-junction on C's edge); D overlaps B by 2 m2; E's top is
-- 0.4 mm from A's bottom (snapped onto it); G is a square with a hole that
-- H fills exactly; K is a multipolygon of two squares; L crosses M's edges
-- without shared vertices (an X of two bars).
CREATE TEMP TABLE p(id text, geom geometry);
INSERT INTO p VALUES
  ('A', ST_MakeEnvelope(0, 0, 10, 10, 28992)),
  ('B', ST_MakeEnvelope(10, 0, 20, 9, 28992)),
  ('C', ST_MakeEnvelope(0, 10, 20, 20, 28992)),
  ('F', ST_MakeEnvelope(20, 0, 30, 20, 28992)),
  ('D', ST_MakeEnvelope(12, -1, 14, 1, 28992)),
  ('E', ST_MakeEnvelope(0, -5, 10, 0.0004, 28992)),
  ('G', 'SRID=28992;POLYGON((100 0, 130 0, 130 30, 100 30, 100 0), (110 10, 110 20, 120 20, 120 10, 110 10))'),
  ('H', ST_MakeEnvelope(110, 10, 120, 20, 28992)),
  ('K', 'SRID=28992;MULTIPOLYGON(((200 0, 210 0, 210 10, 200 10, 200 0)), ((220 0, 230 0, 230 10, 220 10, 220 0)))'),
  ('L', ST_MakeEnvelope(300, 4, 320, 6, 28992)),
  ('M', ST_MakeEnvelope(309, -5, 311, 15, 28992));

CREATE TEMP TABLE e AS SELECT * FROM ppc_edges_from_polygons('p', report => false);

SELECT is((SELECT count(*) FROM e WHERE ST_Covers(geom, 'SRID=28992;LINESTRING(10 0.5, 10 8.5)'::geometry)), 1::bigint,
  'a shared boundary is one edge');
SELECT is((SELECT count(*) FROM e WHERE ST_Covers(geom, 'SRID=28992;LINESTRING(110 15, 110 16)'::geometry)), 1::bigint,
  'a hole filled by a parcel: its ring is one edge');
SELECT ok((SELECT bool_and(GeometryType(geom) = 'LINESTRING' AND ST_SRID(geom) = 28992 AND ST_NPoints(geom) >= 2) FROM e),
  'edges are LINESTRINGs in the polygons'' SRID');
SELECT ok((SELECT bool_and(ST_X(d.geom) * 1000 = round(ST_X(d.geom) * 1000) AND ST_Y(d.geom) * 1000 = round(ST_Y(d.geom) * 1000))
           FROM e, ST_DumpPoints(e.geom) d),
  'every vertex (crossings too) is on the 1 mm grid');
SELECT is((SELECT count(*) FROM e e1 JOIN e e2 ON e1.edge_id < e2.edge_id
           WHERE ST_Relate(e1.geom, e2.geom, '1********')), 0::bigint,
  'no two edges overlap');
SELECT is((SELECT count(*) FROM e e1 JOIN e e2 ON e1.edge_id < e2.edge_id
           WHERE ST_Crosses(e1.geom, e2.geom) OR ST_Relate(e1.geom, e2.geom, 'T********')), 0::bigint,
  'edges meet only at their ends (noded: the T-junction and the crossings)');
SELECT is((SELECT count(*) FROM ST_Dump((SELECT ST_Polygonize(geom) FROM e))), 17::bigint,
  'the edges polygonize into the 17 faces of the noding');
SELECT is((SELECT array_agg(edge_id ORDER BY edge_id) FROM e), (SELECT array_agg(i::bigint) FROM generate_series(1, (SELECT count(*) FROM e)) i),
  'edge ids are 1..n');

-- same input in another row order: the same rows
CREATE TEMP TABLE p2 AS SELECT * FROM p ORDER BY id DESC;
SELECT is((SELECT string_agg(edge_id || ST_AsEWKT(geom), ';' ORDER BY edge_id) FROM ppc_edges_from_polygons('p2', report => false)),
          (SELECT string_agg(edge_id || ST_AsEWKT(geom), ';' ORDER BY edge_id) FROM e),
  'the same edges, ids and vertex order in any row order');

-- the same linework as GEOS's overlay (ST_UnaryUnion with the grid) here,
-- where nothing lies near but not on the grid
SELECT ok(ST_Equals((SELECT ST_Union(geom) FROM e),
                    (SELECT ST_UnaryUnion(ST_Collect(ST_Boundary(geom)), 0.001) FROM p)),
  'the same lines as ST_UnaryUnion(ST_Collect(ST_Boundary(geom)), 0.001)');

-- gaps and overlaps from the noding
SELECT results_eq(
  $$SELECT kind, n_polygons, round(area::numeric, 6) FROM ppc_polygon_anomalies('p') ORDER BY 1, 3$$,
  $$VALUES ('gap'::text, 0, 10.000000::numeric), ('overlap', 2, 2.000000), ('overlap', 2, 4.000000)$$,
  'ppc_polygon_anomalies: the 10 m2 gap, the 2 m2 overlap, the crossing bars'' overlap square');

-- (the NOTICE with the counts: test/sql/faces_errors.sql)

-- errors
CREATE TEMP TABLE mixed(geom geometry);
INSERT INTO mixed VALUES (ST_MakeEnvelope(0, 0, 1, 1, 28992)), (ST_MakeEnvelope(5, 5, 6, 6, 3857));
SELECT throws_like($$SELECT * FROM ppc_edges_from_polygons('mixed', report => false)$$,
  '%has SRID 3857, other rows have 28992%', 'polygons in two SRIDs: a clear error');
CREATE TEMP TABLE lines(geom geometry);
INSERT INTO lines VALUES ('SRID=28992;LINESTRING(0 0, 1 1)');
SELECT throws_like($$SELECT * FROM ppc_edges_from_polygons('lines', report => false)$$,
  '%no polygon with an area%', 'a table of lines: a clear error');
CREATE TEMP TABLE tiny(geom geometry);
INSERT INTO tiny VALUES (ST_MakeEnvelope(0, 0, 0.0002, 0.0002, 28992));
SELECT throws_like($$SELECT * FROM ppc_edges_from_polygons('tiny', report => false)$$,
  '%no polygon has an area on the grid%', 'polygons that vanish on the grid: a clear error');
SELECT is((SELECT count(*) FROM ppc_edges_from_polygons('p', snap => 0, report => false)) > 0, true,
  'snap 0 still nodes exactly with GEOS');
-- boundaries crossing between grid points: ppc snap-rounds them itself
-- (no fallback), to the lines GEOS's snap rounding makes here
CREATE TEMP TABLE x AS SELECT * FROM p;
INSERT INTO x VALUES ('Q', 'SRID=28992;POLYGON((400 0, 410 3.001, 410 4, 400 1, 400 0))'),
  ('R', ST_MakeEnvelope(404.5, -2, 405.5, 6, 28992));
SELECT ok(ST_Equals((SELECT ST_Union(geom) FROM ppc_edges_from_polygons('x', report => false)),
                    (SELECT ST_UnaryUnion(ST_Collect(ST_Boundary(geom)), 0.001) FROM x)),
  'crossings between grid points: the snap-rounded lines of GEOS');
SELECT is((SELECT count(*) FROM _ppc_node_polygons('x'::regclass, 'geom', 0.001, NULL, 0) e
           WHERE EXISTS (SELECT 1 FROM ST_DumpPoints(e.geom) d
                         WHERE abs(ST_X(d.geom) * 1000 - round(ST_X(d.geom) * 1000)) > 1e-6
                            OR abs(ST_Y(d.geom) * 1000 - round(ST_Y(d.geom) * 1000)) > 1e-6)),
          0::bigint, 'ppc''s own noding snap-rounds them: every vertex on the grid, no fallback needed');
SELECT is((SELECT count(*) FROM _ppc_node_polygons('x'::regclass, 'geom', 0.001, NULL, 0) a
           JOIN _ppc_node_polygons('x'::regclass, 'geom', 0.001, NULL, 0) b ON a.edge_id < b.edge_id
           WHERE ST_Relate(a.geom, b.geom, 'T********') OR ST_Crosses(a.geom, b.geom)), 0::bigint,
          'the snap-rounded edges meet only at their ends');

CREATE TEMP TABLE huge AS SELECT ST_MakeEnvelope(0, 0, 1e14, 1e14, 28992) AS geom;
SELECT is((SELECT count(*) FROM ppc_edges_from_polygons('huge', report => false)), 1::bigint,
  'coordinates beyond ppc''s grid (1e14 m at snap 0.001): GEOS nodes them');

SELECT * FROM finish();
ROLLBACK;
