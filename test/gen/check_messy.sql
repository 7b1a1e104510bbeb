-- check_messy.sql: validate the unparcelled features of a town written by
-- ppc_gentown --messy (or --extent) (test/gen/gentown.cpp, README.md).
--
--   psql -v prefix=town -v schema=public -f test/gen/check_messy.sql
--
-- Run check_town.sql too: it checks the parcels, edges, truth and centrelines
-- of a messy town like of any other.  This script checks the extent and the
-- features table: every edge inside the extent, the features disjoint from
-- the parcel points (except the island), river/gap/sliver faces and parcel
-- faces tiling the extent with the margin, the island unaddressed and
-- reachable through the water only, and the edges near the features noded.
-- Every check prints "ok: ..." or stops with RAISE EXCEPTION 'FAIL: ...'.
-- Rolled back (temp tables only).
\set ON_ERROR_STOP on
\set QUIET on
\if :{?prefix}
\else
\set prefix town
\endif
\if :{?schema}
\else
\set schema public
\endif
\set t_edges :prefix '_edges'
\set t_parcels :prefix '_parcels'
\set t_centrelines :prefix '_centrelines'
\set t_meta :prefix '_meta'
\set t_extent :prefix '_extent'
\set t_features :prefix '_features'
\pset footer off
SET client_min_messages = notice;
BEGIN;

CREATE TEMP VIEW e AS SELECT * FROM :"schema".:"t_edges";
CREATE TEMP VIEW p AS SELECT * FROM :"schema".:"t_parcels";
CREATE TEMP VIEW c AS SELECT * FROM :"schema".:"t_centrelines";
CREATE TEMP VIEW m AS SELECT * FROM :"schema".:"t_meta";
CREATE TEMP VIEW x AS SELECT * FROM :"schema".:"t_extent";
CREATE TEMP VIEW f AS SELECT * FROM :"schema".:"t_features";
CREATE TEMP TABLE clock (name text, at timestamptz);
INSERT INTO clock VALUES ('start', clock_timestamp());

\echo '== features'
SELECT kind, count(*) AS n, round(sum(ST_Area(geom))::numeric, 1) AS area_m2,
       round(min(ST_Area(geom))::numeric, 2) AS min_m2, round(max(ST_Area(geom))::numeric, 2) AS max_m2
  FROM f GROUP BY 1 ORDER BY 1;

-- ------------------------------------------------------------ tables, meta
DO $$
DECLARE n bigint; messy bool;
BEGIN
  IF coalesce((SELECT value FROM m WHERE key = 'extent'), 'off') <> 'on' THEN
    RAISE EXCEPTION 'FAIL: meta has no extent = on (not made with --messy or --extent)';
  END IF;
  messy := coalesce((SELECT value FROM m WHERE key = 'messy'), 'off') = 'on';
  SELECT count(*) INTO n FROM x;
  IF n <> 1 THEN RAISE EXCEPTION 'FAIL: % extent rows', n; END IF;
  SELECT count(*) INTO n FROM x WHERE NOT ST_IsValid(geom) OR GeometryType(geom) <> 'POLYGON';
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: the extent is not a valid polygon'; END IF;
  SELECT count(*) INTO n FROM f WHERE kind NOT IN ('river', 'gap', 'sliver', 'margin', 'island')
      OR NOT ST_IsValid(geom) OR GeometryType(geom) NOT IN ('POLYGON', 'MULTIPOLYGON') OR ST_Area(geom) <= 0;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % features of an unknown kind, invalid or empty', n; END IF;
  SELECT count(*) INTO n FROM (SELECT DISTINCT ST_SRID(geom) FROM (SELECT geom FROM f UNION ALL SELECT geom FROM x
      UNION ALL (SELECT geom FROM e LIMIT 1)) s) s;
  IF n <> 1 THEN RAISE EXCEPTION 'FAIL: mixed SRIDs'; END IF;
  SELECT count(*) INTO n FROM (SELECT kind, count(*) AS k FROM f GROUP BY 1) s
   WHERE k <> coalesce((SELECT value::bigint FROM m WHERE key = 'features_' || s.kind), -1);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: feature counts differ from meta features_*'; END IF;
  SELECT count(*) INTO n FROM f WHERE kind = 'margin';
  IF n <> 1 THEN RAISE EXCEPTION 'FAIL: % margin features', n; END IF;
  IF messy THEN
    SELECT count(*) INTO n FROM f WHERE kind IN ('river', 'island');
    IF n <> 2 THEN RAISE EXCEPTION 'FAIL: a messy town needs one river and one island feature (has %)', n; END IF;
    SELECT count(*) INTO n FROM f WHERE kind IN ('gap', 'sliver');
    IF n < 2 THEN RAISE EXCEPTION 'FAIL: only % gaps and slivers', n; END IF;
  END IF;
  RAISE NOTICE 'ok: extent and % features valid, one SRID, counts as in meta (messy: %)', (SELECT count(*) FROM f), messy;
