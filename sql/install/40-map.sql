-- M3 + M4 (paper sections 2.3, 2.4) and the stored maps.
--
-- A map lives in a schema, as a table does, and is named like one:
-- map_name => 'town' (found through search_path; made in the first schema
-- of search_path the caller may create in, as CREATE TABLE does) or
-- 'postcodes.town_2026', '"Town 2026"'. Its rows are four ordinary tables
-- of its own in that schema, owned by the role that built it:
--   <name>_ppc<id>_faces      the faces after the skeleton split (postcode,
--                             origin, iteration, q, region)
--   <name>_ppc<id>_edges      the edges between them (left/right face)
--   <name>_ppc<id>_regions    one row per postcode region
--   <name>_ppc<id>_anomalies  what the build found odd in the input
-- (<name> clipped to 28 bytes, <id> the build's number). ppc.map holds one
-- row per map: its name, the four tables (regclass), SRID, parameters,
-- statistics and Q; the map's schema and owner are those of its regions
-- table. So PostgreSQL's own rules govern maps: CREATE on the schema to
-- build one, ownership to replace or drop it, SELECT (GRANT) on its tables
-- to read it; no role can write, lock or truncate another role's map.
--
-- A build fills new, bare tables (heap first, then the indexes in bulk,
-- then ANALYZE) and, in the same transaction, points the map's row at
-- them; the old tables are retired (ppc.retired) and dropped later, by a
-- later build or drop of any map or by ppc_vacuum_maps(), once no snapshot
-- that could still see the old row is left (src/pg/owner.c). Lookups
-- running during a rebuild or a drop so never wait for it and never fail.
-- A failed or cancelled build leaves nothing: its tables were made in the
-- caller's transaction.

CREATE SEQUENCE ppc.map_id_seq;

CREATE TABLE ppc.map (
  id bigint PRIMARY KEY,  -- the build's number (ppc.map_id_seq): a rebuild gets a new one
  name text COLLATE "C" NOT NULL CHECK (name <> '' AND octet_length(name) < 64),
  face_table regclass NOT NULL,
  edge_table regclass NOT NULL,
  region_table regclass NOT NULL,  -- its schema and owner are the map's
  anomaly_table regclass NOT NULL,
  srid integer NOT NULL,
  built_at timestamptz NOT NULL DEFAULT now(),
  edges_table text NOT NULL,     -- the build's input tables
  parcels_table text NOT NULL,
  parameters jsonb NOT NULL,
  stats jsonb NOT NULL,
  q float8 NOT NULL,
  rows_changed bigint NOT NULL DEFAULT 0, -- statements that wrote the regions table by hand since the build
  extent geometry          -- the territory the map tiles (the extent argument on the build's snap grid), NULL: none given
);
CREATE INDEX map_name_idx ON ppc.map (name);
CREATE UNIQUE INDEX map_region_table_idx ON ppc.map ((region_table::oid));

-- Tables of replaced or dropped maps, waiting to be dropped: retired_xid
-- is the transaction that retired them.
CREATE TABLE ppc.retired (
  relid regclass PRIMARY KEY,
  map_id bigint NOT NULL,
  map_name text NOT NULL,
  retired_xid xid8 NOT NULL,
  retired_at timestamptz NOT NULL DEFAULT now(),
  note text                -- why the last attempt to drop it did not
);

-- The tables a catalog row names depend on the extension (DROP EXTENSION
-- ppc refuses while maps exist; with CASCADE it drops them), also when the
-- rows come back from pg_restore (src/pg/owner.c).
CREATE FUNCTION _ppc_map_depends() RETURNS trigger AS 'MODULE_PATHNAME', 'ppc_map_depends' LANGUAGE C;
REVOKE ALL ON FUNCTION _ppc_map_depends() FROM PUBLIC;
CREATE TRIGGER map_depends AFTER INSERT OR UPDATE ON ppc.map FOR EACH ROW EXECUTE FUNCTION _ppc_map_depends();
CREATE TRIGGER retired_depends AFTER INSERT ON ppc.retired FOR EACH ROW EXECUTE FUNCTION _ppc_map_depends();

-- pg_dump keeps the catalog (the per-map tables are ordinary tables and are
-- dumped as such; regclass values are dumped as names).
SELECT pg_catalog.pg_extension_config_dump('ppc.map', '');
SELECT pg_catalog.pg_extension_config_dump('ppc.retired', '');
SELECT pg_catalog.pg_extension_config_dump('ppc.map_id_seq', '');

-- Everybody may read the catalog (as everybody may read pg_class); only
-- the extension's owner writes it, through ppc's C functions.
REVOKE ALL ON ppc.map, ppc.retired, ppc.map_id_seq FROM PUBLIC;
GRANT SELECT ON ppc.map, ppc.retired TO PUBLIC;

-- The rows of one map, by the map's number (internal; the tables are read
-- with the caller's privileges).
CREATE TYPE ppc.face_row AS (
  face_id integer, parcel_id text, source_face_id integer, origin text, postcodes text[],
  iteration integer, q float8, area float8, region_id integer, geom geometry);
CREATE TYPE ppc.edge_row AS (edge_id integer, left_face integer, right_face integer, kind text, geom geometry);
CREATE TYPE ppc.region_row AS (
  region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
  n_assigned integer, n_parts integer, q float8, area float8, geom geometry);
CREATE TYPE ppc.anomaly_row AS (kind text, parcel_id text, face_id integer, detail text, geom geometry);

CREATE FUNCTION _ppc_map_rows(map_id bigint, kind text) RETURNS SETOF record
LANGUAGE plpgsql STABLE SECURITY INVOKER AS $$
DECLARE t regclass;
BEGIN
  SELECT CASE kind WHEN 'faces' THEN m.face_table WHEN 'edges' THEN m.edge_table WHEN 'regions' THEN m.region_table
                   WHEN 'anomalies' THEN m.anomaly_table END INTO t
  FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) map_id;
  IF t IS NULL THEN RETURN; END IF;
  RETURN QUERY EXECUTE pg_catalog.format('SELECT %s FROM ONLY %s x',
    CASE kind WHEN 'faces' THEN 'x.face_id, x.parcel_id, x.source_face_id, x.origin, x.postcodes, x.iteration, x.q, x.area, x.region_id, x.geom'
              WHEN 'edges' THEN 'x.edge_id, x.left_face, x.right_face, x.kind, x.geom'
              WHEN 'regions' THEN 'x.region_id, x.postcode, x.postcodes, x.n_faces, x.n_addressed, x.n_assigned, x.n_parts, x.q, x.area, x.geom'
              ELSE 'x.kind, x.parcel_id, x.face_id, x.detail, x.geom' END, t);
END
$$;
CREATE FUNCTION _ppc_map_faces(map_id bigint) RETURNS SETOF ppc.face_row LANGUAGE sql STABLE AS
$$ SELECT * FROM _ppc_map_rows($1, 'faces') AS x(face_id integer, parcel_id text, source_face_id integer,
     origin text, postcodes text[], iteration integer, q float8, area float8, region_id integer, geom geometry) $$;
CREATE FUNCTION _ppc_map_edges(map_id bigint) RETURNS SETOF ppc.edge_row LANGUAGE sql STABLE AS
$$ SELECT * FROM _ppc_map_rows($1, 'edges') AS x(edge_id integer, left_face integer, right_face integer,
     kind text, geom geometry) $$;
CREATE FUNCTION _ppc_map_regions(map_id bigint) RETURNS SETOF ppc.region_row LANGUAGE sql STABLE AS
$$ SELECT * FROM _ppc_map_rows($1, 'regions') AS x(region_id integer, postcode text, postcodes text[],
     n_faces integer, n_addressed integer, n_assigned integer, n_parts integer, q float8, area float8, geom geometry) $$;
CREATE FUNCTION _ppc_map_anomalies(map_id bigint) RETURNS SETOF ppc.anomaly_row LANGUAGE sql STABLE AS
$$ SELECT * FROM _ppc_map_rows($1, 'anomalies') AS x(kind text, parcel_id text, face_id integer,
     detail text, geom geometry) $$;

-- Map names (src/pg/owner.c): the map a name means for the caller (its
-- search_path for an unqualified name), as its number or as a qualified
-- name; and where a new map of that name would go. These run with the
-- caller's search_path (they are the only functions of ppc that do):
-- ppc's functions that take a map name call them first.
-- (_ppc_map_id is VOLATILE only so that the planner never calls it early
-- to estimate a condition, with an older snapshot than the statement's.)
CREATE FUNCTION _ppc_map_id(map_name text) RETURNS bigint
AS 'MODULE_PATHNAME', 'ppc_map_id' LANGUAGE C VOLATILE PARALLEL SAFE;
CREATE FUNCTION _ppc_qualify_map(map_name text) RETURNS text
AS 'MODULE_PATHNAME', 'ppc_qualify_map' LANGUAGE C STABLE PARALLEL SAFE;
CREATE FUNCTION _ppc_qualify_new_map(map_name text) RETURNS text
AS 'MODULE_PATHNAME', 'ppc_qualify_new_map' LANGUAGE C STABLE PARALLEL SAFE;
-- (and whether the caller may make or replace that map: the error a build
-- would give when it stores, before the build's work)
CREATE FUNCTION _ppc_check_new_map(map_name text) RETURNS text
AS 'MODULE_PATHNAME', 'ppc_check_new_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- The rows of a map, for ad-hoc SQL (the tables themselves are in
-- ppc.maps: face_table, edge_table, region_table, anomaly_table).
CREATE FUNCTION ppc_map_faces(map_name text DEFAULT 'default') RETURNS SETOF ppc.face_row
LANGUAGE sql STABLE AS $$ SELECT * FROM @extschema@._ppc_map_faces(@extschema@._ppc_map_id($1)) $$;
CREATE FUNCTION ppc_map_edges(map_name text DEFAULT 'default') RETURNS SETOF ppc.edge_row
LANGUAGE sql STABLE AS $$ SELECT * FROM @extschema@._ppc_map_edges(@extschema@._ppc_map_id($1)) $$;
CREATE FUNCTION ppc_map_regions(map_name text DEFAULT 'default') RETURNS SETOF ppc.region_row
LANGUAGE sql STABLE AS $$ SELECT * FROM @extschema@._ppc_map_regions(@extschema@._ppc_map_id($1)) $$;
CREATE FUNCTION ppc_map_anomalies(map_name text DEFAULT 'default') RETURNS SETOF ppc.anomaly_row
LANGUAGE sql STABLE AS $$ SELECT * FROM @extschema@._ppc_map_anomalies(@extschema@._ppc_map_id($1)) $$;

-- The table that holds one kind of a map's rows ('faces', 'edges',
-- 'regions', 'anomalies'), e.g. to GRANT SELECT on it or for ad-hoc SQL.
-- A rebuild makes new tables (and keeps their GRANTs).
CREATE FUNCTION ppc_map_table(map_name text, kind text) RETURNS regclass
LANGUAGE plpgsql STABLE AS $$
DECLARE t regclass;
BEGIN
  IF kind IS NULL OR NOT (kind OPERATOR(pg_catalog.=) ANY (ARRAY['faces', 'edges', 'regions', 'anomalies'])) THEN
    RAISE EXCEPTION 'ppc: kind must be ''faces'', ''edges'', ''regions'' or ''anomalies'', got %', pg_catalog.quote_nullable(kind)
      USING HINT = 'A map keeps each kind of row in a table of its own.', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT CASE WHEN kind OPERATOR(pg_catalog.=) 'faces' THEN m.face_table
              WHEN kind OPERATOR(pg_catalog.=) 'edges' THEN m.edge_table
              WHEN kind OPERATOR(pg_catalog.=) 'regions' THEN m.region_table ELSE m.anomaly_table END INTO t
  FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) @extschema@._ppc_map_id(map_name);
  RETURN t;
