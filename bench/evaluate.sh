#!/usr/bin/env bash
# The evaluation table (`bench/evaluate.sh`): ppc with the territory's
# extent (recommended), with its defaults but no extent, as before issue 16
# (no extent, gap_area 0, stray_points 'keep', unreachable 'null'), with
# each of its improvements switched off in turn (with the extent), two-phase,
# without skeleton, and the Voronoi baseline (ppc_voronoi_map, clipped to
# the extent), measured with ppc_validate against the extent,
# ppc_buildings_cut, the share of the extent the regions cover, lookups of
# random points of the extent (ppc_postcode) and the ground truth where one
# is known, on a throwaway cluster (scripts/pgtmp.sh, port $PGTMP_PORT,
# default 5481):
#
#   town       a generated messy town (build/ppc_gentown --messy,
#              PPC_EVAL_PARCELS parcels, default 5000, seed PPC_EVAL_SEED,
#              default 3): buildings and ground-truth postcode polygons
#              (<prefix>_truth) known; extent <prefix>_extent
#   cambridge  City of Cambridge MA (loaders/load.sh cambridge): no building
#              footprints; truth for the road surfaces only (the ZIP of the
#              street-centreline side, see bench/evaluation.md); extent the
#              city boundary (BOUNDARY_CityBoundary.geojson, EPSG:26986)
#   bgt        BGT Otterlo (loaders/load.sh bgt): buildings = the BGT panden;
#              the BGT has no postcodes, so addresses get pseudo-postcodes
#              from the BGT's own house-number and street-name labels
#              (documented in bench/evaluation.md); no truth; extent the
#              outline of the BGT partition (the union of its surfaces)
#
# PPC_EVAL_POINTS (default 2000): random points of the extent looked up per
# map (ST_GeneratePoints(extent, n, 16)).
#
# The real datasets are read from $PPC_SHARED_DATA (default <repo>/../shared/data)
# and skipped when it is missing. Writes bench/evaluation.md (or $PPC_EVAL_OUT)
# and prints where. PPC_EXTRA_SQL: a file run with psql right after
# CREATE EXTENSION ppc (to try SQL not yet in the installed extension, e.g.
# sql/install/70-evaluate.sql). PGBIN is passed on to scripts/pgtmp.sh.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
n_parcels=${PPC_EVAL_PARCELS:-5000}
seed=${PPC_EVAL_SEED:-3}
n_points=${PPC_EVAL_POINTS:-2000}
data=${PPC_SHARED_DATA:-$top/../shared/data}
out=${PPC_EVAL_OUT:-bench/evaluation.md}
export PGTMP_PORT=${PGTMP_PORT:-5481}
T0=$(date +%s.%N)
load0=$(cut -d' ' -f1-3 /proc/loadavg)
dir=$(mktemp -d /tmp/ppc-evaluate.XXXXXX)
work=$(mktemp -d /tmp/ppc-evaluate-work.XXXXXX)
trap 'scripts/pgtmp.sh stop "$dir"; rm -rf "$work"' EXIT
# shellcheck disable=SC1090
. "$(scripts/pgtmp.sh start "$dir")"
export PGOPTIONS="-c client_min_messages=warning -c ppc.report_timings=off -c eval.points=$n_points"
PSQL=(psql -X -q -v ON_ERROR_STOP=1)
q() { "${PSQL[@]}" -At -c "$1"; }
secs() { awk -v a="$(date +%s.%N)" -v b="$1" 'BEGIN{printf "%.1f", a-b}'; }
log() { echo "evaluate: $*"; }

q "CREATE DATABASE evaluate" && export PGDATABASE=evaluate
q "CREATE EXTENSION postgis; CREATE EXTENSION ppc"
if [ -n "${PPC_EXTRA_SQL:-}" ]; then
  "${PSQL[@]}" -c "SET search_path = public" -f "$PPC_EXTRA_SQL"
fi
if [ -z "$(q "SELECT to_regprocedure('ppc_voronoi_map(regclass,geometry,text,name,name,name,float8)')")" ]; then
  echo "evaluate: the installed ppc has no ppc_voronoi_map; run with PPC_EXTRA_SQL=sql/install/70-evaluate.sql" >&2
  exit 1
fi

# ---------------------------------------------------------------- helpers
"${PSQL[@]}" <<'SQL'
CREATE SCHEMA eval;
-- one row per dataset: the input tables, buildings, truth (NULL: none)
CREATE TABLE eval.dataset(ord integer, ds text PRIMARY KEY, label text, edges text, parcels text, buildings text,
                          truth text, note text, extent geometry, extent_note text, n_parcels bigint, n_addressed bigint,
                          n_buildings bigint, truth_area float8, n_postcodes bigint, extent_area float8);
-- the random points of each dataset's extent that every map is asked for
CREATE TABLE eval.point(ds text, i integer, geom geometry, PRIMARY KEY (ds, i));
CREATE TABLE eval.result(
  ds text, mord integer, method text, map text, seconds float8, regions bigint,
  n_buildings bigint, buildings_cut bigint, n_addressed bigint, addressed_cut bigint, agreement float8,
  invalid bigint, n_gaps bigint, gap_area float8, n_overlaps bigint, overlap_area float8, several_parts bigint,
  n_no_postcode bigint, no_postcode_area float8, outside_area float8, covered float8, n_points bigint, null_points bigint,
  q float8, validate_seconds float8, PRIMARY KEY (ds, mord));
-- where a map disagrees with the truth: area per (truth postcode, map postcode)
CREATE TABLE eval.confusion(ds text, mord integer, truth text, mapped text, area float8);

