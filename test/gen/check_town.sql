-- check_town.sql: validate a town written by ppc_gentown (test/gen/gentown.cpp).
--
--   psql -v prefix=town -v schema=public -f test/gen/check_town.sql
--
-- prefix defaults to town, schema to public.  Every check prints "ok: ..." as
-- a NOTICE or stops the script with RAISE EXCEPTION 'FAIL: ...'.  Runs in a
-- transaction that is rolled back (only temp tables are created).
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
\set t_buildings :prefix '_buildings'
\set t_centrelines :prefix '_centrelines'
\set t_truth :prefix '_truth'
\set t_meta :prefix '_meta'
\pset footer off
SET client_min_messages = notice;
BEGIN;

CREATE TEMP VIEW e AS SELECT * FROM :"schema".:"t_edges";
CREATE TEMP VIEW p AS SELECT * FROM :"schema".:"t_parcels";
CREATE TEMP VIEW b AS SELECT * FROM :"schema".:"t_buildings";
CREATE TEMP VIEW c AS SELECT * FROM :"schema".:"t_centrelines";
CREATE TEMP VIEW t AS SELECT * FROM :"schema".:"t_truth";
CREATE TEMP VIEW m AS SELECT * FROM :"schema".:"t_meta";
CREATE TEMP TABLE clock (name text, at timestamptz);
INSERT INTO clock VALUES ('start', clock_timestamp());

\echo '== parcels per culture code'
SELECT culture_code, count(*) AS parcels,
       count(*) FILTER (WHERE postcode IS NOT NULL) AS addressed,
       count(*) FILTER (WHERE cardinality(postcode) > 1) AS multi_postcode
  FROM p GROUP BY 1 ORDER BY 1;
\echo '== sizes'
SELECT (SELECT count(*) FROM p) AS parcels, (SELECT count(*) FROM e) AS edges,
       (SELECT count(*) FROM b) AS buildings, (SELECT count(*) FROM c) AS centrelines,
       (SELECT count(*) FROM t) AS truth_polygons,
       (SELECT value FROM m WHERE key = 'requested_parcels') AS requested;

-- ------------------------------------------------------------ attributes
DO $$
DECLARE n bigint; s int;
BEGIN
  SELECT count(*) INTO n FROM p WHERE culture_code NOT IN ('11', '41', '55', '57', '63', '89');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcels with an unexpected culture code', n; END IF;
  SELECT count(*) INTO n FROM p WHERE (culture_code = '11') <> (postcode IS NOT NULL);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcels: postcode present iff culture 11 violated', n; END IF;
  SELECT count(*) INTO n FROM p WHERE cardinality(postcode) NOT BETWEEN 1 AND 4;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcels with 0 or more than 4 postcodes', n; END IF;
  SELECT count(*) INTO n FROM (SELECT unnest(postcode) pc FROM p UNION ALL SELECT postcode FROM t) x
   WHERE pc !~ '^[1-9][0-9]{3}[A-Z]{2}$' OR substr(pc, 5, 2) IN ('SA', 'SD', 'SS');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % malformed postcodes', n; END IF;
  SELECT count(*) INTO n FROM p WHERE parcel_id !~ '^[A-Z]{3}[0-9]{2} [A-Z] [0-9]+$';
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % malformed parcel ids', n; END IF;
  SELECT count(DISTINCT ST_SRID(geom)) INTO s FROM (SELECT geom FROM e UNION ALL SELECT geom FROM p
      UNION ALL SELECT geom FROM b UNION ALL SELECT geom FROM c UNION ALL SELECT geom FROM t) x;
  IF s <> 1 THEN RAISE EXCEPTION 'FAIL: mixed SRIDs'; END IF;
  SELECT count(*) INTO n FROM m WHERE key = 'parcels' AND value::bigint <> (SELECT count(*) FROM p);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: meta parcel count differs from the table'; END IF;
  SELECT count(*) INTO n FROM p WHERE abs((SELECT count(*) FROM p) - (SELECT value::int FROM m WHERE key = 'requested_parcels'))
      > 0.1 * (SELECT value::int FROM m WHERE key = 'requested_parcels');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: parcel count not within 10%% of the requested number'; END IF;
  RAISE NOTICE 'ok: attributes (culture codes, postcode format, parcel ids, SRID, count within 10%% of request)';
END $$;

