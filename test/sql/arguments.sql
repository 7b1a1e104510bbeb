-- Every argument of every public function at its extremes: NULL, empty,
-- zero, negative, tiny, huge, not a number, of the wrong kind. Each call's
-- outcome is listed (ok, or the SQLSTATE and the message), so that this
-- file's expected output is the documented matrix. Afterwards: no call
-- ended in an internal error, and every error but PostgreSQL's own
-- argument checks (a table that does not exist, a literal that is not of
-- the type) is one of ppc's, with a message starting 'ppc:'.
SET ppc.report_timings = off;
SET client_min_messages = warning;
CREATE SCHEMA t_args;
SET search_path = t_args, public;

-- a tiny town: two blocks along a street, as in map.sql
CREATE TABLE edges(geom geometry);
INSERT INTO edges VALUES
  ('SRID=28992;LINESTRING(0 0,60 0,60 20,60 30,60 50,0 50,0 30,0 20,0 0)'),
  ('SRID=28992;LINESTRING(0 20,30 20,60 20)'), ('SRID=28992;LINESTRING(0 30,30 30,60 30)'),
  ('SRID=28992;LINESTRING(30 0,30 20)'), ('SRID=28992;LINESTRING(30 30,30 50)');
CREATE TABLE parcels(parcel_id text, geom geometry, culture_code text, postcode text[]);
INSERT INTO parcels VALUES
  ('s1', 'SRID=28992;POINT(15 10)', '11', '{1000AA}'), ('s2', 'SRID=28992;POINT(45 10)', '11', '{1000AB}'),
  ('n1', 'SRID=28992;POINT(15 40)', '11', '{1000AC}'), ('n2', 'SRID=28992;POINT(45 40)', '11', NULL),
  ('street', 'SRID=28992;POINT(5 25)', '41', NULL);
CREATE TABLE polygons(geom geometry);
INSERT INTO polygons VALUES ('SRID=28992;POLYGON((0 0,30 0,30 20,0 20,0 0))'), ('SRID=28992;POLYGON((30 0,60 0,60 20,30 20,30 0))');
CREATE TABLE buildings(id integer, geom geometry);
INSERT INTO buildings VALUES (1, 'SRID=28992;POLYGON((10 5,20 5,20 15,10 15,10 5))');
CREATE TABLE wrong(geom text, parcel_id integer, culture_code integer, postcode integer);
INSERT INTO wrong VALUES ('LINESTRING(0 0,1 1)', 1, 11, 1000);
SELECT count(*) AS regions FROM ppc_build_map('edges', 'parcels', 'args');

-- The functions, their arguments (name, kind) and a good value of each.
CREATE TABLE fn(f text, pos integer, arg text, kind text, good text);
INSERT INTO fn VALUES
  ('ppc_faces', 1, 'edges', 'edges', '''edges'''), ('ppc_faces', 2, 'parcels', 'parcels', '''parcels'''),
  ('ppc_faces', 3, 'edge_geom_column', 'column', '''geom'''), ('ppc_faces', 4, 'parcel_id_column', 'column', '''parcel_id'''),
  ('ppc_faces', 5, 'location_column', 'column', '''geom'''), ('ppc_faces', 6, 'culture_column', 'column', '''culture_code'''),
  ('ppc_faces', 7, 'postcode_column', 'column', '''postcode'''), ('ppc_faces', 8, 'snap', 'metres', '0.001'),
  ('ppc_faces', 9, 'arc_tolerance', 'metres', '0.01'), ('ppc_faces', 10, 'infrastructure_codes', 'codes', 'NULL');
INSERT INTO fn SELECT 'ppc_load_anomalies', pos, arg, kind, good FROM fn WHERE f = 'ppc_faces';
INSERT INTO fn SELECT 'ppc_skeletonize', pos, arg, kind, good FROM fn WHERE f = 'ppc_faces';
INSERT INTO fn VALUES
  ('ppc_skeletonize', 11, 'steiner_spacing', 'metres', '25'), ('ppc_skeletonize', 12, 'false2_max_area', 'metres', '0'),
  ('ppc_skeletonize', 13, 'junctions', 'word', '''jones'''), ('ppc_skeletonize', 14, 'branches', 'word', '''closest'''),
  ('ppc_skeletonize', 15, 'branches_at_postcode_boundaries_only', 'flag', 'false'),
  ('ppc_skeletonize', 16, 'with_triangles', 'flag', 'false');