-- The addressed parcels of a dataset: its M1 faces with a postcode (the
-- parcels as ppc sees them, the same for every method), clipped to the
-- extent (a parcel the territory's boundary crosses is not cut by the map)
-- and shrunk by 5 cm. The truth is clipped to the extent too.
CREATE FUNCTION eval.prepare(p_ds text) RETURNS void LANGUAGE plpgsql AS $$
DECLARE d eval.dataset;
BEGIN
  SELECT * INTO d FROM eval.dataset WHERE ds = p_ds;
  EXECUTE format('CREATE TABLE eval.%I AS SELECT f.parcel_id, array_to_string(f.postcodes, '','') AS postcode, f.geom, '
                 'ST_Buffer(CASE WHEN ST_Covers($1, f.geom) THEN f.geom ELSE ST_CollectionExtract(ST_Intersection(f.geom, $1), 3) END, -0.05) AS s '
                 'FROM ppc_faces(%L, %L) f WHERE f.postcodes IS NOT NULL',
                 'addr_' || p_ds, d.edges, d.parcels) USING d.extent;
  IF d.truth IS NOT NULL THEN
    EXECUTE format('UPDATE %s SET geom = ST_CollectionExtract(ST_Intersection(geom, $1), 3) WHERE NOT ST_Covers($1, geom)', d.truth)
      USING d.extent;
    EXECUTE format('DELETE FROM %s WHERE ST_IsEmpty(geom) OR NOT (ST_Area(geom) > 0)', d.truth);
  END IF;
  EXECUTE format('CREATE INDEX ON eval.%I USING gist (s)', 'addr_' || p_ds);
  EXECUTE format('ANALYZE eval.%I', 'addr_' || p_ds);
  EXECUTE format('SELECT (SELECT count(*) FROM %s), (SELECT count(*) FROM eval.%2$I), '
                 '(SELECT count(DISTINCT x) FROM eval.%2$I, unnest(string_to_array(postcode, '','')) x)', d.parcels, 'addr_' || p_ds)
    INTO d.n_parcels, d.n_addressed, d.n_postcodes;
  IF d.buildings IS NOT NULL THEN EXECUTE format('SELECT count(*) FROM %s', d.buildings) INTO d.n_buildings; END IF;
  IF d.truth IS NOT NULL THEN EXECUTE format('SELECT sum(ST_Area(geom)) FROM %s', d.truth) INTO d.truth_area; END IF;
  UPDATE eval.dataset x SET n_parcels = d.n_parcels, n_addressed = d.n_addressed, n_buildings = d.n_buildings,
                            truth_area = d.truth_area, n_postcodes = d.n_postcodes, extent_area = ST_Area(d.extent)
  WHERE x.ds = p_ds;
  INSERT INTO eval.point SELECT p_ds, row_number() OVER (), g.geom
  FROM ST_Dump(ST_GeneratePoints(d.extent, current_setting('eval.points')::integer, 16)) g;
END $$;

-- Builds one map (call: the FROM item, $1 = the map name), times it and
-- measures it.
CREATE FUNCTION eval.run(p_ds text, p_mord integer, p_method text, p_map text, p_call text) RETURNS void
LANGUAGE plpgsql AS $$
DECLARE
  d eval.dataset;
  t0 timestamptz := clock_timestamp();
  t1 timestamptz;
  dt float8;
  r eval.result;
  rt regclass;  -- the map's regions table (read directly: its GiST index)
BEGIN
  SELECT * INTO d FROM eval.dataset WHERE ds = p_ds;
  EXECUTE 'SELECT count(*) FROM ' || p_call USING p_map;
  dt := extract(epoch FROM clock_timestamp() - t0);
  r.ds := p_ds; r.mord := p_mord; r.method := p_method; r.map := p_map; r.seconds := dt;
  rt := ppc_map_table(p_map, 'regions');
  EXECUTE format('SELECT count(*) FROM %s g', rt) INTO r.regions;
  -- the measurements without JIT: ppc_validate's big statement is costed
  -- high enough (PostGIS functions cost 10000) for LLVM to compile it,
  -- which took 95 % of its time on small maps (9 s of 9.3 s on a
  -- 500-parcel town)
  PERFORM set_config('jit', 'off', true);
  -- checked against the dataset's extent (for every method, whether it was
  -- built with the extent or not)
  t1 := clock_timestamp();
  CREATE TEMP TABLE v ON COMMIT DROP AS SELECT * FROM ppc_validate(p_map, extent => d.extent);
  r.validate_seconds := extract(epoch FROM clock_timestamp() - t1);
  SELECT n INTO r.invalid FROM v WHERE kind = 'invalid_region';
  SELECT n, area INTO r.n_gaps, r.gap_area FROM v WHERE kind = 'gap';
  SELECT n, area INTO r.n_overlaps, r.overlap_area FROM v WHERE kind = 'overlap';
  SELECT n INTO r.several_parts FROM v WHERE kind = 'several_parts';
  SELECT n, area INTO r.n_no_postcode, r.no_postcode_area FROM v WHERE kind = 'no_postcode';
  SELECT area INTO r.outside_area FROM v WHERE kind = 'outside_extent';
  SELECT value INTO r.q FROM v WHERE kind = 'q_map';
  DROP TABLE v;
  -- the share of the extent the regions cover (the region of the faces
  -- without postcode too: that area is in no_postcode)
  EXECUTE format('SELECT coalesce(ST_Area(ST_Intersection(ST_UnaryUnion(ST_Collect(g.geom)), $1)), 0) / $2 FROM %s g', rt)
  INTO r.covered USING d.extent, d.extent_area;
  -- random points of the extent without an answer (outside every region,
  -- or in the region without postcode)
  SELECT count(*), count(*) FILTER (WHERE ppc_postcode(p.geom, p_map) IS NULL) INTO r.n_points, r.null_points
  FROM eval.point p WHERE p.ds = p_ds;
  IF d.buildings IS NOT NULL THEN
    SELECT b.n_buildings, b.n_cut INTO r.n_buildings, r.buildings_cut FROM ppc_buildings_cut(p_map, d.buildings::regclass) b;
  END IF;
  -- addressed parcels not (up to 5 cm) inside a region of their own
  -- postcode(s); driven by region so that each region is prepared once
  EXECUTE format($q$
    SELECT count(*), count(*) - (SELECT count(DISTINCT x.parcel_id) FROM %2$s g
                                 CROSS JOIN LATERAL (SELECT a.parcel_id FROM eval.%1$I a
                                                     WHERE a.postcode = g.postcode AND a.s && g.geom
                                                       AND ST_Covers(g.geom, a.s) OFFSET 0) x)
    FROM eval.%1$I WHERE NOT ST_IsEmpty(s)$q$, 'addr_' || p_ds, rt)
  INTO r.n_addressed, r.addressed_cut;
  IF d.truth IS NOT NULL THEN
    EXECUTE format($q$
      SELECT coalesce(sum(ST_Area(ST_Intersection(t.geom, g.geom))), 0) / (SELECT sum(ST_Area(geom)) FROM %1$s)
      FROM %1$s t JOIN %2$s g ON g.postcode = t.postcode AND g.geom && t.geom$q$, d.truth, rt)
    INTO r.agreement;
    EXECUTE format($q$
      INSERT INTO eval.confusion
      SELECT $1, $2, t.postcode, coalesce(g.postcode, '(none)'), sum(ST_Area(ST_Intersection(t.geom, g.geom)))
      FROM %1$s t JOIN %2$s g ON g.geom && t.geom AND ST_Intersects(g.geom, t.geom)
      WHERE g.postcode IS DISTINCT FROM t.postcode
      GROUP BY 3, 4$q$, d.truth, rt) USING p_ds, p_mord;
  END IF;
  INSERT INTO eval.result SELECT r.*;
