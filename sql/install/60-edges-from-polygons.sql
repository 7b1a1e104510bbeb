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
--                SRIDs the loaders use).  All vertices are rounded to this grid,
--                so boundaries whose vertices round to the same grid points
--                become one edge; ppc nodes them in one exact sweep (a vertex
--                near but not on another polygon's edge stays a vertex of its
--                own, as in ppc_build_map). Where boundaries cross between grid
--                points, ppc snap-rounds the segments that must move (those
--                through a crossing's pixel, and so on: src/core/polygon_edges.cpp)
--                and nodes again. Below 0.000001 (0 or NULL: exact noding, no
--                rounding), beyond ppc's grid, or should a crossing still lie
--                between grid points, GEOS's overlay (ST_UnaryUnion with the
--                grid: snap rounding) nodes them, several times slower.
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
               NOT v.valid AS was_invalid,
               ST_CollectionExtract(CASE WHEN v.valid THEN s.g ELSE ST_MakeValid(s.g) END, 3) AS geom
          FROM (SELECT ST_Force2D(
                         CASE WHEN ST_HasArc(t.%1$I)
                              THEN ST_CurveToLine(t.%1$I)
                              ELSE t.%1$I END) AS g
                  FROM %2$s AS t
                 WHERE t.%1$I IS NOT NULL
                   AND NOT ST_IsEmpty(t.%1$I)) s
          -- validity once per polygon: the valid ones (nearly all) skip ST_MakeValid
          CROSS JOIN LATERAL (SELECT ST_IsValid(s.g) AS valid OFFSET 0) v
    $q$, geom_column, polygons);
    DELETE FROM ppc_efp_poly p WHERE ST_IsEmpty(p.geom);
    IF NOT EXISTS (SELECT 1 FROM ppc_efp_poly) THEN
        RAISE EXCEPTION 'ppc: table %, column %: no polygon with an area', polygons, quote_ident(geom_column)
          USING HINT = 'Pass a table of parcel polygons (POLYGON or MULTIPOLYGON).', ERRCODE = 'invalid_parameter_value';
    END IF;
    SELECT pg_catalog.count(*) FILTER (WHERE was_invalid), pg_catalog.max(ST_SRID(p.geom))
      INTO v_invalid, v_srid FROM ppc_efp_poly p;

    IF to_regclass('pg_temp.ppc_efp_edge') IS NOT NULL THEN DROP TABLE pg_temp.ppc_efp_edge; END IF;
    -- (the loaders install this file without the extension: then GEOS nodes)
    IF coalesce(snap, 0) >= 0.000001
       AND to_regprocedure('_ppc_node_polygons(regclass, name, float8, text, bigint)') IS NOT NULL THEN
        -- ppc's noding (src/core/polygon_edges.cpp): vertices on the snap
        -- grid, every ring segment once, crossings noded exactly in one
        -- sweep (written rounded to the grid), node-to-node lines in a
        -- canonical order; the gaps and overlaps are counted on the same
        -- noding, without point-in-polygon tests (the NOTICE comes from it).
        -- Boundaries that cross between grid points are snap-rounded there;
        -- what ppc still refuses (coordinates of 4e15 grid units or more, a
        -- crossing left between grid points) GEOS nodes below.
        BEGIN
            CREATE TEMP TABLE ppc_efp_edge ON COMMIT DROP AS
            SELECT e.edge_id, e.geom
              FROM _ppc_node_polygons('pg_temp.ppc_efp_poly'::regclass, 'geom', snap,
                                      CASE WHEN report THEN polygons::text END, v_invalid) e;
            RETURN QUERY SELECT e.edge_id, e.geom FROM ppc_efp_edge e ORDER BY e.edge_id;
            RETURN;
        EXCEPTION WHEN invalid_parameter_value THEN
            -- (and coordinates beyond ppc's grid: GEOS takes any double)
            IF SQLERRM NOT LIKE '%crossings of the polygons'' boundaries lie between grid points%'
               AND SQLERRM NOT LIKE '%is out of range for snap%' THEN
                RAISE;
            END IF;
        END;
    END IF;

    -- GEOS's overlay nodes all boundaries: dissolves duplicates (each
    -- shared boundary appears once), splits at every crossing / T-junction,
    -- with snap > 0 snap-rounded to the grid.
    SELECT CASE WHEN coalesce(snap, 0) > 0
                THEN ST_UnaryUnion(ST_Collect(ST_Boundary(p.geom)), snap)
                ELSE ST_UnaryUnion(ST_Collect(ST_Boundary(p.geom))) END
      INTO v_noded FROM ppc_efp_poly p;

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
