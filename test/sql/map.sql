-- M3/M4: ppc_build_map, the stored map, ppc_locate, ppc_postcode,
-- ppc_locate_many, ppc_geocode, ppc_coarse_regions, ppc_drop_map.
SET ppc.report_timings = off;
SET client_min_messages = notice;
CREATE SCHEMA t_map;
SET search_path = t_map, public;

-- Three blocks along a street: a 1000AA row, a 1000AB row across the
-- street, a garden without postcode behind 1000AA, and an island field.
CREATE TABLE edges(geom geometry);
INSERT INTO edges VALUES
  ('SRID=28992;LINESTRING(0 0,60 0,60 20,60 30,60 50,0 50,0 30,0 20,0 0)'),
  ('SRID=28992;LINESTRING(0 20,30 20,60 20)'), ('SRID=28992;LINESTRING(0 30,30 30,60 30)'),
  ('SRID=28992;LINESTRING(30 0,30 20)'), ('SRID=28992;LINESTRING(30 30,30 50)'),
  ('SRID=28992;LINESTRING(0 10,30 10)'),
  ('SRID=28992;LINESTRING(100 0,110 0,110 10,100 10,100 0)');
CREATE TABLE parcels(parcel_id text, geom geometry, culture_code text, postcode text[]);
INSERT INTO parcels VALUES
  ('s1', 'SRID=28992;POINT(15 15)', '11', '{1000AA}'), ('s2', 'SRID=28992;POINT(45 10)', '11', '{1000AA}'),
  ('garden', 'SRID=28992;POINT(15 5)', '57', NULL),
  ('n1', 'SRID=28992;POINT(15 40)', '11', '{1000AB}'), ('n2', 'SRID=28992;POINT(45 40)', '11', '{1000AB,1000AC}'),
  ('street', 'SRID=28992;POINT(5 25)', '41', NULL), ('island', 'SRID=28992;POINT(105 5)', '63', NULL);

SELECT region_id, postcode, n_faces, n_addressed, n_assigned, n_parts, round(q::numeric, 4) AS q,
       round(area::numeric, 1) AS area, ST_IsValid(geom), ST_GeometryType(geom)
FROM ppc_build_map('edges', 'parcels', 'demo');

SELECT name, srid, edges_table, round(q::numeric, 4) AS q, stats->>'faces' AS faces, stats->>'regions' AS regions
FROM ppc.map WHERE name = 'demo';
-- The map lives in the schema it was made in (the first of search_path),
-- as four tables of its own owned by the builder; ppc.maps lists it.
SELECT schema, qualified_name, owner = current_user AS owner_is_builder,
       regexp_replace(face_table::text, '_ppc[0-9]+_', '_ppc<id>_') AS face_table,
       regexp_replace(edge_table::text, '_ppc[0-9]+_', '_ppc<id>_') AS edge_table,
       regexp_replace(region_table::text, '_ppc[0-9]+_', '_ppc<id>_') AS region_table,
       regexp_replace(anomaly_table::text, '_ppc[0-9]+_', '_ppc<id>_') AS anomaly_table
FROM ppc.maps WHERE name = 'demo';
SELECT count(*) AS tables_owned_by_builder FROM ppc.maps m, pg_class c
WHERE m.name = 'demo' AND c.oid IN (m.face_table, m.edge_table, m.region_table, m.anomaly_table)
  AND c.relowner = current_user::regrole AND c.relnamespace = 't_map'::regnamespace;
SELECT face_id, parcel_id, source_face_id, origin, postcodes, iteration, round(q::numeric, 4) AS q, round(area::numeric, 1) AS area
FROM ppc.map_face WHERE map = 'demo' ORDER BY face_id;
SELECT kind, count(*) FROM ppc.map_edge WHERE map = 'demo' GROUP BY 1 ORDER BY 1;
-- Edges are node-to-node chains: together they are the faces' boundaries
-- (inner ones counted in two perimeters, the outline once), each runs from
-- its smaller end, and no two share a segment.
SELECT kind, sum(ST_NPoints(geom) - 1) AS segments, bool_and(ST_IsSimple(geom)) AS simple,
       bool_and(ST_IsClosed(geom) OR (ST_X(ST_StartPoint(geom)), ST_Y(ST_StartPoint(geom)))
                < (ST_X(ST_EndPoint(geom)), ST_Y(ST_EndPoint(geom)))) AS from_smaller_end
