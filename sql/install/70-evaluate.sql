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
  SELECT m.srid INTO s FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) _ppc_map_id(map_name);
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
    SELECT m.extent INTO v_extent FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) _ppc_map_id(map_name);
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
    FROM _ppc_map_regions(_ppc_map_id(map_name)) r;
  -- the faces once, indexed: the checks below search them per region
  IF to_regclass('pg_temp._ppc_eval_face') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_face; END IF;
  CREATE TEMPORARY TABLE _ppc_eval_face ON COMMIT DROP AS
    SELECT f.face_id, f.parcel_id, f.origin::text AS origin, f.postcodes, f.geom FROM _ppc_map_faces(_ppc_map_id(map_name)) f;
  CREATE INDEX ON _ppc_eval_face USING gist (geom);
  ANALYZE _ppc_eval_face;
  SELECT ST_UnaryUnion(ST_Collect(g.geom)) INTO v_union FROM _ppc_eval_region g;
  -- the outline: every part of the union and every face, holes filled
  SELECT ST_UnaryUnion(ST_Collect(o.g)) INTO v_outline
  FROM (SELECT ST_MakePolygon(ST_ExteriorRing(d.geom)) AS g FROM ST_Dump(v_union) d
        UNION ALL
        SELECT ST_MakePolygon(ST_ExteriorRing(d.geom))
        FROM _ppc_eval_face f, ST_Dump(f.geom) d
        WHERE (v_union IS NULL OR NOT ST_Covers(v_union, f.geom))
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
      SELECT f.face_id FROM _ppc_eval_face f
      WHERE f.origin = 'addressed' AND f.postcodes = r.postcodes AND f.geom && r.geom
        AND ST_Covers(r.geom, f.geom) OFFSET 0) x
  ), cut AS (
    SELECT f.face_id, f.parcel_id, f.postcodes, f.geom,
           ST_Area(CASE WHEN o.g IS NULL THEN f.geom ELSE ST_Difference(f.geom, o.g) END) AS outside
    FROM _ppc_eval_face f
    LEFT JOIN LATERAL (SELECT ST_UnaryUnion(ST_Collect(r.geom)) AS g FROM _ppc_eval_region r
                       WHERE r.postcodes = f.postcodes) o ON true
    WHERE f.origin = 'addressed' AND f.face_id NOT IN (SELECT face_id FROM own)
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
  FROM _ppc_map_regions(_ppc_map_id(map_name)) r WHERE NOT ST_IsValid(r.geom) WINDOW w AS (ORDER BY r.region_id)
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
  FROM _ppc_map_regions(_ppc_map_id(map_name)) r
  JOIN (SELECT e.region_id, ST_NumGeometries(e.geom) AS parts FROM _ppc_eval_region e) v ON v.region_id = r.region_id
  WHERE v.parts > 1 WINDOW w AS (ORDER BY r.region_id)
  UNION ALL
  SELECT 'several_postcodes', row_number() OVER w, r.region_id::text,
         pg_catalog.format('region %s: %s postcodes (%s)', r.region_id, pg_catalog.cardinality(r.postcodes), r.postcode),
         ST_Area(r.geom), r.geom
  FROM _ppc_map_regions(_ppc_map_id(map_name)) r WHERE pg_catalog.cardinality(r.postcodes) > 1 WINDOW w AS (ORDER BY r.region_id)
  UNION ALL
  SELECT 'no_postcode', row_number() OVER w, f.face_id::text,
         pg_catalog.format('face %s (%s%s): no postcode', f.face_id, f.origin, ', parcel ' || f.parcel_id), ST_Area(f.geom), f.geom
  FROM _ppc_eval_face f WHERE f.postcodes IS NULL WINDOW w AS (ORDER BY f.face_id)
  UNION ALL
  SELECT 'outside_extent', row_number() OVER w, (row_number() OVER w)::text,
         pg_catalog.format('%s m² of the regions outside the extent', round(ST_Area(o.geom)::numeric, 6)),
         ST_Area(o.geom), o.geom
  FROM outside o WINDOW w AS (ORDER BY ST_Area(o.geom) DESC, ST_XMin(o.geom), ST_YMin(o.geom));
  IF to_regclass('pg_temp._ppc_eval_region') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_region; END IF;
  IF to_regclass('pg_temp._ppc_eval_face') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_face; END IF;
END
$$;

CREATE FUNCTION _ppc_validate_findings(map_name text, min_area float8, extent geometry)
RETURNS TABLE(kind text, id text, detail text, area float8, geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER AS $$
  SELECT v.kind, v.id, v.detail, v.area, v.geom
  FROM _ppc_validate_rows($1, $2, $3) v
  ORDER BY pg_catalog.array_position(ARRAY['gap', 'overlap', 'invalid_region', 'addressed_cut', 'several_parts',
                                'several_postcodes', 'no_postcode', 'outside_extent'], v.kind), v.ord
$$;
CREATE FUNCTION ppc_validate_findings(map_name text DEFAULT 'default', min_area float8 DEFAULT 0.000001,
                                      extent geometry DEFAULT NULL)
RETURNS TABLE(kind text, id text, detail text, area float8, geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER AS
$$ SELECT * FROM @extschema@._ppc_validate_findings(@extschema@._ppc_qualify_map($1), $2, $3) $$;
COMMENT ON FUNCTION ppc_validate_findings(text, float8, geometry) IS
'the offending geometries of each check of ppc_validate: gap, overlap, invalid_region, addressed_cut, several_parts, several_postcodes, no_postcode, outside_extent';

CREATE FUNCTION _ppc_validate(map_name text, min_area float8, extent geometry)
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
    FROM _ppc_map_faces(_ppc_map_id(map_name)) f)
  SELECT x.k, s.n, NULL::float8, x.v, x.d
  FROM s, LATERAL (VALUES (1, 'q_min', s.q_min, 'smallest face q'), (2, 'q_p10', s.q_p10, '10th percentile of face q'),
                          (3, 'q_median', s.q_median, 'median face q'),
                          (4, 'q_mean', s.q_mean, 'mean face q (the map''s Q)'),
                          (5, 'q_max', s.q_max, 'largest face q'),
                          (6, 'q_map', (SELECT m.q FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) _ppc_map_id(map_name)), 'Q stored in ppc.map')) x(i, k, v, d)
  ORDER BY x.i;
  IF to_regclass('pg_temp._ppc_eval_rows') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_rows; END IF;
END
$$;
CREATE FUNCTION ppc_validate(map_name text DEFAULT 'default', min_area float8 DEFAULT 0.000001,
                             extent geometry DEFAULT NULL)
RETURNS TABLE(kind text, n bigint, area float8, value float8, detail text)
LANGUAGE sql VOLATILE SECURITY INVOKER AS
$$ SELECT * FROM @extschema@._ppc_validate(@extschema@._ppc_qualify_map($1), $2, $3) $$;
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
    FROM _ppc_map_regions(_ppc_map_id(map_name)) x
    -- driven by region: each region is prepared once for ST_Intersects
    CROSS JOIN LATERAL (SELECT c.ord FROM _ppc_eval_building c
                        WHERE ST_Intersects(x.geom, c.s) AND NOT ST_IsEmpty(c.s)
                          AND (tolerance > 0 OR ST_Relate(c.s, x.geom, 'T********')) OFFSET 0) y
    GROUP BY y.ord) h ON h.ord = b.ord
  ORDER BY b.ord;
  IF to_regclass('pg_temp._ppc_eval_building') IS NOT NULL THEN DROP TABLE pg_temp._ppc_eval_building; END IF;