-- ------------------------------------------------------------ edges
CREATE TEMP TABLE el AS SELECT edge_id, ST_CurveToLine(geom) AS g, GeometryType(geom) AS gt FROM e;
CREATE INDEX ON el USING gist (g);
ANALYZE el;
DO $$
DECLARE n bigint;
BEGIN
  SELECT count(*) INTO n FROM el WHERE gt NOT IN ('LINESTRING', 'CIRCULARSTRING', 'COMPOUNDCURVE');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % edges of an unexpected type', n; END IF;
  SELECT count(*) INTO n FROM el WHERE NOT ST_IsSimple(g) OR ST_Length(g) < 0.01 OR ST_IsClosed(g);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % edges not simple, closed or shorter than 1 cm', n; END IF;
  RAISE NOTICE 'ok: % edges (% with arcs) are simple, open and longer than 1 cm',
    (SELECT count(*) FROM el), (SELECT count(*) FROM el WHERE gt <> 'LINESTRING');
END $$;
INSERT INTO clock VALUES ('edges', clock_timestamp());

-- no two edges overlap, cross, or touch except at their end points (this also
-- excludes duplicates and edges running through a node)
DO $$
DECLARE n bigint; r record;
BEGIN
  SELECT count(*) INTO n FROM el a JOIN el b ON a.edge_id < b.edge_id AND a.g && b.g
   WHERE ST_Intersects(a.g, b.g) AND NOT ST_Relate(a.g, b.g, 'FF*F*****');
  IF n > 0 THEN
    SELECT a.edge_id AS ea, b.edge_id AS eb, ST_Relate(a.g, b.g) AS rel INTO r FROM el a JOIN el b
      ON a.edge_id < b.edge_id AND a.g && b.g WHERE ST_Intersects(a.g, b.g) AND NOT ST_Relate(a.g, b.g, 'FF*F*****') LIMIT 1;
    RAISE EXCEPTION 'FAIL: % edge pairs overlap or cross (e.g. edges % and %, DE-9IM %)', n, r.ea, r.eb, r.rel;
  END IF;
  RAISE NOTICE 'ok: no two edges overlap, cross or touch in their interiors';
END $$;
INSERT INTO clock VALUES ('edge pairs', clock_timestamp());

-- ------------------------------------------------------------ faces
CREATE TEMP TABLE faces AS
SELECT row_number() OVER () AS fid, geom FROM (SELECT (ST_Dump(ST_Polygonize(g))).geom FROM el) x;
CREATE INDEX ON faces USING gist (geom);
ANALYZE faces;
CREATE TEMP TABLE town AS SELECT ST_Union(geom) AS geom FROM faces;
INSERT INTO clock VALUES ('polygonize', clock_timestamp());
CREATE TEMP TABLE pf AS SELECT p.parcel_id, p.culture_code, p.postcode, p.geom AS pt, f.fid, f.geom AS face
  FROM p JOIN faces f ON ST_Contains(f.geom, p.geom);
CREATE INDEX ON pf (parcel_id);
CREATE INDEX ON pf USING gist (face);
ANALYZE pf;
DO $$
DECLARE nf bigint; np bigint; n bigint; tg geometry; a1 float8; a2 float8; per float8; len float8;
  -- --messy towns: faces without a parcel (river stretches between bridges,
  -- gaps, slivers; check_messy.sql checks what they are)
  nu bigint := coalesce((SELECT value::bigint FROM m WHERE key = 'unparcelled_faces'), 0);
