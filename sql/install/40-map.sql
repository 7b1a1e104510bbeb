-- M3 + M4 (paper sections 2.3, 2.4) and the stored maps.
--
-- A map is stored under a name: ppc.map (one row: parameters, statistics,
-- Q), ppc.map_face (the faces after the skeleton split, with postcode,
-- origin and iteration), ppc.map_edge (the edges between them) and
-- ppc.map_region (one row per postcode region). Building a map under an
-- existing name replaces it in the same transaction: if the build fails,
-- the old map is still there.

CREATE TABLE ppc.map (
  name text COLLATE "C" PRIMARY KEY CHECK (name <> ''),
  owner name NOT NULL DEFAULT current_user,
  srid integer NOT NULL,
  built_at timestamptz NOT NULL DEFAULT now(),
  edges_table text NOT NULL,
  parcels_table text NOT NULL,
  parameters jsonb NOT NULL,
  stats jsonb NOT NULL,
  q float8 NOT NULL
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
--  * rows name an existing map because their writers, ppc_build_map and
--    ppc_voronoi_map, write the map row and its rows in one transaction,
--    and because the row-level security policies below let every other
--    role insert only rows of an existing map it owns. (The tables' owner
--    and superusers bypass those policies: rows they insert by hand are
--    not checked.)
-- The cascades run as the tables' owner (SECURITY DEFINER), as a foreign
-- key's cascades do: the row-level security of the child tables (which
-- looks the owner up in ppc.map) would hide the rows of a map whose
-- ppc.map row is already gone. Who may delete a map is decided by the
-- policies of ppc.map.
CREATE FUNCTION ppc.map_cascade() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp AS $$
DECLARE t text;
BEGIN
  FOREACH t IN ARRAY ARRAY['map_face', 'map_edge', 'map_region', 'map_anomaly'] LOOP
    IF TG_OP = 'TRUNCATE' THEN
      EXECUTE format('TRUNCATE ppc.%I', t);
    ELSIF TG_OP = 'DELETE' THEN
      EXECUTE format('DELETE FROM ppc.%I WHERE map OPERATOR(pg_catalog.=) $1', t) USING OLD.name;
    ELSIF NEW.name IS DISTINCT FROM OLD.name THEN
      EXECUTE format('UPDATE ppc.%I SET map = $1 WHERE map OPERATOR(pg_catalog.=) $2', t) USING NEW.name, OLD.name;
    END IF;
  END LOOP;
  RETURN NULL;
END
$$;
REVOKE ALL ON FUNCTION ppc.map_cascade() FROM PUBLIC;

CREATE TRIGGER map_delete AFTER DELETE ON ppc.map FOR EACH ROW EXECUTE FUNCTION ppc.map_cascade();
CREATE TRIGGER map_rename AFTER UPDATE OF name ON ppc.map FOR EACH ROW EXECUTE FUNCTION ppc.map_cascade();
CREATE TRIGGER map_truncate AFTER TRUNCATE ON ppc.map FOR EACH STATEMENT EXECUTE FUNCTION ppc.map_cascade();

-- Everybody may read every map and build maps of their own; only a map's
-- owner (or a member of the owner role) may replace or drop it.
GRANT SELECT, INSERT, DELETE ON ppc.map, ppc.map_face, ppc.map_edge, ppc.map_region, ppc.map_anomaly TO PUBLIC;
ALTER TABLE ppc.map ENABLE ROW LEVEL SECURITY;
CREATE POLICY map_read ON ppc.map FOR SELECT USING (true);
CREATE POLICY map_insert ON ppc.map FOR INSERT WITH CHECK (owner = current_user);
CREATE POLICY map_delete ON ppc.map FOR DELETE USING (pg_catalog.pg_has_role(owner, 'MEMBER'));
DO $ppc$
DECLARE t text;
BEGIN
  FOREACH t IN ARRAY ARRAY['map_face', 'map_edge', 'map_region', 'map_anomaly'] LOOP
    EXECUTE format('ALTER TABLE ppc.%I ENABLE ROW LEVEL SECURITY', t);
    EXECUTE format('CREATE POLICY %I ON ppc.%I FOR SELECT USING (true)', t || '_read', t);
    EXECUTE format('CREATE POLICY %I ON ppc.%I FOR INSERT WITH CHECK (EXISTS (SELECT 1 FROM ppc.map m '
                   'WHERE m.name = map AND pg_catalog.pg_has_role(m.owner, ''MEMBER'')))', t || '_insert', t);
    EXECUTE format('CREATE POLICY %I ON ppc.%I FOR DELETE USING (EXISTS (SELECT 1 FROM ppc.map m '
                   'WHERE m.name = map AND pg_catalog.pg_has_role(m.owner, ''MEMBER'')))', t || '_delete', t);
  END LOOP;