END
$$;

CREATE FUNCTION _ppc_buildings_cut(map_name text, buildings regclass, tolerance float8, geom_column name,
                                   id_column name)
RETURNS TABLE(n_buildings bigint, n_cut bigint, share float8)
LANGUAGE sql VOLATILE SECURITY INVOKER AS $$
  SELECT pg_catalog.count(*), pg_catalog.count(*) FILTER (WHERE b.n_regions > 1),
         (pg_catalog.count(*) FILTER (WHERE b.n_regions > 1))::float8 / nullif(pg_catalog.count(*), 0)
  FROM _ppc_buildings_rows($1, $2, $3, $4, $5) b
$$;
CREATE FUNCTION ppc_buildings_cut(map_name text, buildings regclass, tolerance float8 DEFAULT 0.05,
                                  geom_column name DEFAULT 'geom', id_column name DEFAULT NULL)
RETURNS TABLE(n_buildings bigint, n_cut bigint, share float8)
LANGUAGE sql VOLATILE SECURITY INVOKER AS
$$ SELECT * FROM @extschema@._ppc_buildings_cut(@extschema@._ppc_qualify_map($1), $2, $3, $4, $5) $$;
COMMENT ON FUNCTION ppc_buildings_cut(text, regclass, float8, name, name) IS
'how many building footprints the region boundaries of a map cut: more than one region reaches more than tolerance metres into the footprint';