BEGIN
  SELECT count(*) INTO nf FROM faces;
  SELECT count(*) INTO np FROM p;
  IF nf <> np + nu THEN RAISE EXCEPTION 'FAIL: polygonizing the edges gives % faces for % parcels and % unparcelled faces', nf, np, nu; END IF;
  SELECT count(*) INTO n FROM p WHERE NOT EXISTS (SELECT 1 FROM pf WHERE pf.parcel_id = p.parcel_id);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points lie in no face (or on a boundary)', n; END IF;
  SELECT count(*) INTO n FROM (SELECT parcel_id FROM pf GROUP BY 1 HAVING count(*) > 1) x;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points lie in more than one face', n; END IF;
  SELECT count(*) INTO n FROM (SELECT fid FROM pf GROUP BY 1 HAVING count(*) > 1) x;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % faces hold more than one parcel point', n; END IF;
  SELECT count(*) INTO n FROM pf WHERE ST_Distance(pt, ST_Boundary(face)) < 0.5;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points closer than 0.5 m to their boundary', n; END IF;
  SELECT geom INTO tg FROM town;
  IF GeometryType(tg) <> 'POLYGON' OR ST_NumInteriorRings(tg) <> 0 THEN
    RAISE EXCEPTION 'FAIL: the union of the faces is a % with % holes', GeometryType(tg), ST_NumInteriorRings(tg);
  END IF;
  SELECT sum(ST_Area(geom)), sum(ST_Perimeter(geom)) INTO a1, per FROM faces;
  a2 := ST_Area(tg);
  IF abs(a1 - a2) > 1e-6 * a2 THEN RAISE EXCEPTION 'FAIL: face areas % <> town area %', a1, a2; END IF;
  -- every edge bounds two faces, or one face and the outside: no dangles, no cut edges
  SELECT sum(ST_Length(g)) INTO len FROM el;
  IF abs(per - (2 * len - ST_Perimeter(tg))) > 1e-6 * per THEN
    RAISE EXCEPTION 'FAIL: face perimeters % <> 2 x edge length - outline % (dangling or cut edges)', per, 2 * len - ST_Perimeter(tg);
  END IF;
  SELECT count(*) INTO n FROM faces f WHERE NOT EXISTS (SELECT 1 FROM pf WHERE pf.fid = f.fid);
  IF n <> nu THEN RAISE EXCEPTION 'FAIL: % faces without a parcel point, meta says %', n, nu; END IF;
  RAISE NOTICE 'ok: % faces = % parcels + % unparcelled, one point per face, points >= 0.5 m inside, union is one polygon without holes (% ha)',
    nf, np, nu, round((a2 / 10000)::numeric, 1);
END $$;

-- LKI node property: every edge end point is a node of degree >= 3, or lies on the outline
DO $$
DECLARE n bigint; n2 bigint; d3 bigint;
BEGIN
  CREATE TEMP TABLE ends AS
  SELECT ST_X(q) AS x, ST_Y(q) AS y, count(*) AS deg, (array_agg(q))[1] AS q FROM (
    SELECT ST_StartPoint(g) AS q FROM el UNION ALL SELECT ST_EndPoint(g) FROM el) s GROUP BY 1, 2;
  SELECT count(*) INTO n FROM ends WHERE deg = 1;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % dangling edge end points', n; END IF;
  SELECT count(*) INTO n2 FROM ends, town WHERE deg = 2 AND NOT ST_DWithin(q, ST_ExteriorRing(town.geom), 0.0005);
  IF n2 > 0 THEN RAISE EXCEPTION 'FAIL: % edge end points of degree 2 inside the town (not topological nodes)', n2; END IF;
  SELECT count(*) INTO d3 FROM ends WHERE deg >= 3;
  RAISE NOTICE 'ok: % nodes of degree >= 3, % of degree 2 (all on the outline)', d3, (SELECT count(*) FROM ends WHERE deg = 2);
END $$;
INSERT INTO clock VALUES ('faces', clock_timestamp());

-- ------------------------------------------------------------ buildings
DO $$
DECLARE n bigint;
BEGIN
  SELECT count(*) INTO n FROM b LEFT JOIN pf ON pf.parcel_id = b.parcel_id
   WHERE pf.face IS NULL OR NOT ST_ContainsProperly(pf.face, b.geom) OR ST_Distance(b.geom, ST_Boundary(pf.face)) < 0.5;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % buildings not inside their parcel with 0.5 m clearance', n; END IF;
  SELECT count(*) INTO n FROM b WHERE NOT ST_IsValid(geom);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % invalid buildings', n; END IF;
  SELECT count(*) INTO n FROM p WHERE culture_code = '11' AND NOT EXISTS (SELECT 1 FROM b WHERE b.parcel_id = p.parcel_id);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % built-up parcels without a building', n; END IF;
  SELECT count(*) INTO n FROM b JOIN p USING (parcel_id) WHERE p.culture_code <> '11';
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % buildings on parcels that are not built-up', n; END IF;
  RAISE NOTICE 'ok: % buildings inside their parcels (>= 0.5 m from the boundary)', (SELECT count(*) FROM b);
END $$;
INSERT INTO clock VALUES ('buildings', clock_timestamp());

