-- M1: bad input gives a clear ERROR with a HINT, and the backend survives.
SET ppc.report_timings = off;
SET client_min_messages = warning;
CREATE SCHEMA t_err;
SET search_path = t_err, public;
\set VERBOSITY default

CREATE TABLE e(geom geometry);
INSERT INTO e VALUES ('SRID=28992;LINESTRING(0 0,10 0,10 10,0 10,0 0)');
CREATE TABLE p(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p VALUES ('A', 'SRID=28992;POINT(5 5)', '11', '1234AB');
SELECT count(*) AS ok FROM ppc_faces('e', 'p');

-- NULL arguments
SELECT * FROM ppc_faces(NULL, 'p');
SELECT * FROM ppc_faces('e', NULL);
SELECT * FROM ppc_faces('e', 'p', edge_geom_column => NULL);
SELECT * FROM ppc_faces('e', 'p', snap => NULL);
-- bad numbers
SELECT * FROM ppc_faces('e', 'p', snap => 0);
SELECT * FROM ppc_faces('e', 'p', snap => 'NaN');
SELECT * FROM ppc_faces('e', 'p', arc_tolerance => -1);
-- tables and columns
SELECT * FROM ppc_faces('no_such_table', 'p');
SELECT * FROM ppc_faces('e', 'p', edge_geom_column => 'the_geom');
SELECT * FROM ppc_faces('e', 'p', parcel_id_column => 'id');
CREATE TABLE e_text(geom text);
INSERT INTO e_text VALUES ('LINESTRING(0 0,1 1)');
SELECT * FROM ppc_faces('e_text', 'p');
CREATE TABLE p_badpc(parcel_id text, geom geometry, culture_code text, postcode integer);
INSERT INTO p_badpc VALUES ('A', 'SRID=28992;POINT(5 5)', '11', 1234);
SELECT * FROM ppc_faces('e', 'p_badpc');
CREATE SEQUENCE s;
SELECT * FROM ppc_faces('s', 'p');
-- empty tables
CREATE TABLE e_empty(geom geometry);
SELECT * FROM ppc_faces('e_empty', 'p');
CREATE TABLE p_empty(parcel_id text, geom geometry, culture_code text, postcode text);
SELECT * FROM ppc_faces('e', 'p_empty');
-- NULL, empty, wrong-type geometries
CREATE TABLE e_null(geom geometry);
INSERT INTO e_null VALUES ('SRID=28992;LINESTRING(0 0,1 1)'), (NULL);
SELECT * FROM ppc_faces('e_null', 'p');
-- a view has no ctid: the row is named by its number in the scan
CREATE VIEW e_null_view AS SELECT geom FROM e_null;
SELECT * FROM ppc_faces('e_null_view', 'p');
CREATE TABLE e_emptygeom(geom geometry);
INSERT INTO e_emptygeom VALUES ('SRID=28992;LINESTRING EMPTY');
SELECT * FROM ppc_faces('e_emptygeom', 'p');
CREATE TABLE e_poly(geom geometry);
INSERT INTO e_poly VALUES ('SRID=28992;POLYGON((0 0,10 0,10 10,0 0))');
SELECT * FROM ppc_faces('e_poly', 'p');
CREATE TABLE e_point(geom geometry);
INSERT INTO e_point VALUES ('SRID=28992;POINT(0 0)');
SELECT * FROM ppc_faces('e_point', 'p');
-- SRIDs: missing, mixed, geographic
CREATE TABLE e_nosrid(geom geometry);
INSERT INTO e_nosrid VALUES ('LINESTRING(0 0,10 0,10 10,0 10,0 0)');
SELECT * FROM ppc_faces('e_nosrid', 'p');
CREATE TABLE e_mixed(geom geometry);
INSERT INTO e_mixed VALUES ('SRID=28992;LINESTRING(0 0,10 0,10 10,0 10,0 0)'), ('SRID=3857;LINESTRING(0 0,5 5)');
SELECT * FROM ppc_faces('e_mixed', 'p');
CREATE TABLE e_4326(geom geometry);
INSERT INTO e_4326 VALUES ('SRID=4326;LINESTRING(4 52,4.1 52,4.1 52.1,4 52.1,4 52)');
CREATE TABLE p_4326(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_4326 VALUES ('A', 'SRID=4326;POINT(4.05 52.05)', '11', NULL);
SELECT * FROM ppc_faces('e_4326', 'p_4326');
CREATE TABLE p_srid(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_srid VALUES ('A', 'SRID=3857;POINT(5 5)', '11', NULL);
SELECT * FROM ppc_faces('e', 'p_srid');
-- NaN and huge coordinates
CREATE TABLE e_nan(geom geometry);
INSERT INTO e_nan VALUES (ST_SetSRID(ST_MakeLine(ST_MakePoint(0, 0), ST_MakePoint('NaN', 1)), 28992));
SELECT * FROM ppc_faces('e_nan', 'p');
CREATE TABLE e_huge(geom geometry);
INSERT INTO e_huge VALUES ('SRID=28992;LINESTRING(0 0,1e300 1)');
SELECT * FROM ppc_faces('e_huge', 'p');
-- parcels: NULL id, NULL location, polygon location, duplicate id
CREATE TABLE p_nullid(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_nullid VALUES (NULL, 'SRID=28992;POINT(5 5)', '11', NULL);
SELECT * FROM ppc_faces('e', 'p_nullid');
CREATE TABLE p_nullloc(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_nullloc VALUES ('A', NULL, '11', NULL);
SELECT * FROM ppc_faces('e', 'p_nullloc');
CREATE TABLE p_polyloc(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_polyloc VALUES ('A', 'SRID=28992;POLYGON((1 1,2 1,2 2,1 1))', '11', NULL);
SELECT * FROM ppc_faces('e', 'p_polyloc');
CREATE TABLE p_dup(parcel_id text, geom geometry, culture_code text, postcode text);
INSERT INTO p_dup VALUES ('A', 'SRID=28992;POINT(5 5)', '11', NULL), ('A', 'SRID=28992;POINT(6 6)', '11', NULL);
SELECT * FROM ppc_faces('e', 'p_dup');
-- a table we may not read
CREATE ROLE regress_ppc_nobody;
GRANT USAGE ON SCHEMA t_err TO regress_ppc_nobody;
SET ROLE regress_ppc_nobody;
SELECT * FROM ppc_faces('t_err.e', 't_err.p');
RESET ROLE;
DROP OWNED BY regress_ppc_nobody;
DROP ROLE regress_ppc_nobody;

-- ppc_edges_from_polygons: the NOTICE counts the gaps and overlaps on
-- ppc's noding; a bow-tie is repaired first (and counted)
CREATE TABLE polys(geom geometry);
INSERT INTO polys VALUES (ST_MakeEnvelope(0, 0, 10, 10, 28992)), (ST_MakeEnvelope(10, 0, 20, 9, 28992)),
  (ST_MakeEnvelope(0, 10, 20, 20, 28992)), (ST_MakeEnvelope(12, -1, 14, 1, 28992)),
  ('SRID=28992;POLYGON((30 0, 40 10, 40 0, 30 10, 30 0))');
SET client_min_messages = notice;
SELECT count(*) AS edges FROM ppc_edges_from_polygons('polys');
SELECT count(*) AS edges FROM ppc_edges_from_polygons('polys', snap => 0);
SET client_min_messages = warning;
SELECT * FROM ppc_edges_from_polygons('polys', snap => -1);
SELECT * FROM ppc_edges_from_polygons('polys', 'nogeom');

-- the backend is still alive and answers
SELECT count(*) AS still_ok FROM ppc_faces('e', 'p');

RESET search_path;
DROP SCHEMA t_err CASCADE;