END $$;
SQL

# run <ds> <order> <method label> <map key> <FROM item, $1 = map name>
run() {
  local t; t=$(date +%s.%N)
  echo "SELECT eval.run(:'ds', :'mord', :'method', :'map', :'call');" \
    | "${PSQL[@]}" -v ds="$1" -v mord="$2" -v method="$3" -v map="${1}_$4" -v call="$5" >/dev/null
  log "  $1: $3 ($(secs "$t") s with the measurements; $(q "SELECT round(seconds::numeric, 1) || ' s build, ' || round(validate_seconds::numeric, 1) || ' s ppc_validate' FROM eval.result WHERE ds = '$1' AND mord = $2"))"
}

# the ppc variants and the baseline on one dataset; the variants switch one
# thing off in the recommended call (with the extent)
run_all() {
  local ds=$1 e=$2 p=$3 x="extent => (SELECT extent FROM eval.dataset WHERE ds = '$1')"
  run "$ds" 1 "ppc, with extent (recommended)" ppc "ppc_build_map('$e', '$p', \$1, $x)"
  run "$ds" 2 "ppc, defaults, no extent" noextent "ppc_build_map('$e', '$p', \$1)"
  run "$ds" 3 "ppc, no extent, as before issue 16 (gap_area 0, stray_points 'keep', unreachable 'null')" before \
    "ppc_build_map('$e', '$p', \$1, gap_area => 0, stray_points => 'keep', unreachable => 'null')"
  run "$ds" 4 "ppc, Steiner points off (steiner_spacing 0)" steiner0 "ppc_build_map('$e', '$p', \$1, $x, steiner_spacing => 0)"
  run "$ds" 5 "ppc, junctions DeLucia–Black (not Jones)" delucia "ppc_build_map('$e', '$p', \$1, $x, junctions => 'delucia-black')"
  run "$ds" 6 "ppc, branches 'shortest-edge' (not 'closest')" shortest "ppc_build_map('$e', '$p', \$1, $x, branches => 'shortest-edge')"
  run "$ds" 7 "ppc, branches 'none'" nobranch "ppc_build_map('$e', '$p', \$1, $x, branches => 'none')"
  run "$ds" 8 "ppc, false-2 filter on (false2_max_area 1 m²)" false2 "ppc_build_map('$e', '$p', \$1, $x, false2_max_area => 1)"
  run "$ds" 9 "ppc, two-phase" twophase "ppc_build_map('$e', '$p', \$1, $x, two_phase => true)"
  run "$ds" 10 "ppc, no skeleton (roads assigned whole)" noskel "ppc_build_map('$e', '$p', \$1, $x, skeletonize => false)"
  run "$ds" 11 "Voronoi of the address points (clipped to the extent)" voronoi \
    "ppc_voronoi_map('$p', (SELECT extent FROM eval.dataset WHERE ds = '$ds'), \$1)"
  run "$ds" 12 "ppc, connected regions (connect_parts, with extent)" connect \
    "ppc_build_map('$e', '$p', \$1, $x, connect_parts => true)"
  run "$ds" 14 "ppc, infrastructure by shape (culture codes ignored, with extent)" shape \
    "ppc_build_map('$e', '$p', \$1, $x, infrastructure => 'shape')"
  local b
  b=$(q "SELECT buildings FROM eval.dataset WHERE ds = '$ds'")
  if [ -n "$b" ]; then
    run "$ds" 13 "ppc, buildings held together (buildings => the footprints, with extent)" buildings \
      "ppc_build_map('$e', '$p', \$1, $x, buildings => '$b')"
  fi
  run "$ds" 15 "ppc, beyond the paper (infrastructure 'shape', connect_parts${b:+, buildings}; with extent)" beyond \
    "ppc_build_map('$e', '$p', \$1, $x, infrastructure => 'shape', connect_parts => true${b:+, buildings => '$b'})"
}