-- ------------------------------------------------------------ truth
CREATE TEMP TABLE tt AS SELECT row_number() OVER () AS tid, * FROM t;
CREATE INDEX ON tt USING gist (geom);
ANALYZE tt;
DO $$
DECLARE n bigint;
BEGIN
  SELECT count(*) INTO n FROM tt WHERE NOT ST_IsValid(geom) OR ST_Area(geom) <= 0 OR side NOT IN ('L', 'R');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % invalid truth polygons', n; END IF;
  SELECT count(*) INTO n FROM tt a JOIN tt b ON a.tid < b.tid AND a.geom && b.geom
   WHERE ST_Relate(a.geom, b.geom, '2********');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % pairs of truth polygons overlap', n; END IF;
  SELECT count(*) INTO n FROM (SELECT street_id, postcode FROM tt GROUP BY 1, 2 HAVING count(DISTINCT side) > 1) x;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % postcodes on both sides of a street', n; END IF;
  SELECT count(*) INTO n FROM (SELECT postcode FROM tt GROUP BY 1 HAVING count(DISTINCT (street_id, side)) > 1) x;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % postcodes on more than one street side', n; END IF;
  SELECT count(*) INTO n FROM tt WHERE NOT EXISTS (SELECT 1 FROM c WHERE c.street_id = tt.street_id AND ST_DWithin(c.geom, tt.geom, 0.002));
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % truth polygons do not reach their street centreline', n; END IF;
  -- parcel points (other than road/water) in truth polygons carry that postcode; single-postcode parcels are covered
  SELECT count(*) INTO n FROM p JOIN tt ON ST_Intersects(tt.geom, p.geom)
   WHERE p.culture_code NOT IN ('41', '89') AND (p.postcode IS NULL OR NOT tt.postcode = ANY (p.postcode));
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcel points inside a truth polygon of another postcode', n; END IF;
  SELECT count(*) INTO n FROM p WHERE cardinality(postcode) = 1
     AND NOT EXISTS (SELECT 1 FROM tt WHERE tt.postcode = p.postcode[1] AND ST_Intersects(tt.geom, p.geom));
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % single-postcode parcels outside the truth polygons of their postcode', n; END IF;
  -- a truth polygon covers its parcels' faces
  SELECT count(*) INTO n FROM pf JOIN tt ON ST_Intersects(tt.geom, pf.pt) AND tt.postcode = pf.postcode[1]
   WHERE NOT ST_Covers(ST_Buffer(tt.geom, 0.01), pf.face);
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % parcels only partly covered by their truth polygon', n; END IF;
  RAISE NOTICE 'ok: % truth polygons valid, disjoint, one street side per postcode, covering their parcels', (SELECT count(*) FROM tt);
END $$;
INSERT INTO clock VALUES ('truth', clock_timestamp());

-- ------------------------------------------------------------ centrelines
DO $$
DECLARE n bigint;
BEGIN
  SELECT count(*) INTO n FROM c JOIN pf ON ST_Intersects(c.geom, pf.face) AND pf.culture_code NOT IN ('41', '89')
   WHERE ST_Relate(c.geom, pf.face, 'T********');
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % centreline/parcel pairs where a centreline runs through a parcel that is not road or water', n; END IF;
  SELECT count(*) INTO n FROM c WHERE NOT ST_IsValid(geom) OR ST_Length(geom) <= 0 OR width <= 0 OR name IS NULL;
  IF n > 0 THEN RAISE EXCEPTION 'FAIL: % bad centrelines', n; END IF;
  RAISE NOTICE 'ok: % centrelines (% of the canal) run over road and water parcels only',
    (SELECT count(*) FROM c), (SELECT count(*) FROM c WHERE name LIKE '%(canal)');
END $$;
INSERT INTO clock VALUES ('centrelines', clock_timestamp());

\echo '== road parcels: junction content, holes'
SELECT count(*) AS road_parcels,
       max(ST_NumInteriorRings(face)) AS max_holes,
       count(*) FILTER (WHERE ST_NumInteriorRings(face) > 0) AS with_holes,
       round(max(ST_Area(face))::numeric) AS max_area_m2
  FROM pf WHERE culture_code = '41';
\echo '== timing (seconds per step)'
SELECT name, round(extract(epoch FROM at - lag(at) OVER (ORDER BY at))::numeric, 2) AS seconds FROM clock ORDER BY at;
ROLLBACK;
\echo 'check_town: all checks passed'
