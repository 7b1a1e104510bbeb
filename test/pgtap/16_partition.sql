-- Partitioned M1 + M2 (issue 17, docs/partitioned.md): the faces built per
-- partition on their halos and stitched are the serial build's faces, byte
-- for byte, for partitions of any shape; bad input gets clear errors.
BEGIN;
SELECT plan(27);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- The town and the messy town (a river and a margin without parcels, gaps,
-- slivers, an unaddressed island; SRID 3035) with partition columns:
--   cells: k irregular cells (nearest of k seed points), k = 1, 2, 7, 16
--   scatter: every parcel in one of 5 partitions by a hash of its id (each
--            partition spread over the whole town)
--   culture: the infrastructure parcels (roads, water) one partition, the
--            rest another: a partition with no addressed parcel at all, and
--            every road parcel along a seam
CREATE FUNCTION pg_temp.cells(g geometry, k integer, ext geometry) RETURNS text LANGUAGE sql IMMUTABLE AS $$
  SELECT (SELECT s.i FROM (SELECT i, ST_SetSRID(ST_Point(ST_XMin(ext) + (ST_XMax(ext) - ST_XMin(ext)) * ((i * 0.618034) % 1),
                                                          ST_YMin(ext) + (ST_YMax(ext) - ST_YMin(ext)) * ((i * 0.414214 + 0.1) % 1)),
                                                 ST_SRID(g)) AS c
                             FROM generate_series(1, k) i) s
          ORDER BY s.c <-> g, s.i LIMIT 1)::text
$$;
CREATE TEMP TABLE town_p AS
  SELECT p.*, pg_temp.cells(p.geom, 2, e.b) AS c2, pg_temp.cells(p.geom, 7, e.b) AS c7,
         pg_temp.cells(p.geom, 16, e.b) AS c16, 'all'::text AS c1, (abs(hashtext(p.parcel_id)) % 5)::text AS scatter,
         (p.culture_code IN ('41', '89'))::text AS culture
    FROM town_parcels p, (SELECT ST_Extent(geom)::geometry AS b FROM town_parcels) e;
CREATE TEMP TABLE messy_p AS
  SELECT p.*, pg_temp.cells(p.geom, 7, e.b) AS c7, pg_temp.cells(p.geom, 3, e.b) AS c3,
         (p.culture_code IN ('41', '89'))::text AS culture
    FROM messy_parcels p, (SELECT ST_Extent(geom)::geometry AS b FROM messy_parcels) e;

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_p', 'part_serial')$$, 'the serial build');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_p', 'part_messy_serial',
                                                      extent => (SELECT geom FROM messy_extent))$$,
                'the messy town''s serial build with its extent');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_p', 'part_messy_serial_noext')$$,
                'and without');

-- stitched faces against the map's: the rows that differ in any column
CREATE FUNCTION pg_temp.differ(map text, edges regclass, parcels regclass, col name, halo float8 DEFAULT 100,
                               ext geometry DEFAULT NULL) RETURNS bigint LANGUAGE sql AS $$
  WITH s AS (SELECT * FROM ppc_map_faces(map)),
       t AS (SELECT * FROM ppc_partition_faces(edges, parcels, col, halo => halo, extent => ext))
  SELECT count(*) FROM s FULL JOIN t ON t.face_id = s.face_id
   WHERE s.face_id IS NULL OR t.face_id IS NULL OR ST_AsBinary(s.geom) <> ST_AsBinary(t.geom)
      OR s.parcel_id IS DISTINCT FROM t.parcel_id OR s.source_face_id <> t.source_face_id
      OR s.area <> t.area OR s.origin <> t.origin
$$;
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'c1'), 0::bigint, 'one partition: the serial faces');
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'c2'), 0::bigint, '2 cells: the serial faces');
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'c7'), 0::bigint, '7 cells: the serial faces');
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'c16'), 0::bigint, '16 cells: the serial faces');
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'c7', halo => 5), 0::bigint,
          '7 cells with a 5 m halo (grown where a face needs it): the serial faces');
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'scatter'), 0::bigint,
          '5 scattered partitions: the serial faces');
SELECT is(pg_temp.differ('part_serial', 'town_edges', 'town_p', 'culture'), 0::bigint,
          'infrastructure against the rest (no addressed parcel in one; every road along a seam): the serial faces');
SELECT is(pg_temp.differ('part_messy_serial', 'messy_edges', 'messy_p', 'c7', ext => (SELECT geom FROM messy_extent)),
          0::bigint, 'the messy town in 7 cells with its extent: the serial faces');
SELECT is(pg_temp.differ('part_messy_serial', 'messy_edges', 'messy_p', 'culture', ext => (SELECT geom FROM messy_extent)),
          0::bigint, 'the messy town, infrastructure against the rest, with its extent: the serial faces');
SELECT is(pg_temp.differ('part_messy_serial_noext', 'messy_edges', 'messy_p', 'c3'), 0::bigint,
          'the messy town in 3 cells without extent: the serial faces');
-- A dangling edge that alone reaches a lower kilometre block: the serial
-- build moves its origin up to the block of what remains, and so does the
-- stitch (a second pass, with a NOTICE).
CREATE TEMP TABLE town_e2 AS
  SELECT edge_id, geom FROM town_edges
  UNION ALL
  SELECT -1, ST_MakeLine(v.geom, ST_Translate(v.geom, -1500, 0))
    FROM (SELECT d.geom FROM town_edges e, ST_DumpPoints(e.geom) d ORDER BY ST_X(d.geom), ST_Y(d.geom) LIMIT 1) v;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_e2', 'town_p', 'part_dangling')$$, 'with a dangling edge far west');