# ---------------------------------------------------------------- town
t=$(date +%s.%N)
pre=evtown
build/ppc_gentown --parcels "$n_parcels" --seed "$seed" --messy --prefix $pre 2>"$work/gentown.log" \
  | "${PSQL[@]}" >/dev/null
"${PSQL[@]}" >/dev/null <<SQL
-- the footprints: the generator's houses (each inside its parcel) and a
-- round building over the middle of every tenth street centreline (a
-- passage over the street, radius 0.35 x its width), which the skeleton
-- of the road cuts
CREATE TABLE eval.town_buildings AS
  SELECT building_id, geom FROM ${pre}_buildings
  UNION ALL SELECT 1000000 + street_id, ST_Buffer(ST_LineInterpolatePoint(geom, 0.5), 0.35 * width)
  FROM ${pre}_centrelines WHERE street_id % 10 = 0;
ALTER TABLE eval.town_buildings ADD PRIMARY KEY (building_id);
INSERT INTO eval.dataset(ord, ds, label, edges, parcels, buildings, truth, note, extent, extent_note) VALUES (1, 'town',
  'generated messy town (ppc_gentown --parcels $n_parcels --seed $seed --messy)', '${pre}_edges', '${pre}_parcels', 'eval.town_buildings',
  'eval.truth_town', 'Buildings: the generator''s houses (each inside its parcel) and a round one over the middle of every tenth street centreline (a passage over the street, radius 0.35 × its width). Truth: the generator''s postcode polygons (${pre}_truth): each street-side run of parcels with one postcode plus the road in front of it up to the true centreline; none for gardens behind houses, parks, fields, apartment blocks, junction squares, the river and the margin',
  (SELECT geom FROM ${pre}_extent),
  'the generator''s territory (${pre}_extent): 15–75 m around the parcels; inside it a river without parcels (' ||
  (SELECT value FROM ${pre}_meta WHERE key = 'river_width_m') || ' m wide), an island of unaddressed parcels, ' ||
  (SELECT value FROM ${pre}_meta WHERE key = 'features_gap') || ' gaps and ' ||
  (SELECT value FROM ${pre}_meta WHERE key = 'features_sliver') || ' slivers between parcels');
CREATE TABLE eval.truth_town AS SELECT postcode, geom FROM ${pre}_truth;
CREATE INDEX ON eval.truth_town USING gist (geom);
SELECT eval.prepare('town');
SQL
log "town: $(q "SELECT count(*) FROM ${pre}_parcels") parcels generated and prepared in $(secs "$t") s"
run_all town "${pre}_edges" "${pre}_parcels"

# ---------------------------------------------------------------- real data
if [ -d "$data" ]; then
  # Cambridge MA
  t=$(date +%s.%N)
  if PPC_SHARED_DATA=$data loaders/load.sh cambridge cambridge >"$work/load-cambridge.log" 2>&1; then
    # Truth for the road surfaces: each street-centreline side's ZIP (the
    # ranges in TRANS_Centerlines) on a one-sided 10 m buffer, without the
    # places two ZIPs claim, within the road and rail parcels; only the ZIPs
    # that parcels carry. The extent: the city boundary (one polygon, WGS 84)
    # in the loader's EPSG:26986.
    python3 - "$data/cambridge/BOUNDARY_CityBoundary.geojson" >"$work/boundary.sql" <<'PY'
import json, sys
g = [f['geometry'] for f in json.load(open(sys.argv[1]))['features']]
print("CREATE TABLE eval.cambridge_boundary AS SELECT ST_Transform(ST_SetSRID(ST_GeomFromGeoJSON(g), 4326), 26986) AS geom "
      "FROM unnest(ARRAY[%s]) g;" % ", ".join("$j$%s$j$" % json.dumps(x) for x in g))
PY
    "${PSQL[@]}" >/dev/null -f "$work/boundary.sql"
    "${PSQL[@]}" >/dev/null <<'SQL'
INSERT INTO eval.dataset(ord, ds, label, edges, parcels, buildings, truth, note, extent, extent_note) VALUES (2, 'cambridge',
  'City of Cambridge MA (loaders/load.sh cambridge)',
  'cambridge.edges', 'cambridge.parcels', NULL, 'eval.truth_cambridge',
  'Truth for the road and rail surfaces only: the ZIP of each side of a street centreline (the ZIP ranges of TRANS_Centerlines) on that side within 10 m, without the places two ZIPs claim. The parcels'' own ZIPs come from the same ranges (loaders/README.md), so this truth is not independent of the input: it measures how the road surfaces are shared out',
  (SELECT ST_Multi(ST_UnaryUnion(ST_Collect(geom))) FROM eval.cambridge_boundary),
  'the city boundary (BOUNDARY_CityBoundary.geojson, transformed to EPSG:26986)');
CREATE TEMP TABLE side AS
  SELECT zip_l AS postcode, ST_Buffer(geom, 10, 'side=left') AS g FROM cambridge.cl_line WHERE zip_l IS NOT NULL
  UNION ALL SELECT zip_r, ST_Buffer(geom, 10, 'side=right') FROM cambridge.cl_line WHERE zip_r IS NOT NULL;
DELETE FROM side WHERE postcode NOT IN (SELECT DISTINCT pc FROM cambridge.parcels, unnest(postcode) pc);
CREATE TEMP TABLE zs AS SELECT postcode, ST_Subdivide(ST_UnaryUnion(ST_Collect(g)), 256) AS g FROM side GROUP BY postcode;
CREATE INDEX ON zs USING gist (g); ANALYZE zs;
CREATE TEMP TABLE amb AS
  SELECT coalesce(ST_UnaryUnion(ST_Collect(ST_CollectionExtract(ST_Intersection(a.g, b.g), 3))), 'POLYGON EMPTY') AS g
  FROM zs a JOIN zs b ON a.postcode < b.postcode AND a.g && b.g AND ST_Intersects(a.g, b.g);
