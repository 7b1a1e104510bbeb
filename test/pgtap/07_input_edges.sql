-- More of the bad-input matrix: malformed postcodes, an infrastructure face
-- with no neighbours, and a parcel table of a million rows with one postcode
-- (a missing boundary: all in one face). Each either a clear ERROR with a
-- hint or a documented repair, and the backend alive afterwards.
BEGIN;
SET LOCAL ppc.report_timings = off;
SET LOCAL client_min_messages = warning;
SELECT plan(16);
CREATE SCHEMA t_more;
SET LOCAL search_path = t_more, public;

CREATE TABLE e(geom geometry);
INSERT INTO e VALUES ('SRID=28992;LINESTRING(0 0,10 0,20 0,20 10,10 10,0 10,0 0)'), ('SRID=28992;LINESTRING(10 0,10 10)'),
  -- a lone road square far away: an infrastructure face with no neighbours
  ('SRID=28992;LINESTRING(100 0,110 0,110 10,100 10,100 0)');
CREATE TABLE p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p VALUES ('A', 'SRID=28992;POINT(5 5)', '11', '1234AB'), ('B', 'SRID=28992;POINT(15 5)', '11', ' 1234AC '),
  ('R', 'SRID=28992;POINT(105 5)', '41', NULL);

-- malformed postcodes
CREATE TABLE p_comma AS SELECT * FROM p;
UPDATE p_comma SET postcode = '1234AB,1234AC' WHERE parcel_id = 'A';
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('e', 'p_comma', 'more')$$, '22023',
                 'ppc: table t_more.p_comma, column geom: parcel A has a malformed postcode "1234AB,1234AC" (empty, longer than 32 bytes, or with a comma or control character)',
                 'a postcode with a comma (a joined set) is refused');
CREATE TABLE p_ctrl AS SELECT * FROM p;
UPDATE p_ctrl SET postcode = E'1234\tAB' WHERE parcel_id = 'A';
SELECT throws_ok($$SELECT count(*) FROM ppc_faces('e', 'p_ctrl')$$, '22023', NULL, 'a postcode with a control character');
CREATE TABLE p_long AS SELECT * FROM p;
UPDATE p_long SET postcode = repeat('X', 33) WHERE parcel_id = 'A';
SELECT throws_ok($$SELECT count(*) FROM ppc_skeletonize('e', 'p_long')$$, '22023', NULL, 'a 33-byte postcode');
CREATE TABLE p_arr(parcel_id text, geom geometry, culture_code text, postcode text[]);
INSERT INTO p_arr SELECT parcel_id, geom, culture_code, ARRAY[postcode] FROM p;
UPDATE p_arr SET postcode = ARRAY['1234AB', 'x,y'] WHERE parcel_id = 'A';
SELECT throws_ok($$SELECT count(*) FROM ppc_build_map('e', 'p_arr', 'more')$$, '22023', NULL,
                 'a text[] element with a comma');
SELECT is((SELECT count(*) FROM ppc.map WHERE name = 'more'), 0::bigint, 'no map is left by the refused builds');
SELECT is((SELECT count(*) FROM pg_class WHERE relname LIKE 'more\_ppc%'), 0::bigint, 'and no table of one');
SELECT is((SELECT count(*) FROM ppc_faces('e', 'p')), 3::bigint, 'the backend goes on');
-- blanks around a postcode are trimmed; an empty array element is no postcode
UPDATE p_arr SET postcode = ARRAY['1234AB', '  '] WHERE parcel_id = 'A';
SELECT is((SELECT postcodes FROM ppc_faces('e', 'p_arr') WHERE parcel_id = 'A'), ARRAY['1234AB'],
          'blank array elements are dropped');
SELECT is((SELECT postcodes FROM ppc_faces('e', 'p') WHERE parcel_id = 'B'), ARRAY['1234AC'], 'blanks are trimmed');

-- the lone road square: no postcode can reach it (unreachable => 'null';
-- by default it would take the nearest postcode, test/pgtap/13_territory.sql)
SELECT lives_ok($$SELECT count(*) FROM ppc_build_map('e', 'p', 'more', unreachable => 'null')$$,
                'a map with an isolated road face');
SELECT is((SELECT count(*) FILTER (WHERE postcodes IS NOT NULL) || ' of ' || sign(count(*))
           FROM ppc.map_face WHERE map = 'more' AND parcel_id = 'R'), '0 of 1',
          'no part of the isolated road face gets a postcode');
SELECT is((SELECT count(*) FROM ppc.map_anomaly WHERE map = 'more' AND kind = 'face_unassigned'),
          (SELECT count(*) FROM ppc.map_face WHERE map = 'more' AND parcel_id = 'R'),
          'each part is reported as face_unassigned');
SELECT is((SELECT DISTINCT detail FROM ppc.map_anomaly WHERE map = 'more' AND kind = 'face_unassigned'),
          'no face with a postcode can be reached from this face; it keeps no postcode',
          'with the reason in words');
SELECT is(ppc_postcode('SRID=28992;POINT(105 5)'::geometry, 'more'), NULL, 'locating in it gives NULL');

-- a million parcel rows of one postcode in one face (a missing boundary)
CREATE TABLE e_big(geom geometry);
INSERT INTO e_big VALUES ('SRID=28992;LINESTRING(0 0,1000 0,1000 1000,0 1000,0 0)');
CREATE TABLE p_big AS
  SELECT 'p' || lpad(i::text, 7, '0') AS parcel_id,
         ST_SetSRID(ST_MakePoint(0.5 + i % 999, 0.5 + (i / 999) % 999), 28992) AS geom,
         '11'::text AS culture_code, '1234AB'::text AS postcode
  FROM generate_series(1, 1000000) i;
SELECT results_eq($$SELECT postcode, n_faces, n_addressed FROM ppc_build_map('e_big', 'p_big', 'more_million')$$,
                  $$VALUES ('1234AB'::text, 1, 1)$$, 'a million parcels in one face: one region');
SELECT is((SELECT count(*) FROM ppc.map_anomaly WHERE map = 'more_million' AND kind = 'several_parcels_in_face'),
          999999::bigint, 'every parcel beyond the first is reported');

SELECT * FROM finish();
ROLLBACK;