END
$ppc$;

-- The build in steps (src/pg/build_map.c): _ppc_build_map_run() runs M1-M4
-- and keeps the result as the backend's pending build, returning its
-- statistics; the _ppc_pending_*() functions return its rows, one per call
-- (called in a target list they stream into INSERT without being
-- materialized); _ppc_pending_release() frees it. A pending build is also
-- freed when its (sub)transaction ends and by the next build.
CREATE FUNCTION _ppc_build_map_run(
  edges regclass, parcels regclass, edge_geom_column name, parcel_id_column name, location_column name,
  culture_column name, postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[],
  steiner_spacing float8, false2_max_area float8, junctions text, branches text,
  branches_at_postcode_boundaries_only boolean, with_triangles boolean, skeletonize boolean, two_phase boolean,
  split_multi boolean, OUT stat text, OUT value float8)
RETURNS SETOF record
AS 'MODULE_PATHNAME', 'ppc_build_map_run' LANGUAGE C VOLATILE PARALLEL UNSAFE;
CREATE FUNCTION _ppc_pending_srid() RETURNS integer
AS 'MODULE_PATHNAME', 'ppc_pending_srid' LANGUAGE C VOLATILE PARALLEL UNSAFE;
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
CREATE FUNCTION _ppc_pending_release() RETURNS void
AS 'MODULE_PATHNAME', 'ppc_pending_release' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- The name a build stores its map under: non-empty, and not a map of
-- another role (the caller may replace only its own maps).
CREATE FUNCTION _ppc_check_new_map_name(map_name text, example text) RETURNS void
LANGUAGE plpgsql STABLE AS $$
BEGIN
  IF map_name IS NULL OR map_name = '' THEN
    RAISE EXCEPTION 'ppc: map_name must be a non-empty text'
      USING HINT = format('Name the map, e.g. map_name => %L.', example), ERRCODE = 'invalid_parameter_value';
  END IF;
  IF EXISTS (SELECT 1 FROM ppc.map m WHERE m.name = map_name AND NOT pg_catalog.pg_has_role(m.owner, 'MEMBER')) THEN
    RAISE EXCEPTION 'ppc: map "%" belongs to another role', map_name
      USING HINT = 'Choose another map_name, or ask its owner to drop it.', ERRCODE = 'insufficient_privilege';
  END IF;
END
$$;

CREATE FUNCTION ppc_build_map(
  edges regclass, parcels regclass, map_name text DEFAULT 'default',
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true, two_phase boolean DEFAULT false, split_multi boolean DEFAULT false)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE
AS $$
DECLARE
  t0 timestamptz := clock_timestamp();
  t1 timestamptz;
  v_stats jsonb;
  v_q float8;
  n_face bigint;
  n_edge bigint;
  n_region bigint;
  n_anomaly bigint;