CREATE TEMP TABLE road AS
  SELECT ST_Subdivide(f.geom, 256) AS g FROM ppc_faces('cambridge.edges', 'cambridge.parcels') f WHERE f.is_infrastructure;
CREATE INDEX ON road USING gist (g); ANALYZE road;
CREATE TABLE eval.truth_cambridge AS
  SELECT x.postcode, d.geom
  FROM (SELECT zs.postcode, ST_Difference(ST_CollectionExtract(ST_Intersection(zs.g, r.g), 3), (SELECT g FROM amb)) AS g
        FROM zs JOIN road r ON zs.g && r.g AND ST_Intersects(zs.g, r.g)) x, ST_Dump(ST_CollectionExtract(x.g, 3)) d
  WHERE ST_Area(d.geom) > 0;
CREATE INDEX ON eval.truth_cambridge USING gist (geom);
SELECT eval.prepare('cambridge');
SQL
    log "cambridge: loaded and prepared in $(secs "$t") s"
    run_all cambridge cambridge.edges cambridge.parcels
  else
    log "cambridge: loader failed (see below), skipped"; tail -20 "$work/load-cambridge.log"
  fi

  # BGT Otterlo, with pseudo-postcodes from the BGT's own labels
  t=$(date +%s.%N)
  if PPC_SHARED_DATA=$data loaders/load.sh bgt bgt >"$work/load-bgt.log" 2>&1; then
    cat >"$work/bgt_labels.py" <<'PY'
# the house-number labels of the BGT panden, one row per label position:
# lokaalid, ended (1: eindRegistratie set), text, x, y
import csv, sys, zipfile
import xml.etree.ElementTree as ET
def local(t): return t.rsplit('}', 1)[-1]
def first(e, name): return next(((x.text or '').strip() for x in e.iter() if local(x.tag) == name), '')
out = csv.writer(sys.stdout)
with zipfile.ZipFile(sys.argv[1]).open('bgt_pand.gml') as f:
    for _, el in ET.iterparse(f, events=('end',)):
        if local(el.tag) != 'cityObjectMember':
            continue
        lid, ended = first(el, 'lokaalID'), '1' if first(el, 'eindRegistratie') else '0'
        for reeks in (r for r in el.iter() if local(r.tag) == 'nummeraanduidingreeks'):
            for label in (l for l in reeks if local(l.tag) == 'Label'):
                for p in (p for p in label.iter() if local(p.tag) == 'Labelpositie'):
                    pos = first(p, 'pos').split()
                    if len(pos) >= 2:
                        out.writerow([lid, ended, first(label, 'tekst'), pos[0], pos[1]])
        el.clear()
PY
    python3 "$work/bgt_labels.py" "$data/otterlo/bgt_otterlo.zip" >"$work/bgt_labels.csv"
    "${PSQL[@]}" >/dev/null <<SQL
CREATE TABLE eval.bgt_label(lokaalid text, ended text, tekst text, x float8, y float8);
\copy eval.bgt_label FROM '$work/bgt_labels.csv' WITH (FORMAT csv)
-- Pseudo-postcodes (the BGT has none): a current ground-level pand with a
-- house-number label is an address. Its street section is the nearest
-- carriageway surface (wegdeel 'rijbaan ...') to the label, its side the
-- parity of the number (Dutch numbering: odd on one side, even on the
-- other), and each side of a section is cut into runs of 16 addresses in
-- number order, as a 6-position postcode holds 16 addresses on average:
-- postcode R<section><E|O><run>, e.g. R017O1.
CREATE TABLE eval.bgt_road AS
  SELECT parcel_id AS road_id, geom FROM bgt.parcel_polygons WHERE bgt_class = 'wegdeel' AND bgt_type LIKE 'rijbaan%';
CREATE INDEX ON eval.bgt_road USING gist (geom);
ANALYZE eval.bgt_road;
CREATE TABLE eval.bgt_address AS
  SELECT h.lokaalid, h.tekst, h.num, h.pt, r.road_id, NULL::text AS postcode
  FROM (SELECT DISTINCT l.lokaalid, l.tekst, substring(l.tekst FROM '^[0-9]+')::integer AS num,
               ST_SetSRID(ST_MakePoint(l.x, l.y), 28992) AS pt
        FROM eval.bgt_label l JOIN bgt.parcels p ON p.parcel_id = l.lokaalid AND p.bgt_class = 'pand'
        WHERE l.ended = '0' AND l.tekst ~ '^[0-9]') h
  CROSS JOIN LATERAL (SELECT c.road_id FROM (SELECT c.road_id, c.geom FROM eval.bgt_road c ORDER BY c.geom <-> h.pt LIMIT 8) c
                      ORDER BY ST_Distance(c.geom, h.pt), c.road_id LIMIT 1) r;
UPDATE eval.bgt_address a SET postcode = x.pc
FROM (SELECT lokaalid, tekst,
             format('R%s%s%s', lpad((dense_rank() OVER (ORDER BY road_id))::text, 3, '0'),
                    CASE WHEN num % 2 = 0 THEN 'E' ELSE 'O' END,
                    (row_number() OVER (PARTITION BY road_id, num % 2 ORDER BY num, tekst, lokaalid) - 1) / 16 + 1) AS pc
      FROM eval.bgt_address) x
