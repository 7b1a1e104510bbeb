-- Partitioned M1 to M4 (issue 17, docs/partitioned.md): the map built per
-- partition and stitched over the seams (M3 and M4 on the stitched faces)
-- is the serial build's map: its regions byte for byte, and every face's
-- postcodes, round, Q and region; bad stitch input gets clear errors.
BEGIN;
SELECT plan(21);
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;

-- partitions as in 16_partition.sql: k irregular cells, infrastructure
-- against the rest (a partition without addressed parcel, every road along
-- a seam)
CREATE FUNCTION pg_temp.cells(g geometry, k integer, ext geometry) RETURNS text LANGUAGE sql IMMUTABLE AS $$
  SELECT (SELECT s.i FROM (SELECT i, ST_SetSRID(ST_Point(ST_XMin(ext) + (ST_XMax(ext) - ST_XMin(ext)) * ((i * 0.618034) % 1),
                                                          ST_YMin(ext) + (ST_YMax(ext) - ST_YMin(ext)) * ((i * 0.414214 + 0.1) % 1)),
                                                 ST_SRID(g)) AS c
                             FROM generate_series(1, k) i) s
          ORDER BY s.c <-> g, s.i LIMIT 1)::text
$$;
-- The town with an island east of it: a square of three strips without
-- postcode, each strip's parcel in a partition of its own. No face with a
-- postcode reaches the island: it takes the nearest postcode (seeded at one
-- face) and grows over the three partitions.
CREATE TEMP TABLE isle_e AS
  SELECT edge_id, geom FROM town_edges
  UNION ALL
  SELECT -i, ST_SetSRID(ST_MakeLine(ARRAY[ST_Point(b.x + 200 + 30 * (i - 1), b.y), ST_Point(b.x + 230 + 30 * (i - 1), b.y),
                                           ST_Point(b.x + 230 + 30 * (i - 1), b.y + 90), ST_Point(b.x + 200 + 30 * (i - 1), b.y + 90),
                                           ST_Point(b.x + 200 + 30 * (i - 1), b.y)]), 28992)
    FROM generate_series(1, 3) i, (SELECT ST_XMax(ST_Extent(geom)) AS x, ST_YMin(ST_Extent(geom)) AS y FROM town_edges) b;
CREATE TEMP TABLE isle_p AS
  SELECT p.*, pg_temp.cells(p.geom, 2, e.b) AS c2, pg_temp.cells(p.geom, 7, e.b) AS c7,
         pg_temp.cells(p.geom, 16, e.b) AS c16, 'all'::text AS c1,
         (p.culture_code IN ('41', '89'))::text AS culture
    FROM town_parcels p, (SELECT ST_Extent(geom)::geometry AS b FROM town_parcels) e;
INSERT INTO isle_p (parcel_id, culture_code, postcode, geom, c2, c7, c16, c1, culture)
  SELECT 'ISLE ' || i, '10', NULL, ST_SetSRID(ST_Point(b.x + 215 + 30 * (i - 1), b.y + 45), 28992),
         'isle ' || i, 'isle ' || i, 'isle ' || i, 'all', 'isle ' || i
    FROM generate_series(1, 3) i, (SELECT ST_XMax(ST_Extent(geom)) AS x, ST_YMin(ST_Extent(geom)) AS y FROM town_edges) b;
CREATE TEMP TABLE messy_p AS
  SELECT p.*, pg_temp.cells(p.geom, 7, e.b) AS c7 FROM messy_parcels p,
         (SELECT ST_Extent(geom)::geometry AS b FROM messy_parcels) e;

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('isle_e', 'isle_p', 'pmap_serial')$$, 'the serial build');
SELECT is((SELECT count(*) FROM ppc_map_anomalies('pmap_serial') WHERE kind = 'face_unreachable'), 1::bigint,
          'the island is unreachable: seeded once from the nearest postcode');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_p', 'pmap_messy',
                                                      extent => (SELECT geom FROM messy_extent))$$,
                'the messy town''s serial build with its extent');

-- The stitched map against the stored map: the regions that differ in any
-- column, and the faces whose postcodes, round, Q or region differ.
CREATE FUNCTION pg_temp.differ(map text, edges regclass, parcels regclass, col name, ext geometry DEFAULT NULL)
RETURNS text LANGUAGE plpgsql AS $$
DECLARE r bigint; f bigint;
BEGIN
  CREATE TEMP TABLE IF NOT EXISTS pmap_t AS SELECT * FROM ppc_map_regions(map) WITH NO DATA;
  TRUNCATE pmap_t;
  INSERT INTO pmap_t SELECT * FROM ppc_partition_map(edges, parcels, col, extent => ext);
  SELECT count(*) INTO r FROM ppc_map_regions(map) s FULL JOIN pmap_t t ON t.region_id = s.region_id
   WHERE s.region_id IS NULL OR t.region_id IS NULL OR ST_AsBinary(s.geom) <> ST_AsBinary(t.geom)
      OR s.postcode IS DISTINCT FROM t.postcode OR s.postcodes IS DISTINCT FROM t.postcodes
      OR s.n_faces <> t.n_faces OR s.n_addressed <> t.n_addressed OR s.n_assigned <> t.n_assigned
      OR s.n_parts <> t.n_parts OR s.q <> t.q OR s.area <> t.area;
  SELECT count(*) INTO f FROM ppc_map_faces(map) s
    FULL JOIN (SELECT * FROM pg_temp._ppc_stitch_rows WHERE kind = 'face') t ON t.id = s.face_id
   WHERE s.face_id IS NULL OR t.id IS NULL OR s.postcodes IS DISTINCT FROM t.postcodes
      OR s.iteration IS DISTINCT FROM t.iteration OR s.q <> t.q OR s.region_id IS DISTINCT FROM t.region_id;
  RETURN r || ' regions, ' || f || ' faces';