BEGIN
  PERFORM _ppc_check_new_map_name(map_name, 'amsterdam-2015');
  -- The old map goes first; if the build below fails, the transaction (or
  -- the caller's savepoint) rolls this back and the old map is still there.
  DELETE FROM ppc.map m WHERE m.name = map_name;
  SELECT coalesce(jsonb_object_agg(s.stat, s.value), '{}'), coalesce(max(s.value) FILTER (WHERE s.stat = 'map_q'), 0)
    INTO v_stats, v_q
    FROM _ppc_build_map_run(edges, parcels, edge_geom_column, parcel_id_column, location_column,
                            culture_column, postcode_column, snap, arc_tolerance, infrastructure_codes,
                            steiner_spacing, false2_max_area, junctions, branches,
                            branches_at_postcode_boundaries_only, false, skeletonize, two_phase, split_multi) s;
  t1 := clock_timestamp();
  -- The map row first: the row-level security policies of the other tables
  -- let a role add rows only to an existing map of its own.
  INSERT INTO ppc.map(name, srid, edges_table, parcels_table, parameters, stats, q)
  VALUES (map_name, _ppc_pending_srid(), edges::text, parcels::text,
          jsonb_build_object('edge_geom_column', edge_geom_column, 'parcel_id_column', parcel_id_column,
                             'location_column', location_column, 'culture_column', culture_column,
                             'postcode_column', postcode_column, 'snap', snap, 'arc_tolerance', arc_tolerance,
                             'infrastructure_codes', infrastructure_codes, 'steiner_spacing', steiner_spacing,
                             'false2_max_area', false2_max_area, 'junctions', junctions, 'branches', branches,
                             'branches_at_postcode_boundaries_only', branches_at_postcode_boundaries_only,
                             'skeletonize', skeletonize, 'two_phase', two_phase, 'split_multi', split_multi),
          v_stats || jsonb_build_object('seconds_build', extract(epoch FROM t1 - t0)), v_q);
  -- The rows stream from the pending build: the row function sits in the
  -- target list of a subquery (a value-per-call function there is called
  -- once per row; in FROM it would be materialized first).
  INSERT INTO ppc.map_face(map, face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area,
                           region_id, geom)
  SELECT map_name, (f).id, (f).parcel_id, (f).source_face_id, (f).origin, (f).postcodes, (f).iteration, (f).q,
         (f).area, (f).region, ST_GeomFromEWKB((f).wkb)
  FROM (SELECT _ppc_pending_faces() AS f) x;
  GET DIAGNOSTICS n_face = ROW_COUNT;
  INSERT INTO ppc.map_edge(map, edge_id, left_face, right_face, kind, geom)
  SELECT map_name, (e).id, (e).left_face, (e).right_face, (e).kind, ST_GeomFromEWKB((e).wkb)
  FROM (SELECT _ppc_pending_edges() AS e) x;
  GET DIAGNOSTICS n_edge = ROW_COUNT;
  INSERT INTO ppc.map_region(map, region_id, postcode, postcodes, n_faces, n_addressed, n_assigned, n_parts, q,
                             area, geom)
  SELECT map_name, (g).id, array_to_string((g).postcodes, ','), (g).postcodes, (g).n_faces, (g).n_addressed,
         (g).n_assigned, (g).n_parts, (g).q, (g).area, ST_GeomFromEWKB((g).wkb)
  FROM (SELECT _ppc_pending_regions() AS g) x;
  GET DIAGNOSTICS n_region = ROW_COUNT;
  INSERT INTO ppc.map_anomaly(map, kind, parcel_id, face_id, detail, geom)
  SELECT map_name, (a).kind, (a).parcel_id, (a).face_id, (a).detail, ST_GeomFromEWKB((a).wkb)
  FROM (SELECT _ppc_pending_anomalies() AS a) x;
  GET DIAGNOSTICS n_anomaly = ROW_COUNT;
  PERFORM _ppc_pending_release();
  RAISE NOTICE 'ppc: map "%" stored: % faces, % edges, % regions, % anomalies%', map_name, n_face, n_edge, n_region,
    n_anomaly, CASE WHEN current_setting('ppc.report_timings')::boolean
                    THEN format(' (%s s)', round(extract(epoch FROM clock_timestamp() - t1)::numeric, 2)) ELSE '' END;
  RETURN QUERY
    SELECT g.region_id, g.postcode, g.postcodes, g.n_faces, g.n_addressed, g.n_assigned, g.n_parts, g.q, g.area, g.geom
    FROM ppc.map_region g WHERE g.map = map_name ORDER BY g.region_id;
END
$$;
COMMENT ON FUNCTION ppc_build_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                                  float8, float8, text, text, boolean, boolean, boolean, boolean) IS
'M1-M4: builds the planar partition postal code map, stores it as map_name in the ppc schema and returns its regions';

-- Drops a stored map.
CREATE FUNCTION ppc_drop_map(map_name text) RETURNS boolean
LANGUAGE plpgsql VOLATILE AS $$
DECLARE n integer;
BEGIN
  DELETE FROM ppc.map m WHERE m.name = map_name;
  GET DIAGNOSTICS n = ROW_COUNT;
  RETURN n > 0;