END $$;

-- ------------------------------------------------------------ extent
CREATE TEMP TABLE el AS SELECT edge_id, ST_CurveToLine(geom) AS g FROM e;
CREATE INDEX ON el USING gist (g);
ANALYZE el;
-- the margin and the river span the town: joins use small pieces of them
CREATE TEMP TABLE fs AS SELECT feature_id, kind, ST_Subdivide(geom, 64) AS g FROM f;
CREATE INDEX ON fs USING gist (g);
ANALYZE fs;
CREATE TEMP TABLE xr AS SELECT ST_Subdivide(ST_ExteriorRing(geom), 64) AS g FROM x;
CREATE INDEX ON xr USING gist (g);
ANALYZE xr;
DO $$
DECLARE n bigint; d float8; xg geometry; xb geometry;
BEGIN
  SELECT geom, ST_Buffer(geom, 0.001) INTO xg, xb FROM x;
  -- no edge within 10 m of the extent's boundary, and every edge starts
  -- inside: so every edge is inside
  SELECT min(ST_Distance(el.g, xr.g)) INTO d FROM el JOIN xr ON ST_DWithin(el.g, xr.g, 100);
  IF d < 10 THEN RAISE EXCEPTION 'FAIL: an edge is % m from the extent boundary (margin < 10 m)', d; END IF;
  SELECT count(*) INTO n FROM el WHERE NOT ST_Covers(xg, ST_StartPoint(el.g));
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % edges not inside the extent', n; END IF;
  SELECT count(*) INTO n FROM f WHERE NOT ST_Covers(xb, f.geom);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % features not inside the extent', n; END IF;
  RAISE NOTICE 'ok: every edge and feature inside the extent; margin at least % m (extent % ha)',
    coalesce(round(d::numeric, 1), 100), round((ST_Area(xg) / 10000)::numeric, 1);
END $$;
INSERT INTO clock VALUES ('extent', clock_timestamp());

-- ------------------------------------------------------------ parcel points
DO $$
DECLARE n bigint;
BEGIN
  SELECT count(*) INTO n FROM fs JOIN p ON ST_Intersects(fs.g, p.geom) WHERE fs.kind <> 'island';
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points in a river, gap, sliver or the margin', n; END IF;
  SELECT count(DISTINCT p.parcel_id) INTO n FROM fs JOIN p ON ST_DWithin(fs.g, p.geom, 0.5) WHERE fs.kind <> 'island';
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points closer than 0.5 m to a river, gap, sliver or the margin', n; END IF;
  RAISE NOTICE 'ok: no parcel point in (or within 0.5 m of) the river, gaps, slivers, margin';
END $$;
INSERT INTO clock VALUES ('points', clock_timestamp());

-- ------------------------------------------------------------ faces
CREATE TEMP TABLE faces AS
SELECT row_number() OVER () AS fid, geom FROM (SELECT (ST_Dump(ST_Polygonize(g))).geom FROM el) s;
CREATE INDEX ON faces USING gist (geom);
ANALYZE faces;
CREATE TEMP TABLE pf AS SELECT p.parcel_id, p.culture_code, p.postcode, f.fid, f.geom AS face
  FROM p JOIN faces f ON ST_Contains(f.geom, p.geom);
