-- ppc 0.1.0's install script, as released: generated once by sql/concat.cmake from sql/install/*.sql
-- at commit cafffc7 and kept here for test/reliability/upgrade.sh (a clone need not have that
-- history). Do not edit.
-- ppc install script: generated from sql/install/*.sql, do not edit.
\echo Use "CREATE EXTENSION ppc" to load this file. \quit

-- ==== 10-schema.sql ====
-- The ppc schema holds ppc's data: the culture code classification and
-- (from M3/M4 on) the stored maps. Functions live in the extension's schema.
CREATE SCHEMA IF NOT EXISTS ppc;
GRANT USAGE ON SCHEMA ppc TO PUBLIC;

-- Which culture codes (AKR "soort cultuur onbebouwd") are infrastructure:
-- kind 'road', 'rail' or 'water' faces are skeletonized (M2) and split
-- between their neighbours; 'other' (or a code not listed) is not.
-- Users may edit this table; pg_dump keeps their changes.
CREATE TABLE ppc.culture_code (
  code text PRIMARY KEY,
  kind text NOT NULL CHECK (kind IN ('road', 'rail', 'water', 'other')),
  description text
);
GRANT SELECT ON ppc.culture_code TO PUBLIC;
SELECT pg_catalog.pg_extension_config_dump('ppc.culture_code', '');

-- ==== 15-culture-seed.sql ====
-- Seed list for ppc.culture_code: AKR "soort cultuur onbebouwd" codes.
--
-- kind decides whether ppc treats a parcel as infrastructure ('road', 'rail',
-- 'water' are split at their skeleton and shared out over their neighbours;
-- 'other' is an ordinary parcel).  Codes and descriptions are the Kadaster
-- AKR domain values exactly as they occur in the AKR KOT exchange file
-- (Amsterdam sample, KOT_20150616, columns SoortCultuurOnbebouwdDomein /
-- OmschrijvingSoortCultuurOnbebouwdDomein).  Codes absent from this table are
-- treated as non-infrastructure.
--
-- Non-AKR datasets map their own classes onto these codes in their loaders:
--   Cambridge ML 'ROAD' -> 41, 'RR' -> 44
--   BGT wegdeel / ondersteunendwegdeel -> 41, spoor -> 44,
--       waterdeel / ondersteunendwaterdeel -> 89
INSERT INTO ppc.culture_code(code, kind, description) VALUES
    ('41', 'road',  'VERHARDE WEGEN'),
    ('44', 'rail',  'SPOORWEGEN'),
    ('85', 'water', 'BINNENVAARTHAVENS'),
    ('89', 'water', 'OVERIG WATER'),
    ('25', 'other', 'DELFSTOFWINNING'),
    ('34', 'other', 'WONEN MET LABORATORIA'),
    ('55', 'other', 'PARKEN EN PLANTSOENEN'),
    ('57', 'other', 'ERF EN TUIN'),
    ('63', 'other', 'GRASLAND'),
    ('92', 'other', 'BOUWTERREIN VOOR BEDRIJVIGHEID'),
    ('93', 'other', 'BOUWTERREIN VOOR OVERIGE BESTEMMINGEN'),
    ('99', 'other', 'DIVERSEN EN OVERIGE GRONDEN');

-- ==== 20-faces.sql ====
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

-- ==== 30-skeletonize.sql ====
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

-- ==== 40-map.sql ====
-- M3 + M4 (paper sections 2.3, 2.4) and the stored maps.
--
-- A map is stored under a name: ppc.map (one row: parameters, statistics,
-- Q), ppc.map_face (the faces after the skeleton split, with postcode,
-- origin and iteration), ppc.map_edge (the edges between them) and
-- ppc.map_region (one row per postcode region). Building a map under an
-- existing name replaces it in the same transaction: if the build fails,
-- the old map is still there.
--
-- Every role may read every map; no role but the extension's owner may
-- write, lock (beyond ACCESS SHARE) or truncate these tables. Maps are
-- written only by ppc's C functions (src/pg/owner.c), which decide what the
-- calling role may do and then write as the extension's owner. A map
-- belongs to the role that built it (ppc.map.owner, a role OID); only that
-- role, its members and superusers may replace or drop it. When the owner
-- role is dropped, its maps stay and can then be replaced or dropped only
-- by a superuser (no other role, not even a new one of the same name,
-- inherits them).

CREATE TABLE ppc.map (
  name text COLLATE "C" PRIMARY KEY CHECK (name <> '' AND octet_length(name) <= 256),
  owner oid NOT NULL,     -- the role that built the map (pg_authid.oid)
  srid integer NOT NULL,
  built_at timestamptz NOT NULL DEFAULT now(),
  edges_table text NOT NULL,
  parcels_table text NOT NULL,
  parameters jsonb NOT NULL,
  stats jsonb NOT NULL,
  q float8 NOT NULL,
  rows_changed bigint NOT NULL DEFAULT 0, -- ppc.map_region rows written by hand since the build
  extent geometry          -- the territory the map tiles (the extent argument on the build's snap grid), NULL: none given
);

CREATE TABLE ppc.map_face (
  map text COLLATE "C" NOT NULL,  -- ppc.map(name): see ppc.map_cascade below
  face_id integer NOT NULL,
  parcel_id text,
  source_face_id integer NOT NULL,
  origin text NOT NULL CHECK (origin IN ('addressed', 'unaddressed', 'infrastructure', 'no_parcel')),
  postcodes text[],
  iteration integer,
  q float8 NOT NULL,
  area float8 NOT NULL,
  region_id integer,      -- the region (ppc.map_region) the face lies in
  geom geometry NOT NULL,
  PRIMARY KEY (map, face_id)
);
CREATE INDEX map_face_geom_idx ON ppc.map_face USING gist (geom);

CREATE TABLE ppc.map_edge (
  map text COLLATE "C" NOT NULL,  -- ppc.map(name): see ppc.map_cascade below
  edge_id integer NOT NULL,
  left_face integer NOT NULL,
  right_face integer NOT NULL,
  kind text NOT NULL CHECK (kind IN ('boundary', 'skeleton', 'split')),
  geom geometry NOT NULL,
  PRIMARY KEY (map, edge_id)
);
CREATE INDEX map_edge_geom_idx ON ppc.map_edge USING gist (geom);

CREATE TABLE ppc.map_region (
  map text COLLATE "C" NOT NULL,  -- ppc.map(name): see ppc.map_cascade below
  region_id integer NOT NULL,
  postcode text,          -- the postcodes joined with ',' (NULL: faces no postcode could reach)
  postcodes text[],
  n_faces integer NOT NULL,
  n_addressed integer NOT NULL,
  n_assigned integer NOT NULL,
  n_parts integer NOT NULL,
  q float8 NOT NULL,
  area float8 NOT NULL,
  geom geometry NOT NULL,
  PRIMARY KEY (map, region_id)
);
CREATE INDEX map_region_geom_idx ON ppc.map_region USING gist (geom);
CREATE INDEX map_region_postcode_idx ON ppc.map_region (map, postcode);

CREATE TABLE ppc.map_anomaly (
  map text COLLATE "C" NOT NULL,  -- ppc.map(name): see ppc.map_cascade below
  kind text NOT NULL,
  parcel_id text,
  face_id integer,
  detail text,            -- what was found, in words (as ppc_load_anomalies)
  geom geometry
);
CREATE INDEX map_anomaly_map_idx ON ppc.map_anomaly (map, kind);

-- Map names compare bytewise (COLLATE "C"): every row's primary key starts
-- with the map name, and the locale's strcoll() per comparison cost 15 %
-- more per primary-key insert (0.75 against 0.64 s for 500,000 rows).
--
-- The rows of a map belong to its ppc.map row. Foreign keys would say so,
-- but they check every inserted row by a query of its own: 3 s of a
-- 100,000-parcel build (500,000 rows), and a statement-level check over a
-- transition table still cost 0.6 s (it copies every row once more). So:
--  * deleting or renaming a map (or truncating ppc.map) deletes or renames
--    its rows: triggers, one statement per map rather than one per row;
--  * rows name an existing map because their only writers, ppc_build_map
--    and _ppc_store_map, write the map row and its rows in one
--    transaction. (The tables' owner and superusers may write rows by
--    hand: those are not checked here, and every reader of stored rows
--    treats them as untrusted input.)
-- The cascades run as the tables' owner (SECURITY DEFINER), as a foreign
-- key's cascades do.
CREATE FUNCTION ppc.map_cascade() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp AS $$
DECLARE t text;
BEGIN
  FOREACH t IN ARRAY ARRAY['map_face', 'map_edge', 'map_region', 'map_anomaly'] LOOP
    IF TG_OP = 'TRUNCATE' THEN
      EXECUTE pg_catalog.format('TRUNCATE ppc.%I', t);
    ELSIF TG_OP = 'DELETE' THEN
      EXECUTE pg_catalog.format('DELETE FROM ppc.%I WHERE map OPERATOR(pg_catalog.=) $1', t) USING OLD.name;
    ELSIF NEW.name IS DISTINCT FROM OLD.name THEN
      EXECUTE pg_catalog.format('UPDATE ppc.%I SET map = $1 WHERE map OPERATOR(pg_catalog.=) $2', t) USING NEW.name, OLD.name;
    END IF;
  END LOOP;
  RETURN NULL;
END
$$;
REVOKE ALL ON FUNCTION ppc.map_cascade() FROM PUBLIC;

CREATE TRIGGER map_delete AFTER DELETE ON ppc.map FOR EACH ROW EXECUTE FUNCTION ppc.map_cascade();
CREATE TRIGGER map_rename AFTER UPDATE OF name ON ppc.map FOR EACH ROW EXECUTE FUNCTION ppc.map_cascade();
CREATE TRIGGER map_truncate AFTER TRUNCATE ON ppc.map FOR EACH STATEMENT EXECUTE FUNCTION ppc.map_cascade();

-- Everybody may read every map; nobody but the extension's owner may
-- write these tables (see the top of this file).
REVOKE ALL ON ppc.map, ppc.map_face, ppc.map_edge, ppc.map_region, ppc.map_anomaly FROM PUBLIC;
GRANT SELECT ON ppc.map, ppc.map_face, ppc.map_edge, ppc.map_region, ppc.map_anomaly TO PUBLIC;

-- A row of ppc.map_region written other than by ppc (by hand, by the
-- tables' owner) updates its map's row, so that the cached locators of
-- ppc_locate_many see the change (src/pg/locate.c).
CREATE FUNCTION _ppc_region_rows_changed() RETURNS trigger
AS 'MODULE_PATHNAME', 'ppc_region_rows_changed' LANGUAGE C;
REVOKE ALL ON FUNCTION _ppc_region_rows_changed() FROM PUBLIC;
CREATE TRIGGER map_region_rows_changed BEFORE INSERT OR UPDATE OR DELETE ON ppc.map_region
  FOR EACH ROW EXECUTE FUNCTION _ppc_region_rows_changed();
CREATE TRIGGER map_region_truncated AFTER TRUNCATE ON ppc.map_region
  FOR EACH STATEMENT EXECUTE FUNCTION _ppc_region_rows_changed();

-- The maps, with their owners' names (NULL: the owner role was dropped).
CREATE VIEW ppc.maps AS
  SELECT m.name, r.rolname AS owner, m.owner AS owner_oid, m.srid, m.built_at, m.edges_table, m.parcels_table,
         m.q, m.rows_changed, m.parameters, m.stats, m.extent
  FROM ppc.map m LEFT JOIN pg_catalog.pg_roles r ON r.oid OPERATOR(pg_catalog.=) m.owner;
GRANT SELECT ON ppc.maps TO PUBLIC;

-- The rows of the build being stored (src/pg/build_map.c): value-per-call
-- functions over the backend's pending build, called by ppc_build_map as
-- the extension's owner in INSERT ... SELECT (in a target list they stream
-- into INSERT without being materialized). Not executable by PUBLIC.
CREATE FUNCTION _ppc_pending_faces(
  OUT id integer, OUT parcel_id text, OUT source_face_id integer, OUT origin text, OUT postcodes text[],
  OUT iteration integer, OUT q float8, OUT area float8, OUT region integer, OUT wkb bytea)
RETURNS SETOF record
AS 'MODULE_PATHNAME', 'ppc_pending_faces' LANGUAGE C VOLATILE PARALLEL UNSAFE;
CREATE FUNCTION _ppc_pending_edges(OUT id integer, OUT left_face integer, OUT right_face integer, OUT kind text,
                                   OUT wkb bytea)
RETURNS SETOF record
AS 'MODULE_PATHNAME', 'ppc_pending_edges' LANGUAGE C VOLATILE PARALLEL UNSAFE;
CREATE FUNCTION _ppc_pending_regions(
  OUT id integer, OUT postcodes text[], OUT n_faces integer, OUT n_addressed integer, OUT n_assigned integer,
  OUT n_parts integer, OUT q float8, OUT area float8, OUT wkb bytea)
RETURNS SETOF record
AS 'MODULE_PATHNAME', 'ppc_pending_regions' LANGUAGE C VOLATILE PARALLEL UNSAFE;
CREATE FUNCTION _ppc_pending_anomalies(OUT kind text, OUT parcel_id text, OUT face_id integer, OUT detail text,
                                       OUT wkb bytea)
RETURNS SETOF record
AS 'MODULE_PATHNAME', 'ppc_pending_anomalies' LANGUAGE C VOLATILE PARALLEL UNSAFE;
REVOKE ALL ON FUNCTION _ppc_pending_faces(), _ppc_pending_edges(), _ppc_pending_regions(), _ppc_pending_anomalies()
  FROM PUBLIC;

-- Stores a map made in SQL (ppc_voronoi_map) from arrays of rows, owned by
-- the caller and replacing the caller's map of that name (src/pg/owner.c).
CREATE FUNCTION _ppc_store_map(
  map_name text, srid integer, edges_table text, parcels_table text, parameters jsonb, stats jsonb, q float8,
  faces ppc.map_face[], edges ppc.map_edge[], regions ppc.map_region[], anomalies ppc.map_anomaly[])
RETURNS void
AS 'MODULE_PATHNAME', 'ppc_store_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- The name a build stores its map under: non-empty, not too long, and not
-- a map of another role (the caller may replace only its own maps). The C
-- functions check this again under the name's lock; this is the early,
-- cheap check of ppc_voronoi_map.
CREATE FUNCTION _ppc_check_new_map_name(map_name text, example text) RETURNS void
LANGUAGE plpgsql STABLE AS $$
DECLARE o oid;
BEGIN
  IF map_name IS NULL OR map_name OPERATOR(pg_catalog.=) '' THEN
    RAISE EXCEPTION 'ppc: map_name must be a non-empty text'
      USING HINT = pg_catalog.format('Name the map, e.g. map_name => %L.', example), ERRCODE = 'invalid_parameter_value';
  END IF;
  IF pg_catalog.octet_length(map_name) OPERATOR(pg_catalog.>) 256 THEN
    RAISE EXCEPTION 'ppc: map_name is % bytes long, at most 256 are allowed', pg_catalog.octet_length(map_name)
      USING HINT = pg_catalog.format('Choose a shorter name, e.g. map_name => %L.', example), ERRCODE = 'name_too_long';
  END IF;
  SELECT m.owner INTO o FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) map_name;
  IF FOUND AND NOT (EXISTS (SELECT 1 FROM pg_catalog.pg_roles r WHERE r.oid OPERATOR(pg_catalog.=) o)
                    AND pg_catalog.pg_has_role(o, 'MEMBER')) THEN
    RAISE EXCEPTION 'ppc: map "%" belongs to another role', map_name
      USING HINT = 'Choose another map_name, or ask its owner to drop it.', ERRCODE = 'insufficient_privilege';
  END IF;
END
$$;

-- M1-M4 (src/pg/build_map.c): reads the tables with the caller's
-- privileges, builds, and replaces the caller's map of that name.
CREATE FUNCTION ppc_build_map(
  edges regclass, parcels regclass, map_name text DEFAULT 'default',
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true, two_phase boolean DEFAULT false, split_multi boolean DEFAULT false,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore', unreachable text DEFAULT 'nearest')
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_build_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;
COMMENT ON FUNCTION ppc_build_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                                  float8, float8, text, text, boolean, boolean, boolean, boolean, geometry, float8, text,
                                  text) IS
'M1-M4: builds the planar partition postal code map, stores it as map_name in the ppc schema and returns its regions';

-- Drops a stored map of the caller's (true: it existed). A map that does
-- not exist is an error, as for DROP TABLE; with if_exists, false.
CREATE FUNCTION ppc_drop_map(map_name text, if_exists boolean DEFAULT false) RETURNS boolean
AS 'MODULE_PATHNAME', 'ppc_drop_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- ---- reverse geocoding ----

CREATE TYPE ppc_location AS (
  postcode text, postcodes text[], parcel_id text, face_id integer, origin text, q float8, region_q float8);

-- The point's map SRID, transformed when it has another SRID; an error when
-- it has none or the map does not exist.
CREATE FUNCTION _ppc_map_point(point geometry, map_name text) RETURNS geometry
LANGUAGE plpgsql STABLE PARALLEL SAFE AS $$
DECLARE s integer;
BEGIN
  SELECT m.srid INTO s FROM ppc.map m WHERE m.name = map_name;
  IF s IS NULL THEN
    RAISE EXCEPTION 'ppc: there is no map "%"', map_name
      USING HINT = 'Build one with ppc_build_map(edges, parcels, map_name => ...); stored maps are in ppc.map.',
            ERRCODE = 'undefined_object';
  END IF;
  IF point IS NULL THEN RETURN NULL; END IF;
  IF GeometryType(point) OPERATOR(pg_catalog.<>) 'POINT' THEN
    RAISE EXCEPTION 'ppc: the point is a %, not a point', GeometryType(point)
      USING HINT = 'Pass a point, e.g. ST_PointOnSurface(geom).', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF ST_SRID(point) = s THEN RETURN point; END IF;
  IF ST_SRID(point) = 0 THEN
    RAISE EXCEPTION 'ppc: the point has no SRID, map "%" is in SRID %', map_name, s
      USING HINT = pg_catalog.format('Give the point its SRID, e.g. ST_SetSRID(point, %s).', s), ERRCODE = 'invalid_parameter_value';
  END IF;
  IF NOT EXISTS (SELECT 1 FROM spatial_ref_sys r WHERE r.srid OPERATOR(pg_catalog.=) ST_SRID(point)) THEN
    RAISE EXCEPTION 'ppc: the point is in SRID %, which is not in spatial_ref_sys', ST_SRID(point)
      USING HINT = pg_catalog.format('Pass the point in the map''s SRID %s or in one PostGIS knows.', s),
            ERRCODE = 'invalid_parameter_value';
  END IF;
  BEGIN
    RETURN ST_Transform(point, s);
  EXCEPTION WHEN internal_error THEN
    RAISE EXCEPTION 'ppc: the point % cannot be transformed from SRID % to the map''s SRID %',
                    ST_AsText(point), ST_SRID(point), s
      USING DETAIL = SQLERRM, HINT = 'Check the point''s coordinates and SRID.', ERRCODE = 'invalid_parameter_value';
  END;
END
$$;

-- The face (and so the postcode) at a point. A point on a boundary belongs
-- to the face with the lowest face_id among those it touches; a point
-- outside the map gives NULL. (PL/pgSQL: its plans stay cached for the
-- session, which makes single lookups cheap.)
CREATE FUNCTION ppc_locate(point geometry, map_name text DEFAULT 'default') RETURNS ppc_location
LANGUAGE plpgsql STABLE PARALLEL SAFE AS $$
DECLARE
  s integer;
  r ppc_location;
BEGIN
  SELECT m.srid INTO s FROM ppc.map m WHERE m.name = map_name;
  IF s IS NULL OR ST_SRID(point) <> s OR GeometryType(point) <> 'POINT' THEN point := _ppc_map_point(point, map_name); END IF;
  -- The fence (OFFSET 0) holds only the spatial test, so that the cached
  -- generic plan is the GiST search whatever the statistics: with the map
  -- test inside, before ANALYZE it ANDed in the primary key's entries of the
  -- whole map (1,600 against 7,200 lookups/s on a 10,000-parcel map); and
  -- without a fence the planner may walk the faces in face_id order for
  -- ORDER BY ... LIMIT 1.
  SELECT pg_catalog.array_to_string(f.postcodes, ','), f.postcodes, f.parcel_id, f.face_id, f.origin, f.q, g.q INTO r
  FROM (SELECT * FROM ppc.map_face c WHERE ST_Intersects(c.geom, point) OFFSET 0) f
  LEFT JOIN ppc.map_region g ON g.map = f.map AND g.region_id = f.region_id
  WHERE f.map = map_name
  ORDER BY f.face_id LIMIT 1;
  IF NOT FOUND THEN RETURN NULL; END IF;
  RETURN r;
END
$$;

-- The postcode(s) at a point, joined with ',' (NULL outside the map).
CREATE FUNCTION ppc_postcode(point geometry, map_name text DEFAULT 'default') RETURNS text
LANGUAGE plpgsql STABLE PARALLEL SAFE AS $$
DECLARE
  s integer;
  pc text;
BEGIN
  SELECT m.srid INTO s FROM ppc.map m WHERE m.name = map_name;
  IF s IS NULL OR ST_SRID(point) <> s OR GeometryType(point) <> 'POINT' THEN point := _ppc_map_point(point, map_name); END IF;
  SELECT g.postcode INTO pc
  FROM (SELECT c.map, c.postcode, c.region_id FROM ppc.map_region c WHERE ST_Intersects(c.geom, point) OFFSET 0) g
  WHERE g.map = map_name
  ORDER BY g.region_id LIMIT 1;
  RETURN pc;
END
$$;

-- Point lookups re-plan on every call with custom plans (the point changes
-- the estimates); the generic plan is right for all of them: 70 against
-- 8,700 lookups/s measured on a 100,000-parcel map.
ALTER FUNCTION ppc_locate(geometry, text) SET plan_cache_mode = force_generic_plan;
ALTER FUNCTION ppc_postcode(geometry, text) SET plan_cache_mode = force_generic_plan;

-- Batch reverse geocoding: one row per input point, in input order. The
-- points are answered in C by a grid over the map's region rings, built on
-- the first call for a map and kept in the backend until the map changes
-- (src/pg/locate.c); the same answers as a GiST search per point: a point
-- on a boundary gets the lowest region_id it touches, a point outside the
-- map (or NULL, or empty) NULL.
CREATE FUNCTION _ppc_locate_xy(map_name text, xs float8[], ys float8[])
RETURNS TABLE(ord integer, postcode text, region_id integer)
AS 'MODULE_PATHNAME', 'ppc_locate_xy' LANGUAGE C STABLE PARALLEL RESTRICTED;

CREATE FUNCTION ppc_locate_many(points geometry[], map_name text DEFAULT 'default')
RETURNS TABLE(ord integer, postcode text, region_id integer)
LANGUAGE plpgsql STABLE PARALLEL RESTRICTED AS $$
DECLARE
  s integer;
  bad bigint;
  xs float8[];
  ys float8[];
BEGIN
  SELECT m.srid INTO s FROM ppc.map m WHERE m.name = map_name;
  IF s IS NULL THEN
    PERFORM _ppc_map_point(NULL::geometry, map_name);  -- raises: no such map
  END IF;
  SELECT u.o INTO bad FROM pg_catalog.unnest(points) WITH ORDINALITY AS u(g, o)
  WHERE u.g IS NOT NULL AND ST_GeometryType(u.g) <> 'ST_Point' LIMIT 1;
  IF FOUND THEN
    RAISE EXCEPTION 'ppc: element % of points is a %, not a point', bad,
                    (SELECT ST_GeometryType(u.g) FROM pg_catalog.unnest(points) WITH ORDINALITY AS u(g, o) WHERE u.o = bad)
      USING HINT = 'Pass points, e.g. ST_PointOnSurface(geom).', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT pg_catalog.array_agg(ST_X(q.p) ORDER BY q.o), pg_catalog.array_agg(ST_Y(q.p) ORDER BY q.o) INTO xs, ys
  FROM (SELECT u.o, CASE WHEN ST_SRID(u.g) = s THEN u.g ELSE _ppc_map_point(u.g, map_name) END AS p
        FROM pg_catalog.unnest(points) WITH ORDINALITY AS u(g, o)) q;
  RETURN QUERY SELECT * FROM _ppc_locate_xy(map_name, coalesce(xs, '{}'), coalesce(ys, '{}'));
END
$$;

-- ---- geocoding ----

-- The region of a postcode and a point inside it (a region with several
-- postcodes is found by any of them).
CREATE FUNCTION ppc_geocode(postcode text, map_name text DEFAULT 'default')
RETURNS TABLE(region_id integer, postcodes text[], n_parts integer, q float8, point geometry, geom geometry)
LANGUAGE plpgsql STABLE PARALLEL SAFE AS $$
BEGIN
  PERFORM _ppc_map_point(NULL::geometry, map_name);  -- raises when there is no such map
  RETURN QUERY
    SELECT g.region_id, g.postcodes, g.n_parts, g.q, ST_PointOnSurface(g.geom), g.geom
    FROM ppc.map_region g
    WHERE g.map OPERATOR(pg_catalog.=) ppc_geocode.map_name AND ppc_geocode.postcode OPERATOR(pg_catalog.=) ANY (g.postcodes)
    ORDER BY g.region_id;
END
$$;

-- ---- coarser maps (paper section 5.2): 5- and 4-position postcodes ----

CREATE FUNCTION ppc_coarse_regions(map_name text DEFAULT 'default', positions integer DEFAULT 4)
RETURNS TABLE(postcode text, n_regions integer, geom geometry)
LANGUAGE plpgsql STABLE AS $$
BEGIN
  PERFORM _ppc_map_point(NULL::geometry, map_name);  -- raises when there is no such map
  IF positions IS NULL OR positions < 1 OR positions > 6 THEN
    RAISE EXCEPTION 'ppc: positions must be between 1 and 6, got %', positions
      USING HINT = 'Dutch postcodes: 6 = 2628BX, 5 = 2628B, 4 = 2628.', ERRCODE = 'invalid_parameter_value';
  END IF;
  RETURN QUERY
    SELECT left(pc, positions), pg_catalog.count(DISTINCT g.region_id)::integer, ST_Multi(ST_Union(g.geom))
    FROM ppc.map_region g, pg_catalog.unnest(g.postcodes) pc
    WHERE g.map = map_name
    GROUP BY left(pc, positions)
    ORDER BY 1;
END
$$;

-- ==== 60-edges-from-polygons.sql ====
-- ppc_edges_from_polygons / ppc_polygon_anomalies
--
-- Derive boundary edges (every shared boundary once, noded, merged into
-- node-to-node chains) from a table of (multi)polygons, and report gaps and
-- overlaps between those polygons.
--
--   SELECT * FROM ppc_edges_from_polygons('cambridge.parcels_raw', 'geom', 0.001);
--   SELECT * FROM ppc_polygon_anomalies('cambridge.parcels_raw', 'geom', 0.001);
--
-- Arguments
--   polygons     table (regclass) holding the polygons; the caller needs SELECT.
--   geom_column  name of its geometry column (Polygon/MultiPolygon, curves are
--                linearized, Z/M dropped, invalid polygons repaired with
--                ST_MakeValid before use).
--   snap         grid size in the units of the SRID (metres for the projected
--                SRIDs the loaders use).  All vertices are rounded to this grid
--                while noding (ST_UnaryUnion with gridSize), so boundaries that
--                coincide to within ~snap become one edge.  0 or NULL: exact
--                noding, no rounding.
--   report       (edges function only) when true the gaps/overlaps summary is
--                computed from the same noded linework and RAISEd as a NOTICE:
--                  ppc_edges_from_polygons: <n> edges; <g> gaps (area <a>),
--                  <o> overlaps (area <b>), <i> invalid polygons repaired
--
-- Gaps are bounded faces of the noded boundary arrangement that lie inside no
-- polygon; overlaps are faces that lie inside two or more polygons.  The
-- unbounded outer face is never a gap.  ppc_polygon_anomalies lists them:
--   kind text ('gap' | 'overlap'), n_polygons int (how many input polygons
--   cover the face), area float8, geom geometry (the face polygon).

CREATE FUNCTION ppc_edges_from_polygons(
    polygons regclass,
    geom_column name DEFAULT 'geom',
    snap float8 DEFAULT 0.001,
    report boolean DEFAULT true)
RETURNS TABLE(edge_id bigint, geom geometry)
LANGUAGE plpgsql
VOLATILE
SECURITY INVOKER
SET search_path FROM CURRENT
AS $fn$
DECLARE
    v_srid integer;
    v_noded geometry;
    v_invalid bigint;
    v_gaps bigint; v_gap_area float8;
    v_ovl bigint;  v_ovl_area float8;
    v_edges bigint;
BEGIN
    PERFORM _ppc_eval_column(polygons, 'polygons', geom_column, 'geom_column', 'geometry');
    IF snap IS NOT NULL AND NOT (snap >= 0 AND snap <= 1000) THEN
        RAISE EXCEPTION 'ppc: snap must be between 0 and 1000 units of the SRID, got %', snap
          USING HINT = 'snap is the grid the vertices are rounded to while noding; 0 or NULL: exact noding.',
                ERRCODE = 'invalid_parameter_value';
    END IF;
    IF report IS NULL THEN
        RAISE EXCEPTION 'ppc: argument report must not be NULL'
          USING HINT = 'true: a NOTICE with the gaps and overlaps; false: none.', ERRCODE = 'null_value_not_allowed';
    END IF;

    IF to_regclass('pg_temp.ppc_efp_poly') IS NOT NULL THEN DROP TABLE pg_temp.ppc_efp_poly; END IF;
    EXECUTE pg_catalog.format($q$
        CREATE TEMP TABLE ppc_efp_poly ON COMMIT DROP AS
        SELECT row_number() OVER () AS pid,
               NOT (ST_IsValidDetail(g)).valid AS was_invalid,
               ST_CollectionExtract(ST_MakeValid(g), 3) AS geom
          FROM (SELECT ST_Force2D(
                         CASE WHEN ST_HasArc(t.%1$I)
                              THEN ST_CurveToLine(t.%1$I)
                              ELSE t.%1$I END) AS g
                  FROM %2$s AS t
                 WHERE t.%1$I IS NOT NULL
                   AND NOT ST_IsEmpty(t.%1$I)) s
    $q$, geom_column, polygons);
    DELETE FROM ppc_efp_poly p WHERE ST_IsEmpty(p.geom);
    IF NOT EXISTS (SELECT 1 FROM ppc_efp_poly) THEN
        RAISE EXCEPTION 'ppc: table %, column %: no polygon with an area', polygons, quote_ident(geom_column)
          USING HINT = 'Pass a table of parcel polygons (POLYGON or MULTIPOLYGON).', ERRCODE = 'invalid_parameter_value';
    END IF;
    SELECT pg_catalog.count(*) FILTER (WHERE was_invalid), pg_catalog.max(ST_SRID(p.geom))
      INTO v_invalid, v_srid FROM ppc_efp_poly p;

    -- Node all boundaries in one overlay: dissolves duplicates (each shared
    -- boundary appears once), splits at every crossing / T-junction.
    SELECT CASE WHEN coalesce(snap, 0) > 0
                THEN ST_UnaryUnion(ST_Collect(ST_Boundary(p.geom)), snap)
                ELSE ST_UnaryUnion(ST_Collect(ST_Boundary(p.geom))) END
      INTO v_noded FROM ppc_efp_poly p;

    IF to_regclass('pg_temp.ppc_efp_edge') IS NOT NULL THEN DROP TABLE pg_temp.ppc_efp_edge; END IF;
    CREATE TEMP TABLE ppc_efp_edge ON COMMIT DROP AS
    SELECT row_number() OVER ()::bigint AS edge_id, d.geom
      FROM ST_Dump(ST_LineMerge(v_noded)) d
     WHERE ST_Length(d.geom) > 0;
    SELECT pg_catalog.count(*) INTO v_edges FROM ppc_efp_edge;

    IF report THEN
        SELECT pg_catalog.count(*) FILTER (WHERE a.kind = 'gap'),
               coalesce(sum(a.area) FILTER (WHERE a.kind = 'gap'), 0),
               pg_catalog.count(*) FILTER (WHERE a.kind = 'overlap'),
               coalesce(sum(a.area) FILTER (WHERE a.kind = 'overlap'), 0)
          INTO v_gaps, v_gap_area, v_ovl, v_ovl_area
          FROM _ppc_polygon_anomalies() a;
        RAISE NOTICE 'ppc_edges_from_polygons(%): % edges; % gaps (area %), % overlaps (area %), % invalid polygons repaired',
            polygons, v_edges, v_gaps, round(v_gap_area::numeric, 3),
            v_ovl, round(v_ovl_area::numeric, 3), v_invalid;
    END IF;

    RETURN QUERY SELECT e.edge_id, e.geom FROM ppc_efp_edge e ORDER BY e.edge_id;
END
$fn$;

-- Works on the temp tables ppc_efp_poly / ppc_efp_edge filled by
-- ppc_edges_from_polygons in the same transaction.  Not meant to be called
-- directly; use ppc_polygon_anomalies.
CREATE FUNCTION _ppc_polygon_anomalies()
RETURNS TABLE(kind text, n_polygons int, area float8, geom geometry)
LANGUAGE plpgsql
VOLATILE
SECURITY INVOKER
SET search_path FROM CURRENT
AS $fn$
BEGIN
    IF to_regclass('pg_temp.ppc_efp_face') IS NOT NULL THEN DROP TABLE pg_temp.ppc_efp_face; END IF;
    CREATE TEMP TABLE ppc_efp_face ON COMMIT DROP AS
    SELECT row_number() OVER () AS fid, d.geom,
           ST_PointOnSurface(d.geom) AS pt
      FROM ST_Dump((SELECT ST_Polygonize(e.geom) FROM ppc_efp_edge e)) d
     WHERE ST_Area(d.geom) > 0;
    CREATE INDEX ON ppc_efp_face USING gist (pt);
    ANALYZE ppc_efp_face;
    -- Drive the join by polygon so each (possibly huge) polygon is prepared
    -- once and probed with the face points inside its bounding box.
    RETURN QUERY
    SELECT CASE WHEN coalesce(c.n, 0) = 0 THEN 'gap' ELSE 'overlap' END,
           coalesce(c.n, 0)::int, ST_Area(f.geom), f.geom
      FROM ppc_efp_face f
      LEFT JOIN (SELECT x.fid, pg_catalog.count(*) AS n
                   FROM ppc_efp_poly p
                  CROSS JOIN LATERAL (SELECT f2.fid FROM ppc_efp_face f2
                                       WHERE ST_Intersects(p.geom, f2.pt)
                                      OFFSET 0) x
                  GROUP BY x.fid) c ON c.fid = f.fid
     WHERE coalesce(c.n, 0) <> 1
     ORDER BY 1, 3 DESC;
END
$fn$;

CREATE FUNCTION ppc_polygon_anomalies(
    polygons regclass,
    geom_column name DEFAULT 'geom',
    snap float8 DEFAULT 0.001)
RETURNS TABLE(kind text, n_polygons int, area float8, geom geometry)
LANGUAGE plpgsql
VOLATILE
SECURITY INVOKER
SET search_path FROM CURRENT
AS $fn$
BEGIN
    PERFORM 1 FROM ppc_edges_from_polygons(polygons, geom_column, snap, false);
    RETURN QUERY SELECT * FROM _ppc_polygon_anomalies();
END
$fn$;

-- ==== 70-evaluate.sql ====
-- Evaluating stored maps, and the Voronoi baseline (issue 6).
--
-- ppc_validate(map_name)            one row per check: is the map a planar
--                                   partition, are addressed parcels whole,
--                                   disjoint and multi-postcode regions, Q
-- ppc_validate_findings(map_name)   the offending geometries of each check
-- ppc_buildings_cut(map_name, buildings, tolerance, ...)
--                                   how many building footprints a region
--                                   boundary crosses (one summary row)
-- ppc_buildings_cut_list(...)       those buildings, with their postcodes
-- ppc_voronoi_map(parcels, clip, map_name, ...)
--                                   the common existing method, stored like a
--                                   ppc map: Voronoi cells of the address
--                                   points merged per postcode
--
-- Every function reads with the caller's privileges (SECURITY INVOKER).
-- Table arguments are regclass, column names go into SQL only through
-- format('%I'); the map name is only ever a bound value.  The work tables
-- are transaction-scoped temporary tables (_ppc_eval_*, _ppc_vor_*), as in
-- ppc_build_map: callers need the TEMP privilege.

-- ---- argument checks shared by the functions below ----

-- The SRID of a stored map; the same errors as ppc_locate for an unknown map.
CREATE FUNCTION _ppc_eval_map_srid(map_name text) RETURNS integer
LANGUAGE plpgsql STABLE SECURITY INVOKER AS $$
DECLARE s integer;
BEGIN
  IF map_name IS NULL THEN
    RAISE EXCEPTION 'ppc: argument map_name must not be NULL'
      USING HINT = 'Name a stored map; stored maps are in ppc.map.', ERRCODE = 'null_value_not_allowed';
  END IF;
  SELECT m.srid INTO s FROM ppc.map m WHERE m.name = map_name;
  IF NOT FOUND THEN
    RAISE EXCEPTION 'ppc: there is no map "%"', map_name
      USING HINT = 'Build one with ppc_build_map(edges, parcels, map_name => ...); stored maps are in ppc.map.',
            ERRCODE = 'undefined_object';
  END IF;
  RETURN s;
END
$$;

-- Checks that a table argument is a table or view and that a column of it
-- exists with a usable type ('geometry', 'postcode' = text or text[], 'any');
-- returns the column's type. Same wording as the C layer (src/pg/input.c).
CREATE FUNCTION _ppc_eval_column(tbl regclass, argname text, col name, col_argname text, kind text)
RETURNS regtype
LANGUAGE plpgsql STABLE SECURITY INVOKER AS $$
DECLARE
  relkind "char";
  typ regtype;
  elem oid;
BEGIN
  IF tbl IS NULL THEN
    RAISE EXCEPTION 'ppc: argument % must not be NULL', argname
      USING HINT = 'Pass a table or view, e.g. ''town_buildings''.', ERRCODE = 'null_value_not_allowed';
  END IF;
  SELECT c.relkind INTO relkind FROM pg_catalog.pg_class c WHERE c.oid = tbl;
  IF relkind IS NULL OR relkind NOT IN ('r', 'v', 'm', 'p', 'f') THEN
    RAISE EXCEPTION 'ppc: %: "%" is not a table or view', argname, tbl
      USING HINT = 'Pass a table, view or materialized view.', ERRCODE = 'wrong_object_type';
  END IF;
  IF col IS NULL THEN
    RAISE EXCEPTION 'ppc: argument % must not be NULL', col_argname
      USING HINT = 'Name a column of the table, or leave the argument out for its default.',
            ERRCODE = 'null_value_not_allowed';
  END IF;
  SELECT a.atttypid::regtype INTO typ FROM pg_catalog.pg_attribute a
  WHERE a.attrelid = tbl AND a.attname = col AND a.attnum > 0 AND NOT a.attisdropped;
  IF typ IS NULL THEN
    RAISE EXCEPTION 'ppc: table % has no column "%"', tbl, col
      USING HINT = pg_catalog.format('Name the column with %s => ''...''.', col_argname), ERRCODE = 'undefined_column';
  END IF;
  IF kind = 'geometry' AND (SELECT t.typname FROM pg_catalog.pg_type t WHERE t.oid = typ) <> 'geometry' THEN
    RAISE EXCEPTION 'ppc: column "%" of table % is of type %, not geometry', col, tbl, typ
      USING HINT = pg_catalog.format('Name a geometry column with %s => ''...'', or cast in a view.', col_argname),
            ERRCODE = 'datatype_mismatch';
  END IF;
  IF kind = 'postcode' THEN
    SELECT CASE WHEN t.typelem <> 0 AND t.typlen = -1 THEN t.typelem ELSE t.oid END INTO elem
    FROM pg_catalog.pg_type t WHERE t.oid = typ;
    IF elem NOT IN ('text'::regtype, 'varchar'::regtype, 'bpchar'::regtype) THEN
      RAISE EXCEPTION 'ppc: column "%" of table % is of type %, not text or text[]', col, tbl, typ
        USING HINT = 'Postcodes are text (one per parcel) or text[] (several per parcel).',
              ERRCODE = 'datatype_mismatch';
    END IF;
  END IF;
  RETURN typ;
END
$$;

-- ---- ppc_validate / ppc_validate_findings ----
--
-- The checks, in this order (kind: what one finding is; area: its area):
--   gap                a piece of the map's outline (the union of the regions
--                      and faces with their holes filled) that no region
--                      covers: faces outside every region, holes between
--                      regions or faces (a hole of a user's clip polygon
--                      counts too)
--   overlap            the intersection of two regions whose interiors meet
--   invalid_region     a region whose polygon is not valid (ST_IsValid); the
--                      other checks use ST_MakeValid of it
--   addressed_cut      an addressed face (origin 'addressed': a parcel with a
--                      postcode) not wholly inside a region of its own
--                      postcode set; area = its area outside that region
--   several_parts      a region of more than one polygon (disjoint parts;
--                      counted on ST_MakeValid of an invalid region)
--   several_postcodes  a region of more than one postcode (apartment blocks)
--   no_postcode        a face without postcode (the region with postcode NULL)
--   outside_extent     a piece of a region outside the territory (the extent)
-- The outline is the map's own (its regions and faces, holes filled) joined
-- with the territory: the extent argument, else the extent the map was
-- built with (ppc.map.extent). A map built without one can so be checked
-- against the territory it should cover.
-- Pieces smaller than min_area (m², default 1 mm²) are floating-point noise
-- of the overlay and are not reported.

CREATE FUNCTION _ppc_validate_rows(map_name text, min_area float8, extent geometry)
RETURNS TABLE(kind text, ord bigint, id text, detail text, area float8, geom geometry)
LANGUAGE plpgsql VOLATILE SECURITY INVOKER AS $$
DECLARE
  v_srid integer := _ppc_eval_map_srid(map_name);
  v_union geometry;
  v_outline geometry;
  v_extent geometry := extent;
BEGIN
  IF v_extent IS NULL THEN
    SELECT m.extent INTO v_extent FROM ppc.map m WHERE m.name = map_name;
  ELSIF ST_SRID(v_extent) <> v_srid THEN
    IF ST_SRID(v_extent) = 0 THEN
      RAISE EXCEPTION 'ppc: the extent has no SRID'
        USING HINT = pg_catalog.format('Give it the map''s SRID: ST_SetSRID(extent, %s).', v_srid),
              ERRCODE = 'invalid_parameter_value';
    END IF;
    IF NOT EXISTS (SELECT 1 FROM spatial_ref_sys s WHERE s.srid = ST_SRID(v_extent)) THEN
      RAISE EXCEPTION 'ppc: the extent''s SRID % is not in spatial_ref_sys', ST_SRID(v_extent)
        USING HINT = pg_catalog.format('Give the extent in the map''s SRID %s.', v_srid), ERRCODE = 'invalid_parameter_value';
    END IF;
    v_extent := ST_Transform(v_extent, v_srid);
  END IF;
  IF v_extent IS NOT NULL THEN
    IF ST_Dimension(v_extent) <> 2 THEN
      RAISE EXCEPTION 'ppc: the extent is a %, not a polygon', ST_GeometryType(v_extent)
        USING HINT = 'Give the territory as a (multi)polygon.', ERRCODE = 'invalid_parameter_value';
    END IF;
    IF NOT ST_IsValid(v_extent) THEN v_extent := ST_CollectionExtract(ST_MakeValid(v_extent), 3); END IF;
  END IF;
  IF min_area IS NULL OR NOT (min_area >= 0) OR min_area IN ('Infinity'::float8, 'NaN'::float8) THEN
    RAISE EXCEPTION 'ppc: min_area must be a non-negative number of square metres, got %', min_area
      USING HINT = 'Leave it out for the default 0.000001 (1 mm²).', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF to_regclass('pg_temp._ppc_eval_region') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_region; END IF;
  CREATE TEMPORARY TABLE _ppc_eval_region ON COMMIT DROP AS
    SELECT r.region_id, r.postcode, r.postcodes,
           CASE WHEN ST_IsValid(r.geom) THEN r.geom ELSE ST_CollectionExtract(ST_MakeValid(r.geom), 3) END AS geom
    FROM ppc.map_region r WHERE r.map = map_name;
  SELECT ST_UnaryUnion(ST_Collect(g.geom)) INTO v_union FROM _ppc_eval_region g;
  -- the outline: every part of the union and every face, holes filled
  SELECT ST_UnaryUnion(ST_Collect(o.g)) INTO v_outline
  FROM (SELECT ST_MakePolygon(ST_ExteriorRing(d.geom)) AS g FROM ST_Dump(v_union) d
        UNION ALL
        SELECT ST_MakePolygon(ST_ExteriorRing(d.geom))
        FROM ppc.map_face f, ST_Dump(f.geom) d
        WHERE f.map = map_name AND (v_union IS NULL OR NOT ST_Covers(v_union, f.geom))
        UNION ALL
        SELECT v_extent WHERE v_extent IS NOT NULL) o;

  RETURN QUERY
  WITH gap AS (
    SELECT d.geom FROM ST_Dump(ST_CollectionExtract(
             CASE WHEN v_union IS NULL THEN v_outline ELSE ST_Difference(v_outline, v_union) END, 3)) d
    WHERE ST_Area(d.geom) >= min_area AND ST_Area(d.geom) > 0
  ), outside AS (
    SELECT d.geom FROM ST_Dump(ST_CollectionExtract(ST_Difference(v_union, v_extent), 3)) d
    WHERE v_extent IS NOT NULL AND v_union IS NOT NULL AND ST_Area(d.geom) >= min_area AND ST_Area(d.geom) > 0
  ), overlap AS (
    SELECT a.region_id AS a, b.region_id AS b, ST_CollectionExtract(ST_Intersection(a.geom, b.geom), 3) AS geom
    FROM _ppc_eval_region a JOIN _ppc_eval_region b ON a.region_id < b.region_id AND a.geom && b.geom
    WHERE ST_Relate(a.geom, b.geom, '2********')
  ), own AS (
    -- addressed faces wholly inside a region of their own postcodes (driven
    -- by region, so that each region is prepared once: ST_Covers uses the
    -- prepared geometry cache, ST_CoveredBy does not)
    SELECT DISTINCT x.face_id
    FROM _ppc_eval_region r CROSS JOIN LATERAL (
      SELECT f.face_id FROM ppc.map_face f
      WHERE f.map = map_name AND f.origin = 'addressed' AND f.postcodes = r.postcodes AND f.geom && r.geom
        AND ST_Covers(r.geom, f.geom) OFFSET 0) x
  ), cut AS (
    SELECT f.face_id, f.parcel_id, f.postcodes, f.geom,
           ST_Area(CASE WHEN o.g IS NULL THEN f.geom ELSE ST_Difference(f.geom, o.g) END) AS outside
    FROM ppc.map_face f
    LEFT JOIN LATERAL (SELECT ST_UnaryUnion(ST_Collect(r.geom)) AS g FROM _ppc_eval_region r
                       WHERE r.postcodes = f.postcodes) o ON true
    WHERE f.map = map_name AND f.origin = 'addressed' AND f.face_id NOT IN (SELECT face_id FROM own)
  )
  SELECT 'gap'::text, row_number() OVER w, (row_number() OVER w)::text,
         pg_catalog.format('%s m² not covered by any region', round(ST_Area(g.geom)::numeric, 6)),
         ST_Area(g.geom), g.geom
  FROM gap g WINDOW w AS (ORDER BY ST_Area(g.geom) DESC, ST_XMin(g.geom), ST_YMin(g.geom))
  UNION ALL
  SELECT 'overlap', row_number() OVER w, o.a || '/' || o.b,
         pg_catalog.format('regions %s (%s) and %s (%s) overlap by %s m²', o.a, ra.postcode, o.b, rb.postcode,
                round(ST_Area(o.geom)::numeric, 6)),
         ST_Area(o.geom), o.geom
  FROM overlap o JOIN _ppc_eval_region ra ON ra.region_id = o.a JOIN _ppc_eval_region rb ON rb.region_id = o.b
  WHERE ST_Area(o.geom) >= min_area AND ST_Area(o.geom) > 0 WINDOW w AS (ORDER BY o.a, o.b)
  UNION ALL
  SELECT 'invalid_region', row_number() OVER w, r.region_id::text,
         pg_catalog.format('region %s (%s): %s', r.region_id, r.postcode, ST_IsValidReason(r.geom)), ST_Area(r.geom), r.geom
  FROM ppc.map_region r WHERE r.map = map_name AND NOT ST_IsValid(r.geom) WINDOW w AS (ORDER BY r.region_id)
  UNION ALL
  SELECT 'addressed_cut', row_number() OVER w, c.face_id::text,
         pg_catalog.format('face %s, parcel %s (%s): %s of %s m² outside the region of its postcode(s)', c.face_id, c.parcel_id,
                pg_catalog.array_to_string(c.postcodes, ','), round(c.outside::numeric, 6), round(ST_Area(c.geom)::numeric, 6)),
         c.outside, c.geom
  FROM cut c WHERE c.outside >= min_area AND c.outside > 0 WINDOW w AS (ORDER BY c.face_id)
  UNION ALL
  SELECT 'several_parts', row_number() OVER w, r.region_id::text,
         pg_catalog.format('region %s (%s): %s parts (n_parts %s)', r.region_id, r.postcode, v.parts, r.n_parts),
         ST_Area(r.geom), r.geom
  FROM ppc.map_region r JOIN (SELECT e.region_id, ST_NumGeometries(e.geom) AS parts FROM _ppc_eval_region e) v
    ON v.region_id = r.region_id
  WHERE r.map = map_name AND v.parts > 1 WINDOW w AS (ORDER BY r.region_id)
  UNION ALL
  SELECT 'several_postcodes', row_number() OVER w, r.region_id::text,
         pg_catalog.format('region %s: %s postcodes (%s)', r.region_id, pg_catalog.cardinality(r.postcodes), r.postcode),
         ST_Area(r.geom), r.geom
  FROM ppc.map_region r WHERE r.map = map_name AND pg_catalog.cardinality(r.postcodes) > 1 WINDOW w AS (ORDER BY r.region_id)
  UNION ALL
  SELECT 'no_postcode', row_number() OVER w, f.face_id::text,
         pg_catalog.format('face %s (%s%s): no postcode', f.face_id, f.origin, ', parcel ' || f.parcel_id), ST_Area(f.geom), f.geom
  FROM ppc.map_face f WHERE f.map = map_name AND f.postcodes IS NULL WINDOW w AS (ORDER BY f.face_id)
  UNION ALL
  SELECT 'outside_extent', row_number() OVER w, (row_number() OVER w)::text,
         pg_catalog.format('%s m² of the regions outside the extent', round(ST_Area(o.geom)::numeric, 6)),
         ST_Area(o.geom), o.geom
  FROM outside o WINDOW w AS (ORDER BY ST_Area(o.geom) DESC, ST_XMin(o.geom), ST_YMin(o.geom));
  IF to_regclass('pg_temp._ppc_eval_region') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_region; END IF;
END
$$;

CREATE FUNCTION ppc_validate_findings(map_name text DEFAULT 'default', min_area float8 DEFAULT 0.000001,
                                      extent geometry DEFAULT NULL)
RETURNS TABLE(kind text, id text, detail text, area float8, geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER AS $$
  SELECT v.kind, v.id, v.detail, v.area, v.geom
  FROM _ppc_validate_rows($1, $2, $3) v
  ORDER BY pg_catalog.array_position(ARRAY['gap', 'overlap', 'invalid_region', 'addressed_cut', 'several_parts',
                                'several_postcodes', 'no_postcode', 'outside_extent'], v.kind), v.ord
$$;
COMMENT ON FUNCTION ppc_validate_findings(text, float8, geometry) IS
'the offending geometries of each check of ppc_validate: gap, overlap, invalid_region, addressed_cut, several_parts, several_postcodes, no_postcode, outside_extent';

CREATE FUNCTION ppc_validate(map_name text DEFAULT 'default', min_area float8 DEFAULT 0.000001,
                             extent geometry DEFAULT NULL)
RETURNS TABLE(kind text, n bigint, area float8, value float8, detail text)
LANGUAGE plpgsql VOLATILE SECURITY INVOKER AS $$
DECLARE
  checks text[] := ARRAY['gap', 'overlap', 'invalid_region', 'addressed_cut', 'several_parts',
                         'several_postcodes', 'no_postcode', 'outside_extent'];
  what text[] := ARRAY['pieces of the outline (with the extent) no region covers', 'overlapping pairs of regions',
                       'invalid region polygons', 'addressed faces not wholly in a region of their postcode(s)',
                       'regions with several parts', 'regions with several postcodes', 'faces without postcode',
                       'pieces of regions outside the extent'];
BEGIN
  PERFORM _ppc_eval_map_srid(map_name);
  IF to_regclass('pg_temp._ppc_eval_rows') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_rows; END IF;
  CREATE TEMPORARY TABLE _ppc_eval_rows ON COMMIT DROP AS SELECT * FROM _ppc_validate_rows(map_name, min_area, extent);
  RETURN QUERY
  SELECT c.k, pg_catalog.count(v.kind), coalesce(sum(v.area), 0), NULL::float8,
         what[c.i::integer] || CASE WHEN pg_catalog.count(v.kind) = 0 THEN '' ELSE
           '; largest: ' || (SELECT x.detail FROM _ppc_eval_rows x WHERE x.kind = c.k ORDER BY x.area DESC, x.ord LIMIT 1) END
  FROM pg_catalog.unnest(checks) WITH ORDINALITY AS c(k, i)
  LEFT JOIN _ppc_eval_rows v ON v.kind = c.k
  GROUP BY c.k, c.i ORDER BY c.i;
  -- the distribution of Q over the faces (a face assigned in round i counts 1/sqrt(i+1))
  RETURN QUERY
  WITH s AS (
    SELECT pg_catalog.count(*) AS n, pg_catalog.min(f.q) AS q_min, percentile_cont(0.1) WITHIN GROUP (ORDER BY f.q) AS q_p10,
           percentile_cont(0.5) WITHIN GROUP (ORDER BY f.q) AS q_median, avg(f.q) AS q_mean, pg_catalog.max(f.q) AS q_max
    FROM ppc.map_face f WHERE f.map = map_name)
  SELECT x.k, s.n, NULL::float8, x.v, x.d
  FROM s, LATERAL (VALUES (1, 'q_min', s.q_min, 'smallest face q'), (2, 'q_p10', s.q_p10, '10th percentile of face q'),
                          (3, 'q_median', s.q_median, 'median face q'),
                          (4, 'q_mean', s.q_mean, 'mean face q (the map''s Q)'),
                          (5, 'q_max', s.q_max, 'largest face q'),
                          (6, 'q_map', (SELECT m.q FROM ppc.map m WHERE m.name = map_name), 'Q stored in ppc.map')) x(i, k, v, d)
  ORDER BY x.i;
  IF to_regclass('pg_temp._ppc_eval_rows') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_rows; END IF;
END
$$;
COMMENT ON FUNCTION ppc_validate(text, float8, geometry) IS
'checks a stored map: gaps (against the extent too), regions outside the extent, overlaps, invalid regions, addressed parcels cut, disjoint regions, regions with several postcodes, faces without postcode, and the distribution of Q';

-- ---- ppc_buildings_cut / ppc_buildings_cut_list ----
--
-- A building counts as cut when more than one region reaches more than
-- `tolerance` metres into its footprint: the footprint shrunk by
-- ST_Buffer(geom, -tolerance) intersects more than one region. A region
-- boundary that runs along the footprint, touches it, or cuts off less
-- than `tolerance` does not count; nor does a building too small to survive
-- the shrinking (narrower than 2 x tolerance). With tolerance 0, a region
-- counts when its interior meets the footprint's interior. Footprints in
-- another SRID than the map are transformed; without SRID they are an error.

CREATE FUNCTION _ppc_buildings_rows(map_name text, buildings regclass, tolerance float8, geom_column name,
                                    id_column name)
RETURNS TABLE(ord bigint, building_id text, n_regions integer, postcodes text[], geom geometry)
LANGUAGE plpgsql VOLATILE SECURITY INVOKER AS $$
DECLARE
  v_srid integer := _ppc_eval_map_srid(map_name);
  v_id text;
  bad record;
BEGIN
  PERFORM _ppc_eval_column(buildings, 'buildings', geom_column, 'geom_column', 'geometry');
  IF tolerance IS NULL OR NOT (tolerance >= 0) OR tolerance IN ('Infinity'::float8, 'NaN'::float8) THEN
    RAISE EXCEPTION 'ppc: tolerance must be a non-negative number of metres, got %', tolerance
      USING HINT = 'Leave it out for the default 0.05 m.', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF id_column IS NOT NULL THEN
    PERFORM _ppc_eval_column(buildings, 'buildings', id_column, 'id_column', 'any');
    v_id := pg_catalog.format('t.%I', id_column);
  ELSE
    -- the single-column primary key, else the row's rank in geometry order
    SELECT pg_catalog.format('t.%I', a.attname) INTO v_id
    FROM pg_catalog.pg_index i JOIN pg_catalog.pg_attribute a ON a.attrelid = i.indrelid AND a.attnum = i.indkey[0]
    WHERE i.indrelid = buildings AND i.indisprimary AND i.indnatts = 1;
  END IF;
  IF to_regclass('pg_temp._ppc_eval_building') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_building; END IF;
  EXECUTE pg_catalog.format($q$
    CREATE TEMPORARY TABLE _ppc_eval_building ON COMMIT DROP AS
    SELECT row_number() OVER (ORDER BY s.okey, ST_AsEWKB(s.g)) AS ord, s.okey::text AS id, s.g AS src
    FROM (SELECT %1$s AS okey, ST_Force2D(CASE WHEN ST_HasArc(t.%2$I) THEN ST_CurveToLine(t.%2$I) ELSE t.%2$I END) AS g
          FROM %3$s t WHERE t.%2$I IS NOT NULL AND NOT ST_IsEmpty(t.%2$I)) s
  $q$, coalesce(v_id, 'NULL::text'), geom_column, buildings);
  UPDATE _ppc_eval_building b SET id = b.ord::text WHERE b.id IS NULL;
  SELECT b.id, GeometryType(b.src) AS t, ST_SRID(b.src) AS s INTO bad
  FROM _ppc_eval_building b WHERE ST_Dimension(b.src) <> 2 ORDER BY b.ord LIMIT 1;
  IF FOUND THEN
    RAISE EXCEPTION 'ppc: table %, column %: building % is a %, not a POLYGON or MULTIPOLYGON',
                    buildings, quote_ident(geom_column), bad.id, bad.t
      USING HINT = pg_catalog.format('Pass a view of the footprints only: WHERE ST_Dimension(%I) = 2.', geom_column),
            ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT b.id INTO bad FROM _ppc_eval_building b WHERE ST_SRID(b.src) = 0 ORDER BY b.ord LIMIT 1;
  IF FOUND AND v_srid <> 0 THEN
    RAISE EXCEPTION 'ppc: table %, column %: building % has no SRID, map "%" is in SRID %',
                    buildings, quote_ident(geom_column), bad.id, map_name, v_srid
      USING HINT = pg_catalog.format('Give the footprints their SRID, e.g. ST_SetSRID(%I, %s) in a view.', geom_column, v_srid),
            ERRCODE = 'invalid_parameter_value';
  END IF;
  ALTER TABLE _ppc_eval_building ADD COLUMN g geometry, ADD COLUMN s geometry;
  UPDATE _ppc_eval_building b
  SET g = CASE WHEN ST_SRID(b.src) = v_srid THEN b.src ELSE ST_Transform(b.src, v_srid) END;
  UPDATE _ppc_eval_building b SET g = ST_CollectionExtract(ST_MakeValid(b.g), 3) WHERE NOT ST_IsValid(b.g);
  UPDATE _ppc_eval_building b SET s = CASE WHEN tolerance > 0 THEN ST_Buffer(b.g, -tolerance) ELSE b.g END;
  CREATE INDEX ON _ppc_eval_building USING gist (s);
  ANALYZE _ppc_eval_building;
  RETURN QUERY
  -- (ST_SetSRID makes an in-memory copy: a footprint stored in the temporary
  -- table may be a TOAST pointer, and the table is dropped below)
  SELECT b.ord, b.id, coalesce(h.n, 0)::integer, h.pcs, ST_SetSRID(b.g, v_srid)
  FROM _ppc_eval_building b
  LEFT JOIN (
    SELECT y.ord, pg_catalog.count(*) AS n, pg_catalog.array_agg(coalesce(x.postcode, '') ORDER BY x.postcode COLLATE "C") AS pcs
    FROM ppc.map_region x
    -- driven by region: each region is prepared once for ST_Intersects
    CROSS JOIN LATERAL (SELECT c.ord FROM _ppc_eval_building c
                        WHERE ST_Intersects(x.geom, c.s) AND NOT ST_IsEmpty(c.s)
                          AND (tolerance > 0 OR ST_Relate(c.s, x.geom, 'T********')) OFFSET 0) y
    WHERE x.map = map_name
    GROUP BY y.ord) h ON h.ord = b.ord
  ORDER BY b.ord;
  IF to_regclass('pg_temp._ppc_eval_building') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_building; END IF;
END
$$;

CREATE FUNCTION ppc_buildings_cut(map_name text, buildings regclass, tolerance float8 DEFAULT 0.05,
                                  geom_column name DEFAULT 'geom', id_column name DEFAULT NULL)
RETURNS TABLE(n_buildings bigint, n_cut bigint, share float8)
LANGUAGE sql VOLATILE SECURITY INVOKER AS $$
  SELECT pg_catalog.count(*), pg_catalog.count(*) FILTER (WHERE b.n_regions > 1),
         (pg_catalog.count(*) FILTER (WHERE b.n_regions > 1))::float8 / nullif(pg_catalog.count(*), 0)
  FROM _ppc_buildings_rows($1, $2, $3, $4, $5) b
$$;
COMMENT ON FUNCTION ppc_buildings_cut(text, regclass, float8, name, name) IS
'how many building footprints the region boundaries of a map cut: more than one region reaches more than tolerance metres into the footprint';

CREATE FUNCTION ppc_buildings_cut_list(map_name text, buildings regclass, tolerance float8 DEFAULT 0.05,
                                       geom_column name DEFAULT 'geom', id_column name DEFAULT NULL)
RETURNS TABLE(building_id text, n_regions integer, postcodes text[], geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER AS $$
  SELECT b.building_id, b.n_regions, b.postcodes, b.geom
  FROM _ppc_buildings_rows($1, $2, $3, $4, $5) b
  WHERE b.n_regions > 1
  ORDER BY b.ord
$$;
COMMENT ON FUNCTION ppc_buildings_cut_list(text, regclass, float8, name, name) IS
'the building footprints the region boundaries of a map cut, with the postcodes of the regions involved';

-- ---- ppc_voronoi_map: the baseline ----
--
-- The address points are the location points of the parcels that have a
-- postcode (the same columns and normalisation as ppc_build_map: trimmed,
-- empty strings ignored, a text[] for several). Points are snapped to the
-- `snap` grid; parcels on the same point are one site carrying the union of
-- their postcodes and the lowest parcel id (as ppc does for several parcels
-- in one face), reported as several_parcels_at_point. The Voronoi cells of
-- the sites (ST_VoronoiPolygons) are clipped to `clip` (NULL: the convex
-- hull of all the table's location points) and merged per postcode set.
-- Stored like a ppc map: ppc.map (parameters method 'voronoi'), one
-- ppc.map_face per clipped cell (origin 'addressed', iteration 0, q 1: every
-- cell holds an address, so by the paper's definition Q = 1 everywhere; it
-- says nothing about the reliability of the land between the addresses),
-- ppc.map_region per postcode set (n_faces = n_addressed = cells merged,
-- n_assigned 0, n_parts = polygons, q 1), ppc.map_edge the cell boundaries
-- (kind 'boundary', 0 = outside), ppc.map_anomaly what was left out.

CREATE FUNCTION ppc_voronoi_map(
  parcels regclass, clip geometry, map_name text,
  parcel_id_column name DEFAULT 'parcel_id', location_column name DEFAULT 'geom',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE plpgsql VOLATILE SECURITY INVOKER PARALLEL UNSAFE AS $$
DECLARE
  t0 timestamptz := clock_timestamp();
  v_pctype regtype;
  v_pcexpr text;
  v_srid integer;
  v_clip geometry;
  v_clip_kind text;
  v_env geometry;
  v_n integer;
  v_sites integer;
  v_geographic boolean;
  bad record;
BEGIN
  PERFORM _ppc_check_new_map_name(map_name, 'town voronoi');
  IF parcels IS NULL THEN
    RAISE EXCEPTION 'ppc: argument parcels must not be NULL'
      USING HINT = 'Pass the table of parcels, e.g. ''akr_parcels''.', ERRCODE = 'null_value_not_allowed';
  END IF;
  IF snap IS NULL OR NOT (snap >= 0.000001) OR snap > 1000 THEN
    RAISE EXCEPTION 'ppc: snap must be between 0.000001 and 1000 metres, got %', snap
      USING HINT = 'snap is the grid that the points are rounded to; the default is 0.001 (1 mm).',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  PERFORM _ppc_eval_column(parcels, 'parcels', parcel_id_column, 'parcel_id_column', 'any');
  PERFORM _ppc_eval_column(parcels, 'parcels', location_column, 'location_column', 'geometry');
  v_pctype := _ppc_eval_column(parcels, 'parcels', postcode_column, 'postcode_column', 'postcode');
  IF (SELECT t.typelem <> 0 AND t.typlen = -1 FROM pg_catalog.pg_type t WHERE t.oid = v_pctype) THEN
    v_pcexpr := pg_catalog.format('(SELECT pg_catalog.array_agg(DISTINCT btrim(e) ORDER BY btrim(e)) FROM pg_catalog.unnest(p.%1$I::text[]) e '
                       'WHERE e IS NOT NULL AND btrim(e) <> '''')', postcode_column);
  ELSE
    v_pcexpr := pg_catalog.format('CASE WHEN btrim(p.%1$I::text) <> '''' THEN ARRAY[btrim(p.%1$I::text)] END', postcode_column);
  END IF;

  IF to_regclass('pg_temp._ppc_vor_parcel') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_parcel; END IF;
  EXECUTE pg_catalog.format('CREATE TEMPORARY TABLE _ppc_vor_parcel ON COMMIT DROP AS '
                 'SELECT p.%1$I::text AS parcel_id, p.%2$I AS geom, %3$s AS postcodes FROM %4$s p',
                 parcel_id_column, location_column, v_pcexpr, parcels);
  SELECT pg_catalog.count(*) INTO v_n FROM _ppc_vor_parcel;
  IF v_n = 0 THEN
    RAISE EXCEPTION 'ppc: table % (parcels) is empty', parcels
      USING HINT = 'Pass the table of parcels: id, location point, postcode(s).', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF EXISTS (SELECT 1 FROM _ppc_vor_parcel p WHERE p.parcel_id IS NULL) THEN
    RAISE EXCEPTION 'ppc: table %, column %: a parcel id is NULL', parcels, quote_ident(parcel_id_column)
      USING HINT = 'Every parcel needs a unique id.', ERRCODE = 'null_value_not_allowed';
  END IF;
  SELECT p.parcel_id INTO bad FROM _ppc_vor_parcel p GROUP BY p.parcel_id HAVING pg_catalog.count(*) > 1
  ORDER BY p.parcel_id COLLATE "C" LIMIT 1;
  IF FOUND THEN
    RAISE EXCEPTION 'ppc: table %, column %: parcel id % occurs more than once', parcels,
                    quote_ident(parcel_id_column), bad.parcel_id
      USING HINT = 'Every parcel needs a unique id.', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT p.parcel_id, GeometryType(p.geom) AS t INTO bad FROM _ppc_vor_parcel p
  WHERE p.geom IS NULL OR GeometryType(p.geom) <> 'POINT' OR ST_IsEmpty(p.geom)
  ORDER BY p.parcel_id COLLATE "C" LIMIT 1;
  IF FOUND THEN
    RAISE EXCEPTION 'ppc: table %, column %: parcel % has no location point (%)', parcels,
                    quote_ident(location_column), bad.parcel_id, coalesce(bad.t, 'NULL')
      USING HINT = 'Give every parcel a point inside it, e.g. ST_PointOnSurface(polygon).',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF (SELECT pg_catalog.count(DISTINCT ST_SRID(p.geom)) FROM _ppc_vor_parcel p) > 1 THEN
    RAISE EXCEPTION 'ppc: table %, column %: the location points have several SRIDs', parcels,
                    quote_ident(location_column)
      USING HINT = 'Transform them to one projected SRID in a view.', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT ST_SRID(p.geom) INTO v_srid FROM _ppc_vor_parcel p LIMIT 1;
  SELECT s.proj4text LIKE '%+proj=longlat%' OR s.srtext LIKE 'GEOGCS%' INTO v_geographic
  FROM spatial_ref_sys s WHERE s.srid = v_srid;
  IF v_geographic THEN
    RAISE EXCEPTION 'ppc: SRID % is geographic (longitude/latitude), ppc needs a projected SRID in metres', v_srid
      USING HINT = 'Transform the input first, e.g. ST_Transform(geom, 28992) for the Netherlands.',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF NOT EXISTS (SELECT 1 FROM _ppc_vor_parcel p WHERE p.postcodes IS NOT NULL) THEN
    RAISE EXCEPTION 'ppc: table %, column %: no parcel has a postcode', parcels, quote_ident(postcode_column)
      USING HINT = 'The Voronoi map is made of the address points: parcels with a postcode.',
            ERRCODE = 'invalid_parameter_value';
  END IF;

  -- the clip polygon
  IF clip IS NULL THEN
    SELECT ST_ConvexHull(ST_Collect(p.geom)) INTO v_clip FROM _ppc_vor_parcel p;
    v_clip_kind := 'convex hull of the location points';
  ELSE
    IF ST_SRID(clip) <> v_srid THEN
      IF ST_SRID(clip) = 0 OR v_srid = 0 THEN
        RAISE EXCEPTION 'ppc: clip is in SRID %, the location points of % in SRID %', ST_SRID(clip), parcels, v_srid
          USING HINT = pg_catalog.format('Give the clip polygon its SRID, e.g. ST_SetSRID(clip, %s).', v_srid),
                ERRCODE = 'invalid_parameter_value';
      END IF;
      IF NOT EXISTS (SELECT 1 FROM spatial_ref_sys r WHERE r.srid OPERATOR(pg_catalog.=) ST_SRID(clip)) THEN
        RAISE EXCEPTION 'ppc: clip is in SRID %, which is not in spatial_ref_sys', ST_SRID(clip)
          USING HINT = pg_catalog.format('Pass the clip polygon in SRID %s, that of the location points.', v_srid),
                ERRCODE = 'invalid_parameter_value';
      END IF;
      clip := ST_Transform(clip, v_srid);
    END IF;
    -- coordinates beyond 1e15 (a thousand times the Earth, in metres) are
    -- no cadastre's and overflow GEOS's overlay
    IF NOT (abs(ST_XMin(clip)) < 1e15 AND abs(ST_XMax(clip)) < 1e15 AND abs(ST_YMin(clip)) < 1e15
            AND abs(ST_YMax(clip)) < 1e15) THEN
      RAISE EXCEPTION 'ppc: the clip polygon has coordinates of 1e15 or more (or not numbers)'
        USING HINT = 'Pass a clip polygon in the projected SRID of the location points.', ERRCODE = 'invalid_parameter_value';
    END IF;
    v_clip := ST_Force2D(CASE WHEN ST_HasArc(clip) THEN ST_CurveToLine(clip) ELSE clip END);
    IF NOT ST_IsValid(v_clip) THEN v_clip := ST_MakeValid(v_clip); END IF;
    v_clip := ST_CollectionExtract(v_clip, 3);
    v_clip_kind := 'given';
  END IF;
  IF v_clip IS NULL OR ST_IsEmpty(v_clip) OR ST_Dimension(v_clip) <> 2 OR NOT (ST_Area(v_clip) > 0) THEN
    RAISE EXCEPTION 'ppc: the clip polygon (%) has no area', v_clip_kind
      USING HINT = 'Pass a polygon as clip, e.g. the union of the parcel polygons.', ERRCODE = 'invalid_parameter_value';
  END IF;

  -- sites: the distinct snapped address points
  IF to_regclass('pg_temp._ppc_vor_site') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_site; END IF;
  CREATE TEMPORARY TABLE _ppc_vor_site ON COMMIT DROP AS
    SELECT pg_catalog.min(p.parcel_id COLLATE "C") AS parcel_id, pg_catalog.count(DISTINCT p.parcel_id)::integer AS n_parcels,
           pg_catalog.array_agg(DISTINCT p.parcel_id COLLATE "C" ORDER BY p.parcel_id COLLATE "C") AS parcel_ids,
           pg_catalog.array_agg(DISTINCT p.pc COLLATE "C" ORDER BY p.pc COLLATE "C") AS postcodes,
           ST_GeomFromEWKB(p.k) AS geom
    FROM (SELECT q.parcel_id, ST_AsEWKB(ST_SnapToGrid(q.geom, snap)) AS k, u.pc
          FROM _ppc_vor_parcel q CROSS JOIN LATERAL pg_catalog.unnest(q.postcodes) u(pc)) p
    GROUP BY p.k;
  CREATE INDEX ON _ppc_vor_site USING gist (geom);
  ANALYZE _ppc_vor_site;
  SELECT pg_catalog.count(*) INTO v_sites FROM _ppc_vor_site;

  -- the cells, matched to their sites (each site lies inside its own cell only)
  SELECT ST_Envelope(ST_Collect(ST_Envelope(v_clip), ST_Envelope(ST_Collect(s.geom)))) INTO v_env FROM _ppc_vor_site s;
  v_env := ST_SetSRID(ST_Expand(v_env, greatest(ST_XMax(v_env) - ST_XMin(v_env), ST_YMax(v_env) - ST_YMin(v_env)) * 0.1 + 1),
                      v_srid);
  IF to_regclass('pg_temp._ppc_vor_cell') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_cell; END IF;
  IF v_sites = 1 THEN
    CREATE TEMPORARY TABLE _ppc_vor_cell ON COMMIT DROP AS SELECT v_env AS geom;
  ELSE
    CREATE TEMPORARY TABLE _ppc_vor_cell ON COMMIT DROP AS
      SELECT d.geom FROM ST_Dump((SELECT ST_VoronoiPolygons(ST_Collect(s.geom), 0, v_env) FROM _ppc_vor_site s)) d;
  END IF;
  IF to_regclass('pg_temp._ppc_vor_face') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_face; END IF;
  CREATE TEMPORARY TABLE _ppc_vor_face ON COMMIT DROP AS
    SELECT s.parcel_id, s.postcodes, s.n_parcels, c.geom
    FROM _ppc_vor_cell c JOIN _ppc_vor_site s ON ST_Intersects(c.geom, s.geom);
  IF (SELECT pg_catalog.count(*) FROM _ppc_vor_face) <> v_sites
     OR (SELECT pg_catalog.count(DISTINCT f.parcel_id) FROM _ppc_vor_face f) <> v_sites THEN
    RAISE EXCEPTION 'ppc: internal error: % Voronoi cells for % sites', (SELECT pg_catalog.count(*) FROM _ppc_vor_face), v_sites
      USING HINT = 'Please report this with the input.', ERRCODE = 'internal_error';
  END IF;
  ALTER TABLE _ppc_vor_face RENAME TO _ppc_vor_match;
  -- clipped; face ids in parcel id order, region ids in postcode order
  CREATE TEMPORARY TABLE _ppc_vor_face ON COMMIT DROP AS
    SELECT (row_number() OVER (ORDER BY x.parcel_id COLLATE "C"))::integer AS face_id,
           (pg_catalog.dense_rank() OVER (ORDER BY pg_catalog.array_to_string(x.postcodes, ',') COLLATE "C"))::integer AS region_id,
           x.parcel_id, x.postcodes, x.n_parcels, x.geom
    FROM (SELECT m.parcel_id, m.postcodes, m.n_parcels,
                 CASE WHEN ST_Covers(v_clip, m.geom) THEN m.geom
                      ELSE ST_CollectionExtract(ST_Intersection(m.geom, v_clip), 3) END AS geom
          FROM _ppc_vor_match m) x
    WHERE NOT ST_IsEmpty(x.geom) AND ST_Area(x.geom) > 0;
  DROP TABLE _ppc_vor_match;
  CREATE INDEX ON _ppc_vor_face USING gist (geom);
  ANALYZE _ppc_vor_face;

  -- edges: the shared cell boundaries, then what is left of each cell's
  -- boundary (towards the outside, face 0); left/right by a probe point
  -- just left of the middle of the first segment
  IF to_regclass('pg_temp._ppc_vor_edge') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_edge; END IF;
  CREATE TEMPORARY TABLE _ppc_vor_edge ON COMMIT DROP AS
    SELECT a.face_id AS a, b.face_id AS b, ST_RemoveRepeatedPoints(d.geom) AS geom
    FROM _ppc_vor_face a JOIN _ppc_vor_face b ON a.face_id < b.face_id AND a.geom && b.geom,
         ST_Dump(ST_LineMerge(ST_CollectionExtract(ST_Intersection(a.geom, b.geom), 2))) d
    WHERE ST_Length(d.geom) > 1e-6;
  INSERT INTO _ppc_vor_edge
    SELECT f.face_id, 0, ST_RemoveRepeatedPoints(d.geom)
    FROM _ppc_vor_face f
    LEFT JOIN (SELECT x.face_id, ST_Collect(x.geom) AS g
               FROM (SELECT e.a AS face_id, e.geom FROM _ppc_vor_edge e
                     UNION ALL SELECT e.b, e.geom FROM _ppc_vor_edge e) x
               GROUP BY x.face_id) s ON s.face_id = f.face_id,
    ST_Dump(ST_LineMerge(ST_CollectionExtract(
      CASE WHEN s.g IS NULL THEN ST_Boundary(f.geom) ELSE ST_Difference(ST_Boundary(f.geom), s.g) END, 2))) d
    WHERE ST_Length(d.geom) > 1e-6;

  -- regions: the cells merged per postcode
  IF to_regclass('pg_temp._ppc_vor_region') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_region; END IF;
  CREATE TEMPORARY TABLE _ppc_vor_region ON COMMIT DROP AS
    SELECT f.region_id, f.postcodes, pg_catalog.count(*)::integer AS n, ST_Multi(ST_Union(f.geom)) AS geom
    FROM _ppc_vor_face f GROUP BY f.region_id, f.postcodes;

  -- store: replace the caller's older map of that name in this transaction
  -- (_ppc_store_map writes as the extension's owner: the rows are made
  -- here, with the caller's privileges, and passed as arrays)
  PERFORM _ppc_store_map(map_name, v_srid, '', parcels::text,
    pg_catalog.jsonb_build_object('method', 'voronoi', 'parcel_id_column', parcel_id_column,
                       'location_column', location_column, 'postcode_column', postcode_column, 'snap', snap,
                       'clip', v_clip_kind, 'clip_area', ST_Area(v_clip)),
    pg_catalog.jsonb_build_object(
      'parcels', v_n,
      'parcels_with_postcode', (SELECT pg_catalog.count(*) FROM _ppc_vor_parcel p WHERE p.postcodes IS NOT NULL),
      'sites', v_sites,
      'parcels_sharing_a_point', (SELECT coalesce(sum(s.n_parcels), 0) FROM _ppc_vor_site s WHERE s.n_parcels > 1),
      'sites_outside_clip', (SELECT pg_catalog.count(*) FROM _ppc_vor_site s WHERE NOT ST_Intersects(s.geom, v_clip)),
      'cells_outside_clip', v_sites - (SELECT pg_catalog.count(*) FROM _ppc_vor_face),
      'faces', (SELECT pg_catalog.count(*) FROM _ppc_vor_face),
      'edges', (SELECT pg_catalog.count(*) FROM _ppc_vor_edge),
      'regions', (SELECT pg_catalog.count(*) FROM _ppc_vor_region),
      'regions_with_several_parts', (SELECT pg_catalog.count(*) FROM _ppc_vor_region r WHERE ST_NumGeometries(r.geom) > 1),
      'map_q', 1.0,
      'seconds_build', extract(epoch FROM clock_timestamp() - t0)),
    1.0,
    (SELECT pg_catalog.array_agg(ROW(map_name, f.face_id, f.parcel_id, f.face_id, 'addressed', f.postcodes, 0, 1.0,
                                     ST_Area(f.geom), f.region_id, f.geom)::ppc.map_face ORDER BY f.face_id)
     FROM _ppc_vor_face f),
    (SELECT pg_catalog.array_agg(ROW(map_name, x.edge_id, x.l, x.r, 'boundary', x.geom)::ppc.map_edge ORDER BY x.edge_id)
     FROM (
      SELECT row_number() OVER (ORDER BY e.a, e.b, ST_AsEWKB(e.geom))::integer AS edge_id, lr.l, lr.r, e.geom
      FROM _ppc_vor_edge e
      CROSS JOIN LATERAL (
        SELECT ST_PointN(e.geom, 1) AS p0, ST_PointN(e.geom, 2) AS p1) s
      CROSS JOIN LATERAL (
        SELECT ST_SetSRID(ST_MakePoint(
                 (ST_X(s.p0) + ST_X(s.p1)) / 2 - (ST_Y(s.p1) - ST_Y(s.p0)) / ST_Distance(s.p0, s.p1) * least(0.001, ST_Distance(s.p0, s.p1) / 4),
                 (ST_Y(s.p0) + ST_Y(s.p1)) / 2 + (ST_X(s.p1) - ST_X(s.p0)) / ST_Distance(s.p0, s.p1) * least(0.001, ST_Distance(s.p0, s.p1) / 4)),
                 v_srid) AS probe) pr
      CROSS JOIN LATERAL (
        SELECT CASE WHEN ST_Intersects(fa.geom, pr.probe) THEN e.a ELSE e.b END AS l,
               CASE WHEN ST_Intersects(fa.geom, pr.probe) THEN e.b ELSE e.a END AS r
        FROM _ppc_vor_face fa WHERE fa.face_id = e.a) lr) x),
    (SELECT pg_catalog.array_agg(ROW(map_name, r.region_id, pg_catalog.array_to_string(r.postcodes, ','), r.postcodes, r.n,
                                     r.n, 0, ST_NumGeometries(r.geom), 1.0, ST_Area(r.geom), r.geom)::ppc.map_region
                                 ORDER BY r.region_id)
     FROM _ppc_vor_region r),
    (SELECT pg_catalog.array_agg(ROW(map_name, y.kind, y.pid, y.face_id, y.detail, y.geom)::ppc.map_anomaly)
     FROM (
      SELECT 'several_parcels_at_point' AS kind, u.pid, f.face_id,
             pg_catalog.format('%s parcels share this address point; one Voronoi cell serves them all', s.n_parcels) AS detail,
             s.geom
      FROM _ppc_vor_site s CROSS JOIN LATERAL pg_catalog.unnest(s.parcel_ids) u(pid)
      LEFT JOIN _ppc_vor_face f ON f.parcel_id = s.parcel_id
      WHERE s.n_parcels > 1
      UNION ALL
      SELECT 'parcel_outside_clip', u.pid, f.face_id, 'the address point lies outside the clip area', s.geom
      FROM _ppc_vor_site s CROSS JOIN LATERAL pg_catalog.unnest(s.parcel_ids) u(pid)
      LEFT JOIN _ppc_vor_face f ON f.parcel_id = s.parcel_id
      WHERE NOT ST_Intersects(s.geom, v_clip)) y));
  DROP TABLE _ppc_vor_parcel, _ppc_vor_site, _ppc_vor_cell, _ppc_vor_face, _ppc_vor_edge, _ppc_vor_region;
  RAISE NOTICE 'ppc: Voronoi map "%": % address points at % sites -> % regions, stored in ppc.map_region',
    map_name, (SELECT (m.stats->>'parcels_with_postcode') FROM ppc.map m WHERE m.name = map_name), v_sites,
    (SELECT pg_catalog.count(*) FROM ppc.map_region r WHERE r.map = map_name);
  RETURN QUERY
    SELECT g.region_id, g.postcode, g.postcodes, g.n_faces, g.n_addressed, g.n_assigned, g.n_parts, g.q, g.area, g.geom
    FROM ppc.map_region g WHERE g.map = map_name ORDER BY g.region_id;
END
$$;
COMMENT ON FUNCTION ppc_voronoi_map(regclass, geometry, text, name, name, name, float8) IS
'the Voronoi baseline: cells of the address points merged per postcode and clipped, stored as map_name like a ppc map';

-- ==== 90-search-path.sql ====
-- Every function of ppc runs with a fixed search_path: pg_catalog first
-- (a function or operator of the same name and argument types in a
-- writable schema never wins over the built-in one), then the extension's
-- schema and the schema PostGIS lives in, pg_temp last (a temporary table
-- never hides one of ppc's). Callers' search_path cannot redirect the names
-- used inside. Where a name could still resolve to an object in a writable
-- schema (a built-in function taking "any" or a polymorphic type, which a
-- function with exact argument types would beat), ppc's SQL qualifies it
-- with pg_catalog.; test/pgtap/11_hostile_path.sql checks both.
DO $ppc$
DECLARE
  postgis_schema name;
  fn regprocedure;
BEGIN
  SELECT n.nspname INTO postgis_schema
  FROM pg_catalog.pg_extension e JOIN pg_catalog.pg_namespace n ON n.oid = e.extnamespace
  WHERE e.extname = 'postgis';
  FOR fn IN
    SELECT p.oid::regprocedure FROM pg_catalog.pg_proc p
    WHERE p.pronamespace = '@extschema@'::regnamespace
      AND (p.proname LIKE 'ppc\_%' OR p.proname LIKE '\_ppc\_%')
  LOOP
    EXECUTE pg_catalog.format('ALTER FUNCTION %s SET search_path = pg_catalog, %I, %I, pg_temp',
                              fn, '@extschema@', postgis_schema);
  END LOOP;
END
$ppc$;

-- The map writers run without JIT: on a large map their INSERT ... SELECT
-- statements pass PostgreSQL's JIT cost threshold, and compiling them
-- (0.08 s a statement on the 100k town: inlining 0.06 s) saves nothing for
-- a few expressions per row.
ALTER FUNCTION ppc_build_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                             float8, float8, text, text, boolean, boolean, boolean, boolean, geometry, float8, text,
                             text) SET jit = off;
ALTER FUNCTION ppc_voronoi_map(regclass, geometry, text, name, name, name, float8) SET jit = off;

-- ppc_validate's main statement is costed far above the JIT thresholds even
-- on a small map: compiling it took 9 s where running it takes 0.3 s (a
-- 500-parcel town).
ALTER FUNCTION _ppc_validate_rows(text, float8, geometry) SET jit = off;
ALTER FUNCTION ppc_validate(text, float8, geometry) SET jit = off;
ALTER FUNCTION ppc_validate_findings(text, float8, geometry) SET jit = off;
