-- ppc picture renderer: SVG documents of a stored map, made with SQL only.
-- Run by demo/render.sh, which sets these psql variables:
--   map      the map name, as ppc_build_map takes it ('town', 'postcodes.town');
--            an unqualified name is found through search_path
--   bbox     '' or 'xmin,ymin,xmax,ymax' in the map's SRID
--   width    picture width in px
--   stages   'true' or 'false': also Figure 7 (a-f) and Figure 8
--   labels   'true' or 'false': postcode labels on the map
--   out_*    the output file names
-- Everything is kept in pg_temp (temporary functions and tables), so the
-- database is not changed.
\set ON_ERROR_STOP on
\set QUIET on
\pset format unaligned
\pset tuples_only on
\pset footer off
SET client_min_messages = warning;
SET check_function_bodies = off;   -- bodies use temp tables made later
-- ppc's and PostGIS's schemas first, wherever they were installed
SELECT set_config('search_path', string_agg(quote_ident(n.nspname), ', ' ORDER BY e.extname DESC)
                                 || ', ' || current_setting('search_path'), false)
FROM pg_extension e JOIN pg_namespace n ON n.oid = e.extnamespace
WHERE e.extname IN ('ppc', 'postgis') \g /dev/null

SELECT set_config('ppcr.map', :'map', false), set_config('ppcr.bbox', :'bbox', false),
       set_config('ppcr.width', :'width', false), set_config('ppcr.labels', :'labels', false) \g /dev/null

-- ---------------------------------------------------------------------------
-- small helpers
-- ---------------------------------------------------------------------------

-- XML text escaping.
CREATE FUNCTION pg_temp.x(t text) RETURNS text LANGUAGE sql IMMUTABLE AS
$$ SELECT replace(replace(replace(replace(coalesce(t, ''), '&', '&amp;'), '<', '&lt;'), '>', '&gt;'), '"', '&quot;') $$;

-- A number with thousands separators.
CREATE FUNCTION pg_temp.n(v bigint) RETURNS text LANGUAGE sql IMMUTABLE AS
$$ SELECT trim(to_char(v, 'FM999,999,999,999')) $$;

-- A px coordinate, one decimal.
CREATE FUNCTION pg_temp.f(v float8) RETURNS text LANGUAGE sql IMMUTABLE AS
$$ SELECT trim(to_char(round(v::numeric, 1), 'FM999999990.0')) $$;

-- A stable 31-bit hash of a text.
CREATE FUNCTION pg_temp.h(t text) RETURNS integer LANGUAGE sql IMMUTABLE AS
$$ SELECT (('x' || substr(md5(coalesce(t, '')), 1, 8))::bit(32)::bigint % 2147483647)::integer $$;

-- The postcode palette: 9 hue families, a darker and a lighter tone each
-- (Tableau 20 without its greys). Colour i belongs to family i / 2.
CREATE FUNCTION pg_temp.palette() RETURNS text[] LANGUAGE sql IMMUTABLE AS
$$ SELECT ARRAY['#4e79a7','#a0cbe8','#f28e2b','#ffbe7d','#59a14f','#8cd17d','#b6992d','#f1ce63',
                '#499894','#86bcb6','#e15759','#ff9d9a','#d37295','#fabfd2','#b07aa1','#d4a6c8',
                '#9d7660','#d7b5a6'] $$;

-- Colour of "no postcode" (faces no postcode could reach).
CREATE FUNCTION pg_temp.nopc() RETURNS text LANGUAGE sql IMMUTABLE AS $$ SELECT '#bdbdbd' $$;

-- ---------------------------------------------------------------------------
-- the map and the view
-- ---------------------------------------------------------------------------
DO $$
DECLARE
  m record;
  b float8[];
  x0 float8; y0 float8; x1 float8; y1 float8;
  w integer := current_setting('ppcr.width')::integer;
  mw float8; mh float8; s float8; pad float8; cx float8; cy float8; maxh float8;
  units text;
  found_map boolean := false;
