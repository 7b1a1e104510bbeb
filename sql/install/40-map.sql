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
