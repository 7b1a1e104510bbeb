-- Partitioned M1 to M4 (issue 17, docs/partitioned.md): the map built per
-- partition and stitched over the seams (M3 and M4 on the stitched faces)
-- is the serial build's map: its regions byte for byte, and every face's
-- postcodes, round, Q and region; bad stitch input gets clear errors.
BEGIN;
SELECT plan(30);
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
-- Dangling crosses: in a parcel of each 7-cell partition with addresses, two short edges
-- crossing at a grid point (a crossing_noded point and four dangling
-- edges, removed), so that the partitioned map's anomalies without face
-- or parcel are checked too (each once, where its partition returns the
-- face it lies in).
INSERT INTO isle_e
  SELECT -100 - 2 * k + d, CASE d WHEN 0 THEN ST_MakeLine(ST_Translate(g, 0.15, 0.25), ST_Translate(g, 0.35, 0.25))
                                  ELSE ST_MakeLine(ST_Translate(g, 0.25, 0.15), ST_Translate(g, 0.25, 0.35)) END
    FROM (SELECT row_number() OVER (ORDER BY c7) AS k, g
            FROM (SELECT DISTINCT ON (c7) c7, geom AS g FROM isle_p WHERE postcode IS NOT NULL ORDER BY c7, parcel_id) x) y,
         generate_series(0, 1) d;
CREATE TEMP TABLE messy_p AS
  SELECT p.*, pg_temp.cells(p.geom, 7, e.b) AS c7 FROM messy_parcels p,
         (SELECT ST_Extent(geom)::geometry AS b FROM messy_parcels) e;

SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('isle_e', 'isle_p', 'pmap_serial')$$, 'the serial build');
SELECT is((SELECT count(*) FROM ppc_map_anomalies('pmap_serial') WHERE kind = 'face_unreachable'), 1::bigint,
          'the island is unreachable: seeded once from the nearest postcode');
SELECT is((SELECT string_agg(kind || ' ' || n, ', ' ORDER BY kind) FROM (SELECT kind, count(*) n FROM ppc_map_anomalies('pmap_serial')
            WHERE kind IN ('crossing_noded', 'dangling_edge') GROUP BY kind) x),
          (SELECT 'crossing_noded ' || n || ', dangling_edge ' || 4 * n FROM (SELECT count(DISTINCT c7) n FROM isle_p
            WHERE postcode IS NOT NULL) x), 'the crosses: a crossing and four dangling edges reported for each');
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_p', 'pmap_messy',
                                                      extent => (SELECT geom FROM messy_extent))$$,
                'the messy town''s serial build with its extent');

-- The stored partitioned map (pmap_part) against the stored serial map:
-- the rows of each kind that differ in any column (geometries as bytes),
-- and whether the maps' Q and extent differ.
-- The rows (these columns of the rows function fn) of one map that the
-- other lacks, either way, counted with duplicates.
CREATE FUNCTION pg_temp.rows_differ(cols text, fn text, m1 text, m2 text) RETURNS bigint LANGUAGE plpgsql AS $$
DECLARE n bigint;
BEGIN
  EXECUTE format('SELECT count(*) FROM ((SELECT %1$s FROM %2$I($1) EXCEPT ALL SELECT %1$s FROM %2$I($2))
                                        UNION ALL (SELECT %1$s FROM %2$I($2) EXCEPT ALL SELECT %1$s FROM %2$I($1))) d',
                 cols, fn) INTO n USING m1, m2;
  RETURN n;
END
$$;
CREATE FUNCTION pg_temp.differ(map text, edges regclass, parcels regclass, col name, ext geometry DEFAULT NULL)
RETURNS text LANGUAGE plpgsql AS $$
DECLARE f bigint; e bigint; r bigint; a bigint; m boolean;
BEGIN
  PERFORM count(*) FROM ppc_partition_map(edges, parcels, col, 'pmap_part', extent => ext);
  f := pg_temp.rows_differ('face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region_id, ST_AsEWKB(geom)',
                           'ppc_map_faces', map, 'pmap_part');
  e := pg_temp.rows_differ('edge_id, left_face, right_face, kind, ST_AsEWKB(geom)', 'ppc_map_edges', map, 'pmap_part');
  r := pg_temp.rows_differ('region_id, postcode, postcodes, n_faces, n_addressed, n_assigned, n_parts, q, area, ST_AsEWKB(geom)',
                           'ppc_map_regions', map, 'pmap_part');
  a := pg_temp.rows_differ('kind, parcel_id, face_id, detail, ST_AsEWKB(geom)', 'ppc_map_anomalies', map, 'pmap_part');
  SELECT s.q IS DISTINCT FROM p.q OR ST_AsEWKB(s.extent) IS DISTINCT FROM ST_AsEWKB(p.extent) INTO m
    FROM ppc.maps s, ppc.maps p WHERE s.name = map AND p.name = 'pmap_part';
  RETURN f || ' faces, ' || e || ' edges, ' || r || ' regions, ' || a || ' anomalies' ||
         CASE WHEN m THEN ', Q or extent' ELSE '' END;
END
$$;
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c1'), '0 faces, 0 edges, 0 regions, 0 anomalies', 'one partition: the serial map');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c2'), '0 faces, 0 edges, 0 regions, 0 anomalies', '2 cells: the serial map');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c7'), '0 faces, 0 edges, 0 regions, 0 anomalies', '7 cells: the serial map');
SELECT ok((SELECT count(*) FROM (SELECT t.region_id FROM ppc_map_faces('pmap_part') t
                                    JOIN pg_temp._ppc_stitched s ON s.face_id = t.face_id
                                   WHERE t.postcodes IS NOT NULL
                                   GROUP BY t.region_id HAVING count(DISTINCT s.partition_value) >= 3) x) > 0,
          'with 7 cells, postcode regions span three partitions');