END
$$;
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c1'), '0 regions, 0 faces', 'one partition: the serial map');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c2'), '0 regions, 0 faces', '2 cells: the serial map');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c7'), '0 regions, 0 faces', '7 cells: the serial map');
SELECT ok((SELECT count(*) FROM (SELECT t.region_id FROM pg_temp._ppc_stitch_rows t
                                    JOIN pg_temp._ppc_stitched s ON s.face_id = t.id
                                   WHERE t.kind = 'face' AND t.postcodes IS NOT NULL
                                   GROUP BY t.region_id HAVING count(DISTINCT s.partition_value) >= 3) x) > 0,
          'with 7 cells, postcode regions span three partitions');
SELECT is((SELECT count(DISTINCT s.partition_value) FROM pg_temp._ppc_stitch_rows t
             JOIN pg_temp._ppc_stitched s ON s.face_id = t.id
            WHERE t.kind = 'face' AND s.parcel_id LIKE 'ISLE %'), 3::bigint,
          'the island spans three partitions');
SELECT is((SELECT count(DISTINCT t.postcodes) FROM pg_temp._ppc_stitch_rows t
             JOIN pg_temp._ppc_stitched s ON s.face_id = t.id
            WHERE t.kind = 'face' AND s.parcel_id LIKE 'ISLE %' AND t.iteration > 0), 1::bigint,
          'and grew one postcode over them');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c16'), '0 regions, 0 faces', '16 cells: the serial map');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'culture'), '0 regions, 0 faces',
          'infrastructure against the rest (no addressed parcel in one; every road along a seam): the serial map');
SELECT is(pg_temp.differ('pmap_messy', 'messy_edges', 'messy_p', 'c7', (SELECT geom FROM messy_extent)),
          '0 regions, 0 faces', 'the messy town in 7 cells with its extent: the serial map');
SELECT is((SELECT count(*) FROM ppc_partition_map('isle_e', 'isle_p', 'c7', unreachable => 'null')
            WHERE postcodes IS NULL), 1::bigint, 'unreachable => null: the island keeps no postcode');

-- bad input
SELECT throws_ok($$SELECT * FROM ppc_partition_map('isle_e', 'isle_p', 'c7', unreachable => 'far')$$, '22023',
                 'ppc: unreachable must be ''nearest'' or ''null'', got ''far''', 'a bad unreachable');
SELECT throws_ok($$SELECT * FROM ppc_partition_map('isle_e', 'isle_p', NULL)$$, 'P0001',
                 'ppc: partition_column must not be NULL', 'a NULL partition column');
-- the stitch reads its faces from a table: hand-written rows are checked
CREATE TEMP TABLE st_bad AS SELECT face_id, source_face_id, parcel_id, postcodes, is_infrastructure, walk
  FROM pg_temp._ppc_stitched;
CREATE FUNCTION pg_temp.stitch(t regclass) RETURNS bigint LANGUAGE sql AS $$
  SELECT count(*) FROM _ppc_stitch_map(t, 28992, 0.001, (SELECT min(ST_XMin(geom)) FROM town_edges),
                                       (SELECT min(ST_YMin(geom)) FROM town_edges), 'nearest') WHERE kind = 'region'
$$;
SELECT is(pg_temp.stitch('st_bad'), (SELECT count(*) FROM ppc_map_regions('pmap_serial')),
          'the stitch of the stitched faces (7 cells): the serial map''s regions');
INSERT INTO st_bad SELECT (SELECT max(face_id) + 1 FROM st_bad), source_face_id, parcel_id, postcodes,
                          is_infrastructure, walk FROM st_bad WHERE face_id = 5;
SELECT throws_like($$SELECT pg_temp.stitch('st_bad')$$, 'ppc: the stitch: the stitched faces 5 and % both lie left of the edge from %: they overlap',
                   'a face stitched twice: its faces overlap');
DELETE FROM st_bad WHERE face_id = (SELECT max(face_id) FROM st_bad);
UPDATE st_bad SET walk = ARRAY[3, 0, 0, 1, 0]::float8[] WHERE face_id = 7;
SELECT throws_like($$SELECT pg_temp.stitch('st_bad')$$, 'ppc: the stitched faces: the stitched face 7''s boundary walk is not well formed%',
                   'a walk shorter than it says');
UPDATE st_bad SET walk = NULL WHERE face_id = 7;
SELECT throws_like($$SELECT pg_temp.stitch('st_bad')$$, 'ppc: a stitched face has a NULL%', 'a NULL walk');
DELETE FROM st_bad WHERE face_id = 7;
SELECT throws_like($$SELECT pg_temp.stitch('st_bad')$$, 'ppc: the stitched faces: the stitched face 8 is out of order: face 7 was expected',
                   'a face missing');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', 'pmap_after')$$,
                'the backend lives on');

SELECT * FROM finish();
ROLLBACK;