WHERE x.lokaalid = a.lokaalid AND x.tekst = a.tekst;
CREATE TABLE eval.bgt_parcels AS
  SELECT p.parcel_id, p.geom, p.culture_code,
         (SELECT array_agg(DISTINCT a.postcode ORDER BY a.postcode) FROM eval.bgt_address a WHERE a.lokaalid = p.parcel_id) AS postcode
  FROM bgt.parcels p;
ALTER TABLE eval.bgt_parcels ADD PRIMARY KEY (parcel_id);
INSERT INTO eval.dataset(ord, ds, label, edges, parcels, buildings, truth, note, extent, extent_note) VALUES (3, 'bgt',
  'BGT Otterlo (loaders/load.sh bgt), pseudo-postcodes from the BGT house-number labels',
  'bgt.edges', 'eval.bgt_parcels', 'bgt.buildings', NULL, 'The BGT has no postcodes. Pseudo-postcodes: an address is a current pand with a BGT house-number label; its postcode is \`R<section><E|O><run>\`: the nearest carriageway surface (wegdeel rijbaan), the parity of the number (odd and even sides), runs of 16 addresses in number order. Buildings: the BGT panden, which are surfaces of the partition themselves. No truth',
  (SELECT ST_Multi(ST_UnaryUnion(ST_Collect(ST_MakePolygon(ST_ExteriorRing(d.geom)))))
   FROM ST_Dump((SELECT ST_UnaryUnion(ST_Collect(geom)) FROM bgt.parcel_polygons)) d),
  'the outline of the BGT partition (the union of its surfaces, holes filled): the BGT has no territory of its own, so this checks only that the map covers its own input');
SELECT eval.prepare('bgt');
SQL
    log "bgt: loaded, $(q "SELECT count(*) || ' addresses on ' || count(DISTINCT lokaalid) || ' panden, ' || count(DISTINCT postcode) || ' pseudo-postcodes' FROM eval.bgt_address") in $(secs "$t") s"
    [ "$(q "SELECT count(*) FROM eval.bgt_address")" -gt 0 ] || { echo "evaluate: no BGT addresses found" >&2; exit 1; }
    run_all bgt bgt.edges eval.bgt_parcels
  else
    log "bgt: loader failed (see below), skipped"; tail -20 "$work/load-bgt.log"
  fi
else
  log "no shared data at $data: the generated town only"
fi

# ---------------------------------------------------------------- culture codes by shape
# ppc_culture_check on every dataset: the shape's infrastructure against
# the culture codes (road, rail, water), by face count and by area
t=$(date +%s.%N)
"${PSQL[@]}" >/dev/null <<'SQL'
CREATE TABLE eval.culture(ord int, ds text, faces bigint, coded bigint, shape bigint, both_ bigint,
                          a_coded float8, a_shape float8, a_both float8, looks_like bigint, addressed bigint, seconds float8);
DO $$
DECLARE d record; t0 timestamptz;
BEGIN
  FOR d IN SELECT * FROM eval.dataset ORDER BY ord LOOP
    t0 := clock_timestamp();
    EXECUTE format($q$
      INSERT INTO eval.culture
      SELECT %s, %L, count(*), count(*) FILTER (WHERE coded_kind <> 'other'), count(*) FILTER (WHERE shape_kind <> 'other'),
             count(*) FILTER (WHERE coded_kind <> 'other' AND shape_kind <> 'other'),
             coalesce(sum(area) FILTER (WHERE coded_kind <> 'other'), 0), coalesce(sum(area) FILTER (WHERE shape_kind <> 'other'), 0),
             coalesce(sum(area) FILTER (WHERE coded_kind <> 'other' AND shape_kind <> 'other'), 0),
             count(*) FILTER (WHERE finding = 'looks_like_infrastructure'), count(*) FILTER (WHERE finding = 'addressed_infrastructure'),
             NULL
      FROM ppc_culture_check(%L, %L, all_faces => true)$q$, d.ord, d.ds, d.edges, d.parcels);
    UPDATE eval.culture SET seconds = extract(epoch FROM clock_timestamp() - t0) WHERE ds = d.ds;
  END LOOP;
END
$$;
SQL
log "culture check on every dataset in $(secs "$t") s"

# ---------------------------------------------------------------- topology and coarse maps
# the recommended map of every dataset as a PostGIS topology (made, then
# checked by topology.ValidateTopology, then dropped), and its generalized
# 5- and 4-position maps
t=$(date +%s.%N)
"${PSQL[@]}" >/dev/null <<'SQL'
CREATE EXTENSION IF NOT EXISTS postgis_topology;
CREATE TABLE eval.topo(ord int, ds text, nodes bigint, edges bigint, faces bigint, regions bigint,
                       seconds float8, validate_seconds float8, findings bigint);
CREATE TABLE eval.coarse(ord int, ds text, positions int, tolerance float8, codes bigint, parts bigint, enclaves bigint,
                         vertices_exact bigint, vertices bigint, overlap_m2 float8, area_error_m2 float8, seconds float8);