END
$$;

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
  IF ST_SRID(point) = s THEN RETURN point; END IF;
  IF ST_SRID(point) = 0 THEN
    RAISE EXCEPTION 'ppc: the point has no SRID, map "%" is in SRID %', map_name, s
      USING HINT = format('Give the point its SRID, e.g. ST_SetSRID(point, %s).', s), ERRCODE = 'invalid_parameter_value';
  END IF;
  RETURN ST_Transform(point, s);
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
  IF s IS NULL OR ST_SRID(point) <> s THEN point := _ppc_map_point(point, map_name); END IF;
  -- The fence (OFFSET 0) holds only the spatial test, so that the cached
  -- generic plan is the GiST search whatever the statistics: with the map
  -- test inside, before ANALYZE it ANDed in the primary key's entries of the
  -- whole map (1,600 against 7,200 lookups/s on a 10,000-parcel map); and
  -- without a fence the planner may walk the faces in face_id order for
  -- ORDER BY ... LIMIT 1.
  SELECT array_to_string(f.postcodes, ','), f.postcodes, f.parcel_id, f.face_id, f.origin, f.q, g.q INTO r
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
  IF s IS NULL OR ST_SRID(point) <> s THEN point := _ppc_map_point(point, map_name); END IF;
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
  SELECT u.o INTO bad FROM unnest(points) WITH ORDINALITY AS u(g, o)
  WHERE u.g IS NOT NULL AND ST_GeometryType(u.g) <> 'ST_Point' LIMIT 1;
  IF FOUND THEN
    RAISE EXCEPTION 'ppc: element % of points is a %, not a point', bad,
                    (SELECT ST_GeometryType(u.g) FROM unnest(points) WITH ORDINALITY AS u(g, o) WHERE u.o = bad)
      USING HINT = 'Pass points, e.g. ST_PointOnSurface(geom).', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT array_agg(ST_X(q.p) ORDER BY q.o), array_agg(ST_Y(q.p) ORDER BY q.o) INTO xs, ys
  FROM (SELECT u.o, CASE WHEN ST_SRID(u.g) = s THEN u.g ELSE _ppc_map_point(u.g, map_name) END AS p
        FROM unnest(points) WITH ORDINALITY AS u(g, o)) q;
  RETURN QUERY SELECT * FROM _ppc_locate_xy(map_name, coalesce(xs, '{}'), coalesce(ys, '{}'));
END
$$;

-- ---- geocoding ----

-- The region of a postcode and a point inside it (a region with several
-- postcodes is found by any of them).
CREATE FUNCTION ppc_geocode(postcode text, map_name text DEFAULT 'default')
RETURNS TABLE(region_id integer, postcodes text[], n_parts integer, q float8, point geometry, geom geometry)
LANGUAGE sql STABLE PARALLEL SAFE AS $$
  SELECT g.region_id, g.postcodes, g.n_parts, g.q, ST_PointOnSurface(g.geom), g.geom
  FROM ppc.map_region g
  WHERE g.map = $2 AND $1 = ANY (g.postcodes)
  ORDER BY g.region_id
$$;

-- ---- coarser maps (paper section 5.2): 5- and 4-position postcodes ----

CREATE FUNCTION ppc_coarse_regions(map_name text DEFAULT 'default', positions integer DEFAULT 4)
RETURNS TABLE(postcode text, n_regions integer, geom geometry)
LANGUAGE plpgsql STABLE AS $$
BEGIN
  IF positions IS NULL OR positions < 1 OR positions > 6 THEN
    RAISE EXCEPTION 'ppc: positions must be between 1 and 6, got %', positions
      USING HINT = 'Dutch postcodes: 6 = 2628BX, 5 = 2628B, 4 = 2628.', ERRCODE = 'invalid_parameter_value';
  END IF;
  RETURN QUERY
    SELECT left(pc, positions), count(DISTINCT g.region_id)::integer, ST_Multi(ST_Union(g.geom))
    FROM ppc.map_region g, unnest(g.postcodes) pc
    WHERE g.map = map_name
    GROUP BY left(pc, positions)
    ORDER BY 1;
END
$$;