SELECT is(pg_temp.differ('part_dangling', 'town_e2', 'town_p', 'c7'), 0::bigint,
          'a dangling edge alone in a lower block: the serial faces');
-- the faces without parcel (the river, the margin, gaps) came from several
-- partitions and are there once
SELECT ok((SELECT count(*) FROM ppc_partition_faces('messy_edges', 'messy_p', 'c7',
                                                    extent => (SELECT geom FROM messy_extent)) WHERE parcel_id IS NULL) > 0,
          'the messy town has faces without parcel');
SELECT is((SELECT count(*) FROM ppc_partition_faces('town_edges', 'town_p', 'c7') f JOIN town_p p USING (parcel_id)
            WHERE f.partition_value IS DISTINCT FROM p.c7), 0::bigint,
          'a face with a parcel is built by the parcel''s partition');

-- bad input
SELECT throws_ok($$SELECT * FROM ppc_partition_faces('town_edges', 'town_p', NULL)$$, 'P0001',
                 'ppc: partition_column must not be NULL', 'a NULL partition column');
SELECT throws_ok($$SELECT * FROM ppc_partition_faces('town_edges', 'town_p', 'gemeente')$$, 'P0001',
                 'ppc: table town_p has no column gemeente', 'a missing partition column');
UPDATE town_p SET c2 = NULL WHERE parcel_id = (SELECT min(parcel_id) FROM town_p);
SELECT throws_like($$SELECT * FROM ppc_partition_faces('town_edges', 'town_p', 'c2')$$,
                   'ppc: parcel % has no partition (c2 is NULL)', 'a parcel without partition');
SELECT throws_ok($$SELECT * FROM ppc_partition_faces('town_edges', 'town_p', 'c7', halo => 0)$$, 'P0001',
                 'ppc: halo must be a positive number of metres', 'halo 0');
SELECT throws_ok($$SELECT * FROM ppc_partition_faces('town_edges', 'town_p', 'c7', halo => 'NaN')$$, 'P0001',
                 'ppc: halo must be a positive number of metres', 'halo NaN');
SELECT throws_ok($$SELECT * FROM _ppc_partition_faces('town_edges', 'town_p', ARRAY['x'], 'geom', 'parcel_id', 'geom',
                   'culture_code', 'postcode', 0.001, 0.01, NULL, 25, 0, 'jones', 'closest', false, true, true, false,
                   NULL, 1000, 'ignore', 'nearest', ARRAY[0, 0, 1, 1]::float8[], 0, 0, 0)$$, '0A000',
                 'ppc: a partitioned build cannot use two_phase or split_multi yet', 'two_phase is refused');
SELECT throws_ok($$SELECT * FROM _ppc_partition_faces('town_edges', 'town_p', ARRAY['x'], 'geom', 'parcel_id', 'geom',
                   'culture_code', 'postcode', 0.001, 0.01, NULL, 25, 0, 'jones', 'closest', false, true, false, false,
                   NULL, 1000, 'ignore', 'nearest', ARRAY[0, 0, 1]::float8[], 0, 0, 0)$$, '22023',
                 'ppc: the partition''s frame must be float8[4] (x0, y0, x1, y1) without NULLs', 'a bad frame');
SELECT throws_ok($$SELECT * FROM _ppc_partition_faces('town_edges', 'town_p', ARRAY['x'], 'geom', 'parcel_id', 'geom',
                   'culture_code', 'postcode', 0.001, 0.01, NULL, 25, 0, 'jones', 'closest', false, true, false, false,
                   NULL, 1000, 'ignore', 'nearest', ARRAY[1, 0, 0, 1]::float8[], 0, 0, 0)$$, '22023',
                 'ppc: the partition''s frame must be a box with x0 < x1 and y0 < y1 and open sides 0 to 15',
                 'a frame that is no box');
CREATE TEMP TABLE town_crossing AS
  SELECT edge_id, geom FROM town_edges
  UNION ALL SELECT -1, ST_SetSRID(ST_MakeLine(ST_Point(c.x, c.y), ST_Point(c.x + 10, c.y + 3)), 28992) FROM
    (SELECT ST_X(ST_Centroid(ST_Extent(geom))) AS x, ST_Y(ST_Centroid(ST_Extent(geom))) AS y FROM town_edges) c
  UNION ALL SELECT -2, ST_SetSRID(ST_MakeLine(ST_Point(c.x, c.y + 3), ST_Point(c.x + 10, c.y + 0.001)), 28992) FROM
    (SELECT ST_X(ST_Centroid(ST_Extent(geom))) AS x, ST_Y(ST_Centroid(ST_Extent(geom))) AS y FROM town_edges) c;
SELECT throws_like($$SELECT * FROM ppc_partition_faces('town_crossing', 'town_p', 'c7')$$,
                   '%the edges cross between grid points % in this partition''s halo; a partitioned build needs noded edges',
                   'edges that cross between grid points are refused');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'part_after')$$,
                'the backend lives on');

SELECT * FROM finish();
ROLLBACK;