CREATE FUNCTION _ppc_buildings_cut_list(map_name text, buildings regclass, tolerance float8, geom_column name,
                                        id_column name)
RETURNS TABLE(building_id text, n_regions integer, postcodes text[], geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER AS $$
  SELECT b.building_id, b.n_regions, b.postcodes, b.geom
  FROM _ppc_buildings_rows($1, $2, $3, $4, $5) b
  WHERE b.n_regions > 1
  ORDER BY b.ord
$$;
CREATE FUNCTION ppc_buildings_cut_list(map_name text, buildings regclass, tolerance float8 DEFAULT 0.05,
                                       geom_column name DEFAULT 'geom', id_column name DEFAULT NULL)
RETURNS TABLE(building_id text, n_regions integer, postcodes text[], geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER AS
$$ SELECT * FROM @extschema@._ppc_buildings_cut_list(@extschema@._ppc_qualify_map($1), $2, $3, $4, $5) $$;
COMMENT ON FUNCTION ppc_buildings_cut_list(text, regclass, float8, name, name) IS
'the building footprints the region boundaries of a map cut, with the postcodes of the regions involved';

-- ---- ppc_voronoi_map: the baseline ----
--
-- The address points are the location points of the parcels that have a
-- postcode (the same columns and normalisation as ppc_build_map: trimmed,
-- empty strings ignored, a text[] for several). The Voronoi cells of the
-- points snapped to `snap` (ST_VoronoiPolygons) become a map through
-- ppc's own build (_ppc_build_voronoi_map, src/core/voronoi_cells.h): the
-- cells' boundaries and the clip's are its edges, the clip (NULL: the
-- convex hull of all the table's location points) its extent, and every
-- piece of a cell takes its site's postcodes. Several parcels on one point
-- are one site carrying the union of their postcodes and the lowest parcel
-- id (as ppc does for several parcels in one face), reported as
-- several_parcels_at_point; sites outside the clip as parcel_outside_clip.
-- Stored like a ppc map (parameters method 'voronoi'); every face is
-- addressed, of iteration 0, q 1: by the paper's definition Q = 1
-- everywhere, which says nothing about the reliability of the land
-- between the addresses.

CREATE FUNCTION _ppc_voronoi_map(
  parcels regclass, clip geometry, map_name text,
  parcel_id_column name, location_column name, postcode_column name, snap float8)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE plpgsql VOLATILE SECURITY INVOKER PARALLEL UNSAFE AS $$
DECLARE
  t0 timestamptz := clock_timestamp();
  v_pctype regtype;
  v_pcexpr text;
  v_pccol text;
  v_srid integer;
  v_clip geometry;
  v_clip_kind text;
  v_env geometry;
  v_n bigint;
  v_with bigint;
  v_null_ids bigint;
  v_dup_ids bigint;
  v_bad_points bigint;
  v_srids bigint;
  v_geographic boolean;
  bad record;
BEGIN
  IF map_name IS NULL THEN
    RAISE EXCEPTION 'ppc: map_name must be a non-empty text'
      USING HINT = 'Name the map, e.g. map_name => ''town_voronoi''.', ERRCODE = 'invalid_parameter_value';
  END IF;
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
  -- whether a parcel has a postcode (a non-empty one after trimming); the
  -- build reads and normalises the postcodes themselves as ppc_build_map does
  IF (SELECT t.typelem <> 0 AND t.typlen = -1 FROM pg_catalog.pg_type t WHERE t.oid = v_pctype) THEN
    v_pccol := pg_catalog.format('p.%I::text[]', postcode_column);
    v_pcexpr := pg_catalog.format('coalesce(btrim(pg_catalog.array_to_string(%s, '''')), '''') <> ''''', v_pccol);
  ELSE
    v_pccol := pg_catalog.format('p.%I::text', postcode_column);
    v_pcexpr := pg_catalog.format('coalesce(btrim(%s), '''') <> ''''', v_pccol);
  END IF;

  IF to_regclass('pg_temp._ppc_vor_parcel') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_parcel; END IF;
  EXECUTE pg_catalog.format('CREATE TEMPORARY TABLE _ppc_vor_parcel ON COMMIT DROP AS '
                 'SELECT p.%1$I::text AS parcel_id, p.%2$I AS geom, %3$s AS postcodes, %4$s AS has_postcode FROM %5$s p',
                 parcel_id_column, location_column, v_pccol, v_pcexpr, parcels);
  -- one pass for the counts and the checks; the row to name only on failure
  SELECT pg_catalog.count(*), pg_catalog.count(*) FILTER (WHERE p.has_postcode),
         pg_catalog.count(*) FILTER (WHERE p.parcel_id IS NULL),
         pg_catalog.count(*) - pg_catalog.count(DISTINCT p.parcel_id) - pg_catalog.count(*) FILTER (WHERE p.parcel_id IS NULL),
         pg_catalog.count(*) FILTER (WHERE p.geom IS NULL OR GeometryType(p.geom) <> 'POINT' OR ST_IsEmpty(p.geom)),
         pg_catalog.count(DISTINCT ST_SRID(p.geom)), pg_catalog.min(ST_SRID(p.geom))
    INTO v_n, v_with, v_null_ids, v_dup_ids, v_bad_points, v_srids, v_srid
  FROM _ppc_vor_parcel p;
  IF v_n = 0 THEN
    RAISE EXCEPTION 'ppc: table % (parcels) is empty', parcels
      USING HINT = 'Pass the table of parcels: id, location point, postcode(s).', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF v_null_ids > 0 THEN
    RAISE EXCEPTION 'ppc: table %, column %: a parcel id is NULL', parcels, quote_ident(parcel_id_column)
      USING HINT = 'Every parcel needs a unique id.', ERRCODE = 'null_value_not_allowed';
  END IF;
  IF v_dup_ids > 0 THEN
    SELECT p.parcel_id INTO bad FROM _ppc_vor_parcel p GROUP BY p.parcel_id HAVING pg_catalog.count(*) > 1
    ORDER BY p.parcel_id COLLATE "C" LIMIT 1;
    RAISE EXCEPTION 'ppc: table %, column %: parcel id % occurs more than once', parcels,
                    quote_ident(parcel_id_column), bad.parcel_id
      USING HINT = 'Every parcel needs a unique id.', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF v_bad_points > 0 THEN
    SELECT p.parcel_id, GeometryType(p.geom) AS t INTO bad FROM _ppc_vor_parcel p
    WHERE p.geom IS NULL OR GeometryType(p.geom) <> 'POINT' OR ST_IsEmpty(p.geom)
    ORDER BY p.parcel_id COLLATE "C" LIMIT 1;
    RAISE EXCEPTION 'ppc: table %, column %: parcel % has no location point (%)', parcels,
                    quote_ident(location_column), bad.parcel_id, coalesce(bad.t, 'NULL')
      USING HINT = 'Give every parcel a point inside it, e.g. ST_PointOnSurface(polygon).',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF v_srids > 1 THEN
    RAISE EXCEPTION 'ppc: table %, column %: the location points have several SRIDs', parcels,
                    quote_ident(location_column)
      USING HINT = 'Transform them to one projected SRID in a view.', ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT s.proj4text LIKE '%+proj=longlat%' OR s.srtext LIKE 'GEOGCS%' INTO v_geographic
  FROM spatial_ref_sys s WHERE s.srid = v_srid;
  IF v_geographic THEN
    RAISE EXCEPTION 'ppc: SRID % is geographic (longitude/latitude), ppc needs a projected SRID in metres', v_srid
      USING HINT = 'Transform the input first, e.g. ST_Transform(geom, 28992) for the Netherlands.',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF v_with = 0 THEN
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

  -- the cells: ST_VoronoiPolygons of the snapped address points (GEOS
  -- merges equal points), their boundaries and the clip's as the edges of
  -- a ppc build with the clip as its extent (src/core/voronoi_cells.h)
  SELECT ST_Envelope(ST_Collect(ST_Envelope(v_clip), ST_Envelope(ST_Collect(p.geom)))) INTO v_env
  FROM _ppc_vor_parcel p WHERE p.has_postcode;
  v_env := ST_SetSRID(ST_Expand(v_env, greatest(ST_XMax(v_env) - ST_XMin(v_env), ST_YMax(v_env) - ST_YMin(v_env)) * 0.1 + 1),
                      v_srid);
  IF to_regclass('pg_temp._ppc_vor_line') IS NOT NULL THEN DROP TABLE pg_temp._ppc_vor_line; END IF;
  CREATE TEMPORARY TABLE _ppc_vor_line ON COMMIT DROP AS
    SELECT ST_Boundary(d.geom) AS geom
    FROM ST_Dump((SELECT ST_VoronoiPolygons(ST_Collect(ST_SnapToGrid(p.geom, snap) ORDER BY p.parcel_id COLLATE "C"), 0, v_env)
                  FROM _ppc_vor_parcel p WHERE p.has_postcode)) d
    WHERE ST_Dimension(d.geom) = 2
    UNION ALL SELECT ST_Boundary(v_env)
    UNION ALL SELECT ST_Boundary(v_clip);
  DELETE FROM _ppc_vor_parcel p WHERE NOT p.has_postcode;

  PERFORM 1 FROM _ppc_build_voronoi_map('pg_temp._ppc_vor_line'::regclass, 'pg_temp._ppc_vor_parcel'::regclass, map_name,
    'geom', 'parcel_id', 'geom', NULL, 'postcodes', snap, 0.01, NULL::text[], 25, 0, 'jones', 'closest', false,
    false, false, false, v_clip, 0, 'ignore', 'nearest',
    pg_catalog.jsonb_build_object('method', 'voronoi', 'parcel_id_column', parcel_id_column,
                       'location_column', location_column, 'postcode_column', postcode_column, 'snap', snap,
                       'clip', v_clip_kind, 'clip_area', ST_Area(v_clip)),
    pg_catalog.jsonb_build_object('parcels', v_n, 'parcels_with_postcode', v_with),
    parcels::text);
  DROP TABLE _ppc_vor_parcel, _ppc_vor_line;
  RAISE NOTICE 'ppc: Voronoi map "%": % address points at % sites -> % regions, stored',
    map_name, v_with, (SELECT (m.stats->>'sites') FROM ppc.map m WHERE m.id OPERATOR(pg_catalog.=) _ppc_map_id(map_name)),
    (SELECT pg_catalog.count(*) FROM _ppc_map_regions(_ppc_map_id(map_name)) r);
  RETURN QUERY
    SELECT g.region_id, g.postcode, g.postcodes, g.n_faces, g.n_addressed, g.n_assigned, g.n_parts, g.q, g.area, g.geom
    FROM _ppc_map_regions(_ppc_map_id(map_name)) g ORDER BY g.region_id;
END
$$;
CREATE FUNCTION ppc_voronoi_map(
  parcels regclass, clip geometry, map_name text,
  parcel_id_column name DEFAULT 'parcel_id', location_column name DEFAULT 'geom',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER PARALLEL UNSAFE AS
$$ SELECT * FROM @extschema@._ppc_voronoi_map($1, $2, @extschema@._ppc_qualify_new_map($3), $4, $5, $6, $7) $$;
COMMENT ON FUNCTION ppc_voronoi_map(regclass, geometry, text, name, name, name, float8) IS
'the Voronoi baseline: cells of the address points merged per postcode and clipped, stored as map_name like a ppc map';