END
$$;

-- The maps the caller may read (SELECT on the regions table and USAGE on
-- its schema), with schema and owner.
CREATE VIEW ppc.maps WITH (security_invoker = true) AS
  SELECT m.name, n.nspname AS schema, pg_catalog.quote_ident(n.nspname) OPERATOR(pg_catalog.||) '.'
           OPERATOR(pg_catalog.||) pg_catalog.quote_ident(m.name) AS qualified_name,
         r.rolname AS owner, c.relowner AS owner_oid, m.srid, m.built_at, m.edges_table, m.parcels_table,
         m.q, m.rows_changed, m.parameters, m.stats, m.extent, m.id,
         m.face_table, m.edge_table, m.region_table, m.anomaly_table
  FROM ppc.map m
  JOIN pg_catalog.pg_class c ON c.oid OPERATOR(pg_catalog.=) m.region_table::oid
  JOIN pg_catalog.pg_namespace n ON n.oid OPERATOR(pg_catalog.=) c.relnamespace
  LEFT JOIN pg_catalog.pg_roles r ON r.oid OPERATOR(pg_catalog.=) c.relowner
  WHERE pg_catalog.has_schema_privilege(n.oid, 'USAGE') AND pg_catalog.has_table_privilege(c.oid, 'SELECT');