DO $$
DECLARE d record; t0 timestamptz; t1 timestamptz; nm text; c record;
BEGIN
  FOR d IN SELECT * FROM eval.dataset ORDER BY ord LOOP
    nm := d.ds || '_ppc';
    t0 := clock_timestamp();
    PERFORM ppc_to_topology(nm, 'eval_topo_' || d.ds, validate => false);
    t1 := clock_timestamp();
    EXECUTE format($q$INSERT INTO eval.topo SELECT %s, %L, (SELECT count(*) FROM %I.node), (SELECT count(*) FROM %I.edge_data),
                      (SELECT count(*) FROM %I.face WHERE face_id > 0), (SELECT count(*) FROM %I.regions), %s,
                      NULL, (SELECT count(*) FROM topology.ValidateTopology(%L))$q$,
                   d.ord, d.ds, 'eval_topo_' || d.ds, 'eval_topo_' || d.ds, 'eval_topo_' || d.ds, 'eval_topo_' || d.ds,
                   extract(epoch FROM t1 - t0), 'eval_topo_' || d.ds);
    UPDATE eval.topo SET validate_seconds = extract(epoch FROM clock_timestamp() - t1) WHERE ds = d.ds;
    PERFORM topology.DropTopology('eval_topo_' || d.ds);
    FOR c IN SELECT * FROM (VALUES (5, 10.0), (4, 25.0)) v(pos, tol) LOOP
      t0 := clock_timestamp();
      CREATE TEMP TABLE g AS SELECT * FROM ppc_coarse_regions(nm, c.pos, c.tol);
      INSERT INTO eval.coarse
      SELECT d.ord, d.ds, c.pos, c.tol, count(*), sum(n_parts), sum(n_enclaves),
             (SELECT sum(ST_NPoints(geom)) FROM ppc_coarse_regions(nm, c.pos)), sum(ST_NPoints(geom)),
             (SELECT coalesce(sum(ST_Area(ST_Intersection(a.geom, b.geom))), 0) FROM g a JOIN g b
                ON a.postcode < b.postcode AND a.geom && b.geom AND ST_Intersects(a.geom, b.geom)),
             abs(sum(ST_Area(geom)) - (SELECT sum(area) FROM ppc_map_faces(nm))),
             extract(epoch FROM clock_timestamp() - t0)
      FROM g;
      DROP TABLE g;
    END LOOP;
  END LOOP;
END
$$;
SQL
log "topology and coarse maps of every dataset in $(secs "$t") s"