FROM ppc.map_edge WHERE map = 'demo' GROUP BY 1 ORDER BY 1;
SELECT abs((SELECT sum(ST_Length(geom)) FROM ppc.map_edge WHERE map = 'demo')
           - (SELECT (sum(ST_Perimeter(geom)) + ST_Perimeter(ST_Union(geom))) / 2 FROM ppc.map_face WHERE map = 'demo')) < 1e-6
       AS edges_are_the_face_boundaries,
       (SELECT count(*) FROM ppc.map_edge a JOIN ppc.map_edge b ON a.map = b.map AND a.edge_id < b.edge_id
          AND ST_Relate(a.geom, b.geom, '1********') WHERE a.map = 'demo') AS overlapping_edges;
SELECT kind, parcel_id, detail FROM ppc.map_anomaly WHERE map = 'demo' ORDER BY 1, 2;

-- Reverse geocoding.
SELECT (ppc_locate('SRID=28992;POINT(15 15)'::geometry, 'demo')).*;
SELECT (ppc_locate('SRID=28992;POINT(20 24)'::geometry, 'demo')).*;
SELECT ppc_postcode('SRID=28992;POINT(45 40)'::geometry, 'demo'), ppc_postcode('SRID=28992;POINT(500 0)'::geometry, 'demo');
SELECT * FROM ppc_locate_many(ARRAY['SRID=28992;POINT(15 5)'::geometry, 'SRID=28992;POINT(45 26)', 'SRID=28992;POINT(-5 0)'], 'demo');

-- Geocoding and coarser maps.
SELECT region_id, postcodes, n_parts, round(q::numeric, 4) AS q, ST_Contains(geom, point) AS point_inside
FROM ppc_geocode('1000AC', 'demo');
SELECT postcode, n_regions, round(ST_Area(geom)::numeric, 1) AS area FROM ppc_coarse_regions('demo', 5);

-- Rebuilding under the same name replaces the map (new tables; the old
-- ones are retired, to be dropped once no snapshot can read them);
-- dropping removes it (its tables retired too, then dropped by
-- ppc_vacuum_maps() in a later transaction).
CREATE TEMP TABLE old_tables AS
  SELECT unnest(ARRAY[face_table, edge_table, region_table, anomaly_table])::oid AS relid FROM ppc.map WHERE name = 'demo';
SELECT count(*) FROM ppc_build_map('edges', 'parcels', 'demo', skeletonize => false);
SELECT count(*) AS maps FROM ppc.map WHERE name = 'demo';
SELECT count(*) AS old_tables_in_use FROM ppc.map m, old_tables o
WHERE o.relid IN (m.face_table, m.edge_table, m.region_table, m.anomaly_table);
SELECT count(*) AS old_tables_retired FROM ppc.retired r JOIN old_tables o ON o.relid = r.relid::oid
WHERE r.map_name = 'demo';
CREATE TEMP TABLE map_tables AS
  SELECT unnest(ARRAY[face_table, edge_table, region_table, anomaly_table])::oid AS relid FROM ppc.map WHERE name = 'demo';
SELECT ppc_drop_map('demo'), ppc_drop_map('demo', if_exists => true);
SELECT ppc_drop_map('demo');
SELECT count(*) AS maps_left FROM ppc.map WHERE name = 'demo';
SELECT count(*) AS faces_left FROM ppc.map_face WHERE map = 'demo';
SELECT count(*) AS regions_left FROM ppc.map_region WHERE map = 'demo';
SELECT count(*) AS tables_retired FROM ppc.retired r JOIN map_tables t ON t.relid = r.relid::oid;
SELECT ppc_vacuum_maps() >= 4 AS vacuumed;
SELECT count(*) AS tables_left FROM pg_class c
WHERE c.oid IN (SELECT relid FROM old_tables UNION ALL SELECT relid FROM map_tables)
   OR (c.relnamespace = 't_map'::regnamespace AND c.relname LIKE 'demo\_ppc%');
SELECT count(*) AS retired_left FROM ppc.retired r
WHERE r.relid::oid IN (SELECT relid FROM old_tables UNION ALL SELECT relid FROM map_tables);

-- The rows of a build are read only by ppc_build_map itself (as the
-- extension's owner): without a build being stored there are none, even
-- for a superuser, who may call the internal row functions.
SELECT count(*) FROM _ppc_pending_faces();

RESET search_path;
DROP SCHEMA t_map CASCADE;