GRANT SELECT ON ppc.maps TO PUBLIC;

-- The rows of every map the caller may read, for ad-hoc SQL over a few
-- maps: map is the map's name without schema. A filter on map reaches
-- only that map's tables; anything large is better read from the map's
-- own tables (ppc.maps) or ppc_map_faces(map_name) and the like.
CREATE VIEW ppc.map_face WITH (security_invoker = true) AS
  SELECT v.name AS map, f.* FROM ppc.maps v CROSS JOIN LATERAL _ppc_map_faces(v.id) f;
CREATE VIEW ppc.map_edge WITH (security_invoker = true) AS
  SELECT v.name AS map, e.* FROM ppc.maps v CROSS JOIN LATERAL _ppc_map_edges(v.id) e;
CREATE VIEW ppc.map_region WITH (security_invoker = true) AS
  SELECT v.name AS map, g.* FROM ppc.maps v CROSS JOIN LATERAL _ppc_map_regions(v.id) g;
CREATE VIEW ppc.map_anomaly WITH (security_invoker = true) AS
  SELECT v.name AS map, a.* FROM ppc.maps v CROSS JOIN LATERAL _ppc_map_anomalies(v.id) a;
GRANT SELECT ON ppc.map_face, ppc.map_edge, ppc.map_region, ppc.map_anomaly TO PUBLIC;

-- A statement that writes a map's regions table other than ppc itself (by
-- hand, by its owner) counts in the map's row (rows_changed), so that the
-- cached locators of ppc_locate_many see the change (src/pg/locate.c).
-- A trigger of every regions table; executable by everybody because every
-- map's owner creates it on its table (it does nothing but that count).
CREATE FUNCTION _ppc_region_rows_changed() RETURNS trigger
AS 'MODULE_PATHNAME', 'ppc_region_rows_changed' LANGUAGE C;

-- The rows of the build being stored (src/pg/build_map.c): value-per-call
-- functions over this backend's pending build, called by ppc_build_map in
-- INSERT ... SELECT into the map's new tables (in a target list they stream
-- into INSERT without being materialized). Executable by everybody: they
-- give only the caller's own build, and only while ppc_build_map stores it.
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