CREATE INDEX ON pf USING gist (face);
CREATE INDEX ON pf (fid);
CREATE TEMP TABLE uf AS SELECT * FROM faces WHERE NOT EXISTS (SELECT 1 FROM pf WHERE pf.fid = faces.fid);
INSERT INTO clock VALUES ('polygonize', clock_timestamp());
DO $$
DECLARE n bigint; ax float8; apf float8; af float8; bad text;
BEGIN
  -- every face without a parcel is a gap or sliver, or a stretch of the river
  SELECT count(*) INTO n FROM uf WHERE NOT EXISTS (SELECT 1 FROM f WHERE f.kind IN ('gap', 'sliver')
      AND f.geom && uf.geom AND abs(ST_Area(f.geom) - ST_Area(uf.geom)) < 1e-3 AND ST_Area(ST_SymDifference(f.geom, uf.geom)) < 1e-3)
    AND abs(ST_Area(uf.geom) - (SELECT coalesce(sum(ST_Area(ST_Intersection(uf.geom, fs.g))), 0) FROM fs
                                 WHERE fs.kind = 'river' AND fs.g && uf.geom)) > 1e-3;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % faces without a parcel that are no gap, sliver or river stretch', n; END IF;
  SELECT count(*) INTO n FROM f WHERE kind IN ('gap', 'sliver') AND NOT EXISTS (SELECT 1 FROM uf
      WHERE uf.geom && f.geom AND ST_Area(ST_SymDifference(f.geom, uf.geom)) < 1e-3);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % gaps/slivers are not a face of the edges', n; END IF;
  -- river, gaps, slivers, margin and the parcel faces tile the extent:
  -- pairwise disjoint interiors (overlaps of 1 cm2 and more: the subdivided
  -- pieces are clipped, off by rounding), and their areas add up to the extent's
  SELECT a.kind || ' ' || a.feature_id || ' / ' || b.kind || ' ' || b.feature_id INTO bad FROM fs a JOIN fs b
      ON a.feature_id < b.feature_id AND a.g && b.g
   WHERE a.kind <> 'island' AND b.kind <> 'island' AND ST_Intersects(a.g, b.g) AND ST_Area(ST_Intersection(a.g, b.g)) > 1e-4 LIMIT 1;
  IF bad IS NOT NULL THEN RAISE EXCEPTION 'FAIL: features overlap (%)', bad; END IF;
  SELECT fs.kind || ' ' || fs.feature_id || ' / ' || pf.parcel_id INTO bad FROM fs JOIN pf ON fs.g && pf.face
   WHERE fs.kind <> 'island' AND ST_Intersects(fs.g, pf.face) AND ST_Area(ST_Intersection(fs.g, pf.face)) > 1e-4 LIMIT 1;
  IF bad IS NOT NULL THEN RAISE EXCEPTION 'FAIL: a feature overlaps a parcel face (%)', bad; END IF;
  SELECT ST_Area(geom) INTO ax FROM x;
  SELECT sum(ST_Area(face)) INTO apf FROM pf;
  SELECT coalesce(sum(ST_Area(geom)), 0) INTO af FROM f WHERE kind <> 'island';
  IF abs(ax - apf - af) > 1e-6 * ax THEN
    RAISE EXCEPTION 'FAIL: extent % m2 <> parcel faces % + features % (difference % m2)', ax, apf, af, ax - apf - af;
  END IF;
  RAISE NOTICE 'ok: % unparcelled faces are gaps, slivers, river stretches; parcel faces + features tile the extent (% ha parcels, % ha features)',
    (SELECT count(*) FROM uf), round((apf / 10000)::numeric, 1), round((af / 10000)::numeric, 1);
END $$;
INSERT INTO clock VALUES ('tiling', clock_timestamp());

-- ------------------------------------------------------------ gaps, slivers
DO $$
DECLARE n bigint;
BEGIN
  SELECT count(*) INTO n FROM f WHERE kind = 'sliver'
     AND ((ST_MaximumInscribedCircle(geom)).radius >= 0.5 OR ST_Perimeter(geom) < 6);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % slivers 1 m wide or more, or shorter than 3 m', n; END IF;
  SELECT count(*) INTO n FROM f WHERE kind = 'gap' AND (ST_Area(geom) NOT BETWEEN 1 AND 50 OR GeometryType(geom) <> 'POLYGON');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % gaps not a polygon of 1-50 m2', n; END IF;
  -- a gap/sliver lies between neighbouring parcels: at least two parcel faces along it
  SELECT count(*) INTO n FROM f WHERE kind IN ('gap', 'sliver')
     AND (SELECT count(*) FROM pf WHERE pf.face && f.geom AND ST_Length(ST_Intersection(ST_Boundary(pf.face), ST_Boundary(f.geom))) > 0.1) < 2;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % gaps/slivers not between two parcels', n; END IF;
  RAISE NOTICE 'ok: % gaps (1-50 m2) and % slivers (< 1 m wide) between neighbouring parcels',
    (SELECT count(*) FROM f WHERE kind = 'gap'), (SELECT count(*) FROM f WHERE kind = 'sliver');
END $$;

