-- M2 (paper sections 2.2 and 4): skeletons of the infrastructure faces and
-- the parts they are split into (src/pg/skeleton.c).

CREATE FUNCTION ppc_skeletonize(
  edges regclass, parcels regclass,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  with_triangles boolean DEFAULT false,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore')
RETURNS TABLE(kind text, face_id integer, source_face_id integer, parcel_id text, triangle_type integer,
              geom geometry)
AS 'MODULE_PATHNAME', 'ppc_skeletonize' LANGUAGE C VOLATILE PARALLEL UNSAFE;
COMMENT ON FUNCTION ppc_skeletonize(regclass, regclass, name, name, name, name, name, float8, float8, text[],
                                    float8, float8, text, text, boolean, boolean, geometry, float8, text) IS
'M2: skeleton segments (kind skeleton), branches to topological nodes (kind branch), optionally the triangles (kind triangle) of every infrastructure face, and the parts (kind part) it is split into';

-- M1-M3 (paper section 2.3, src/pg/assign.c): the faces after the split
-- and the assignment, with the postcodes and the round (iteration) each got
-- them in: the faces ppc_build_map stores in ppc.map_face, without storing
-- anything.
CREATE FUNCTION ppc_assign(
  edges regclass, parcels regclass,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true, two_phase boolean DEFAULT false, split_multi boolean DEFAULT false,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore', unreachable text DEFAULT 'nearest')
RETURNS TABLE(face_id integer, source_face_id integer, parcel_id text, origin text, postcodes text[],
              iteration integer, q float8, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_assign' LANGUAGE C VOLATILE PARALLEL UNSAFE;
COMMENT ON FUNCTION ppc_assign(regclass, regclass, name, name, name, name, name, float8, float8, text[],
                               float8, float8, text, text, boolean, boolean, boolean, boolean,
                               geometry, float8, text, text) IS
'M1-M3: the faces after the skeleton split and the assignment of postcodes, with the round each face got its postcode in and its q; the faces ppc_build_map stores';