-- Stores a map made in SQL from arrays of rows (the tests' hand-made maps;
-- ppc_voronoi_map until 0.2.0), owned by the caller and replacing the
-- caller's map of that name (src/pg/owner.c).
-- map_name is qualified (_ppc_qualify_new_map).
CREATE FUNCTION _ppc_store_map(
  map_name text, srid integer, edges_table text, parcels_table text, parameters jsonb, stats jsonb, q float8,
  faces ppc.face_row[], edges ppc.edge_row[], regions ppc.region_row[], anomalies ppc.anomaly_row[])
RETURNS void
AS 'MODULE_PATHNAME', 'ppc_store_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- Drops the retired tables no snapshot can see any more (and forgets maps
-- whose tables were dropped by hand); returns how many tables it dropped.
-- Builds and drops of maps do this too, for a bounded number of tables.
CREATE FUNCTION ppc_vacuum_maps() RETURNS integer
AS 'MODULE_PATHNAME', 'ppc_vacuum_maps' LANGUAGE C VOLATILE PARALLEL UNSAFE;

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
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore', unreachable text DEFAULT 'nearest',
  connect_parts boolean DEFAULT false, buildings regclass DEFAULT NULL, building_tolerance float8 DEFAULT 0.05,
  infrastructure text DEFAULT 'codes')
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_build_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;
COMMENT ON FUNCTION ppc_build_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                                  float8, float8, text, text, boolean, boolean, boolean, boolean, geometry, float8, text,
                                  text, boolean, regclass, float8, text) IS
'M1-M4: builds the planar partition postal code map, stores it as map_name in the ppc schema and returns its regions';

-- ppc_voronoi_map's build (70-evaluate.sql): ppc_build_map's arguments on
-- the Voronoi cells' lines and the address parcels, then the map's
-- parameters, its counts and the name of the user's parcels table. The
-- pieces of cells without their site take the nearest site's postcodes
-- (src/core/voronoi_cells.h).
CREATE FUNCTION _ppc_build_voronoi_map(
  edges regclass, parcels regclass, map_name text,
  edge_geom_column name, parcel_id_column name, location_column name, culture_column name,
  postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[],
  steiner_spacing float8, false2_max_area float8, junctions text, branches text,
  branches_at_postcode_boundaries_only boolean, skeletonize boolean, two_phase boolean, split_multi boolean,
  extent geometry, gap_area float8, stray_points text, unreachable text,
  parameters jsonb, stats jsonb, parcels_table text)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_build_voronoi_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- Drops a stored map of the caller's (true: it existed). A map that does
-- not exist is an error, as for DROP TABLE; with if_exists, false. Its
-- tables are retired and dropped by the next build, drop or
-- ppc_vacuum_maps() once nothing can read them any more.
CREATE FUNCTION ppc_drop_map(map_name text, if_exists boolean DEFAULT false) RETURNS boolean
AS 'MODULE_PATHNAME', 'ppc_drop_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- ---- reverse geocoding (src/pg/locate.c) ----
--
-- The lookups resolve the map once per call (the catalog row gives its
-- SRID and tables) and run one prepared plan per table, kept for the
-- session. They read the map's tables with the caller's privileges.

CREATE TYPE ppc_location AS (
  postcode text, postcodes text[], parcel_id text, face_id integer, origin text, q float8, region_q float8);