# ---------------------------------------------------------------- the table
total=$(secs "$T0")
load1=$(cut -d' ' -f1-3 /proc/loadavg)
{
  echo "# Evaluation: ppc against the Voronoi baseline"
  echo
  echo "Generated by \`bench/evaluate.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores, $(q "SELECT split_part(version(), ',', 1)"), $(q "SELECT 'PostGIS ' || postgis_lib_version() || ', GEOS ' || split_part(postgis_geos_version(), '-', 1)"); the whole run took $total s (load average $load0 at the start, $load1 at the end: the seconds are wall clock and include whatever else ran). Method and definitions: [docs/evaluation.md](../docs/evaluation.md)."
  echo
  echo "* **buildings cut**: footprints of which more than one region covers a part deeper than 5 cm (\`ppc_buildings_cut\`, tolerance 0.05 m)."
  echo "* **addressed parcels cut**: parcels with a postcode (the M1 faces, the same for every method), clipped to the extent, that are not, up to 5 cm, inside a region of their own postcode(s)."
  echo "* **agreement**: the share of the truth's area (clipped to the extent) where the map's postcode equals the truth's."
  echo "* **invalid / gaps / overlaps / disjoint / no postcode / outside**: from \`ppc_validate(map, extent => <the dataset's extent>)\`, for every method whether it was built with the extent or not: invalid region polygons; pieces of the outline joined with the extent that no region covers; overlapping pairs of regions; regions of more than one polygon; faces without postcode (n, m²); m² of the regions outside the extent."
  echo "* **extent covered**: area(union of the map's regions ∩ extent) / area(extent). The region of the faces without postcode counts as covering (its area is in *no postcode*)."
  echo "* **NULL lookups**: of $n_points random points of the extent (\`ST_GeneratePoints(extent, $n_points, 16)\`), those for which \`ppc_postcode\` returns NULL (outside every region, or in the region without postcode)."
  echo "* **rows**: *with extent* is the recommended call (\`extent =>\` the territory; the new defaults \`gap_area 1000\`, \`stray_points 'ignore'\`, \`unreachable 'nearest'\`); *defaults, no extent* leaves the extent out; *as before issue 16* leaves it out and switches the other three back to the old behaviour (\`gap_area 0\`, \`stray_points 'keep'\`, \`unreachable 'null'\`). The rows below them switch one thing off in the recommended call. The Voronoi map is clipped to the extent."
  echo "* **Q**: the map's Q (mean face q). A Voronoi cell always holds an address, so the Voronoi map's Q is 1 by definition and says nothing."
  echo "* **build s**: wall-clock seconds of the \`ppc_build_map\` / \`ppc_voronoi_map\` call, storing included, one backend, one run (for timings that compare, see docs/evaluation.md)."
  q "SELECT string_agg(x, E'\n' ORDER BY o) FROM (
       SELECT d.ord * 1000 AS o, E'\n## ' || d.label || E'\n\n' ||
              format('%s parcels, %s of them addressed (M1 faces with a postcode), %s postcodes, %s. %s. Extent: %s, %s m².',
                     d.n_parcels, d.n_addressed, d.n_postcodes,
                     CASE WHEN d.n_buildings IS NULL THEN 'no building footprints' ELSE d.n_buildings || ' building footprints' END,
                     d.note || CASE WHEN d.truth_area IS NULL THEN '' ELSE format(' (%s m²)', round(d.truth_area)) END,
                     d.extent_note, round(d.extent_area)) ||
              E'\n\n| method | regions | buildings cut | addressed parcels cut | agreement with truth | invalid regions | gaps (n, m²) | overlaps (n, m²) | disjoint regions | no postcode (n, m²) | outside extent m² | extent covered | NULL lookups | Q | build s |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|' AS x
       FROM eval.dataset d
       UNION ALL
       SELECT d.ord * 1000 + r.mord, format('| %s | %s | %s | %s | %s | %s | %s, %s | %s, %s | %s | %s, %s | %s | %s | %s | %s | %s |',
              r.method, r.regions,
              CASE WHEN r.n_buildings IS NULL THEN 'n/a (no footprints)'
                   ELSE format('%s of %s (%s %%)', r.buildings_cut, r.n_buildings, to_char(100.0 * r.buildings_cut / nullif(r.n_buildings, 0), 'FM990.00')) END,
              format('%s of %s (%s %%)', r.addressed_cut, r.n_addressed, to_char(100.0 * r.addressed_cut / nullif(r.n_addressed, 0), 'FM990.00')),
              CASE WHEN r.agreement IS NULL THEN 'n/a' ELSE to_char(100 * r.agreement, 'FM990.00') || ' %' END,
              r.invalid, r.n_gaps, to_char(r.gap_area, 'FM999999990.0'), r.n_overlaps, to_char(r.overlap_area, 'FM999999990.0'),
              r.several_parts, r.n_no_postcode, to_char(r.no_postcode_area, 'FM999999990.0'), to_char(r.outside_area, 'FM999999990.0'),
              to_char(100 * r.covered, 'FM990.000') || ' %', format('%s of %s', r.null_points, r.n_points),
              CASE WHEN r.method LIKE 'Voronoi%' THEN '1 (by definition)' ELSE to_char(r.q, 'FM0.0000') END,
              to_char(r.seconds, 'FM99990.0'))
       FROM eval.result r JOIN eval.dataset d USING (ds)) s"
  echo
  echo "## Culture codes checked by shape"
  echo
  echo "\`ppc_culture_check(edges, parcels, all_faces => true)\` with its defaults (width ≤ 25 m, elongation ≥ 8, area ≥ 500 m², no postcode): the faces whose shape says infrastructure against those whose culture code says road, rail or water (faces with a parcel). Precision: the share of the shape's infrastructure that is coded so; recall: the share of the coded infrastructure that the shape finds. Findings: *looks like infrastructure* (not coded so, no postcode, long and narrow) and *addressed infrastructure* (coded so, with a postcode, compact)."
  echo
  echo "| dataset | faces | coded infrastructure (n, m²) | shape infrastructure (n, m²) | precision n / m² | recall n / m² | looks like infrastructure | addressed infrastructure | s |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
  q "SELECT string_agg(format('| %s | %s | %s, %s | %s, %s | %s / %s | %s / %s | %s | %s | %s |', c.ds, c.faces, c.coded, round(c.a_coded),
                              c.shape, round(c.a_shape),
                              coalesce(to_char(c.both_::float8 / nullif(c.shape, 0), 'FM0.000'), 'n/a'),
                              coalesce(to_char(c.a_both / nullif(c.a_shape, 0), 'FM0.000'), 'n/a'),
                              coalesce(to_char(c.both_::float8 / nullif(c.coded, 0), 'FM0.000'), 'n/a'),
                              coalesce(to_char(c.a_both / nullif(c.a_coded, 0), 'FM0.000'), 'n/a'),
                              c.looks_like, c.addressed, to_char(c.seconds, 'FM990.0')), E'\n' ORDER BY c.ord)
     FROM eval.culture c"
  echo
  echo "## The map as a PostGIS topology"
  echo
  echo "\`ppc_to_topology(map, name, validate => false)\` on the recommended map (with extent), then \`topology.ValidateTopology(name)\` (its findings must be 0), then \`topology.DropTopology\`."
  echo
  echo "| dataset | nodes | edges | faces | regions | made in s | ValidateTopology s | findings |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|"
  q "SELECT string_agg(format('| %s | %s | %s | %s | %s | %s | %s | %s |', ds, nodes, edges, faces, regions,
                              to_char(seconds, 'FM990.00'), to_char(validate_seconds, 'FM990.00'), findings), E'\n' ORDER BY ord)
     FROM eval.topo"
  echo
  echo "## Generalized coarse maps"
  echo
  echo "\`ppc_coarse_regions(map, positions, tolerance)\` on the recommended map: codes, their parts and holes, vertices of the exact dissolve (tolerance 0, each shared boundary stored twice) and of the generalized map, the area where two codes overlap and the difference between the codes' summed area and the map's (both must be 0 up to rounding)."
  echo
  echo "| dataset | positions | tolerance m | codes | parts | enclaves | vertices exact | vertices generalized | overlap m² | area error m² | s |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  q "SELECT string_agg(format('| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |', ds, positions, tolerance, codes, parts, enclaves,
                              vertices_exact, vertices, to_char(overlap_m2, 'FM0.000000'), to_char(area_error_m2, 'FM0.000000'),
                              to_char(seconds, 'FM990.00')), E'\n' ORDER BY ord, positions DESC)
     FROM eval.coarse"
  echo
  echo "## Where the maps disagree with the truth"
  echo
  echo "The five largest areas, per dataset with a truth, where ppc (with extent) or the Voronoi map gives another postcode than the truth (\"(none)\": the region of faces without postcode)."
  q "SELECT string_agg(x, E'\n' ORDER BY o) FROM (
       SELECT d.ord * 1000 AS o, format(E'\n**%s**\n\n| method | truth | map | m² |\n|---|---|---|---:|', d.label) AS x
       FROM eval.dataset d WHERE d.truth IS NOT NULL
       UNION ALL
       SELECT d.ord * 1000 + c.mord * 10 + c.k, format('| %s | %s | %s | %s |', r.method, c.truth, c.mapped, round(c.area))
       FROM (SELECT *, row_number() OVER (PARTITION BY ds, mord ORDER BY area DESC, truth, mapped) AS k
             FROM eval.confusion WHERE mord IN (1, 11)) c
       JOIN eval.dataset d USING (ds) JOIN eval.result r USING (ds, mord)
       WHERE c.k <= 5) s"
} >"$out"
cat "$out"
echo
case $out in /*) where=$out ;; *) where=$top/$out ;; esac
echo "evaluate: wrote $where in $total s"