SELECT is((SELECT count(DISTINCT s.partition_value) FROM ppc_map_faces('pmap_part') t
             JOIN pg_temp._ppc_stitched s ON s.face_id = t.face_id
            WHERE s.parcel_id LIKE 'ISLE %'), 3::bigint,
          'the island spans three partitions');
SELECT is((SELECT count(DISTINCT t.postcodes) FROM ppc_map_faces('pmap_part') t
            WHERE t.parcel_id LIKE 'ISLE %' AND t.iteration > 0), 1::bigint,
          'and grew one postcode over them');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'c16'), '0 faces, 0 edges, 0 regions, 0 anomalies', '16 cells: the serial map');
SELECT is(pg_temp.differ('pmap_serial', 'isle_e', 'isle_p', 'culture'), '0 faces, 0 edges, 0 regions, 0 anomalies',
          'infrastructure against the rest (no addressed parcel in one; every road along a seam): the serial map');
SELECT is(pg_temp.differ('pmap_messy', 'messy_edges', 'messy_p', 'c7', (SELECT geom FROM messy_extent)),
          '0 faces, 0 edges, 0 regions, 0 anomalies', 'the messy town in 7 cells with its extent: the serial map');
SELECT is((SELECT count(*) FROM ppc_partition_map('isle_e', 'isle_p', 'c7', 'pmap_null', unreachable => 'null')
            WHERE postcodes IS NULL), 1::bigint, 'unreachable => null: the island keeps no postcode');
SELECT is((SELECT count(*) FROM ppc_map_anomalies('pmap_null') WHERE kind = 'face_unassigned'),
          (SELECT count(*) FROM ppc_map_faces('pmap_null') WHERE parcel_id LIKE 'ISLE %'),
          'and each of its faces is reported unassigned');

-- the stored map is a map like any other: lookups, its catalog row, a rebuild
SELECT is((SELECT count(*) FROM (SELECT ppc_postcode(geom, 'pmap_part') a, ppc_postcode(geom, 'pmap_messy') b
                                   FROM messy_p) x WHERE a IS DISTINCT FROM b), 0::bigint,
          'ppc_postcode on the partitioned map: the serial map''s postcode at every parcel point');
SELECT is((SELECT parameters->>'partition_column' || ' ' || (stats->>'partitions') || ' ' || edges_table
             FROM ppc.maps WHERE name = 'pmap_part'),
          'c7 ' || (SELECT count(DISTINCT c7) FROM messy_p) || ' messy_edges', 'its catalog row names the partitions');
SELECT is((SELECT count(*) FROM ppc_partition_map('messy_edges', 'messy_p', 'c7', 'pmap_part')), 291::bigint,
          'built again under the same name: replaced');
SELECT is((SELECT count(*) FROM ppc.maps WHERE name = 'pmap_part'), 1::bigint, 'one map of that name');

-- a name the caller cannot replace is refused before any partition is built
CREATE ROLE regress_ppc_pm_a;
CREATE ROLE regress_ppc_pm_b;
GRANT CREATE ON SCHEMA public TO regress_ppc_pm_a, regress_ppc_pm_b;
GRANT SELECT ON small_edges, small_parcels TO regress_ppc_pm_a;
SET LOCAL ROLE regress_ppc_pm_a;
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', 'pmap_of_a')$$,
                'one role builds a map');
SET LOCAL ROLE regress_ppc_pm_b;
SELECT throws_ok($$SELECT * FROM ppc_partition_map('small_edges', 'small_parcels', 'culture_code', 'pmap_of_a')$$,
                 '42501', 'ppc: map "pmap_of_a" belongs to role regress_ppc_pm_a',
                 'another role cannot replace it with a partitioned build (refused before reading a row)');
RESET ROLE;
SELECT is((SELECT owner FROM ppc.maps WHERE name = 'pmap_of_a'), 'regress_ppc_pm_a'::name, 'the map is left as it was');

-- bad input
SELECT throws_ok($$SELECT * FROM ppc_partition_map('isle_e', 'isle_p', 'c7', unreachable => 'far')$$, '22023',
                 'ppc: unreachable must be ''nearest'' or ''null'', got ''far''', 'a bad unreachable');
SELECT throws_ok($$SELECT * FROM ppc_partition_map('isle_e', 'isle_p', NULL)$$, 'P0001',
                 'ppc: partition_column must not be NULL', 'a NULL partition column');
-- the stitch reads its faces from a table: hand-written rows are checked
CREATE TEMP TABLE st_bad AS SELECT face_id, source_face_id, parcel_id, postcodes, is_infrastructure, walk
  FROM pg_temp._ppc_stitched;
CREATE FUNCTION pg_temp.stitch(t regclass) RETURNS bigint LANGUAGE sql AS $$
  SELECT count(*) FROM _ppc_stitch_map(t, 3035, 0.001, (SELECT min(ST_XMin(geom)) FROM messy_edges),
                                       (SELECT min(ST_YMin(geom)) FROM messy_edges), 'nearest') WHERE kind = 'region'
$$;
SELECT is(pg_temp.stitch('st_bad'), (SELECT count(*) FROM ppc_map_regions('pmap_messy')),
          'the stitch of the stitched faces (the messy town, 7 cells): the serial map''s regions');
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