-- The point in the map's SRID, transformed when it has another SRID; an
-- error when it has none or is not a point. (Called by the lookups only
-- when the point is not already a point in the map's SRID.)
CREATE FUNCTION _ppc_map_point(point geometry, s integer, map_name text) RETURNS geometry
LANGUAGE plpgsql STABLE PARALLEL SAFE AS $$
BEGIN
  IF point IS NULL THEN RETURN NULL; END IF;
  IF GeometryType(point) OPERATOR(pg_catalog.<>) 'POINT' THEN
    RAISE EXCEPTION 'ppc: the point is a %, not a point', GeometryType(point)
      USING HINT = 'Pass a point, e.g. ST_PointOnSurface(geom).', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF ST_SRID(point) OPERATOR(pg_catalog.=) s THEN RETURN point; END IF;
  IF ST_SRID(point) OPERATOR(pg_catalog.=) 0 THEN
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
-- outside the map gives NULL.
CREATE FUNCTION ppc_locate(point geometry, map_name text DEFAULT 'default') RETURNS ppc_location
AS 'MODULE_PATHNAME', 'ppc_locate' LANGUAGE C STABLE PARALLEL SAFE;

-- The postcode(s) at a point, joined with ',' (NULL outside the map); on a
-- boundary, the region with the lowest region_id.
CREATE FUNCTION ppc_postcode(point geometry, map_name text DEFAULT 'default') RETURNS text
AS 'MODULE_PATHNAME', 'ppc_postcode' LANGUAGE C STABLE PARALLEL SAFE;

-- Batch reverse geocoding: one row per input point, in input order. The
-- points are answered in C by a grid over the map's region rings, built on
-- the first call for a map and kept in the backend until the map changes
-- (src/pg/locate.c); the same answers as a GiST search per point: a point
-- on a boundary gets the lowest region_id it touches, a point outside the
-- map (or NULL, or empty) NULL. map_name is qualified here.
CREATE FUNCTION _ppc_locate_xy(map_name text, xs float8[], ys float8[])
RETURNS TABLE(ord integer, postcode text, region_id integer)
AS 'MODULE_PATHNAME', 'ppc_locate_xy' LANGUAGE C STABLE PARALLEL RESTRICTED;

CREATE FUNCTION _ppc_locate_many(points geometry[], map_name text)
RETURNS TABLE(ord integer, postcode text, region_id integer)
LANGUAGE plpgsql STABLE PARALLEL RESTRICTED AS $$
DECLARE
  s integer;
  bad bigint;
  xs float8[];
  ys float8[];
BEGIN
  SELECT m.srid INTO s FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) _ppc_map_id(map_name);
  SELECT u.o INTO bad FROM pg_catalog.unnest(points) WITH ORDINALITY AS u(g, o)
  WHERE u.g IS NOT NULL AND ST_GeometryType(u.g) <> 'ST_Point' LIMIT 1;
  IF FOUND THEN
    RAISE EXCEPTION 'ppc: element % of points is a %, not a point', bad,
                    (SELECT ST_GeometryType(u.g) FROM pg_catalog.unnest(points) WITH ORDINALITY AS u(g, o) WHERE u.o = bad)
      USING HINT = 'Pass points, e.g. ST_PointOnSurface(geom).', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT pg_catalog.array_agg(ST_X(q.p) ORDER BY q.o), pg_catalog.array_agg(ST_Y(q.p) ORDER BY q.o) INTO xs, ys
  FROM (SELECT u.o, CASE WHEN ST_SRID(u.g) = s THEN u.g ELSE _ppc_map_point(u.g, s, map_name) END AS p
        FROM pg_catalog.unnest(points) WITH ORDINALITY AS u(g, o)) q;
  RETURN QUERY SELECT * FROM _ppc_locate_xy(map_name, coalesce(xs, '{}'), coalesce(ys, '{}'));
END
$$;

CREATE FUNCTION ppc_locate_many(points geometry[], map_name text DEFAULT 'default')
RETURNS TABLE(ord integer, postcode text, region_id integer)
LANGUAGE sql STABLE PARALLEL RESTRICTED AS
$$ SELECT * FROM @extschema@._ppc_locate_many($1, @extschema@._ppc_qualify_map($2)) $$;

-- ---- geocoding ----

-- The regions of a postcode and a point inside each (a region with several
-- postcodes is found by any of them).
CREATE FUNCTION ppc_geocode(postcode text, map_name text DEFAULT 'default')
RETURNS TABLE(region_id integer, postcodes text[], n_parts integer, q float8, point geometry, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_geocode' LANGUAGE C STABLE PARALLEL SAFE;

-- ---- coarser maps (paper section 5.2): 5- and 4-position postcodes ----
--
-- ppc_coarse_regions(map_name, positions, tolerance): the map dissolved on
-- the postcodes' first `positions` characters.
--
-- tolerance 0 (the default): per coarse code the union of the regions with
-- a postcode of that code (a region with postcodes of two codes is in
-- both); nothing simplified.
--
-- tolerance > 0: a generalized map (paper Figure 17). Every face takes the
-- code of its region (the smallest, if its postcodes have several; faces
-- without postcode the code NULL, a row of their own). The boundary between
-- two codes is taken from the map's edges, merged into chains from node to
-- node (nodes: where three or more codes meet, or where a chain closes),
-- and each chain is simplified once, by Douglas-Peucker within `tolerance`
-- m, with its ends fixed; both neighbours then share that one simplified
-- chain, so there is no gap or overlap. A simplification is kept only if
-- the chain stays simple, meets no other chain but at ends both share, and
-- sweeps no other chain across (no chain lies in the area between the
-- chain and its simplification); otherwise the chain stays as it was, and
-- the check is repeated until every chain passes. The map's outline (the
-- chains along its outside) is never moved, so the coarse map tiles exactly
-- what the map tiles. The chains are polygonized together and each area
-- takes the code on its side of its chains (docs/coarse.md). n_parts counts
-- a code's polygons (parts beyond the first are exclaves), n_enclaves its
-- holes (areas of other codes inside it).

CREATE FUNCTION _ppc_coarse_regions(map_name text, positions integer, tolerance float8)
RETURNS TABLE(postcode text, n_regions integer, n_parts integer, n_enclaves integer, geom geometry)
LANGUAGE plpgsql VOLATILE AS $$
DECLARE
  m record;
  t0 timestamptz := pg_catalog.clock_timestamp();
  n_bad bigint;
  rounds integer := 0;
  n_chains bigint;
  n_tried bigint;
  n_kept bigint;
  v_before bigint;
  v_after bigint;