INSERT INTO fn SELECT 'ppc_build_map', CASE WHEN pos <= 2 THEN pos ELSE pos + 1 END, arg, kind, good
FROM fn WHERE f = 'ppc_skeletonize' AND arg <> 'with_triangles';
INSERT INTO fn SELECT 'ppc_assign', pos, arg, kind, good FROM fn WHERE f = 'ppc_skeletonize' AND arg <> 'with_triangles';
INSERT INTO fn VALUES
  ('ppc_assign', 16, 'skeletonize', 'flag', 'true'), ('ppc_assign', 17, 'two_phase', 'flag', 'false'),
  ('ppc_assign', 18, 'split_multi', 'flag', 'false');
INSERT INTO fn VALUES
  ('ppc_build_map', 3, 'map_name', 'new_map', '''args'''), ('ppc_build_map', 17, 'skeletonize', 'flag', 'true'),
  ('ppc_build_map', 18, 'two_phase', 'flag', 'false'), ('ppc_build_map', 19, 'split_multi', 'flag', 'false'),
  ('ppc_drop_map', 1, 'map_name', 'map', '''no_map_of_this_name'''), ('ppc_drop_map', 2, 'if_exists', 'flag', 'true'),
  ('ppc_locate', 1, 'point', 'point', '''SRID=28992;POINT(15 10)''::geometry'), ('ppc_locate', 2, 'map_name', 'map', '''args'''),
  ('ppc_postcode', 1, 'point', 'point', '''SRID=28992;POINT(15 10)''::geometry'), ('ppc_postcode', 2, 'map_name', 'map', '''args'''),
  ('ppc_locate_many', 1, 'points', 'points', 'ARRAY[''SRID=28992;POINT(15 10)''::geometry]'),
  ('ppc_locate_many', 2, 'map_name', 'map', '''args'''),
  ('ppc_geocode', 1, 'postcode', 'postcode', '''1000AA'''), ('ppc_geocode', 2, 'map_name', 'map', '''args'''),
  ('ppc_coarse_regions', 1, 'map_name', 'map', '''args'''), ('ppc_coarse_regions', 2, 'positions', 'count', '4'),
  ('ppc_coarse_regions', 3, 'tolerance', 'metres', '5'),
  ('ppc_edges_from_polygons', 1, 'polygons', 'polygons', '''polygons'''),
  ('ppc_edges_from_polygons', 2, 'geom_column', 'column', '''geom'''),
  ('ppc_edges_from_polygons', 3, 'snap', 'metres', '0.001'), ('ppc_edges_from_polygons', 4, 'report', 'flag', 'false'),
  ('ppc_polygon_anomalies', 1, 'polygons', 'polygons', '''polygons'''),
  ('ppc_polygon_anomalies', 2, 'geom_column', 'column', '''geom'''), ('ppc_polygon_anomalies', 3, 'snap', 'metres', '0.001'),
  ('ppc_validate', 1, 'map_name', 'map', '''args'''), ('ppc_validate', 2, 'min_area', 'metres', '0.000001'),
  ('ppc_validate_findings', 1, 'map_name', 'map', '''args'''), ('ppc_validate_findings', 2, 'min_area', 'metres', '0.000001'),
  ('ppc_buildings_cut', 1, 'map_name', 'map', '''args'''), ('ppc_buildings_cut', 2, 'buildings', 'polygons', '''buildings'''),
  ('ppc_buildings_cut', 3, 'tolerance', 'metres', '0.05'), ('ppc_buildings_cut', 4, 'geom_column', 'column', '''geom'''),
  ('ppc_buildings_cut', 5, 'id_column', 'column', '''id'''),
  ('ppc_voronoi_map', 1, 'parcels', 'parcels', '''parcels'''), ('ppc_voronoi_map', 2, 'clip', 'clip', 'NULL::geometry'),
  ('ppc_voronoi_map', 3, 'map_name', 'new_map', '''args_voronoi'''),
  ('ppc_voronoi_map', 4, 'parcel_id_column', 'column', '''parcel_id'''),
  ('ppc_voronoi_map', 5, 'location_column', 'column', '''geom'''),
  ('ppc_voronoi_map', 6, 'postcode_column', 'column', '''postcode'''), ('ppc_voronoi_map', 7, 'snap', 'metres', '0.001');
INSERT INTO fn SELECT 'ppc_buildings_cut_list', pos, arg, kind, good FROM fn WHERE f = 'ppc_buildings_cut';
-- the territory options (issue 16), behind the others
INSERT INTO fn SELECT t.f, t.p0 + a.o, a.arg, a.kind, a.good
FROM (VALUES ('ppc_faces', 10), ('ppc_load_anomalies', 10), ('ppc_skeletonize', 16), ('ppc_assign', 18),
             ('ppc_build_map', 19)) t(f, p0)
CROSS JOIN (VALUES (1, 'extent', 'extent', 'NULL::geometry'), (2, 'gap_area', 'metres', '1000'),
                   (3, 'stray_points', 'word', '''ignore''')) a(o, arg, kind, good);
-- ppc_culture_check: the input arguments of ppc_faces, then its own
INSERT INTO fn SELECT 'ppc_culture_check', pos, arg, kind, good FROM fn WHERE f = 'ppc_faces';
INSERT INTO fn VALUES
  ('ppc_culture_check', 14, 'max_width', 'metres', '25'), ('ppc_culture_check', 15, 'min_elongation', 'metres', '8'),
  ('ppc_culture_check', 16, 'min_area', 'metres', '500'), ('ppc_culture_check', 17, 'all_faces', 'flag', 'false');
INSERT INTO fn VALUES
  ('ppc_assign', 22, 'unreachable', 'word', '''nearest'''), ('ppc_build_map', 23, 'unreachable', 'word', '''nearest'''),
  ('ppc_build_map', 24, 'connect_parts', 'flag', 'false'), ('ppc_build_map', 25, 'buildings', 'polygons', '''buildings'''),
  ('ppc_build_map', 26, 'building_tolerance', 'metres', '0.05'), ('ppc_build_map', 27, 'infrastructure', 'word', '''codes'''),
  ('ppc_validate', 3, 'extent', 'extent', 'NULL::geometry'), ('ppc_validate_findings', 3, 'extent', 'extent', 'NULL::geometry');

-- The extreme values of each kind of argument.
CREATE TABLE extreme(kind text, v text);
INSERT INTO extreme VALUES
  ('edges', '''no_such_table'''), ('edges', '''wrong'''), ('edges', '''parcels'''), ('edges', '''pg_class'''),
  ('parcels', '''no_such_table'''), ('parcels', '''wrong'''), ('parcels', '''edges'''),
  ('polygons', '''no_such_table'''), ('polygons', '''wrong'''), ('polygons', '''parcels'''),
  ('column', ''''''), ('column', '''no_such_column'''), ('column', '''culture_code'''), ('column', quote_literal(repeat('c', 70))),
  ('metres', '0'), ('metres', '-1'), ('metres', '1e-300'), ('metres', '1e300'), ('metres', '''NaN'''),
  ('metres', '''Infinity'''), ('metres', '''-Infinity'''),
  ('count', '0'), ('count', '-1'), ('count', '2147483647'),
  ('codes', '''{}'''), ('codes', 'ARRAY[NULL::text]'), ('codes', 'ARRAY[repeat(''4'', 10000)]'),
  ('word', ''''''), ('word', '''JONES'''), ('word', 'repeat(''x'', 10000)'),
  ('new_map', ''''''), ('new_map', 'repeat(''m'', 257)'), ('new_map', '''args''''; --'''),
  ('new_map', '''"args''''; --"'''), ('new_map', '''no_such_schema.args'''),
  ('map', ''''''), ('map', '''no_such_map'''), ('map', 'repeat(''m'', 10000)'), ('map', '''no_such_schema.args'''),
  ('point', '''POINT EMPTY''::geometry'), ('point', '''POINT(15 10)''::geometry'),
  ('point', '''SRID=4326;POINT(1e300 1e300)''::geometry'), ('point', '''SRID=990001;POINT(15 10)''::geometry'),
  ('point', '''SRID=28992;LINESTRING(0 0,1 1)''::geometry'), ('point', '''SRID=28992;POINT(1e308 -1e308)''::geometry'),
  ('points', '''{}''::geometry[]'), ('points', 'ARRAY[NULL::geometry]'),
  ('points', 'ARRAY[''SRID=28992;POLYGON((0 0,1 0,1 1,0 0))''::geometry]'),
  ('points', 'ARRAY[''SRID=28992;POINT(1e300 -1e300)''::geometry, ST_SetSRID(ST_MakePoint(''NaN'', 0), 28992)]'),
  ('postcode', ''''''), ('postcode', 'repeat(''9'', 10000)'),
  ('clip', '''SRID=28992;POINT(1 1)''::geometry'), ('clip', '''SRID=28992;POLYGON EMPTY''::geometry'),
  ('clip', '''SRID=990001;POLYGON((0 0,1 0,1 1,0 0))''::geometry'),
  ('clip', '''SRID=28992;POLYGON((0 0,1e300 0,1e300 1e300,0 0))''::geometry'),
  ('extent', '''SRID=28992;POINT(1 1)''::geometry'), ('extent', '''SRID=28992;POLYGON EMPTY''::geometry'),
  ('extent', '''SRID=990001;POLYGON((0 0,1 0,1 1,0 0))''::geometry'),
  ('extent', '''SRID=28992;POLYGON((0 0,60 50,60 0,0 50,0 0))''::geometry'),
  ('extent', '''SRID=28992;POLYGON((0 0,1e300 0,1e300 1e300,0 0))''::geometry'),
  ('extent', '''SRID=28992;POLYGON((10 10,20 10,20 20,10 10))''::geometry');

-- One call: 'ok (n rows)', or the SQLSTATE and the message.
CREATE FUNCTION try(q text) RETURNS text LANGUAGE plpgsql AS $$
DECLARE n bigint;
BEGIN
  EXECUTE 'SELECT count(*) FROM (' || q || ') x' INTO n;
  RETURN 'ok';
EXCEPTION WHEN OTHERS THEN
  RETURN SQLSTATE || ': ' || SQLERRM;
END $$;

-- Every function once with its good values, then every argument at each
-- extreme of its kind and NULL, the others good. (A value is written as a
-- named argument: `name => value`.)
CREATE TABLE outcome AS
WITH calls AS (
  SELECT f.f, f.pos, f.arg, v.v,
         format('SELECT * FROM %s(%s)', f.f,
                (SELECT string_agg(format('%s => %s', g.arg, CASE WHEN g.pos = f.pos THEN v.v ELSE g.good END), ', ' ORDER BY g.pos)
                 FROM fn g WHERE g.f = f.f)) AS q
  FROM fn f CROSS JOIN LATERAL (SELECT e.v FROM extreme e WHERE e.kind = f.kind UNION ALL SELECT 'NULL') v
  UNION ALL
  SELECT f, 0, '(all good)', '',
         format('SELECT * FROM %s(%s)', f, string_agg(format('%s => %s', arg, good), ', ' ORDER BY pos))
  FROM fn GROUP BY f)
SELECT f, pos, arg, v, try(q) AS outcome FROM calls;

SELECT f AS function, arg AS argument, left(v, 40) AS value, left(outcome, 150) AS outcome
FROM outcome ORDER BY f, pos, v COLLATE "C";

-- no internal errors, and ppc's own messages for everything that is not
-- PostgreSQL's check of the arguments themselves
SELECT count(*) AS internal_errors FROM outcome WHERE outcome LIKE 'XX%';
SELECT f, arg, v, outcome FROM outcome
WHERE outcome <> 'ok' AND outcome NOT LIKE '%: ppc: %'
  AND left(outcome, 5) NOT IN ('42P01', '22P02')
ORDER BY 1, 2, 3;
SELECT count(*) AS calls, count(*) FILTER (WHERE outcome = 'ok') AS ok,
       count(*) FILTER (WHERE outcome LIKE '%: ppc: %') AS ppc_errors FROM outcome;

RESET search_path;
DROP SCHEMA t_args CASCADE;