BEGIN
  -- the map the name means (through search_path, as ppc's functions find it)
  BEGIN
    SELECT * INTO m FROM ppc.maps x WHERE x.region_table = ppc_map_table(current_setting('ppcr.map'), 'regions');
    found_map := FOUND;
  EXCEPTION WHEN undefined_object OR invalid_name OR name_too_long OR invalid_parameter_value THEN
    found_map := false;
  END;
  IF NOT found_map THEN
    RAISE EXCEPTION 'render: there is no map "%" (of those you can read, in ppc.maps)', current_setting('ppcr.map')
      USING HINT = 'Build one with ppc_build_map(edges, parcels, map_name => ...), or pass --map NAME: '
                   || coalesce((SELECT string_agg(qualified_name, ', ' ORDER BY qualified_name) FROM ppc.maps), 'no maps stored');
  END IF;
  IF current_setting('ppcr.bbox') <> '' THEN
    b := string_to_array(current_setting('ppcr.bbox'), ',')::float8[];
    IF cardinality(b) <> 4 OR b[3] <= b[1] OR b[4] <= b[2] THEN
      RAISE EXCEPTION 'render: --bbox must be xmin,ymin,xmax,ymax with xmin < xmax and ymin < ymax, got "%"',
        current_setting('ppcr.bbox');
    END IF;
    x0 := b[1]; y0 := b[2]; x1 := b[3]; y1 := b[4];
  ELSE
    SELECT ST_XMin(e), ST_YMin(e), ST_XMax(e), ST_YMax(e) INTO x0, y0, x1, y1
    FROM (SELECT ST_Extent(geom)::box2d AS e FROM ppc_map_faces(m.qualified_name)) q;
    IF x0 IS NULL THEN RAISE EXCEPTION 'render: map "%" has no faces', m.name; END IF;
    pad := greatest(x1 - x0, y1 - y0) * 0.015;
    x0 := x0 - pad; y0 := y0 - pad; x1 := x1 + pad; y1 := y1 + pad;
  END IF;
  -- map area: full width, height from the aspect ratio, at most 1.3 x width
  mw := w; s := mw / (x1 - x0); mh := s * (y1 - y0); maxh := 1.3 * w;
  IF mh > maxh THEN                 -- tall view: widen the view instead
    s := maxh / (y1 - y0); mh := maxh;
    cx := (x0 + x1) / 2; x0 := cx - mw / s / 2; x1 := cx + mw / s / 2;
  ELSIF mh < 0.35 * w THEN          -- very flat view: make it taller
    mh := 0.35 * w; cy := (y0 + y1) / 2; y0 := cy - mh / s / 2; y1 := cy + mh / s / 2;
  END IF;
  SELECT CASE WHEN proj4text LIKE '%+units=m%' THEN 'm' WHEN proj4text LIKE '%+units=us-ft%' THEN 'us-ft'
              WHEN proj4text LIKE '%+units=ft%' THEN 'ft' WHEN proj4text LIKE '%longlat%' THEN 'deg' ELSE 'm' END
  INTO units FROM spatial_ref_sys WHERE srid = m.srid;
  CREATE TEMP TABLE _v AS
    SELECT m.name AS map, m.qualified_name AS qmap, m.srid, m.edges_table, m.parcels_table, m.parameters, m.stats, m.q AS map_q,
           x0, y0, x1, y1, s, w, mw, mh::integer AS mh, coalesce(units, 'm') AS units,
           current_setting('ppcr.bbox') <> '' AS zoomed,
           ST_MakeEnvelope(x0 - 4 / s, y0 - 4 / s, x1 + 4 / s, y1 + 4 / s, m.srid) AS box;
  -- px(g): the SVG path data of polygons g clipped to the view (plus 4 px)
  -- in px coordinates (origin top left of the map area), relative, 1
  -- decimal. Vertices that round onto the one before (closer than 0.05 px)
  -- are left out; nothing else is simplified.
  EXECUTE format($f$
    CREATE FUNCTION pg_temp.px(g geometry) RETURNS text LANGUAGE sql IMMUTABLE AS $b$
      SELECT ST_AsSVG(ST_RemoveRepeatedPoints(ST_Affine(
               CASE WHEN g @ %1$L::geometry THEN g ELSE ST_CollectionExtract(ST_ClipByBox2D(g, %1$L::geometry)) END,
               %2$s, 0, 0, %2$s, %3$s, %4$s), 0.05), 1, 1)
    $b$ $f$, (SELECT box FROM _v), s, -s * x0, -s * y1);
  -- pxl(g): the same for lines; lines shorter than 0.25 px are left out.
  EXECUTE format($f$
    CREATE FUNCTION pg_temp.pxl(g geometry) RETURNS text LANGUAGE sql IMMUTABLE AS $b$
      SELECT CASE WHEN ST_Length(g) * %2$s < 0.25 THEN '' ELSE
             ST_AsSVG(ST_RemoveRepeatedPoints(ST_Affine(
               CASE WHEN g @ %1$L::geometry THEN g ELSE ST_CollectionExtract(ST_ClipByBox2D(g, %1$L::geometry), 2) END,
               %2$s, 0, 0, %2$s, %3$s, %4$s), 0.05), 1, 1) END
    $b$ $f$, (SELECT box FROM _v), s, -s * x0, -s * y1);
  -- the clip polygon of the view (for area/label computations)
  EXECUTE format($f$
    CREATE FUNCTION pg_temp.clip(g geometry) RETURNS geometry LANGUAGE sql IMMUTABLE AS $b$
      SELECT CASE WHEN g @ %1$L::geometry THEN g ELSE ST_CollectionExtract(ST_ClipByBox2D(g, %1$L::geometry)) END
    $b$ $f$, (SELECT box FROM _v));
  EXECUTE format($f$
    CREATE FUNCTION pg_temp.tx(x float8) RETURNS float8 LANGUAGE sql IMMUTABLE AS $b$ SELECT (x - %1$s) * %2$s $b$
  $f$, x0, s);
  EXECUTE format($f$
    CREATE FUNCTION pg_temp.ty(y float8) RETURNS float8 LANGUAGE sql IMMUTABLE AS $b$ SELECT (%1$s - y) * %2$s $b$
  $f$, y1, s);
END
$$;

-- ---------------------------------------------------------------------------
-- the stored map in view, and a colour per postcode
-- ---------------------------------------------------------------------------
CREATE TEMP TABLE _face AS
  SELECT f.face_id, f.origin, f.postcodes, array_to_string(f.postcodes, ',') AS key, f.iteration, f.q, f.geom
  FROM _v, ppc_map_faces(_v.qmap) f WHERE f.geom && _v.box;
CREATE TEMP TABLE _region AS
  SELECT r.region_id, r.postcode AS key, r.postcodes, r.n_faces, r.n_addressed, r.n_parts, r.q, r.area,
         pg_temp.clip(r.geom) AS geom
  FROM _v, ppc_map_regions(_v.qmap) r WHERE r.geom && _v.box;
CREATE TEMP TABLE _edge AS
  SELECT e.kind, e.geom FROM _v, ppc_map_edges(_v.qmap) e WHERE e.geom && _v.box;

-- Postcode adjacency over the whole map (so that the colours do not change
-- with --bbox), then a greedy colouring in a hash order: a postcode takes
-- the first colour from its hash on whose family no neighbour has and that
-- no neighbour's neighbour has; failing that, one whose family no
-- neighbour has; failing that, one no neighbour has.
CREATE TEMP TABLE _adj AS
  SELECT DISTINCT kl AS a, kr AS b FROM (
    SELECT array_to_string(l.postcodes, ',') AS kl, array_to_string(r.postcodes, ',') AS kr
    FROM ppc_map_edges((SELECT qmap FROM _v)) e
    JOIN ppc_map_faces((SELECT qmap FROM _v)) l ON l.face_id = e.left_face
    JOIN ppc_map_faces((SELECT qmap FROM _v)) r ON r.face_id = e.right_face) q
  WHERE kl <> kr;
INSERT INTO _adj SELECT b, a FROM _adj EXCEPT SELECT a, b FROM _adj;
CREATE INDEX ON _adj (a);
ANALYZE _adj;
CREATE TEMP TABLE _colour (key text PRIMARY KEY, ci integer NOT NULL);
DO $$
DECLARE
  k text; n integer := cardinality(pg_temp.palette()); start integer; c integer; chosen integer;
  c1 integer[]; c2 integer[];
BEGIN
  FOR k IN SELECT r.postcode FROM _v, ppc_map_regions(_v.qmap) r
           WHERE r.postcode IS NOT NULL GROUP BY r.postcode ORDER BY md5(r.postcode) LOOP
    SELECT coalesce(array_agg(DISTINCT c.ci), '{}') INTO c1 FROM _adj j JOIN _colour c ON c.key = j.b WHERE j.a = k;
    SELECT coalesce(array_agg(DISTINCT c.ci), '{}') INTO c2
      FROM _adj j JOIN _adj j2 ON j2.a = j.b JOIN _colour c ON c.key = j2.b WHERE j.a = k AND j2.b <> k;
    start := pg_temp.h(k) % n; chosen := NULL;
    FOR i IN 0 .. n - 1 LOOP
      c := (start + i) % n;
      IF NOT (c = ANY (c1 || c2)) AND NOT (c # 1 = ANY (c1)) THEN chosen := c; EXIT; END IF;
    END LOOP;
    IF chosen IS NULL THEN
      FOR i IN 0 .. n - 1 LOOP
        c := (start + i) % n;
        IF NOT (c = ANY (c1)) AND NOT (c # 1 = ANY (c1)) THEN chosen := c; EXIT; END IF;
      END LOOP;
    END IF;
    IF chosen IS NULL THEN
      FOR i IN 0 .. n - 1 LOOP
        c := (start + i) % n;
        IF NOT (c = ANY (c1)) THEN chosen := c; EXIT; END IF;
      END LOOP;
    END IF;
    INSERT INTO _colour VALUES (k, coalesce(chosen, start));
  END LOOP;
END
$$;
-- The colour of a postcode key (postcodes joined with ','). Keys that are
-- no region's (possible in stage a) get their hash colour.
CREATE FUNCTION pg_temp.kc(k text) RETURNS text LANGUAGE sql STABLE AS $$
  SELECT CASE WHEN k IS NULL OR k = '' THEN pg_temp.nopc()
              ELSE (pg_temp.palette())[1 + coalesce((SELECT ci FROM _colour WHERE key = k),
                                                    pg_temp.h(k) % cardinality(pg_temp.palette()))] END
$$;

-- ---------------------------------------------------------------------------
-- layers (each returns SVG elements in px coordinates of the map area)
-- ---------------------------------------------------------------------------

-- Polygons grouped by fill: one path per fill colour.
--   q: a query returning (fill text, geom geometry)
CREATE FUNCTION pg_temp.fills(q text, attrs text DEFAULT '') RETURNS text LANGUAGE plpgsql AS $$
DECLARE r text;
BEGIN
  EXECUTE format($s$
    SELECT string_agg(format('<path fill="%%s"%%s d="%%s"/>', fill, %L, d), E'\n' ORDER BY fill)
    FROM (SELECT fill, string_agg(d, ' ') AS d
          FROM (SELECT fill, pg_temp.px(geom) AS d FROM (%s) q) p WHERE d <> '' GROUP BY fill) g
  $s$, attrs, q) INTO r;
  RETURN coalesce(r, '');
END
$$;

-- Lines (or polygon outlines) in one path.
CREATE FUNCTION pg_temp.lines(q text, attrs text) RETURNS text LANGUAGE plpgsql AS $$
DECLARE r text;
BEGIN
  EXECUTE format($s$
    SELECT string_agg(d, ' ') FROM (SELECT pg_temp.pxl(geom) AS d FROM (%s) q) p WHERE d <> ''
  $s$, q) INTO r;
  RETURN CASE WHEN r IS NULL THEN '' ELSE format('<path fill="none" %s d="%s"/>', attrs, r) END;
END
$$;

-- Polygon outlines in one path (the boundary of each polygon).
CREATE FUNCTION pg_temp.outlines(q text, attrs text) RETURNS text LANGUAGE plpgsql AS $$
DECLARE r text;
BEGIN
  EXECUTE format($s$
    SELECT string_agg(d, ' ') FROM (SELECT pg_temp.px(geom) AS d FROM (%s) q) p WHERE d <> ''
  $s$, q) INTO r;
  RETURN CASE WHEN r IS NULL THEN '' ELSE format('<path fill="none" %s d="%s"/>', attrs, r) END;
END
$$;

-- The face boundaries of the stored map: thin; the cuts of split_multi
-- dashed (they follow nothing on the ground); the skeleton cuts between
-- infrastructure parts thinner, and only from 0.3 px per metre on (below
-- that they are a grey haze over the roads, and half the file).
CREATE FUNCTION pg_temp.face_edges(opacity float8 DEFAULT 1) RETURNS text LANGUAGE sql AS $$
  SELECT pg_temp.lines('SELECT geom FROM _edge WHERE kind = ''boundary''',
           format('stroke="#000" stroke-opacity="%s" stroke-width="0.5"', round((0.30 * opacity)::numeric, 2)))
  || E'\n' ||
         pg_temp.lines('SELECT geom FROM _edge WHERE kind = ''split''',
           format('stroke="#000" stroke-opacity="%s" stroke-width="0.5" stroke-dasharray="2 2"',
                  round((0.45 * opacity)::numeric, 2)))
  || E'\n' ||
         CASE WHEN (SELECT s FROM _v) >= 0.3 THEN
         pg_temp.lines('SELECT geom FROM _edge WHERE kind = ''skeleton''',
           format('stroke="#000" stroke-opacity="%s" stroke-width="0.4"', round((0.16 * opacity)::numeric, 2)))
         ELSE '' END
$$;

-- Region paths as <defs> with ids (pfx || region_id), for fills, hatches
-- and strokes through <use>.
CREATE FUNCTION pg_temp.region_defs(pfx text) RETURNS text LANGUAGE sql AS $$
  SELECT '<defs>' || coalesce(string_agg(format('<path id="%s%s" d="%s"/>', pfx, region_id, d), E'\n'), '') || '</defs>'
  FROM (SELECT region_id, pg_temp.px(geom) AS d FROM _region) r WHERE d <> ''
$$;
CREATE FUNCTION pg_temp.region_uses(pfx text, what text) RETURNS text LANGUAGE sql AS $$
  SELECT coalesce(string_agg(
           CASE what
             WHEN 'fill' THEN format('<use xlink:href="#%s%s" fill="%s"/>', pfx, region_id, pg_temp.kc(key))
             WHEN 'hatch' THEN CASE WHEN cardinality(postcodes) > 1
                                    THEN format('<use xlink:href="#%s%s" fill="url(#hatch)"/>', pfx, region_id) END
             WHEN 'nopc' THEN CASE WHEN key IS NULL
                                   THEN format('<use xlink:href="#%s%s" fill="url(#nopc)"/>', pfx, region_id) END
             ELSE format('<use xlink:href="#%s%s"/>', pfx, region_id)
           END, E'\n' ORDER BY region_id), '')
  FROM _region WHERE NOT ST_IsEmpty(geom)
$$;

-- Region labels: the text at the centre of the largest inscribed circle of
-- the region's largest part in view, sized to fit.
CREATE FUNCTION pg_temp.label_circles() RETURNS void LANGUAGE plpgsql AS $$
BEGIN
  IF to_regclass('pg_temp._circle') IS NOT NULL THEN RETURN; END IF;
  CREATE TEMP TABLE _circle AS
  WITH part AS (
    SELECT DISTINCT ON (region_id) region_id, key, q, d.geom
    FROM _region, ST_Dump(geom) d
    WHERE NOT ST_IsEmpty(_region.geom)
    ORDER BY region_id, ST_Area(d.geom) DESC)
  SELECT region_id, key, q, c.center, c.radius
  FROM part, _v, LATERAL ST_MaximumInscribedCircle(part.geom) c
  WHERE ST_Area(part.geom) * _v.s * _v.s > 150;
END
$$;
CREATE FUNCTION pg_temp.region_labels(what text DEFAULT 'postcode') RETURNS text LANGUAGE plpgsql AS $$
DECLARE r text;
BEGIN
  PERFORM pg_temp.label_circles();
  WITH c AS (
    SELECT region_id, CASE what WHEN 'q' THEN to_char(q, 'FM0.00') ELSE coalesce(key, '–') END AS label,
           center, radius
    FROM _circle),
  l AS (
    SELECT label, pg_temp.tx(ST_X(center)) AS x, pg_temp.ty(ST_Y(center)) AS y,
           least(24.0, radius * _v.s * 0.9, 3.4 * radius * _v.s / greatest(char_length(label), 1)) AS fs
    FROM c, _v)
  SELECT coalesce('<g font-family="DejaVu Sans, sans-serif" text-anchor="middle" fill="#111" stroke="#fff" '
                  || 'stroke-width="2.6" stroke-opacity=".85" paint-order="stroke" stroke-linejoin="round">'
                  || string_agg(format('<text x="%s" y="%s" font-size="%s">%s</text>', pg_temp.f(x),
                                       pg_temp.f(y + fs * 0.36), pg_temp.f(fs), pg_temp.x(label)), E'\n')
                  || '</g>', '') INTO r
  FROM l WHERE fs >= 8;
  RETURN r;
END
$$;

-- ---------------------------------------------------------------------------
-- the document: header (title), map area, footer (scale bar, legend)
-- ---------------------------------------------------------------------------

-- Shared <defs>: hatches for regions with several postcodes and regions
-- without a postcode.
CREATE FUNCTION pg_temp.defs() RETURNS text LANGUAGE sql IMMUTABLE AS $$
  SELECT '<defs>'
    || '<pattern id="hatch" patternUnits="userSpaceOnUse" width="7" height="7" patternTransform="rotate(45)">'
    || '<rect width="2.2" height="7" fill="#000" fill-opacity=".38"/></pattern>'
    || '<pattern id="nopc" patternUnits="userSpaceOnUse" width="8" height="8" patternTransform="rotate(-45)">'
    || '<rect width="1.6" height="8" fill="#c00" fill-opacity=".55"/></pattern>'
    || '</defs>'
$$;

-- A scale bar: about a fifth of the width, 1/2/5 x 10^k units, 4 blocks.
CREATE FUNCTION pg_temp.scalebar(x float8, y float8, scale float8 DEFAULT 1) RETURNS text LANGUAGE sql AS $$
  WITH t AS (SELECT _v.s, _v.units, _v.w * 0.18 / _v.s AS target FROM _v),
  l AS (SELECT s, units, (SELECT v FROM unnest(ARRAY[1, 2, 2.5, 5]::float8[]) u,
                           LATERAL (SELECT u * 10 ^ floor(log(target / u))) p(v)
                           ORDER BY abs(ln(v / target)) LIMIT 1) AS len FROM t),
  p AS (SELECT len, units, len * s * scale AS px FROM l)
  SELECT format('<g font-family="DejaVu Sans, sans-serif" font-size="%s" fill="#222">', 12 * scale)
    || string_agg(format('<rect x="%s" y="%s" width="%s" height="%s" fill="%s" stroke="#222" stroke-width="%s"/>',
                         pg_temp.f(x + i * px / 4), pg_temp.f(y), pg_temp.f(px / 4), pg_temp.f(6 * scale),
                         CASE WHEN i % 2 = 0 THEN '#222' ELSE '#fff' END, 0.8 * scale), '')
    || format('<text x="%s" y="%s" text-anchor="middle">0</text>', pg_temp.f(x), pg_temp.f(y - 4 * scale))
    || format('<text x="%s" y="%s" text-anchor="middle">%s</text>', pg_temp.f(x + px / 2), pg_temp.f(y - 4 * scale),
              trim(to_char(len / 2, 'FM999999990.##'), '.'))
    || format('<text x="%s" y="%s" text-anchor="middle">%s %s</text>', pg_temp.f(x + px), pg_temp.f(y - 4 * scale),
              trim(to_char(len, 'FM999999990.##'), '.'), units)
    || '</g>'
  FROM p, generate_series(0, 3) i GROUP BY len, units, px
$$;

-- Legend items: (kind, style, label) with kind 'fill' (style = fill
-- attributes), 'line' (style = stroke attributes) or 'text'. Laid out left
-- to right from x, wrapping before x_max.
CREATE TYPE pg_temp.li AS (kind text, style text, label text);
CREATE FUNCTION pg_temp.legend(items pg_temp.li[], x float8, y float8, x_max float8, scale float8 DEFAULT 1)
RETURNS text LANGUAGE plpgsql AS $$
DECLARE
  it pg_temp.li; cx float8 := x; cy float8 := y; out text := ''; wd float8;
  fs float8 := 12 * scale; sw float8 := 16 * scale;
BEGIN
  FOREACH it IN ARRAY items LOOP
    wd := sw + 5 * scale + char_length(it.label) * fs * 0.58 + 16 * scale;
    IF it.kind = 'break' OR (cx > x AND cx + wd > x_max) THEN
      cx := x; cy := cy + 20 * scale;
      IF it.kind = 'break' THEN CONTINUE; END IF;
    END IF;
    IF it.kind = 'fill' THEN   -- style: fill attributes, layers separated by '|'
      out := out || (SELECT string_agg(format('<rect x="%s" y="%s" width="%s" height="%s" %s stroke="#444" stroke-width="%s"/>',
                                              pg_temp.f(cx), pg_temp.f(cy - 10 * scale), pg_temp.f(sw), pg_temp.f(12 * scale),
                                              layer, 0.6 * scale), '')
                     FROM unnest(string_to_array(it.style, '|')) layer);
    ELSIF it.kind = 'line' THEN
      out := out || format('<line x1="%s" y1="%s" x2="%s" y2="%s" %s/>', pg_temp.f(cx), pg_temp.f(cy - 4 * scale),
                           pg_temp.f(cx + sw), pg_temp.f(cy - 4 * scale), it.style);
    END IF;
    IF it.kind = 'text' THEN
      out := out || format('<text x="%s" y="%s" font-weight="bold">%s</text>', pg_temp.f(cx), pg_temp.f(cy),
                           pg_temp.x(it.label));
      cx := cx + char_length(it.label) * fs * 0.62 + 8 * scale;
    ELSE
      out := out || format('<text x="%s" y="%s">%s</text>', pg_temp.f(cx + sw + 5 * scale), pg_temp.f(cy),
                           pg_temp.x(it.label));
      cx := cx + wd;
    END IF;
  END LOOP;
  RETURN format('<g font-family="DejaVu Sans, sans-serif" font-size="%s" fill="#222">', fs) || out || '</g>';
END
$$;
-- How many legend rows the items need (to size the footer).
CREATE FUNCTION pg_temp.legend_rows(items pg_temp.li[], x float8, x_max float8, scale float8 DEFAULT 1)
RETURNS integer LANGUAGE plpgsql AS $$
DECLARE it pg_temp.li; cx float8 := x; rows integer := 1; wd float8; fs float8 := 12 * scale;
BEGIN
  FOREACH it IN ARRAY items LOOP
    wd := CASE WHEN it.kind = 'text' THEN char_length(it.label) * fs * 0.62 + 8 * scale
               ELSE 16 * scale + 5 * scale + char_length(it.label) * fs * 0.58 + 16 * scale END;
    IF it.kind = 'break' OR (cx > x AND cx + wd > x_max) THEN
      cx := x; rows := rows + 1;
      IF it.kind = 'break' THEN CONTINUE; END IF;
    END IF;
    cx := cx + wd;
  END LOOP;
  RETURN rows;
END
$$;

-- The postcode legend: the postcodes in view with their colours (at most
-- 14, the largest), or a note that each postcode has its colour.
CREATE FUNCTION pg_temp.postcode_items() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  WITH k AS (SELECT key, sum(ST_Area(geom)) AS a FROM _region WHERE key IS NOT NULL AND NOT ST_IsEmpty(geom)
             GROUP BY key),
  n AS (SELECT count(*) AS n FROM k)
  SELECT CASE WHEN n <= 14
    THEN ARRAY(SELECT (('fill', format('fill="%s"', pg_temp.kc(key)), key))::pg_temp.li FROM k ORDER BY key)
    ELSE ARRAY[('fill', 'fill="#4e79a7"', 'a colour per postcode (' || n || ' in view)')::pg_temp.li] END
  FROM n
$$;

-- The header: title and subtitle lines.
CREATE FUNCTION pg_temp.header(title text, sub text) RETURNS text LANGUAGE sql AS $$
  SELECT format('<g font-family="DejaVu Sans, sans-serif" fill="#111"><text x="16" y="30" font-size="22" '
                || 'font-weight="bold">%s</text><text x="16" y="54" font-size="14" fill="#444">%s</text></g>',
                pg_temp.x(title), pg_temp.x(sub))
$$;

-- The standard subtitle: counts, Q, source tables, view.
CREATE FUNCTION pg_temp.subtitle() RETURNS text LANGUAGE sql AS $$ SELECT sub FROM _sub $$;
CREATE FUNCTION pg_temp.subtitle0() RETURNS text LANGUAGE sql AS $$
  SELECT format('%s regions, %s postcodes, %s faces (%s addressed, %s parts of %s infrastructure), Q = %s · %s / %s · EPSG:%s%s',
    pg_temp.n((SELECT count(*) FROM ppc_map_regions(_v.qmap))),
    pg_temp.n((SELECT count(DISTINCT p) FROM ppc_map_regions(_v.qmap), unnest(postcodes) p)),
    pg_temp.n((SELECT count(*) FROM ppc_map_faces(_v.qmap))),
    pg_temp.n((SELECT count(*) FROM ppc_map_faces(_v.qmap) WHERE origin = 'addressed')),
    pg_temp.n((SELECT count(*) FROM ppc_map_faces(_v.qmap) WHERE origin = 'infrastructure')),
    pg_temp.n(coalesce((_v.stats->>'infrastructure_faces')::bigint, 0)),
    to_char(_v.map_q, 'FM0.000'), _v.edges_table, _v.parcels_table, _v.srid,
    CASE WHEN _v.zoomed THEN format(' · view %s,%s – %s,%s', round(_v.x0::numeric), round(_v.y0::numeric),
                                    round(_v.x1::numeric), round(_v.y1::numeric)) ELSE '' END)
  FROM _v
$$;

-- A whole document, and its height.
CREATE FUNCTION pg_temp.doc_h(items pg_temp.li[]) RETURNS integer LANGUAGE sql AS $$
  SELECT 68 + _v.mh + 22 + 20 * pg_temp.legend_rows(items, 16 + 0.18 * _v.w + 60, _v.w - 16) + 10 FROM _v
$$;
CREATE FUNCTION pg_temp.doc(title text, sub text, body text, items pg_temp.li[]) RETURNS text LANGUAGE sql AS $$
  WITH d AS (SELECT _v.w, _v.mh, 68 AS hh, pg_temp.doc_h(items) AS h FROM _v)
  SELECT format('<?xml version="1.0" encoding="UTF-8"?>' || E'\n'
                || '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
                || 'width="%s" height="%s" viewBox="0 0 %s %s">', w, h, w, h) || E'\n'
    || pg_temp.defs() || E'\n'
    || format('<rect width="%s" height="%s" fill="#fff"/>', w, h) || E'\n'
    || pg_temp.header(title, sub) || E'\n'
    || format('<svg x="0" y="%s" width="%s" height="%s" viewBox="0 0 %s %s" overflow="hidden">', hh, w, mh, w, mh)
    || E'\n' || body || E'\n</svg>\n'
    || format('<rect x="0.5" y="%s" width="%s" height="%s" fill="none" stroke="#888"/>', hh + 0.5, w - 1, mh - 1)
    || E'\n' || pg_temp.scalebar(16, hh + mh + 30) || E'\n'
    || pg_temp.legend(items, 16 + 0.18 * w + 60, hh + mh + 30, w - 16) || E'\n</svg>\n'
  FROM d
$$;

-- ---------------------------------------------------------------------------
-- the pictures' bodies
-- ---------------------------------------------------------------------------

-- The final map (Figure 7 f): regions in their postcode colour,
-- infrastructure parts lighter, thin face boundaries, thick region
-- boundaries, hatched regions with several postcodes, labels.
CREATE FUNCTION pg_temp.body_map(pfx text) RETURNS text LANGUAGE sql AS $$
  SELECT '<g fill-rule="evenodd">' || pg_temp.region_defs(pfx) || E'\n'
    || pg_temp.region_uses(pfx, 'fill') || E'\n'
    || pg_temp.fills('SELECT ''#fff'' AS fill, geom FROM _face WHERE origin = ''infrastructure''',
                     ' fill-opacity="0.5"') || E'\n'
    || pg_temp.region_uses(pfx, 'hatch') || E'\n' || pg_temp.region_uses(pfx, 'nopc') || E'\n'
    || pg_temp.face_edges() || E'\n'
    || '<g fill="none" stroke="#1b1b1b" stroke-width="1.7" stroke-linejoin="round">'
    || pg_temp.region_uses(pfx, 'stroke') || '</g>' || E'\n'
    || CASE WHEN current_setting('ppcr.labels')::boolean THEN pg_temp.region_labels() ELSE '' END
    || '</g>'
$$;
CREATE FUNCTION pg_temp.items_map() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT pg_temp.postcode_items() || ARRAY[
    ('fill', 'fill="#4e79a7" fill-opacity=".5"', 'lighter: infrastructure part')]::pg_temp.li[]
    || CASE WHEN EXISTS (SELECT 1 FROM _region WHERE cardinality(postcodes) > 1 AND NOT ST_IsEmpty(geom))
            THEN ARRAY[('fill', 'fill="#fff"|fill="url(#hatch)"', 'several postcodes')::pg_temp.li] ELSE '{}' END
    || CASE WHEN EXISTS (SELECT 1 FROM _region WHERE key IS NULL AND NOT ST_IsEmpty(geom))
            THEN ARRAY[('fill', format('fill="%s"|fill="url(#nopc)"', pg_temp.nopc()), 'no postcode')::pg_temp.li]
            ELSE '{}' END
    || ARRAY[('line', 'stroke="#1b1b1b" stroke-width="1.7"', 'region boundary'),
             ('line', 'stroke="#000" stroke-opacity=".4" stroke-width="1"', 'face boundary')]::pg_temp.li[]
$$;

-- Figure 7 e: faces by the M3 iteration that gave them their postcode.
CREATE FUNCTION pg_temp.iter_colour(i integer) RETURNS text LANGUAGE sql IMMUTABLE AS $$
  SELECT CASE WHEN i IS NULL THEN '#000000' WHEN i = 0 THEN '#dde5ee'
              ELSE (ARRAY['#fdd835','#fb9a29','#ec5d2a','#c9302c','#98185a','#5e1a74','#2c115f'])[least(i, 7)] END
$$;
CREATE FUNCTION pg_temp.body_iter() RETURNS text LANGUAGE sql AS $$
  SELECT '<g fill-rule="evenodd">'
    || pg_temp.fills('SELECT pg_temp.iter_colour(iteration) AS fill, geom FROM _face') || E'\n'
    || pg_temp.face_edges(1.3) || E'\n' || '</g>'
$$;
CREATE FUNCTION pg_temp.items_iter() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT ARRAY(
    SELECT (('fill', format('fill="%s"', pg_temp.iter_colour(iteration)),
             CASE WHEN iteration IS NULL THEN 'unassignable' WHEN iteration = 0 THEN 'addressed (0)'
                  WHEN iteration >= 7 THEN 'iteration ≥ 7' ELSE 'iteration ' || iteration END
             || ': ' || pg_temp.n(n)))::pg_temp.li
    FROM (SELECT least(iteration, 7) AS iteration, count(*) AS n FROM _v, ppc_map_faces(_v.qmap) mf
          GROUP BY 1) q
    ORDER BY iteration NULLS LAST)
$$;

-- Figure 8: faces shaded by q, lighter = better (white at q = 1).
CREATE FUNCTION pg_temp.q_colour(q float8) RETURNS text LANGUAGE sql IMMUTABLE AS $$
  -- from #fbfbfb (q = 1) to #2b1d5c (q = 0.3 or lower), in 20 steps
  SELECT format('#%s%s%s', lpad(to_hex(round(251 + (43 - 251) * t)::integer), 2, '0'),
                lpad(to_hex(round(251 + (29 - 251) * t)::integer), 2, '0'),
                lpad(to_hex(round(251 + (92 - 251) * t)::integer), 2, '0'))
  FROM (SELECT round(least(1, greatest(0, (1 - q) / 0.7)) * 20) / 20 AS t) s
$$;
CREATE FUNCTION pg_temp.body_q(pfx text) RETURNS text LANGUAGE sql AS $$
  SELECT '<g fill-rule="evenodd">' || pg_temp.region_defs(pfx) || E'\n'
    || pg_temp.fills('SELECT pg_temp.q_colour(q) AS fill, geom FROM _face') || E'\n'
    || pg_temp.face_edges(0.8) || E'\n'
    || '<g fill="none" stroke="#1b1b1b" stroke-width="1.7" stroke-linejoin="round">'
    || pg_temp.region_uses(pfx, 'stroke') || '</g>' || E'\n'
    || CASE WHEN current_setting('ppcr.labels')::boolean THEN pg_temp.region_labels('q') ELSE '' END
    || '</g>'
$$;
CREATE FUNCTION pg_temp.items_q() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT ARRAY(SELECT (('fill', format('fill="%s"', pg_temp.q_colour(v)),
                        'q ' || to_char(v, 'FM0.00') || CASE WHEN i IS NOT NULL THEN ' (i=' || i || ')' ELSE '' END))::pg_temp.li
               FROM (VALUES (1.0::float8, 0), (1 / sqrt(2), 1), (1 / sqrt(3), 2), (0.5, 3), (1 / sqrt(5), 4),
                            (1 / sqrt(7), 6), (0.0, NULL)) v(v, i))
    || ARRAY[('line', 'stroke="#1b1b1b" stroke-width="1.7"', 'region boundary; label: region q')::pg_temp.li]
$$;


-- ---------------------------------------------------------------------------
-- Figure 7 a-d: from the map's input tables, computed with --stages
-- ---------------------------------------------------------------------------

-- a: the M1 faces coloured by their parcel's postcode; infrastructure grey
-- (water blue), faces without postcode white.
CREATE FUNCTION pg_temp.m1_fill(postcodes text[], is_infra boolean, kind text) RETURNS text LANGUAGE sql STABLE AS $$
  SELECT CASE WHEN is_infra THEN CASE kind WHEN 'water' THEN '#9ecae1' WHEN 'rail' THEN '#8f8f8f' ELSE '#c4c4c4' END
              WHEN postcodes IS NULL THEN '#ffffff'
              ELSE pg_temp.kc(array_to_string(postcodes, ',')) END
$$;
-- The M1 faces and the input edges, drawn once (_m1_svg) and reused.
CREATE FUNCTION pg_temp.body_a(opacity float8 DEFAULT 1, infra boolean DEFAULT true) RETURNS text LANGUAGE sql AS $$
  SELECT format('<g fill-rule="evenodd" opacity="%s">', opacity)
    || CASE WHEN infra THEN faces ELSE faces_noinfra END || E'\n' || edges || '</g>'
  FROM _m1_svg
$$;
CREATE FUNCTION pg_temp.items_a() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT pg_temp.postcode_items() || ARRAY[
    ('fill', 'fill="#fff"', 'no postcode'),
    ('fill', 'fill="#c4c4c4"', 'road'), ('fill', 'fill="#8f8f8f"', 'rail'), ('fill', 'fill="#9ecae1"', 'water'),
    ('line', 'stroke="#000" stroke-opacity=".55" stroke-width="1"', 'cadastral edge')]::pg_temp.li[]
$$;

-- b: the triangles of the infrastructure faces by type.
CREATE FUNCTION pg_temp.tri_colour(t integer) RETURNS text LANGUAGE sql IMMUTABLE AS $$
  SELECT CASE t WHEN 0 THEN '#e15759' WHEN 1 THEN '#f1ce63' WHEN 2 THEN '#59a14f' WHEN 3 THEN '#4e79a7'
                ELSE '#b07aa1' END
$$;
CREATE FUNCTION pg_temp.body_b() RETURNS text LANGUAGE sql AS $$
  SELECT pg_temp.body_a(0.35, false) || E'\n<g fill-rule="evenodd">'
    || pg_temp.fills('SELECT pg_temp.tri_colour(triangle_type) AS fill, geom FROM _sk WHERE kind = ''triangle''',
                     ' stroke="#333" stroke-width="0.35" stroke-linejoin="round"') || E'\n'
    || (SELECT edges FROM _m1_svg) || '</g>'
$$;
CREATE FUNCTION pg_temp.items_b() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT ARRAY(SELECT (('fill', format('fill="%s"', pg_temp.tri_colour(t)), l || ': ' || pg_temp.n(coalesce(n, 0))))::pg_temp.li
               FROM (VALUES (0, '0-triangle (junction)'), (1, '1-triangle'), (2, '2-triangle (end)'),
                            (3, '3-triangle'), (4, 'ignored false 2-triangle')) v(t, l)
               LEFT JOIN (SELECT triangle_type, count(*) AS n FROM _sk_all WHERE kind = 'triangle' GROUP BY 1) c
                      ON c.triangle_type = v.t
               WHERE v.t < 3 OR c.n > 0 ORDER BY v.t)
    || ARRAY[('line', 'stroke="#000" stroke-opacity=".55" stroke-width="1"', 'cadastral edge (constrained)')]::pg_temp.li[]
$$;

-- c: the skeletons (red) and branches (blue) over the triangles.
CREATE FUNCTION pg_temp.body_c() RETURNS text LANGUAGE sql AS $$
  SELECT pg_temp.body_a(0.35) || E'\n'
    || pg_temp.outlines('SELECT geom FROM _sk WHERE kind = ''triangle''',
                        'stroke="#777" stroke-opacity=".45" stroke-width="0.3"')
    || (SELECT edges FROM _m1_svg)
    || pg_temp.lines('SELECT geom FROM _sk WHERE kind = ''branch''',
                     'stroke="#1f64c8" stroke-width="1.2" stroke-linecap="round"')
    || pg_temp.lines('SELECT geom FROM _sk WHERE kind = ''skeleton''',
                     'stroke="#d62728" stroke-width="1.6" stroke-linecap="round" stroke-linejoin="round"')
$$;
CREATE FUNCTION pg_temp.items_c() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT ARRAY[('line', 'stroke="#d62728" stroke-width="2"',
                'skeleton: ' || pg_temp.n((SELECT count(*) FROM _sk_all WHERE kind = 'skeleton')) || ' segments'),
               ('line', 'stroke="#1f64c8" stroke-width="2"',
                'branch: ' || pg_temp.n((SELECT count(*) FROM _sk_all WHERE kind = 'branch'))),
               ('line', 'stroke="#777" stroke-width="1"', 'triangle edge'),
               ('line', 'stroke="#000" stroke-opacity=".55" stroke-width="1"', 'cadastral edge')]::pg_temp.li[]
$$;

-- d: the infrastructure faces split into parts (a colour per part).
CREATE FUNCTION pg_temp.part_colour(id integer) RETURNS text LANGUAGE sql IMMUTABLE AS $$
  SELECT (ARRAY['#8fbce6','#f7b26b','#97d37f','#f3d35a','#7fcdc4','#f48f8d','#e79fc6','#b9a0d9','#c9a88e'])
         [1 + pg_temp.h(id::text) % 9]
$$;
CREATE FUNCTION pg_temp.body_d() RETURNS text LANGUAGE sql AS $$
  SELECT pg_temp.body_a(0.25, false) || E'\n<g fill-rule="evenodd">'
    || pg_temp.fills('SELECT pg_temp.part_colour(face_id) AS fill, geom FROM _sk WHERE kind = ''part''',
                     ' stroke="#222" stroke-width="0.45" stroke-linejoin="round"') || E'\n'
    || (SELECT edges FROM _m1_svg) || '</g>'
$$;
CREATE FUNCTION pg_temp.items_d() RETURNS pg_temp.li[] LANGUAGE sql AS $$
  SELECT ARRAY[('fill', 'fill="#8fbce6"', 'infrastructure part: ' || pg_temp.n((SELECT count(*) FROM _sk_all WHERE kind = 'part'))
                || ' from ' || pg_temp.n((SELECT count(DISTINCT source_face_id) FROM _sk_all WHERE kind = 'part')) || ' faces'),
               ('fill', 'fill="#4e79a7" fill-opacity=".25"', 'other faces (faded)'),
               ('line', 'stroke="#222" stroke-width="0.6"', 'part boundary')]::pg_temp.li[]
$$;

-- The stage pictures a-f in a 2 x 3 grid, like the paper's Figure 7. The
-- panels are the map areas of the stage files (same folder), through
-- <image>, so this file is small; render.sh rasterises it from the PNGs.
CREATE FUNCTION pg_temp.grid(title text, sub text) RETURNS text LANGUAGE sql AS $$
  WITH g AS (SELECT _v.w, _v.mh, 68 AS hh, (_v.w - 3 * 12) / 2.0 AS pw FROM _v),
  p AS (SELECT w, mh, hh, pw, pw * mh / w AS ph FROM g),
  d AS (SELECT *, hh + 3 * (ph + 34) + 4 AS h FROM p),
  c AS (SELECT d.*, i, pic.caption, pic.file, pic.h AS doc_h,
               12 + (i - 1) % 2 * (pw + 12) AS px0, hh + (i - 1) / 2 * (ph + 34) AS py0
        FROM d, (SELECT row_number() OVER (ORDER BY id)::integer AS i, * FROM _pic WHERE id IN ('a','b','c','d','e','f')) pic)
  SELECT format('<?xml version="1.0" encoding="UTF-8"?>' || E'\n'
                || '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
                || 'width="%s" height="%s" viewBox="0 0 %s %s">', w, round(h), w, round(h)) || E'\n'
    || format('<rect width="%s" height="%s" fill="#fff"/>', w, round(h)) || E'\n'
    || pg_temp.header(title, sub) || E'\n'
    || string_agg(
         format('<svg x="%s" y="%s" width="%s" height="%s" viewBox="0 %s %s %s" overflow="hidden">'
                || '<image x="0" y="0" width="%s" height="%s" xlink:href="%s"/></svg>',
                pg_temp.f(px0), pg_temp.f(py0), pg_temp.f(pw), pg_temp.f(ph), hh, w, mh, w, doc_h, pg_temp.x(file))
         || format('<rect x="%s" y="%s" width="%s" height="%s" fill="none" stroke="#888"/>',
                   pg_temp.f(px0), pg_temp.f(py0), pg_temp.f(pw), pg_temp.f(ph))
         || format('<text x="%s" y="%s" font-family="DejaVu Sans, sans-serif" font-size="15" fill="#111">%s</text>',
                   pg_temp.f(px0), pg_temp.f(py0 + ph + 20), pg_temp.x(caption)), E'\n' ORDER BY i)
    || E'\n' || pg_temp.scalebar(w - 12 - 0.18 * w * 0.5 - 10, hh - 10, 0.5)
    || E'\n</svg>\n'
  FROM c GROUP BY w, mh, hh, pw, ph, h
$$;

-- ---------------------------------------------------------------------------
-- output
-- ---------------------------------------------------------------------------
CREATE TEMP TABLE _sub AS SELECT pg_temp.subtitle0() AS sub;
CREATE TEMP TABLE _pic (id text PRIMARY KEY, file text, caption text, title text, body text, items pg_temp.li[],
                        h integer, doc text);
INSERT INTO _pic (id, file, caption, title, body, items)
  SELECT 'map', :'file_map', 'the postal code map', format('Postal code map “%s”', map), pg_temp.body_map('m'),
         pg_temp.items_map()
  FROM _v;

\if :stages
-- The stages need M1 and M2 again, with the map's parameters.
DO $$
DECLARE
  v record; p jsonb; codes text[];
BEGIN
  SELECT * INTO v FROM _v;
  p := v.parameters;
  IF jsonb_typeof(p->'infrastructure_codes') = 'array' THEN
    codes := ARRAY(SELECT jsonb_array_elements_text(p->'infrastructure_codes'));
  END IF;
  CREATE TEMP TABLE _m1 AS
    SELECT f.face_id, f.postcodes, f.is_infrastructure, c.kind,
           pg_temp.m1_fill(f.postcodes, f.is_infrastructure, c.kind) AS fill, f.geom
    FROM ppc_faces(v.edges_table::regclass, v.parcels_table::regclass,
                   coalesce(p->>'edge_geom_column', 'geom'), coalesce(p->>'parcel_id_column', 'parcel_id'),
                   coalesce(p->>'location_column', 'geom'), coalesce(p->>'culture_column', 'culture_code'),
                   coalesce(p->>'postcode_column', 'postcode'), coalesce((p->>'snap')::float8, 0.001),
                   coalesce((p->>'arc_tolerance')::float8, 0.01), codes) f
    LEFT JOIN ppc.culture_code c ON c.code = f.culture_code
    WHERE f.geom && v.box;
  CREATE TEMP TABLE _sk_all AS
    SELECT s.kind, s.face_id, s.source_face_id, s.triangle_type, s.geom
    FROM ppc_skeletonize(v.edges_table::regclass, v.parcels_table::regclass,
                   coalesce(p->>'edge_geom_column', 'geom'), coalesce(p->>'parcel_id_column', 'parcel_id'),
                   coalesce(p->>'location_column', 'geom'), coalesce(p->>'culture_column', 'culture_code'),
                   coalesce(p->>'postcode_column', 'postcode'), coalesce((p->>'snap')::float8, 0.001),
                   coalesce((p->>'arc_tolerance')::float8, 0.01), codes,
                   coalesce((p->>'steiner_spacing')::float8, 25), coalesce((p->>'false2_max_area')::float8, 0),
                   coalesce(p->>'junctions', 'jones'), coalesce(p->>'branches', 'closest'),
                   coalesce((p->>'branches_at_postcode_boundaries_only')::boolean, false),
                   with_triangles => true) s;
  CREATE TEMP TABLE _sk AS SELECT * FROM _sk_all WHERE geom && v.box;
  -- (arcs as lines, within the map's arc tolerance)
  EXECUTE format('CREATE TEMP TABLE _in_edge AS SELECT CASE WHEN ST_HasArc(%1$I) THEN ST_CurveToLine(%1$I, %4$s, 1) '
                 'ELSE %1$I END AS geom FROM %2$s WHERE %1$I && %3$L::geometry',
                 coalesce(p->>'edge_geom_column', 'geom'), v.edges_table, v.box,
                 coalesce((p->>'arc_tolerance')::float8, 0.01));
END
$$;
CREATE TEMP TABLE _m1_svg AS
  SELECT pg_temp.fills('SELECT fill, geom FROM _m1') AS faces,
         pg_temp.fills('SELECT fill, geom FROM _m1 WHERE NOT is_infrastructure') AS faces_noinfra,
         pg_temp.lines('SELECT geom FROM _in_edge', 'stroke="#000" stroke-opacity=".55" stroke-width="0.6"') AS edges;

INSERT INTO _pic (id, file, caption, body, items)
            SELECT 'a', :'file_a', 'a) source data: M1 faces by postcode', pg_temp.body_a(), pg_temp.items_a()
  UNION ALL SELECT 'b', :'file_b', 'b) triangulating infrastructural parcels', pg_temp.body_b(), pg_temp.items_b()
  UNION ALL SELECT 'c', :'file_c', 'c) calculating skeletons', pg_temp.body_c(), pg_temp.items_c()
  UNION ALL SELECT 'd', :'file_d', 'd) splitting infrastructural parcels', pg_temp.body_d(), pg_temp.items_d()
  UNION ALL SELECT 'e', :'file_e', 'e) assigning postal codes: faces by iteration', pg_temp.body_iter(), pg_temp.items_iter()
  UNION ALL SELECT 'f', :'file_f', 'f) uniting parcels into postal code regions', body, items FROM _pic WHERE id = 'map'
  UNION ALL SELECT 'q', :'file_q', 'Figure 8: reliability q per face (the lighter the better)', pg_temp.body_q('q'),
                   pg_temp.items_q();
UPDATE _pic SET title = caption WHERE title IS NULL;
\endif

UPDATE _pic SET h = pg_temp.doc_h(items),
                doc = pg_temp.doc(title, CASE WHEN id = 'map' THEN '' ELSE format('map “%s” · ', _v.map) END
                                         || pg_temp.subtitle(), body, items)
FROM _v;

\o :out_map
SELECT doc FROM _pic WHERE id = 'map';
\if :stages
\o :out_a
SELECT doc FROM _pic WHERE id = 'a';
\o :out_b
SELECT doc FROM _pic WHERE id = 'b';
\o :out_c
SELECT doc FROM _pic WHERE id = 'c';
\o :out_d
SELECT doc FROM _pic WHERE id = 'd';
\o :out_e
SELECT doc FROM _pic WHERE id = 'e';
\o :out_f
SELECT doc FROM _pic WHERE id = 'f';
\o :out_q
SELECT doc FROM _pic WHERE id = 'q';
\o :out_grid
SELECT pg_temp.grid(format('Figure 7: the algorithm in steps, map “%s”', map), pg_temp.subtitle()) FROM _v;
\endif
\o