BEGIN
  IF positions IS NULL OR positions < 1 OR positions > 6 THEN
    RAISE EXCEPTION 'ppc: positions must be between 1 and 6, got %', positions
      USING HINT = 'Dutch postcodes: 6 = 2628BX, 5 = 2628B, 4 = 2628.', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF tolerance IS NULL OR NOT (tolerance >= 0) OR tolerance IN ('Infinity'::float8, 'NaN'::float8) THEN
    RAISE EXCEPTION 'ppc: tolerance must be 0 or a positive number of metres, got %', tolerance
      USING HINT = 'How far a simplified boundary may move, e.g. 5; 0 simplifies nothing.', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF tolerance = 0 THEN
    RETURN QUERY
      SELECT u.code, u.n, ST_NumGeometries(u.g),
             (SELECT coalesce(pg_catalog.sum(ST_NumInteriorRings(d.geom)), 0)::integer FROM ST_Dump(u.g) d), u.g
      FROM (SELECT left(pc, positions) AS code, pg_catalog.count(DISTINCT g.region_id)::integer AS n, ST_Multi(ST_Union(g.geom)) AS g
              FROM _ppc_map_regions(_ppc_map_id(map_name)) g, pg_catalog.unnest(g.postcodes) pc
             GROUP BY left(pc, positions)) u
      ORDER BY 1;
    RETURN;
  END IF;

  SELECT mp.id, mp.face_table, mp.edge_table, mp.region_table INTO m
    FROM ppc.map mp WHERE mp.id = _ppc_map_id(map_name);
  IF m.face_table IS NULL OR m.edge_table IS NULL OR m.region_table IS NULL THEN
    RAISE EXCEPTION 'ppc: map % has no tables', pg_catalog.quote_literal(map_name)
      USING HINT = 'Rebuild it with ppc_build_map.', ERRCODE = 'undefined_object';
  END IF;
  IF to_regclass('pg_temp._ppc_cc_face') IS NOT NULL THEN DROP TABLE pg_temp._ppc_cc_face; END IF;
  IF to_regclass('pg_temp._ppc_cc_edge') IS NOT NULL THEN DROP TABLE pg_temp._ppc_cc_edge; END IF;
  IF to_regclass('pg_temp._ppc_cc_chain') IS NOT NULL THEN DROP TABLE pg_temp._ppc_cc_chain; END IF;

  -- each face's code: its region's smallest, '' without postcode (shown as NULL)
  EXECUTE pg_catalog.format($q$
    CREATE TEMP TABLE _ppc_cc_face AS
      SELECT f.face_id, f.region_id,
             coalesce((SELECT pg_catalog.min(left(pc, %s)) FROM pg_catalog.unnest(r.postcodes) pc), '') AS code
        FROM %s f LEFT JOIN %s r ON r.region_id = f.region_id$q$, positions, m.face_table, m.region_table);
  CREATE UNIQUE INDEX ON pg_temp._ppc_cc_face (face_id);
  ANALYZE pg_temp._ppc_cc_face;
  -- the edges between two codes (the outside, face 0, has the code NULL)
  EXECUTE pg_catalog.format($q$
    CREATE TEMP TABLE _ppc_cc_edge AS
      SELECT e.edge_id, e.geom, l.code AS lcode, r.code AS rcode
        FROM %s e LEFT JOIN pg_temp._ppc_cc_face l ON l.face_id = e.left_face
                  LEFT JOIN pg_temp._ppc_cc_face r ON r.face_id = e.right_face
       WHERE l.code IS DISTINCT FROM r.code$q$, m.edge_table);
  IF EXISTS (SELECT 1 FROM pg_temp._ppc_cc_edge x
              WHERE x.geom IS NULL OR ST_GeometryType(x.geom) <> 'ST_LineString' OR ST_NPoints(x.geom) < 2) THEN
    RAISE EXCEPTION 'ppc: map % has an edge that is NULL or not a LINESTRING', pg_catalog.quote_literal(map_name)
      USING HINT = 'Its tables were changed after the build; rebuild it with ppc_build_map.', ERRCODE = 'data_corrupted';
  END IF;
  -- chains from node to node (ST_LineMerge joins two lines only where no
  -- third meets them: at such a point the same two codes are on both sides)
  CREATE TEMP TABLE _ppc_cc_chain AS
    SELECT (pg_catalog.row_number() OVER (ORDER BY ST_X(ST_StartPoint(d.geom)), ST_Y(ST_StartPoint(d.geom)),
                                        ST_X(ST_EndPoint(d.geom)), ST_Y(ST_EndPoint(d.geom)), ST_AsBinary(d.geom)))::integer AS chain_id,
           d.geom AS orig, d.geom AS simp, NULL::text AS code_a, NULL::text AS code_b, false AS outline, false AS simplified
      FROM ST_Dump(ST_LineMerge((SELECT ST_Collect(x.geom ORDER BY x.edge_id) FROM pg_temp._ppc_cc_edge x))) d;
  CREATE INDEX ON pg_temp._ppc_cc_chain USING gist (orig);
  ANALYZE pg_temp._ppc_cc_chain;
  -- a chain's codes on its left (code_a) and right (code_b) as it runs: the
  -- sides of an edge in it (probed inside the edge's first segment; the
  -- map's left_face is on an edge's left), swapped where the edge runs the
  -- other way
  UPDATE pg_temp._ppc_cc_chain c
     SET code_a = CASE WHEN p.forward THEN p.lcode ELSE p.rcode END,
         code_b = CASE WHEN p.forward THEN p.rcode ELSE p.lcode END, outline = (p.lcode IS NULL OR p.rcode IS NULL)
    FROM (SELECT DISTINCT ON (c2.chain_id) c2.chain_id, x.lcode, x.rcode,
                 ST_LineLocatePoint(c2.orig, ST_LineInterpolatePoint(seg, 0.25))
                   < ST_LineLocatePoint(c2.orig, ST_LineInterpolatePoint(seg, 0.75)) AS forward
            FROM pg_temp._ppc_cc_edge x
            CROSS JOIN LATERAL ST_MakeLine(ST_PointN(x.geom, 1), ST_PointN(x.geom, 2)) AS seg
            CROSS JOIN LATERAL ST_LineInterpolatePoint(seg, 0.5) AS probe
            JOIN pg_temp._ppc_cc_chain c2 ON c2.orig && ST_Expand(probe, 1e-6) AND ST_DWithin(c2.orig, probe, 1e-6)
           ORDER BY c2.chain_id, x.edge_id) p
   WHERE p.chain_id = c.chain_id;
  SELECT pg_catalog.count(*), coalesce(pg_catalog.sum(ST_NPoints(c.orig)), 0) INTO n_chains, v_before FROM pg_temp._ppc_cc_chain c;
  IF EXISTS (SELECT 1 FROM pg_temp._ppc_cc_chain c WHERE c.code_a IS NULL AND c.code_b IS NULL) THEN
    RAISE EXCEPTION 'ppc: map % could not be dissolved: a boundary chain has no face on either side', pg_catalog.quote_literal(map_name)
      USING HINT = 'Its edges do not fit its faces; ppc_validate lists what is wrong.', ERRCODE = 'data_corrupted';
  END IF;

  -- simplify every inner chain once, ends fixed; a closed chain keeps at least a triangle
  UPDATE pg_temp._ppc_cc_chain c SET simp = s.g, simplified = true
    FROM (SELECT c2.chain_id, ST_Simplify(c2.orig, tolerance) AS g FROM pg_temp._ppc_cc_chain c2 WHERE NOT c2.outline) s
   WHERE s.chain_id = c.chain_id AND s.g IS NOT NULL AND ST_NPoints(s.g) < ST_NPoints(c.orig)
     AND (NOT ST_IsClosed(c.orig) OR ST_NPoints(s.g) >= 4);
  SELECT pg_catalog.count(*) INTO n_tried FROM pg_temp._ppc_cc_chain c WHERE c.simplified;
  CREATE INDEX ON pg_temp._ppc_cc_chain USING gist (simp);
  ANALYZE pg_temp._ppc_cc_chain;
  -- keep a simplification only where it changes no topology
  LOOP
    rounds := rounds + 1;
    -- (three joins rather than one condition with OR: each becomes a join
    -- on the GiST index; as subplans under OR they took 10 times as long)
    UPDATE pg_temp._ppc_cc_chain c SET simp = c.orig, simplified = false
     WHERE c.chain_id IN (
           SELECT c1.chain_id FROM pg_temp._ppc_cc_chain c1 WHERE c1.simplified AND NOT ST_IsSimple(c1.simp)
           UNION
           SELECT c1.chain_id FROM pg_temp._ppc_cc_chain c1
             JOIN pg_temp._ppc_cc_chain o ON o.chain_id <> c1.chain_id AND o.simp && c1.simp
            WHERE c1.simplified AND ST_Intersects(o.simp, c1.simp)
              -- (they may meet only at an end of both: passing through
              -- another chain's end is a change of topology too)
              AND NOT ST_IsEmpty(ST_Difference(ST_Intersection(o.simp, c1.simp),
                                               ST_Intersection(ST_Collect(ST_StartPoint(c1.simp), ST_EndPoint(c1.simp)),
                                                               ST_Collect(ST_StartPoint(o.simp), ST_EndPoint(o.simp)))))
           UNION
           -- (no other chain, as it was or as it is now, inside the area
           -- the chain swept: a chain of the same two nodes the other way
           -- round, an island, a whole group of chains)
           SELECT c1.chain_id FROM pg_temp._ppc_cc_chain c1
            CROSS JOIN LATERAL ST_Dump(ST_Polygonize(ARRAY[ST_Node(ST_Collect(c1.orig, c1.simp))])) sw
             JOIN pg_temp._ppc_cc_chain o ON o.chain_id <> c1.chain_id AND o.orig && sw.geom
            WHERE c1.simplified AND ST_Relate(sw.geom, o.orig, 'T********')
           UNION
           SELECT c1.chain_id FROM pg_temp._ppc_cc_chain c1
            CROSS JOIN LATERAL ST_Dump(ST_Polygonize(ARRAY[ST_Node(ST_Collect(c1.orig, c1.simp))])) sw
             JOIN pg_temp._ppc_cc_chain o ON o.chain_id <> c1.chain_id AND o.simp && sw.geom
            WHERE c1.simplified AND ST_Relate(sw.geom, o.simp, 'T********'));
    GET DIAGNOSTICS n_bad = ROW_COUNT;
    EXIT WHEN n_bad = 0;
  END LOOP;
  SELECT pg_catalog.count(*) FILTER (WHERE c.simplified), coalesce(pg_catalog.sum(ST_NPoints(c.simp)), 0) INTO n_kept, v_after
    FROM pg_temp._ppc_cc_chain c;
  RAISE NOTICE 'ppc: coarse map of % at % positions within % m: % boundary chains, % simplified (% others kept as they were to keep the topology, in % rounds), % -> % vertices%',
               map_name, positions, tolerance, n_chains, n_kept, n_tried - n_kept, rounds, v_before, v_after,
               CASE WHEN current_setting('ppc.report_timings', true) IS DISTINCT FROM 'off'
                    THEN ' in ' || round(date_part('epoch', clock_timestamp() - t0)::numeric, 2) || ' s' ELSE '' END;

  -- the areas the chains enclose, each labelled by the codes on the sides
  -- of its chains (a micrometre left and right of the middle of each
  -- chain's longest segment); every area must get one code
  IF to_regclass('pg_temp._ppc_cc_area') IS NOT NULL THEN DROP TABLE pg_temp._ppc_cc_area; END IF;
  CREATE TEMP TABLE _ppc_cc_area AS
    SELECT (pg_catalog.row_number() OVER ())::integer AS area_id, d.geom, NULL::text AS code
      FROM ST_Dump(ST_Polygonize(ARRAY(SELECT c.simp FROM pg_temp._ppc_cc_chain c ORDER BY c.chain_id))) d;
  CREATE INDEX ON pg_temp._ppc_cc_area USING gist (geom);
  ANALYZE pg_temp._ppc_cc_area;
  WITH seg AS (
    SELECT c.chain_id, c.code_a, c.code_b, ls.g
      FROM pg_temp._ppc_cc_chain c
      CROSS JOIN LATERAL (SELECT d.geom AS g FROM ST_DumpSegments(c.simp) d
                           ORDER BY ST_Length(d.geom) DESC, d.path LIMIT 1) ls),
  side AS (
    SELECT s.code, ST_SetSRID(ST_MakePoint((q.x1 + q.x2) / 2 + s.k * -(q.y2 - q.y1) / q.len * 1e-6,
                                           (q.y1 + q.y2) / 2 + s.k * (q.x2 - q.x1) / q.len * 1e-6), q.srid) AS pt
      FROM (SELECT seg.*, ST_X(ST_StartPoint(seg.g)) AS x1, ST_Y(ST_StartPoint(seg.g)) AS y1,
                   ST_X(ST_EndPoint(seg.g)) AS x2, ST_Y(ST_EndPoint(seg.g)) AS y2, ST_Length(seg.g) AS len,
                   ST_SRID(seg.g) AS srid FROM seg) q
      CROSS JOIN LATERAL (VALUES (1, q.code_a), (-1, q.code_b)) s(k, code)
     WHERE q.len > 0),
  labelled AS (
    SELECT a.area_id, pg_catalog.min(sd.code) AS code, pg_catalog.count(DISTINCT coalesce(sd.code, '~')) AS n_codes
      FROM pg_temp._ppc_cc_area a JOIN side sd ON a.geom && sd.pt AND ST_Contains(a.geom, sd.pt)
     GROUP BY a.area_id)
  UPDATE pg_temp._ppc_cc_area a SET code = CASE WHEN l.n_codes = 1 THEN coalesce(l.code, '~') ELSE '!' END
    FROM labelled l WHERE l.area_id = a.area_id;
  IF EXISTS (SELECT 1 FROM pg_temp._ppc_cc_area a WHERE a.code IS NULL OR a.code = '!') THEN
    RAISE EXCEPTION 'ppc: the generalized boundaries of map % do not enclose areas of one code each', pg_catalog.quote_literal(map_name)
      USING HINT = 'A smaller tolerance, or tolerance 0 (the exact dissolve); please report this map.', ERRCODE = 'internal_error';
  END IF;

  RETURN QUERY
    SELECT NULLIF(k.code, ''), k.n,
           ST_NumGeometries(a.g),
           (SELECT coalesce(pg_catalog.sum(ST_NumInteriorRings(d.geom)), 0)::integer FROM ST_Dump(a.g) d),
           a.g
      FROM (SELECT f.code, pg_catalog.count(DISTINCT f.region_id)::integer AS n FROM pg_temp._ppc_cc_face f GROUP BY f.code) k
      CROSS JOIN LATERAL (
        SELECT ST_Multi(ST_Union(x.geom ORDER BY x.area_id)) AS g
          FROM pg_temp._ppc_cc_area x WHERE x.code = k.code) a
     ORDER BY k.code = '', k.code;
  DROP TABLE pg_temp._ppc_cc_face, pg_temp._ppc_cc_edge, pg_temp._ppc_cc_chain, pg_temp._ppc_cc_area;
END
$$;
CREATE FUNCTION ppc_coarse_regions(map_name text DEFAULT 'default', positions integer DEFAULT 4, tolerance float8 DEFAULT 0)
RETURNS TABLE(postcode text, n_regions integer, n_parts integer, n_enclaves integer, geom geometry)
LANGUAGE sql VOLATILE AS
$$ SELECT * FROM @extschema@._ppc_coarse_regions(@extschema@._ppc_qualify_map($1), $2, $3) $$;