-- ------------------------------------------------------------ river, island
DO $$
DECLARE n bigint; k bigint; rv geometry; il geometry;
BEGIN
  SELECT geom INTO rv FROM f WHERE kind = 'river';
  SELECT geom INTO il FROM f WHERE kind = 'island';
  IF rv IS NULL THEN
    RAISE NOTICE 'ok: no river (an --extent town)';
    RETURN;
  END IF;
  SELECT count(*) INTO n FROM p WHERE ST_Intersects(rv, p.geom);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points in the river', n; END IF;
  SELECT count(*) INTO n FROM c WHERE name LIKE '%(river)';
  IF n = 0 OR n <> (SELECT value::bigint FROM m WHERE key = 'river_centrelines') THEN
    RAISE EXCEPTION 'FAIL: % river centrelines, meta says %', n, (SELECT value FROM m WHERE key = 'river_centrelines');
  END IF;
  -- the river centreline runs over the river and the bridges (road) only
  SELECT count(*) INTO n FROM c WHERE name LIKE '%(river)' AND NOT ST_CoveredBy(c.geom, ST_Buffer(ST_Union(ARRAY[rv,
      (SELECT ST_Union(face) FROM pf WHERE culture_code = '41' AND pf.face && c.geom)]), 0.001));
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % river centrelines leave the river and its bridges', n; END IF;
  -- the island: 2-5 parcels without postcode, their faces are the island,
  -- touching no other parcel face (reachable through the river only)
  SELECT count(*), count(*) FILTER (WHERE postcode IS NULL AND culture_code IN ('57', '63')) INTO n, k FROM pf WHERE ST_Intersects(il, pf.face)
     AND ST_Relate(il, pf.face, '2********');
  IF n NOT BETWEEN 2 AND 5 OR k <> n OR n <> (SELECT value::bigint FROM m WHERE key = 'island_parcels') THEN
    RAISE EXCEPTION 'FAIL: island of % parcels (% unaddressed gardens/fields)', n, k;
  END IF;
  IF ST_Area(ST_SymDifference(il, (SELECT ST_Union(face) FROM pf WHERE ST_Relate(il, pf.face, '2********')))) > 1e-3 THEN
    RAISE EXCEPTION 'FAIL: the island is not the union of its parcels';
  END IF;
  SELECT count(*) INTO n FROM pf WHERE ST_Intersects(pf.face, il) AND NOT ST_Relate(il, pf.face, '2********');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % other parcel faces touch the island', n; END IF;
  IF NOT ST_CoveredBy(ST_Boundary(il), ST_Buffer(rv, 0.001)) THEN
    RAISE EXCEPTION 'FAIL: the island is not surrounded by the river';
  END IF;
  RAISE NOTICE 'ok: river (% m wide, % ha, % pieces) without parcel points, % centrelines over river and bridges; island of % unaddressed parcels reachable through the river only',
    (SELECT value FROM m WHERE key = 'river_width_m'), round((ST_Area(rv) / 10000)::numeric, 2), ST_NumGeometries(rv),
    (SELECT count(*) FROM c WHERE name LIKE '%(river)'), k;
END $$;
INSERT INTO clock VALUES ('features', clock_timestamp());

-- ------------------------------------------------------------ noding near the features
-- (check_town.sql checks all edge pairs; this repeats it for the edges that
-- bound or touch the features, cheaply)
DO $$
DECLARE n bigint; r record;
BEGIN
  CREATE TEMP TABLE near AS SELECT DISTINCT el.edge_id, el.g FROM el JOIN f ON f.kind <> 'margin' AND el.g && ST_Expand(f.geom, 1)
   WHERE ST_DWithin(el.g, f.geom, 1);
  CREATE INDEX ON near USING gist (g);
  SELECT count(*) INTO n FROM near a JOIN el b ON a.edge_id <> b.edge_id AND a.g && b.g
   WHERE ST_Intersects(a.g, b.g) AND NOT ST_Relate(a.g, b.g, 'FF*F*****');
  IF n > 0 THEN
    SELECT a.edge_id AS ea, b.edge_id AS eb, ST_Relate(a.g, b.g) AS rel INTO r FROM near a JOIN el b
      ON a.edge_id <> b.edge_id AND a.g && b.g WHERE ST_Intersects(a.g, b.g) AND NOT ST_Relate(a.g, b.g, 'FF*F*****') LIMIT 1;
    RAISE EXCEPTION 'FAIL: % edge pairs near the features overlap or cross (e.g. edges % and %, DE-9IM %)', n, r.ea, r.eb, r.rel;
  END IF;
  -- and ST_Node finds nothing to split there
  SELECT count(*) INTO n FROM near;
  IF (SELECT ST_NumGeometries(ST_Node(ST_Collect(g))) FROM near) <> n THEN
    RAISE EXCEPTION 'FAIL: ST_Node splits the % edges near the features into %', n, (SELECT ST_NumGeometries(ST_Node(ST_Collect(g))) FROM near);
  END IF;
  RAISE NOTICE 'ok: % edges at the features noded (no crossings, ST_Node splits nothing)', n;
END $$;
INSERT INTO clock VALUES ('noding', clock_timestamp());

\echo '== timing (seconds per step)'
SELECT name, round(extract(epoch FROM at - lag(at) OVER (ORDER BY at))::numeric, 2) AS seconds FROM clock ORDER BY at;
ROLLBACK;
\echo 'check_messy: all checks passed'
