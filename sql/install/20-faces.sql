-- M1 (paper section 2.1): the faces of the cadastral arrangement with their
-- parcel attributes, and what loading found wrong with the input
-- (src/pg/faces.c).

CREATE FUNCTION ppc_faces(
  edges regclass, parcels regclass,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore')
RETURNS TABLE(face_id integer, parcel_id text, culture_code text, postcodes text[],
              is_infrastructure boolean, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_faces' LANGUAGE C VOLATILE PARALLEL UNSAFE;
COMMENT ON FUNCTION ppc_faces(regclass, regclass, name, name, name, name, name, float8, float8, text[],
                                   geometry, float8, text) IS
'M1: the faces of the arrangement of all edges, one row per bounded face, with the attributes of the parcel whose location point lies in it';

CREATE FUNCTION ppc_load_anomalies(
  edges regclass, parcels regclass,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore')
RETURNS TABLE(kind text, parcel_id text, face_id integer, detail text, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_load_anomalies' LANGUAGE C VOLATILE PARALLEL UNSAFE;
COMMENT ON FUNCTION ppc_load_anomalies(regclass, regclass, name, name, name, name, name, float8, float8, text[],
                                   geometry, float8, text) IS
'M1: what loading found: crossings noded, dangling edges removed, parcels outside every face or on a boundary, several parcels in one face, faces without parcel';
